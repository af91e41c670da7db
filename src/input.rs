//! Reading a user's input files (parameter files, scenarios, tuning and sweep configs, OpenDSS
//! scripts) so that no input can hang or exhaust the machine: only regular files of bounded
//! size are read, and YAML text is refused before parsing when it nests deeper than any t2grid
//! file does (the YAML parser takes minutes on a 200 KB file of nested brackets).

use std::path::Path;
use thiserror::Error;

/// The largest input file read [bytes]: the largest shipped file (the IEEE feeder's script) is a
/// few tens of kilobytes.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// The deepest nesting of YAML collections accepted (t2grid's own files nest five deep).
pub const MAX_YAML_DEPTH: usize = 64;

/// Why an input file was not read.
#[derive(Debug, Error)]
pub enum InputError {
    /// The file could not be read.
    #[error("cannot be read: {0}")]
    Io(#[from] std::io::Error),
    /// A device, a pipe or a directory.
    #[error("is not a regular file (a device, a pipe or a directory); expected a text file")]
    NotAFile,
    /// Larger than [`MAX_INPUT_BYTES`].
    #[error("is {0} bytes; expected an input file of at most {MAX_INPUT_BYTES} bytes")]
    TooLarge(u64),
    /// Not UTF-8 text.
    #[error("is not UTF-8 text")]
    NotText,
    /// YAML nested deeper than [`MAX_YAML_DEPTH`].
    #[error("nests collections deeper than {MAX_YAML_DEPTH} levels (line {line}); expected a t2grid YAML file")]
    TooDeep {
        /// The line where the limit was passed (from 1).
        line: usize,
    },
}

/// The text of the input file `path`: a regular file of at most [`MAX_INPUT_BYTES`], UTF-8.
pub fn read_text(path: &Path) -> Result<String, InputError> {
    use std::io::Read;
    let meta = std::fs::metadata(path)?;
    if !meta.is_file() {
        return Err(InputError::NotAFile);
    }
    if meta.len() > MAX_INPUT_BYTES {
        return Err(InputError::TooLarge(meta.len()));
    }
    // The size is checked again as it is read: the file may grow in between.
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    std::fs::File::open(path)?.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(InputError::TooLarge(bytes.len() as u64));
    }
    String::from_utf8(bytes).map_err(|_| InputError::NotText)
}

/// Refuse YAML text that nests deeper than [`MAX_YAML_DEPTH`], in flow collections (`[`, `{`)
/// or by indentation (one level per two columns), in one pass that skips comments and quoted
/// scalars. A conservative scan: a bracket inside a plain scalar counts, so it can only refuse
/// text nested near the limit.
pub fn check_yaml_nesting(text: &str) -> Result<(), InputError> {
    let mut flow = 0usize;
    for (n, line) in text.lines().enumerate() {
        let indent = line.len() - line.trim_start_matches(' ').len();
        let mut quote: Option<char> = None;
        let mut previous = ' ';
        let mut escaped = false;
        for c in line.chars() {
            match quote {
                Some('"') if escaped => escaped = false,
                Some('"') if c == '\\' => escaped = true,
                Some(q) if c == q => quote = None,
                Some(_) => {}
                None => match c {
                    '#' if previous.is_whitespace() => break,
                    '"' | '\'' if previous.is_whitespace() || "[{,:".contains(previous) => quote = Some(c),
                    '[' | '{' => {
                        flow += 1;
                        if flow > MAX_YAML_DEPTH {
                            return Err(InputError::TooDeep { line: n + 1 });
                        }
                    }
                    ']' | '}' => flow = flow.saturating_sub(1),
                    _ => {}
                },
            }
            previous = c;
        }
        if indent / 2 > MAX_YAML_DEPTH {
            return Err(InputError::TooDeep { line: n + 1 });
        }
    }
    Ok(())
}

/// Parse YAML text into `T` once [`check_yaml_nesting`] accepts it; the error is the parser's
/// message.
pub fn parse_yaml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, String> {
    check_yaml_nesting(text).map_err(|e| e.to_string())?;
    serde_yaml::from_str(text).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_yaml_passes_and_deep_nesting_is_refused_at_once() {
        for dir in ["params/scenarios", "params/systems", "params/controllers", "params/tune", "params/sweeps"] {
            for entry in std::fs::read_dir(dir).unwrap() {
                let path = entry.unwrap().path();
                let text = read_text(&path).unwrap();
                check_yaml_nesting(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            }
        }
        let nested = format!("events: {}{}", "[".repeat(100_000), "]".repeat(100_000));
        let start = std::time::Instant::now();
        assert!(matches!(check_yaml_nesting(&nested), Err(InputError::TooDeep { line: 1 })));
        assert!(parse_yaml::<serde_yaml::Value>(&nested).unwrap_err().contains("deeper than 64"));
        assert!(start.elapsed() < std::time::Duration::from_secs(5));
        // Brackets in comments and quoted scalars do not count.
        let quoted = format!("a: \"{}\" # {}\nb: '{}'\n", "[".repeat(100), "{".repeat(100), "[".repeat(100));
        check_yaml_nesting(&quoted).unwrap();
        let indented: String = (0..70).map(|k| format!("{}k{k}:\n", "  ".repeat(k))).collect();
        assert!(matches!(check_yaml_nesting(&indented), Err(InputError::TooDeep { line: 66 })));
    }

    #[test]
    fn devices_and_directories_are_no_input() {
        assert!(matches!(read_text(Path::new("/dev/zero")), Err(InputError::NotAFile)));
        assert!(matches!(read_text(Path::new("params")), Err(InputError::NotAFile)));
        assert!(matches!(read_text(Path::new("no/such/file.yaml")), Err(InputError::Io(_))));
    }
}
