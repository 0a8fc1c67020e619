//! Comparing two frfkit result files with tolerances (`frfkit compare`): the regression check
//! of CI on fixture data.
//!
//! Two documents of the same schema are walked in parallel. Every number pair passes when
//! `|a − b| ≤ atol + rtol·max(|a|, |b|)`; strings, booleans and the shape of arrays and objects
//! must be equal. `provenance` blocks (tool version, command line, input hashes) are skipped.
//! In FRF files (`frfkit/frf@1`) the response `re`/`im` is compared as complex numbers: a line
//! passes when the relative complex difference `|A − B|/max(|A|, |B|)` is within `rtol`, or —
//! with magnitude and phase tolerances — when `|20 log₁₀(|A|/|B|)| ≤ mag_db` and
//! `|arg(A/B)| ≤ phase_deg`.

use crate::C64;
use crate::error::{Error, Result};
use serde_json::Value;

/// Tolerances (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Magnitude tolerance of FRF responses \[dB\] (with `phase_deg`).
    pub mag_db: Option<f64>,
    /// Phase tolerance of FRF responses \[deg\] (with `mag_db`).
    pub phase_deg: Option<f64>,
}

/// One value beyond its tolerance.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    /// JSON path, e.g. `re[0][1][17]` or `loops[0].phase_margin_deg`.
    pub path: String,
    /// The two values as text.
    pub a: String,
    /// The second.
    pub b: String,
    /// How far beyond the tolerance: the difference over the allowed difference (> 1), or
    /// infinity for structural differences.
    pub excess: f64,
}

/// What a comparison found.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Report {
    /// Numbers (complex responses count once) compared.
    pub compared: usize,
    /// The values beyond tolerance, worst first.
    pub differences: Vec<Difference>,
    /// The largest `difference/allowed` over all values (≤ 1 when everything passes).
    pub worst_ratio: f64,
}

impl Report {
    /// The headline numbers (docs/cli.md, `compare`): `compared`, `differences` and
    /// `worst_ratio` (absent when the documents differ in structure: it is infinite then).
    pub fn values(&self) -> crate::stage::Values {
        let mut v = crate::stage::Values::new();
        v.insert("compared".into(), self.compared.into());
        v.insert("differences".into(), self.differences.len().into());
        if self.worst_ratio.is_finite() {
            v.insert("worst_ratio".into(), self.worst_ratio.into());
        }
        v
    }

    fn number(&mut self, path: &str, a: f64, b: f64, t: &Tolerances) {
        self.compared += 1;
        let allowed = t.atol + t.rtol * a.abs().max(b.abs());
        let d = (a - b).abs();
        let ratio = if d == 0.0 {
            0.0
        } else if allowed > 0.0 {
            d / allowed
        } else {
            f64::INFINITY
        };
        self.worst_ratio = self.worst_ratio.max(ratio);
        if ratio > 1.0 {
            self.differences.push(Difference {
                path: path.to_string(),
                a: a.to_string(),
                b: b.to_string(),
                excess: ratio,
            });
        }
    }

    fn structural(&mut self, path: &str, a: String, b: String) {
        self.worst_ratio = f64::INFINITY;
        self.differences.push(Difference { path: path.to_string(), a, b, excess: f64::INFINITY });
    }

    fn complex(&mut self, path: &str, a: C64, b: C64, t: &Tolerances) {
        self.compared += 1;
        let scale = a.norm().max(b.norm());
        let rel = if scale == 0.0 { 0.0 } else { (a - b).norm() / scale };
        let mut ratio = if rel == 0.0 {
            0.0
        } else if t.rtol > 0.0 {
            rel / t.rtol
        } else {
            f64::INFINITY
        };
        if let (Some(db), Some(deg)) = (t.mag_db, t.phase_deg)
            && ratio > 1.0
        {
            let r = a / b;
            let (m, p) = (20.0 * r.norm().log10(), r.arg().to_degrees());
            let polar = (m.abs() / db.max(1e-300)).max(p.abs() / deg.max(1e-300));
            ratio = ratio.min(if r.norm() > 0.0 && r.norm().is_finite() { polar } else { f64::INFINITY });
        }
        self.worst_ratio = self.worst_ratio.max(ratio);
        if ratio > 1.0 {
            let show = |z: C64| {
                format!(
                    "{}{:+}j ({:.4} dB, {:.3}°)",
                    z.re,
                    z.im,
                    20.0 * z.norm().log10(),
                    z.arg().to_degrees()
                )
            };
            self.differences.push(Difference {
                path: path.to_string(),
                a: show(a),
                b: show(b),
                excess: ratio,
            });
        }
    }
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "boolean",
        Value::Number(_) => "number",
        Value::String(_) => "string",
        Value::Array(_) => "array",
        Value::Object(_) => "object",
    }
}

fn walk(r: &mut Report, path: &str, a: &Value, b: &Value, t: &Tolerances) {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            r.number(path, x.as_f64().unwrap_or(f64::NAN), y.as_f64().unwrap_or(f64::NAN), t)
        }
        (Value::Array(x), Value::Array(y)) => {
            if x.len() != y.len() {
                r.structural(path, format!("{} elements", x.len()), format!("{} elements", y.len()));
                return;
            }
            for (k, (u, v)) in x.iter().zip(y).enumerate() {
                walk(r, &format!("{path}[{k}]"), u, v, t);
            }
        }
        (Value::Object(x), Value::Object(y)) => {
            for (k, u) in x {
                if k == "provenance" {
                    continue;
                }
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                match y.get(k) {
                    Some(v) => walk(r, &p, u, v, t),
                    None => r.structural(&p, "present".into(), "absent".into()),
                }
            }
            for k in y.keys().filter(|k| !x.contains_key(*k) && *k != "provenance") {
                let p = if path.is_empty() { k.clone() } else { format!("{path}.{k}") };
                r.structural(&p, "absent".into(), "present".into());
            }
        }
        _ if a == b => {}
        _ if kind(a) != kind(b) => r.structural(path, kind(a).into(), kind(b).into()),
        _ => r.structural(path, a.to_string(), b.to_string()),
    }
}

/// The complex response `[output][input][frequency]` of an FRF document, if it has one.
fn response(v: &Value) -> Option<Vec<Vec<Vec<C64>>>> {
    let (re, im) = (v.get("re")?.as_array()?, v.get("im")?.as_array()?);
    re.iter()
        .zip(im)
        .map(|(ro, io)| {
            ro.as_array()?
                .iter()
                .zip(io.as_array()?)
                .map(|(ri, ii)| {
                    ri.as_array()?
                        .iter()
                        .zip(ii.as_array()?)
                        .map(|(x, y)| Some(C64::new(x.as_f64()?, y.as_f64()?)))
                        .collect::<Option<Vec<C64>>>()
                })
                .collect::<Option<Vec<_>>>()
        })
        .collect()
}

/// Compare two frfkit documents (module doc). Their `schema` fields must be equal.
///
/// # Errors
/// Negative or non-finite tolerances, a magnitude tolerance without a phase one (or the reverse),
/// documents of different schemas or without one.
pub fn compare(a: &Value, b: &Value, t: &Tolerances) -> Result<Report> {
    for (name, x) in [("rtol", t.rtol), ("atol", t.atol)] {
        if !(x.is_finite() && x >= 0.0) {
            return Err(Error::usage(format!("--{name} {x} must be a non-negative number")));
        }
    }
    if t.mag_db.is_some() != t.phase_deg.is_some() {
        return Err(Error::usage("the magnitude and phase tolerances go together").with_field("mag_db"));
    }
    let (sa, sb) = (a.get("schema").and_then(Value::as_str), b.get("schema").and_then(Value::as_str));
    match (sa, sb) {
        (Some(x), Some(y)) if x == y => {}
        (Some(x), Some(y)) => {
            return Err(Error::data(format!("the files have different schemas: {x} and {y}")));
        }
        _ => return Err(Error::data("not a frfkit file: no \"schema\" field")),
    }
    let mut r = Report::default();
    let frf = sa == Some(crate::io::frf_file::FRF_SCHEMA);
    match (frf, response(a), response(b)) {
        (true, Some(ga), Some(gb)) if shape(&ga) == shape(&gb) => {
            for (o, (ra, rb)) in ga.iter().zip(&gb).enumerate() {
                for (i, (ea, eb)) in ra.iter().zip(rb).enumerate() {
                    for (k, (x, y)) in ea.iter().zip(eb).enumerate() {
                        r.complex(&format!("response[{o}][{i}][{k}]"), *x, *y, t);
                    }
                }
            }
            let strip = |v: &Value| {
                let mut v = v.clone();
                if let Some(m) = v.as_object_mut() {
                    m.remove("re");
                    m.remove("im");
                }
                v
            };
            walk(&mut r, "", &strip(a), &strip(b), t);
        }
        _ => walk(&mut r, "", a, b, t),
    }
    r.differences.sort_by(|x, y| y.excess.total_cmp(&x.excess).then_with(|| x.path.cmp(&y.path)));
    Ok(r)
}

fn shape(g: &[Vec<Vec<C64>>]) -> Vec<Vec<usize>> {
    g.iter().map(|r| r.iter().map(Vec::len).collect()).collect()
}
