//! Unit tests of [`frfkit::lti::norms`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::lti::freqresp::FrequencyEvaluator;
pub use frfkit::lti::norms::*;
pub(crate) use frfkit::lti::{Domain, StateSpace};
pub(crate) use frfkit::numerics::linalg::sigma_max;
pub(crate) use nalgebra::DMatrix;
pub(crate) use serde::{Deserialize, Serialize};
pub(crate) use std::f64::consts::{PI, TAU};

mod tests {
    use super::*;
    use crate::lti::default_names;
    use crate::rng::{SeededRng, Stream};

    fn random_stable(rng: &mut SeededRng, n: usize, nu: usize, ny: usize, domain: Domain) -> StateSpace {
        let m = |r: usize, c: usize, rng: &mut SeededRng| DMatrix::from_fn(r, c, |_, _| rng.normal());
        let a = m(n, n, rng);
        let ev = crate::numerics::linalg::eigenvalues(&a, "t").unwrap();
        let a = match domain {
            Domain::Continuous => {
                let s = ev.iter().map(|e| e.re).fold(f64::NEG_INFINITY, f64::max);
                a - DMatrix::identity(n, n) * (s + 0.05 + 0.5 * rng.uniform())
            }
            Domain::Discrete { .. } => {
                let r = ev.iter().map(|e| e.norm()).fold(0.0, f64::max);
                a * ((0.6 + 0.39 * rng.uniform()) / r)
            }
        };
        StateSpace::new(
            a,
            m(n, nu, rng),
            m(ny, n, rng),
            m(ny, nu, rng) * 0.2,
            domain,
            default_names("u", nu),
            default_names("y", ny),
        )
        .unwrap()
    }

    /// Dense logarithmic grid, then golden-section refinement of its five best local maxima.
    fn grid_max(sys: &StateSpace) -> f64 {
        let (lo, hi, count) = match sys.domain {
            Domain::Continuous => (-4.0f64, 4.0f64, 40_000),
            Domain::Discrete { dt } => ((1e-4 / dt).log10(), (0.5 / dt).log10(), 40_000),
        };
        let at = |lf: f64| {
            let f = 10f64.powf(lf);
            sigma_max(&sys.eval_at(sys.domain.point(f)).unwrap())
        };
        let xs: Vec<f64> = (0..count).map(|i| lo + (hi - lo) * i as f64 / (count - 1) as f64).collect();
        let ys: Vec<f64> = xs.iter().map(|&x| at(x)).collect();
        let mut peaks: Vec<usize> =
            (1..count - 1).filter(|&i| ys[i] >= ys[i - 1] && ys[i] >= ys[i + 1]).collect();
        peaks.sort_by(|&i, &j| ys[j].total_cmp(&ys[i]));
        let mut best = ys.iter().copied().fold(0.0, f64::max);
        best = best.max(sigma_max(&sys.d.map(|v| C64::new(v, 0.0))));
        best = best.max(sigma_max(&sys.eval_at(sys.domain.point(0.0)).unwrap()));
        if let Domain::Discrete { dt } = sys.domain {
            best = best.max(at((0.5 / dt).log10()));
        }
        for &i in peaks.iter().take(5) {
            let (mut a, mut b) = (xs[i - 1], xs[i + 1]);
            let r = (5f64.sqrt() - 1.0) / 2.0;
            for _ in 0..100 {
                let (x1, x2) = (b - r * (b - a), a + r * (b - a));
                if at(x1) > at(x2) { b = x2 } else { a = x1 }
            }
            best = best.max(at(0.5 * (a + b)));
        }
        best
    }

    #[test]
    fn hinf_norm_equals_the_refined_grid_maximum_on_random_stable_systems() {
        let mut rng = SeededRng::new(20, Stream::Study(26));
        for trial in 0..24 {
            let domain = if trial % 3 == 2 { Domain::Discrete { dt: 0.01 } } else { Domain::Continuous };
            let n = 1 + trial % 9;
            let sys = random_stable(&mut rng, n, 1 + trial % 3, 1 + trial % 2, domain);
            let peak = hinf_norm(&sys).unwrap();
            let want = grid_max(&sys);
            let rel = (peak.value - want) / want;
            assert!(
                rel.abs() <= 1e-8,
                "trial {trial} (n = {n}, {domain:?}): {} vs grid {want}: {rel:e}",
                peak.value
            );
            // the reported frequency attains the value
            let at = if peak.f_hz.is_finite() {
                sigma_max(&sys.eval_at(sys.domain.point(peak.f_hz)).unwrap())
            } else {
                sigma_max(&sys.d.map(|v| C64::new(v, 0.0)))
            };
            assert!((at - peak.value).abs() <= 1e-12 * peak.value, "trial {trial}");
        }
    }

    #[test]
    fn hinf_norm_of_a_lightly_damped_resonance_is_analytic() {
        // ω²/(s² + 2ζωs + ω²): peak 1/(2ζ√(1 − ζ²)) at ω√(1 − 2ζ²)
        for zeta in [0.3, 0.05, 0.001] {
            let w: f64 = 2.0 * PI * 7.0;
            let sys = StateSpace::new(
                DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * zeta * w]),
                DMatrix::from_row_slice(2, 1, &[0.0, w * w]),
                DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
                DMatrix::zeros(1, 1),
                Domain::Continuous,
                default_names("u", 1),
                default_names("y", 1),
            )
            .unwrap();
            let p = hinf_norm(&sys).unwrap();
            let want = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
            assert!(((p.value - want) / want).abs() <= 1e-9, "ζ = {zeta}: {} vs {want}", p.value);
            let fw = 7.0 * (1.0 - 2.0 * zeta * zeta).sqrt();
            assert!(((p.f_hz - fw) / fw).abs() <= 1e-4, "ζ = {zeta}: {} Hz vs {fw}", p.f_hz);
        }
    }

    #[test]
    fn h2_norm_matches_closed_forms_and_the_impulse_response() {
        // 1/(s + a): ‖·‖₂² = 1/(2a)
        let sys = StateSpace::new(
            DMatrix::from_element(1, 1, -3.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::from_element(1, 1, 1.0),
            DMatrix::zeros(1, 1),
            Domain::Continuous,
            default_names("u", 1),
            default_names("y", 1),
        )
        .unwrap();
        assert!((h2_norm(&sys).unwrap() - (1.0f64 / 6.0).sqrt()).abs() <= 1e-15);
        let mut with_d = sys.clone();
        with_d.d[(0, 0)] = 1.0;
        assert!(h2_norm(&with_d).is_err());
        // discrete: Σ_k ‖h_k‖²_F of the impulse response
        let mut rng = SeededRng::new(20, Stream::Study(27));
        let sys = random_stable(&mut rng, 5, 2, 3, Domain::Discrete { dt: 0.001 });
        let h = sys.impulse_response(4000);
        let want: f64 = h.iter().map(|m| m.norm_squared()).sum::<f64>().sqrt();
        let got = h2_norm(&sys).unwrap();
        assert!(((got - want) / want).abs() <= 1e-10, "{got} vs {want}");
        // unstable
        let mut bad = sys.clone();
        bad.a *= 3.0;
        assert!(h2_norm(&bad).is_err() || !bad.is_stable());
        assert!(hinf_norm(&bad).is_err() || bad.is_stable());
    }
}
