//! The loop gain between measured lines: local rational interpolation.
//!
//! Margins of a loop known at sparse lines are only as good as the interpolant between the lines.
//! Loop gains of lumped systems are rational in `s = jω`; so between lines `k` and `k + 1` the loop
//! gain is taken as the strictly proper real rational function of degree `p`
//!
//! `R(s) = (n_0 + n_1 s̃ + … + n_{p−1} s̃^{p−1}) / (d_0 + d_1 s̃ + … + d_{p−1} s̃^{p−1} + s̃^p)`,
//! `s̃ = s/ω_0`,
//!
//! through the `p` nearest lines (`2p` real conditions `N(s̃_i) − L_i D(s̃_i) = 0` for `2p` real
//! unknowns; `ω_0` the interval's geometric centre for conditioning). Because the coefficients
//! are real the interpolant also passes through the conjugate lines at `−jω`, so `p` lines fix a
//! degree-`p` function: the interpolant is **exact** for every strictly proper loop of degree
//! `≤ p` (an integrator with two lags, a lightly damped resonance with an integrator, ...), and
//! locally accurate for delays and higher orders. This is the local form of the Loewner /
//! rational interpolation of Antoulas & Anderson (IMA J. Math. Control Inf. 3, 1986) and of the
//! AAA algorithm (Nakatsukasa, Sète & Trefethen, SIAM J. Sci. Comput. 40, 2018), restricted to
//! real coefficients.
//!
//! The **primary** interpolant uses four lines (`k − 1 … k + 2`, symmetric about the interval
//! away from the band's ends), the **alternate** the three nearest; their difference at a
//! crossing is the grid-error estimate (a difference of two interpolants of different order:
//! it mostly measures the error of the lower one, so it overestimates the primary's error).
//! Where a rational interpolant is singular or has a pole near the interval (it then swings far
//! above the lines), the quadratic in `ln f` of `ln|L|` and of the unwrapped phase through the
//! nearest three lines is used instead; the margins also use the quadratic where the primary and
//! alternate interpolants disagree by more than 1 % (noisy lines: exact interpolation follows the
//! noise into swings between the lines, see `margins::AGREEMENT`). Measured on 24 loops (docs/benchmarks.md): more
//! accurate than python-control's cubic spline of the FRD on the same lines.

use crate::C64;
use nalgebra::{DMatrix, DVector};

/// How many sub-points per interval a crossing or peak is searched at before it is refined.
pub const SUBPOINTS: usize = 16;

/// The loop gain at lines `freq_hz` (positive, increasing) with its unwrapped phase.
pub struct Lines<'a> {
    /// Frequencies in Hz.
    pub freq_hz: &'a [f64],
    /// `L` at the lines.
    pub l: &'a [C64],
    /// `ln f`.
    pub x: Vec<f64>,
    /// `ln |L|`.
    pub lnmag: Vec<f64>,
    /// The phase in radians, unwrapped along the lines.
    pub phase: Vec<f64>,
}

impl<'a> Lines<'a> {
    /// The lines (the caller has checked `freq_hz` positive and increasing, lengths equal).
    pub fn new(freq_hz: &'a [f64], l: &'a [C64]) -> Self {
        let x = freq_hz.iter().map(|f| f.ln()).collect();
        let lnmag = l.iter().map(|v| v.norm().max(1e-300).ln()).collect();
        let phase = crate::numerics::phase::unwrapped_phase_deg(l).into_iter().map(f64::to_radians).collect();
        Lines { freq_hz, l, x, lnmag, phase }
    }

    /// Number of lines.
    pub(crate) fn len(&self) -> usize {
        self.l.len()
    }

    /// The interpolant of interval `[k, k + 1]` of the given order, with the `ln f` and values of
    /// its [`SUBPOINTS`]` + 1` sub-points (the ends are the lines themselves). A rational
    /// interpolant that swings far above the lines inside the interval (a pole near the axis) is
    /// replaced by the quadratic.
    pub fn local(&self, k: usize, order: Order) -> (Local, Vec<f64>, Vec<C64>) {
        let n = self.len();
        let p = match order {
            Order::Primary => 4,
            Order::Alternate => 3,
            Order::Quadratic => 0,
        }
        .min(n);
        let (x0, x1) = (self.x[k], self.x[k + 1]);
        let xs: Vec<f64> = (0..=SUBPOINTS).map(|j| x0 + (x1 - x0) * j as f64 / SUBPOINTS as f64).collect();
        let values = |local: &Local| -> Vec<C64> {
            let mut v: Vec<C64> = xs[1..SUBPOINTS].iter().map(|x| local.eval(x.exp())).collect();
            v.insert(0, self.l[k]);
            v.push(self.l[k + 1]);
            v
        };
        let idx = window(n, k, p, &self.x);
        let w0 = (self.freq_hz[k] * self.freq_hz[k + 1]).sqrt() * std::f64::consts::TAU;
        let points: Vec<(f64, C64)> =
            idx.iter().map(|&i| (std::f64::consts::TAU * self.freq_hz[i], self.l[i])).collect();
        if p >= 2
            && let Some(r) = Rational::through(&points, w0)
        {
            let local = Local::Rational(r);
            let v = values(&local);
            let top = self.l[k].norm_sqr().max(self.l[k + 1].norm_sqr());
            if v.iter().all(|z| z.is_finite() && z.norm_sqr() <= 100.0 * top) {
                return (local, xs, v);
            }
        }
        let local = Local::Quadratic(self.quadratic(k));
        let v = values(&local);
        (local, xs, v)
    }

    fn quadratic(&self, k: usize) -> Quadratic {
        let n = self.len();
        let idx = if n < 3 { vec![k, k + 1] } else { window(n, k, 3, &self.x) };
        let pick = |v: &[f64]| idx.iter().map(|&i| (self.x[i], v[i])).collect::<Vec<_>>();
        Quadratic { lnmag: pick(&self.lnmag), phase: pick(&self.phase) }
    }
}

/// The primary (four lines) or the alternate (three lines) rational interpolant, or the quadratic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Order {
    /// Degree 4 through the four lines around the interval.
    Primary,
    /// Degree 3 through the three nearest lines.
    Alternate,
    /// The quadratics in `ln f` of `ln|L|` and of the phase through the three nearest lines.
    Quadratic,
}

/// `p` consecutive line indices around interval `[k, k + 1]`: as symmetric as the band allows;
/// for odd `p` the extra line on the side nearer the interval (in `ln f`).
#[doc(hidden)]
pub fn window(n: usize, k: usize, p: usize, x: &[f64]) -> Vec<usize> {
    let p = p.min(n);
    let mut lo = k as isize - (p as isize - 2) / 2;
    if p % 2 == 1 && p >= 3 {
        // one extra line: left if the left neighbour is nearer than the right one
        let left_gap = if k > 0 { x[k] - x[k - 1] } else { f64::INFINITY };
        let right_gap = if k + 2 < n { x[k + 2] - x[k + 1] } else { f64::INFINITY };
        lo = if left_gap <= right_gap {
            k as isize - 1 - (p as isize - 3) / 2
        } else {
            k as isize - (p as isize - 3) / 2
        };
    }
    let lo = lo.clamp(0, (n - p) as isize) as usize;
    (lo..lo + p).collect()
}

/// One interval's interpolant.
#[derive(Debug, Clone)]
pub enum Local {
    /// The local rational interpolant (module doc).
    Rational(Rational),
    /// The fallback: quadratics in `ln f` of `ln|L|` and of the phase.
    Quadratic(Quadratic),
}

impl Local {
    /// The loop gain at `f` Hz.
    pub fn eval(&self, f_hz: f64) -> C64 {
        match self {
            Local::Rational(r) => r.eval(std::f64::consts::TAU * f_hz),
            Local::Quadratic(q) => {
                let x = f_hz.ln();
                C64::from_polar(lagrange(&q.lnmag, x).exp(), lagrange(&q.phase, x))
            }
        }
    }

    /// Whether the rational interpolant was used.
    pub fn is_rational(&self) -> bool {
        matches!(self, Local::Rational(_))
    }
}

/// A strictly proper real rational function in `s̃ = jω/ω_0` (module doc).
#[derive(Debug, Clone)]
pub struct Rational {
    /// Numerator coefficients, ascending powers of `s̃`.
    num: Vec<f64>,
    /// Denominator coefficients, ascending, the leading (monic) one included.
    den: Vec<f64>,
    /// Scaling frequency in rad/s.
    w0: f64,
}

impl Rational {
    /// Through the points `(ω_i, L_i)` (distinct positive `ω`): `None` when the interpolation
    /// system is singular or the result not finite.
    pub fn through(points: &[(f64, C64)], w0: f64) -> Option<Rational> {
        let p = points.len();
        let mut a = DMatrix::<f64>::zeros(2 * p, 2 * p);
        let mut b = DVector::<f64>::zeros(2 * p);
        for (i, &(w, l)) in points.iter().enumerate() {
            let s = C64::new(0.0, w / w0);
            let mut sj = C64::new(1.0, 0.0);
            for j in 0..p {
                // N(s) − L·D(s) = L s^p: unknowns n_j (columns 0..p) and d_j (columns p..2p)
                let ln = -l * sj;
                a[(2 * i, j)] = sj.re;
                a[(2 * i + 1, j)] = sj.im;
                a[(2 * i, p + j)] = ln.re;
                a[(2 * i + 1, p + j)] = ln.im;
                sj *= s;
            }
            let rhs = l * sj;
            b[2 * i] = rhs.re;
            b[2 * i + 1] = rhs.im;
        }
        let lu = a.lu();
        let c = lu.solve(&b)?;
        if c.iter().any(|v| !v.is_finite()) {
            return None;
        }
        // a nearly singular system gives a solution that does not reproduce the lines
        let r = Rational { num: c.rows(0, p).iter().copied().collect(), den: den(&c, p), w0 };
        let ok = points.iter().all(|&(w, l)| (r.eval(w) - l).norm() <= 1e-6 * (l.norm() + 1e-300));
        ok.then_some(r)
    }

    /// `R(jω)`.
    pub fn eval(&self, w: f64) -> C64 {
        let s = C64::new(0.0, w / self.w0);
        crate::numerics::complex::div(horner(&self.num, s), horner(&self.den, s))
    }
}

fn den(c: &DVector<f64>, p: usize) -> Vec<f64> {
    let mut d: Vec<f64> = c.rows(p, p).iter().copied().collect();
    d.push(1.0);
    d
}

fn horner(c: &[f64], s: C64) -> C64 {
    c.iter().rev().fold(C64::new(0.0, 0.0), |acc, &v| acc * s + v)
}

/// Quadratics (or a line, with two points) through `(x, y)` points.
#[derive(Debug, Clone)]
pub struct Quadratic {
    lnmag: Vec<(f64, f64)>,
    phase: Vec<(f64, f64)>,
}

/// The Lagrange polynomial through `pts` at `x`.
fn lagrange(pts: &[(f64, f64)], x: f64) -> f64 {
    pts.iter()
        .enumerate()
        .map(|(i, &(xi, yi))| {
            yi * pts
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, &(xj, _))| (x - xj) / (xi - xj))
                .product::<f64>()
        })
        .sum()
}

/// One interval's interpolant on its sub-points: `ln f`, `L`, and the phase continued from the
/// line's unwrapped phase.
#[doc(hidden)]
pub struct Sub {
    pub(crate) x: Vec<f64>,
    pub(crate) l: Vec<C64>,
    pub(crate) phase: Vec<f64>,
    pub(crate) local: Local,
}

impl Sub {
    pub(crate) fn new(lines: &Lines<'_>, k: usize, order: Order) -> Sub {
        let (local, x, l) = lines.local(k, order);
        let mut phase: Vec<f64> = Vec::with_capacity(SUBPOINTS + 1);
        phase.push(lines.phase[k]);
        for j in 1..SUBPOINTS {
            phase.push(phase[j - 1] + crate::numerics::complex::arg_ratio(l[j], l[j - 1]));
        }
        // the ends are the lines themselves, so neighbouring intervals agree there
        phase.push(lines.phase[k + 1]);
        Sub { x, l, phase, local }
    }

    /// The interpolant at `x = ln f` inside sub-interval `j`, with its continued phase.
    fn at(&self, j: usize, x: f64) -> (C64, f64) {
        let v = self.local.eval(x.exp());
        (v, self.phase[j] + crate::numerics::complex::arg_ratio(v, self.l[j]))
    }

    /// Roots of `g(value, phase) − target` over the sub-points: `(x, L, phase)` at each. A
    /// sub-point where `g` is exactly 0 (a crossing, or a tangent, exactly at a line) is a root
    /// there, counted once: in the sub-interval it starts, and the interval's last point only
    /// when `include_end` (the last interval of the data), so neighbouring intervals never both
    /// report a line.
    pub(crate) fn roots(&self, g: impl Fn(C64, f64) -> f64, include_end: bool) -> Vec<(f64, C64, f64)> {
        let mut out = Vec::new();
        for j in 0..SUBPOINTS {
            let (ga, gb) = (g(self.l[j], self.phase[j]), g(self.l[j + 1], self.phase[j + 1]));
            if ga == 0.0 {
                out.push((self.x[j], self.l[j], self.phase[j]));
                continue;
            }
            if gb == 0.0 {
                if j + 1 == SUBPOINTS && include_end {
                    out.push((self.x[j + 1], self.l[j + 1], self.phase[j + 1]));
                }
                continue;
            }
            if (ga > 0.0) == (gb > 0.0) {
                continue;
            }
            // Illinois regula falsi: bracketing, superlinear
            let (mut a, mut b, mut fa, mut fb) = (self.x[j], self.x[j + 1], ga, gb);
            let mut side = 0;
            let mut x = 0.5 * (a + b);
            for _ in 0..100 {
                let prev = x;
                x = if fa != fb { (a * fb - b * fa) / (fb - fa) } else { 0.5 * (a + b) };
                if !(x > a && x < b) {
                    x = 0.5 * (a + b);
                }
                let (v, ph) = self.at(j, x);
                let fx = g(v, ph);
                if fx == 0.0
                    || (b - a) <= 1e-15 * b.abs().max(1.0)
                    || (x - prev).abs() <= 1e-15 * x.abs().max(1.0)
                {
                    break;
                }
                if (fx >= 0.0) == (fa >= 0.0) {
                    a = x;
                    fa = fx;
                    if side == -1 {
                        fb *= 0.5;
                    }
                    side = -1;
                } else {
                    b = x;
                    fb = fx;
                    if side == 1 {
                        fa *= 0.5;
                    }
                    side = 1;
                }
            }
            let (v, ph) = self.at(j, x);
            // a sign change across the interval's end where the interpolant's continued phase and
            // the lines' unwrapped phase differ by a turn is a jump, not a root
            if g(v, ph).abs() <= 1e-6 * (ga.abs() + gb.abs()).max(1e-12) + 1e-9 {
                out.push((x, v, ph));
            }
        }
        out
    }

    /// The largest `h(L)` over the sub-points, refined by a parabola through the best three.
    pub(crate) fn peak(&self, h: impl Fn(C64) -> f64) -> (f64, f64) {
        let v: Vec<f64> = self.l.iter().map(|&l| h(l)).collect();
        let (j, &best) = v.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).expect("sub-points");
        if j == 0 || j == SUBPOINTS {
            return (best, self.x[j]);
        }
        if let Some((xv, _)) =
            parabola_vertex([self.x[j - 1], self.x[j], self.x[j + 1]], [v[j - 1], v[j], v[j + 1]])
        {
            let yv = h(self.local.eval(xv.exp()));
            if yv > best {
                return (yv, xv);
            }
        }
        (best, self.x[j])
    }
}

/// The vertex `(x, y)` of the parabola through three points when it is a maximum strictly
/// between the outer two.
#[doc(hidden)]
pub fn parabola_vertex([x0, x1, x2]: [f64; 3], [y0, y1, y2]: [f64; 3]) -> Option<(f64, f64)> {
    let d = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d;
    let xv = -b / (2.0 * a);
    let c = y0 - a * x0 * x0 - b * x0;
    (a < 0.0 && xv > x0 && xv < x2).then_some((xv, a * xv * xv + b * xv + c))
}
