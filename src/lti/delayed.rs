//! Discrete models with delays kept as delays: `u = M · diag(z^{−d_i}) · R(z) · e`, a rational
//! part `R` (a state-space model `e → c`), a whole number of samples `d_i ≥ 0` on each of its
//! outputs and a static mix `M` (`u = M w`, `w_i = c_i[k − d_i]`).
//!
//! This is the form of a controller of loops after `T_y` (`R = blockdiag(C_i)·T_y`, `M = T_u`,
//! `d_i` the loop's delay): a delay of `d` samples costs `d` numbers of memory (a ring buffer per
//! channel) and `O(1)` per sample, where its state-space realisation (a shift register) would
//! add `d` states and `d²` matrix entries. The frequency response uses `e^{−jωT d}` exactly;
//! [`DelayedSs::to_dense`] gives the shift-register realisation for eigenvalue analysis while it
//! stays small ([`DENSE_DELAY_LIMIT`]).

use super::freqresp::FrequencyEvaluator;
use super::{Domain, StateSpace};
use crate::C64;
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};

/// Largest total delay (samples over all channels) realised as states by [`DelayedSs::to_dense`]
/// (eigenvalues of the closed loop cost `O((n + Σd)³)`): beyond it, stability comes from the
/// Nyquist count on the unit circle.
pub const DENSE_DELAY_LIMIT: usize = 256;

/// Largest total delay in samples (the ring buffers' memory: 8 bytes per sample).
pub const MAX_DELAY_SAMPLES: usize = 1 << 23;

/// A discrete model with output delays (module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct DelayedSs {
    /// The rational part `e → c`.
    pub rational: StateSpace,
    /// Delay of each output of `rational`, in samples.
    pub delays: Vec<usize>,
    /// The mix `u = M w`, `n_u × n_c`.
    pub mix: DMatrix<f64>,
    /// Names of `u`.
    pub outputs: Vec<String>,
}

impl DelayedSs {
    /// Build and check.
    ///
    /// # Errors
    /// Dimensions that do not fit, a non-finite mix, a delay in a continuous model, or a total
    /// delay beyond [`MAX_DELAY_SAMPLES`].
    pub fn new(
        rational: StateSpace,
        delays: Vec<usize>,
        mix: DMatrix<f64>,
        outputs: Vec<String>,
    ) -> Result<Self> {
        let nc = rational.n_outputs();
        if delays.len() != nc || mix.ncols() != nc || outputs.len() != mix.nrows() {
            return Err(Error::data(format!(
                "a delayed model needs one delay per rational output ({nc}: {} given) and a mix of {nc} columns ({} given) with one name per row",
                delays.len(),
                mix.ncols()
            )));
        }
        if mix.iter().any(|v| !v.is_finite()) {
            return Err(Error::data("the output mix has a non-finite entry"));
        }
        let total = delays.iter().try_fold(0usize, |a, &d| a.checked_add(d)).unwrap_or(usize::MAX);
        if total > MAX_DELAY_SAMPLES {
            return Err(Error::data(format!(
                "a total delay of {total} samples is beyond the limit of {MAX_DELAY_SAMPLES}"
            )));
        }
        if total > 0 && rational.domain == Domain::Continuous {
            return Err(Error::usage("a delay in samples needs a discrete model (give a loop rate)"));
        }
        Ok(DelayedSs { rational, delays, mix, outputs })
    }

    /// The controller of loops `u = T_u · diag(z^{−d_i} C_i) · T_y · e`: `loops[i]` the SISO
    /// rational part of loop `i` (`None`: open, zero) with its delay, in `domain`.
    ///
    /// # Errors
    /// Loops that are not SISO or not in `domain`, compensators that do not fit, names that do
    /// not fit, and what [`DelayedSs::new`] refuses.
    pub fn of_loops(
        loops: &[(Option<&StateSpace>, usize)],
        ty: &DMatrix<f64>,
        tu: &DMatrix<f64>,
        domain: Domain,
        inputs: Vec<String>,
        outputs: Vec<String>,
    ) -> Result<DelayedSs> {
        let n = loops.len();
        if ty.nrows() != n || tu.ncols() != n {
            return Err(Error::data(format!(
                "{n} loops between T_u ({}×{}) and T_y ({}×{})",
                tu.nrows(),
                tu.ncols(),
                ty.nrows(),
                ty.ncols()
            )));
        }
        let nk: usize = loops.iter().filter_map(|l| l.0).map(StateSpace::n_states).sum();
        let (mut a, mut b, mut c, mut d) =
            (DMatrix::zeros(nk, nk), DMatrix::zeros(nk, n), DMatrix::zeros(n, nk), DMatrix::zeros(n, n));
        let mut o = 0;
        for (i, (l, _)) in loops.iter().enumerate() {
            let Some(l) = l else { continue };
            if l.n_inputs() != 1 || l.n_outputs() != 1 || l.domain != domain {
                return Err(Error::data(format!(
                    "loop {} is not a SISO model in the controller's domain",
                    i + 1
                )));
            }
            let m = l.n_states();
            a.view_mut((o, o), (m, m)).copy_from(&l.a);
            b.view_mut((o, i), (m, 1)).copy_from(&l.b);
            c.view_mut((i, o), (1, m)).copy_from(&l.c);
            d[(i, i)] = l.d[(0, 0)];
            o += m;
        }
        let rational = StateSpace::new(a, b * ty, c, d * ty, domain, inputs, super::default_names("c", n))?;
        DelayedSs::new(rational, loops.iter().map(|l| l.1).collect(), tu.clone(), outputs)
    }

    /// `ss` itself (no delays, `M = I`).
    pub fn from_state_space(ss: StateSpace) -> DelayedSs {
        let n = ss.n_outputs();
        let outputs = ss.outputs.clone();
        DelayedSs { rational: ss, delays: vec![0; n], mix: DMatrix::identity(n, n), outputs }
    }

    /// The domain of the rational part.
    pub fn domain(&self) -> Domain {
        self.rational.domain
    }
    /// Number of inputs `e`.
    pub fn n_inputs(&self) -> usize {
        self.rational.n_inputs()
    }
    /// Number of outputs `u`.
    pub fn n_outputs(&self) -> usize {
        self.mix.nrows()
    }
    /// Total delay in samples.
    pub fn total_delay(&self) -> usize {
        self.delays.iter().sum()
    }
    /// States of the shift-register realisation, `n + Σd`.
    pub fn dense_states(&self) -> usize {
        self.rational.n_states() + self.total_delay()
    }

    /// The direct feed-through `M · S₀ · D` (`S₀` keeps the undelayed channels).
    pub fn feedthrough(&self) -> DMatrix<f64> {
        let mut d = self.rational.d.clone();
        for (i, &k) in self.delays.iter().enumerate() {
            if k > 0 {
                d.row_mut(i).fill(0.0);
            }
        }
        &self.mix * d
    }

    /// `true` if the feed-through is not zero.
    pub fn has_feedthrough(&self) -> bool {
        self.feedthrough().iter().any(|&v| v != 0.0)
    }

    /// The same model with the rational part mapped by `f` (e.g. discretised).
    ///
    /// # Errors
    /// What `f` or [`DelayedSs::new`] refuse.
    pub fn map_rational(&self, f: impl FnOnce(&StateSpace) -> Result<StateSpace>) -> Result<DelayedSs> {
        DelayedSs::new(f(&self.rational)?, self.delays.clone(), self.mix.clone(), self.outputs.clone())
    }

    /// `M · diag(z^{−d}) · R(z)` at the complex point `z`.
    ///
    /// # Errors
    /// A pole of `R` at `z`.
    pub fn eval_at(&self, z: C64) -> Result<DMatrix<C64>> {
        let r = self.rational.eval_at(z)?;
        Ok(self.combine(r, |d| z.powi(-(d as i32))))
    }

    /// `M · diag(e^{−jθd}) · r` from the rational part's response `r` at `z = e^{jθ}`.
    pub fn on_circle(&self, r: DMatrix<C64>, theta: f64) -> DMatrix<C64> {
        self.combine(r, |d| C64::from_polar(1.0, -theta * d as f64))
    }

    fn combine(&self, mut r: DMatrix<C64>, delay: impl Fn(usize) -> C64) -> DMatrix<C64> {
        for (i, &d) in self.delays.iter().enumerate() {
            if d > 0 {
                let f = delay(d);
                r.row_mut(i).iter_mut().for_each(|v| *v *= f);
            }
        }
        self.mix.map(|v| C64::new(v, 0.0)) * r
    }

    /// The frequency response at `freq_hz` (Hz), the delays as `e^{−j2πf·dt·d}` exactly (the
    /// phase `2πf·dt·d` formed in one product, not as a power of `z`).
    ///
    /// # Errors
    /// A pole of `R` on a line.
    pub fn frequency_response(&self, freq_hz: &[f64]) -> Result<Vec<DMatrix<C64>>> {
        let ev = FrequencyEvaluator::new(&self.rational);
        let points: Vec<C64> = freq_hz.iter().map(|&f| self.domain().point(f)).collect();
        let r = ev.at_all(&points)?;
        let dt = self.domain().dt().unwrap_or(0.0);
        Ok(r.into_iter()
            .zip(freq_hz)
            .map(|(r, &f)| {
                self.combine(r, |d| C64::from_polar(1.0, -std::f64::consts::TAU * f * dt * d as f64))
            })
            .collect())
    }

    /// The shift-register realisation `e → u` (`n + Σd` states): `s₁⁺ = c_i`, `s_{j+1}⁺ = s_j`,
    /// `w_i = s_{d_i}`.
    ///
    /// # Errors
    /// More than [`DENSE_DELAY_LIMIT`] delay samples (the realisation is refused, not built).
    pub fn to_dense(&self) -> Result<StateSpace> {
        let total = self.total_delay();
        if total > DENSE_DELAY_LIMIT {
            return Err(Error::usage(format!(
                "a delay of {total} samples is not realised as {total} states (limit {DENSE_DELAY_LIMIT})"
            )));
        }
        self.realise()
    }

    /// [`DelayedSs::to_dense`] without the limit (tests compare the two forms beyond it).
    ///
    /// # Errors
    /// As [`DelayedSs::to_dense`], without the size limit.
    #[doc(hidden)]
    pub fn realise(&self) -> Result<StateSpace> {
        let total = self.total_delay();
        let r = &self.rational;
        let (n, m, nc) = (r.n_states(), r.n_inputs(), r.n_outputs());
        let nn = n + total;
        let mut a = DMatrix::zeros(nn, nn);
        let mut b = DMatrix::zeros(nn, m);
        // w = Wx·x + We·e
        let mut wx = DMatrix::zeros(nc, nn);
        let mut we = DMatrix::zeros(nc, m);
        a.view_mut((0, 0), (n, n)).copy_from(&r.a);
        b.view_mut((0, 0), (n, m)).copy_from(&r.b);
        let mut o = n;
        for (i, &d) in self.delays.iter().enumerate() {
            if d == 0 {
                wx.view_mut((i, 0), (1, n)).copy_from(&r.c.row(i));
                we.row_mut(i).copy_from(&r.d.row(i));
                continue;
            }
            a.view_mut((o, 0), (1, n)).copy_from(&r.c.row(i));
            b.row_mut(o).copy_from(&r.d.row(i));
            for j in 1..d {
                a[(o + j, o + j - 1)] = 1.0;
            }
            wx[(i, o + d - 1)] = 1.0;
            o += d;
        }
        StateSpace::new(
            a,
            b,
            &self.mix * wx,
            &self.mix * we,
            r.domain,
            r.inputs.clone(),
            self.outputs.clone(),
        )
    }
}

/// The running state of a [`DelayedSs`]: the rational part's state and one ring buffer per
/// delayed channel.
#[derive(Debug, Clone)]
pub struct DelayedRun {
    x: DVector<f64>,
    x1: DVector<f64>,
    c: DVector<f64>,
    w: DVector<f64>,
    rings: Vec<Vec<f64>>,
    pos: Vec<usize>,
}

impl DelayedRun {
    /// At rest.
    pub fn new(k: &DelayedSs) -> DelayedRun {
        let n = k.rational.n_states();
        let nc = k.rational.n_outputs();
        DelayedRun {
            x: DVector::zeros(n),
            x1: DVector::zeros(n),
            c: DVector::zeros(nc),
            w: DVector::zeros(nc),
            rings: k.delays.iter().map(|&d| vec![0.0; d]).collect(),
            pos: vec![0; nc],
        }
    }

    /// The rational part's state.
    pub fn state(&self) -> &DVector<f64> {
        &self.x
    }

    /// The whole state: the rational part's, then each buffer from its oldest sample on.
    pub fn state_vector(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.x.iter().copied().collect();
        for (r, &p) in self.rings.iter().zip(&self.pos) {
            v.extend_from_slice(&r[p..]);
            v.extend_from_slice(&r[..p]);
        }
        v
    }

    /// `u = M w` at this sample for input `e` (the undelayed channels `c_i = C_i x + D_i e`,
    /// the delayed ones from their buffers). With zero feed-through `e` does not matter.
    pub fn output(&mut self, k: &DelayedSs, e: &DVector<f64>, u: &mut DVector<f64>) {
        let r = &k.rational;
        self.c.gemv(1.0, &r.c, &self.x, 0.0);
        self.c.gemv(1.0, &r.d, e, 1.0);
        for (i, &d) in k.delays.iter().enumerate() {
            self.w[i] = if d == 0 { self.c[i] } else { self.rings[i][self.pos[i]] };
        }
        u.gemv(1.0, &k.mix, &self.w, 0.0);
    }

    /// Advance one sample with input `e`: push `c = C x + D e` into the buffers, `x ← A x + B e`.
    pub fn advance(&mut self, k: &DelayedSs, e: &DVector<f64>) {
        let r = &k.rational;
        self.c.gemv(1.0, &r.c, &self.x, 0.0);
        self.c.gemv(1.0, &r.d, e, 1.0);
        for (i, &d) in k.delays.iter().enumerate() {
            if d > 0 {
                self.rings[i][self.pos[i]] = self.c[i];
                self.pos[i] = (self.pos[i] + 1) % d;
            }
        }
        self.x1.gemv(1.0, &r.a, &self.x, 0.0);
        self.x1.gemv(1.0, &r.b, e, 1.0);
        std::mem::swap(&mut self.x, &mut self.x1);
    }
}
