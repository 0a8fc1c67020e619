//! Fitting `σ_CMM` (or Shafai's `c_r`) of the linearised variator model to one FRF element at an
//! operating point (thesis §6.4): a bounded one-dimensional minimisation of the weighted complex
//! log error `Σ_k w_k |ln(H_model(θ, f_k)/H_k)|²` over `ln θ` (golden-section search on a grid-
//! bracketed minimum), with `w_k = |H_k|²/σ_k²` when the FRF carries std (`δ ln H ≈ δH/H`), else 1.

use crate::C64;
use crate::error::{Error, Result};

/// A fitted parameter and its error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamFit {
    /// The parameter.
    pub value: f64,
    /// The cost at it.
    pub cost: f64,
    /// RMS of `|ln(H_model/H)|` over the lines (unweighted): the fit error.
    pub rms_log_error: f64,
}

/// The complex log error of `model(θ)` against `h` (std optional) (module doc).
///
/// # Errors
/// A model that cannot be formed at the parameter, or an FRF element that is zero at a line.
pub fn cost(
    model: &dyn Fn(f64) -> Result<Vec<C64>>,
    theta: f64,
    h: &[C64],
    std: Option<&[f64]>,
) -> Result<(f64, f64)> {
    let m = model(theta)?;
    let (mut c, mut plain) = (0.0, 0.0);
    for (k, (mk, hk)) in m.iter().zip(h).enumerate() {
        let e = (mk / hk).ln();
        let e2 = e.norm_sqr();
        let w = std.map_or(1.0, |s| hk.norm_sqr() / (s[k] * s[k]).max(1e-300));
        c += w * e2;
        plain += e2;
    }
    Ok((c, (plain / h.len() as f64).sqrt()))
}

/// Fit `θ ∈ [lo, hi]` (log scale) minimising [`cost`].
///
/// # Errors
/// Bounds that are not positive and increasing, an element that is not finite and non-zero at every
/// line, or a cost that cannot be evaluated.
///
/// # Panics
/// Never: the search grid is not empty.
pub fn fit_parameter(
    model: &dyn Fn(f64) -> Result<Vec<C64>>,
    h: &[C64],
    std: Option<&[f64]>,
    (lo, hi): (f64, f64),
) -> Result<ParamFit> {
    if !(lo > 0.0 && hi > lo) {
        return Err(Error::usage(format!("parameter bounds [{lo}, {hi}] must be positive and increasing")));
    }
    if h.is_empty() || h.iter().any(|v| v.norm() == 0.0 || !v.re.is_finite() || !v.im.is_finite()) {
        return Err(Error::data("the FRF element to fit must be finite and non-zero at every line"));
    }
    let f = |x: f64| cost(model, x.exp(), h, std).map(|c| c.0);
    // coarse grid, then golden section around the best grid point
    let (a, b) = (lo.ln(), hi.ln());
    let n = 60;
    let grid: Vec<f64> = (0..=n).map(|k| a + (b - a) * k as f64 / n as f64).collect();
    let vals: Vec<f64> = grid.iter().map(|&x| f(x)).collect::<Result<_>>()?;
    let kb = (0..=n).min_by(|&i, &j| vals[i].total_cmp(&vals[j])).expect("grid");
    let (mut l, mut r) = (grid[kb.saturating_sub(1)], grid[(kb + 1).min(n)]);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut x1, mut x2) = (r - g * (r - l), l + g * (r - l));
    let (mut f1, mut f2) = (f(x1)?, f(x2)?);
    for _ in 0..100 {
        if f1 < f2 {
            r = x2;
            x2 = x1;
            f2 = f1;
            x1 = r - g * (r - l);
            f1 = f(x1)?;
        } else {
            l = x1;
            x1 = x2;
            f1 = f2;
            x2 = l + g * (r - l);
            f2 = f(x2)?;
        }
        if r - l < 1e-12 {
            break;
        }
    }
    let x = 0.5 * (l + r);
    let (c, rms) = cost(model, x.exp(), h, std)?;
    Ok(ParamFit { value: x.exp(), cost: c, rms_log_error: rms })
}

// ---------------------------------------------------------------------------------------------
// Operating points measured by `estimate-frf` (§6.4): σ_CMM per point, Shafai's c_r jointly.

use super::Params;
use super::kappa::KappaCurve;
use super::transient::{self, OperatingPoint};
use crate::frf::Frf;
use crate::lti::StateSpace;

/// The transient model whose parameter is fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// CMM, eq. (6.1): `σ_CMM` (dimensionless).
    Cmm,
    /// Shafai, eq. (E.1): `c_r` \[N·s/m\], with a known moving-pulley mass (0: the term dropped,
    /// as in appendix E).
    Shafai {
        /// `m_r` \[kg\].
        mass_kg: f64,
    },
}

/// What the FRFs' inputs are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Inputs {
    /// Clamping forces `F_p`, `F_s` \[N\] (Figures 6.6–6.10).
    Forces,
    /// Pressures `p_p`, `p_s` \[Pa\] (Figure 6.11): the force model through eqs. (2.4)–(2.5).
    Pressures,
}

/// The linearised model of `kind` with parameter `theta` at `op`: inputs `[δF_p, δF_s]`,
/// outputs `[δx_s, δr_s]`.
///
/// # Errors
/// A non-positive parameter, or an operating point the model cannot be linearised at.
pub fn model(p: &Params, op: &OperatingPoint, kind: Kind, theta: f64) -> Result<StateSpace> {
    match kind {
        Kind::Cmm => transient::cmm(p, op, theta),
        Kind::Shafai { mass_kg } => transient::shafai_with_mass(p, op, theta, mass_kg),
    }
}

/// The model of `kind` at a point, with the point's inputs (forces, or pressures through
/// [`transient::pressure_inputs`]).
///
/// # Errors
/// As [`model`], and the pressure-input model's.
pub fn point_model(p: &Params, d: &PointData, kind: Kind, theta: f64) -> Result<StateSpace> {
    let m = model(p, &d.op, kind, theta)?;
    match d.inputs {
        Inputs::Forces => Ok(m),
        Inputs::Pressures => transient::pressure_inputs(p, &m, d.op.rs, d.np_rpm),
    }
}

/// The signal names of a variator FRF: which input is `F_p`, `F_s` (or `p_p`, `p_s`), which
/// output `x_s`, `r_s`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Naming {
    /// What the inputs are.
    pub inputs: Inputs,
    /// Primary input (force or pressure).
    pub fp: String,
    /// Secondary input.
    pub fs: String,
    /// Sheave position output.
    pub xs: String,
    /// Speed ratio output.
    pub rs: String,
}

impl Default for Naming {
    fn default() -> Self {
        Naming { inputs: Inputs::Forces, fp: "Fp".into(), fs: "Fs".into(), xs: "xs".into(), rs: "rs".into() }
    }
}

impl Naming {
    /// Pressure inputs named `pp`, `ps`.
    pub fn pressures() -> Naming {
        Naming { inputs: Inputs::Pressures, fp: "pp".into(), fs: "ps".into(), ..Naming::default() }
    }
}

/// An FRF at one operating point, arranged as the model: `h[o][i]` for outputs `[x_s, r_s]`
/// and inputs `[F_p, F_s]`, with its std when present.
#[derive(Debug, Clone, PartialEq)]
pub struct PointData {
    /// The operating point (from the FRF's `operating_point` and the κ curve).
    pub op: OperatingPoint,
    /// Primary speed \[rpm\].
    pub np_rpm: f64,
    /// What the inputs are.
    pub inputs: Inputs,
    /// Lines \[Hz\].
    pub freq_hz: Vec<f64>,
    /// Response per model element (None where the FRF lacks the element's input or output).
    pub h: [[Option<Vec<C64>>; 2]; 2],
    /// Std per model element, when the FRF has std.
    pub std: [[Option<Vec<f64>>; 2]; 2],
}

impl PointData {
    /// Model outputs `[x_s, r_s]` and inputs `[F_p, F_s]` the FRF has.
    pub fn present(&self) -> (Vec<usize>, Vec<usize>) {
        let outs = (0..2).filter(|&o| (0..2).any(|i| self.h[o][i].is_some())).collect();
        let ins = (0..2).filter(|&i| (0..2).any(|o| self.h[o][i].is_some())).collect();
        (outs, ins)
    }

    /// The measured element `el`, or an error naming what the FRF lacks.
    ///
    /// # Errors
    /// The FRF has not the element's input or output.
    pub fn element(&self, el: (usize, usize), names: &Naming) -> Result<&[C64]> {
        self.h[el.0][el.1].as_deref().ok_or_else(|| {
            Error::data(format!(
                "the FRF at r_s = {} has no element {} → {}, the one fitted ({{element}})",
                self.op.rs,
                [&names.fp, &names.fs][el.1],
                [&names.xs, &names.rs][el.0]
            ))
        })
    }
}

/// Read the operating point recorded in `frf` (keys `rs`, `Fs` \[N\] — or `ps` \[Pa\], turned into
/// `F_s` by eq. 2.5 — and `Np` \[rpm\] or `wp` \[rad/s\]; e.g. `estimate-frf --op-mean rs,Fs,Np`) and
/// arrange its elements (struct doc).
///
/// # Errors
/// An FRF without the operating-point keys or the named signals, non-positive clamping forces, a
/// ratio outside the κ curve.
///
/// # Panics
/// Never: the std is read only when the FRF carries it.
pub fn point_data(frf: &Frf, names: &Naming, kappa: &KappaCurve, p: &Params) -> Result<PointData> {
    let get = |k: &str| frf.operating_point.get(k).copied();
    let have = || frf.operating_point.keys().cloned().collect::<Vec<_>>().join(", ");
    let missing = |what: &str| {
        Error::data(format!(
            "the FRF's operating point has no {what} (it has: {}); record it in the operating point when the FRF is estimated",
            if frf.operating_point.is_empty() { "nothing".to_string() } else { have() }
        ))
    };
    let rs = get("rs").ok_or_else(|| missing("'rs'"))?;
    let omega_p = match (get("wp"), get("Np")) {
        (Some(w), _) => w,
        (None, Some(n)) => n / 60.0 * std::f64::consts::TAU,
        (None, None) => return Err(missing("primary speed ('Np' [rpm] or 'wp' [rad/s])")),
    };
    let np_rpm = omega_p * 60.0 / std::f64::consts::TAU;
    let fs = match (get("Fs"), get("ps")) {
        (Some(f), _) => f,
        (None, Some(ps)) if rs > 0.0 => p.secondary_force(ps, rs * np_rpm, super::geometry::radii(p, rs)?.1),
        _ => return Err(missing("secondary clamping force ('Fs' [N] or 'ps' [Pa])")),
    };
    if !(fs.is_finite() && fs > 0.0) {
        return Err(Error::data(format!("operating point Fs = {fs} N: the clamping force must be positive")));
    }
    if let Some(fp) = get("Fp").filter(|v| !(v.is_finite() && *v > 0.0)) {
        return Err(Error::data(format!("operating point Fp = {fp} N: the clamping force must be positive")));
    }
    let (ln_kappa, dln_kappa) = kappa.at(rs)?;
    let op = OperatingPoint { rs, fs_n: fs, omega_p, ln_kappa, dln_kappa };
    let find = |list: &[String], n: &str| list.iter().position(|x| x == n);
    let ins = [find(&frf.inputs, &names.fp), find(&frf.inputs, &names.fs)];
    let outs = [find(&frf.outputs, &names.xs), find(&frf.outputs, &names.rs)];
    if ins.iter().all(Option::is_none) || outs.iter().all(Option::is_none) {
        return Err(Error::data(format!(
            "the FRF has none of the inputs '{}', '{}' or none of the outputs '{}', '{}' (it has inputs {} and outputs {}; {{names}} renames them)",
            names.fp,
            names.fs,
            names.xs,
            names.rs,
            frf.inputs.join(", "),
            frf.outputs.join(", ")
        )));
    }
    let h = outs.map(|o| ins.map(|i| Some(frf.element(o?, i?).to_vec())));
    let std = outs.map(|o| ins.map(|i| frf.element_std(o?, i?).map(<[f64]>::to_vec)));
    Ok(PointData { op, np_rpm, inputs: names.inputs, freq_hz: frf.freq_hz.clone(), h, std })
}

/// One model element `(output, input)` of `m` at the lines.
fn element_response(m: &StateSpace, freq_hz: &[f64], (o, i): (usize, usize)) -> Result<Vec<C64>> {
    freq_hz.iter().map(|&f| Ok(m.eval_at(m.domain.point(f))?[(o, i)])).collect()
}

/// The error of a prediction against one measured element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementError {
    /// RMS over the lines of `|ln(H_model/H)|` (magnitude and phase together).
    pub rms_log_error: f64,
    /// RMS of the magnitude error \[dB\].
    pub mag_db_rms: f64,
    /// RMS of the phase error \[deg\].
    pub phase_deg_rms: f64,
}

fn element_error(model: &[C64], h: &[C64]) -> ElementError {
    let n = h.len() as f64;
    let (mut c, mut m, mut ph) = (0.0, 0.0, 0.0);
    for (a, b) in model.iter().zip(h) {
        let e = (a / b).ln();
        c += e.norm_sqr();
        m += e.re * e.re;
        ph += e.im * e.im;
    }
    ElementError {
        rms_log_error: (c / n).sqrt(),
        mag_db_rms: 20.0 / std::f64::consts::LN_10 * (m / n).sqrt(),
        phase_deg_rms: (ph / n).sqrt().to_degrees(),
    }
}

/// The fit at one operating point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointFit {
    /// The parameter (σ_CMM or c_r).
    pub value: f64,
    /// The model's (slowest) pole \[Hz\].
    pub pole_hz: f64,
    /// Error of every measured element `[o][i]` (outputs `[x_s, r_s]`, inputs `[F_p, F_s]`);
    /// the fitted one included, None where the FRF lacks the element.
    pub errors: [[Option<ElementError>; 2]; 2],
}

/// The slowest pole of `m` \[Hz\]: `min |λ(A)|/2π` (1 or 2 states).
fn slowest_pole_hz(m: &StateSpace) -> f64 {
    let a = &m.a;
    let lambda = if a.nrows() == 1 {
        a[(0, 0)].abs()
    } else {
        let (tr, det) = (a[(0, 0)] + a[(1, 1)], a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)]);
        let disc = C64::new(tr * tr - 4.0 * det, 0.0).sqrt();
        ((tr + disc) / 2.0).norm().min(((tr - disc) / 2.0).norm())
    };
    lambda / std::f64::consts::TAU
}

fn evaluate(p: &Params, d: &PointData, kind: Kind, theta: f64) -> Result<PointFit> {
    let m = point_model(p, d, kind, theta)?;
    let mut errors = [[None; 2]; 2];
    for (o, row) in errors.iter_mut().enumerate() {
        for (i, e) in row.iter_mut().enumerate() {
            if let Some(h) = &d.h[o][i] {
                *e = Some(element_error(&element_response(&m, &d.freq_hz, (o, i))?, h));
            }
        }
    }
    Ok(PointFit { value: theta, pole_hz: slowest_pole_hz(&m), errors })
}

/// Fit the parameter of `kind` on element `el = (output, input)` of each point separately
/// (σ_CMM(r_s, F_s) of Figure 6.7), bounded to `bounds`.
///
/// # Errors
/// As [`fit_parameter`] for any operating point.
pub fn fit_points(
    p: &Params,
    points: &[PointData],
    kind: Kind,
    el: (usize, usize),
    bounds: (f64, f64),
) -> Result<Vec<PointFit>> {
    points
        .iter()
        .map(|d| {
            let f = fit_parameter(
                &|t| element_response(&point_model(p, d, kind, t)?, &d.freq_hz, el),
                d.element(el, &Naming::default())?,
                d.std[el.0][el.1].as_deref(),
                bounds,
            )
            .map_err(|e| e.context(format!("operating point r_s = {}", d.op.rs)))?;
            evaluate(p, d, kind, f.value)
        })
        .collect()
}

/// Fit one parameter of `kind` common to every point (Shafai's single `c_r`, appendix E): the
/// summed cost of element `el` over the points. Returns the value and its errors per point.
///
/// # Errors
/// No operating point, and what [`fit_parameter`] refuses.
pub fn fit_joint(
    p: &Params,
    points: &[PointData],
    kind: Kind,
    el: (usize, usize),
    bounds: (f64, f64),
) -> Result<(f64, Vec<PointFit>)> {
    if points.is_empty() {
        return Err(Error::usage("no operating point to fit"));
    }
    let h: Vec<C64> = points
        .iter()
        .map(|d| d.element(el, &Naming::default()).map(<[C64]>::to_vec))
        .collect::<Result<Vec<_>>>()?
        .concat();
    let std: Option<Vec<f64>> =
        points.iter().map(|d| d.std[el.0][el.1].clone()).collect::<Option<Vec<_>>>().map(|v| v.concat());
    let all = |t: f64| -> Result<Vec<C64>> {
        let mut out = Vec::with_capacity(h.len());
        for d in points {
            out.extend(element_response(&point_model(p, d, kind, t)?, &d.freq_hz, el)?);
        }
        Ok(out)
    };
    let f = fit_parameter(&all, &h, std.as_deref(), bounds)?;
    let per = points.iter().map(|d| evaluate(p, d, kind, f.value)).collect::<Result<_>>()?;
    Ok((f.value, per))
}
