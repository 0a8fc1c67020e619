//! Interconnections of state-space models (python-control's `series`, `append`, `lft`,
//! `feedback`; Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, §3.6 and §10.1 for the
//! linear fractional transformation). Every function checks that the domains (and sample
//! times) agree and the channels fit.

use super::{Domain, StateSpace, default_names};
use crate::error::{Error, Result};
use nalgebra::DMatrix;

fn same_domain(a: &StateSpace, b: &StateSpace, what: &str) -> Result<Domain> {
    match (a.domain, b.domain) {
        (Domain::Continuous, Domain::Continuous) => Ok(Domain::Continuous),
        (Domain::Discrete { dt: x }, Domain::Discrete { dt: y }) if ((x - y) / x).abs() <= 1e-9 => {
            Ok(Domain::Discrete { dt: x })
        }
        (x, y) => {
            Err(Error::usage(format!("{what}: the models live in different domains ({x:?} and {y:?})")))
        }
    }
}

fn block(rows: &[&[&DMatrix<f64>]]) -> DMatrix<f64> {
    let heights: Vec<usize> = rows.iter().map(|r| r[0].nrows()).collect();
    let widths: Vec<usize> = rows[0].iter().map(|m| m.ncols()).collect();
    let mut out = DMatrix::zeros(heights.iter().sum(), widths.iter().sum());
    let mut r0 = 0;
    for (i, row) in rows.iter().enumerate() {
        let mut c0 = 0;
        for (j, m) in row.iter().enumerate() {
            if m.nrows() > 0 && m.ncols() > 0 {
                out.view_mut((r0, c0), (heights[i], widths[j])).copy_from(m);
            }
            c0 += widths[j];
        }
        r0 += heights[i];
    }
    out
}

/// A generalised plant split at its last `p2` outputs (y) and last `m2` inputs (u).
#[derive(Debug, Clone)]
pub struct Blocks {
    /// B₁ (from w).
    pub b1: DMatrix<f64>,
    /// B₂ (from u).
    pub b2: DMatrix<f64>,
    /// C₁ (to z).
    pub c1: DMatrix<f64>,
    /// C₂ (to y).
    pub c2: DMatrix<f64>,
    /// D₁₁ (w → z).
    pub d11: DMatrix<f64>,
    /// D₁₂ (u → z).
    pub d12: DMatrix<f64>,
    /// D₂₁ (w → y).
    pub d21: DMatrix<f64>,
    /// D₂₂ (u → y).
    pub d22: DMatrix<f64>,
}

impl StateSpace {
    /// The negative-feedback loop `r → y` of this plant (`ny × nu`) and the controller `ctrl`
    /// (`nu × ny`): `e = r − y`, `u = C_k x_k + D_k e`, `y = C_p x_p + D_p u`; the loop equation
    /// `u = N(C_k x_k + D_k r − D_k C_p x_p)` with `N = (I + D_k D_p)⁻¹` gives one model in the
    /// state `[x_p; x_k]` (python-control's `feedback(G·K)` seen from `r`, with `u` and `e`
    /// eliminated; Skogestad & Postlethwaite 2005, §3.2). Its inputs are named `r_<output>`.
    ///
    /// # Errors
    /// Domains or sample times that differ, channels that do not fit, an algebraic loop without
    /// solution.
    pub fn feedback(&self, ctrl: &StateSpace) -> Result<StateSpace> {
        let plant = self;
        let domain = same_domain(plant, ctrl, "the closed loop of plant and controller")?;
        let (ny, nu) = (plant.n_outputs(), plant.n_inputs());
        if ctrl.n_inputs() != ny || ctrl.n_outputs() != nu {
            return Err(Error::data(format!(
                "the controller maps {} signals to {}, the plant has {ny} outputs and {nu} inputs",
                ctrl.n_inputs(),
                ctrl.n_outputs()
            )));
        }
        let (np, nk) = (plant.n_states(), ctrl.n_states());
        let n = (DMatrix::<f64>::identity(nu, nu) + &ctrl.d * &plant.d)
            .try_inverse()
            .ok_or_else(|| Error::numerical("I + D_k D_p is singular: the algebraic loop has no solution"))?;
        // u = Ux·[x_p; x_k] + Ur·r
        let mut ux = DMatrix::zeros(nu, np + nk);
        ux.view_mut((0, 0), (nu, np)).copy_from(&(-&n * &ctrl.d * &plant.c));
        ux.view_mut((0, np), (nu, nk)).copy_from(&(&n * &ctrl.c));
        let ur = &n * &ctrl.d;
        // y = Yx x + Yr r
        let mut yx = DMatrix::zeros(ny, np + nk);
        yx.view_mut((0, 0), (ny, np)).copy_from(&plant.c);
        let yx = yx + &plant.d * &ux;
        let yr = &plant.d * &ur;
        let mut a = DMatrix::zeros(np + nk, np + nk);
        let mut b = DMatrix::zeros(np + nk, ny);
        // x_p⁺ = A_p x_p + B_p u
        let mut top = &plant.b * &ux;
        let mut v = top.view_mut((0, 0), (np, np));
        v += &plant.a;
        a.view_mut((0, 0), (np, np + nk)).copy_from(&top);
        b.view_mut((0, 0), (np, ny)).copy_from(&(&plant.b * &ur));
        // x_k⁺ = A_k x_k + B_k (r − y)
        let mut bot = -&ctrl.b * &yx;
        let mut v = bot.view_mut((0, np), (nk, nk));
        v += &ctrl.a;
        a.view_mut((np, 0), (nk, np + nk)).copy_from(&bot);
        b.view_mut((np, 0), (nk, ny)).copy_from(&(&ctrl.b * (DMatrix::identity(ny, ny) - &yr)));
        StateSpace::new(
            a,
            b,
            yx,
            yr,
            domain,
            plant.outputs.iter().map(|o| format!("r_{o}")).collect(),
            plant.outputs.clone(),
        )
    }

    /// The blocks of `[z; y] = P [w; u]` with `y` the last `p2` outputs and `u` the last `m2`
    /// inputs (`p2`, `m2` at most the channel counts).
    pub fn blocks(&self, p2: usize, m2: usize) -> Blocks {
        let (p1, m1) = (self.n_outputs() - p2, self.n_inputs() - m2);
        Blocks {
            b1: self.b.columns(0, m1).into_owned(),
            b2: self.b.columns(m1, m2).into_owned(),
            c1: self.c.rows(0, p1).into_owned(),
            c2: self.c.rows(p1, p2).into_owned(),
            d11: self.d.view((0, 0), (p1, m1)).into_owned(),
            d12: self.d.view((0, m1), (p1, m2)).into_owned(),
            d21: self.d.view((p1, 0), (p2, m1)).into_owned(),
            d22: self.d.view((p1, m1), (p2, m2)).into_owned(),
        }
    }

    /// A static gain `D` (no states).
    pub fn gain(d: DMatrix<f64>, domain: Domain) -> StateSpace {
        let (ny, nu) = d.shape();
        StateSpace {
            a: DMatrix::zeros(0, 0),
            b: DMatrix::zeros(0, nu),
            c: DMatrix::zeros(ny, 0),
            d,
            domain,
            inputs: default_names("u", nu),
            outputs: default_names("y", ny),
        }
    }

    /// `next · self`: `self`'s outputs drive `next`'s inputs; states `[x_self; x_next]`.
    ///
    /// # Errors
    /// Different domains, or `next` takes a different number of inputs than `self` gives.
    pub fn then(&self, next: &StateSpace) -> Result<StateSpace> {
        let domain = same_domain(self, next, "series connection")?;
        if next.n_inputs() != self.n_outputs() {
            return Err(Error::usage(format!(
                "series connection: {} outputs feed a model of {} inputs",
                self.n_outputs(),
                next.n_inputs()
            )));
        }
        let (n1, n2) = (self.n_states(), next.n_states());
        let z12 = DMatrix::zeros(n1, n2);
        let a = block(&[&[&self.a, &z12], &[&(&next.b * &self.c), &next.a]]);
        let b = block(&[&[&self.b], &[&(&next.b * &self.d)]]);
        let c = block(&[&[&(&next.d * &self.c), &next.c]]);
        let d = &next.d * &self.d;
        StateSpace::new(a, b, c, d, domain, self.inputs.clone(), next.outputs.clone())
    }

    /// Block diagonal `diag(self, other)`: inputs and outputs stacked.
    ///
    /// # Errors
    /// Different domains.
    pub fn append(&self, other: &StateSpace) -> Result<StateSpace> {
        let domain = same_domain(self, other, "append")?;
        let (n1, n2) = (self.n_states(), other.n_states());
        let a = block(&[&[&self.a, &DMatrix::zeros(n1, n2)], &[&DMatrix::zeros(n2, n1), &other.a]]);
        let b = block(&[
            &[&self.b, &DMatrix::zeros(n1, other.n_inputs())],
            &[&DMatrix::zeros(n2, self.n_inputs()), &other.b],
        ]);
        let c = block(&[
            &[&self.c, &DMatrix::zeros(self.n_outputs(), n2)],
            &[&DMatrix::zeros(other.n_outputs(), n1), &other.c],
        ]);
        let d = block(&[
            &[&self.d, &DMatrix::zeros(self.n_outputs(), other.n_inputs())],
            &[&DMatrix::zeros(other.n_outputs(), self.n_inputs()), &other.d],
        ]);
        let names = |a: &[String], b: &[String], prefix: &str| {
            let all: Vec<String> = a.iter().chain(b).cloned().collect();
            let unique: std::collections::BTreeSet<&String> = all.iter().collect();
            if unique.len() == all.len() { all } else { default_names(prefix, a.len() + b.len()) }
        };
        let inputs = names(&self.inputs, &other.inputs, "u");
        let outputs = names(&self.outputs, &other.outputs, "y");
        StateSpace::new(a, b, c, d, domain, inputs, outputs)
    }

    /// The same model with its outputs stacked on `other`'s for a common input
    /// (`[self; other]`).
    ///
    /// # Errors
    /// Different domains or input counts.
    pub fn stack(&self, other: &StateSpace) -> Result<StateSpace> {
        if self.n_inputs() != other.n_inputs() {
            return Err(Error::usage("stack: the models take different numbers of inputs"));
        }
        let both = self.append(other)?;
        let nu = self.n_inputs();
        let split = StateSpace::gain(
            block(&[&[&DMatrix::identity(nu, nu)], &[&DMatrix::identity(nu, nu)]]),
            both.domain,
        );
        let mut out = split.then(&both)?;
        out.inputs = self.inputs.clone();
        Ok(out)
    }

    /// `self − other` (same inputs and outputs).
    ///
    /// # Errors
    /// Different domains or channel counts.
    pub fn minus(&self, other: &StateSpace) -> Result<StateSpace> {
        if self.n_outputs() != other.n_outputs() {
            return Err(Error::usage("difference: the models have different numbers of outputs"));
        }
        let ny = self.n_outputs();
        let both = self.stack(other)?;
        let diff = StateSpace::gain(
            DMatrix::from_fn(ny, 2 * ny, |i, j| {
                if j == i {
                    1.0
                } else if j == ny + i {
                    -1.0
                } else {
                    0.0
                }
            }),
            both.domain,
        );
        let mut out = both.then(&diff)?;
        out.outputs = self.outputs.clone();
        Ok(out)
    }

    /// `k · self` (outputs scaled).
    pub fn scaled(&self, k: f64) -> StateSpace {
        let mut out = self.clone();
        out.c *= k;
        out.d *= k;
        out
    }

    /// The lower linear fractional transformation `F_l(P, K)`: `self` is P with inputs
    /// `[w; u]` and outputs `[z; y]`, the last `k.n_outputs()` inputs are u and the last
    /// `k.n_inputs()` outputs are y, and `u = K y` (positive feedback, Zhou–Doyle–Glover's
    /// convention). With `M = (I − D₂₂D_K)⁻¹` and `N = (I − D_K D₂₂)⁻¹` the closed loop is
    /// `y = M(C₂x + D₂₁w + D₂₂C_K x_K)`, `u = N C_K x_K + D_K M (C₂ x + D₂₁ w)`, states
    /// `[x; x_K]`.
    ///
    /// # Errors
    /// Different domains, K larger than P's channels, or `I − D₂₂D_K` singular (an ill-posed
    /// loop).
    pub fn lft(&self, k: &StateSpace) -> Result<StateSpace> {
        let domain = same_domain(self, k, "closed loop")?;
        let (p2, m2) = (k.n_inputs(), k.n_outputs());
        let (p, m) = (self.n_outputs(), self.n_inputs());
        if p2 > p || m2 > m {
            return Err(Error::usage(format!(
                "closed loop: a {}×{} controller does not fit a plant of {m} inputs and {p} outputs",
                m2, p2
            )));
        }
        let (p1, m1) = (p - p2, m - m2);
        let n = self.n_states();
        let Blocks { b1, b2, c1, c2, d11, d12, d21, d22 } = self.blocks(p2, m2);
        let mm = (DMatrix::<f64>::identity(p2, p2) - &d22 * &k.d)
            .try_inverse()
            .ok_or_else(|| Error::numerical("closed loop: I − D₂₂D_K is singular (the loop is ill-posed)"))?;
        let nn = DMatrix::<f64>::identity(m2, m2) + &k.d * &mm * &d22; // (I − D_K D₂₂)⁻¹
        // y = Yx [x; x_K] + Yw w,  u = Ux [x; x_K] + Uw w
        let yx = block(&[&[&(&mm * &c2), &(&mm * &d22 * &k.c)]]);
        let yw = &mm * &d21;
        let ux = block(&[&[&(&k.d * &mm * &c2), &(&nn * &k.c)]]);
        let uw = &k.d * &mm * &d21;
        let nk = k.n_states();
        let a = block(&[&[&self.a, &DMatrix::zeros(n, nk)], &[&DMatrix::zeros(nk, n), &k.a]])
            + block(&[&[&b2], &[&DMatrix::zeros(nk, m2)]]) * &ux
            + block(&[&[&DMatrix::zeros(n, p2)], &[&k.b]]) * &yx;
        let b = block(&[&[&(&b1 + &b2 * &uw)], &[&(&k.b * &yw)]]);
        let c = block(&[&[&c1, &DMatrix::zeros(p1, nk)]]) + &d12 * &ux;
        let d = &d11 + &d12 * &uw;
        StateSpace::new(a, b, c, d, domain, self.inputs[..m1].to_vec(), self.outputs[..p1].to_vec())
    }
}
