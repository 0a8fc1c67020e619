use super::Domain;
use crate::C64;
use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// `x⁺ = A x + B u, y = C x + D u`, where `x⁺` is `dx/dt` (continuous) or `x[n+1]` (discrete).
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix, n × n.
    pub a: DMatrix<f64>,
    /// Input matrix, n × nu.
    pub b: DMatrix<f64>,
    /// Output matrix, ny × n.
    pub c: DMatrix<f64>,
    /// Feed-through matrix, ny × nu.
    pub d: DMatrix<f64>,
    /// Continuous or discrete.
    pub domain: Domain,
    /// Input names (nu).
    pub inputs: Vec<String>,
    /// Output names (ny).
    pub outputs: Vec<String>,
}

impl StateSpace {
    /// Build and check dimensions, finiteness, the sample time and the names.
    ///
    /// # Errors
    /// Matrices of inconsistent sizes or with non-finite entries, names that do not fit them, a
    /// non-positive sample time.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
        domain: Domain,
        inputs: Vec<String>,
        outputs: Vec<String>,
    ) -> Result<Self> {
        let n = a.nrows();
        let (nu, ny) = (d.ncols(), d.nrows());
        if a.ncols() != n || b.nrows() != n || c.ncols() != n || b.ncols() != nu || c.nrows() != ny {
            return Err(Error::data(format!(
                "inconsistent state-space dimensions: A {}×{}, B {}×{}, C {}×{}, D {}×{}",
                a.nrows(),
                a.ncols(),
                b.nrows(),
                b.ncols(),
                c.nrows(),
                c.ncols(),
                d.nrows(),
                d.ncols()
            )));
        }
        for (name, m) in [("A", &a), ("B", &b), ("C", &c), ("D", &d)] {
            if m.iter().any(|v| !v.is_finite()) {
                return Err(Error::data(format!("matrix {name} has a non-finite entry")));
            }
        }
        if let Domain::Discrete { dt } = domain
            && !(dt.is_finite() && dt > 0.0)
        {
            return Err(Error::data(format!("sample time dt = {dt} must be positive")));
        }
        check_names("input", &inputs, nu)?;
        check_names("output", &outputs, ny)?;
        Ok(StateSpace { a, b, c, d, domain, inputs, outputs })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }
    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.d.ncols()
    }
    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.d.nrows()
    }
    /// `true` if `D ≠ 0` (direct feed-through).
    pub fn has_feedthrough(&self) -> bool {
        self.d.iter().any(|&v| v != 0.0)
    }

    /// `G(p) = C (pI − A)⁻¹ B + D` at the complex point `p` (`s` or `z`), by an LU solve.
    ///
    /// # Errors
    /// A pole at `p` (singular `pI − A`).
    pub fn eval_at(&self, p: C64) -> Result<DMatrix<C64>> {
        let n = self.n_states();
        let d = self.d.map(|v| C64::new(v, 0.0));
        if n == 0 {
            return Ok(d);
        }
        let m = DMatrix::<C64>::identity(n, n) * p - self.a.map(|v| C64::new(v, 0.0));
        let b = self.b.map(|v| C64::new(v, 0.0));
        let x = m
            .lu()
            .solve(&b)
            .ok_or_else(|| Error::numerical(format!("the model has a pole at the evaluation point {p}")))?;
        Ok(self.c.map(|v| C64::new(v, 0.0)) * x + d)
    }

    /// The finite zeros of element `(o, i)`, `g_oi(p) = c_o(pI − A)⁻¹b_i + d_oi`, by the SISO
    /// case of the reduction of Emami-Naeini & Van Dooren ("Computation of zeros of linear
    /// multivariable systems", Automatica 18(4), 1982, §3): in the scaled variable `p/σ`
    /// (`σ` a frequency scale — a continuous model's band edge in rad/s, 1 for a discrete
    /// model — that brings the poles near the unit circle), while the feed-through is zero (at
    /// most `1e-8` of `‖b‖‖c‖`), a Householder reflection `H` with `Hb = βe_n` turns the system
    /// pencil `[[A − λI, b], [c, d]]` into one whose determinant is `±β` times that of the
    /// order-`n − 1` system `(A₁₁, a₁₂, c₁, c₂)`; once the feed-through is not zero the zeros
    /// are the eigenvalues of `A − b·c/d`. This removes the infinite zeros exactly, where
    /// eigenvalues of the whole pencil would leave them perturbed to `ε^{-1/k}` (a chain of `k`
    /// infinite zeros). Zeros beyond `limit` (scaled units) are numerically at infinity and
    /// left out. A pole the element does not see (a zero residue) appears as a zero that
    /// cancels it, as in the numerator polynomial.
    ///
    /// # Errors
    /// An element out of range, or an eigenvalue iteration that does not converge.
    pub fn element_zeros(&self, o: usize, i: usize, sigma: f64, limit: f64) -> Result<Vec<C64>> {
        if o >= self.n_outputs() || i >= self.n_inputs() {
            return Err(Error::usage(format!(
                "element {o}, {i} of a {}×{} model",
                self.n_outputs(),
                self.n_inputs()
            )));
        }
        let mut a = &self.a / sigma;
        let mut b = self.b.column(i).into_owned();
        let mut c = self.c.row(o).transpose() / sigma;
        let mut d = self.d[(o, i)];
        loop {
            let n = a.nrows();
            let (nb, nc) = (b.norm(), c.norm());
            if n == 0 || nb == 0.0 || nc == 0.0 {
                // no state the element sees: no finite zero
                return Ok(Vec::new());
            }
            if d.abs() > 1e-8 * nb * nc * a.norm().max(1.0) {
                let m = &a - &b * c.transpose() / d;
                let mut zeros: Vec<C64> =
                    crate::numerics::linalg::eigenvalues(&m, "the zeros' reduced system")?
                        .into_iter()
                        .filter(|z| z.norm() <= limit)
                        .map(|z| z * sigma)
                        .collect();
                zeros.sort_by(|a, b| a.norm().total_cmp(&b.norm()).then(a.im.total_cmp(&b.im)));
                return Ok(zeros);
            }
            // Householder H = I − 2vvᵀ/vᵀv with Hb = βe_n
            let beta = -b[n - 1].signum() * nb;
            let mut v = b.clone();
            v[n - 1] -= beta;
            let vv = v.norm_squared();
            if vv > 0.0 {
                let w = &v * (2.0 / vv);
                // A ← H A H, c ← H c
                let av = &a * &v;
                a -= &av * w.transpose();
                let va = a.tr_mul(&v);
                a -= &w * va.transpose();
                let cv = c.dot(&v);
                c -= &w * cv;
            }
            let a11 = a.view((0, 0), (n - 1, n - 1)).into_owned();
            let a12 = a.view((0, n - 1), (n - 1, 1)).column(0).into_owned();
            let c1 = c.rows(0, n - 1).into_owned();
            d = c[n - 1];
            a = a11;
            b = a12;
            c = c1;
        }
    }

    /// Frequency response at each frequency (Hz): `s = j2πf` or `z = e^{j2πf·dt}`.
    ///
    /// # Errors
    /// A pole at one of the frequencies.
    ///
    /// Through the Hessenberg form, O(n³) once and O(n²) per point, points in parallel
    /// ([`super::freqresp::FrequencyEvaluator`], SLICOT TB05AD's approach); one point alone
    /// goes through [`StateSpace::eval_at`].
    pub fn frequency_response(&self, freq_hz: &[f64]) -> Result<Vec<DMatrix<C64>>> {
        if freq_hz.len() <= 1 || self.n_states() <= 2 {
            return freq_hz.iter().map(|&f| self.eval_at(self.domain.point(f))).collect();
        }
        let points: Vec<C64> = freq_hz.iter().map(|&f| self.domain.point(f)).collect();
        super::freqresp::FrequencyEvaluator::new(self).at_all(&points)
    }

    /// Eigenvalues of `A` (continuous: in the s-plane; discrete: in the z-plane); NaN where the
    /// eigenvalue iteration does not converge (see
    /// [`StateSpace::try_poles`] for the error).
    pub fn poles(&self) -> Vec<C64> {
        self.try_poles().unwrap_or_else(|_| vec![C64::new(f64::NAN, f64::NAN); self.n_states()])
    }

    /// Eigenvalues of `A`, or the error of an iteration that did not converge
    /// ([`crate::numerics::linalg::eigenvalues`]).
    ///
    /// # Errors
    /// A non-finite `A`, or no convergence.
    pub fn try_poles(&self) -> Result<Vec<C64>> {
        crate::numerics::linalg::eigenvalues(&self.a, "the state matrix A")
    }

    /// The headline numbers of a model file (docs/cli.md): `states`, `inputs`, `outputs`,
    /// `dt` (discrete), `stable` (when the poles converge) and the largest pole magnitude
    /// (discrete, `max_pole_abs`) or real part (continuous, `max_pole_re`).
    pub fn values(&self) -> crate::stage::Values {
        let mut v = crate::stage::Values::new();
        v.insert("states".into(), self.n_states().into());
        v.insert("inputs".into(), self.n_inputs().into());
        v.insert("outputs".into(), self.n_outputs().into());
        if let Domain::Discrete { dt } = self.domain {
            v.insert("dt".into(), dt.into());
        }
        if let Ok(poles) = self.try_poles() {
            let stable = match self.domain {
                Domain::Continuous => {
                    let m = poles.iter().map(|p| p.re).fold(f64::NEG_INFINITY, f64::max);
                    if m.is_finite() {
                        v.insert("max_pole_re".into(), m.into());
                    }
                    poles.iter().all(|p| p.re < 0.0)
                }
                Domain::Discrete { .. } => {
                    let m = poles.iter().map(|p| p.norm()).fold(f64::NEG_INFINITY, f64::max);
                    if m.is_finite() {
                        v.insert("max_pole_abs".into(), m.into());
                    }
                    poles.iter().all(|p| p.norm() < 1.0)
                }
            };
            v.insert("stable".into(), stable.into());
        }
        v
    }

    /// Asymptotically stable: all poles in the open left half-plane (continuous) or strictly
    /// inside the unit circle (discrete).
    pub fn is_stable(&self) -> bool {
        self.poles().iter().all(|p| match self.domain {
            Domain::Continuous => p.re < 0.0,
            Domain::Discrete { .. } => p.norm() < 1.0,
        })
    }

    /// Zero-order-hold discretisation with sample time `dt`: `Φ = e^{A·dt}`,
    /// `Γ = ∫₀^dt e^{Aτ}dτ·B`, taken together from the exponential of the augmented matrix
    /// `[[A, B], [0, 0]]·dt` (Van Loan 1978; Franklin, Powell & Workman, *Digital Control of
    /// Dynamic Systems*, §6.3). `C` and `D` are unchanged. A discrete model must already have
    /// sample time `dt` (within 1e-9 relative) and is returned as is.
    ///
    /// # Errors
    /// A non-positive sample time, or a discrete model.
    pub fn c2d_zoh(&self, dt: f64) -> Result<StateSpace> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::usage(format!("sample time {dt} must be positive")));
        }
        if let Domain::Discrete { dt: own } = self.domain {
            if ((own - dt) / dt).abs() > 1e-9 {
                return Err(Error::data(format!(
                    "discrete model has sample time {own} s but the data need {dt} s"
                )));
            }
            return Ok(self.clone());
        }
        let (n, m) = (self.n_states(), self.n_inputs());
        let mut aug = DMatrix::<f64>::zeros(n + m, n + m);
        aug.view_mut((0, 0), (n, n)).copy_from(&self.a);
        aug.view_mut((0, n), (n, m)).copy_from(&self.b);
        let e = (aug * dt).exp();
        let phi = e.view((0, 0), (n, n)).into_owned();
        let gamma = e.view((0, n), (n, m)).into_owned();
        StateSpace::new(
            phi,
            gamma,
            self.c.clone(),
            self.d.clone(),
            Domain::Discrete { dt },
            self.inputs.clone(),
            self.outputs.clone(),
        )
    }
}

fn check_names(what: &str, names: &[String], n: usize) -> Result<()> {
    if names.len() != n {
        return Err(Error::data(format!("{} {what} names for {n} {what}s", names.len())));
    }
    for (i, a) in names.iter().enumerate() {
        if a.is_empty() || a.contains(',') || a.contains('"') {
            return Err(Error::data(format!(
                "{what} name '{a}' must be non-empty and free of commas and quotes"
            )));
        }
        if names[..i].contains(a) {
            return Err(Error::data(format!("{what} name '{a}' appears twice")));
        }
    }
    Ok(())
}
