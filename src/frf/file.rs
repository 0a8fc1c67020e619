//! [`Frf`] in and out of its interchange format `frfkit/frf@1` ([`crate::io::frf_file`]).

use super::{Confidence, Frf, InputLevel, LevelBasis};
use crate::C64;
use crate::error::{Error, Result};
use crate::io::envelope::{Envelope, Provenance};
use crate::io::frf_file::{ConfidenceFile, FrfFile, InputLevelFile};
use crate::io::layout::{flatten, nest};
use std::path::Path;

impl Frf {
    /// The file form of the FRF.
    pub fn to_file(&self) -> FrfFile {
        let (ny, nu, nf) = self.shape();
        let re: Vec<f64> = self.response.iter().map(|c| c.re).collect();
        let im: Vec<f64> = self.response.iter().map(|c| c.im).collect();
        FrfFile {
            inputs: self.inputs.clone(),
            outputs: self.outputs.clone(),
            freq_hz: self.freq_hz.clone(),
            re: nest(&re, ny, nu, nf),
            im: nest(&im, ny, nu, nf),
            std: self.std.as_ref().map(|s| nest(s, ny, nu, nf)),
            coherence: self.coherence.as_ref().map(|s| nest(s, ny, nu, nf)),
            dof: self.dof,
            confidence: self
                .confidence
                .as_ref()
                .map(|c| ConfidenceFile { p: c.p, radius: nest(&c.radius, ny, nu, nf) }),
            input_level: self.input_level.as_ref().map(|l| InputLevelFile {
                basis: match l.basis {
                    LevelBasis::Strongest => "strongest".into(),
                    LevelBasis::Snr => "snr".into(),
                },
                threshold_db: l.threshold_db,
                level_db: l.level_db.chunks(nf).map(<[f64]>::to_vec).collect(),
                weak: l.weak.chunks(nf).map(<[bool]>::to_vec).collect(),
            }),
            operating_point: self.operating_point.clone(),
        }
    }

    /// The file with its envelope, ready to write.
    pub fn to_envelope(&self, provenance: Provenance) -> Envelope<FrfFile> {
        Envelope::new(self.to_file(), Some(provenance))
    }

    /// The FRF a file describes, checked ([`Frf::validate`]).
    ///
    /// # Errors
    /// Invalid data when the arrays do not have the shape of the names and lines, or the FRF
    /// breaks an invariant.
    pub fn from_file(f: &FrfFile) -> Result<Frf> {
        let (ny, nu, nf) = (f.outputs.len(), f.inputs.len(), f.freq_hz.len());
        let re = flatten("re", &f.re, ny, nu, nf)?;
        let im = flatten("im", &f.im, ny, nu, nf)?;
        let frf = Frf {
            inputs: f.inputs.clone(),
            outputs: f.outputs.clone(),
            freq_hz: f.freq_hz.clone(),
            response: re.iter().zip(&im).map(|(&r, &i)| C64::new(r, i)).collect(),
            std: f.std.as_ref().map(|s| flatten("std", s, ny, nu, nf)).transpose()?,
            coherence: f.coherence.as_ref().map(|s| flatten("coherence", s, ny, nu, nf)).transpose()?,
            dof: f.dof,
            confidence: f
                .confidence
                .as_ref()
                .map(|c| {
                    Ok::<_, Error>(Confidence {
                        p: c.p,
                        radius: flatten("confidence.radius", &c.radius, ny, nu, nf)?,
                    })
                })
                .transpose()?,
            input_level: f.input_level.as_ref().map(|l| input_level(l, nu, nf)).transpose()?,
            operating_point: f.operating_point.clone(),
        };
        frf.validate()?;
        Ok(frf)
    }

    /// Read an FRF file (`-`: standard input): `frfkit/frf@1` JSON, an FRF table when the
    /// name ends in `.csv` ([`crate::io::frf_table`]), or the datasets 58 of a universal file
    /// when it ends in `.uff` or `.unv` ([`crate::io::uff`]); errors name the file.
    ///
    /// # Errors
    /// When the file cannot be read, is neither `frfkit/frf@1` nor a valid table, or
    /// describes no valid FRF.
    pub fn read(path: &Path) -> Result<Frf> {
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("mat")) {
            return Err(Error::usage(format!(
                "{}: a .mat FRF is an export (frfkit convert G.json -o G.mat), not read back: give frfkit/frf@1 JSON or a .csv table",
                path.display()
            )));
        }
        let f = if is_table(path) {
            let bytes = crate::io::read_bytes(path)?;
            crate::io::frf_table::read_table(&path.display().to_string(), &bytes)?
        } else if is_universal_file(path) {
            let bytes = crate::io::read_bytes(path)?;
            crate::io::uff::read_uff(&path.display().to_string(), &bytes)?
        } else {
            Envelope::<FrfFile>::read(path)?.body
        };
        Frf::from_file(&f).map_err(|e| e.context(path.display()))
    }

    /// The FRF as a CSV table ([`crate::io::frf_table`]): `freq_hz`, then `re`, `im` (and `std`,
    /// `coherence` where present) per element, shortest round-trip digits.
    ///
    /// # Errors
    /// A name that cannot be a table column (see [`crate::io::frf_table::write_table`]).
    pub fn to_table(&self) -> Result<String> {
        crate::io::frf_table::write_table(&self.to_file())
    }
}

impl Frf {
    /// The FRF as a MATLAB MAT-file (level 5; [`crate::io::mat::write_frf_mat`]): `response`,
    /// `freq_hz`, `std`, `coherence`, `inputs`, `outputs`, for `frd` in one line.
    ///
    /// # Errors
    /// Names that are not ASCII, or an FRF too large for the format.
    pub fn to_mat(&self) -> Result<Vec<u8>> {
        crate::io::mat::write_frf_mat(&self.to_file())
    }
}

/// Whether `path` names an FRF table (`.csv`, any case) rather than `frfkit/frf@1` JSON.
pub fn is_table(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// Whether `path` names a universal file (`.uff`, `.unv`, any case) of datasets 58.
pub fn is_universal_file(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("uff") || e.eq_ignore_ascii_case("unv"))
}

/// The input level of a file, checked for shape.
fn input_level(l: &InputLevelFile, nu: usize, nf: usize) -> Result<InputLevel> {
    let basis = match l.basis.as_str() {
        "strongest" => LevelBasis::Strongest,
        "snr" => LevelBasis::Snr,
        other => {
            return Err(Error::data(format!("input_level.basis '{other}' is neither 'strongest' nor 'snr'")));
        }
    };
    let ok_levels = l.level_db.len() == nu && l.level_db.iter().all(|r| r.len() == nf);
    let ok_mask = l.weak.len() == nu && l.weak.iter().all(|r| r.len() == nf);
    if !(ok_levels && ok_mask) {
        return Err(Error::data(format!("input_level must be {nu} inputs × {nf} frequencies")));
    }
    Ok(InputLevel {
        basis,
        level_db: l.level_db.concat(),
        threshold_db: l.threshold_db,
        weak: l.weak.concat(),
    })
}
