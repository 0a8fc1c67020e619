//! H∞ synthesis of the standard problem: given a generalised plant
//!
//! ```text
//! [z]   [P11 P12] [w]        A  | B1  B2
//! [y] = [P21 P22] [u],   P = C1 | D11 D12,     u = K y (positive feedback),
//!                            C2 | D21 D22
//! ```
//!
//! find a stabilising K with `‖F_l(P, K)‖∞ < γ`, and the smallest such γ by bisection.
//!
//! Formulas: the general state-space solution of Glover & Doyle ("State-space formulae for
//! all stabilizing controllers that satisfy an H∞-norm bound and relations to risk
//! sensitivity", Systems & Control Letters 11, 1988), as given in Zhou, Doyle & Glover,
//! *Robust and Optimal Control*, 1996, Theorem 17.1 and §17.2 (the DGKF formulas of Doyle,
//! Glover, Khargonekar & Francis 1989 are its D11 = 0 special case). D11 ≠ 0 is handled
//! inside those formulas; the loop shifting of §17.2 makes D12 = [0; I], D21 = [0 I]
//! (orthogonal output/input rotations and input/output scalings from SVDs) and removes D22
//! afterwards (`K = K̃(I + D22 K̃)⁻¹`).
//!
//! At γ, with `D1• = [D11 D12]`, `D•1 = [D11; D21]`,
//! `R = D1•ᵀD1• − diag(γ²I, 0)`, `R̃ = D•1D•1ᵀ − diag(γ²I, 0)`:
//!
//! ```text
//! H∞ = [[A, 0], [−C1ᵀC1, −Aᵀ]] − [[B], [−C1ᵀD1•]] R⁻¹ [D1•ᵀC1, Bᵀ]      X∞ = Ric(H∞) ≥ 0
//! J∞ = [[Aᵀ, 0], [−B1B1ᵀ, −A]] − [[Cᵀ], [−B1D•1ᵀ]] R̃⁻¹ [D•1B1ᵀ, C]      Y∞ = Ric(J∞) ≥ 0
//! ρ(X∞Y∞) < γ²,   γ > max(σ̄[D1111 D1112], σ̄[D1111ᵀ D1121ᵀ])
//! ```
//!
//! and the central controller is ZDG (17.4)–(17.9) with `Q = 0`.

use crate::error::{Error, Result};
use crate::lti::{Domain, StateSpace, default_names};
use crate::numerics::riccati::ric;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Most bisection steps of the γ iteration (and doublings of the upper bound).
pub const MAX_GAMMA_STEPS: usize = 200;

/// What to solve.
#[derive(Debug, Clone, PartialEq)]
pub struct HinfRequest {
    /// Number of measurements y (the last outputs of P).
    pub n_meas: usize,
    /// Number of controls u (the last inputs of P).
    pub n_con: usize,
    /// Search range `[γ_min, γ_max]` (`None`: from the D11 bound to a doubling search).
    pub gamma_range: Option<(f64, f64)>,
    /// Relative width of the final bracket `(γ_hi − γ_lo)/γ_hi`.
    pub tolerance: f64,
}

/// The result: controller, γ and how well the Riccati equations were determined.
#[derive(Debug, Clone, PartialEq)]
pub struct HinfSolution {
    /// The central controller (`u = K y`, positive feedback), n_con × n_meas, order of P.
    pub controller: StateSpace,
    /// The γ the controller was computed at (the smallest feasible γ found).
    pub gamma: f64,
    /// The largest γ found infeasible (γ_opt lies in `(gamma_lower, gamma]`).
    pub gamma_lower: f64,
    /// `‖F_l(P, K)‖∞` of the returned controller (≤ γ).
    pub achieved: f64,
    /// Bisection steps.
    pub steps: usize,
    /// Condition numbers of the X∞ and Y∞ solves at γ.
    pub conditioning: (f64, f64),
    /// ρ(X∞Y∞)/γ² at γ (< 1).
    pub coupling: f64,
}

/// The assumptions' diagnosis, checked once before the γ iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Assumptions {
    /// σ̄-bound on γ from D11 (γ must exceed it).
    pub gamma_floor: f64,
}

fn zeros(r: usize, c: usize) -> DMatrix<f64> {
    DMatrix::zeros(r, c)
}

fn eye(n: usize) -> DMatrix<f64> {
    DMatrix::identity(n, n)
}

fn smax(m: &DMatrix<f64>) -> f64 {
    if m.is_empty() { 0.0 } else { m.singular_values().max() }
}

/// `P` split into its blocks, after the loop-shifting normalisation.
#[derive(Debug, Clone)]
struct Normalised {
    a: DMatrix<f64>,
    b1: DMatrix<f64>,
    b2: DMatrix<f64>,
    c1: DMatrix<f64>,
    c2: DMatrix<f64>,
    d11: DMatrix<f64>,
    d22: DMatrix<f64>,
    /// u = ru · ũ
    ru: DMatrix<f64>,
    /// ỹ = ry · y
    ry: DMatrix<f64>,
}

/// Rank tolerance of the D12 / D21 checks (relative to the largest singular value).
const RANK_TOL: f64 = 1e-10;

fn has_axis_mode(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Result<bool> {
    // an unobservable mode of (C, A) on the imaginary axis (PBH test)
    let n = a.nrows();
    let scale = a.amax().max(1.0);
    for l in crate::numerics::linalg::eigenvalues(a, "the assumption check")? {
        if l.re.abs() > 1e-8 * scale {
            continue;
        }
        let m = DMatrix::<crate::C64>::from_fn(n + c.nrows(), n, |i, j| {
            if i < n {
                crate::C64::new(a[(i, j)] - if i == j { l.re } else { 0.0 }, if i == j { -l.im } else { 0.0 })
            } else {
                crate::C64::new(c[(i - n, j)], 0.0)
            }
        });
        let s = crate::numerics::linalg::svd_complex(&m)?;
        if s.s.iter().copied().fold(f64::INFINITY, f64::min) <= 1e-8 * s.s[0].max(1e-300) {
            return Ok(true);
        }
    }
    Ok(false)
}

/// Whether `(A, B)` has an eigenvalue in the closed right half plane that `B` does not reach
/// (the PBH test: `[A − λI, B]` loses rank).
pub(crate) fn unstabilisable(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Result<bool> {
    let n = a.nrows();
    for l in crate::numerics::linalg::eigenvalues(a, "the assumption check")? {
        if l.re < -1e-10 * a.amax().max(1.0) {
            continue;
        }
        let m = DMatrix::<crate::C64>::from_fn(n, n + b.ncols(), |i, j| {
            if j < n {
                crate::C64::new(a[(i, j)] - if i == j { l.re } else { 0.0 }, if i == j { -l.im } else { 0.0 })
            } else {
                crate::C64::new(b[(i, j - n)], 0.0)
            }
        });
        let s = crate::numerics::linalg::svd_complex(&m.adjoint())?;
        if s.s.iter().copied().fold(f64::INFINITY, f64::min) <= 1e-9 * s.s[0].max(1e-300) {
            return Ok(true);
        }
    }
    Ok(false)
}

/// Controls and measurements that leave a performance channel each way.
fn check_channels(p: &StateSpace, n_meas: usize, n_con: usize) -> Result<()> {
    let (np, nm) = (p.n_outputs(), p.n_inputs());
    if n_meas == 0 || n_con == 0 || n_meas >= np || n_con >= nm {
        return Err(Error::usage(format!(
            "H∞: the plant has {nm} inputs and {np} outputs; {n_con} control(s) and {n_meas} measurement(s) leave no performance channel"
        )));
    }
    Ok(())
}

fn normalise(p: &StateSpace, n_meas: usize, n_con: usize) -> Result<Normalised> {
    check_channels(p, n_meas, n_con)?;
    let (np, nm) = (p.n_outputs(), p.n_inputs());
    let (p1, p2, m1, m2) = (np - n_meas, n_meas, nm - n_con, n_con);
    let n = p.n_states();
    let crate::lti::Blocks { b1, b2, c1, c2, d11, d12, d21, d22 } = p.blocks(p2, m2);
    // D12 full column rank, D21 full row rank
    if p1 < m2 || smax(&d12) == 0.0 || d12.singular_values().min() <= RANK_TOL * smax(&d12) {
        return Err(Error::data(
            "H∞: D12 is not full column rank — the controls must reach the performance outputs directly at high frequency (add a small constant weight on the control signal, e.g. on KS)",
        ));
    }
    if m1 < p2 || smax(&d21) == 0.0 || d21.singular_values().min() <= RANK_TOL * smax(&d21) {
        return Err(Error::data(
            "H∞: D21 is not full row rank — every measurement needs a direct exogenous input (add a small sensor-noise input or a biproper weight on the disturbance)",
        ));
    }
    if n > 0 {
        if unstabilisable(&p.a, &b2)? {
            return Err(Error::data(
                "H∞: (A, B2) is not stabilisable — an unstable mode of the generalised plant is not reached by the controls (an unstable weight, or a weight's pole the loop cannot move: make the weights stable)",
            ));
        }
        if unstabilisable(&p.a.transpose(), &c2.transpose())? {
            return Err(Error::data(
                "H∞: (C2, A) is not detectable — an unstable mode is not seen by the measurements (an unstable weight on an output the controller does not see: make the weights stable, e.g. replace an integrator 1/s by 1/(s + ε))",
            ));
        }
        // no imaginary-axis zeros of P12 and P21 (ZDG §17.1, via the cross-term-free forms)
        let r12 = (d12.transpose() * &d12).try_inverse().unwrap_or_else(|| eye(m2));
        let a12 = &p.a - &b2 * &r12 * d12.transpose() * &c1;
        let c12 = (eye(p1) - &d12 * &r12 * d12.transpose()) * &c1;
        if has_axis_mode(&a12, &c12)? {
            return Err(Error::data(
                "H∞: P12 has a zero on the imaginary axis — e.g. a plant zero or integrator in the path from u to z the weights do not cover (shift it: use a weight pole at s = −ε instead of 0, or add a weight on KS)",
            ));
        }
        let r21 = (&d21 * d21.transpose()).try_inverse().unwrap_or_else(|| eye(p2));
        let a21 = &p.a - &b1 * d21.transpose() * &r21 * &c2;
        let b21 = &b1 * (eye(m1) - d21.transpose() * &r21 * &d21);
        if has_axis_mode(&a21.transpose(), &b21.transpose())? {
            return Err(Error::data(
                "H∞: P21 has a zero on the imaginary axis — e.g. an integrator in a weight on the exogenous input (use a pole at s = −ε instead of 0)",
            ));
        }
    }
    // rotations: D12 = U₁ Σ Vᵀ → Θz = [U₂ᵀ; U₁ᵀ], u = V Σ⁻¹ ũ
    let svd = d12.clone().svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let full_u = complete_basis(&u);
    let theta_z = DMatrix::from_fn(p1, p1, |i, j| {
        // rows: the complement first, then the range
        if i < p1 - m2 { full_u[(j, m2 + i)] } else { full_u[(j, i - (p1 - m2))] }
    });
    let sigma = DMatrix::from_diagonal(&svd.singular_values.map(|s| 1.0 / s));
    let ru = vt.transpose() * sigma;
    // D21 = U Σ V₁ᵀ → Θw = [V₂, V₁], ỹ = Σ⁻¹Uᵀ y
    let svd = d21.clone().svd(true, true);
    let (u, vt) = (svd.u.unwrap(), svd.v_t.unwrap());
    let full_v = complete_basis(&vt.transpose());
    let theta_w =
        DMatrix::from_fn(
            m1,
            m1,
            |i, j| {
                if j < m1 - p2 { full_v[(i, p2 + j)] } else { full_v[(i, j - (m1 - p2))] }
            },
        );
    let ry = DMatrix::from_diagonal(&svd.singular_values.map(|s| 1.0 / s)) * u.transpose();
    Ok(Normalised {
        a: p.a.clone(),
        b1: &b1 * &theta_w,
        b2: &b2 * &ru,
        c1: &theta_z * &c1,
        c2: &ry * &c2,
        d11: &theta_z * &d11 * &theta_w,
        d22: &ry * &d22 * &ru,
        ru,
        ry,
    })
}

/// An orthonormal basis whose first columns are those of `q` (orthonormal, tall).
fn complete_basis(q: &DMatrix<f64>) -> DMatrix<f64> {
    let (r, k) = q.shape();
    if k == r {
        return q.clone();
    }
    // QR of [q, I]: its Q spans everything, first k columns ± q
    let mut m = DMatrix::zeros(r, k + r);
    m.view_mut((0, 0), (r, k)).copy_from(q);
    m.view_mut((0, k), (r, r)).copy_from(&eye(r));
    let qr = m.qr();
    let full = qr.q(); // r × r
    let mut out = full.clone();
    out.view_mut((0, 0), (r, k)).copy_from(q);
    // re-orthogonalise the complement against q (QR's first columns equal q up to sign)
    for j in k..r {
        let mut v = full.column(j).into_owned();
        for i in 0..k {
            let c = q.column(i).dot(&v);
            v -= q.column(i) * c;
        }
        for i in k..j {
            let c = out.column(i).dot(&v);
            v -= out.column(i) * c;
        }
        let nv = v.norm();
        out.set_column(j, &(v / nv));
    }
    out
}

/// The D11 bound below which no γ is feasible: `max(σ̄[D1111 D1112], σ̄[D1111ᵀ D1121ᵀ])`.
fn d11_floor(s: &Normalised) -> f64 {
    let (p1, m1) = s.d11.shape();
    let (m2, p2) = (s.b2.ncols(), s.c2.nrows());
    let top = s.d11.rows(0, p1 - m2).into_owned();
    let left = s.d11.columns(0, m1 - p2).into_owned();
    smax(&top).max(smax(&left))
}

struct Central {
    k: StateSpace,
    cond: (f64, f64),
    coupling: f64,
}

/// Positive semidefinite up to rounding: eigenvalues ≥ −1e-9 times the larger of the largest
/// |eigenvalue| and `scale` (the natural size of the solution, `‖Q‖/‖A‖` of its Riccati
/// equation — a solution that is exactly zero, as Y∞ of many mixed-sensitivity problems, comes
/// out as ±1e-17).
fn psd(x: &DMatrix<f64>, scale: f64) -> bool {
    let e = x.clone().symmetric_eigen().eigenvalues;
    let big = e.iter().map(|v| v.abs()).fold(0.0, f64::max);
    e.iter().all(|&v| v >= -1e-9 * big.max(scale).max(1e-300))
}

/// Why a Riccati solve at γ failed: a Hamiltonian with an eigenvalue on the imaginary axis
/// (within 1e-8 of its norm) is outside dom(Ric), which above γ_opt it never is under the
/// assumptions checked before the search (ZDG Theorem 17.1, Lemma 13.2): γ is infeasible.
/// Otherwise (an ill-determined X∞ next to γ_opt) the solve is undecided.
fn on_axis(h: &DMatrix<f64>) -> Miss {
    let tol = 1e-8 * h.norm();
    match crate::numerics::linalg::eigenvalues(h, "the H∞ Hamiltonian") {
        Ok(e) if e.iter().any(|l| l.re.abs() <= tol) => Miss::Infeasible,
        _ => Miss::Undetermined,
    }
}

/// Why a γ gave no controller.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Miss {
    /// The existence conditions fail: γ < γ_opt, proved.
    Infeasible,
    /// A numerical step failed: not proved either way.
    Undetermined,
}

/// The central controller at γ for the normalised plant (D12 = [0; I], D21 = [0 I], D22 = 0),
/// or why not: [`Miss::Infeasible`] when the conditions of ZDG Theorem 17.1 fail (γ at or below
/// the D11 floor, X∞ or Y∞ not positive semidefinite, ρ(X∞Y∞) ≥ γ²), [`Miss::Undetermined`]
/// when a step is numerically undecided (a Riccati solve that fails or is ill-determined next
/// to γ_opt, a singular matrix): that γ is not proved infeasible.
fn central(s: &Normalised, gamma: f64, domain: Domain) -> std::result::Result<Central, Miss> {
    use Miss::{Infeasible, Undetermined};
    let (p1, m1) = s.d11.shape();
    let (m2, p2) = (s.b2.ncols(), s.c2.nrows());
    let n = s.a.nrows();
    let g2 = gamma * gamma;
    if gamma <= d11_floor(s) * (1.0 + 1e-12) {
        return Err(Infeasible);
    }
    let d12 = {
        let mut m = zeros(p1, m2);
        m.view_mut((p1 - m2, 0), (m2, m2)).copy_from(&eye(m2));
        m
    };
    let d21 = {
        let mut m = zeros(p2, m1);
        m.view_mut((0, m1 - p2), (p2, p2)).copy_from(&eye(p2));
        m
    };
    let mut b = zeros(n, m1 + m2);
    b.view_mut((0, 0), (n, m1)).copy_from(&s.b1);
    b.view_mut((0, m1), (n, m2)).copy_from(&s.b2);
    let mut c = zeros(p1 + p2, n);
    c.view_mut((0, 0), (p1, n)).copy_from(&s.c1);
    c.view_mut((p1, 0), (p2, n)).copy_from(&s.c2);
    let mut d1d = zeros(p1, m1 + m2); // D1•
    d1d.view_mut((0, 0), (p1, m1)).copy_from(&s.d11);
    d1d.view_mut((0, m1), (p1, m2)).copy_from(&d12);
    let mut dd1 = zeros(p1 + p2, m1); // D•1
    dd1.view_mut((0, 0), (p1, m1)).copy_from(&s.d11);
    dd1.view_mut((p1, 0), (p2, m1)).copy_from(&d21);
    let mut r = d1d.transpose() * &d1d;
    for i in 0..m1 {
        r[(i, i)] -= g2;
    }
    let mut rt = &dd1 * dd1.transpose();
    for i in 0..p1 {
        rt[(i, i)] -= g2;
    }
    let ri = r.clone().try_inverse().ok_or(Undetermined)?;
    let rti = rt.clone().try_inverse().ok_or(Undetermined)?;
    let (x, cx, y, cy) = if n == 0 {
        (zeros(0, 0), 1.0, zeros(0, 0), 1.0)
    } else {
        // H∞ = [[A − B R⁻¹ D1•ᵀC1, −B R⁻¹ Bᵀ], [−C1ᵀ(I − D1• R⁻¹ D1•ᵀ)C1, −(A − B R⁻¹ D1•ᵀ C1)ᵀ]]
        let ax = &s.a - &b * &ri * d1d.transpose() * &s.c1;
        let mut h = zeros(2 * n, 2 * n);
        h.view_mut((0, 0), (n, n)).copy_from(&ax);
        h.view_mut((0, n), (n, n)).copy_from(&(-(&b * &ri * b.transpose())));
        h.view_mut((n, 0), (n, n))
            .copy_from(&(-(s.c1.transpose() * (eye(p1) - &d1d * &ri * d1d.transpose()) * &s.c1)));
        h.view_mut((n, n), (n, n)).copy_from(&(-ax.transpose()));
        let xs = ric(&h, "H∞ X").map_err(|_| on_axis(&h))?;
        let ay = s.a.transpose() - c.transpose() * &rti * &dd1 * s.b1.transpose();
        let mut j = zeros(2 * n, 2 * n);
        j.view_mut((0, 0), (n, n)).copy_from(&ay);
        j.view_mut((0, n), (n, n)).copy_from(&(-(c.transpose() * &rti * &c)));
        j.view_mut((n, 0), (n, n))
            .copy_from(&(-(&s.b1 * (eye(m1) - dd1.transpose() * &rti * &dd1) * s.b1.transpose())));
        j.view_mut((n, n), (n, n)).copy_from(&(-ay.transpose()));
        let ys = ric(&j, "H∞ Y").map_err(|_| on_axis(&j))?;
        (xs.x, xs.condition, ys.x, ys.condition)
    };
    let a_norm = s.a.norm().max(1e-300);
    if n > 0 && (!psd(&x, s.c1.norm_squared() / a_norm) || !psd(&y, s.b1.norm_squared() / a_norm)) {
        return Err(Infeasible);
    }
    let coupling = if n == 0 {
        0.0
    } else {
        let xy = &x * &y;
        crate::numerics::linalg::eigenvalues(&xy, "ρ(XY)")
            .map_err(|_| Undetermined)?
            .iter()
            .map(|e| e.norm())
            .fold(0.0, f64::max)
            / g2
    };
    if coupling >= 1.0 - 1e-12 {
        return Err(Infeasible);
    }
    // F = −R⁻¹[D1•ᵀC1 + BᵀX],  L = −[B1 D•1ᵀ + Y Cᵀ] R̃⁻¹
    let f = -(&ri * (d1d.transpose() * &s.c1 + b.transpose() * &x));
    let l = -((&s.b1 * dd1.transpose() + &y * c.transpose()) * &rti);
    let (q1, q2) = (p1 - m2, m1 - p2); // sizes of the D1111 block
    let f12 = f.rows(q2, p2).into_owned();
    let f2 = f.rows(m1, m2).into_owned();
    let l12 = l.columns(q1, m2).into_owned();
    let l2 = l.columns(p1, p2).into_owned();
    let d1111 = s.d11.view((0, 0), (q1, q2)).into_owned();
    let d1112 = s.d11.view((0, q2), (q1, p2)).into_owned();
    let d1121 = s.d11.view((q1, 0), (m2, q2)).into_owned();
    let d1122 = s.d11.view((q1, q2), (m2, p2)).into_owned();
    let inv_or_id = |m: DMatrix<f64>| if m.is_empty() { Some(m) } else { m.try_inverse() };
    let w1 = inv_or_id(eye(q1) * g2 - &d1111 * d1111.transpose()).ok_or(Undetermined)?; // (γ²I − D1111 D1111ᵀ)⁻¹
    let w2 = inv_or_id(eye(q2) * g2 - d1111.transpose() * &d1111).ok_or(Undetermined)?; // (γ²I − D1111ᵀ D1111)⁻¹
    let dh11 = -(&d1121 * d1111.transpose() * &w1 * &d1112) - &d1122;
    let dh12 = (eye(m2) - &d1121 * &w2 * d1121.transpose()).cholesky().ok_or(Undetermined)?.l();
    let dh21 = (eye(p2) - d1112.transpose() * &w1 * &d1112).cholesky().ok_or(Undetermined)?.l().transpose();
    let z = if n == 0 { zeros(0, 0) } else { (eye(n) - &y * &x / g2).try_inverse().ok_or(Undetermined)? };
    let bh2 = &z * (&s.b2 + &l12) * &dh12;
    let ch2 = -(&dh21 * (&s.c2 + &f12));
    let dh12i = dh12.clone().try_inverse().ok_or(Undetermined)?;
    let dh21i = dh21.clone().try_inverse().ok_or(Undetermined)?;
    let bh1 = -(&z * &l2) + &bh2 * &dh12i * &dh11;
    let ch1 = &f2 + &dh11 * &dh21i * &ch2;
    let ah = &s.a + &b * &f + &bh1 * &dh21i * &ch2;
    let k = StateSpace::new(ah, bh1, ch1, dh11, domain, default_names("y", p2), default_names("u", m2))
        .map_err(|_| Undetermined)?;
    Ok(Central { k, cond: (cx, cy), coupling })
}

/// Undo the normalisation: `K = R_u K̃ R_y`, then remove D22: `K = K₀(I + D22 K₀)⁻¹`.
fn denormalise(s: &Normalised, k: &StateSpace) -> Result<StateSpace> {
    // K₀ with D̃22: u = Q(C_k x_k + D_k y), Q = (I + D_k D22)⁻¹
    let (ak, bk, ck, dk) = (&k.a, &k.b, &k.c, &k.d);
    let m2 = dk.nrows();
    let q = (eye(m2) + dk * &s.d22)
        .try_inverse()
        .ok_or_else(|| Error::numerical("H∞: I + D_K D22 is singular (the loop is ill-posed)"))?;
    let a = ak - bk * &s.d22 * &q * ck;
    let b = bk * (eye(s.d22.nrows()) - &s.d22 * &q * dk);
    let c = &q * ck;
    let d = &q * dk;
    StateSpace::new(
        a,
        b * &s.ry,
        &s.ru * c,
        &s.ru * d * &s.ry,
        k.domain,
        default_names("y", s.ry.ncols()),
        default_names("u", s.ru.nrows()),
    )
}

/// The central controller at a given γ with the closed loop's H∞ norm, or why not ([`Miss`]:
/// infeasible as [`central`] proves it; undetermined for a failed numerical step, or a closed
/// loop that is unstable or misses γ by more than 1e-6 relative).
fn attempt(
    p: &StateSpace,
    s: &Normalised,
    gamma: f64,
) -> std::result::Result<(StateSpace, f64, Central), Miss> {
    let c = central(s, gamma, p.domain)?;
    let k = denormalise(s, &c.k).map_err(|_| Miss::Undetermined)?;
    let cl = p.lft(&k).map_err(|_| Miss::Undetermined)?;
    let achieved = crate::lti::norms::hinf_norm(&cl).map_err(|_| Miss::Undetermined)?.value;
    // a controller whose closed loop misses γ (numerical trouble next to γ_opt) is no proof
    if achieved <= gamma * (1.0 + 1e-6) { Ok((k, achieved, c)) } else { Err(Miss::Undetermined) }
}

/// Powers of two that balance the generalised plant without changing the problem: a state
/// similarity `x = T x̃`, controls `u = D_u ũ` and measurements `ỹ = D_y y` (the closed loop
/// `F_l(P, K)` from w to z is the same for `K = D_u K̃ D_y`; w and z keep their units, so γ
/// does not move). Osborne's iteration (Osborne 1960; Parlett & Reinsch 1969, as in LAPACK's
/// `gebal` and SLICOT's TB01ID for `[A B; C 0]`) on the states, each control's column of
/// `D₁₂` and each measurement's row of `D₂₁` brought to norm ~1 (the loop shifting's
/// normalisation, done here in powers of two): a state is scaled while its row and column
/// norms differ by more than 4, a control or measurement while its norm lies outside ½…2, at
/// most [`MAX_BALANCE_SWEEPS`] sweeps. Powers of two make every scaling exact; a plant already
/// balanced is used bit for bit as it is. Without it, a plant gain of 2¹⁰⁰ (weights scaled
/// alike, the same problem) was "not stabilisable", 2⁻¹⁰⁰ had "no stabilising controller".
#[derive(Debug, Clone)]
struct Balance {
    t: Vec<f64>,
    du: Vec<f64>,
    dy: Vec<f64>,
}

/// Most sweeps of the balancing iteration.
const MAX_BALANCE_SWEEPS: usize = 100;

use crate::numerics::pow2_near as pow2;

impl Balance {
    fn of(p: &StateSpace, n_meas: usize, n_con: usize) -> Balance {
        let (n, np, nm) = (p.n_states(), p.n_outputs(), p.n_inputs());
        let (p1, m1) = (np - n_meas, nm - n_con);
        let mut b = Balance { t: vec![1.0; n], du: vec![1.0; n_con], dy: vec![1.0; n_meas] };
        // the scaled entries: rows (states, z, y) × columns (states, w, u)
        let row = |b: &Balance, i: usize| {
            if i < n {
                1.0 / b.t[i]
            } else if i < n + p1 {
                1.0
            } else {
                b.dy[i - n - p1]
            }
        };
        let col = |b: &Balance, j: usize| {
            if j < n {
                b.t[j]
            } else if j < n + m1 {
                1.0
            } else {
                b.du[j - n - m1]
            }
        };
        let entry = |i: usize, j: usize| match (i < n, j < n) {
            (true, true) => p.a[(i, j)],
            (true, false) => p.b[(i, j - n)],
            (false, true) => p.c[(i - n, j)],
            (false, false) => p.d[(i - n, j - n)],
        };
        let finite = |x: f64| x.is_finite() && x > 0.0;
        for _ in 0..MAX_BALANCE_SWEEPS {
            let mut changed = false;
            for k in 0..n {
                // Osborne: the state's off-diagonal column and row norms equalised
                let (mut c, mut r) = (0.0f64, 0.0f64);
                for i in 0..n + np {
                    if i != k {
                        c = c.hypot(entry(i, k) * row(&b, i) * col(&b, k));
                    }
                }
                for j in 0..n + nm {
                    if j != k {
                        r = r.hypot(entry(k, j) * row(&b, k) * col(&b, j));
                    }
                }
                if finite(c) && finite(r) && (c / r > 4.0 || r / c > 4.0) {
                    b.t[k] *= pow2((r / c).sqrt());
                    changed = true;
                }
            }
            // each control to norm 1 on the performance outputs (D₁₂'s column, which the loop
            // shifting needs of full rank), each measurement from the exogenous inputs (D₂₁'s
            // row); else on everything
            for (column, k) in (0..n_con).map(|u| (true, u)).chain((0..n_meas).map(|y| (false, y))) {
                let at = if column { n + m1 + k } else { n + p1 + k };
                let norm = |range: std::ops::Range<usize>| {
                    range.fold(0.0f64, |s, x| {
                        let (i, j) = if column { (x, at) } else { (at, x) };
                        s.hypot(entry(i, j) * row(&b, i) * col(&b, j))
                    })
                };
                let (first, all) = if column { (n..n + p1, 0..n + np) } else { (n..n + m1, 0..n + nm) };
                let v = Some(norm(first)).filter(|&v| v > 0.0).unwrap_or_else(|| norm(all));
                if finite(v) && !(0.5..=2.0).contains(&v) {
                    let d = if column { &mut b.du[k] } else { &mut b.dy[k] };
                    *d /= pow2(v);
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        b
    }

    fn is_identity(&self) -> bool {
        self.t.iter().chain(&self.du).chain(&self.dy).all(|&x| x == 1.0)
    }

    /// The balanced plant: `Ã = T⁻¹AT`, `B̃ = T⁻¹B·diag(I, D_u)`, `C̃ = diag(I, D_y)·C·T`, ...
    fn plant(&self, p: &StateSpace, n_meas: usize, n_con: usize) -> Result<StateSpace> {
        let (n, np, nm) = (p.n_states(), p.n_outputs(), p.n_inputs());
        let (p1, m1) = (np - n_meas, nm - n_con);
        let cu = |j: usize| if j < m1 { 1.0 } else { self.du[j - m1] };
        let ry = |i: usize| if i < p1 { 1.0 } else { self.dy[i - p1] };
        let a = DMatrix::from_fn(n, n, |i, j| p.a[(i, j)] / self.t[i] * self.t[j]);
        let bm = DMatrix::from_fn(n, nm, |i, j| p.b[(i, j)] / self.t[i] * cu(j));
        let c = DMatrix::from_fn(np, n, |i, j| ry(i) * p.c[(i, j)] * self.t[j]);
        let d = DMatrix::from_fn(np, nm, |i, j| ry(i) * p.d[(i, j)] * cu(j));
        StateSpace::new(a, bm, c, d, p.domain, p.inputs.clone(), p.outputs.clone())
    }

    /// The controller of the original plant: `K = D_u K̃ D_y`.
    #[doc(hidden)]
    pub fn controller(&self, k: &StateSpace) -> Result<StateSpace> {
        let (n_con, n_meas) = (k.n_outputs(), k.n_inputs());
        let b = DMatrix::from_fn(k.n_states(), n_meas, |i, j| k.b[(i, j)] * self.dy[j]);
        let c = DMatrix::from_fn(n_con, k.n_states(), |i, j| self.du[i] * k.c[(i, j)]);
        let d = DMatrix::from_fn(n_con, n_meas, |i, j| self.du[i] * k.d[(i, j)] * self.dy[j]);
        StateSpace::new(k.a.clone(), b, c, d, k.domain, k.inputs.clone(), k.outputs.clone())
    }
}

/// Solve the standard H∞ problem for a continuous generalised plant by bisection on γ.
///
/// # Errors
/// A discrete plant (map it with the bilinear transform first), channel counts that leave no
/// performance channel, a failed assumption (named, with what to change), or no feasible γ in
/// the range.
pub fn hinfsyn(p: &StateSpace, req: &HinfRequest) -> Result<HinfSolution> {
    if p.domain != Domain::Continuous {
        return Err(Error::usage(
            "H∞: the generalised plant must be continuous (map a discrete plant with the bilinear transform first)",
        ));
    }
    if !(req.tolerance > 0.0 && req.tolerance < 1.0) {
        return Err(Error::usage(format!("H∞: the γ tolerance must lie in (0, 1), got {}", req.tolerance)));
    }
    check_channels(p, req.n_meas, req.n_con)?;
    let balance = Balance::of(p, req.n_meas, req.n_con);
    if !balance.is_identity() {
        let scaled = balance.plant(p, req.n_meas, req.n_con)?;
        let mut sol = solve(&scaled, req)?;
        let (inputs, outputs) = (sol.controller.inputs.clone(), sol.controller.outputs.clone());
        sol.controller = balance.controller(&sol.controller)?;
        sol.controller.inputs = inputs;
        sol.controller.outputs = outputs;
        return Ok(sol);
    }
    solve(p, req)
}

/// [`hinfsyn`] on a balanced plant.
fn solve(p: &StateSpace, req: &HinfRequest) -> Result<HinfSolution> {
    let s = normalise(p, req.n_meas, req.n_con)?;
    let floor = d11_floor(&s);
    // the largest γ shown infeasible (or the D₁₁ floor, a proven lower bound): the bracket
    // reports only what was proved, not the lower end of a given search range
    let mut proved = floor;
    let (mut lo, mut hi, mut best) = match req.gamma_range {
        Some((a, b)) => {
            if !(a.is_finite() && b.is_finite() && a > 0.0 && b >= a) {
                return Err(Error::usage(format!("H∞: γ range [{a}, {b}] must be positive and ordered")));
            }
            let Ok(best) = attempt(p, &s, b) else {
                return Err(Error::data(format!(
                    "H∞: γ = {b} (the top of the range) is not achievable — raise the upper bound of the range or relax the weights"
                )));
            };
            (a.max(floor), b, best)
        }
        None => {
            let mut g = (2.0 * floor).max(1.0);
            let mut found = None;
            for _ in 0..60 {
                match attempt(p, &s, g) {
                    Ok(b) => {
                        found = Some(b);
                        break;
                    }
                    Err(Miss::Infeasible) => proved = proved.max(g),
                    Err(Miss::Undetermined) => {}
                }
                g *= 4.0;
            }
            let Some(best) = found else {
                return Err(Error::data(format!(
                    "H∞: no stabilising controller with γ up to {g:e} — check the weights (an unstable weight, or one whose poles the controller cannot move)"
                )));
            };
            (proved, g, best)
        }
    };
    if lo >= hi {
        lo = hi * (1.0 - req.tolerance);
    }
    let mut steps = 0;
    while (hi - lo) > req.tolerance * hi && steps < MAX_GAMMA_STEPS {
        steps += 1;
        let mid = if lo > 0.0 && hi / lo > 4.0 { (lo * hi).sqrt() } else { 0.5 * (lo + hi) };
        match attempt(p, &s, mid) {
            Ok(b) => {
                hi = mid;
                best = b;
            }
            // the search goes on above an undecided γ, but the bracket's lower end is only
            // what was proved infeasible
            Err(miss) => {
                lo = mid;
                if miss == Miss::Infeasible {
                    proved = proved.max(mid);
                }
            }
        }
    }
    let (controller, achieved, c) = best;
    let mut controller = controller;
    controller.inputs = p.outputs[p.n_outputs() - req.n_meas..].to_vec();
    controller.outputs = p.inputs[p.n_inputs() - req.n_con..].to_vec();
    Ok(HinfSolution {
        controller,
        gamma: hi,
        gamma_lower: proved.min(hi),
        achieved,
        steps,
        conditioning: c.cond,
        coupling: c.coupling,
    })
}
