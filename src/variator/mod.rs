//! Pushbelt CVT variator models (thesis chapter 2, §6.3, appendix E): the ideal belt geometry
//! ([`geometry`]), ratios and slip (eqs. 2.1–2.3), clamping forces from pressures (eqs. 2.4–2.5),
//! and the linearised CMM and Shafai transient models ([`transient`]).
//!
//! All quantities are SI (m, Pa, N, rad/s) except the pulley speeds in the centrifugal terms,
//! which are in rpm as in eqs. (2.4)–(2.5) (`f_c` in N/rpm²).

pub mod equilibrium;
mod experiment;
mod figures;
pub mod file;
pub mod fit;
pub mod geometry;
pub mod kappa;
pub mod simulate;
mod stage;
pub mod transient;

pub use experiment::{
    GivenPressure, VariatorExperiment, VariatorSimReport, VariatorSimRequest, simulate_experiment,
};
pub use stage::{
    EquilibriumRequest, RadiusSource, VariatorFitReport, VariatorFitRequest, fit as fit_models,
    kappa_from_equilibrium,
};

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Variator parameters (a documented JSON file, `frfkit/variator-params@1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Centre distance of the pulleys `a` \[m\].
    pub center_distance_m: f64,
    /// Belt length `L` (no elongation) \[m\].
    pub belt_length_m: f64,
    /// Pulley half-wedge angle `β` \[rad\].
    pub wedge_half_angle_rad: f64,
    /// Primary piston area `A_p` \[m²\].
    pub area_primary_m2: f64,
    /// Secondary piston area `A_s` \[m²\].
    pub area_secondary_m2: f64,
    /// Primary centrifugal coefficient `f_c,p` [N/rpm²].
    pub centrifugal_primary: f64,
    /// Secondary centrifugal coefficient `f_c,s` [N/rpm²].
    pub centrifugal_secondary: f64,
    /// Spring constant `C_spring` \[N/m\].
    pub spring_constant_n_per_m: f64,
    /// Spring preload in the lowest ratio `F_spring,0` \[N\].
    pub spring_preload_n: f64,
    /// Largest secondary running radius `R_s,max` \[m\] (lowest ratio).
    pub rs_max_m: f64,
    /// Smallest secondary running radius `R_s,min` \[m\] (`x_s = 0` there).
    pub rs_min_m: f64,
}

impl Params {
    /// Check signs and that the geometry closes.
    ///
    /// # Errors
    /// A parameter that is not positive (or non-negative where zero is allowed), a wedge angle
    /// outside (0, π/2), radii not ordered.
    pub fn validate(&self) -> Result<()> {
        let pos = [
            ("center_distance_m", self.center_distance_m),
            ("belt_length_m", self.belt_length_m),
            ("area_primary_m2", self.area_primary_m2),
            ("area_secondary_m2", self.area_secondary_m2),
            ("rs_max_m", self.rs_max_m),
            ("rs_min_m", self.rs_min_m),
        ];
        for (name, v) in pos {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::data(format!("variator parameter {name} = {v} must be positive")));
            }
        }
        for (name, v) in [
            ("centrifugal_primary", self.centrifugal_primary),
            ("centrifugal_secondary", self.centrifugal_secondary),
            ("spring_constant_n_per_m", self.spring_constant_n_per_m),
            ("spring_preload_n", self.spring_preload_n),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::data(format!("variator parameter {name} = {v} must be non-negative")));
            }
        }
        let b = self.wedge_half_angle_rad;
        if !(b > 0.0 && b < std::f64::consts::FRAC_PI_2) {
            return Err(Error::data(format!("wedge_half_angle_rad = {b} must lie in (0, π/2)")));
        }
        if self.rs_min_m >= self.rs_max_m {
            return Err(Error::data("rs_min_m must be below rs_max_m"));
        }
        if self.belt_length_m <= 2.0 * self.center_distance_m {
            return Err(Error::data(
                "the belt is shorter than twice the centre distance: it cannot wrap both pulleys",
            ));
        }
        Ok(())
    }

    /// Primary clamping force, eq. (2.4): `F_p = A_p p_p + f_c,p N_p²`.
    pub fn primary_force(&self, pp_pa: f64, np_rpm: f64) -> f64 {
        self.area_primary_m2 * pp_pa + self.centrifugal_primary * np_rpm * np_rpm
    }

    /// Secondary clamping force, eq. (2.5):
    /// `F_s = A_s p_s + f_c,s N_s² + C_spring (R_s,max − R_s) + F_spring,0`.
    pub fn secondary_force(&self, ps_pa: f64, ns_rpm: f64, rs_m: f64) -> f64 {
        self.area_secondary_m2 * ps_pa
            + self.centrifugal_secondary * ns_rpm * ns_rpm
            + self.spring_constant_n_per_m * (self.rs_max_m - rs_m)
            + self.spring_preload_n
    }

    /// Linearisation of eq. (2.4): `δF_p = A_p δp_p + 2 f_c,p N_p δN_p`, as `(∂/∂p_p, ∂/∂N_p)`.
    pub fn primary_force_gradient(&self, np_rpm: f64) -> (f64, f64) {
        (self.area_primary_m2, 2.0 * self.centrifugal_primary * np_rpm)
    }

    /// Linearisation of eq. (2.5): `(∂/∂p_s, ∂/∂N_s, ∂/∂R_s) = (A_s, 2 f_c,s N_s, −C_spring)`.
    pub fn secondary_force_gradient(&self, ns_rpm: f64) -> (f64, f64, f64) {
        (self.area_secondary_m2, 2.0 * self.centrifugal_secondary * ns_rpm, -self.spring_constant_n_per_m)
    }
}

/// Geometric ratio, eq. (2.1): `r_g = R_p/R_s`.
pub fn geometric_ratio(rp: f64, rs: f64) -> f64 {
    rp / rs
}

/// Speed ratio, eq. (2.2): `r_s = ω_s/ω_p`.
pub fn speed_ratio(omega_p: f64, omega_s: f64) -> f64 {
    omega_s / omega_p
}

/// Relative slip, eq. (2.3): `ν = 1 − r_s/r_g`.
pub fn slip(rs: f64, rg: f64) -> f64 {
    1.0 - rs / rg
}

/// The synthetic thrust-ratio curve of the demo and the tests (not measured data):
/// `ln κ = 0.3 tanh(5 ln r_s) + 0.2 ln r_s`, steepest at `r_s = 1` as in Figure 6.3, with its
/// analytic slope `∂ln κ/∂r_s = (1.5 (1 − tanh²(5 ln r_s)) + 0.2)/r_s`.
pub mod reference_curve {
    use super::kappa::KappaCurve;

    /// `ln κ(r_s)`.
    pub fn ln_kappa(r: f64) -> f64 {
        0.3 * (5.0 * r.ln()).tanh() + 0.2 * r.ln()
    }
    /// `∂ln κ/∂r_s`.
    pub fn dln_kappa(r: f64) -> f64 {
        let t = (5.0 * r.ln()).tanh();
        (1.5 * (1.0 - t * t) + 0.2) / r
    }
    /// The exact curve tabulated at `n ≥ 2` equally spaced ratios on `[lo, hi]` (no smoothing).
    pub fn table(lo: f64, hi: f64, n: usize) -> KappaCurve {
        let n = n.max(2);
        let rs: Vec<f64> = (0..n).map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64).collect();
        KappaCurve {
            ln_kappa: rs.iter().map(|&r| ln_kappa(r)).collect(),
            dln_kappa: rs.iter().map(|&r| dln_kappa(r)).collect(),
            rs,
            half_width: None,
            bandwidth: None,
            dln_kappa_std: None,
        }
    }
}
