//! Static decoupling of measured square MIMO FRFs over many operating points (thesis
//! §5.2.1–5.2.4): interaction measures, ALIGN-based and optimal compensators `T_u`, `T_y`, and
//! the selection over lines and operating points of eq. (5.9).
//!
//! * Interaction matrix `E = (G − Ĝ) Ĝ⁻¹`, `Ĝ = diag(G)` (eq. 5.5) and the µ-interaction
//!   `µ_ΔC(E)` for a diagonal complex Δ ([`mu`]); µ is blind to one-way coupling (a triangular
//!   E has µ = 0), so [`one_way`] `max_{i≠j} |E_ij|` is reported too.
//! * RGA `Λ = G ∘ (G⁻¹)ᵀ` (Bristol 1966) and the condition number `σ̄(G)/σ(G)`.
//! * Compensators: [`align`] (ALIGN on the eigenvectors, on the singular vectors, or directly on
//!   `G`), and [`optimal`] (eq. 5.6).

pub mod align;
mod figures;
pub mod file;
pub mod mu;
mod stage;

use crate::C64;
use crate::control::closed_loop::closed_loop;
use crate::error::{Error, Result};
use crate::frf::Frf;
pub use crate::numerics::linalg::from_rows;
use crate::numerics::linalg::to_rows as rows;
use crate::rng::{SeededRng, Stream};
use align::Compensators;
use nalgebra::{DMatrix, Matrix2};
pub use stage::{CandidateLines, ComparisonController, DecoupleReport, DecoupleRequest, decouple};

/// `E = (G − Ĝ) Ĝ⁻¹` with `Ĝ = diag(G)` (eq. 5.5): `E_ij = G_ij / G_jj` off the diagonal, 0 on it.
///
/// # Errors
/// A zero diagonal element.
pub fn interaction_matrix(g: &DMatrix<C64>) -> Result<DMatrix<C64>> {
    let n = g.nrows();
    if let Some(j) = (0..n).find(|&j| g[(j, j)].norm() == 0.0) {
        return Err(Error::numerical(format!(
            "diagonal element ({}, {}) is zero: E = (G − Ĝ)Ĝ⁻¹ is undefined",
            j + 1,
            j + 1
        )));
    }
    Ok(DMatrix::from_fn(n, n, |i, j| if i == j { C64::new(0.0, 0.0) } else { g[(i, j)] / g[(j, j)] }))
}

/// The µ-interaction `µ_ΔC(E)`: exact for 2 × 2 (`√|E₁₂E₂₁|`), else the upper bound (with the
/// lower bound beside it in [`mu::mu_bounds`]).
pub fn mu_interaction(e: &DMatrix<C64>) -> f64 {
    if e.nrows() == 2 { mu::mu_2x2_zero_diagonal(e) } else { mu::mu_upper(e).0 }
}

/// One-way interaction `max_{i≠j} |E_ij|`.
pub fn one_way(e: &DMatrix<C64>) -> f64 {
    let n = e.nrows();
    (0..n)
        .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
        .map(|(i, j)| e[(i, j)].norm())
        .fold(0.0, f64::max)
}

/// Relative gain array `G ∘ (G⁻¹)ᵀ`.
///
/// # Errors
/// A singular `G`.
pub fn rga(g: &DMatrix<C64>) -> Result<DMatrix<C64>> {
    // RGA(D₁GD₂) = RGA(G) for diagonal D₁, D₂ (Skogestad & Postlethwaite §3.4): rows, then
    // columns, scaled by the power of two nearest their largest entry, so G of any finite size
    // inverts without overflow (and a scaling of G by powers of two changes nothing)
    let mut g = g.clone();
    let pow2 = |m: f64| 1.0 / crate::numerics::pow2_near(m);
    for mut r in g.row_iter_mut() {
        let f = pow2(r.iter().map(|v| v.re.abs().max(v.im.abs())).fold(0.0, f64::max));
        r.iter_mut().for_each(|v| *v *= f);
    }
    for mut c in g.column_iter_mut() {
        let f = pow2(c.iter().map(|v| v.re.abs().max(v.im.abs())).fold(0.0, f64::max));
        c.iter_mut().for_each(|v| *v *= f);
    }
    let inv = g.clone().try_inverse().ok_or_else(|| Error::numerical("G is singular: no RGA"))?;
    Ok(g.component_mul(&inv.transpose()))
}

/// `σ̄(G)/σ(G)`.
///
/// # Errors
/// A matrix whose SVD fails (a non-finite entry).
pub fn condition(g: &DMatrix<C64>) -> Result<f64> {
    let s = crate::numerics::linalg::svd_complex(g)?.s;
    Ok(s[0] / s[s.len() - 1])
}

/// Square FRFs with the same channels and lines, as one `n × n` matrix per (FRF, line).
#[derive(Debug, Clone)]
pub struct PlantSet {
    /// Channel count n.
    pub n: usize,
    /// Lines in Hz (shared).
    pub freq_hz: Vec<f64>,
    /// `g[m][l]`: FRF m at line l.
    pub g: Vec<Vec<DMatrix<C64>>>,
    /// The same as fixed-size matrices when n = 2 (the fast path of the optimisation).
    g2: Option<Vec<Vec<Matrix2<C64>>>>,
}

/// µ and one-way interaction of `T_y G T_u` for 2 × 2, without allocation: with `G_d = T_y G T_u`,
/// `E₁₂ = G_d,12/G_d,22`, `E₂₁ = G_d,21/G_d,11`; `None` when a decoupled diagonal element is 0.
#[doc(hidden)]
pub fn interaction_2x2(g: &Matrix2<C64>, tu: &Matrix2<f64>, ty: &Matrix2<f64>) -> Option<(f64, f64)> {
    let (m4, o2) = interaction_2x2_powers(g, tu, ty)?;
    Some((m4.sqrt().sqrt(), o2.sqrt()))
}

/// `(µ⁴, one-way²)` of `T_y G T_u` (2 × 2): real-times-complex products only, no roots.
#[inline]
fn interaction_2x2_powers(g: &Matrix2<C64>, tu: &Matrix2<f64>, ty: &Matrix2<f64>) -> Option<(f64, f64)> {
    // H = G T_u, then G_d = T_y H
    let h = |i: usize, j: usize| g[(i, 0)] * tu[(0, j)] + g[(i, 1)] * tu[(1, j)];
    let (h00, h01, h10, h11) = (h(0, 0), h(0, 1), h(1, 0), h(1, 1));
    let d = |i: usize, a: C64, b: C64| a * ty[(i, 0)] + b * ty[(i, 1)];
    let (d00, d01) = (d(0, h00, h10), d(0, h01, h11));
    let (d10, d11) = (d(1, h00, h10), d(1, h01, h11));
    let (n00, n11) = (d00.norm_sqr(), d11.norm_sqr());
    if n00 == 0.0 || n11 == 0.0 {
        return None;
    }
    let (e12, e21) = (d01.norm_sqr() / n11, d10.norm_sqr() / n00);
    Some((e12 * e21, e12.max(e21)))
}

impl PlantSet {
    /// Check that every FRF is square with the channels and lines of the first; `names[m]`
    /// labels FRF m in errors.
    ///
    /// # Errors
    /// No FRF, a non-square plant or one smaller than 2×2, FRFs of other channels or lines than the
    /// first, a diagonal element that is zero at a line.
    pub fn new(frfs: &[Frf], names: &[String]) -> Result<PlantSet> {
        let first = frfs.first().ok_or_else(|| Error::usage("no FRF to decouple"))?;
        let (ny, nu, nf) = first.shape();
        if ny != nu || ny < 2 {
            return Err(Error::data(format!(
                "{}: the plant is {ny}×{nu}; decoupling needs a square plant of at least 2×2",
                names[0]
            )));
        }
        for (f, name) in frfs.iter().zip(names).skip(1) {
            if f.inputs != first.inputs || f.outputs != first.outputs {
                return Err(Error::data(format!(
                    "{name}: channels {:?} → {:?} differ from {}'s {:?} → {:?}",
                    f.inputs, f.outputs, names[0], first.inputs, first.outputs
                )));
            }
            if f.freq_hz.len() != nf
                || f.freq_hz.iter().zip(&first.freq_hz).any(|(a, b)| (a - b).abs() > 1e-9 * b.abs())
            {
                return Err(Error::data(format!("{name}: its lines differ from {}'s", names[0])));
            }
        }
        let g: Vec<Vec<DMatrix<C64>>> = frfs
            .iter()
            .map(|f| (0..nf).map(|l| DMatrix::from_fn(ny, nu, |o, i| f.at(o, i, l))).collect())
            .collect();
        let g2 = (ny == 2).then(|| {
            g.iter().map(|gm| gm.iter().map(|x| Matrix2::from_fn(|i, j| x[(i, j)])).collect()).collect()
        });
        let set = PlantSet { n: ny, freq_hz: first.freq_hz.clone(), g, g2 };
        for (m, name) in names.iter().enumerate() {
            for (l, gl) in set.g[m].iter().enumerate() {
                if let Some(j) = (0..ny).find(|&j| gl[(j, j)].norm() == 0.0) {
                    return Err(Error::numerical(format!(
                        "{name}: G({}, {}) is zero at {} Hz: the interaction matrix is undefined",
                        j + 1,
                        j + 1,
                        set.freq_hz[l]
                    )));
                }
            }
        }
        Ok(set)
    }

    /// µ-interaction of `T_y G T_u` for every FRF and line (`[m][l]`); a line where a decoupled
    /// diagonal element vanishes counts as infinite interaction.
    pub fn mu(&self, t: &Compensators) -> Vec<Vec<f64>> {
        self.fast_2x2(t, |m, _| m).unwrap_or_else(|| self.measure(t, mu_interaction))
    }

    /// The 2 × 2 fast path of [`PlantSet::mu`] and [`PlantSet::one_way`].
    fn fast_2x2(&self, t: &Compensators, pick: impl Fn(f64, f64) -> f64) -> Option<Vec<Vec<f64>>> {
        let g2 = self.g2.as_ref()?;
        let tu = Matrix2::from_fn(|i, j| t.tu[(i, j)]);
        let ty = Matrix2::from_fn(|i, j| t.ty[(i, j)]);
        Some(
            g2.iter()
                .map(|gm| {
                    gm.iter()
                        .map(|g| interaction_2x2(g, &tu, &ty).map_or(f64::INFINITY, |(m, o)| pick(m, o)))
                        .collect()
                })
                .collect(),
        )
    }

    /// One-way interaction of `T_y G T_u`, `[m][l]`.
    pub fn one_way(&self, t: &Compensators) -> Vec<Vec<f64>> {
        self.fast_2x2(t, |_, o| o).unwrap_or_else(|| self.measure(t, one_way))
    }

    fn measure(&self, t: &Compensators, f: impl Fn(&DMatrix<C64>) -> f64) -> Vec<Vec<f64>> {
        (0..self.g.len()).map(|m| self.measure_one(m, t, &f)).collect()
    }

    fn measure_one(&self, m: usize, t: &Compensators, f: impl Fn(&DMatrix<C64>) -> f64) -> Vec<f64> {
        self.g[m].iter().map(|g| interaction_matrix(&t.apply(g)).map_or(f64::INFINITY, |e| f(&e))).collect()
    }
}

/// Eq. (5.9): `‖ max_m µ(E_m(ω)) W(ω) ‖₂` over the lines — the score of a pair `(T_u, T_y)`.
pub fn criterion(mu: &[Vec<f64>], weight: &[f64]) -> f64 {
    let nf = weight.len();
    (0..nf).map(|l| (mu.iter().map(|m| m[l]).fold(0.0, f64::max) * weight[l]).powi(2)).sum::<f64>().sqrt()
}

/// `sup_{m, ω} µ(E_m(ω)) W(ω)`.
pub fn sup_weighted(mu: &[Vec<f64>], weight: &[f64]) -> f64 {
    mu.iter().flat_map(|m| m.iter().zip(weight).map(|(v, w)| v * w)).fold(0.0, f64::max)
}

/// How the ALIGN-type compensators are computed from one matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlignMethod {
    /// Eigenvectors of G.
    Eig,
    /// Singular vectors of G.
    Svd,
    /// G itself (pre-compensator only).
    Direct,
}

impl AlignMethod {
    /// Compensators from `G(jω₀)`.
    ///
    /// # Errors
    /// As the chosen method ([`align::align_eig`], [`align::svd`], [`align::align_direct`]).
    pub fn compute(self, g: &DMatrix<C64>) -> Result<Compensators> {
        match self {
            AlignMethod::Eig => align::align_eig(g),
            AlignMethod::Svd => align::svd(g),
            AlignMethod::Direct => align::align_direct(g),
        }
    }
}

/// The chosen compensators and where they were computed.
#[derive(Debug, Clone)]
pub struct Selected {
    /// The compensators.
    pub t: Compensators,
    /// FRF index and line index the candidate came from.
    pub at: (usize, usize),
    /// Eq. (5.9) score.
    pub criterion: f64,
}

/// Eq. (5.9), steps 1–5: candidates at every (FRF, line) in `lines`, scored by the 2-norm over
/// the lines of the worst µ across FRFs; the best is returned. Candidates that cannot be
/// computed (singular eigenvector matrix, ...) are skipped; none left is an error.
///
/// # Errors
/// No line given, or no candidate that can be computed (the last method error).
pub fn select(set: &PlantSet, method: AlignMethod, lines: &[usize], weight: &[f64]) -> Result<Selected> {
    let mut best: Option<Selected> = None;
    let mut last_err = None;
    for m in 0..set.g.len() {
        for &l in lines {
            match method.compute(&set.g[m][l]) {
                Ok(t) => {
                    let c = criterion(&set.mu(&t), weight);
                    if best.as_ref().is_none_or(|b| c < b.criterion) {
                        best = Some(Selected { t, at: (m, l), criterion: c });
                    }
                }
                Err(e) => last_err = Some(e),
            }
        }
    }
    best.ok_or_else(|| last_err.unwrap_or_else(|| Error::usage("no line to compute the compensators at")))
}

/// Unit vector of `ℝⁿ` from `n − 1` hyperspherical angles.
#[doc(hidden)]
pub fn unit_vector(angles: &[f64]) -> Vec<f64> {
    let n = angles.len() + 1;
    let mut v = vec![1.0; n];
    for (k, &a) in angles.iter().enumerate() {
        for item in v.iter_mut().take(k + 1).skip(k) {
            *item *= a.cos();
        }
        for item in v.iter_mut().skip(k + 1) {
            *item *= a.sin();
        }
    }
    v
}

/// Angles of a unit vector (inverse of [`unit_vector`]).
#[doc(hidden)]
pub fn angles_of(v: &[f64]) -> Vec<f64> {
    let n = v.len();
    (0..n - 1)
        .map(|k| {
            let tail = v[k + 1..].iter().map(|x| x * x).sum::<f64>().sqrt();
            if k == n - 2 { v[n - 1].atan2(v[n - 2]) } else { tail.atan2(v[k]) }
        })
        .collect()
}

/// Options of [`optimal`].
#[derive(Debug, Clone)]
pub struct OptimalOptions {
    /// `T_y = I` (pre-compensator only, §5.2.2).
    pub ty_identity: bool,
    /// Weight `ε` of the one-way interaction added to the objective as a tie-breaker (0: pure µ).
    pub one_way_weight: f64,
    /// Random starts besides the given ones.
    pub random_starts: usize,
    /// Seed of the random starts.
    pub seed: u64,
}

/// The result of [`optimal`].
#[derive(Debug, Clone)]
pub struct OptimalResult {
    /// The compensators (normalised).
    pub t: Compensators,
    /// `sup µ·W` reached.
    pub objective: f64,
    /// Starts tried.
    pub starts: usize,
    /// Function evaluations.
    pub evaluations: usize,
}

/// Eq. (5.6) over all FRFs: minimise `sup_{m, ω} µ(E(T_y G_m T_u))·W(ω) + ε·sup one-way` over
/// `T_u`, `T_y`. The rows of `T_y` and the columns of `T_u` are unit vectors parametrised by
/// `n − 1` angles each (4 parameters for 2 × 2, as §5.2.1): those scalings are exactly the ones
/// that leave µ invariant (`T_y → D T_y` gives `E → D E D⁻¹` and `T_u → T_u D` leaves E
/// unchanged). §5.2.1 words it as scaling the rows of `T_u`, which does change µ — the columns
/// are what may be normalised. Nelder–Mead from every start (`starts`, e.g. the ALIGN
/// solutions, plus seeded random ones), keeping the best. For n > 2 the objective uses µ's
/// upper bound at Osborne's balancing ([`mu::mu_upper_balanced`]) rather than the minimised
/// bound, which would put an optimisation inside every evaluation.
///
/// # Errors
/// No start for which every decoupled diagonal element stays non-zero, or compensators that cannot
/// be normalised.
///
/// # Panics
/// Never for a set built by [`PlantSet::new`]: the starts always include the identity.
pub fn optimal(
    set: &PlantSet,
    weight: &[f64],
    starts: &[Compensators],
    opts: &OptimalOptions,
) -> Result<OptimalResult> {
    let n = set.n;
    let per = n - 1;
    let params = if opts.ty_identity { n * per } else { 2 * n * per };
    let build = |x: &[f64]| -> Compensators {
        let mut tu = DMatrix::zeros(n, n);
        for j in 0..n {
            let v = unit_vector(&x[j * per..(j + 1) * per]);
            for i in 0..n {
                tu[(i, j)] = v[i];
            }
        }
        let ty = if opts.ty_identity {
            DMatrix::identity(n, n)
        } else {
            let mut ty = DMatrix::zeros(n, n);
            for i in 0..n {
                let v = unit_vector(&x[(n + i) * per..(n + i + 1) * per]);
                for j in 0..n {
                    ty[(i, j)] = v[j];
                }
            }
            ty
        };
        Compensators { tu, ty }
    };
    let encode = |t: &Compensators| -> Vec<f64> {
        let mut x = Vec::with_capacity(params);
        for j in 0..n {
            let c: Vec<f64> = t.tu.column(j).iter().copied().collect();
            x.extend(angles_of(&c));
        }
        if !opts.ty_identity {
            for i in 0..n {
                let r: Vec<f64> = t.ty.row(i).iter().copied().collect();
                x.extend(angles_of(&r));
            }
        }
        x
    };
    let objective = |x: &[f64]| -> f64 {
        let t = build(x);
        let mut worst: f64 = 0.0;
        let mut worst_one_way: f64 = 0.0;
        if let Some(g2) = &set.g2 {
            let tu = Matrix2::from_fn(|i, j| t.tu[(i, j)]);
            let ty = Matrix2::from_fn(|i, j| t.ty[(i, j)]);
            // in powers (µ⁴·W⁴, one-way²·W²) to keep roots out of the inner loop
            for gm in g2 {
                for (g, w) in gm.iter().zip(weight) {
                    let Some((m4, o2)) = interaction_2x2_powers(g, &tu, &ty) else { return f64::INFINITY };
                    let w2 = w * w;
                    worst = worst.max(m4 * w2 * w2);
                    worst_one_way = worst_one_way.max(o2 * w2);
                }
            }
            return worst.sqrt().sqrt() + opts.one_way_weight * worst_one_way.sqrt();
        }
        for gm in &set.g {
            for (g, w) in gm.iter().zip(weight) {
                let Ok(e) = interaction_matrix(&t.apply(g)) else { return f64::INFINITY };
                // n > 2: the balanced bound (an upper bound of µ, no inner optimisation)
                worst = worst.max(mu::mu_upper_balanced(&e) * w);
                if opts.one_way_weight > 0.0 {
                    worst_one_way = worst_one_way.max(one_way(&e) * w);
                }
            }
        }
        worst + opts.one_way_weight * worst_one_way
    };
    let mut xs: Vec<Vec<f64>> = starts.iter().map(&encode).collect();
    xs.push(encode(&Compensators { tu: DMatrix::identity(n, n), ty: DMatrix::identity(n, n) }));
    let mut rng = SeededRng::new(opts.seed, Stream::Multistart);
    for _ in 0..opts.random_starts {
        xs.push((0..params).map(|_| std::f64::consts::PI * (2.0 * rng.uniform() - 1.0)).collect());
    }
    let mut best: Option<(f64, Vec<f64>)> = None;
    let mut evaluations = 0;
    for x0 in &xs {
        let mut x = x0.clone();
        let mut fx = f64::INFINITY;
        // restarts with shrinking simplices polish the non-smooth (max-type) optimum; the cycle
        // repeats while it still gains (a simplex in many dimensions stalls early)
        for _cycle in 0..6 {
            let before = fx;
            for step in [0.3, 0.03, 0.003] {
                let r =
                    crate::numerics::optim::nelder_mead(objective, &x, step, (1e-12, 1e-12), 3000 * params);
                evaluations += r.evaluations;
                if r.f <= fx {
                    fx = r.f;
                    x = r.x;
                }
            }
            if fx.is_nan() || fx >= 0.5 * before {
                break;
            }
        }
        if best.as_ref().is_none_or(|b| fx < b.0) {
            best = Some((fx, x));
        }
    }
    let (objective_value, x) = best.expect("at least one start");
    if !objective_value.is_finite() {
        return Err(Error::numerical("no compensators keep every decoupled diagonal element non-zero"));
    }
    Ok(OptimalResult {
        t: build(&x).normalised()?,
        objective: objective_value,
        starts: xs.len(),
        evaluations,
    })
}

/// The decoupling methods of §5.2.1–5.2.3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Eq. (5.6) with pre- and post-compensator.
    Optimal,
    /// Eq. (5.6) with `T_y = I` (§5.2.2).
    OptimalPre,
    /// ALIGN on the eigenvectors.
    AlignEig,
    /// ALIGN on the singular vectors.
    Svd,
    /// ALIGN on G (`T_y = I`).
    AlignDirect,
}

impl Method {
    /// Every method, in the order of the thesis' ranking (§5.2.3).
    pub const ALL: [Method; 5] =
        [Method::Optimal, Method::AlignEig, Method::Svd, Method::OptimalPre, Method::AlignDirect];

    /// Name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Optimal => "optimal",
            Method::OptimalPre => "optimal-pre",
            Method::AlignEig => "align-eig",
            Method::Svd => "svd",
            Method::AlignDirect => "align-direct",
        }
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// Options of [`compare`].
#[derive(Debug, Clone)]
pub struct DecoupleOptions {
    /// Line indices at which ALIGN-type candidates are computed (eq. 5.9 step 1).
    pub lines: Vec<usize>,
    /// `W(ω)` at every line.
    pub weight: Vec<f64>,
    /// One-way tie-break weight of `optimal` (see [`OptimalOptions`]).
    pub one_way_weight: f64,
    /// Random starts of `optimal` besides the ALIGN solutions and the identity.
    pub random_starts: usize,
    /// Seed of those starts.
    pub seed: u64,
}

/// One method's compensators and scores.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodResult {
    /// The method.
    pub method: Method,
    /// Eq. (5.9): `‖max_m µ(E_m(ω))·W(ω)‖₂` over the lines.
    pub criterion: f64,
    /// `sup_{m, ω} µ·W`.
    pub sup_mu: f64,
    /// `sup_{m, ω}` one-way interaction.
    pub sup_one_way: f64,
    /// Pre-compensator, rows.
    pub tu: Vec<Vec<f64>>,
    /// Post-compensator, rows.
    pub ty: Vec<Vec<f64>>,
    /// ALIGN methods: the FRF (index) the chosen candidate was computed from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at_frf: Option<usize>,
    /// ALIGN methods: the line in Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at_hz: Option<f64>,
    /// `[σ(T_y)/σ̄(T_y), σ̄(T_y)/σ(T_y)]`: eq. (5.11) bounds `σ̄(S)` between these multiples of
    /// `σ̄(S_d)`.
    pub s_bound_factors: [f64; 2],
}

/// `[σ(T)/σ̄(T), σ̄(T)/σ(T)]` (eq. 5.11).
///
/// # Errors
/// A singular `T_y`.
pub fn s_bound_factors(ty: &DMatrix<f64>) -> Result<[f64; 2]> {
    let s = crate::numerics::linalg::svd_real(ty)?.s;
    let (hi, lo) = (s[0], s[s.len() - 1]);
    if lo <= 0.0 {
        return Err(Error::numerical("T_y is singular"));
    }
    Ok([lo / hi, hi / lo])
}

fn result(
    set: &PlantSet,
    method: Method,
    t: &Compensators,
    at: Option<(usize, usize)>,
    weight: &[f64],
) -> Result<MethodResult> {
    let mu = set.mu(t);
    if mu.iter().flatten().any(|v| !v.is_finite()) {
        return Err(Error::numerical("a decoupled diagonal element vanishes at a line"));
    }
    Ok(MethodResult {
        method,
        criterion: criterion(&mu, weight),
        sup_mu: sup_weighted(&mu, weight),
        sup_one_way: set.one_way(t).iter().flatten().copied().fold(0.0, f64::max),
        tu: rows(&t.tu),
        ty: rows(&t.ty),
        at_frf: at.map(|a| a.0),
        at_hz: at.map(|a| set.freq_hz[a.1]),
        s_bound_factors: s_bound_factors(&t.ty)?,
    })
}

/// Every method of §5.2 on the same data (the ranking of §5.2.3), best criterion first, and a
/// note for each method that failed (e.g. a plant whose eigenvectors are not independent at
/// every candidate line). The ALIGN methods choose their candidate by eq. (5.9) over
/// `opts.lines` and all FRFs; the optimal ones start from those solutions, the identity and
/// seeded random points. An error only when every method fails.
///
/// # Errors
/// A weight vector not of one weight per line, or every method failing (the last error).
///
/// # Panics
/// Never: an empty result means a method failed and left its error.
pub fn compare(set: &PlantSet, opts: &DecoupleOptions) -> Result<(Vec<MethodResult>, Vec<String>)> {
    if opts.weight.len() != set.freq_hz.len() {
        return Err(Error::usage("one weight per line is needed"));
    }
    let (mut out, mut failed, mut starts) = (Vec::new(), Vec::new(), Vec::new());
    let mut last = None;
    for (m, am) in [
        (Method::AlignEig, AlignMethod::Eig),
        (Method::Svd, AlignMethod::Svd),
        (Method::AlignDirect, AlignMethod::Direct),
    ] {
        match select(set, am, &opts.lines, &opts.weight)
            .and_then(|s| Ok((result(set, m, &s.t, Some(s.at), &opts.weight)?, s.t)))
        {
            Ok((r, t)) => {
                out.push(r);
                starts.push(t);
            }
            Err(e) => {
                failed.push(format!("{}: {e}", m.name()));
                last = Some(e);
            }
        }
    }
    for (m, pre) in [(Method::Optimal, false), (Method::OptimalPre, true)] {
        let o = OptimalOptions {
            ty_identity: pre,
            one_way_weight: opts.one_way_weight,
            random_starts: opts.random_starts,
            seed: opts.seed,
        };
        match optimal(set, &opts.weight, &starts, &o).and_then(|r| result(set, m, &r.t, None, &opts.weight)) {
            Ok(r) => out.push(r),
            Err(e) => {
                failed.push(format!("{}: {e}", m.name()));
                last = Some(e);
            }
        }
    }
    if out.is_empty() {
        return Err(last.expect("a method failed"));
    }
    out.sort_by(|a, b| {
        a.criterion.total_cmp(&b.criterion).then_with(|| a.method.name().cmp(b.method.name()))
    });
    Ok((out, failed))
}

/// `G_d = T_y G T_u` as an FRF (inputs `<input>_T`, outputs `<output>_T`). The std is propagated
/// to first order treating the elements' errors as independent:
/// `σ²(G_d,kl) = Σ_ij T_y,ki² σ²_ij T_u,jl²`; coherence and confidence discs are dropped.
///
/// # Errors
/// Compensators of the wrong size, or a decoupled FRF that breaks an FRF invariant.
pub fn decoupled_frf(frf: &Frf, t: &Compensators) -> Result<Frf> {
    let (n, _, nf) = frf.shape();
    let mats: Vec<DMatrix<C64>> =
        (0..nf).map(|l| t.apply(&DMatrix::from_fn(n, n, |o, i| frf.at(o, i, l)))).collect();
    let mut out = Frf::from_matrices(
        frf.inputs.iter().map(|s| format!("{s}_T")).collect(),
        frf.outputs.iter().map(|s| format!("{s}_T")).collect(),
        frf.freq_hz.clone(),
        &mats,
    )?;
    if let Some(std) = &frf.std {
        let mut v = vec![0.0; n * n * nf];
        for k in 0..n {
            for l in 0..n {
                for f in 0..nf {
                    let mut var = 0.0;
                    for i in 0..n {
                        for j in 0..n {
                            var += (t.ty[(k, i)] * t.tu[(j, l)]).powi(2) * std[(i * n + j) * nf + f].powi(2);
                        }
                    }
                    v[(k * n + l) * nf + f] = var.sqrt();
                }
            }
        }
        out.std = Some(v);
        out.dof = frf.dof;
    }
    out.operating_point = frf.operating_point.clone();
    Ok(out)
}

/// Eqs. (5.7)–(5.8) at one line: `S_d = (I + T_y G T_u C)⁻¹` and `S = (I + G T_u C T_y)⁻¹`.
///
/// # Errors
/// A singular `I + G_d C` or `I + G T_u C T_y` (a closed-loop pole on the axis).
pub fn sensitivities(
    g: &DMatrix<C64>,
    c: &DMatrix<C64>,
    t: &Compensators,
) -> Result<(DMatrix<C64>, DMatrix<C64>)> {
    let tu = t.tu.map(|v| C64::new(v, 0.0));
    let ty = t.ty.map(|v| C64::new(v, 0.0));
    let singular = |what: &str| Error::numerical(format!("I + {what} is singular"));
    // the one closed loop (control::closed_loop): of G_d = T_y G T_u with C, and of G with
    // the whole controller T_u C T_y
    let sd = closed_loop(&(&ty * g * &tu), c).map_err(|_| singular("G_d C"))?.s;
    let s = closed_loop(g, &(&tu * c * &ty)).map_err(|_| singular("G T_u C T_y"))?.s;
    Ok((sd, s))
}

/// `W(ω)` at `freq_hz` from a table `(f, w)` (increasing f): linear in log f between the
/// points, constant beyond them.
///
/// # Errors
/// An empty table, a non-positive frequency or a negative weight, frequencies that do not increase.
///
/// # Panics
/// Never: an inner frequency always has a table interval above it.
pub fn weight_from_table(table: &[(f64, f64)], freq_hz: &[f64]) -> Result<Vec<f64>> {
    if table.is_empty() {
        return Err(Error::data("the weight table is empty"));
    }
    if let Some(k) =
        table.iter().position(|(f, w)| !(*f > 0.0 && f.is_finite() && *w >= 0.0 && w.is_finite()))
    {
        return Err(Error::data(format!(
            "weight table row {}: frequency must be positive and weight non-negative",
            k + 1
        )));
    }
    if let Some(k) = table.windows(2).position(|w| w[1].0 <= w[0].0) {
        return Err(Error::data(format!("weight table row {}: frequencies must increase", k + 2)));
    }
    Ok(freq_hz
        .iter()
        .map(|&f| {
            let (lo, hi) = (table[0], table[table.len() - 1]);
            if f <= lo.0 {
                return lo.1;
            }
            if f >= hi.0 {
                return hi.1;
            }
            let k = table.windows(2).position(|w| f <= w[1].0).expect("inside the table");
            let (a, b) = (table[k], table[k + 1]);
            let t = (f.ln() - a.0.ln()) / (b.0.ln() - a.0.ln());
            a.1 + t * (b.1 - a.1)
        })
        .collect())
}

/// The interaction measures of one FRF before and after decoupling, one value per line.
#[derive(Debug, Clone)]
pub struct Measures {
    /// µ-interaction of G.
    pub mu_before: Vec<f64>,
    /// µ-interaction of `G_d` (upper bound for n > 2).
    pub mu_after: Vec<f64>,
    /// n > 2: lower bound of µ of `G_d`.
    pub mu_after_lower: Option<Vec<f64>>,
    /// One-way interaction of G.
    pub one_way_before: Vec<f64>,
    /// One-way interaction of `G_d`.
    pub one_way_after: Vec<f64>,
    /// Condition number of G.
    pub condition: Vec<f64>,
    /// RGA of G per line.
    pub rga: Vec<DMatrix<C64>>,
}

/// [`Measures`] of FRF `m` of the set under `t`.
///
/// # Errors
/// A line where the condition number or the RGA cannot be computed (a singular `G`).
pub fn measures(set: &PlantSet, m: usize, t: &Compensators) -> Result<Measures> {
    let none = Compensators { tu: DMatrix::identity(set.n, set.n), ty: DMatrix::identity(set.n, set.n) };
    let (mut lower, mut cond, mut rgas) = (Vec::new(), Vec::new(), Vec::new());
    for (l, g) in set.g[m].iter().enumerate() {
        let at = |e: Error| e.context(format!("{} Hz", set.freq_hz[l]));
        cond.push(condition(g).map_err(at)?.min(f64::MAX));
        rgas.push(rga(g).map_err(at)?);
        if set.n > 2 {
            let e = interaction_matrix(&t.apply(g)).map_err(at)?;
            lower.push(mu::mu_lower(&e, 8));
        }
    }
    Ok(Measures {
        mu_before: set.measure_one(m, &none, mu_interaction),
        mu_after: set.measure_one(m, t, mu_interaction),
        mu_after_lower: (set.n > 2).then_some(lower),
        one_way_before: set.measure_one(m, &none, one_way),
        one_way_after: set.measure_one(m, t, one_way),
        condition: cond,
        rga: rgas,
    })
}

/// `| |S_d(1,1)| − |S(1,1)| | / |S(1,1)|` at every line of FRF `m`, with the controller's
/// response `c[l]` at the lines (Figure 5.4).
///
/// # Errors
/// A singular closed loop at a line (see [`sensitivities`]).
pub fn s11_relative_error(
    set: &PlantSet,
    m: usize,
    c: &[DMatrix<C64>],
    t: &Compensators,
) -> Result<Vec<f64>> {
    set.g[m]
        .iter()
        .zip(c)
        .map(|(g, c)| {
            let (sd, s) = sensitivities(g, c, t)?;
            Ok((sd[(0, 0)].norm() - s[(0, 0)].norm()).abs() / s[(0, 0)].norm())
        })
        .collect()
}
