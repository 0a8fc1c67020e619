//! [`Frf`] in and out of its interchange format `frfkit/frf@1` ([`crate::io::frf_file`]).

use super::{Confidence, Frf};
use crate::C64;
use crate::error::{Error, Result};
use crate::io::envelope::{Envelope, Provenance};
use crate::io::frf_file::{ConfidenceFile, FrfFile};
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
            operating_point: f.operating_point.clone(),
        };
        frf.validate()?;
        Ok(frf)
    }

    /// Read an FRF file (`-`: standard input); errors name the file.
    ///
    /// # Errors
    /// When the file cannot be read, is not `frfkit/frf@1`, or describes no valid FRF.
    pub fn read(path: &Path) -> Result<Frf> {
        let f = Envelope::<FrfFile>::read(path)?;
        Frf::from_file(&f.body).map_err(|e| e.context(path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frf_round_trips_exactly() {
        let mut frf = Frf::new(
            vec!["u1".into(), "u2".into()],
            vec!["y1".into()],
            vec![0.1, 0.2, 1.0 / 3.0],
            (0..6).map(|i| C64::new(1.0 / (i as f64 + 0.7), -(i as f64).sqrt())).collect(),
        )
        .unwrap();
        frf.std = Some((0..6).map(|i| 0.1 * i as f64).collect());
        frf.confidence = Some(Confidence { p: 0.95, radius: (0..6).map(|i| 0.3 * i as f64).collect() });
        frf.operating_point.insert("rs".into(), 1.25);
        let text = frf.to_envelope(Provenance::new(vec![], vec![])).to_json().unwrap();
        let back = Envelope::<FrfFile>::parse(text.as_bytes()).unwrap();
        assert_eq!(Frf::from_file(&back.body).unwrap(), frf);
        assert_eq!(frf.at(0, 1, 2), frf.response[5]);
    }
}
