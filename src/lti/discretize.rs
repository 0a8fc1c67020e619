//! Discretisation (`c2d`: zero-order hold, first-order hold, Tustin with optional prewarping),
//! its inverse (`d2c`: zero-order hold, Tustin), and time responses of discrete models.
//!
//! References: Franklin, Powell & Workman, *Digital Control of Dynamic Systems*, 3rd ed.
//! 1998, §6.3 (hold equivalents, the augmented-exponential forms) and §6.3.3 (bilinear
//! transform with prewarping); Higham, *Functions of Matrices*, SIAM 2008, §11.5 (inverse
//! scaling and squaring for the matrix logarithm) and §6.3 (Denman–Beavers square roots).

use super::{Domain, StateSpace};
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// A hold equivalent or transform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Zero-order hold: exact for piecewise-constant inputs.
    Zoh,
    /// First-order (triangle) hold: exact for piecewise-linear inputs.
    Foh,
    /// Bilinear transform `s = k(z − 1)/(z + 1)`, `k = 2/T`, or with prewarping at `f` Hz
    /// `k = ω/tan(ωT/2)` so that the response at `f` is matched exactly.
    Tustin {
        /// Prewarp frequency in Hz.
        prewarp_hz: Option<f64>,
    },
}

/// The kind of a [`Method`] without its parameters, as files name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MethodKind {
    /// Zero-order hold.
    Zoh,
    /// First-order hold.
    Foh,
    /// Bilinear transform.
    Tustin,
}

impl MethodKind {
    /// Name in files and messages (`zoh`, `foh`, `tustin`).
    pub fn name(self) -> &'static str {
        match self {
            MethodKind::Zoh => "zoh",
            MethodKind::Foh => "foh",
            MethodKind::Tustin => "tustin",
        }
    }
}

impl std::fmt::Display for MethodKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

impl Method {
    /// Name in files and messages (`zoh`, `foh`, `tustin`).
    pub fn name(&self) -> &'static str {
        match self {
            Method::Zoh => "zoh",
            Method::Foh => "foh",
            Method::Tustin { .. } => "tustin",
        }
    }

    /// The kind without parameters.
    pub fn kind(&self) -> MethodKind {
        match self {
            Method::Zoh => MethodKind::Zoh,
            Method::Foh => MethodKind::Foh,
            Method::Tustin { .. } => MethodKind::Tustin,
        }
    }

    /// The method of `kind`, with the Tustin prewarp frequency.
    ///
    /// # Errors
    /// A prewarp frequency for a hold equivalent.
    pub fn of_kind(kind: MethodKind, prewarp_hz: Option<f64>) -> Result<Method> {
        match kind {
            MethodKind::Zoh | MethodKind::Foh if prewarp_hz.is_some() => {
                Err(Error::usage("a prewarp frequency is for the tustin method").with_field("prewarp"))
            }
            MethodKind::Zoh => Ok(Method::Zoh),
            MethodKind::Foh => Ok(Method::Foh),
            MethodKind::Tustin => Ok(Method::Tustin { prewarp_hz }),
        }
    }
}

pub fn tustin_k(dt: f64, prewarp_hz: Option<f64>) -> Result<f64> {
    match prewarp_hz {
        None => Ok(2.0 / dt),
        Some(f) => {
            let w = std::f64::consts::TAU * f;
            if !(f > 0.0 && w * dt < std::f64::consts::PI) {
                return Err(Error::usage(format!(
                    "prewarp frequency {f} Hz must lie strictly between 0 and the Nyquist frequency {} Hz",
                    0.5 / dt
                )));
            }
            Ok(w / (w * dt / 2.0).tan())
        }
    }
}

fn check_dt(dt: f64) -> Result<()> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(Error::usage(format!("sample time {dt} must be positive")))
    }
}

impl StateSpace {
    /// Discretise a continuous model with sample time `dt`.
    ///
    /// * ZOH: see [`StateSpace::c2d_zoh`].
    /// * FOH: `exp([[A, B, 0], [0, 0, I/T], [0, 0, 0]]·T) = [[Φ, Γ₁, Γ₂], …]`, then
    ///   `A_d = Φ`, `B_d = Γ₁ + (Φ − I)Γ₂`, `C_d = C`, `D_d = D + CΓ₂` (FPW §6.3.2).
    /// * Tustin: with `α = 1/k` and `M = (I − αA)⁻¹`: `A_d = M(I + αA)`, `B_d = √(2α)·MB`,
    ///   `C_d = √(2α)·CM`, `D_d = D + α·CMB`, so that `G_d(z) = G(k(z − 1)/(z + 1))` (FPW §6.3.3).
    ///
    /// # Errors
    /// A discrete model, a non-positive sample time, a bad prewarp frequency, or a matrix
    /// exponential that fails.
    pub fn c2d(&self, dt: f64, method: Method) -> Result<StateSpace> {
        check_dt(dt)?;
        if let Domain::Discrete { .. } = self.domain {
            return Err(Error::usage("the model is already discrete"));
        }
        let (n, m) = (self.n_states(), self.n_inputs());
        let (a, b, c, d) = match method {
            Method::Zoh => return self.c2d_zoh(dt),
            Method::Foh => {
                let mut aug = DMatrix::<f64>::zeros(n + 2 * m, n + 2 * m);
                aug.view_mut((0, 0), (n, n)).copy_from(&self.a);
                aug.view_mut((0, n), (n, m)).copy_from(&self.b);
                aug.view_mut((n, n + m), (m, m)).copy_from(&(DMatrix::<f64>::identity(m, m) / dt));
                let e = (aug * dt).exp();
                let phi = e.view((0, 0), (n, n)).into_owned();
                let g1 = e.view((0, n), (n, m)).into_owned();
                let g2 = e.view((0, n + m), (n, m)).into_owned();
                let bd = &g1 + (&phi - DMatrix::<f64>::identity(n, n)) * &g2;
                let dd = &self.d + &self.c * &g2;
                (phi, bd, self.c.clone(), dd)
            }
            Method::Tustin { prewarp_hz } => {
                let alpha = 1.0 / tustin_k(dt, prewarp_hz)?;
                let id = DMatrix::<f64>::identity(n, n);
                let mm = (&id - &self.a * alpha).try_inverse().ok_or_else(|| {
                    Error::numerical(format!(
                        "Tustin: the model has a pole at s = {} (I − A/k singular)",
                        1.0 / alpha
                    ))
                })?;
                let r = (2.0 * alpha).sqrt();
                let ad = &mm * (&id + &self.a * alpha);
                let bd = &mm * &self.b * r;
                let cd = &self.c * &mm * r;
                let dd = &self.d + &self.c * &mm * &self.b * alpha;
                (ad, bd, cd, dd)
            }
        };
        StateSpace::new(a, b, c, d, Domain::Discrete { dt }, self.inputs.clone(), self.outputs.clone())
    }

    /// The continuous model whose discretisation by `method` is this model (`d2c`).
    ///
    /// * ZOH: `[[A, B], [0, 0]] = log([[A_d, B_d], [0, I]])/T` (matrix logarithm by inverse
    ///   scaling and squaring). Refused when `A_d` has an eigenvalue on the closed negative real
    ///   axis (no real logarithm).
    /// * Tustin: the inverse of [`StateSpace::c2d`]'s formulas; with `N = (A_d + I)⁻¹` (so
    ///   that `M = (A_d + I)/2`): `A = k(A_d − I)N`, `B = 2NB_d/√(2α)`, `C = 2C_dN/√(2α)`,
    ///   `D = D_d − C_dNB_d`. Refused when `A_d + I` is singular (a pole at `z = −1`).
    ///
    /// # Errors
    /// A continuous model, a method other than zoh and tustin, a pole at `z = −1` (tustin), or a
    /// matrix logarithm that does not converge (zoh: poles on the negative real axis).
    pub fn d2c(&self, method: Method) -> Result<StateSpace> {
        let Domain::Discrete { dt } = self.domain else {
            return Err(Error::usage("the model is already continuous"));
        };
        let (n, m) = (self.n_states(), self.n_inputs());
        let (a, b, c, d) = match method {
            Method::Zoh => {
                if let Some(p) = self.poles().iter().find(|p| p.im.abs() <= 1e-12 * p.norm() && p.re <= 0.0) {
                    return Err(Error::numerical(format!(
                        "d2c zoh: pole {p} lies on the negative real axis or at 0; no continuous model has it as a ZOH equivalent"
                    )));
                }
                let mut aug = DMatrix::<f64>::identity(n + m, n + m);
                aug.view_mut((0, 0), (n, n)).copy_from(&self.a);
                aug.view_mut((0, n), (n, m)).copy_from(&self.b);
                let l = logm(&aug)? / dt;
                (
                    l.view((0, 0), (n, n)).into_owned(),
                    l.view((0, n), (n, m)).into_owned(),
                    self.c.clone(),
                    self.d.clone(),
                )
            }
            Method::Foh => return Err(Error::usage("d2c supports zoh and tustin")),
            Method::Tustin { prewarp_hz } => {
                let alpha = 1.0 / tustin_k(dt, prewarp_hz)?;
                let id = DMatrix::<f64>::identity(n, n);
                let ninv = (&self.a + &id)
                    .try_inverse()
                    .ok_or_else(|| Error::numerical("d2c tustin: the model has a pole at z = −1"))?;
                // M = (A_d + I)/2, M⁻¹ = 2N
                let r = (2.0 * alpha).sqrt();
                let a = (&self.a - &id) * &ninv / alpha;
                let b = &ninv * &self.b * (2.0 / r);
                let c = &self.c * &ninv * (2.0 / r);
                let d = &self.d - &self.c * &ninv * &self.b;
                (a, b, c, d)
            }
        };
        StateSpace::new(a, b, c, d, Domain::Continuous, self.inputs.clone(), self.outputs.clone())
    }

    /// A time span that shows the whole transient: `8·max τ` over the stable poles, with the
    /// time constant `τ = 1/|Re s|` (`s = ln(z)/T` for discrete poles), so that a stable
    /// response has decayed to `e⁻⁸ ≈ 3e-4` of its slowest mode. Poles on or beyond the
    /// stability boundary get `10/|s|` (ten radians of their oscillation); a static model 1 s.
    pub fn response_horizon(&self) -> f64 {
        let s_poles: Vec<nalgebra::Complex<f64>> = match self.domain {
            Domain::Continuous => self.poles(),
            Domain::Discrete { dt } => {
                self.poles().into_iter().filter(|z| z.norm() > 0.0).map(|z| z.ln() / dt).collect()
            }
        };
        let t = s_poles
            .iter()
            .map(|s| {
                if s.re < -1e-12 * s.norm() {
                    8.0 / -s.re
                } else if s.norm() > 0.0 {
                    10.0 / s.norm()
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
        match self.domain {
            Domain::Discrete { dt } => t.max(20.0 * dt),
            Domain::Continuous if t > 0.0 => t,
            Domain::Continuous => 1.0,
        }
    }

    /// Impulse response of a discrete model (Markov parameters, eq. 3.14): `g(0) = D`,
    /// `g(n) = C A^{n−1} B` for `n < count`.
    pub fn impulse_response(&self, count: usize) -> Vec<DMatrix<f64>> {
        let mut out = Vec::with_capacity(count);
        if count == 0 {
            return out;
        }
        out.push(self.d.clone());
        let mut ak_b = self.b.clone();
        for _ in 1..count {
            out.push(&self.c * &ak_b);
            ak_b = &self.a * ak_b;
        }
        out
    }

    /// Unit-step response of a discrete model, `s(n) = Σ_{k≤n} g(k)`, `n < count`
    /// (`[n](output, input)`).
    pub fn step_response(&self, count: usize) -> Vec<DMatrix<f64>> {
        let mut acc = DMatrix::zeros(self.n_outputs(), self.n_inputs());
        self.impulse_response(count)
            .into_iter()
            .map(|g| {
                acc += g;
                acc.clone()
            })
            .collect()
    }
}

/// Principal matrix logarithm by inverse scaling and squaring: take Denman–Beavers square
/// roots until `‖X − I‖₁ ≤ 0.1`, then `log X = 2·atanh(Z) = 2(Z + Z³/3 + Z⁵/5 + …)` with
/// `Z = (X − I)(X + I)⁻¹`, and multiply by `2^s` (Higham 2008, §11.5 and eq. 11.17).
///
/// # Errors
/// A square root iteration that meets a singular matrix, or no convergence.
pub fn logm(x: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = x.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let fail = || Error::numerical("matrix logarithm: a square root iteration met a singular matrix");
    let mut y = x.clone();
    let mut s = 0;
    while (&y - &id).lp_norm(1) > 0.1 {
        if s > 60 {
            return Err(Error::numerical("matrix logarithm did not converge"));
        }
        // Denman–Beavers: Y → X^{1/2}, Z → X^{−1/2}
        let mut yk = y.clone();
        let mut zk = id.clone();
        for _ in 0..100 {
            let yi = yk.clone().try_inverse().ok_or_else(fail)?;
            let zi = zk.clone().try_inverse().ok_or_else(fail)?;
            let yn = (&yk + zi) * 0.5;
            let zn = (&zk + yi) * 0.5;
            let delta = (&yn - &yk).lp_norm(1) / yn.lp_norm(1).max(1e-300);
            yk = yn;
            zk = zn;
            if delta < 1e-15 {
                break;
            }
        }
        y = yk;
        s += 1;
    }
    let z = (&y - &id) * (&y + &id).try_inverse().ok_or_else(fail)?;
    let z2 = &z * &z;
    let mut term = z.clone();
    let mut sum = z.clone();
    for k in 1..60 {
        term = &term * &z2;
        let add = &term / (2 * k + 1) as f64;
        sum += &add;
        if add.lp_norm(1) < 1e-18 * sum.lp_norm(1).max(1e-300) {
            break;
        }
    }
    Ok(sum * (2.0 * 2f64.powi(s)))
}
