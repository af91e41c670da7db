//! A reader for the subset of the OpenDSS script language the IEEE 34-bus files use
//! (data/ieee34/opendss_34bus: `New Class.Name prop=value ...` with `~` continuations,
//! `Redirect`, property edits `Class.Name.prop=value`, in-line RPN math `(1.73 2 /)`,
//! lower-triangular matrices `[a | b c | d e f]`, arrays `(a b)` / `"a b"` / `'a b'`, and the
//! per-winding properties of transformers after `wdg=N`). It yields the objects with their
//! properties as text; [`super::model`] gives them types and units.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A problem in a DSS file: where and what.
#[derive(Debug, Error)]
#[error("{file}:{line}: {message}")]
pub struct DssError {
    /// The file.
    pub file: PathBuf,
    /// 1-based line of the command.
    pub line: usize,
    /// What is wrong.
    pub message: String,
}

/// One object: its class (`line`, `load` ... lowercase), name (lowercase) and properties in
/// the order given. Transformer winding properties are stored as `wdg1.bus`, `wdg2.kv` ...
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DssObject {
    /// Class, lowercase.
    pub class: String,
    /// Name, lowercase.
    pub name: String,
    /// Properties, keys lowercase.
    pub props: BTreeMap<String, String>,
    /// Where it was defined.
    pub origin: (PathBuf, usize),
}

/// The objects of a script, in definition order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DssCircuit {
    /// Every object, `circuit` first.
    pub objects: Vec<DssObject>,
}

impl DssCircuit {
    /// The objects of `class`.
    pub fn of<'a>(&'a self, class: &'a str) -> impl Iterator<Item = &'a DssObject> + 'a {
        self.objects.iter().filter(move |o| o.class == class)
    }

    /// The object `class.name`.
    pub fn get(&self, class: &str, name: &str) -> Option<&DssObject> {
        self.objects.iter().find(|o| o.class == class && o.name == name.to_ascii_lowercase())
    }

    fn get_mut(&mut self, class: &str, name: &str) -> Option<&mut DssObject> {
        self.objects.iter_mut().find(|o| o.class == class && o.name == name)
    }

    /// Read `path` (and what it redirects to), then apply it over what is already read.
    pub fn read(&mut self, path: &Path) -> Result<(), DssError> {
        let text = crate::input::read_text(path).map_err(|e| DssError {
            file: path.to_path_buf(),
            line: 0,
            message: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        for (line, command) in commands(&text) {
            let err = |message: String| DssError { file: path.to_path_buf(), line, message };
            let tokens = tokenize(&command).map_err(err)?;
            let Some((verb, rest)) = tokens.split_first() else { continue };
            match verb.0.to_ascii_lowercase().as_str() {
                "new" => {
                    let (target, props) = match rest.first() {
                        Some((k, Some(v))) if k.eq_ignore_ascii_case("object") => (v.clone(), &rest[1..]),
                        Some((t, None)) => (t.clone(), &rest[1..]),
                        _ => return Err(err("`New` needs Class.Name".into())),
                    };
                    let (class, name) =
                        target.split_once('.').ok_or_else(|| err(format!("`{target}`: expected Class.Name")))?;
                    // Meters and monitors observe a solution; they are no part of the network.
                    if ["energymeter", "monitor"].contains(&class.to_ascii_lowercase().as_str()) {
                        continue;
                    }
                    let mut o = DssObject {
                        class: class.to_ascii_lowercase(),
                        name: name.to_ascii_lowercase(),
                        props: BTreeMap::new(),
                        origin: (path.to_path_buf(), line),
                    };
                    apply(&mut o, props).map_err(err)?;
                    self.objects.push(o);
                }
                "redirect" | "compile" => {
                    let file = rest.first().map(|(t, _)| t.clone()).ok_or_else(|| err("no file named".into()))?;
                    if verb.0.eq_ignore_ascii_case("compile") {
                        self.objects.clear();
                    }
                    self.read(&dir.join(file))?;
                }
                "clear" | "set" | "calcvoltagebases" | "solve" | "show" | "plot" | "buscoords" | "interpolate" => {}
                _ => {
                    // A property edit: Class.Name.prop=value [prop=value ...].
                    let (head, Some(value)) = verb else {
                        return Err(err(format!("unknown command `{}`", verb.0)));
                    };
                    let mut parts = head.splitn(3, '.');
                    let (Some(class), Some(name), Some(prop)) = (parts.next(), parts.next(), parts.next()) else {
                        return Err(err(format!("unknown command `{head}`")));
                    };
                    let (class, name) = (class.to_ascii_lowercase(), name.to_ascii_lowercase());
                    let o = self.get_mut(&class, &name).ok_or_else(|| err(format!("{class}.{name} is not defined")))?;
                    let mut all = vec![(prop.to_string(), Some(value.clone()))];
                    all.extend(rest.iter().cloned());
                    apply(o, &all).map_err(err)?;
                }
            }
        }
        Ok(())
    }
}

/// The commands of a script with their first line: comments removed, `~` lines joined.
fn commands(text: &str) -> Vec<(usize, String)> {
    let mut out: Vec<(usize, String)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = strip_comment(raw).trim();
        if line.is_empty() {
            continue;
        }
        if let Some(more) = line.strip_prefix('~').or_else(|| line.strip_prefix("more ")) {
            if let Some(last) = out.last_mut() {
                last.1.push(' ');
                last.1.push_str(more);
                continue;
            }
        }
        out.push((i + 1, line.to_string()));
    }
    out
}

fn strip_comment(line: &str) -> &str {
    let mut quote = None;
    let b = line.as_bytes();
    for (i, &c) in b.iter().enumerate() {
        match (quote, c) {
            (None, b'"' | b'\'') => quote = Some(c),
            (Some(q), _) if c == q => quote = None,
            (None, b'!') => return &line[..i],
            (None, b'/') if b.get(i + 1) == Some(&b'/') => return &line[..i],
            _ => {}
        }
    }
    line
}

/// `key=value` or bare tokens; values in brackets or quotes kept whole (without the delimiters;
/// parentheses holding numbers and operators evaluated as RPN).
fn tokenize(command: &str) -> Result<Vec<(String, Option<String>)>, String> {
    let chars: Vec<char> = command.chars().collect();
    let mut i = 0;
    let mut out = Vec::new();
    let read_value = |i: &mut usize| -> Result<String, String> {
        let open = chars[*i];
        let close = match open {
            '(' => ')',
            '[' => ']',
            '{' => '}',
            '"' => '"',
            '\'' => '\'',
            _ => {
                let start = *i;
                while *i < chars.len() && !chars[*i].is_whitespace() {
                    *i += 1;
                }
                return Ok(chars[start..*i].iter().collect());
            }
        };
        let start = *i + 1;
        let end =
            chars[start..].iter().position(|&c| c == close).map(|p| start + p).ok_or(format!("unclosed {open}"))?;
        *i = end + 1;
        let inner: String = chars[start..end].iter().collect();
        Ok(if open == '(' { rpn(&inner).map_or(inner, |v| v.to_string()) } else { inner })
    };
    while i < chars.len() {
        if chars[i].is_whitespace() {
            i += 1;
            continue;
        }
        let start = i;
        while i < chars.len() && !chars[i].is_whitespace() && chars[i] != '=' {
            i += 1;
        }
        let key: String = chars[start..i].iter().collect();
        while i < chars.len() && chars[i] == ' ' {
            i += 1;
        }
        if i < chars.len() && chars[i] == '=' {
            i += 1;
            while i < chars.len() && chars[i].is_whitespace() {
                i += 1;
            }
            if i >= chars.len() {
                return Err(format!("`{key}=` has no value"));
            }
            out.push((key, Some(read_value(&mut i)?)));
        } else {
            out.push((key, None));
        }
    }
    Ok(out)
}

/// Evaluate OpenDSS in-line math (reverse Polish: `1.73 2 /`); `None` when it is not math.
fn rpn(text: &str) -> Option<f64> {
    let mut stack: Vec<f64> = Vec::new();
    let tokens: Vec<&str> = text.split_whitespace().collect();
    if tokens.len() < 2 {
        return None;
    }
    for t in tokens {
        match t {
            "+" | "-" | "*" | "/" | "^" => {
                let (b, a) = (stack.pop()?, stack.pop()?);
                stack.push(match t {
                    "+" => a + b,
                    "-" => a - b,
                    "*" => a * b,
                    "/" => a / b,
                    _ => a.powf(b),
                });
            }
            _ => stack.push(t.parse().ok()?),
        }
    }
    (stack.len() == 1).then(|| stack[0])
}

/// Set properties in order; after `wdg=N`, winding properties go to `wdgN.*`.
fn apply(o: &mut DssObject, props: &[(String, Option<String>)]) -> Result<(), String> {
    const WINDING: [&str; 8] = ["bus", "conn", "kv", "kva", "%r", "r", "tap", "rneut"];
    let mut winding: Option<String> = None;
    for (k, v) in props {
        let key = k.to_ascii_lowercase();
        let Some(v) = v else {
            return Err(format!("`{k}`: expected property=value"));
        };
        if key == "wdg" {
            winding = Some(v.trim().to_string());
            continue;
        }
        let full = match (&winding, o.class == "transformer" && WINDING.contains(&key.as_str())) {
            (Some(w), true) => format!("wdg{w}.{key}"),
            _ => key,
        };
        o.props.insert(full, v.clone());
    }
    Ok(())
}

/// Parse a DSS matrix: lower triangle rows separated by `|` into a full symmetric `n x n`.
pub fn matrix(text: &str) -> Result<Vec<Vec<f64>>, String> {
    let rows: Vec<Vec<f64>> = text
        .split('|')
        .map(|r| r.split_whitespace().map(|x| x.parse::<f64>().map_err(|e| format!("`{x}`: {e}"))).collect())
        .collect::<Result<_, _>>()?;
    let n = rows.len();
    let mut m = vec![vec![0.0; n]; n];
    for (i, row) in rows.iter().enumerate() {
        if row.len() != i + 1 {
            return Err(format!(
                "row {} of `{text}` has {} values; expected {} (lower triangle)",
                i + 1,
                row.len(),
                i + 1
            ));
        }
        for (j, &v) in row.iter().enumerate() {
            m[i][j] = v;
            m[j][i] = v;
        }
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_math_and_matrices() {
        assert_eq!(rpn("1.73 2 /"), Some(0.865));
        assert_eq!(rpn("0.00625 12 * 1 +"), Some(1.075));
        assert_eq!(rpn("814.1 814r.1"), None);
        let t = tokenize("New Line.L2a Bus1=802.1.2.3 Length=(1.73 2 /) kvs=\"14.376 14.376\"").unwrap();
        assert_eq!(t[3], ("Length".into(), Some("0.865".into())));
        assert_eq!(t[4], ("kvs".into(), Some("14.376 14.376".into())));
        assert_eq!(matrix("1 | 2 3").unwrap(), vec![vec![1.0, 2.0], vec![2.0, 3.0]]);
        assert!(matrix("1 | 2").is_err());
        assert_eq!(strip_comment("a=1 ! b"), "a=1 ");
    }
}
