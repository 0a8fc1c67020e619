//! The discrete controller for a real-time target: `u = T_u · diag(z^{−k_i} C_i(z)) · T_y · e`,
//! each `C_i` discretised (ZOH, FOH or Tustin, [`crate::lti::StateSpace::c2d`]) and written as
//!
//! * a state-space model of its rational part, which [`DiscreteController::delayed`] assembles
//!   into one MIMO model with the delays `z^{−k_i}` kept as delays (a ring buffer of `k_i`
//!   samples after the rational part, [`crate::lti::DelayedSs`]), and
//! * second-order sections `(b0 + b1 z⁻¹ + b2 z⁻²)/(1 + a1 z⁻¹ + a2 z⁻²)` in cascade, run in
//!   transposed direct form II by the generated C code (Oppenheim & Schafer 2010, §6.5; section
//!   pairing after MATLAB's `zp2sos`: zero pairs go to the nearest pole pair, poles nearest the
//!   unit circle first), followed by the loop's ring buffer.
//!
//! The sections come from the poles `eig(A)` and the zeros of the numerator
//! `det(zI − A + BC) − det(zI − A) + D·det(zI − A)` (since `det(zI − A + BC) = det(zI − A)·(1 +
//! C(zI − A)⁻¹B)`). Repeated poles (e.g. a double integrator) make `eig` inexact (error ∝
//! `ε^{1/k}`); the state-space form stays exact.

use crate::C64;
use crate::control::Design;
use crate::error::{Error, Result};
use crate::lti::{DelayedSs, Domain, Method, StateSpace, poly};
use nalgebra::DMatrix;

/// One discretised loop.
#[derive(Debug, Clone)]
pub struct DiscreteLoop {
    /// Loop (0-based).
    pub index: usize,
    /// The expression it came from.
    pub expr: String,
    /// SISO discrete model of the rational part (the delay is separate).
    pub model: StateSpace,
    /// Delay in samples.
    pub delay_samples: usize,
    /// Sections `[b0, b1, b2, 1, a1, a2]` whose product is the rational part of `C_i(z)`.
    pub sections: Vec<[f64; 6]>,
}

/// The discretised MIMO controller.
#[derive(Debug, Clone)]
pub struct DiscreteController {
    /// Sample time in seconds.
    pub dt: f64,
    /// Discretisation.
    pub method: Method,
    /// Per loop: the discretised controller (`None`: open, `C_i = 0`).
    pub loops: Vec<Option<DiscreteLoop>>,
    /// `T_u`, `nu × n`.
    pub tu: DMatrix<f64>,
    /// `T_y`, `n × ny`.
    pub ty: DMatrix<f64>,
}

/// Polynomial coefficients (descending) with the given roots, real parts.
fn real_poly(roots: &[C64]) -> Vec<f64> {
    poly::from_roots(roots).iter().map(|c| c.re).collect()
}

/// Split roots into factors of degree 2 (conjugate pairs, or two reals) and at most one of
/// degree 1; every factor as its roots.
fn factors(mut roots: Vec<C64>) -> Vec<Vec<C64>> {
    let scale = roots.iter().map(|r| r.norm()).fold(1.0, f64::max);
    let tol = 1e-9 * scale;
    let (mut complex, mut real): (Vec<C64>, Vec<C64>) = roots.drain(..).partition(|r| r.im.abs() > tol);
    let mut out = Vec::new();
    complex.retain(|r| r.im > 0.0);
    for c in complex {
        out.push(vec![c, c.conj()]);
    }
    real.sort_by(|a, b| b.re.abs().total_cmp(&a.re.abs()));
    for pair in real.chunks(2) {
        out.push(pair.iter().map(|r| C64::new(r.re, 0.0)).collect());
    }
    out
}

/// The coefficients `[c0, c1, c2]` of `Π(1 − r z⁻¹)` over a factor, padded to three.
fn quad(f: &[C64]) -> [f64; 3] {
    match f {
        [] => [1.0, 0.0, 0.0],
        [r] => [1.0, -r.re, 0.0],
        [a, b] => [1.0, -(a + b).re, (a * b).re],
        _ => unreachable!("factors have degree ≤ 2"),
    }
}

/// Second-order sections of `k·Π(z − zeros)/Π(z − poles)` (`zeros.len() ≤ poles.len()`).
///
/// # Errors
/// More zeros than poles (an improper controller), or zeros or poles that cannot be paired into
/// real sections.
pub fn sections(gain: f64, zeros: Vec<C64>, poles: Vec<C64>) -> Result<Vec<[f64; 6]>> {
    if zeros.len() > poles.len() {
        return Err(Error::numerical("more zeros than poles: the controller is improper"));
    }
    let mut pf = factors(poles);
    // poles nearest the unit circle first
    pf.sort_by(|a, b| {
        let m = |f: &Vec<C64>| f.iter().map(|r| r.norm()).fold(0.0, f64::max);
        m(b).total_cmp(&m(a))
    });
    let mut assigned: Vec<Vec<C64>> = vec![Vec::new(); pf.len()];
    let dist = |z: &[C64], p: &[C64]| {
        z.iter().map(|a| p.iter().map(|b| (a - b).norm()).fold(f64::MAX, f64::min)).fold(0.0, f64::max)
    };
    let mut zf = factors(zeros);
    // zero pairs first (they need a section of degree 2), then single zeros
    zf.sort_by_key(|f| std::cmp::Reverse(f.len()));
    for z in zf {
        let best = (0..pf.len())
            .filter(|&k| assigned[k].len() + z.len() <= pf[k].len())
            .min_by(|&a, &b| dist(&z, &pf[a]).total_cmp(&dist(&z, &pf[b])));
        match best {
            Some(k) => assigned[k].extend(z),
            None => {
                // a pair that fits nowhere whole: split it (only reals can be)
                if z.iter().any(|r| r.im != 0.0) {
                    return Err(Error::numerical("cannot pair the controller's zeros into sections"));
                }
                for r in z {
                    let k = (0..pf.len())
                        .filter(|&k| assigned[k].len() < pf[k].len())
                        .min_by(|&a, &b| dist(&[r], &pf[a]).total_cmp(&dist(&[r], &pf[b])))
                        .ok_or_else(|| Error::numerical("cannot pair the controller's zeros"))?;
                    assigned[k].push(r);
                }
            }
        }
    }
    let mut out = Vec::new();
    for (k, (p, z)) in pf.iter().zip(&assigned).enumerate() {
        let a = quad(p);
        // (z − q)… over z^deg(p): shift the numerator right by the missing zeros
        let q = quad(z);
        let shift = p.len() - z.len();
        let mut b = [0.0; 3];
        b[shift..].copy_from_slice(&q[..3 - shift]);
        if k == 0 {
            b.iter_mut().for_each(|v| *v *= gain);
        }
        out.push([b[0], b[1], b[2], 1.0, a[1], a[2]]);
    }
    if out.is_empty() {
        out.push([gain, 0.0, 0.0, 1.0, 0.0, 0.0]);
    }
    Ok(out)
}

/// Value of cascaded sections at `z`.
pub fn sections_at(s: &[[f64; 6]], z: C64) -> C64 {
    let zi = 1.0 / z;
    s.iter().fold(C64::new(1.0, 0.0), |acc, c| {
        acc * (c[0] + zi * (c[1] + zi * c[2])) / (c[3] + zi * (c[4] + zi * c[5]))
    })
}

/// Zeros, poles and gain of a SISO model (module doc).
fn zpk(m: &StateSpace) -> (Vec<C64>, Vec<C64>, f64) {
    let d = m.d[(0, 0)];
    if m.n_states() == 0 {
        return (Vec::new(), Vec::new(), d);
    }
    let poles = m.poles();
    let den = real_poly(&poles);
    let abc = &m.a - &m.b * &m.c;
    let closed = real_poly(
        &crate::numerics::linalg::eigenvalues(&abc, "the controller's A − BC")
            .unwrap_or_else(|_| vec![C64::new(f64::NAN, f64::NAN); abc.nrows()]),
    );
    let mut num: Vec<f64> = closed.iter().zip(&den).map(|(c, a)| c - a + d * a).collect();
    // drop leading coefficients that are rounding residue of exactly cancelling terms
    let scale = num.iter().map(|v| v.abs()).fold(0.0, f64::max);
    while num.len() > 1 && num[0].abs() <= 1e-13 * scale {
        num.remove(0);
    }
    let gain = num[0];
    (poly::roots(&num), poles, gain)
}

impl DiscreteController {
    /// Discretise every loop of `design` at `dt` by `method` (delays must be whole samples).
    ///
    /// # Errors
    /// A non-positive sample time, or a controller that cannot be discretised or split into
    /// sections.
    pub fn new(design: &Design, dt: f64, method: Method) -> Result<DiscreteController> {
        let loops = design
            .loops
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let Some(c) = c else { return Ok(None) };
                let delay = c.delay_samples(dt, i)?;
                let rational = c.state_space()?.c2d(dt, method)?;
                let (zeros, poles, gain) = zpk(&rational);
                let sec = sections(gain, zeros, poles)?;
                Ok(Some(DiscreteLoop {
                    index: i,
                    expr: c.expr.clone(),
                    model: rational,
                    delay_samples: delay,
                    sections: sec,
                }))
            })
            .collect::<Result<_>>()?;
        Ok(DiscreteController { dt, method, loops, tu: design.tu.clone(), ty: design.ty.clone() })
    }

    /// The MIMO controller `e → u`: the rational part `blockdiag(C_i) · T_y` (open loops are
    /// zero), each loop's delay kept as a delay, then `T_u` ([`DelayedSs`]).
    ///
    /// # Errors
    /// Names that do not fit the controller's channels.
    pub fn delayed(&self, inputs: Vec<String>, outputs: Vec<String>) -> Result<DelayedSs> {
        let loops: Vec<(Option<&StateSpace>, usize)> = self
            .loops
            .iter()
            .map(|l| l.as_ref().map_or((None, 0), |l| (Some(&l.model), l.delay_samples)))
            .collect();
        DelayedSs::of_loops(&loops, &self.ty, &self.tu, Domain::Discrete { dt: self.dt }, inputs, outputs)
    }
}
