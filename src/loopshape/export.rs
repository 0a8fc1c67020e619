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

use super::any::AnyController;
use super::file::DiscreteControllerFile;
use crate::C64;
use crate::control::Design;
use crate::error::{Error, Result};
use crate::lti::{DelayedSs, Domain, Method, StateSpace, poly};
use crate::stage::Notes;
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

    /// A dependency-free C99 implementation `(header, source)` with functions `NAME_reset` and
    /// `NAME_step(state, e, u)` (module doc); coefficients with 17 significant digits. The source
    /// includes the header as `header_file`.
    ///
    /// # Errors
    /// A name that is not a C identifier.
    pub fn c_source(&self, name: &str, header_file: &str) -> Result<(String, String)> {
        c_identifier(name)?;
        let (nu, n) = (self.tu.nrows(), self.loops.len());
        let ny = self.ty.ncols();
        let nsec: usize = self.loops.iter().flatten().map(|l| l.sections.len()).sum::<usize>().max(1);
        let ndelay: usize = self.loops.iter().flatten().map(|l| l.delay_samples).sum::<usize>().max(1);
        let up = name.to_ascii_uppercase();
        let g = |v: f64| format!("{v:.16e}");
        let header = format!(
            "/* {header_file}: discrete controller generated by frfkit {ver}.\n * u = T_u * diag(z^-k_i C_i(z)) * T_y * e, sample time {dt} s ({method}).\n */\n#ifndef {up}_H\n#define {up}_H\n\n#define {up}_NY {ny} /* controller inputs e (plant outputs) */\n#define {up}_NU {nu} /* controller outputs u (plant inputs) */\n#define {up}_NSEC {nsec}\n#define {up}_NDELAY {ndelay} /* ring-buffer samples of the loops' delays */\n#define {up}_DT {dtv}\n\ntypedef struct {{\n    double w[{up}_NSEC][2];\n    double d[{up}_NDELAY];\n    int p[{n}];\n}} {name}_state;\n\nvoid {name}_reset({name}_state *s);\nvoid {name}_step({name}_state *s, const double e[{up}_NY], double u[{up}_NU]);\n\n#endif\n",
            ver = env!("CARGO_PKG_VERSION"),
            dt = self.dt,
            method = self.method.name(),
            dtv = g(self.dt),
        );
        let mut src = format!(
            "/* generated by frfkit {}; do not edit. */\n#include \"{header_file}\"\n\n",
            env!("CARGO_PKG_VERSION")
        );
        let rows = |m: &DMatrix<f64>| -> String {
            (0..m.nrows())
                .map(|i| {
                    format!("    {{{}}}", (0..m.ncols()).map(|j| g(m[(i, j)])).collect::<Vec<_>>().join(", "))
                })
                .collect::<Vec<_>>()
                .join(",\n")
        };
        src += &format!("static const double TY[{n}][{up}_NY] = {{\n{}\n}};\n", rows(&self.ty));
        src += &format!("static const double TU[{up}_NU][{n}] = {{\n{}\n}};\n", rows(&self.tu));
        let mut secs = Vec::new();
        let mut first = Vec::new();
        let mut count = Vec::new();
        for l in &self.loops {
            first.push(secs.len());
            count.push(l.as_ref().map_or(0, |l| l.sections.len()));
            if let Some(l) = l {
                secs.extend(l.sections.iter().copied());
            }
        }
        if secs.is_empty() {
            secs.push([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]);
        }
        src += &format!(
            "/* sections b0, b1, b2, a0 (= 1), a1, a2 */\nstatic const double SOS[{up}_NSEC][6] = {{\n{}\n}};\n",
            secs.iter()
                .map(|s| format!("    {{{}}}", s.iter().map(|v| g(*v)).collect::<Vec<_>>().join(", ")))
                .collect::<Vec<_>>()
                .join(",\n")
        );
        let list = |v: &[usize]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ");
        let delay: Vec<usize> =
            self.loops.iter().map(|l| l.as_ref().map_or(0, |l| l.delay_samples)).collect();
        let offset: Vec<usize> = delay.iter().scan(0, |o, d| Some(std::mem::replace(o, *o + d))).collect();
        src += &format!(
            "static const int FIRST[{n}] = {{{}}};\nstatic const int COUNT[{n}] = {{{}}};\n/* each loop's delay: a ring buffer of DLEN samples at DOFF in the state */\nstatic const long DOFF[{n}] = {{{}}};\nstatic const long DLEN[{n}] = {{{}}};\n\n",
            list(&first),
            list(&count),
            list(&offset),
            list(&delay)
        );
        src += &format!(
            "void {name}_reset({name}_state *s)\n{{\n    long k;\n    for (k = 0; k < {up}_NSEC; ++k) {{\n        s->w[k][0] = 0.0;\n        s->w[k][1] = 0.0;\n    }}\n    for (k = 0; k < {up}_NDELAY; ++k) {{\n        s->d[k] = 0.0;\n    }}\n    for (k = 0; k < {n}; ++k) {{\n        s->p[k] = 0;\n    }}\n}}\n\n"
        );
        src += &format!(
            "void {name}_step({name}_state *s, const double e[{up}_NY], double u[{up}_NU])\n{{\n    double c[{n}];\n    int i, j, k;\n    for (i = 0; i < {n}; ++i) {{\n        double x = 0.0;\n        for (j = 0; j < {up}_NY; ++j) {{\n            x += TY[i][j] * e[j];\n        }}\n        if (COUNT[i] == 0) {{\n            x = 0.0; /* open loop */\n        }}\n        for (k = FIRST[i]; k < FIRST[i] + COUNT[i]; ++k) {{\n            const double *q = SOS[k];\n            double y = q[0] * x + s->w[k][0];\n            s->w[k][0] = q[1] * x - q[4] * y + s->w[k][1];\n            s->w[k][1] = q[2] * x - q[5] * y;\n            x = y;\n        }}\n        if (DLEN[i] > 0) {{\n            double *r = s->d + DOFF[i];\n            double out = r[s->p[i]];\n            r[s->p[i]] = x;\n            s->p[i] = (int)((s->p[i] + 1) % DLEN[i]);\n            x = out;\n        }}\n        c[i] = x;\n    }}\n    for (j = 0; j < {up}_NU; ++j) {{\n        double v = 0.0;\n        for (i = 0; i < {n}; ++i) {{\n            v += TU[j][i] * c[i];\n        }}\n        u[j] = v;\n    }}\n}}\n"
        );
        Ok((header, src))
    }
}

/// What to export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportRequest {
    /// Loop sample time \[s\] and discretisation.
    pub dt: f64,
    /// The discretisation.
    pub method: Method,
    /// C identifier prefix.
    pub c_name: String,
    /// The C header's file name (the source includes it).
    pub header_file: String,
    /// The C files' names, recorded in the document.
    pub c_files: Vec<String>,
}

/// The exported controller.
#[derive(Debug, Clone)]
pub struct ExportReport {
    /// The body of `frfkit/discrete-controller@2`.
    pub file: DiscreteControllerFile,
    /// The C header.
    pub header: String,
    /// The C source.
    pub source: String,
    /// The summary.
    pub notes: Notes,
}

/// The discrete controller of `controller` (any controller file, see [`AnyController`];
/// `name` for messages) for a real-time target: for a design of loops, per loop the discrete
/// state space and second-order sections, the whole MIMO controller as one state space, and a
/// dependency-free C99 implementation; for a full controller its state space and state-space C
/// code ([`export_full`]).
///
/// # Errors
/// A loop rate that is not positive, a controller that cannot be discretised (a delay that is
/// not a whole number of samples, ...).
pub fn export(req: &ExportRequest, controller: &AnyController, name: &str) -> Result<ExportReport> {
    if !(req.dt > 0.0 && req.dt.is_finite()) {
        return Err(
            Error::usage(format!("the loop rate {} Hz must be positive", 1.0 / req.dt)).with_field("fs")
        );
    }
    if controller.design.full.is_some() {
        let k = controller.state_space()?;
        return export_full(req, &k, name);
    }
    let design = &controller.design;
    // an exported controller runs at its own rate
    if controller.kind == super::any::ControllerKind::Exported
        && let Some((dt, _)) = design.discrete
        && ((dt - req.dt) / dt).abs() > 1e-9
    {
        return Err(Error::usage(format!(
            "{name}: the controller runs at {} Hz, not at the requested {} Hz (export its controller@1 file at that rate)",
            1.0 / dt,
            1.0 / req.dt
        ))
        .with_field("fs"));
    }
    let dc = DiscreteController::new(design, req.dt, req.method).map_err(|e| e.context(name))?;
    let (header, source) = dc.c_source(&req.c_name, &req.header_file)?;
    let file = DiscreteControllerFile::new(
        &dc,
        controller.outputs.iter().map(|o| format!("e_{o}")).collect(),
        controller.inputs.clone(),
        req.c_files.clone(),
    )?;
    let mut notes = Notes::new();
    notes.info(format!(
        "{} loop(s) at {} Hz ({}), {} section(s), {} states",
        file.loops.len(),
        1.0 / req.dt,
        req.method.name(),
        file.loops.iter().map(|l| l.sections.len()).sum::<usize>(),
        file.state_space.a.len()
    ));
    let delays: usize = file.loops.iter().map(|l| l.delay_samples).sum();
    if delays > 0 {
        notes.info(format!("delays kept as delays: {delays} sample(s) in ring buffers"));
    }
    Ok(ExportReport { file, header, source, notes })
}

/// A C identifier, or an error.
fn c_identifier(name: &str) -> Result<()> {
    if name.is_empty()
        || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        || name.starts_with(|c: char| c.is_ascii_digit())
    {
        return Err(Error::usage(format!("'{name}' is not a C identifier")));
    }
    Ok(())
}

/// A dependency-free C99 implementation `(header, source)` of a full discrete controller `k`
/// (`e → u`) in state-space form: `u = C x + D e`, then `x ← A x + B e`; coefficients with 17
/// significant digits, functions `NAME_reset` and `NAME_step(state, e, u)` as for designs of
/// loops.
///
/// # Errors
/// A name that is not a C identifier, or a continuous model.
pub fn full_c_source(k: &StateSpace, name: &str, header_file: &str) -> Result<(String, String)> {
    c_identifier(name)?;
    let Domain::Discrete { dt } = k.domain else {
        return Err(Error::usage("C export needs a discrete controller"));
    };
    let (nx, ny, nu) = (k.n_states(), k.n_inputs(), k.n_outputs());
    let up = name.to_ascii_uppercase();
    let g = |v: f64| format!("{v:.16e}");
    let header = format!(
        "/* {header_file}: discrete controller generated by frfkit {ver}.\n * x[k+1] = A x[k] + B e[k], u[k] = C x[k] + D e[k], sample time {dt} s.\n */\n#ifndef {up}_H\n#define {up}_H\n\n#define {up}_NY {ny} /* controller inputs e (plant outputs) */\n#define {up}_NU {nu} /* controller outputs u (plant inputs) */\n#define {up}_NX {nx} /* states */\n#define {up}_DT {dtv}\n\ntypedef struct {{\n    double x[{nxa}];\n}} {name}_state;\n\nvoid {name}_reset({name}_state *s);\nvoid {name}_step({name}_state *s, const double e[{up}_NY], double u[{up}_NU]);\n\n#endif\n",
        ver = env!("CARGO_PKG_VERSION"),
        dtv = g(dt),
        nxa = nx.max(1),
    );
    let rows = |m: &DMatrix<f64>, cols: usize| -> String {
        (0..m.nrows())
            .map(|i| {
                let v: Vec<String> =
                    (0..cols).map(|j| if j < m.ncols() { g(m[(i, j)]) } else { g(0.0) }).collect();
                format!("    {{{}}}", v.join(", "))
            })
            .collect::<Vec<_>>()
            .join(",\n")
    };
    let pad = |m: &DMatrix<f64>, r: usize, c: usize| {
        let mut out = DMatrix::zeros(r.max(1), c.max(1));
        out.view_mut((0, 0), (m.nrows(), m.ncols())).copy_from(m);
        out
    };
    let (a, b, c) = (pad(&k.a, nx, nx), pad(&k.b, nx, ny), pad(&k.c, nu, nx));
    let mut src = format!(
        "/* generated by frfkit {}; do not edit. */\n#include \"{header_file}\"\n\n",
        env!("CARGO_PKG_VERSION")
    );
    let (nxa, c_cols) = (nx.max(1), nx.max(1));
    src += &format!("static const double A[{nxa}][{nxa}] = {{\n{}\n}};\n", rows(&a, nxa));
    src += &format!("static const double B[{nxa}][{up}_NY] = {{\n{}\n}};\n", rows(&b, ny));
    src += &format!("static const double C[{up}_NU][{c_cols}] = {{\n{}\n}};\n", rows(&c, c_cols));
    src += &format!("static const double D[{up}_NU][{up}_NY] = {{\n{}\n}};\n\n", rows(&k.d, ny));
    src += &format!(
        "void {name}_reset({name}_state *s)\n{{\n    int k;\n    for (k = 0; k < {nxa}; ++k) {{\n        s->x[k] = 0.0;\n    }}\n}}\n\n"
    );
    src += &format!(
        "void {name}_step({name}_state *s, const double e[{up}_NY], double u[{up}_NU])\n{{\n    double xn[{nxa}];\n    int i, j;\n    for (i = 0; i < {up}_NU; ++i) {{\n        double v = 0.0;\n        for (j = 0; j < {up}_NX; ++j) {{\n            v += C[i][j] * s->x[j];\n        }}\n        for (j = 0; j < {up}_NY; ++j) {{\n            v += D[i][j] * e[j];\n        }}\n        u[i] = v;\n    }}\n    for (i = 0; i < {up}_NX; ++i) {{\n        double v = 0.0;\n        for (j = 0; j < {up}_NX; ++j) {{\n            v += A[i][j] * s->x[j];\n        }}\n        for (j = 0; j < {up}_NY; ++j) {{\n            v += B[i][j] * e[j];\n        }}\n        xn[i] = v;\n    }}\n    for (i = 0; i < {up}_NX; ++i) {{\n        s->x[i] = xn[i];\n    }}\n}}\n"
    );
    Ok((header, src))
}

/// The export of a full controller `k` (`e → u`, from a model@1 or discrete-controller@2
/// file; `inputs` its error names, `outputs` the plant inputs): discretised at `req.dt` by
/// `req.method` when continuous (a discrete one must already run at `req.dt`), the whole state
/// space in `frfkit/discrete-controller@2` (no loops, empty `T_u`/`T_y`) and its C source.
///
/// # Errors
/// A discrete controller at another rate, a discretisation that fails, a bad C name.
pub fn export_full(req: &ExportRequest, k: &StateSpace, name: &str) -> Result<ExportReport> {
    let kd = match k.domain {
        Domain::Continuous => {
            let mut kd = k.c2d(req.dt, req.method).map_err(|e| e.context(name))?;
            (kd.inputs, kd.outputs) = (k.inputs.clone(), k.outputs.clone());
            kd
        }
        Domain::Discrete { dt } if ((dt - req.dt) / dt).abs() <= 1e-9 => k.clone(),
        Domain::Discrete { dt } => {
            return Err(Error::usage(format!(
                "{name}: the controller runs at {} Hz, not at the requested {} Hz (resample it with model d2c / discretize)",
                1.0 / dt,
                1.0 / req.dt
            ))
            .with_field("fs"));
        }
    };
    let (header, source) = full_c_source(&kd, &req.c_name, &req.header_file)?;
    let nu = kd.n_outputs();
    let file = DiscreteControllerFile {
        discretization: crate::control::file::DiscretizationSpec::from_method(req.dt, req.method),
        dt: req.dt,
        inputs: kd.inputs.clone(),
        outputs: kd.outputs.clone(),
        tu: vec![Vec::new(); nu],
        ty: Vec::new(),
        loops: Vec::new(),
        state_space: kd.matrices_file(),
        output_delays: Some(vec![0; nu]),
        c_files: req.c_files.clone(),
    };
    let mut notes = Notes::new();
    notes.info(format!(
        "full controller at {} Hz{}: {} states, {} → {} channels (state-space C code)",
        1.0 / req.dt,
        if k.domain == Domain::Continuous { format!(" ({})", req.method.name()) } else { String::new() },
        kd.n_states(),
        kd.n_inputs(),
        kd.n_outputs()
    ));
    Ok(ExportReport { file, header, source, notes })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::controller::{Controller, Evaluation};
    use std::f64::consts::TAU;

    fn design(exprs: &[&str]) -> Design {
        let n = exprs.len();
        Design::new(
            exprs.iter().map(|e| (!e.is_empty()).then(|| Controller::parse(e).unwrap())).collect(),
            DMatrix::identity(n, n),
            DMatrix::identity(n, n),
            None,
            vec![],
            0.0,
        )
        .unwrap()
    }

    #[test]
    fn sections_reproduce_the_discretised_controller() {
        let exprs = [
            "1.15e6 * pole(20) * pole(40) * pi(0.25)",
            "3 * notch(50, 0.05, 0.7) * lp2(120, 0.4) * pi(2) * delay(0.003)",
            "2 * lead(1, 10) * lp1(30)",
            "tf(1, 0, 4e4; 1, 30, 1e4, 0)",
        ];
        for method in [Method::Foh, Method::Zoh, Method::Tustin { prewarp_hz: Some(50.0) }] {
            for e in exprs {
                let d = design(&[e]);
                let dc = DiscreteController::new(&d, 1e-3, method).unwrap();
                let l = dc.loops[0].as_ref().unwrap();
                let c = d.loops[0].as_ref().unwrap();
                let ev = Evaluation::new(c, Some((1e-3, method))).unwrap();
                let lines = [0.05, 1.0, 13.0, 90.0, 333.0, 499.0];
                // relative to the largest value: Tustin's double zeros at z = −1 come out of the
                // root finder to ~1e-8 (a double root), which only matters where |C| is tiny
                let scale = lines.iter().map(|&f| ev.at(c, f).unwrap().norm()).fold(0.0, f64::max);
                for f in lines {
                    let z = C64::from_polar(1.0, TAU * f * 1e-3);
                    let want = ev.at(c, f).unwrap();
                    // the delay is a ring buffer after the rational part
                    let dz = z.powi(-(l.delay_samples as i32));
                    let sos = sections_at(&l.sections, z) * dz;
                    let ss = l.model.eval_at(z).unwrap()[(0, 0)] * dz;
                    assert!((sos - want).norm() < 1e-10 * scale, "{e} {method:?} {f} Hz: {sos} vs {want}");
                    assert!((ss - want).norm() < 1e-11 * scale, "{e} {method:?} {f} Hz (ss)");
                }
                assert!(l.sections.iter().all(|s| s[3] == 1.0));
            }
        }
    }

    #[test]
    fn c_identifiers_are_checked() {
        let dc = DiscreteController::new(&design(&["2 * pi(1)"]), 1e-3, Method::Foh).unwrap();
        assert!(dc.c_source("9x", "a.h").is_err() && dc.c_source("a-b", "a.h").is_err());
        let (h, c) = dc.c_source("ctrl", "ctrl.h").unwrap();
        assert!(h.contains("void ctrl_step(ctrl_state *s") && c.contains("#include \"ctrl.h\""));
    }
}
