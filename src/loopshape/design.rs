//! A loop-shaping design on measured FRFs: the controller structure `T_u · diag(C_i) · T_y`, the
//! loops' closing order, and every analysis of it — SISO margins per loop (sequential loop
//! closing, eq. 5.13), loop-at-a-time margins of the MIMO loop, margin intervals from the FRF
//! std, and the full closed loop with its generalised Nyquist verdict.
//!
//! Each loop `i` sees the decoupled plant `G_d = T_y G T_u` (eq. 5.8): `L_i = (G_d)_ii C_i`, or,
//! with loops closed before it, `L_i = G_eq C_i` with `G_eq` from [`super::slc`].

use super::margins::{self, Margins, WorstCase};
use super::slc;
use crate::C64;
use crate::control::closed_loop;
use crate::control::nyquist::{self, NyquistVerdict};
use crate::control::{Design, MimoController};
use crate::error::{Error, Result};
use crate::frf::Frf;
use crate::numerics::linalg::sigma_max;
use crate::rng::{SeededRng, Stream};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// The margins of one loop over all FRFs.
#[derive(Debug, Clone)]
pub struct LoopAnalysis {
    /// Loop (0-based).
    pub index: usize,
    /// Loops closed while this one is shaped (0-based).
    pub closed_before: Vec<usize>,
    /// Per FRF: the positive lines and `L` there.
    pub gains: Vec<(Vec<f64>, Vec<C64>)>,
    /// Per FRF: the margins.
    pub margins: Vec<Margins>,
    /// Worst case over the FRFs.
    pub worst: WorstCase,
}

/// A two-sided interval `[lo, hi]`.
pub type Interval = [f64; 2];

/// Margin intervals from samples of an FRF's confidence region.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MarginIntervals {
    /// Two-sided level, e.g. 0.95.
    pub level: f64,
    /// Number of sampled FRFs.
    pub samples: usize,
    /// The phase margin nearest to instability (over the samples with a gain crossover; absent
    /// when fewer than half the samples have one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub phase_margin_deg: Option<Interval>,
    /// Samples without a gain crossover in the band.
    pub without_gain_crossover: usize,
    /// Smallest upper gain margin in dB (over the samples with one; absent when fewer than half
    /// the samples have one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gain_margin_db: Option<Interval>,
    /// Samples without an upper gain margin in the band.
    pub without_gain_margin: usize,
    /// `‖S‖∞` in dB; never below what the lines prove: the largest over the lines of the
    /// smallest `|S|` each takes over the samples.
    pub ms_db: Interval,
    /// `‖T‖∞` in dB.
    pub mt_db: Interval,
    /// Disk margin `α`.
    pub disk_alpha: Interval,
}

/// The full closed loop on one FRF.
#[derive(Debug, Clone)]
pub struct ClosedLoopAnalysis {
    /// The positive lines.
    pub freq_hz: Vec<f64>,
    /// `T(f)` per line (`ny × ny`).
    pub t: Vec<DMatrix<C64>>,
    /// `S(f)` per line (`ny × ny`).
    pub s: Vec<DMatrix<C64>>,
    /// `K S` per line (`nu × ny`).
    pub ks: Vec<DMatrix<C64>>,
    /// `S G` per line (`ny × nu`).
    pub sg: Vec<DMatrix<C64>>,
    /// `det(I + L)` per line.
    pub det: Vec<C64>,
    /// Peaks of `σ̄(S)`, `σ̄(T)`, `σ̄(KS)`, `σ̄(SG)`.
    pub peaks: ClosedLoopPeaks,
    /// Peak `|T_ij|` per element (`[output][reference]`).
    pub t_elements: Vec<Vec<margins::Peak>>,
    /// The generalised Nyquist verdict.
    pub nyquist: NyquistVerdict,
}

/// Peak singular values of the closed-loop matrices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClosedLoopPeaks {
    /// `max σ̄(S)`.
    pub s: margins::Peak,
    /// `max σ̄(T)`.
    pub t: margins::Peak,
    /// `max σ̄(K S)`.
    pub ks: margins::Peak,
    /// `max σ̄(S G)`.
    pub sg: margins::Peak,
}

fn peak_of(freq: &[f64], v: &[f64]) -> margins::Peak {
    let (k, &x) = v.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("lines");
    // an element that is exactly zero (a triangular plant) gets the floor of −6000 dB
    margins::Peak { value: x, db: 20.0 * x.max(1e-300).log10(), f_hz: freq[k] }
}

/// Percentile of sorted `v` at `q ∈ [0, 1]` (linear between order statistics).
fn percentile(v: &[f64], q: f64) -> f64 {
    let pos = q * (v.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos - pos.floor());
    if i + 1 < v.len() { v[i] + frac * (v[i + 1] - v[i]) } else { v[i] }
}

/// The basic ("reflected") bootstrap interval `[2θ̂ − q_{1−a}, 2θ̂ − q_a]` of the estimate `est`
/// from the sampled values `v` (Davison & Hinkley 1997, eq. 5.6): unlike the plain percentile
/// interval it removes the first-order bias of peak statistics such as `‖S‖∞`, whose samples
/// around a noisy estimate are pushed up once more by the noise. The percentile interval when
/// the estimate itself has no value. Widened to contain the estimate, and cut to `[floor, ceil]`
/// (bounds the lines themselves prove, see [`Design::intervals`]).
fn interval(mut v: Vec<f64>, est: Option<f64>, level: f64, floor: f64, ceil: f64) -> Option<Interval> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let a = (1.0 - level) / 2.0;
    let (lo, hi) = (percentile(&v, a), percentile(&v, 1.0 - a));
    let [lo, hi] = match est {
        Some(e) => [(2.0 * e - hi).min(e), (2.0 * e - lo).max(e)],
        None => [lo, hi],
    };
    Some([lo.max(floor).min(ceil), hi.min(ceil).max(floor)])
}

/// `iv` widened on both sides by the grid-error estimate `e` of the margin (the noise interval
/// does not see the interpolation error between lines).
fn widen(iv: Interval, e: f64) -> Interval {
    [iv[0] - e, iv[1] + e]
}

/// The largest over the lines of the smallest value each line takes over the draws,
/// `per_line[line][draw]`: the peak over the band is at least the value at every line, so it lies
/// below this only if some line's true value lies below all of its draws (for the lines near the
/// peak, each about as likely as a 2.8σ deviation with 200 draws).
fn proven_floor(per_line: &[Vec<f64>]) -> f64 {
    per_line.iter().map(|v| v.iter().copied().fold(f64::INFINITY, f64::min)).fold(f64::NEG_INFINITY, f64::max)
}

impl Design {
    /// Loop `i`'s gain on `frf` with the loops `closed` closed: `(lines, L)` at the positive lines.
    ///
    /// # Errors
    /// A loop without a controller, a controller that cannot be evaluated, or a singular equivalent
    /// plant at a line.
    pub fn loop_gain(
        &self,
        frf: &Frf,
        mc: &MimoController,
        i: usize,
        closed: &[usize],
    ) -> Result<(Vec<f64>, Vec<C64>)> {
        let d = self.diagonals(frf, mc)?;
        self.loop_gain_with(frf, &d, i, closed)
    }

    /// `diag(C_i)` at the positive lines of `frf`, `[line][loop]` — evaluated once and shared by
    /// every loop gain on those lines (and every sampled FRF of [`Design::intervals`]).
    fn diagonals(&self, frf: &Frf, mc: &MimoController) -> Result<Vec<Vec<C64>>> {
        frf.freq_hz.iter().filter(|&&f| f > 0.0).map(|&f| mc.diagonal_at(f)).collect()
    }

    /// [`Design::loop_gain`] with the controllers' values `d` from [`Design::diagonals`].
    fn loop_gain_with(
        &self,
        frf: &Frf,
        d: &[Vec<C64>],
        i: usize,
        closed: &[usize],
    ) -> Result<(Vec<f64>, Vec<C64>)> {
        if self.loops.get(i).is_none_or(Option::is_none) {
            return Err(Error::usage(format!("loop {} has no controller", i + 1)));
        }
        let mut f = Vec::new();
        let mut v = Vec::new();
        for (l, dl) in (0..frf.freq_hz.len()).filter(|&l| frf.freq_hz[l] > 0.0).zip(d) {
            let fl = frf.freq_hz[l];
            let gd = self.decoupled(frf, l);
            let g = if closed.is_empty() {
                gd[(i, i)]
            } else {
                let cc: Vec<C64> = closed.iter().map(|&k| dl[k]).collect();
                slc::equivalent_plant(&gd, &[i], closed, &cc).map_err(|e| e.context(format!("{fl} Hz")))?
                    [(0, 0)]
            };
            f.push(fl);
            v.push(g * dl[i]);
        }
        Ok((f, v))
    }

    /// Margins of every loop in [`Design::order`], each with its [`Design::closed_before`].
    ///
    /// # Errors
    /// An FRF that does not fit the structure, or margins that cannot be computed (see
    /// [`margins::margins_with_skew`]).
    pub fn analyse_loops(&self, frfs: &[Frf]) -> Result<Vec<LoopAnalysis>> {
        if self.full.is_some() {
            return self.full_loops(frfs);
        }
        let mc = self.controller()?;
        let mut out = Vec::new();
        for i in self.order() {
            let closed = self.closed_before(i);
            out.push(self.analyse_loop(frfs, &mc, i, closed)?);
        }
        Ok(out)
    }

    fn analyse_loop(
        &self,
        frfs: &[Frf],
        mc: &MimoController,
        i: usize,
        closed: Vec<usize>,
    ) -> Result<LoopAnalysis> {
        let mut gains = Vec::new();
        let mut per = Vec::new();
        for (k, frf) in frfs.iter().enumerate() {
            self.check(frf).map_err(|e| e.context(self.frf_label(k)))?;
            let (f, l) = self.loop_gain(frf, mc, i, &closed)?;
            per.push(
                margins::margins_with_skew(&f, &l, self.skew)
                    .map_err(|e| e.context(format!("{} loop {}", self.frf_label(k), i + 1)))?,
            );
            gains.push((f, l));
        }
        let worst = margins::worst_case(&per)?;
        Ok(LoopAnalysis { index: i, closed_before: closed, gains, margins: per, worst })
    }

    /// Loop-at-a-time margins of the MIMO loop: each loop broken with every other loop that has a
    /// controller closed (Skogestad & Postlethwaite 2005, §9.1; the disk version is Seiler et al.
    /// 2020's loop-at-a-time disk margin).
    ///
    /// # Errors
    /// As [`Design::analyse_loops`].
    pub fn loop_at_a_time(&self, frfs: &[Frf]) -> Result<Vec<LoopAnalysis>> {
        if self.full.is_some() {
            // a full controller's loops are already loop-at-a-time (at the plant inputs)
            return Ok(Vec::new());
        }
        let mc = self.controller()?;
        let with: Vec<usize> = (0..self.loops.len()).filter(|i| self.loops[*i].is_some()).collect();
        with.iter()
            .map(|&i| {
                let others: Vec<usize> = with.iter().copied().filter(|&k| k != i).collect();
                self.analyse_loop(frfs, &mc, i, others)
            })
            .collect()
    }

    /// A full controller has no loops of its own: loop `i` is broken at plant input `i` with
    /// the other inputs closed, `l_i = L_ii − L_io (I + L_oo)⁻¹ L_oi` of `L = K G` (the
    /// loop-at-a-time margins at the plant input, Skogestad & Postlethwaite 2005, §9.1).
    fn full_loops(&self, frfs: &[Frf]) -> Result<Vec<LoopAnalysis>> {
        let mc = self.controller()?;
        let nu = self.tu.nrows();
        (0..nu)
            .map(|i| {
                let others: Vec<usize> = (0..nu).filter(|&j| j != i).collect();
                let ones = vec![C64::new(1.0, 0.0); others.len()];
                let (mut gains, mut per) = (Vec::new(), Vec::new());
                for (n, frf) in frfs.iter().enumerate() {
                    self.check(frf).map_err(|e| e.context(self.frf_label(n)))?;
                    let (ny, nu, _) = frf.shape();
                    let (mut f, mut v) = (Vec::new(), Vec::new());
                    for l in (0..frf.freq_hz.len()).filter(|&l| frf.freq_hz[l] > 0.0) {
                        let fl = frf.freq_hz[l];
                        let g = DMatrix::from_fn(ny, nu, |o, j| frf.at(o, j, l));
                        let lu = mc.at(fl)? * g;
                        let li = if others.is_empty() {
                            lu[(i, i)]
                        } else {
                            slc::equivalent_plant(&lu, &[i], &others, &ones)
                                .map_err(|e| e.context(format!("{fl} Hz")))?[(0, 0)]
                        };
                        f.push(fl);
                        v.push(li);
                    }
                    per.push(
                        margins::margins_with_skew(&f, &v, self.skew)
                            .map_err(|e| e.context(format!("{} plant input {}", self.frf_label(n), i + 1)))?,
                    );
                    gains.push((f, v));
                }
                let worst = margins::worst_case(&per)?;
                Ok(LoopAnalysis { index: i, closed_before: others, gains, margins: per, worst })
            })
            .collect()
    }

    /// Intervals of loop `i`'s margins on `frf` (closed loops as in [`Design::closed_before`]) from
    /// `samples` draws `G + σ_G·w` of the FRF, `w` circular complex normal with `E|w|² = 1` per
    /// element and line (the std's definition), at two-sided `level`, as basic bootstrap
    /// intervals around the margins of the FRF itself. `None` without std.
    ///
    /// # Errors
    /// Fewer than 2 samples, a level outside (0, 1), and what the loop gain and margins refuse.
    ///
    /// # Panics
    /// Never: `samples ≥ 2` draws always give the intervals of `‖S‖∞`, `‖T‖∞` and `α`.
    pub fn intervals(
        &self,
        frf: &Frf,
        i: usize,
        samples: usize,
        level: f64,
        seed: u64,
    ) -> Result<Option<MarginIntervals>> {
        let Some(std) = &frf.std else { return Ok(None) };
        if self.full.is_some() {
            return Ok(None);
        }
        if samples < 2 || !(level > 0.0 && level < 1.0) {
            return Err(Error::usage("margin intervals need ≥ 2 samples and a level in (0, 1)"));
        }
        let mc = self.controller()?;
        let closed = self.closed_before(i);
        let d = self.diagonals(frf, &mc)?;
        let (f0, l0) = self.loop_gain_with(frf, &d, i, &closed)?;
        let m0 = margins::margins_with_skew(&f0, &l0, self.skew)?;
        let mut rng = SeededRng::new(seed, Stream::FrfSampling);
        let (mut pm, mut gm, mut ms, mut mt, mut alpha) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        // |S|, |T| and the disk function per line and draw: what the lines prove about the peaks
        let mut at_lines = vec![vec![Vec::with_capacity(samples); f0.len()]; 3];
        let mut draw = frf.clone();
        draw.std = None;
        draw.confidence = None;
        for _ in 0..samples {
            for (v, (g, s)) in draw.response.iter_mut().zip(frf.response.iter().zip(std)) {
                let h = std::f64::consts::FRAC_1_SQRT_2 * s;
                *v = g + C64::new(h * rng.normal(), h * rng.normal());
            }
            let (f, l) = self.loop_gain_with(&draw, &d, i, &closed)?;
            let m = margins::margins_with_skew(&f, &l, self.skew)?;
            if let Some(p) = m.phase_margin {
                pm.push(p.phase_margin_deg);
            }
            if let Some(g) = m.gain_margin {
                gm.push(g.gain_margin_db);
            }
            ms.push(m.ms.db);
            mt.push(m.mt.db);
            alpha.push(m.disk.alpha);
            for (k, v) in l.iter().enumerate() {
                at_lines[0][k].push(1.0 / (1.0 + v).norm());
                at_lines[1][k].push((v / (1.0 + v)).norm());
                at_lines[2][k].push((1.0 / (1.0 + v) + (self.skew - 1.0) / 2.0).norm());
            }
        }
        let floor_db = |v: &[Vec<f64>]| 20.0 * proven_floor(v).log10();
        let (ms_floor, mt_floor) =
            (floor_db(&at_lines[0]).min(m0.ms.db), floor_db(&at_lines[1]).min(m0.mt.db));
        let alpha_ceil = 1.0 / proven_floor(&at_lines[2]);
        let (npm, ngm) = (samples - pm.len(), samples - gm.len());
        // a crossing seen in fewer than half the draws gets no interval: the counts say why
        let most = |v: Vec<f64>| if 2 * v.len() >= samples { Some(v) } else { None };
        let free = (f64::NEG_INFINITY, f64::INFINITY);
        Ok(Some(MarginIntervals {
            level,
            samples,
            phase_margin_deg: most(pm)
                .and_then(|v| {
                    interval(v, m0.phase_margin.as_ref().map(|p| p.phase_margin_deg), level, free.0, free.1)
                })
                .map(|iv| widen(iv, m0.phase_margin.as_ref().map_or(0.0, |p| p.grid_error_deg))),
            without_gain_crossover: npm,
            gain_margin_db: most(gm)
                .and_then(|v| {
                    interval(v, m0.gain_margin.as_ref().map(|g| g.gain_margin_db), level, free.0, free.1)
                })
                .map(|iv| widen(iv, m0.gain_margin.as_ref().map_or(0.0, |g| g.grid_error_db))),
            without_gain_margin: ngm,
            ms_db: interval(ms, Some(m0.ms.db), level, ms_floor, f64::INFINITY).expect("samples"),
            mt_db: interval(mt, Some(m0.mt.db), level, mt_floor, f64::INFINITY).expect("samples"),
            disk_alpha: interval(alpha, Some(m0.disk.alpha), level, 0.0, alpha_ceil.max(m0.disk.alpha))
                .expect("samples"),
        }))
    }

    /// The SISO Nyquist verdict of every analysed loop (`analyses`, as [`Design::analyse_loops`]
    /// returns them) on every FRF: `Z = P − N` for `1 + L_i`, with `m_i` the integrators of
    /// loop `i`'s controller. `P_i` follows the sequential loop-closing argument (Maciejowski
    /// 1989, §4.2; Skogestad & Postlethwaite 2005, §10.6): the first loop closed sees the plant's
    /// `open_loop_unstable` poles, a later loop the `Z` of the system with the loops closed before
    /// it. `None` where that cannot be known from the data: a MIMO plant with unstable poles or
    /// integrators (which element holds them is unknown), or loops closed before with no
    /// conclusive verdict — `det(I + L)` answers for the whole loop then.
    ///
    /// # Errors
    /// Fewer than two lines in a loop gain.
    pub fn loop_verdicts(
        &self,
        analyses: &[LoopAnalysis],
        plant_integrators: usize,
        open_loop_unstable: usize,
    ) -> Result<Vec<Vec<Option<NyquistVerdict>>>> {
        let siso = self.tu.nrows() == 1 && self.ty.ncols() == 1 && self.loops.len() <= 1;
        let mut out: Vec<Vec<Option<NyquistVerdict>>> = Vec::new();
        let full = self.full.as_ref().map(|_| self.controller()).transpose()?;
        for an in analyses {
            let (own, own_unstable) = match &full {
                Some(k) => (k.integrators(), k.unstable_poles()),
                None => {
                    self.loops[an.index].as_ref().map_or((0, 0), |c| (c.integrators(), c.unstable_poles()))
                }
            };
            if self.full.is_some() && !siso {
                // the other inputs are closed through the full K: P of that loop is unknown
                out.push(vec![None; an.gains.len()]);
                continue;
            }
            let m = match (siso, plant_integrators) {
                (true, p) => Some(own + p),
                (false, 0) => Some(own),
                (false, _) => None,
            };
            let mut before = an.closed_before.clone();
            before.sort_unstable();
            let mut per = Vec::new();
            for (k, (f, l)) in an.gains.iter().enumerate() {
                let p: Option<usize> = if before.is_empty() {
                    (siso || open_loop_unstable == 0).then_some(open_loop_unstable)
                } else {
                    // the analysed loop whose closing gives exactly the loops closed before this one
                    analyses.iter().zip(&out).find_map(|(a, v)| {
                        let mut set = a.closed_before.clone();
                        set.push(a.index);
                        set.sort_unstable();
                        (set == before).then(|| v[k].as_ref()).flatten().and_then(|v: &NyquistVerdict| {
                            (v.verdict != nyquist::Verdict::Inconclusive)
                                .then(|| v.closed_loop_unstable.max(0) as usize)
                        })
                    })
                };
                // the loop's own controller poles come on top of what the loop sees
                per.push(match (m, p.map(|p| p + own_unstable)) {
                    (Some(m), Some(p)) => {
                        let one_plus: Vec<C64> = l.iter().map(|v| 1.0 + v).collect();
                        Some(nyquist::generalized_nyquist(f, &one_plus, m, p)?)
                    }
                    _ => None,
                });
            }
            out.push(per);
        }
        Ok(out)
    }

    /// peaks and the generalised Nyquist verdict with `plant_integrators` poles at the origin
    /// besides the controllers' and `open_loop_unstable` right-half-plane poles.
    ///
    /// # Errors
    /// An FRF that does not fit the structure, a singular closed loop at a line, or too few lines
    /// for the Nyquist count.
    pub fn closed_loop(
        &self,
        frf: &Frf,
        plant_integrators: usize,
        open_loop_unstable: usize,
    ) -> Result<ClosedLoopAnalysis> {
        self.check(frf)?;
        let mc = self.controller()?;
        let (ny, nu, _) = frf.shape();
        let (mut freq, mut t, mut det) = (Vec::new(), Vec::new(), Vec::new());
        let (mut s_m, mut ks_m, mut sg_m) = (Vec::new(), Vec::new(), Vec::new());
        let (mut s_v, mut t_v, mut ks_v, mut sg_v) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for l in (0..frf.freq_hz.len()).filter(|&l| frf.freq_hz[l] > 0.0) {
            let f = frf.freq_hz[l];
            let g = DMatrix::from_fn(ny, nu, |o, j| frf.at(o, j, l));
            let cl = closed_loop(&g, &mc.at(f)?).map_err(|e| e.context(format!("{f} Hz")))?;
            s_v.push(sigma_max(&cl.s));
            t_v.push(sigma_max(&cl.t));
            ks_v.push(sigma_max(&cl.ks));
            sg_v.push(sigma_max(&cl.sg));
            freq.push(f);
            det.push(cl.det);
            t.push(cl.t);
            s_m.push(cl.s);
            ks_m.push(cl.ks);
            sg_m.push(cl.sg);
        }
        // P = P_plant + P_controller: an unstable controller's poles are open-loop poles of L
        let nyquist = nyquist::generalized_nyquist(
            &freq,
            &det,
            mc.integrators() + plant_integrators,
            open_loop_unstable + mc.unstable_poles(),
        )?;
        let t_elements = (0..ny)
            .map(|o| {
                (0..ny)
                    .map(|r| peak_of(&freq, &t.iter().map(|m| m[(o, r)].norm()).collect::<Vec<_>>()))
                    .collect()
            })
            .collect();
        let peaks = ClosedLoopPeaks {
            s: peak_of(&freq, &s_v),
            t: peak_of(&freq, &t_v),
            ks: peak_of(&freq, &ks_v),
            sg: peak_of(&freq, &sg_v),
        };
        Ok(ClosedLoopAnalysis {
            freq_hz: freq,
            t,
            s: s_m,
            ks: ks_m,
            sg: sg_m,
            det,
            peaks,
            t_elements,
            nyquist,
        })
    }
}
