//! The ideal (rigid, no-elongation) belt on two pulleys: the length of an open belt on running
//! radii `R_p`, `R_s` at centre distance `a` is
//!
//! `L = 2a cos φ + π (R_p + R_s) + 2φ (R_p − R_s)`, `sin φ = (R_p − R_s)/a`,
//!
//! with wrap angles `π ± 2φ` (e.g. Bonsen 2006, §2.2; the standard open-belt formula). Its
//! partial derivatives are `∂L/∂R_p = π + 2φ` and `∂L/∂R_s = π − 2φ` (the `φ` terms cancel since
//! `a sin φ = R_p − R_s`), both positive, so for a fixed ratio the length grows strictly with the
//! radii and the radii of a ratio are unique. The moveable sheave moves axially by
//! `∂x/∂R = 2 tan β` (eq. 6.3); `x_s` is measured from `R_s,min`.

use super::Params;
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Belt length on radii `rp`, `rs` at centre distance `a` (module doc); `None` when
/// `|R_p − R_s| ≥ a`.
pub fn belt_length(a: f64, rp: f64, rs: f64) -> Option<f64> {
    let s = (rp - rs) / a;
    if s.abs() >= 1.0 {
        return None;
    }
    let phi = s.asin();
    Some(2.0 * a * phi.cos() + PI * (rp + rs) + 2.0 * phi * (rp - rs))
}

fn phi(a: f64, rp: f64, rs: f64) -> f64 {
    ((rp - rs) / a).asin()
}

/// Solve `g(x) = 0` for increasing `g` on `(lo, hi)` with `g(lo) < 0 < g(hi)`: Newton steps kept
/// inside the bracket, bisection when a step would leave it.
fn solve(g: impl Fn(f64) -> (f64, f64), mut lo: f64, mut hi: f64) -> f64 {
    let mut x = 0.5 * (lo + hi);
    for _ in 0..200 {
        let (v, d) = g(x);
        if v == 0.0 {
            return x;
        }
        if v < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let newton = x - v / d;
        let next = if d > 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if (next - x).abs() <= 1e-15 * x.abs().max(1e-300) || hi - lo <= 1e-16 * hi.abs() {
            return next;
        }
        x = next;
    }
    x
}

/// The running radii `(R_p, R_s)` of geometric ratio `rg = R_p/R_s` for the belt of `p`.
///
/// # Errors
/// A non-positive ratio, or one the belt cannot reach with the parameters' radii.
///
/// # Panics
/// Never: the bisection keeps its bracket inside the belt's reach.
pub fn radii(p: &Params, rg: f64) -> Result<(f64, f64)> {
    if !(rg.is_finite() && rg > 0.0) {
        return Err(Error::data(format!("geometric ratio {rg} must be positive")));
    }
    let (a, l0) = (p.center_distance_m, p.belt_length_m);
    // R_s < a/|rg − 1| keeps |R_p − R_s| < a; and R_s < L/(π(1 + rg)) since L ≥ π(R_p + R_s)·…
    let mut hi = l0 / (PI * (1.0 + rg)) * 1.5;
    if (rg - 1.0).abs() > 0.0 {
        hi = hi.min(a / (rg - 1.0).abs() * (1.0 - 1e-12));
    }
    let g = |rs: f64| {
        let rp = rg * rs;
        let f = phi(a, rp, rs);
        (belt_length(a, rp, rs).expect("inside the bracket") - l0, rg * (PI + 2.0 * f) + (PI - 2.0 * f))
    };
    if g(hi).0 < 0.0 {
        return Err(Error::data(format!(
            "geometric ratio {rg} cannot be reached: the belt (L = {l0} m) is too long for a = {a} m at that ratio"
        )));
    }
    let rs = solve(g, 0.0, hi);
    if rs < p.rs_min_m * (1.0 - 1e-9) || rs > p.rs_max_m * (1.0 + 1e-9) {
        return Err(Error::data(format!(
            "geometric ratio {rg} needs R_s = {rs:.5} m, outside [{}, {}] m of the pulleys",
            p.rs_min_m, p.rs_max_m
        )));
    }
    Ok((rg * rs, rs))
}

/// The primary radius and the geometric ratio `(R_p, r_g)` for a secondary radius `rs`.
///
/// # Errors
/// A non-positive radius, or one the belt cannot reach.
///
/// # Panics
/// Never: the bisection keeps its bracket inside the belt's reach.
pub fn from_secondary(p: &Params, rs: f64) -> Result<(f64, f64)> {
    let (a, l0) = (p.center_distance_m, p.belt_length_m);
    if !(rs.is_finite() && rs > 0.0) {
        return Err(Error::data(format!("secondary radius {rs} m must be positive")));
    }
    let lo = (rs - a).max(0.0) * (1.0 + 1e-12) + 1e-300;
    let hi = (rs + a) * (1.0 - 1e-12);
    let g = |rp: f64| (belt_length(a, rp, rs).expect("inside") - l0, PI + 2.0 * phi(a, rp, rs));
    if g(lo).0 > 0.0 || g(hi).0 < 0.0 {
        return Err(Error::data(format!(
            "secondary radius {rs} m does not fit the belt (L = {l0} m, a = {a} m)"
        )));
    }
    let rp = solve(g, lo, hi);
    Ok((rp, rp / rs))
}

/// `∂R_s/∂r_g` at ratio `rg` (implicit differentiation of `L(r_g R_s, R_s) = L₀`):
/// `−R_s (π + 2φ)/(r_g (π + 2φ) + π − 2φ)`.
///
/// # Errors
/// A ratio without a belt geometry (see [`radii`]).
pub fn drs_drg(p: &Params, rg: f64) -> Result<f64> {
    let (rp, rs) = radii(p, rg)?;
    let f = phi(p.center_distance_m, rp, rs);
    Ok(-rs * (PI + 2.0 * f) / (rg * (PI + 2.0 * f) + PI - 2.0 * f))
}

/// Axial position of the secondary moveable sheave, from `R_s,min`: `x_s = 2 tan β (R_s − R_s,min)`
/// (eq. 6.3 integrated).
pub fn sheave_position(p: &Params, rs: f64) -> f64 {
    2.0 * p.wedge_half_angle_rad.tan() * (rs - p.rs_min_m)
}

/// The inverse of [`sheave_position`]: `R_s = R_s,min + x_s/(2 tan β)`.
pub fn radius_from_sheave(p: &Params, xs: f64) -> f64 {
    p.rs_min_m + xs / (2.0 * p.wedge_half_angle_rad.tan())
}
