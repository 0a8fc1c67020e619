//! FRF tables in CSV: how analysers, spreadsheets and MATLAB `frd` users exchange measured
//! FRFs. One line per frequency; the first column `freq_hz`, then per element of the ny × nu
//! response columns named `OUTPUT/INPUT.PART`:
//!
//! - the response as `re` and `im`, or as a magnitude (`mag`, linear, or `mag_db`,
//!   `20·log10|G|`) with a phase (`phase_deg` or `phase_rad`): `G = |G|·e^{jφ}`;
//! - optionally `std` (the complex standard deviation `sqrt(E|Ĝ − G|²)`) and `coherence`, each
//!   for every element or none.
//!
//! Outputs and inputs are taken in the order their columns first appear; every output/input
//! pair must be there. The name is split at its last `.` (the part) and then at its last `/`,
//! so an output name may hold `/` and `.`, an input name may hold `.` but not `/`.
//! [`write_table`] writes `re`/`im` (and `std`, `coherence` where the FRF has them) with the
//! shortest round-trip digits, so a table read back gives the same doubles. Degrees of freedom,
//! confidence discs, input levels and the operating point are not columns: they stay in the
//! JSON (`frfkit/frf@1`). Documented in docs/formats.md.

use super::csv::{parse_number, push_f64};
use super::frf_file::FrfFile;
use crate::error::{Error, Result};
use std::collections::HashMap;

/// The frequency column's name.
pub const FREQ: &str = "freq_hz";

/// The parts a column can be.
const PARTS: [&str; 8] = ["re", "im", "mag", "mag_db", "phase_deg", "phase_rad", "std", "coherence"];

/// Where an element's response is: the columns of `re` and `im`, or of a magnitude and a phase.
#[derive(Clone, Copy)]
enum Form {
    Cartesian(usize, usize),
    Polar(Magnitude, Phase),
}

/// A magnitude column: linear or in dB.
#[derive(Clone, Copy)]
enum Magnitude {
    Linear(usize),
    Db(usize),
}

/// A phase column: degrees or radians.
#[derive(Clone, Copy)]
enum Phase {
    Deg(usize),
    Rad(usize),
}

/// Which column holds each part of one element.
#[derive(Default, Clone)]
struct Element {
    part: [Option<usize>; 8],
}

impl Element {
    fn get(&self, name: &str) -> Option<usize> {
        PARTS.iter().position(|p| *p == name).and_then(|k| self.part[k])
    }
}

/// The CSV text of the FRF table of `f` (see the module doc). A name that would not read back
/// the same is refused: empty, with blanks at either end, holding `,`, `"`, a line break, or
/// (an input) `/`.
///
/// # Errors
/// Such a name, or arrays of another shape than the names and frequencies say.
pub fn write_table(f: &FrfFile) -> Result<String> {
    for (what, names) in [("output", &f.outputs), ("input", &f.inputs)] {
        for n in names {
            let bad = n.is_empty()
                || n.trim() != n
                || n.contains([',', '"', '\n', '\r'])
                || (what == "input" && n.contains('/'));
            if bad {
                return Err(Error::usage(format!(
                    "{what} name '{n}' cannot be a table column (an FRF table's names are OUTPUT/INPUT.PART: \
                     no blanks at either end, no ',', '\"' or line break, and no '/' in an input name); rename it"
                )));
            }
        }
    }
    let (ny, nu, nf) = (f.outputs.len(), f.inputs.len(), f.freq_hz.len());
    f.check_shape()?;
    let extras: Vec<(&str, &Vec<Vec<Vec<f64>>>)> =
        [("std", f.std.as_ref()), ("coherence", f.coherence.as_ref())]
            .into_iter()
            .filter_map(|(n, a)| a.map(|a| (n, a)))
            .collect();
    let mut out = String::from(FREQ);
    for o in &f.outputs {
        for i in &f.inputs {
            for part in ["re", "im"].into_iter().chain(extras.iter().map(|(n, _)| *n)) {
                out.push_str(&format!(",{o}/{i}.{part}"));
            }
        }
    }
    out.push('\n');
    let mut digits = ryu::Buffer::new();
    for k in 0..nf {
        push_f64(&mut out, &mut digits, f.freq_hz[k]);
        for o in 0..ny {
            for i in 0..nu {
                for a in [&f.re, &f.im].into_iter().chain(extras.iter().map(|(_, a)| *a)) {
                    out.push(',');
                    push_f64(&mut out, &mut digits, a[o][i][k]);
                }
            }
        }
        out.push('\n');
    }
    Ok(out)
}

/// The FRF in the table `bytes` (read from `file`, which the errors name with line and
/// column).
///
/// # Errors
/// A first column other than `freq_hz`, a column name that is not `OUTPUT/INPUT.PART`, a part
/// given twice, an element without a whole response or missing, `std` or `coherence` for some
/// elements only, a line with another field count, a field that is not a finite number, a
/// negative magnitude, frequencies not increasing, or no data line.
pub fn read_table(file: &str, bytes: &[u8]) -> Result<FrfFile> {
    // a table cut inside a value still parses: its last line must end with a line break
    if !bytes.is_empty() && !bytes.ends_with(b"\n") {
        let line = memchr::memchr_iter(b'\n', bytes).count() + 1;
        return Err(Error::data(format!(
            "{file}: line {line} does not end with a line break: a truncated file? (an FRF table ends with a newline)"
        )));
    }
    let mut reader = ::csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(bytes);
    let mut records = reader.byte_records();
    let header = match records.next() {
        Some(Ok(h)) => h,
        Some(Err(e)) => return Err(Error::data(format!("{file}: cannot read the header: {e}"))),
        None => {
            return Err(Error::data(format!(
                "{file}: empty file (an FRF table starts with a header: {FREQ},OUTPUT/INPUT.re,...)"
            )));
        }
    };
    let names: Vec<String> = header.iter().map(|h| String::from_utf8_lossy(h).trim().to_string()).collect();
    let cols = Columns::of(file, &names)?;
    let (ny, nu) = (cols.outputs.len(), cols.inputs.len());
    let blank = || vec![vec![Vec::<f64>::new(); nu]; ny];
    let (mut re, mut im) = (blank(), blank());
    let has_std = cols.elements[0].1.get("std").is_some();
    let has_coh = cols.elements[0].1.get("coherence").is_some();
    let (mut std, mut coh) = (blank(), blank());
    let mut freq = Vec::new();
    let mut line = 1u64;
    for rec in records {
        line += 1;
        let rec = rec.map_err(|e| Error::data(format!("{file}: line {line}: {e}")))?;
        if rec.len() == 1 && rec[0].trim_ascii().is_empty() {
            continue; // a blank line
        }
        if rec.len() != names.len() {
            return Err(Error::data(format!(
                "{file}: line {line} has {} fields but the header has {} (truncated file?)",
                rec.len(),
                names.len()
            )));
        }
        let at = |col: usize, why: &str| {
            Error::data(format!(
                "{file}: line {line}, column '{}': {why}",
                crate::io::names::clip(&names[col])
            ))
        };
        let value = |col: usize| -> Result<f64> {
            let text = rec[col].trim_ascii();
            match parse_number(text) {
                Some(v) if v.is_finite() => Ok(v),
                _ => Err(at(
                    col,
                    &format!(
                        "'{}' is not a finite number",
                        crate::io::names::clip(&String::from_utf8_lossy(text))
                    ),
                )),
            }
        };
        let f = value(0)?;
        if f < 0.0 || freq.last().is_some_and(|&p| f <= p) {
            return Err(Error::data(format!(
                "{file}: line {line}: {FREQ} {f} is not above the previous line's (frequencies must increase, from 0 up)"
            )));
        }
        freq.push(f);
        for (((o, i), e), form) in cols.elements.iter().zip(&cols.forms) {
            let g = form.value(&value, &at)?;
            re[*o][*i].push(g.re);
            im[*o][*i].push(g.im);
            if let Some(c) = e.get("std") {
                let s = value(c)?;
                if s < 0.0 {
                    return Err(at(c, "a std below zero"));
                }
                std[*o][*i].push(s);
            }
            if let Some(c) = e.get("coherence") {
                coh[*o][*i].push(value(c)?);
            }
        }
    }
    if freq.is_empty() {
        return Err(Error::data(format!("{file}: no data lines after the header")));
    }
    Ok(FrfFile {
        std: has_std.then_some(std),
        coherence: has_coh.then_some(coh),
        ..FrfFile::response(cols.inputs, cols.outputs, freq, re, im)
    })
}

impl Form {
    /// The response of one line: `value(col)` reads a column, `at(col, why)` names it in an error.
    fn value(
        &self,
        value: &dyn Fn(usize) -> Result<f64>,
        at: &dyn Fn(usize, &str) -> Error,
    ) -> Result<num_complex::Complex64> {
        Ok(match *self {
            Form::Cartesian(r, m) => num_complex::Complex64::new(value(r)?, value(m)?),
            Form::Polar(m, p) => {
                let mag = match m {
                    Magnitude::Linear(c) => {
                        let v = value(c)?;
                        if v < 0.0 {
                            return Err(at(c, "a magnitude below zero"));
                        }
                        v
                    }
                    Magnitude::Db(c) => 10f64.powf(value(c)? / 20.0),
                };
                let phase = match p {
                    Phase::Deg(c) => value(c)?.to_radians(),
                    Phase::Rad(c) => value(c)?,
                };
                num_complex::Complex64::from_polar(mag, phase)
            }
        })
    }
}

/// The header's meaning: outputs and inputs in order of first appearance, each element's
/// columns and the form of its response.
struct Columns {
    outputs: Vec<String>,
    inputs: Vec<String>,
    elements: Vec<((usize, usize), Element)>,
    forms: Vec<Form>,
}

impl Columns {
    fn of(file: &str, names: &[String]) -> Result<Self> {
        if names.first().map(String::as_str) != Some(FREQ) {
            return Err(Error::data(format!(
                "{file}: the first column must be '{FREQ}' (frequencies in Hz), found '{}'",
                crate::io::names::clip(names.first().map_or("", String::as_str))
            )));
        }
        // names and elements by hash: a header of many columns is read in linear time
        let (mut outputs, mut inputs) = (Vec::<String>::new(), Vec::<String>::new());
        let (mut output_at, mut input_at) =
            (HashMap::<String, usize>::new(), HashMap::<String, usize>::new());
        let mut elements: Vec<((usize, usize), Element)> = Vec::new();
        let mut element_at = HashMap::<(usize, usize), usize>::new();
        for (col, name) in names.iter().enumerate().skip(1) {
            let bad = |why: &str| {
                Error::data(format!(
                    "{file}: column {} '{}': {why} (columns are OUTPUT/INPUT.PART, PART one of {})",
                    col + 1,
                    crate::io::names::clip(name),
                    PARTS.join(", ")
                ))
            };
            let (element, part) = name.rsplit_once('.').ok_or_else(|| bad("no .PART"))?;
            let k = PARTS.iter().position(|p| *p == part).ok_or_else(|| bad("unknown part"))?;
            let (o, i) = element
                .rsplit_once('/')
                .filter(|(o, i)| !o.is_empty() && !i.is_empty())
                .ok_or_else(|| bad("no OUTPUT/INPUT"))?;
            let index = |list: &mut Vec<String>, at: &mut HashMap<String, usize>, n: &str| {
                *at.entry(n.to_string()).or_insert_with(|| {
                    list.push(n.to_string());
                    list.len() - 1
                })
            };
            let key = (index(&mut outputs, &mut output_at, o), index(&mut inputs, &mut input_at, i));
            let at = *element_at.entry(key).or_insert_with(|| {
                elements.push((key, Element::default()));
                elements.len() - 1
            });
            let slot = &mut elements[at].1.part[k];
            if slot.is_some() {
                return Err(bad("given twice"));
            }
            *slot = Some(col);
        }
        if elements.is_empty() {
            return Err(Error::data(format!(
                "{file}: no response columns after '{FREQ}' (OUTPUT/INPUT.re, OUTPUT/INPUT.im, ...)"
            )));
        }
        // every pair there, found missing within as many steps as there are elements (a header
        // naming n outputs and n inputs in 2n columns is not walked over its n² pairs), every
        // element whole, the same optional parts everywhere
        let (ny, nu) = (outputs.len(), inputs.len());
        if ny.checked_mul(nu) != Some(elements.len()) {
            let missing =
                (0..ny).flat_map(|o| (0..nu).map(move |i| (o, i))).find(|k| !element_at.contains_key(k));
            if let Some((o, i)) = missing {
                return Err(Error::data(format!(
                    "{file}: no columns for {}/{} (every output/input pair needs its response)",
                    outputs[o], inputs[i]
                )));
            }
        }
        let mut forms = Vec::with_capacity(elements.len());
        for ((o, i), e) in &elements {
            let key = format!("{}/{}", outputs[*o], inputs[*i]);
            forms.push(e.form().ok_or_else(|| {
                Error::data(format!(
                    "{file}: {key} needs either {key}.re and {key}.im, or one magnitude ({key}.mag or {key}.mag_db) and one phase ({key}.phase_deg or {key}.phase_rad)"
                ))
            })?);
        }
        for part in ["std", "coherence"] {
            let n = elements.iter().filter(|(_, e)| e.get(part).is_some()).count();
            if n != 0 && n != elements.len() {
                return Err(Error::data(format!(
                    "{file}: '{part}' columns for {n} of {} elements: give them for every element or none",
                    elements.len()
                )));
            }
        }
        Ok(Columns { outputs, inputs, elements, forms })
    }
}

impl Element {
    /// The element's response: re and im, or one magnitude with one phase.
    fn form(&self) -> Option<Form> {
        let (mag, mag_db, deg, rad) =
            (self.get("mag"), self.get("mag_db"), self.get("phase_deg"), self.get("phase_rad"));
        match (self.get("re"), self.get("im")) {
            (Some(r), Some(m)) if [mag, mag_db, deg, rad].iter().all(Option::is_none) => {
                Some(Form::Cartesian(r, m))
            }
            (None, None) => {
                let m = match (mag, mag_db) {
                    (Some(c), None) => Some(Magnitude::Linear(c)),
                    (None, Some(c)) => Some(Magnitude::Db(c)),
                    _ => None,
                };
                let p = match (deg, rad) {
                    (Some(c), None) => Some(Phase::Deg(c)),
                    (None, Some(c)) => Some(Phase::Rad(c)),
                    _ => None,
                };
                m.zip(p).map(|(m, p)| Form::Polar(m, p))
            }
            _ => None,
        }
    }
}
