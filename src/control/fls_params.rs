//! Build a two-input fuzzy system (inputs `e`, `de`, output `u`) from `fls.*` parameters.
//!
//! ```yaml
//! fls:
//!   t_norm: min                 # min | product
//!   type_reduction: center_of_sets   # centroid | center_of_sets | height
//!   algorithm: km               # km | ekm | eiasc | exhaustive | nie_tan | wu_mendel
//!   domain_points: 101          # output grid (centroid TR, consequent centroids)
//!   e:
//!     range: [-1.0, 1.0]
//!     terms: [NL, ZR, PL]
//!     NL: {shape: gaussian, mean: [-1.04, -0.96], sigma: [0.42, 0.42], lower_height: 1.0}
//!     ...
//!   de: ...
//!   u: ...
//!   rules: ["NL NM ZR", "NM ZR PM", "ZR PM PL"]   # row per e term, column per de term
//!   rule_weights: [1.0, ...]                       # optional, row-major
//! ```

use crate::fuzzy::{Algorithm, Fls, FlsBuilder, Mf, TNorm, TypeReduction, Variable};
use crate::params::{ParamError, ParamErrorKind, ParamReader, ParamValue};

fn mf_from_params(r: &ParamReader<'_>, key: &str) -> Result<Mf, ParamError> {
    let shape = r.choice(&format!("{key}.shape"), None, &["gaussian", "triangle", "trapezoid"])?;
    let height = r.f64_in(&format!("{key}.lower_height"), Some(1.0), f64::MIN_POSITIVE, 1.0)?;
    let built = match shape {
        "gaussian" => {
            let mean = r.f64_array(&format!("{key}.mean"), Some(2))?;
            let sigma = r.f64_array(&format!("{key}.sigma"), Some(2))?;
            Mf::gaussian([mean[0], mean[1]], [sigma[0], sigma[1]], height)
        }
        _ => {
            let n = if shape == "triangle" { 3 } else { 4 };
            let upper = r.f64_array(&format!("{key}.upper"), Some(n))?;
            let lower = match r.opt_f64_array(&format!("{key}.lower"), Some(n))? {
                Some(lower) => lower,
                None => {
                    r.defaulted(&format!("{key}.lower"), ParamValue::DoubleArray(upper.clone()));
                    upper.clone()
                }
            };
            if n == 3 {
                Mf::triangle([upper[0], upper[1], upper[2]], [lower[0], lower[1], lower[2]], height)
            } else {
                Mf::trapezoid(
                    [upper[0], upper[1], upper[2], upper[3]],
                    [lower[0], lower[1], lower[2], lower[3]],
                    height,
                )
            }
        }
    };
    built.map_err(|e| r.error(key, ParamErrorKind::Invalid(e.to_string())))
}

fn variable_from_params(r: &ParamReader<'_>, name: &str) -> Result<Variable, ParamError> {
    let key = format!("fls.{name}");
    let range = match r.opt_f64_array(&format!("{key}.range"), Some(2))? {
        Some(range) => range,
        None => {
            r.defaulted(&format!("{key}.range"), ParamValue::DoubleArray(vec![-1.0, 1.0]));
            vec![-1.0, 1.0]
        }
    };
    r.ensure(range[0] < range[1], &format!("{key}.range"), format!("{range:?}"), "[min, max] with min < max")?;
    let terms = r.string_array(&format!("{key}.terms"))?;
    let mut out = Vec::with_capacity(terms.len());
    for (i, t) in terms.iter().enumerate() {
        let valid = !t.is_empty() && !t.contains('.') && !t.contains(char::is_whitespace);
        r.ensure(valid, &format!("{key}.terms"), format!("{t:?}"), "term names without dots or spaces")?;
        r.ensure(!terms[..i].contains(t), &format!("{key}.terms"), format!("{t:?} twice"), "distinct term names")?;
        out.push((t.clone(), mf_from_params(r, &format!("{key}.{t}"))?));
    }
    Ok(Variable::new(name, [range[0], range[1]], out))
}

/// The fuzzy system described by the `fls.*` parameters read through `r`.
pub fn fls_from_params(r: &ParamReader<'_>) -> Result<Fls, ParamError> {
    let t_norm = match r.choice("fls.t_norm", Some("min"), &["min", "product"])? {
        "min" => TNorm::Min,
        _ => TNorm::Product,
    };
    let reduction = match r.choice("fls.type_reduction", None, &["centroid", "center_of_sets", "height"])? {
        "centroid" => TypeReduction::Centroid,
        "center_of_sets" => TypeReduction::CenterOfSets,
        _ => TypeReduction::Height,
    };
    let names: Vec<&str> = Algorithm::ALL.iter().map(|a| a.name()).collect();
    let algorithm = Algorithm::from_name(r.choice("fls.algorithm", Some("km"), &names)?).unwrap_or(Algorithm::Km);
    let domain_points = r.usize_in("fls.domain_points", 101, 2, 1_000_000)?;
    let e = variable_from_params(r, "e")?;
    let de = variable_from_params(r, "de")?;
    let u = variable_from_params(r, "u")?;
    let rows = r.string_array("fls.rules")?;
    let (ne, nde) = (e.terms.len(), de.terms.len());
    r.ensure(rows.len() == ne, "fls.rules", format!("{} rows", rows.len()), &format!("one row per e term ({ne})"))?;
    let weights = r.opt_f64_array("fls.rule_weights", Some(ne * nde))?;
    if weights.is_none() {
        r.defaulted("fls.rule_weights", ParamValue::DoubleArray(vec![1.0; ne * nde]));
    }
    let mut b = FlsBuilder::new(vec![e.clone(), de.clone()], u);
    for (i, row) in rows.iter().enumerate() {
        let cells: Vec<&str> = row.split_whitespace().collect();
        r.ensure(
            cells.len() == nde,
            "fls.rules",
            format!("row {i} {row:?}"),
            &format!("{nde} consequent terms per row, one per de term"),
        )?;
        for (j, cons) in cells.iter().enumerate() {
            let w = weights.as_ref().map_or(1.0, |w| w[i * nde + j]);
            b = b.rule(&[&e.terms[i].0, &de.terms[j].0], cons, w);
        }
    }
    b.t_norm(t_norm)
        .type_reduction(reduction)
        .algorithm(algorithm)
        .domain_points(domain_points)
        .build()
        .map_err(|err| r.error("fls", ParamErrorKind::Invalid(err.to_string())))
}
