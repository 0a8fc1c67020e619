//! Time-domain simulation of identification experiments (§3.7, Figures 3.9–3.10).
//!
//! Open loop: the reference drives the plant input, `u = r`. Closed loop:
//! `u = C(r − y_meas)` with `y_meas = y + v` the measured output (the measurement noise `v`
//! is fed back, as on a rig, §3.7.2). All signals are deviations `δ` around an operating point
//! `(ū, ȳ)` (§4.3: `y = ȳ + δy`); the absolute values `ū + δu`, `ȳ + δy` are what is logged, and
//! the reference file holds absolute set-points (`r = ȳ + δr` in closed loop, eq. 4.5).
//!
//! Both models must be discrete with the data's sample time (the CLI discretises continuous
//! models by ZOH first). A loop in which plant and controller both have direct feed-through
//! is algebraic and rejected.

mod figures;
mod stage;
mod step;

pub use stage::{SignalInfo, SimReport, SimRequest, StartAt, run};
pub use step::{MAX_STEP_SAMPLES, StepOutput, StepRequest, step};

use crate::error::{Error, Result};
use crate::lti::delayed::DENSE_DELAY_LIMIT;
use crate::lti::{DelayedRun, DelayedSs, Domain, StateSpace};
use crate::rng::{SeededRng, Stream};
use nalgebra::{DMatrix, DVector};

/// Initial state of the simulation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// All states zero: the record begins with the transient a real experiment has.
    Zero,
    /// The periodic steady state for a reference of period `N` samples: the record is
    /// periodic from its first sample (noise aside), so no period must be discarded.
    Periodic {
        /// Period of the reference in samples.
        period: usize,
    },
}

/// Noise, offsets and start of a simulation.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// Standard deviation of the white Gaussian measurement noise on each plant output.
    pub output_noise_std: Vec<f64>,
    /// Standard deviation of the white Gaussian measurement noise on each logged plant input
    /// (errors-in-variables; it does not reach the plant).
    pub input_noise_std: Vec<f64>,
    /// Seed of all noise streams (one independent stream per channel).
    pub seed: u64,
    /// Operating point `ū` of the plant inputs.
    pub u_offset: Vec<f64>,
    /// Operating point `ȳ` of the plant outputs.
    pub y_offset: Vec<f64>,
    /// Initial state.
    pub start: Start,
    /// Static output nonlinearity `δy ← δy + c_i·δy³` per plant output (0 = linear), applied
    /// to the plant's output deviation before the measurement noise — a simple nonlinear
    /// plant for distortion and best-linear-approximation studies (it sits inside the loop).
    pub output_cubic: Vec<f64>,
}

impl SimConfig {
    /// Noise-free, zero offsets, zero initial state for a plant with `nu` inputs, `ny` outputs.
    pub fn noise_free(nu: usize, ny: usize) -> Self {
        SimConfig {
            output_noise_std: vec![0.0; ny],
            input_noise_std: vec![0.0; nu],
            seed: 0,
            u_offset: vec![0.0; nu],
            y_offset: vec![0.0; ny],
            start: Start::Zero,
            output_cubic: vec![0.0; ny],
        }
    }
}

/// Logged signals of a simulation, one vector per channel.
#[derive(Debug, Clone, PartialEq)]
pub struct SimOutput {
    /// Logged plant inputs `ū + δu (+ input noise)`.
    pub u: Vec<Vec<f64>>,
    /// Logged (measured) plant outputs `ȳ + δy + v`.
    pub y: Vec<Vec<f64>>,
}

/// The loop of a plant and an optional controller, as one discrete system with state
/// `z = [x_plant; x_controller]` and inputs `w` (reference deviation) and `v` (output noise).
#[doc(hidden)]
pub struct Loop<'a> {
    #[doc(hidden)]
    pub p: &'a StateSpace,
    #[doc(hidden)]
    pub c: Option<&'a StateSpace>,
    /// Output nonlinearity coefficients (empty = linear).
    #[doc(hidden)]
    pub cubic: &'a [f64],
}

/// The buffers of one simulation step (sized for one loop).
struct Work {
    xp: DVector<f64>,
    xp1: DVector<f64>,
    txp: DVector<f64>,
    xc: DVector<f64>,
    xc1: DVector<f64>,
    txc: DVector<f64>,
    u: DVector<f64>,
    tu: DVector<f64>,
    y: DVector<f64>,
    ty: DVector<f64>,
    e: DVector<f64>,
}

impl Work {
    fn new(lp: &Loop) -> Work {
        let (np, nc) = (lp.p.n_states(), lp.c.map_or(0, |c| c.n_states()));
        let (nu, ny) = (lp.p.n_inputs(), lp.p.n_outputs());
        let z = DVector::zeros;
        Work {
            xp: z(np),
            xp1: z(np),
            txp: z(np),
            xc: z(nc),
            xc1: z(nc),
            txc: z(nc),
            u: z(nu),
            tu: z(nu),
            y: z(ny),
            ty: z(ny),
            e: z(ny),
        }
    }
}

impl Loop<'_> {
    fn n(&self) -> usize {
        self.p.n_states() + self.c.map_or(0, |c| c.n_states())
    }

    /// One sample: from state `z`, reference deviation `w` and output noise `v`, leave the
    /// plant input `u` and the true plant output `y` in `ws` and advance `z`, without allocating.
    fn step(&self, z: &mut DVector<f64>, w: &DVector<f64>, v: &DVector<f64>, ws: &mut Work) {
        let np = self.p.n_states();
        let p = self.p;
        ws.xp.copy_from(&z.rows(0, np));
        // y ← C·x (+ D·u), then the cubic bend
        let out = |ws: &mut Work, with_d: bool| {
            ws.y.gemv(1.0, &p.c, &ws.xp, 0.0);
            if with_d {
                ws.ty.gemv(1.0, &p.d, &ws.u, 0.0);
                ws.y += &ws.ty;
            }
            for (yi, c) in ws.y.iter_mut().zip(self.cubic) {
                *yi += c * *yi * *yi * *yi;
            }
        };
        let error = |ws: &mut Work| {
            // e = w − (y + v)
            for i in 0..ws.e.len() {
                ws.e[i] = w[i] - (ws.y[i] + v[i]);
            }
        };
        match self.c {
            None => {
                ws.u.copy_from(w);
                out(ws, true);
            }
            Some(c) => {
                ws.xc.copy_from(&z.rows(np, c.n_states()));
                if p.has_feedthrough() {
                    // controller strictly proper (checked): u first, then y
                    ws.u.gemv(1.0, &c.c, &ws.xc, 0.0);
                    out(ws, true);
                    error(ws);
                } else {
                    out(ws, false);
                    error(ws);
                    ws.u.gemv(1.0, &c.c, &ws.xc, 0.0);
                    ws.tu.gemv(1.0, &c.d, &ws.e, 0.0);
                    ws.u += &ws.tu;
                }
                ws.xc1.gemv(1.0, &c.a, &ws.xc, 0.0);
                ws.txc.gemv(1.0, &c.b, &ws.e, 0.0);
                ws.xc1 += &ws.txc;
                z.rows_mut(np, c.n_states()).copy_from(&ws.xc1);
            }
        }
        ws.xp1.gemv(1.0, &p.a, &ws.xp, 0.0);
        ws.txp.gemv(1.0, &p.b, &ws.u, 0.0);
        ws.xp1 += &ws.txp;
        z.rows_mut(0, np).copy_from(&ws.xp1);
    }

    /// The linear loop's state-transition matrix `M` (`z⁺ = M z` for zero inputs; the
    /// nonlinearity has zero slope at the operating point), column by column.
    #[doc(hidden)]
    pub fn transition(&self, nw: usize, nv: usize) -> DMatrix<f64> {
        let linear = Loop { p: self.p, c: self.c, cubic: &[] };
        let n = self.n();
        let (w0, v0) = (DVector::zeros(nw), DVector::zeros(nv));
        let mut m = DMatrix::zeros(n, n);
        let mut ws = Work::new(&linear);
        for j in 0..n {
            let mut z = DVector::zeros(n);
            z[j] = 1.0;
            linear.step(&mut z, &w0, &v0, &mut ws);
            m.set_column(j, &z);
        }
        m
    }
}

/// Simulate `plant` in open loop (`controller = None`, one reference per plant input) or in
/// closed loop (one reference per plant output). `reference[ch][n]` holds absolute values.
///
/// # Errors
/// A continuous plant or controller, sample times that differ, channels that do not fit, an
/// algebraic loop, reference or configuration arrays of the wrong size or non-finite, a periodic
/// start of an unstable loop.
pub fn simulate(
    plant: &StateSpace,
    controller: Option<&StateSpace>,
    reference: &[Vec<f64>],
    cfg: &SimConfig,
) -> Result<SimOutput> {
    let (nu, ny) = (plant.n_inputs(), plant.n_outputs());
    let Domain::Discrete { dt } = plant.domain else {
        return Err(Error::usage("simulate needs a discrete plant (discretise it first)"));
    };
    if let Some(c) = controller {
        let Domain::Discrete { dt: dc } = c.domain else {
            return Err(Error::usage("simulate needs a discrete controller (discretise it first)"));
        };
        if ((dc - dt) / dt).abs() > 1e-9 {
            return Err(Error::usage(format!(
                "plant sample time {dt} s and controller sample time {dc} s differ"
            )));
        }
        if c.n_inputs() != ny || c.n_outputs() != nu {
            return Err(Error::data(format!(
                "the controller maps {} inputs to {} outputs, but the plant has {ny} outputs and {nu} inputs",
                c.n_inputs(),
                c.n_outputs()
            )));
        }
        if plant.has_feedthrough() && c.has_feedthrough() {
            return Err(Error::numerical(
                "algebraic loop: plant and controller both have direct feed-through (D ≠ 0); one of them must be strictly proper",
            ));
        }
    }
    let nw = if controller.is_some() { ny } else { nu };
    if reference.len() != nw {
        return Err(Error::data(format!(
            "{} reference channels given but the {} loop needs {nw} (one per plant {})",
            reference.len(),
            if controller.is_some() { "closed" } else { "open" },
            if controller.is_some() { "output" } else { "input" }
        )));
    }
    let len = reference.first().map_or(0, |r| r.len());
    check_config(cfg, nu, ny)?;
    let nonlinear = cfg.output_cubic.iter().any(|&c| c != 0.0);
    if nonlinear && matches!(cfg.start, Start::Periodic { .. }) {
        return Err(Error::usage(
            "a periodic start is computed for linear loops only: drop the output nonlinearity or start from rest",
        ));
    }
    let lp = Loop { p: plant, c: controller, cubic: if nonlinear { &cfg.output_cubic } else { &[] } };
    let m = lp.transition(nw, ny);
    let poles = crate::numerics::linalg::eigenvalues(&m, "the loop's transition matrix")?;
    if let Some(p) = poles.iter().find(|p| p.norm() > 1.0 + 1e-12) {
        return Err(Error::numerical(format!(
            "the {} is unstable: pole z = {:.6}{:+.6}j (|z| = {:.6})",
            if controller.is_some() { "closed loop" } else { "plant" },
            p.re,
            p.im,
            p.norm()
        )));
    }
    // Deviation of the reference from the operating point it is expressed around.
    let offset = if controller.is_some() { &cfg.y_offset } else { &cfg.u_offset };
    let set_w = |w: &mut DVector<f64>, n: usize| {
        for ((wi, r), o) in w.iter_mut().zip(reference).zip(offset.iter()) {
            *wi = r[n] - o;
        }
    };
    let mut ws = Work::new(&lp);
    let mut w = DVector::zeros(nw);

    let mut z = DVector::zeros(lp.n());
    if let Start::Periodic { period } = cfg.start {
        if period == 0 || period > len {
            return Err(Error::usage(format!(
                "a periodic start needs a period of 1..={len} samples, not {period}"
            )));
        }
        check_periodic(reference, period)?;
        // z0 = M^N z0 + z_N(0)  ⇒  z0 = (I − M^N)⁻¹ z_N(0), with z_N(0) the state after one
        // noise-free period from rest.
        let v0 = DVector::zeros(ny);
        let mut zn = DVector::zeros(lp.n());
        for n in 0..period {
            set_w(&mut w, n);
            lp.step(&mut zn, &w, &v0, &mut ws);
        }
        let mn = matrix_power(&m, period);
        let lhs = DMatrix::identity(lp.n(), lp.n()) - mn;
        z = lhs.lu().solve(&zn).ok_or_else(|| {
            Error::numerical("no periodic steady state: the loop has a pole at an N-th root of unity")
        })?;
    }

    logged_run(cfg, len, nu, ny, |n, v, u, y| {
        set_w(&mut w, n);
        lp.step(&mut z, &w, v, &mut ws);
        u.copy_from(&ws.u);
        y.copy_from(&ws.y);
    })
}

/// The logged run of both loops: `len` samples, the seeded output noise `v` entering the loop
/// at the plant output and the input noise added to the logged `u`, offsets added to both.
/// `step(n, v, u, y)` advances the loop by sample `n` with output noise `v` and writes the
/// plant's input and output.
///
/// # Errors
/// A run that diverges (non-finite values).
fn logged_run(
    cfg: &SimConfig,
    len: usize,
    nu: usize,
    ny: usize,
    mut step: impl FnMut(usize, &DVector<f64>, &mut DVector<f64>, &mut DVector<f64>),
) -> Result<SimOutput> {
    let mut out_noise: Vec<SeededRng> =
        (0..ny).map(|i| SeededRng::new(cfg.seed, Stream::OutputNoise(i as u32))).collect();
    let mut in_noise: Vec<SeededRng> =
        (0..nu).map(|i| SeededRng::new(cfg.seed, Stream::InputNoise(i as u32))).collect();
    let mut u_log = vec![Vec::with_capacity(len); nu];
    let mut y_log = vec![Vec::with_capacity(len); ny];
    let (mut v, mut u, mut y) = (DVector::zeros(ny), DVector::zeros(nu), DVector::zeros(ny));
    for n in 0..len {
        for (i, rng) in out_noise.iter_mut().enumerate() {
            let s = cfg.output_noise_std[i];
            v[i] = if s > 0.0 { s * rng.normal() } else { 0.0 };
        }
        step(n, &v, &mut u, &mut y);
        for i in 0..nu {
            let s = cfg.input_noise_std[i];
            let nz = if s > 0.0 { s * in_noise[i].normal() } else { 0.0 };
            u_log[i].push(cfg.u_offset[i] + u[i] + nz);
        }
        for i in 0..ny {
            y_log[i].push(cfg.y_offset[i] + y[i] + v[i]);
        }
    }
    if u_log.iter().chain(&y_log).flatten().any(|x| !x.is_finite()) {
        return Err(Error::numerical("the simulation diverged (non-finite values)"));
    }
    Ok(SimOutput { u: u_log, y: y_log })
}

/// Noise, offset and nonlinearity arrays of one value per channel, finite, noise ≥ 0.
fn check_config(cfg: &SimConfig, nu: usize, ny: usize) -> Result<()> {
    for (name, v, want) in [
        ("output noise", &cfg.output_noise_std, ny),
        ("input noise", &cfg.input_noise_std, nu),
        ("input offset", &cfg.u_offset, nu),
        ("output offset", &cfg.y_offset, ny),
        ("output nonlinearity", &cfg.output_cubic, ny),
    ] {
        if v.len() != want {
            return Err(Error::usage(format!("{name}: {} values for {want} channels", v.len())));
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(Error::usage(format!("{name} must be finite")));
        }
    }
    if cfg.output_noise_std.iter().chain(&cfg.input_noise_std).any(|&s| s < 0.0) {
        return Err(Error::usage("noise standard deviations must be non-negative"));
    }
    Ok(())
}

/// Every reference channel repeats with `period` samples.
fn check_periodic(reference: &[Vec<f64>], period: usize) -> Result<()> {
    let len = reference.first().map_or(0, |r| r.len());
    for (i, r) in reference.iter().enumerate() {
        let scale = r.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(f64::MIN_POSITIVE);
        if let Some(n) = (period..len).find(|&n| (r[n] - r[n - period]).abs() > 1e-9 * scale) {
            return Err(Error::data(format!(
                "reference channel {} is not periodic with {period} samples: sample {} differs from sample {}",
                i + 1,
                n + 1,
                n - period + 1
            )));
        }
    }
    Ok(())
}

/// Periods run at most to reach the periodic steady state of a loop with long delays.
pub const MAX_SETTLING_PERIODS: usize = 2000;

/// [`simulate`] with a controller whose delays are kept as delays: while they are short
/// ([`DENSE_DELAY_LIMIT`] samples) the shift-register realisation goes through [`simulate`];
/// longer ones run as ring buffers, the loop shown stable by the Nyquist count on the unit
/// circle ([`crate::control::nyquist::discrete_loop_verdict`]), and a periodic start found by
/// running noise-free periods from rest until the state (plant, controller, buffers) repeats to
/// 1e-13 of its size (at most [`MAX_SETTLING_PERIODS`]).
///
/// # Errors
/// As [`simulate`]; a loop with long delays that is not shown stable, or that does not settle.
pub fn simulate_delayed(
    plant: &StateSpace,
    controller: Option<&DelayedSs>,
    reference: &[Vec<f64>],
    cfg: &SimConfig,
) -> Result<SimOutput> {
    let k = match controller {
        Some(k) if k.total_delay() > DENSE_DELAY_LIMIT => k,
        Some(k) => return simulate(plant, Some(&k.to_dense()?), reference, cfg),
        None => return simulate(plant, None, reference, cfg),
    };
    let (nu, ny) = (plant.n_inputs(), plant.n_outputs());
    let Domain::Discrete { dt } = plant.domain else {
        return Err(Error::usage("simulate needs a discrete plant (discretise it first)"));
    };
    match k.domain() {
        Domain::Discrete { dt: dc } if ((dc - dt) / dt).abs() <= 1e-9 => {}
        _ => return Err(Error::usage("plant and controller sample times differ")),
    }
    if k.n_inputs() != ny || k.n_outputs() != nu {
        return Err(Error::data(format!(
            "the controller maps {} inputs to {} outputs, but the plant has {ny} outputs and {nu} inputs",
            k.n_inputs(),
            k.n_outputs()
        )));
    }
    if plant.has_feedthrough() && k.has_feedthrough() {
        return Err(Error::numerical(
            "algebraic loop: plant and controller both have direct feed-through (D ≠ 0); one of them must be strictly proper",
        ));
    }
    if reference.len() != ny {
        return Err(Error::data(format!(
            "{} reference channels given but the closed loop needs {ny} (one per plant output)",
            reference.len()
        )));
    }
    if cfg.output_cubic.iter().any(|&c| c != 0.0) {
        return Err(Error::usage("an output nonlinearity is simulated with delays of at most 256 samples"));
    }
    check_config(cfg, nu, ny)?;
    let v = crate::control::nyquist::discrete_loop_verdict(plant, k)?;
    if !v.stable {
        return Err(Error::numerical(format!("the closed loop is not shown stable: {}", v.headline())));
    }
    let len = reference.first().map_or(0, |r| r.len());
    let mut run = DelayedRun::new(k);
    let mut xp = DVector::zeros(plant.n_states());
    let (mut u, mut y, mut e, mut w) =
        (DVector::zeros(nu), DVector::zeros(ny), DVector::zeros(ny), DVector::zeros(ny));
    let zero = DVector::zeros(ny);
    let feed = plant.has_feedthrough();
    let step = |xp: &mut DVector<f64>,
                run: &mut DelayedRun,
                w: &DVector<f64>,
                v: &DVector<f64>,
                u: &mut DVector<f64>,
                y: &mut DVector<f64>,
                e: &mut DVector<f64>| {
        if feed {
            run.output(k, &zero, u);
            y.gemv(1.0, &plant.c, xp, 0.0);
            y.gemv(1.0, &plant.d, u, 1.0);
            e.copy_from(&(w - (&*y + v)));
        } else {
            y.gemv(1.0, &plant.c, xp, 0.0);
            e.copy_from(&(w - (&*y + v)));
            run.output(k, e, u);
        }
        run.advance(k, e);
        *xp = &plant.a * &*xp + &plant.b * &*u;
    };
    let set_w = |w: &mut DVector<f64>, n: usize| {
        for ((wi, r), o) in w.iter_mut().zip(reference).zip(&cfg.y_offset) {
            *wi = r[n] - o;
        }
    };
    if let Start::Periodic { period } = cfg.start {
        if period == 0 || period > len {
            return Err(Error::usage(format!(
                "a periodic start needs a period of 1..={len} samples, not {period}"
            )));
        }
        check_periodic(reference, period)?;
        let snapshot = |xp: &DVector<f64>, run: &DelayedRun| -> Vec<f64> {
            xp.iter().copied().chain(run.state_vector()).collect()
        };
        let mut settled = false;
        for _ in 0..MAX_SETTLING_PERIODS {
            let before = snapshot(&xp, &run);
            for n in 0..period {
                set_w(&mut w, n);
                step(&mut xp, &mut run, &w, &zero, &mut u, &mut y, &mut e);
            }
            let after = snapshot(&xp, &run);
            let size = after.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let change = after.iter().zip(&before).fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            if change <= 1e-13 * size || size == 0.0 {
                settled = true;
                break;
            }
        }
        if !settled {
            return Err(Error::numerical(format!(
                "no periodic steady state within {MAX_SETTLING_PERIODS} periods: the loop settles too slowly; start from rest"
            )));
        }
    }
    logged_run(cfg, len, nu, ny, |n, v, u, y| {
        set_w(&mut w, n);
        step(&mut xp, &mut run, &w, v, u, y, &mut e);
    })
}

/// `m^k` by repeated squaring.
fn matrix_power(m: &DMatrix<f64>, mut k: usize) -> DMatrix<f64> {
    let mut result = DMatrix::identity(m.nrows(), m.ncols());
    let mut base = m.clone();
    while k > 0 {
        if k & 1 == 1 {
            result = &result * &base;
        }
        base = &base * &base;
        k >>= 1;
    }
    result
}
