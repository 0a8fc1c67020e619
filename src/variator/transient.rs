//! Linearised transient variator models around an equilibrium (thesis §6.3.3, appendix E).
//!
//! **CMM** (Carbone, Mangialardi & Mantriota 2005; eq. 6.1): `ṙ_s = σ ω_p (ln(F_p/F_s) − ln κ(r_s))`.
//! At `(r̄_s, F̄_p, F̄_s)` with `F̄_p/F̄_s = κ(r̄_s)`: `A = −σ ω_p ∂ln κ/∂r_s` (eq. 6.6),
//! `B_s = −σ ω_p/F̄_s` (eq. 6.7), `B_p = σ ω_p/F̄_p`.
//!
//! **Shafai** (Shafai et al. 1995; eq. E.1 without the mass term): `c_r ẋ_p = F_p − κ(r_s) F_s`.
//! With no slip (`r_s = r_g`) `ẋ_p = (∂x_p/∂r_s) ṙ_s`, `∂x_p/∂r_s = 2 tan β ∂R_p/∂r_g`, so
//! `A = −F̄_s κ ∂ln κ/∂r_s / (c_r ∂x_p/∂r_s)`, `B_p = 1/(c_r ∂x_p/∂r_s)`, `B_s = −κ/(c_r ∂x_p/∂r_s)`.
//!
//! Both have the state `δr_s`, inputs `[δF_p, δF_s]` and outputs `[δx_s, δr_s]` with
//! `δx_s = 2 tan β (∂R_s/∂r_s) δr_s` (eqs. 6.2–6.3; `∂R_s/∂r_s` from the rigid-belt geometry, no
//! slip). [`pressure_inputs`] turns them into models from `[δp_p, δp_s]` through eqs. (2.4)–(2.5),
//! where the spring and the centrifugal term of `F_s` feed back the ratio:
//! `δF_s = A_s δp_s + (2 f_c,s N̄_s N̄_p − C_spring ∂R_s/∂r_s) δr_s` at constant primary speed.

use super::{Params, geometry};
use crate::error::{Error, Result};
use crate::lti::{Domain, StateSpace};
use nalgebra::DMatrix;

/// An equilibrium of the variator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OperatingPoint {
    /// Speed ratio `r̄_s` (= geometric ratio, no slip).
    pub rs: f64,
    /// Secondary clamping force `F̄_s` \[N\].
    pub fs_n: f64,
    /// Primary angular velocity `ω_p` \[rad/s\].
    pub omega_p: f64,
    /// `ln κ(r̄_s)`: the equilibrium thrust ratio, `F̄_p = κ F̄_s`.
    pub ln_kappa: f64,
    /// `∂ln κ/∂r_s` at `r̄_s`.
    pub dln_kappa: f64,
}

impl OperatingPoint {
    fn check(&self) -> Result<()> {
        if !(self.rs > 0.0 && self.fs_n > 0.0 && self.omega_p > 0.0) {
            return Err(Error::data(format!(
                "operating point rs = {}, Fs = {} N, ωp = {} rad/s: all must be positive",
                self.rs, self.fs_n, self.omega_p
            )));
        }
        if !(self.ln_kappa.is_finite() && self.dln_kappa.is_finite()) {
            return Err(Error::data("the κ curve gives a non-finite value at the operating point"));
        }
        Ok(())
    }
    /// `F̄_p = κ F̄_s`.
    pub fn fp_n(&self) -> f64 {
        self.ln_kappa.exp() * self.fs_n
    }
}

fn model(p: &Params, a: f64, bp: f64, bs: f64, rs: f64) -> Result<StateSpace> {
    let dxs = 2.0 * p.wedge_half_angle_rad.tan() * geometry::drs_drg(p, rs)?;
    StateSpace::new(
        DMatrix::from_element(1, 1, a),
        DMatrix::from_row_slice(1, 2, &[bp, bs]),
        DMatrix::from_column_slice(2, 1, &[dxs, 1.0]),
        DMatrix::zeros(2, 2),
        Domain::Continuous,
        vec!["dFp".into(), "dFs".into()],
        vec!["dxs".into(), "drs".into()],
    )
}

/// The linearised CMM model with `σ_CMM = sigma` (module doc).
///
/// # Errors
/// A non-positive σ_CMM, or an operating point without a belt geometry.
pub fn cmm(p: &Params, op: &OperatingPoint, sigma: f64) -> Result<StateSpace> {
    op.check()?;
    if !(sigma.is_finite() && sigma > 0.0) {
        return Err(Error::usage(format!("σ_CMM = {sigma} must be positive")));
    }
    let k = sigma * op.omega_p;
    model(p, -k * op.dln_kappa, k / op.fp_n(), -k / op.fs_n, op.rs)
}

/// The linearised Shafai model with damping `cr` \[N·s/m\] (module doc).
///
/// # Errors
/// A non-positive damping, or an operating point without a belt geometry.
pub fn shafai(p: &Params, op: &OperatingPoint, cr: f64) -> Result<StateSpace> {
    op.check()?;
    if !(cr.is_finite() && cr > 0.0) {
        return Err(Error::usage(format!("Shafai damping c_r = {cr} must be positive")));
    }
    let (_, rs_m) = geometry::radii(p, op.rs)?;
    let drp = rs_m + op.rs * geometry::drs_drg(p, op.rs)?;
    let dxp = 2.0 * p.wedge_half_angle_rad.tan() * drp;
    let kappa = op.ln_kappa.exp();
    let c = cr * dxp;
    model(p, -op.fs_n * kappa * op.dln_kappa / c, 1.0 / c, -kappa / c, op.rs)
}

/// The linearised Shafai model with the moving-pulley mass `mr` \[kg\] kept (eq. E.1 in full):
/// `m_r ẍ_p + c_r ẋ_p = F_p − κ F_s` with `ẋ_p = x_p' ṙ_s`, `ẍ_p = x_p' r̈_s + x_p'' ṙ_s²` (the
/// last term vanishes at an equilibrium), so with states `[δr_s, δṙ_s]`:
/// `m_r x_p' δr̈_s + c_r x_p' δṙ_s + F̄_s κ ∂ln κ/∂r_s δr_s = δF_p − κ δF_s`. `mr = 0` gives
/// [`shafai`].
///
/// # Errors
/// A negative mass or a non-positive damping, or an operating point without a belt geometry.
pub fn shafai_with_mass(p: &Params, op: &OperatingPoint, cr: f64, mr: f64) -> Result<StateSpace> {
    if !(mr.is_finite() && mr >= 0.0) {
        return Err(Error::usage(format!("Shafai mass m_r = {mr} must be non-negative")));
    }
    if mr == 0.0 {
        return shafai(p, op, cr);
    }
    op.check()?;
    if !(cr.is_finite() && cr > 0.0) {
        return Err(Error::usage(format!("Shafai damping c_r = {cr} must be positive")));
    }
    let (_, rs_m) = geometry::radii(p, op.rs)?;
    let dxp = 2.0 * p.wedge_half_angle_rad.tan() * (rs_m + op.rs * geometry::drs_drg(p, op.rs)?);
    let dxs = 2.0 * p.wedge_half_angle_rad.tan() * geometry::drs_drg(p, op.rs)?;
    let kappa = op.ln_kappa.exp();
    let m = mr * dxp;
    StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -op.fs_n * kappa * op.dln_kappa / m, -cr / mr]),
        DMatrix::from_row_slice(2, 2, &[0.0, 0.0, 1.0 / m, -kappa / m]),
        DMatrix::from_row_slice(2, 2, &[dxs, 0.0, 1.0, 0.0]),
        DMatrix::zeros(2, 2),
        Domain::Continuous,
        vec!["dFp".into(), "dFs".into()],
        vec!["dxs".into(), "drs".into()],
    )
}

/// The model from pressures `[δp_p, δp_s]` \[Pa\] at primary speed `np_rpm` (module doc).
///
/// # Errors
/// A force model of the wrong shape, or a ratio without a belt geometry.
pub fn pressure_inputs(p: &Params, force_model: &StateSpace, rs: f64, np_rpm: f64) -> Result<StateSpace> {
    // δF = [A_p δp_p, A_s δp_s + feedback·δr_s] and δr_s = C[1]·x: B·δF adds B[:,1]·feedback·C[1]
    let ns = rs * np_rpm;
    let drs = geometry::drs_drg(p, rs)?;
    let feedback = 2.0 * p.centrifugal_secondary * ns * np_rpm - p.spring_constant_n_per_m * drs;
    let mut m = force_model.clone();
    let (bs, crow) = (force_model.b.column(1).clone_owned(), force_model.c.row(1).clone_owned());
    m.a += bs * crow * feedback;
    m.b.column_mut(0).scale_mut(p.area_primary_m2);
    m.b.column_mut(1).scale_mut(p.area_secondary_m2);
    m.inputs = vec!["dpp".into(), "dps".into()];
    Ok(m)
}
