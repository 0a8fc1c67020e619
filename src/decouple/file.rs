//! `frfkit/decoupling@1`: the result format of [`super`] — the chosen compensators, every
//! method's scores and the interaction measures per FRF and line.

use crate::io::envelope::Body;
use serde::{Deserialize, Serialize};

/// Schema tag of the decoupling file.
pub const DECOUPLING_SCHEMA: &str = "frfkit/decoupling@1";

/// The body of `frfkit/decoupling@1`: the chosen static compensators, every method's scores, and the
/// interaction measures per FRF and line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecouplingFile {
    /// Method of `tu`, `ty`.
    pub method: super::Method,
    /// Plant input names (the columns of `tu`'s rows act on these).
    pub inputs: Vec<String>,
    /// Plant output names.
    pub outputs: Vec<String>,
    /// Pre-compensator `T_u` (rows): `u = T_u u_T`.
    pub tu: Vec<Vec<f64>>,
    /// Post-compensator `T_y` (rows): `y_T = T_y y`, `G_d = T_y G T_u`.
    pub ty: Vec<Vec<f64>>,
    /// The lines in Hz.
    pub freq_hz: Vec<f64>,
    /// `W(ω)` at the lines.
    pub weight: Vec<f64>,
    /// Every method, best eq. (5.9) criterion first.
    pub ranking: Vec<super::MethodResult>,
    /// Methods that could not be computed, with the reason.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub failed: Vec<String>,
    /// Per FRF: the interaction measures before and after decoupling.
    pub frfs: Vec<DecouplingFrf>,
    /// With a controller: `| |S_d(1,1)| − |S(1,1)| | / |S(1,1)|` per FRF and line (Figure 5.4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity: Option<SensitivityComparison>,
}

/// Interaction measures of one FRF, one value per line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DecouplingFrf {
    /// The FRF file.
    pub file: String,
    /// The decoupled FRF written for it.
    pub decoupled: String,
    /// µ-interaction of G.
    pub mu_before: Vec<f64>,
    /// µ-interaction of `G_d` (exact for 2 × 2, else the upper bound).
    pub mu_after: Vec<f64>,
    /// n > 2: the lower bound of µ of `G_d`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mu_after_lower: Option<Vec<f64>>,
    /// One-way interaction `max_{i≠j}|E_ij|` of G.
    pub one_way_before: Vec<f64>,
    /// The same of `G_d`.
    pub one_way_after: Vec<f64>,
    /// `σ̄(G)/σ(G)`.
    pub condition: Vec<f64>,
    /// RGA of G, real part `[i][j][line]`.
    pub rga_re: Vec<Vec<Vec<f64>>>,
    /// Imaginary part.
    pub rga_im: Vec<Vec<Vec<f64>>>,
}

/// Eqs. (5.7)–(5.8) compared.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivityComparison {
    /// The controller model file.
    pub controller: String,
    /// `[frf][line]`.
    pub s11_relative_error: Vec<Vec<f64>>,
}

impl Body for DecouplingFile {
    const SCHEMA: &'static str = DECOUPLING_SCHEMA;
}
