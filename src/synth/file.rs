//! The `synthesis` block of a controller file written by `hinf` (docs/formats.md,
//! `docs/schema/model@1.json`): every headline number of the design as a number, so that a
//! script or a CI check reads γ without parsing the description.

use serde::{Deserialize, Serialize};

/// The criterion of the design on one measured FRF.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OnFrfFile {
    /// The FRF file as given.
    pub frf: String,
    /// Largest `σ̄` of the weighted closed loop over the FRF's lines (a lower bound of the
    /// criterion on the plant at that operating point).
    pub peak: f64,
    /// Frequency of the peak \[Hz\].
    pub f_hz: f64,
}

impl SynthesisFile {
    /// The headline numbers (docs/cli.md, `hinf`): `gamma`, `gamma_lower` (the bracket's lower
    /// end), `achieved`, `steps`, `full_order`, `order`, `truncation_bound` (when reduced) and
    /// per measured FRF `on_frf.{FILE}.peak` and `.f_hz`.
    pub fn values(&self) -> crate::stage::Values {
        let mut v = crate::stage::Values::new();
        v.insert("gamma".into(), self.gamma.into());
        v.insert("gamma_lower".into(), self.gamma_bracket[0].into());
        v.insert("achieved".into(), self.achieved.into());
        v.insert("steps".into(), self.steps.into());
        v.insert("full_order".into(), self.full_order.into());
        v.insert("order".into(), self.order.into());
        if let Some(b) = self.truncation_bound {
            v.insert("truncation_bound".into(), b.into());
        }
        for o in &self.on_frfs {
            v.insert(format!("on_frf.{}.peak", o.frf), o.peak.into());
            v.insert(format!("on_frf.{}.f_hz", o.frf), o.f_hz.into());
        }
        v
    }
}

/// How the controller was synthesised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SynthesisFile {
    /// `mixed-sensitivity`, `four-block` or `loop-shaping` (Glover–McFarlane).
    pub problem: String,
    /// γ the controller was computed at (H∞ problems: the upper end of the bisection bracket;
    /// loop shaping: `factor·γ_min`).
    pub gamma: f64,
    /// `[largest γ proved infeasible, γ]` for the H∞ problems (γ_opt lies in it), `[γ_min, γ]`
    /// for loop shaping.
    pub gamma_bracket: [f64; 2],
    /// `‖T_zw‖∞` reached by the full-order controller (H∞ problems), or the achieved stability
    /// margin `ε = b(G_s, K_s)` (loop shaping).
    pub achieved: f64,
    /// Relative tolerance of the γ bisection.
    pub tolerance: f64,
    /// Bisection steps taken (0 for loop shaping).
    pub steps: usize,
    /// States of the controller as synthesised.
    pub full_order: usize,
    /// States of the controller written (after `order` reduction, when asked for).
    pub order: usize,
    /// `‖K − K_r‖∞ ≤ truncation_bound` (2Σσ of the dropped Hankel values) when the controller
    /// was reduced; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truncation_bound: Option<f64>,
    /// The criterion with the controller on each measured FRF given.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub on_frfs: Vec<OnFrfFile>,
}
