//! Model reduction by balanced truncation, square-root method (Moore 1981; Laub, Heath,
//! Paige & Ward 1987; Tombs & Postlethwaite, "Truncated balanced realization of a stable
//! non-minimal state-space system", Int. J. Control 46(4), 1987; Zhou, Doyle & Glover,
//! *Robust and Optimal Control*, §7.2): the Gramians `AP + PAᵀ + BBᵀ = 0`,
//! `AᵀQ + QA + CᵀC = 0` are never formed — their factors `P = L_c L_cᵀ`, `Q = L_o L_oᵀ` come
//! straight from Hammarling's method ([`crate::numerics::lyapunov::lyap_factor`]), so Hankel
//! values far below the largest keep their relative accuracy (an H∞ controller with a pole at
//! −6·10⁴ rad/s beside poles near −10 has Gramians spanning many decades). With the SVD
//! `L_oᵀ L_c = W Σ Vᵀ` the balancing projection of order r is `T = L_c V_r Σ_r^{−1/2}`,
//! `T⁻ = Σ_r^{−1/2} W_rᵀ L_oᵀ`, and `G_r = (T⁻AT, T⁻B, CT, D)`. The Hankel singular values are
//! `Σ`; the error obeys `σ_{r+1} ≤ ‖G − G_r‖∞ ≤ 2 Σ_{i>r} σᵢ` (Glover 1984; Enns 1984).
//! Discrete models: the Gramians of `(A, B, C)` are those of the continuous system
//! `A_c = (A + I)⁻¹(A − I)`, `B_c = √2(A + I)⁻¹B`, `C_c = √2·C(A + I)⁻¹` (the bilinear map
//! preserves them), so the same factors serve; the same bound holds.

use super::{Domain, StateSpace};
use crate::error::{Error, Result};
use crate::numerics::lyapunov::lyap_factor;
use nalgebra::DMatrix;

/// The `reduction` block of a reduced model's file (`frfkit/model@1`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReductionFile {
    /// `balanced-truncation` (square root, Hammarling factors of the Gramians).
    pub method: String,
    /// States before.
    pub states_before: usize,
    /// States kept.
    pub states: usize,
    /// All Hankel singular values of the model before, largest first.
    pub hankel_singular_values: Vec<f64>,
    /// `2 Σ_{i>r} σᵢ`: the bound on `‖G − G_r‖∞` (its lower bound is `σ_{r+1}`).
    pub bound: f64,
}

impl Reduction {
    /// The file block of this reduction.
    pub fn to_file(&self) -> ReductionFile {
        ReductionFile {
            method: "balanced-truncation".to_string(),
            states_before: self.hankel.len(),
            states: self.model.n_states(),
            hankel_singular_values: self.hankel.clone(),
            bound: self.bound,
        }
    }
}

/// A reduced model and what was dropped.
#[derive(Debug, Clone, PartialEq)]
pub struct Reduction {
    /// The balanced truncation of order r.
    pub model: StateSpace,
    /// All Hankel singular values of the original, largest first.
    pub hankel: Vec<f64>,
    /// The a-priori bound `2 Σ_{i>r} σᵢ` on `‖G − G_r‖∞`.
    pub bound: f64,
}

/// Factors `(L_c, L_o)` of the Gramians (module doc).
fn gramian_factors(sys: &StateSpace) -> Result<(DMatrix<f64>, DMatrix<f64>)> {
    let (a, b, c) = match sys.domain {
        Domain::Continuous => (sys.a.clone(), sys.b.clone(), sys.c.clone()),
        Domain::Discrete { .. } => {
            let n = sys.n_states();
            let eye = DMatrix::<f64>::identity(n, n);
            let inv = (&sys.a + &eye).try_inverse().ok_or_else(|| {
                Error::numerical("balanced truncation: the discrete model has a pole at z = −1")
            })?;
            let s2 = std::f64::consts::SQRT_2;
            (&inv * (&sys.a - &eye), &inv * &sys.b * s2, &sys.c * &inv * s2)
        }
    };
    Ok((lyap_factor(&a, &b)?, lyap_factor(&a.transpose(), &c.transpose())?))
}

/// Balanced truncation of a stable model to `order` states.
///
/// # Errors
/// An unstable model (reduce its stable part), an order above the model's, or an order that
/// keeps a state with a zero Hankel singular value (uncontrollable or unobservable).
pub fn balanced_truncation(sys: &StateSpace, order: usize) -> Result<Reduction> {
    let n = sys.n_states();
    if order > n {
        return Err(Error::usage(format!(
            "balanced truncation: order {order} exceeds the model's {n} states"
        )));
    }
    if n == 0 {
        return Ok(Reduction { model: sys.clone(), hankel: Vec::new(), bound: 0.0 });
    }
    if !sys.is_stable() {
        return Err(Error::data(
            "balanced truncation needs a stable model (an H∞ controller may be unstable: reduce its stable part, or keep its full order)",
        ));
    }
    let (lc, lo) = gramian_factors(sys)?;
    // L_oᵀL_c is 2n × 2n of rank ≤ n (the factors are [Re, Im] of complex n × n ones): its n
    // largest singular values are the Hankel values
    let svd = crate::numerics::linalg::svd_real(&(lo.transpose() * &lc))?;
    let (w, vt) = (svd.u, svd.vt);
    let hankel: Vec<f64> = svd.s[..n].to_vec();
    if order > 0 && hankel[order - 1] <= 1e-14 * hankel[0] {
        return Err(Error::data(format!(
            "balanced truncation: order {order} keeps a state with Hankel singular value {:e} (uncontrollable or unobservable): choose a lower order",
            hankel[order - 1]
        )));
    }
    let scale = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        order,
        hankel[..order].iter().map(|s| s.sqrt().recip()),
    ));
    let t = &lc * vt.rows(0, order).transpose() * &scale;
    let ti = &scale * w.columns(0, order).transpose() * lo.transpose();
    let model = StateSpace::new(
        &ti * &sys.a * &t,
        &ti * &sys.b,
        &sys.c * &t,
        sys.d.clone(),
        sys.domain,
        sys.inputs.clone(),
        sys.outputs.clone(),
    )?;
    let bound = 2.0 * hankel[order..].iter().sum::<f64>();
    Ok(Reduction { model, hankel, bound })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lti::default_names;
    use crate::lti::norms::hinf_norm;
    use crate::rng::{SeededRng, Stream};

    #[test]
    fn the_truncation_error_lies_between_the_next_hankel_value_and_twice_the_tail() {
        let mut rng = SeededRng::new(20, Stream::Study(33));
        for (trial, domain) in
            [Domain::Continuous, Domain::Continuous, Domain::Discrete { dt: 0.01 }].into_iter().enumerate()
        {
            let n = 10;
            let m = |r: usize, c: usize, rng: &mut SeededRng| DMatrix::from_fn(r, c, |_, _| rng.normal());
            let a = m(n, n, &mut rng);
            let ev = crate::numerics::linalg::eigenvalues(&a, "t").unwrap();
            let a = match domain {
                Domain::Continuous => {
                    let s = ev.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max);
                    a - DMatrix::identity(n, n) * (s + 0.2)
                }
                Domain::Discrete { .. } => a * (0.9 / ev.iter().map(|e| e.norm()).fold(0.0, f64::max)),
            };
            let sys = StateSpace::new(
                a,
                m(n, 2, &mut rng),
                m(2, n, &mut rng),
                m(2, 2, &mut rng),
                domain,
                default_names("u", 2),
                default_names("y", 2),
            )
            .unwrap();
            for r in [1, 2, 4, 6, 9] {
                let red = balanced_truncation(&sys, r).unwrap();
                assert!(red.model.is_stable(), "trial {trial}, r = {r}");
                let err = hinf_norm(&sys.minus(&red.model).unwrap()).unwrap().value;
                let lower = red.hankel[r];
                assert!(
                    err >= lower * (1.0 - 1e-8) && err <= red.bound * (1.0 + 1e-8),
                    "trial {trial}, r = {r}: {err} not in [{lower}, {}]",
                    red.bound
                );
            }
            // the full order reproduces the model
            let full = balanced_truncation(&sys, n).unwrap();
            assert!(
                hinf_norm(&sys.minus(&full.model).unwrap()).unwrap().value
                    <= 1e-9 * hinf_norm(&sys).unwrap().value
            );
        }
    }

    #[test]
    fn unstable_models_and_impossible_orders_are_refused() {
        let sys = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]),
            DMatrix::from_row_slice(2, 1, &[1.0, 1.0]),
            DMatrix::from_row_slice(1, 2, &[1.0, 1.0]),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
            default_names("u", 1),
            default_names("y", 1),
        )
        .unwrap();
        assert!(balanced_truncation(&sys, 1).unwrap_err().to_string().contains("stable"));
        assert!(balanced_truncation(&sys, 3).is_err());
        // an uncontrollable state: order 2 keeps a zero Hankel value
        let mut s2 = sys.clone();
        s2.a[(0, 0)] = -2.0;
        s2.b[(0, 0)] = 0.0;
        assert!(balanced_truncation(&s2, 2).unwrap_err().to_string().contains("Hankel"));
        assert!(balanced_truncation(&s2, 1).is_ok());
    }

    /// A diagonal system `Σ bᵢcᵢ/(s + aᵢ)` (continuous) or `/(z − aᵢ)` (discrete), one channel
    /// per state, in the coordinates of a random similarity transform of condition ~`cond`:
    /// its Hankel values are `|bᵢcᵢ|/(2aᵢ)` resp. `|bᵢcᵢ|/(1 − aᵢ²)` whatever the coordinates.
    fn diagonal_in_disguise(a: &[f64], hsv: &[f64], domain: Domain, cond: f64, seed: u64) -> StateSpace {
        let n = a.len();
        let mut rng = SeededRng::new(seed, Stream::Study(36));
        let gain = |i: usize| match domain {
            Domain::Continuous => (2.0 * a[i] * hsv[i]).sqrt(),
            Domain::Discrete { .. } => ((1.0 - a[i] * a[i]) * hsv[i]).sqrt(),
        };
        let pole = |i: usize| if matches!(domain, Domain::Continuous) { -a[i] } else { a[i] };
        let q = crate::numerics::linalg::svd_real(&DMatrix::from_fn(n, n, |_, _| rng.normal())).unwrap();
        let d = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
            n,
            (0..n).map(|i| cond.powf(i as f64 / (n - 1).max(1) as f64)),
        ));
        let t = &q.u * d * &q.vt;
        let ti = t.clone().try_inverse().unwrap();
        let a_d = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(n, (0..n).map(pole)));
        let b = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(n, (0..n).map(gain)));
        StateSpace::new(
            &t * a_d * &ti,
            &t * &b,
            &b * &ti,
            DMatrix::zeros(n, n),
            domain,
            default_names("u", n),
            default_names("y", n),
        )
        .unwrap()
    }

    #[test]
    fn hankel_values_of_ill_conditioned_models_are_exact_to_1e_8() {
        // issue 36: the Gramians' square roots from eigen-decompositions left the smallest
        // Hankel value 1 % off; time constants from 1 to 1/(6·10⁴) s (a fast H∞ pole), Hankel
        // values over six decades, coordinates of condition 10³
        let hsv = [1.0, 0.1, 1e-3, 1e-5, 1e-6];
        for (a, domain) in [
            (vec![1.0, 3.0, 10.0, 300.0, 6e4], Domain::Continuous),
            (vec![0.5, 0.9, 0.99, -0.7, 0.999], Domain::Discrete { dt: 1e-3 }),
        ] {
            let sys = diagonal_in_disguise(&a, &hsv, domain, 1e3, 5);
            let red = balanced_truncation(&sys, 3).unwrap();
            let mut want = hsv.to_vec();
            want.sort_by(|x, y| y.total_cmp(x));
            for (g, w) in red.hankel.iter().zip(&want) {
                assert!((g - w).abs() < 1e-8 * w, "{domain:?}: {g} vs {w} ({:?})", red.hankel);
            }
            let err = hinf_norm(&sys.minus(&red.model).unwrap()).unwrap().value;
            assert!(
                err >= want[3] * (1.0 - 1e-6) && err <= red.bound * (1.0 + 1e-6),
                "{err} vs [{}, {}]",
                want[3],
                red.bound
            );
        }
    }

    #[test]
    fn a_near_optimal_hinf_like_controller_keeps_its_bound() {
        // a controller with one fast pole at −6·10⁴ rad/s beside lightly damped slow ones, non-normal:
        // every truncation within [σ_{r+1}, 2Σσ]
        let mut rng = SeededRng::new(11, Stream::Study(37));
        let n = 8;
        let mut a = DMatrix::from_fn(n, n, |i, j| if j > i { rng.normal() * 5.0 } else { 0.0 });
        let diag = [-6e4, -12.0, -0.5, -3.0, -40.0, -1.0, -200.0, -8.0];
        for i in 0..n {
            a[(i, i)] = diag[i];
        }
        a[(2, 3)] = 30.0;
        a[(3, 2)] = -30.0;
        a[(3, 3)] = -0.5;
        let sys = StateSpace::new(
            a,
            DMatrix::from_fn(n, 2, |_, _| rng.normal()),
            DMatrix::from_fn(2, n, |_, _| rng.normal() * 100.0),
            DMatrix::zeros(2, 2),
            Domain::Continuous,
            default_names("e", 2),
            default_names("u", 2),
        )
        .unwrap();
        for r in 1..n {
            let red = balanced_truncation(&sys, r).unwrap();
            let err = hinf_norm(&sys.minus(&red.model).unwrap()).unwrap().value;
            assert!(
                err >= red.hankel[r] * (1.0 - 1e-6) && err <= red.bound * (1.0 + 1e-6),
                "r = {r}: {err} not in [{}, {}]",
                red.hankel[r],
                red.bound
            );
        }
    }
}
