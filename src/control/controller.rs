//! Controllers written as products of blocks, e.g. `1.15e6 * pole(20) * pole(40) * pi(0.63)`
//! (eq. 5.12). Every block is a continuous transfer function in s; frequencies are in Hz,
//! `ω = 2πf`.
//!
//! | block | transfer function |
//! | --- | --- |
//! | number | gain |
//! | `int` | `1/s` |
//! | `pi(f)` | `(s/ω + 1)/s` (eq. 5.12's last factor) |
//! | `pid(fi, fd, fr)` | `(s/ωi + 1)/s · (s/ωd + 1)/(s/ωr + 1)`: series PID with roll-off |
//! | `pole(f)` | `1/(s + ω)`, unnormalised as in eq. 5.12 |
//! | `lp1(f)` | `1/(s/ω + 1)` |
//! | `lp2(f, ζ)` | `1/((s/ω)² + 2ζ s/ω + 1)` |
//! | `lead(fz, fp)` | `(s/ωz + 1)/(s/ωp + 1)` |
//! | `notch(f, ζz, ζp)` | `((s/ω)² + 2ζz s/ω + 1)/((s/ω)² + 2ζp s/ω + 1)` |
//! | `tf(b0, b1, …; a0, a1, …)` | `(b0 sᵐ + …)/(a0 sⁿ + …)` |
//! | `delay(T)` | `e^{−sT}` (T in seconds) |

use crate::C64;
use crate::error::{Error, Result};
use crate::lti::{Domain, Method, Rational, StateSpace, TransferFunction};
use std::f64::consts::TAU;

/// Largest numerator or denominator degree of a controller or weight expression.
pub const MAX_DEGREE: usize = 200;

/// A parsed controller: a rational part and a delay.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// The expression as given.
    pub expr: String,
    /// The product of the rational blocks.
    pub tf: Rational,
    /// Total delay in seconds.
    pub delay_s: f64,
}

fn poly_mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

const BLOCKS: &str = "number, int, pi(f), pid(fi,fd,fr), pole(f), lp1(f), lp2(f,zeta), lead(fz,fp), notch(f,zz,zp), tf(num;den), delay(T)";

fn args(name: &str, inner: &str, count: usize) -> Result<Vec<f64>> {
    let v: Vec<f64> = inner
        .split(',')
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| Error::usage(format!("{name}(…): '{}' is not a number", s.trim())))
        })
        .collect::<Result<_>>()?;
    if v.len() != count {
        return Err(Error::usage(format!("{name} takes {count} argument(s), got {}", v.len())));
    }
    Ok(v)
}

fn positive(name: &str, v: &[f64]) -> Result<()> {
    if v.iter().all(|x| *x > 0.0) {
        Ok(())
    } else {
        Err(Error::usage(format!("{name}: frequencies must be positive")))
    }
}

/// One block: `(num, den)` or a delay.
fn block(text: &str) -> Result<(Vec<f64>, Vec<f64>, f64)> {
    let t = text.trim();
    if let Ok(g) = t.parse::<f64>() {
        if !g.is_finite() {
            return Err(Error::usage(format!("gain '{t}' is not finite")));
        }
        return Ok((vec![g], vec![1.0], 0.0));
    }
    if t == "int" {
        return Ok((vec![1.0], vec![1.0, 0.0], 0.0));
    }
    let (name, inner) = t
        .strip_suffix(')')
        .and_then(|s| s.split_once('('))
        .ok_or_else(|| Error::usage(format!("'{t}' is not a block (blocks: {BLOCKS})")))?;
    let name = name.trim();
    let w = |f: f64| TAU * f;
    Ok(match name {
        "pi" => {
            let a = args(name, inner, 1)?;
            positive(name, &a)?;
            (vec![1.0 / w(a[0]), 1.0], vec![1.0, 0.0], 0.0)
        }
        "pid" => {
            let a = args(name, inner, 3)?;
            positive(name, &a)?;
            let n = poly_mul(&[1.0 / w(a[0]), 1.0], &[1.0 / w(a[1]), 1.0]);
            let d = poly_mul(&[1.0, 0.0], &[1.0 / w(a[2]), 1.0]);
            (n, d, 0.0)
        }
        "pole" => {
            let a = args(name, inner, 1)?;
            positive(name, &a)?;
            (vec![1.0], vec![1.0, w(a[0])], 0.0)
        }
        "lp1" => {
            let a = args(name, inner, 1)?;
            positive(name, &a)?;
            (vec![1.0], vec![1.0 / w(a[0]), 1.0], 0.0)
        }
        "lp2" => {
            let a = args(name, inner, 2)?;
            positive(name, &a[..1])?;
            let wn = w(a[0]);
            (vec![1.0], vec![1.0 / (wn * wn), 2.0 * a[1] / wn, 1.0], 0.0)
        }
        "lead" => {
            let a = args(name, inner, 2)?;
            positive(name, &a)?;
            (vec![1.0 / w(a[0]), 1.0], vec![1.0 / w(a[1]), 1.0], 0.0)
        }
        "notch" => {
            let a = args(name, inner, 3)?;
            positive(name, &a[..1])?;
            let wn = w(a[0]);
            (vec![1.0 / (wn * wn), 2.0 * a[1] / wn, 1.0], vec![1.0 / (wn * wn), 2.0 * a[2] / wn, 1.0], 0.0)
        }
        "tf" => {
            let (n, d) = inner
                .split_once(';')
                .ok_or_else(|| Error::usage("tf(num; den): separate the coefficient lists by ';'"))?;
            let list = |s: &str| -> Result<Vec<f64>> {
                s.split(',')
                    .map(|x| {
                        x.trim()
                            .parse::<f64>()
                            .ok()
                            .filter(|v| v.is_finite())
                            .ok_or_else(|| Error::usage(format!("tf(…): '{}' is not a number", x.trim())))
                    })
                    .collect()
            };
            (list(n)?, list(d)?, 0.0)
        }
        "delay" => {
            let a = args(name, inner, 1)?;
            if a[0] < 0.0 {
                return Err(Error::usage("delay(T): T must be non-negative"));
            }
            (vec![1.0], vec![1.0], a[0])
        }
        other => return Err(Error::usage(format!("unknown block '{other}' (blocks: {BLOCKS})"))),
    })
}

/// Split at top-level `*` (outside parentheses).
fn factors(expr: &str) -> Result<Vec<&str>> {
    let (mut depth, mut start, mut out) = (0i32, 0usize, Vec::new());
    for (i, ch) in expr.char_indices() {
        match ch {
            '(' => depth += 1,
            ')' => depth -= 1,
            '*' if depth == 0 => {
                out.push(&expr[start..i]);
                start = i + 1;
            }
            _ => {}
        }
        if depth < 0 {
            return Err(Error::usage(format!("'{expr}': unbalanced parentheses")));
        }
    }
    if depth != 0 {
        return Err(Error::usage(format!("'{expr}': unbalanced parentheses")));
    }
    out.push(&expr[start..]);
    if out.iter().any(|f| f.trim().is_empty()) {
        return Err(Error::usage(format!("'{expr}': an empty factor")));
    }
    Ok(out)
}

impl Controller {
    /// Open-loop unstable poles: roots of the denominator with a positive real part (beyond
    /// 1e-9 of their magnitude, so the integrators at `s = 0` do not count). They add to the
    /// plant's in the Nyquist count: `P = P_plant + P_controller`.
    pub fn unstable_poles(&self) -> usize {
        let den = &self.tf.den;
        let lead = den.iter().rev().take_while(|&&v| v == 0.0).count();
        crate::lti::poly::roots(&den[..den.len() - lead])
            .iter()
            .filter(|p| p.re > 1e-9 * p.norm().max(1e-300))
            .count()
    }

    /// Poles at `s = 0` (trailing zero coefficients of the denominator).
    pub fn integrators(&self) -> usize {
        self.tf.den.iter().rev().take_while(|&&v| v == 0.0).count()
    }

    /// The delay as a whole number of samples of `dt` (`loop_index` 0-based, for the message).
    ///
    /// # Errors
    /// A delay that is not a whole number of samples.
    pub fn delay_samples(&self, dt: f64, loop_index: usize) -> Result<usize> {
        let k = self.delay_s / dt;
        if (k - k.round()).abs() > 1e-9 * k.max(1.0) {
            return Err(Error::usage(format!(
                "loop {}: a delay of {} s is not a whole number of samples of {dt} s",
                loop_index + 1,
                self.delay_s
            )));
        }
        Ok(k.round() as usize)
    }

    /// Parse a product of blocks (module doc); numerator and denominator degrees at most
    /// [`MAX_DEGREE`].
    ///
    /// # Errors
    /// Invalid syntax, an unknown block, a block with the wrong number of arguments or a
    /// non-positive frequency.
    pub fn parse(expr: &str) -> Result<Controller> {
        let (mut num, mut den, mut delay) = (vec![1.0], vec![1.0], 0.0);
        for f in factors(expr)? {
            let (n, d, t) = block(f)?;
            // checked before the product is formed: the cost grows with the degree (a weight
            // of degree 3 000 took 153 s in hinf)
            if num.len() + n.len() > MAX_DEGREE + 2 || den.len() + d.len() > MAX_DEGREE + 2 {
                let e = expr.trim();
                let shown: String = e.chars().take(60).collect();
                let more = if e.chars().count() > 60 { "…" } else { "" };
                return Err(Error::usage(format!(
                    "controller '{shown}{more}': a degree beyond the limit of {MAX_DEGREE}"
                )));
            }
            num = poly_mul(&num, &n);
            den = poly_mul(&den, &d);
            delay += t;
        }
        let tf = Rational::new(num, den).map_err(|e| e.context(format!("controller '{expr}'")))?;
        Ok(Controller { expr: expr.trim().to_string(), tf, delay_s: delay })
    }

    /// The controller times `k` (written as the factor `k * …`).
    ///
    /// # Errors
    /// A non-finite factor.
    pub fn scaled(&self, k: f64) -> Result<Controller> {
        Controller::parse(&format!("{k} * {}", self.expr))
    }

    /// `C(s)` at a continuous point.
    pub fn eval_continuous(&self, s: C64) -> C64 {
        self.tf.eval_at(s) * (-s * self.delay_s).exp()
    }

    /// The rational part as a continuous state-space model (no delay).
    ///
    /// # Errors
    /// A delay (it has no finite state space) or an improper rational part.
    pub fn state_space(&self) -> Result<StateSpace> {
        TransferFunction {
            elements: vec![vec![self.tf.clone()]],
            domain: Domain::Continuous,
            inputs: vec!["e".into()],
            outputs: vec!["u".into()],
        }
        .to_state_space()
    }
}

/// How a controller is evaluated on the loop.
#[derive(Debug, Clone)]
pub enum Evaluation {
    /// At `s = j2πf`.
    Continuous,
    /// Discretised at `dt` by `method` and evaluated at `z = e^{j2πf·dt}`; the delay must be a
    /// whole number of samples (`z^{−k}`).
    Discrete {
        /// The discretised rational part.
        model: Box<StateSpace>,
        /// Delay in samples.
        delay_samples: u32,
    },
}

impl Evaluation {
    /// Prepare the evaluation of `c`.
    ///
    /// # Errors
    /// A controller that cannot be discretised with the method (an improper part, a delay that is
    /// not a whole number of samples).
    pub fn new(c: &Controller, discrete: Option<(f64, Method)>) -> Result<Evaluation> {
        let Some((dt, method)) = discrete else { return Ok(Evaluation::Continuous) };
        let k = c.delay_s / dt;
        if (k - k.round()).abs() > 1e-9 * k.max(1.0) {
            return Err(Error::usage(format!(
                "controller '{}': a delay of {} s is not a whole number of samples of {dt} s",
                c.expr, c.delay_s
            )));
        }
        let model = c.state_space()?.c2d(dt, method)?;
        Ok(Evaluation::Discrete { model: Box::new(model), delay_samples: k.round() as u32 })
    }

    /// The controller's response at `f_hz`.
    ///
    /// # Errors
    /// A continuous controller with a pole on the imaginary axis at `f_hz` (other than an
    /// integrator's at 0), or a discrete one at `z = e^{jωT}`.
    pub fn at(&self, c: &Controller, f_hz: f64) -> Result<C64> {
        match self {
            Evaluation::Continuous => Ok(c.eval_continuous(C64::new(0.0, TAU * f_hz))),
            Evaluation::Discrete { model, delay_samples } => {
                let z = model.domain.point(f_hz);
                Ok(model.eval_at(z)?[(0, 0)] * z.powi(-(*delay_samples as i32)))
            }
        }
    }
}
