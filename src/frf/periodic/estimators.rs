//! The periodic estimators and their first-order uncertainty (module doc of [`super`]).

use super::{Channels, Estimate, Estimated, Method, NoiseEstimate, Options, PeriodSpectra};
use crate::C64;
use crate::error::{Error, Result};
use crate::frf::confidence::{radius_factor, satterthwaite};
use nalgebra::DMatrix;

/// Per-period estimates at `line`: the method applied to period `p` of every experiment alone
/// (all experiments need the same number of periods) — the samples a normality test of the
/// FRF measurement looks at (§3.8.3).
///
/// # Errors
/// Experiments of different period counts, or a period whose excitation is singular.
pub fn per_period(
    exps: &[PeriodSpectra],
    ch: Channels,
    method: &Method,
    line: usize,
) -> Result<Vec<DMatrix<C64>>> {
    let p = exps.first().map_or(0, |e| e.periods);
    if exps.iter().any(|e| e.periods != p) {
        return Err(Error::usage("per-period estimates need the same number of periods in every experiment"));
    }
    let (ny, nu, nr) = (ch.ny, ch.nu, ch.nr);
    let (u0, r0) = (ny, ny + nu);
    let ne = exps.len();
    let at = |first: usize, count: usize, k: usize| {
        DMatrix::from_fn(count, ne, |i, e| exps[e].get(first + i, k, line))
    };
    (0..p)
        .map(|k| {
            let y = at(0, ny, k);
            let fail = || Error::numerical(format!("period {}: singular excitation", k + 1));
            Ok(match method {
                Method::Direct | Method::Indirect => &y * pinv(&at(u0, nu, k)).ok_or_else(fail)?,
                Method::DirectElementwise => {
                    let u = at(u0, nu, k);
                    DMatrix::from_fn(ny, nu, |i, j| y[(i, j)] / u[(j, j)])
                }
                Method::Controller(c) => {
                    let t = &y * pinv(&at(r0, nr, k)).ok_or_else(fail)?;
                    let imt = (DMatrix::<C64>::identity(ny, ny) - &t).try_inverse().ok_or_else(fail)?;
                    let ci = c[line].clone().try_inverse().ok_or_else(fail)?;
                    t * imt * ci
                }
            })
        })
        .collect()
}

fn pinv(x: &DMatrix<C64>) -> Option<DMatrix<C64>> {
    if x.nrows() == x.ncols() {
        x.clone().try_inverse()
    } else {
        let xh = x.adjoint();
        (x * &xh).try_inverse().map(|inv| xh * inv)
    }
}

fn condition(x: &DMatrix<C64>) -> (f64, f64) {
    let sv = crate::numerics::linalg::svd_complex(x).map(|d| d.s).unwrap_or_default();
    let (smax, smin) = (sv.first().copied().unwrap_or(0.0), sv.last().copied().unwrap_or(0.0));
    (if smin > 0.0 { smax / smin } else { f64::INFINITY }, smax)
}

/// Matrix of the means of channels `range` over the experiments at `line`.
fn means(exps: &[PeriodSpectra], first: usize, count: usize, line: usize) -> DMatrix<C64> {
    DMatrix::from_fn(count, exps.len(), |i, e| exps[e].mean(first + i, line))
}

/// Covariance of the mean of the residual `w = v − M·x` in one experiment and its degrees of
/// freedom; `v` are the channels `v0..v0+nv`, `x` the channels `x0..x0+M.ncols()`.
struct MeanCov {
    cov: DMatrix<C64>,
    dof: f64,
}

fn residual_cov(
    exp: &PeriodSpectra,
    line: usize,
    v0: usize,
    nv: usize,
    m: &DMatrix<C64>,
    x0: usize,
    how: NoiseEstimate,
) -> MeanCov {
    let nx = m.ncols();
    let residual = |get: &dyn Fn(usize) -> C64, x_get: &dyn Fn(usize) -> C64| -> nalgebra::DVector<C64> {
        let v = nalgebra::DVector::from_fn(nv, |i, _| get(v0 + i));
        let x = nalgebra::DVector::from_fn(nx, |i, _| x_get(x0 + i));
        v - m * x
    };
    let outer =
        |w: &[nalgebra::DVector<C64>]| w.iter().fold(DMatrix::zeros(nv, nv), |s, d| s + d * d.adjoint());
    match how {
        NoiseEstimate::Periods => {
            let p = exp.periods;
            let w: Vec<_> =
                (0..p).map(|k| residual(&|c| exp.get(c, k, line), &|c| exp.get(c, k, line))).collect();
            let mean = w.iter().fold(nalgebra::DVector::zeros(nv), |a, b| a + b) / C64::new(p as f64, 0.0);
            let dev: Vec<_> = w.iter().map(|wk| wk - &mean).collect();
            // eq. (3.9) for the spread, divided by P for the covariance of the mean
            MeanCov { cov: outer(&dev) / C64::new(((p - 1) * p) as f64, 0.0), dof: (p - 1) as f64 }
        }
        NoiseEstimate::Bins => {
            let m2 = exp.noise_bins();
            let w: Vec<_> = (0..m2)
                .map(|j| residual(&|c| exp.noise_bin(c, line, j), &|c| exp.noise_bin(c, line, j)))
                .collect();
            MeanCov {
                cov: outer(&w) * C64::new(exp.noise_scale(line) / exp.noise_dof(), 0.0),
                dof: exp.noise_dof(),
            }
        }
    }
}

/// Covariance of the period means of channels `first..first+count` of one experiment at
/// `line`, by the chosen noise estimate, and its degrees of freedom.
pub fn mean_covariance(
    exp: &PeriodSpectra,
    line: usize,
    first: usize,
    count: usize,
    how: NoiseEstimate,
) -> (DMatrix<C64>, f64) {
    let c = residual_cov(exp, line, first, count, &DMatrix::zeros(count, 0), 0, how);
    (c.cov, c.dof)
}

/// `Var(δM_ij) = Σ_e |B_ej|²·(A C_e Aᴴ)_ii` with `C_e` the covariance of experiment `e`'s
/// mean residual, Satterthwaite dof, and the p-disc radius.
fn propagate(
    a: Option<&DMatrix<C64>>,
    covs: &[MeanCov],
    b: &DMatrix<C64>,
    p: f64,
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let ace: Vec<DMatrix<C64>> = covs
        .iter()
        .map(|c| match a {
            Some(a) => a * &c.cov * a.adjoint(),
            None => c.cov.clone(),
        })
        .collect();
    let (rows, cols) = (ace[0].nrows(), b.ncols());
    let mut std = DMatrix::zeros(rows, cols);
    let mut dof = DMatrix::zeros(rows, cols);
    let mut radius = DMatrix::zeros(rows, cols);
    for i in 0..rows {
        for j in 0..cols {
            let terms: Vec<(f64, f64)> = covs
                .iter()
                .enumerate()
                .map(|(e, c)| (b[(e, j)].norm_sqr() * ace[e][(i, i)].re.max(0.0), c.dof))
                .collect();
            let var: f64 = terms.iter().map(|t| t.0).sum();
            let nu = satterthwaite(&terms);
            std[(i, j)] = var.sqrt();
            dof[(i, j)] = nu;
            radius[(i, j)] = var.sqrt() * radius_factor(p, nu);
        }
    }
    (std, dof, radius)
}

pub(super) fn push(
    est: &mut Estimated,
    value: DMatrix<C64>,
    (std, dof, radius): (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>),
) {
    est.value.push(value);
    est.std.push(std);
    est.dof.push(dof);
    est.radius.push(radius);
}

pub(super) fn empty() -> Estimated {
    Estimated { value: Vec::new(), std: Vec::new(), dof: Vec::new(), radius: Vec::new() }
}

/// The channels the method inverts at every line: the plant inputs (direct methods) or the
/// references (indirect and controller methods).
struct Excitation {
    first: usize,
    dim: usize,
    what: &'static str,
}

/// The request checks: experiments of the same channels and lines, the noise bins where asked.
fn check_experiments(exps: &[PeriodSpectra], ch: Channels, lines: usize, opts: &Options) -> Result<()> {
    if exps.is_empty() {
        return Err(Error::usage("no experiment given"));
    }
    if exps.iter().any(|e| e.channels != ch.ny + ch.nu + ch.nr || e.lines != lines) {
        return Err(Error::usage("every experiment needs the same channels and lines"));
    }
    if opts.noise == NoiseEstimate::Bins && exps.iter().any(|e| e.noise_bins() == 0) {
        return Err(Error::usage(
            "the noise-bin estimate needs the bins collected (PeriodCollector with noise bins, P ≥ 2)",
        ));
    }
    Ok(())
}

/// The method's excitation, after checking it has the signals and experiments it needs.
fn excitation_of(method: &Method, ch: Channels, ne: usize, lines: usize) -> Result<Excitation> {
    let (ny, nu, nr) = (ch.ny, ch.nu, ch.nr);
    let (u0, r0) = (ny, ny + nu);
    let need = |ok: bool, what: &str| if ok { Ok(()) } else { Err(Error::usage(what.to_string())) };
    let need_field =
        |ok: bool, what: &str, field: &'static str| need(ok, what).map_err(|e| e.with_field(field));
    let inputs = Excitation { first: u0, dim: nu, what: "plant input" };
    let references = Excitation { first: r0, dim: nr, what: "reference" };
    let exc = match method {
        Method::Direct => {
            need_field(nu > 0, "the direct method needs the plant inputs", "inputs")?;
            inputs
        }
        Method::DirectElementwise => {
            need_field(nu > 0, "the element-wise direct method needs the plant inputs", "inputs")?;
            need(
                ne == nu,
                &format!("the element-wise direct method needs one experiment per input ({nu}), not {ne}"),
            )?;
            inputs
        }
        Method::Indirect => {
            need_field(nu > 0, "the indirect method needs the plant inputs", "inputs")?;
            need_field(nr > 0, "the indirect method needs the references", "references")?;
            // G = T·CS⁻¹ needs CS (inputs × references) square; the outputs may be any number
            // (a shaker test: one reference, one measured force, many responses)
            need(
                nu == nr,
                &format!(
                    "the indirect method needs as many references as plant inputs (G = T·CS⁻¹ with CS square): {nu} inputs, {nr} references"
                ),
            )?;
            references
        }
        Method::Controller(c) => {
            need_field(nr > 0, "the controller method needs the references", "references")?;
            need(
                nr == ny && c.len() == lines,
                "the controller method needs one reference per output and the controller at every line",
            )?;
            need(
                c.iter().all(|m| m.nrows() == m.ncols() && m.nrows() == ny),
                "the controller must be square (ny × ny) for eq. (3.39)",
            )?;
            references
        }
    };
    if ne < exc.dim {
        return Err(Error::usage(format!(
            "{ne} experiment(s) cannot identify {} {} direction(s): give one experiment per direction",
            exc.dim, exc.what
        )));
    }
    Ok(exc)
}

/// The levels a line's excitation is judged against: the strongest line's largest singular
/// value and the excitation's mean power per bin.
struct Levels {
    scale: f64,
    mean_power: f64,
    floor: f64,
}

impl Levels {
    fn of(exps: &[PeriodSpectra], exc: &Excitation, lines: usize) -> Self {
        let scale = (0..lines).map(|l| condition(&means(exps, exc.first, exc.dim, l)).1).fold(0.0, f64::max);
        // the absolute floor: an excitation line 120 dB below the excitation's mean power per bin
        // is numerically zero (an excited line of a multisine of F lines in N bins lies N/(2F) ≥ 1
        // above it; a line the design leaves out lies at rounding level, ~1e-30)
        let mean_power = exps
            .iter()
            .flat_map(|e| (exc.first..exc.first + exc.dim).filter_map(|c| e.mean_square(c)))
            .fold(0.0, f64::max);
        Levels { scale, mean_power, floor: (1e-12 * mean_power).sqrt() }
    }

    /// Why line `name` cannot be estimated (and the request field behind it), if it cannot: no
    /// excitation, an overflowing one, or a condition number beyond `max_condition`.
    fn singular(
        &self,
        what: &str,
        (kappa, smax): (f64, f64),
        name: &str,
        max_condition: f64,
    ) -> Option<(String, Option<&'static str>)> {
        if smax <= 1e-12 * self.scale {
            Some((
                format!(
                    "line {name}: no {what} excitation (|X| = {smax:.3e}, {:.1e} of the strongest line)",
                    smax / self.scale
                ),
                None,
            ))
        } else if smax < self.floor {
            let below = -20.0 * (smax / self.mean_power.sqrt()).log10();
            Some((
                if below.is_finite() {
                    format!(
                        "line {name}: no {what} excitation (|X| = {smax:.3e}, {below:.0} dB below the excitation's mean power per bin: a line the signal does not excite?)"
                    )
                } else if self.mean_power.is_finite() {
                    format!(
                        "line {name}: no {what} excitation at all (|X| = 0: a line the signal does not excite?)"
                    )
                } else {
                    format!("line {name}: the {what} power overflows (mean power per bin beyond 1e308)")
                },
                None,
            ))
        } else if kappa > max_condition {
            Some((
                format!(
                    "line {name}: the {what} excitation matrix is singular (condition number {kappa:.3e} > the largest allowed, {max_condition:.1e})"
                ),
                Some("max_condition"),
            ))
        } else {
            None
        }
    }
}

/// Condition number and largest singular value of the excitation `x` the method inverts (its
/// diagonal for the element-wise method).
fn excitation_condition(method: &Method, x: &DMatrix<C64>, nu: usize) -> (f64, f64) {
    match method {
        Method::DirectElementwise => {
            let d = DMatrix::from_fn(nu, nu, |i, j| if i == j { x[(i, j)] } else { C64::new(0.0, 0.0) });
            condition(&d)
        }
        _ => condition(x),
    }
}

/// One line `l` (excitation means `x`): the method's estimate and its uncertainty pushed into
/// `out`, or the reason the line is dropped (a singular `CS` with `drop_singular`).
#[allow(clippy::too_many_arguments)]
fn estimate_line(
    exps: &[PeriodSpectra],
    ch: Channels,
    method: &Method,
    l: usize,
    name: &str,
    x: &DMatrix<C64>,
    opts: &Options,
    out: &mut Estimate,
) -> Result<Option<String>> {
    let (ny, nu) = (ch.ny, ch.nu);
    let (u0, r0) = (ny, ny + nu);
    let p = opts.confidence;
    let ybar = means(exps, 0, ny, l);
    let what = if matches!(method, Method::Direct | Method::DirectElementwise) {
        "plant input"
    } else {
        "reference"
    };
    let xp = pinv(x)
        .ok_or_else(|| Error::numerical(format!("line {name}: cannot invert the {what} excitation")))?;
    let cov = |v0: usize, nv: usize, m: &DMatrix<C64>, x0: usize| -> Vec<MeanCov> {
        exps.iter().map(|e| residual_cov(e, l, v0, nv, m, x0, opts.noise)).collect()
    };
    match method {
        Method::Direct => {
            let g = &ybar * &xp;
            let s = cov(0, ny, &g, u0);
            let prop = propagate(None, &s, &xp, p);
            push(&mut out.g, g, prop);
        }
        Method::DirectElementwise => {
            let g = DMatrix::from_fn(ny, nu, |i, j| ybar[(i, j)] / x[(j, j)]);
            let mut std = DMatrix::zeros(ny, nu);
            let mut dof = DMatrix::zeros(ny, nu);
            let mut radius = DMatrix::zeros(ny, nu);
            for j in 0..nu {
                let m = DMatrix::from_fn(ny, 1, |i, _| g[(i, j)]);
                // residual y_i − G_ij u_j, channel x = u_j alone
                let s = residual_cov(&exps[j], l, 0, ny, &m, u0 + j, opts.noise);
                for i in 0..ny {
                    let var = s.cov[(i, i)].re.max(0.0) / x[(j, j)].norm_sqr();
                    std[(i, j)] = var.sqrt();
                    dof[(i, j)] = s.dof;
                    radius[(i, j)] = var.sqrt() * radius_factor(p, s.dof);
                }
            }
            push(&mut out.g, g, (std, dof, radius));
        }
        Method::Indirect => {
            let ubar = means(exps, u0, nu, l);
            let t = &ybar * &xp;
            let cs = &ubar * &xp;
            let (kcs, _) = condition(&cs);
            if kcs > opts.max_condition {
                let reason =
                    format!("line {name}: CS is singular (condition number {kcs:.3e}), G = T·CS⁻¹ undefined");
                if opts.drop_singular {
                    return Ok(Some(reason));
                }
                return Err(Error::numerical(reason));
            }
            let cs_inv = cs
                .clone()
                .try_inverse()
                .ok_or_else(|| Error::numerical(format!("line {name}: CS is singular")))?;
            let g = &t * &cs_inv;
            let pt = propagate(None, &cov(0, ny, &t, r0), &xp, p);
            let pcs = propagate(None, &cov(u0, nu, &cs, r0), &xp, p);
            let pg = propagate(None, &cov(0, ny, &g, u0), &(&xp * &cs_inv), p);
            push(out.t.as_mut().expect("indirect has T"), t, pt);
            push(out.cs.as_mut().expect("indirect has CS"), cs, pcs);
            push(&mut out.g, g, pg);
        }
        Method::Controller(c) => {
            let t = &ybar * &xp;
            let eye = DMatrix::<C64>::identity(ny, ny);
            let imt_inv = (&eye - &t)
                .try_inverse()
                .ok_or_else(|| Error::numerical(format!("line {name}: I − T is singular")))?;
            let c_inv = c[l]
                .clone()
                .try_inverse()
                .ok_or_else(|| Error::numerical(format!("line {name}: the controller is singular")))?;
            let g = &t * &imt_inv * &c_inv;
            let s = cov(0, ny, &t, r0);
            let pt = propagate(None, &s, &xp, p);
            // δG = (I − T)⁻¹ δT (I − T)⁻¹ C⁻¹ with δT = δW R̄⁺
            let pg = propagate(Some(&imt_inv), &s, &(&xp * &imt_inv * &c_inv), p);
            push(out.t.as_mut().expect("controller method has T"), t, pt);
            push(&mut out.g, g, pg);
        }
    }
    Ok(None)
}

/// Periodic coherence `|ȳ_i|² / mean_p |y_i,p|²` of output `i` in experiment `e` at line `l`.
fn coherence_at(exps: &[PeriodSpectra], ny: usize, l: usize) -> DMatrix<f64> {
    DMatrix::from_fn(ny, exps.len(), |i, e| {
        let m = exps[e].mean(i, l).norm_sqr();
        let power = (0..exps[e].periods).map(|k| exps[e].get(i, k, l).norm_sqr()).sum::<f64>()
            / exps[e].periods as f64;
        if power > 0.0 { (m / power).min(1.0) } else { 0.0 }
    })
}

/// With plant inputs and references measured: whether `CS = Ū·R̄⁺` varies over the kept lines.
fn closed_loop_varies(exps: &[PeriodSpectra], ch: Channels, kept: &[usize]) -> Option<bool> {
    let (ny, nu, nr) = (ch.ny, ch.nu, ch.nr);
    let (u0, r0) = (ny, ny + nu);
    if nu == 0 || nr == 0 || exps.len() < nr {
        return None;
    }
    let cs: Vec<DMatrix<C64>> = kept
        .iter()
        .filter_map(|&l| pinv(&means(exps, r0, nr, l)).map(|rp| means(exps, u0, nu, l) * rp))
        .collect();
    Some(cs.iter().any(|m| (m - &cs[0]).norm() > 1e-6 * cs[0].norm()))
}

/// The largest cross input `|Ū_ij| / |Ū_jj|` (i ≠ j) over the kept lines.
fn cross_input_ratio(exps: &[PeriodSpectra], ch: Channels, kept: &[usize]) -> f64 {
    let mut worst: f64 = 0.0;
    for &l in kept {
        let x = means(exps, ch.ny, ch.nu, l);
        for j in 0..ch.nu {
            for i in (0..ch.nu).filter(|&i| i != j) {
                worst = worst.max(x[(i, j)].norm() / x[(j, j)].norm());
            }
        }
    }
    worst
}

/// Estimate the FRF from the period spectra of `exps` (all with the same [`Channels`] and
/// lines). `line_names[l]` names line `l` in messages (e.g. `"2.5 Hz"`).
///
/// # Errors
/// No experiment, experiments of other channels or lines, a method without the signals it needs or
/// with the wrong experiment count, a singular excitation (unless dropped), a singular `CS`, `I −
/// T` or controller, or every line dropped.
///
/// # Panics
/// If `line_names` has fewer names than lines.
pub fn estimate(
    exps: &[PeriodSpectra],
    ch: Channels,
    method: &Method,
    line_names: &[String],
    opts: &Options,
) -> Result<Estimate> {
    let lines = line_names.len();
    check_experiments(exps, ch, lines, opts)?;
    let ne = exps.len();
    let exc = excitation_of(method, ch, ne, lines)?;
    let levels = Levels::of(exps, &exc, lines);
    let mut out = Estimate {
        kept: Vec::new(),
        g: empty(),
        t: matches!(method, Method::Indirect | Method::Controller(_)).then(empty),
        cs: matches!(method, Method::Indirect).then(empty),
        coherence: (ne == exc.dim).then(Vec::new),
        condition: Vec::new(),
        dof: exps.iter().map(|e| (e.periods - 1) as f64).fold(f64::INFINITY, f64::min),
        dropped: Vec::new(),
        closed_loop: None,
        cross_input_ratio: None,
    };
    for (l, name) in line_names.iter().enumerate() {
        let x = means(exps, exc.first, exc.dim, l);
        let cond = excitation_condition(method, &x, ch.nu);
        if let Some((reason, field)) = levels.singular(exc.what, cond, name, opts.max_condition) {
            if opts.drop_singular {
                out.dropped.push((l, reason));
                continue;
            }
            let e = Error::numerical(reason);
            return Err(match field {
                Some(f) => e.with_field(f),
                None => e,
            });
        }
        if let Some(reason) = estimate_line(exps, ch, method, l, name, &x, opts, &mut out)? {
            out.dropped.push((l, reason));
            continue;
        }
        if let Some(coh) = out.coherence.as_mut() {
            coh.push(coherence_at(exps, ch.ny, l));
        }
        out.condition.push(cond.0);
        out.kept.push(l);
    }
    if out.kept.is_empty() {
        return Err(Error::numerical("every line is singular: nothing to estimate"));
    }
    out.closed_loop = closed_loop_varies(exps, ch, &out.kept);
    if matches!(method, Method::DirectElementwise) {
        out.cross_input_ratio = Some(cross_input_ratio(exps, ch, &out.kept));
    }
    Ok(out)
}
