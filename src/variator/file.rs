//! The formats of the variator models: physical parameters (`frfkit/variator-params@1`), the
//! thrust-ratio curve (`frfkit/kappa@1`) and the fitted CMM and Shafai models
//! (`frfkit/variator@1`).

use crate::error::{Error, Result};
use crate::io::envelope::{Body, Envelope, schema_of};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Schema tag of the variator parameter file.
pub const VARIATOR_PARAMS_SCHEMA: &str = "frfkit/variator-params@1";

/// The body of `frfkit/variator-params@1`: the physical parameters of a pushbelt variator (SI units; speeds
/// in the centrifugal coefficients in rpm, as in eqs. 2.4–2.5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariatorParamsFile {
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The parameters.
    pub params: super::Params,
}

impl VariatorParamsFile {
    /// Read and validate.
    ///
    /// # Errors
    /// A file that cannot be read, is not `frfkit/variator-params@1`, or holds invalid parameters
    /// ([`super::Params::validate`]).
    pub fn read(path: &Path) -> Result<super::Params> {
        let f = Envelope::<VariatorParamsFile>::read(path)?.body;
        f.params.validate().map_err(|e| e.context(path.display()))?;
        Ok(f.params)
    }
}

/// Schema tag of the thrust-ratio curve file.
pub const KAPPA_SCHEMA: &str = "frfkit/kappa@1";
/// Schema tag of the variator model file written by `variator-fit`.
pub const VARIATOR_SCHEMA: &str = "frfkit/variator@1";

/// One averaged steady segment of an equilibrium experiment (thesis §6.3.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EquilibriumPoint {
    /// First and last data row averaged (1-based, inclusive).
    pub rows: [usize; 2],
    /// Mean primary pressure \[Pa\].
    pub pp: f64,
    /// Mean secondary pressure \[Pa\].
    pub ps: f64,
    /// Mean primary speed \[rpm\].
    pub np: f64,
    /// Mean secondary speed \[rpm\].
    pub ns: f64,
    /// `r_s = N_s/N_p`.
    pub rs: f64,
    /// `F_p` \[N\], eq. (2.4).
    pub fp: f64,
    /// `F_s` \[N\], eq. (2.5).
    pub fs: f64,
    /// `κ = F_p/F_s`.
    pub kappa: f64,
}

impl EquilibriumPoint {
    /// From a detected segment.
    pub fn of(s: &super::equilibrium::Segment) -> EquilibriumPoint {
        EquilibriumPoint {
            rows: [s.range.0 + 1, s.range.1],
            pp: s.pp,
            ps: s.ps,
            np: s.np,
            ns: s.ns,
            rs: s.rs,
            fp: s.fp,
            fs: s.fs,
            kappa: s.kappa,
        }
    }
}

/// The body of `frfkit/kappa@1`: a thrust-ratio curve `κ(r_s)` (smoothed from equilibrium points, or an
/// exact table), with the points it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KappaFile {
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The curve.
    pub curve: super::kappa::KappaCurve,
    /// The equilibrium points (when fitted from an experiment).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub points: Vec<EquilibriumPoint>,
}

impl KappaFile {
    /// Check the curve: two or more increasing ratios, finite values, equal lengths.
    ///
    /// # Errors
    /// Fewer than two points, arrays of unequal length, non-positive or non-increasing ratios,
    /// non-finite values.
    pub fn validate(&self) -> Result<()> {
        let c = &self.curve;
        let n = c.rs.len();
        if n < 2 || c.ln_kappa.len() != n || c.dln_kappa.len() != n {
            return Err(Error::data(
                "the κ curve needs two or more points and equally long rs, ln_kappa, dln_kappa",
            ));
        }
        if let Some(k) = (0..n).find(|&k| {
            !(c.rs[k].is_finite() && c.rs[k] > 0.0 && c.ln_kappa[k].is_finite() && c.dln_kappa[k].is_finite())
                || (k > 0 && c.rs[k] <= c.rs[k - 1])
        }) {
            return Err(Error::data(format!(
                "κ curve point {}: r_s must be positive and increasing, values finite",
                k + 1
            )));
        }
        Ok(())
    }

    /// Read a curve from a `frfkit/kappa@1` file or the `kappa` of a `frfkit/variator@1` file.
    ///
    /// # Errors
    /// A file that cannot be read, is neither `frfkit/kappa@1` nor `frfkit/variator@1`, or holds an
    /// invalid curve ([`KappaFile::validate`]).
    pub fn read_curve(path: &Path) -> Result<super::kappa::KappaCurve> {
        let bytes = crate::io::read_bytes(path)?;
        let f: KappaFile = if schema_of(&bytes).as_deref() == Some(VARIATOR_SCHEMA) {
            let v = Envelope::<VariatorFile>::parse(&bytes).map_err(|e| e.context(path.display()))?;
            v.body.kappa.body
        } else {
            Envelope::<KappaFile>::parse(&bytes).map_err(|e| e.context(path.display()))?.body
        };
        f.validate().map_err(|e| e.context(path.display()))?;
        Ok(f.curve)
    }
}

/// The error of a model prediction on one FRF element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ElementErrorEntry {
    /// Input (FRF name).
    pub input: String,
    /// Output (FRF name).
    pub output: String,
    /// `true` for the element the parameter was fitted on.
    pub fitted: bool,
    /// RMS of `|ln(H_model/H)|` over the lines.
    pub rms_log_error: f64,
    /// RMS magnitude error \[dB\].
    pub mag_db_rms: f64,
    /// RMS phase error \[deg\].
    pub phase_deg_rms: f64,
}

/// A model fitted at one operating point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariatorPoint {
    /// The FRF file.
    pub file: String,
    /// Speed ratio.
    pub rs: f64,
    /// Secondary clamping force \[N\].
    pub fs_n: f64,
    /// Primary clamping force `κ(r_s) F_s` \[N\].
    pub fp_n: f64,
    /// Primary angular velocity \[rad/s\].
    pub omega_p: f64,
    /// `ln κ` and `∂ln κ/∂r_s` from the curve.
    pub ln_kappa: f64,
    /// Slope.
    pub dln_kappa: f64,
    /// σ_CMM (CMM) or c_r \[N·s/m\] (Shafai).
    pub value: f64,
    /// The model's pole \[Hz\].
    pub pole_hz: f64,
    /// Error of every element.
    pub errors: Vec<ElementErrorEntry>,
}

/// CMM results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CmmResult {
    /// σ_CMM fitted per operating point.
    pub points: Vec<VariatorPoint>,
    /// `σ_CMM(r_s)`: `[r_s, σ]`, increasing `r_s` (Figure 6.7a).
    pub sigma_vs_rs: Vec<[f64; 2]>,
    /// `σ_CMM(F_s)`: `[F_s, σ]`, increasing `F_s` (Figure 6.7b).
    pub sigma_vs_fs: Vec<[f64; 2]>,
}

/// Shafai results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShafaiResult {
    /// The single damping constant of every operating point \[N·s/m\].
    pub cr: f64,
    /// The moving-pulley mass used \[kg\] (0: the mass term dropped).
    pub mass_kg: f64,
    /// Its errors per operating point (`value` = `cr`).
    pub points: Vec<VariatorPoint>,
    /// The damping each point alone would take: `[r_s, c_r]`.
    pub cr_per_point: Vec<[f64; 2]>,
    /// Operating point (r_s) with the worst fitted-element error.
    pub worst_rs: f64,
}

/// The body of `frfkit/variator@1`: CMM and Shafai models fitted to variator FRFs (`variator-fit`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VariatorFile {
    /// The parameters used.
    pub params: super::Params,
    /// The thrust-ratio curve used (fitted here or read), as a `frfkit/kappa@1` document.
    pub kappa: Envelope<KappaFile>,
    /// What the FRFs' inputs are.
    pub inputs: super::fit::Inputs,
    /// Element the parameters were fitted on: `[input, output]` names.
    pub fitted_element: [String; 2],
    /// CMM.
    pub cmm: CmmResult,
    /// Shafai.
    pub shafai: ShafaiResult,
}

impl Body for VariatorParamsFile {
    const SCHEMA: &'static str = VARIATOR_PARAMS_SCHEMA;
}

impl Body for KappaFile {
    const SCHEMA: &'static str = KAPPA_SCHEMA;
}

impl Body for VariatorFile {
    const SCHEMA: &'static str = VARIATOR_SCHEMA;
}
