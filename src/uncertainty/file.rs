//! The result formats of [`super`]: the uncertainty model (`frfkit/uncertainty@1`) and a
//! robust-stability check (`frfkit/robust-check@1`).

use crate::C64;
use crate::error::{Error, Result};
use crate::io::envelope::{Body, Envelope};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What the nominal of an uncertainty model is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NominalKind {
    /// A measured or modelled FRF file.
    Frf,
    /// A model file evaluated at the lines.
    Model,
    /// Element-wise centres of the minimal enclosing circles of the set.
    Center,
}

impl NominalKind {
    /// Name in files and messages.
    pub fn name(self) -> &'static str {
        match self {
            NominalKind::Frf => "frf",
            NominalKind::Model => "model",
            NominalKind::Center => "center",
        }
    }
}

/// Which radius the bounds of an uncertainty model cover.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoundOn {
    /// The radius of the set as measured.
    Raw,
    /// The radius without what the FRFs' noise explains.
    NoiseCorrected,
}

/// Schema tag of the uncertainty file.
pub const UNCERTAINTY_SCHEMA: &str = "frfkit/uncertainty@1";
/// Schema tag of a robust-stability check.
pub const ROBUST_CHECK_SCHEMA: &str = "frfkit/robust-check@1";

/// Where the nominal came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NominalSource {
    /// What the nominal is.
    pub kind: NominalKind,
    /// The file, for `frf` and `model`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
}

/// The radii after removing what measurement noise explains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseCorrection {
    /// Confidence level of the noise discs.
    pub p: f64,
    /// σ̄ radius per line.
    pub radius: Vec<f64>,
    /// Element-wise radii `[o][i][line]`.
    pub elementwise_radius: super::ElementRadii,
}

/// The given nominal compared with the centre nominal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GivenNominal {
    /// The given nominal file.
    pub file: String,
    /// Its σ̄ radius per line.
    pub radius: Vec<f64>,
    /// Its static bound.
    pub static_bound: f64,
    /// `100·(1 − static bound(center)/static bound(given))`: conservatism removed by the centre.
    pub static_reduction_pct: f64,
    /// The same as the mean over lines of the radius ratio.
    pub mean_reduction_pct: f64,
}

/// The body of `frfkit/uncertainty@1`: a nominal, the covering radii of a set of FRFs and their bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// Perturbation structure.
    pub structure: super::Structure,
    /// Plant input names.
    pub inputs: Vec<String>,
    /// Plant output names.
    pub outputs: Vec<String>,
    /// The lines in Hz.
    pub freq_hz: Vec<f64>,
    /// Where the nominal came from.
    pub nominal: NominalSource,
    /// Nominal response, real part `[o][i][line]`.
    pub nominal_re: Vec<Vec<Vec<f64>>>,
    /// Imaginary part.
    pub nominal_im: Vec<Vec<Vec<f64>>>,
    /// The FRFs of the set.
    pub set: Vec<String>,
    /// σ̄ (SISO: |·|) covering radius per line.
    pub radius: Vec<f64>,
    /// Index into `set` of the FRF that sets the radius, per line.
    pub worst_frf: Vec<usize>,
    /// Element-wise radii `[o][i][line]`.
    pub elementwise_radius: super::ElementRadii,
    /// With std in the set and a noise confidence level: the corrected radii.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseCorrection>,
    /// With the centre nominal and a given nominal: the comparison.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub given_nominal: Option<GivenNominal>,
    /// Which radius the bounds cover.
    pub bound_on: BoundOn,
    /// `max` of that radius over the lines (Figure 4.15's final γ).
    pub static_bound: f64,
    /// The rational overbound.
    pub weight: super::weight::WeightFit,
}

impl Model {
    /// The nominal response per line.
    ///
    /// # Errors
    /// A nominal or radius that does not match the channels and lines.
    pub fn nominal_matrices(&self) -> Result<Vec<DMatrix<C64>>> {
        let (ny, nu, nf) = (self.outputs.len(), self.inputs.len(), self.freq_hz.len());
        let ok = |m: &Vec<Vec<Vec<f64>>>| {
            m.len() == ny && m.iter().all(|r| r.len() == nu && r.iter().all(|c| c.len() == nf))
        };
        if !ok(&self.nominal_re) || !ok(&self.nominal_im) || self.radius.len() != nf {
            return Err(Error::data(format!(
                "the nominal or radius does not match {ny} outputs × {nu} inputs × {nf} lines"
            )));
        }
        Ok((0..nf)
            .map(|l| {
                DMatrix::from_fn(ny, nu, |o, i| C64::new(self.nominal_re[o][i][l], self.nominal_im[o][i][l]))
            })
            .collect())
    }

    /// The radius the bounds cover.
    pub fn bounded_radius(&self) -> &[f64] {
        match &self.noise {
            Some(n) if self.bound_on == BoundOn::NoiseCorrected => &n.radius,
            _ => &self.radius,
        }
    }

    /// Every radius and bound finite and non-negative, one radius per line.
    fn check_radii(&self) -> Result<()> {
        let nf = self.freq_hz.len();
        let mut lists: Vec<(&str, &[f64])> = vec![("radius", &self.radius)];
        let flat = |e: &super::ElementRadii| e.iter().flatten().flatten().copied().collect::<Vec<f64>>();
        let element = flat(&self.elementwise_radius);
        lists.push(("elementwise_radius", &element));
        let noise = self.noise.as_ref().map(|n| (n.radius.clone(), flat(&n.elementwise_radius)));
        if let Some((r, e)) = &noise {
            lists.push(("noise.radius", r));
            lists.push(("noise.elementwise_radius", e));
        }
        if let Some(g) = &self.given_nominal {
            lists.push(("given_nominal.radius", &g.radius));
        }
        let bound = [self.static_bound];
        lists.push(("static_bound", &bound));
        for (name, v) in lists {
            if let Some(x) = v.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
                return Err(Error::data(format!("{name} must be finite and non-negative, found {x}")));
            }
        }
        if self.radius.len() != nf {
            return Err(Error::data(format!("radius has {} values for {nf} lines", self.radius.len())));
        }
        // the weight is a stable, minimum-phase overbound: corners in the open left half plane
        let w = &self.weight.weight;
        if !(w.gain.is_finite() && w.gain >= 0.0) {
            return Err(Error::data(format!(
                "weight.gain must be finite and non-negative, found {}",
                w.gain
            )));
        }
        for (name, corners) in [("weight.poles_hz", &w.poles_hz), ("weight.zeros_hz", &w.zeros_hz)] {
            if let Some(f) = corners.iter().find(|f| !(f.is_finite() && **f > 0.0)) {
                return Err(Error::data(format!(
                    "{name} must be positive corner frequencies (a stable, minimum-phase weight), found {f}"
                )));
            }
        }
        Ok(())
    }

    /// Read and check.
    ///
    /// # Errors
    /// A file that cannot be read, is not `frfkit/uncertainty@1`, or whose arrays do not match
    /// ([`Model::nominal_matrices`]).
    pub fn read(path: &Path) -> Result<Model> {
        let f = Envelope::<Model>::read(path)?.body;
        f.nominal_matrices().map_err(|e| e.context(path.display()))?;
        f.check_radii().map_err(|e| e.context(path.display()))?;
        Ok(f)
    }
}

/// Robust stability of one controller against one uncertainty model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustCheck {
    /// The uncertainty file.
    pub uncertainty: String,
    /// Structure and its test, e.g. `‖w T‖∞`.
    pub structure: super::Structure,
    /// The test.
    pub test: String,
    /// With the radius at the lines as the weight.
    pub lines: super::RobustPeak,
    /// With the static bound.
    pub static_bound: super::RobustPeak,
    /// With the rational weight.
    pub weight: super::RobustPeak,
}

/// The body of `frfkit/robust-check@1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustCheckFile {
    /// The controller file.
    pub controller: String,
    /// The check.
    pub check: RobustCheck,
}

impl Body for Model {
    const SCHEMA: &'static str = UNCERTAINTY_SCHEMA;
}

impl Body for RobustCheckFile {
    const SCHEMA: &'static str = ROBUST_CHECK_SCHEMA;
}
