//! Unit tests of [`frfkit::uncertainty`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::control::closed_loop;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::frf::Frf;
pub(crate) use frfkit::numerics::linalg::sigma_max;
pub use frfkit::uncertainty::*;
pub(crate) use nalgebra::DMatrix;
pub(crate) use serde::{Deserialize, Serialize};
pub(crate) mod circle;
pub(crate) mod weight;

mod tests {
    use super::*;
    use crate::frf::log_grid;
    use crate::rng::{SeededRng, Stream};
    use std::f64::consts::TAU;

    fn siso(freq: &[f64], g: impl Fn(C64) -> C64) -> Frf {
        Frf::new(
            vec!["u".into()],
            vec!["y".into()],
            freq.to_vec(),
            freq.iter().map(|&f| g(C64::new(0.0, TAU * f))).collect(),
        )
        .unwrap()
    }

    #[test]
    fn synthetic_additive_sets_recover_their_weight() {
        // G_i = G_n + w·Δ_i, |Δ_i| ≤ 1, Δ_0 on the boundary at every line: radius ≤ |w| and
        // ≥ 0.99|w| (here exactly |w|, up to rounding)
        let freq = log_grid(0.05, 50.0, 80).unwrap();
        let gn = |s: C64| 10.0 / ((s + 1.0) * (s + 5.0));
        let w = |s: C64| 0.2 * (s + 2.0) / (s + 20.0);
        let mut r = SeededRng::new(2, Stream::Study(71));
        let mut set = Vec::new();
        for p in 0..8 {
            let d: Vec<C64> = freq
                .iter()
                .map(|_| {
                    let a = r.uniform() * TAU;
                    let m = if p == 0 { 1.0 } else { r.uniform() };
                    C64::from_polar(m, a)
                })
                .collect();
            let resp = freq.iter().zip(&d).map(|(&f, dd)| {
                let s = C64::new(0.0, TAU * f);
                gn(s) + w(s) * dd
            });
            set.push(Frf::new(vec!["u".into()], vec!["y".into()], freq.clone(), resp.collect()).unwrap());
        }
        let nominal: Vec<DMatrix<C64>> =
            siso(&freq, gn).response.iter().map(|v| DMatrix::from_element(1, 1, *v)).collect();
        let rad = radii(Structure::Additive, &nominal, &set, None).unwrap();
        for (k, &f) in freq.iter().enumerate() {
            let wm = w(C64::new(0.0, TAU * f)).norm();
            assert!(rad.radius[k] <= wm * (1.0 + 1e-12) && rad.radius[k] >= 0.99 * wm, "{f} Hz");
            assert_eq!(rad.worst[k], 0);
        }
        // the centre nominal never needs a larger radius than the true nominal
        let c = center_nominal(&set);
        let rc = radii(Structure::Additive, &c, &set, None).unwrap();
        assert!(rc.radius.iter().zip(&rad.radius).all(|(a, b)| *a <= b * (1.0 + 1e-12)));
        // multiplicative radii of the same set: |E|/|G_n|
        let rm = radii(Structure::OutputMultiplicative, &nominal, &set, None).unwrap();
        for ((m, a), n) in rm.radius.iter().zip(&rad.radius).zip(&nominal) {
            assert!((m - a / n[(0, 0)].norm()).abs() < 1e-12 * m);
        }
    }

    #[test]
    fn noise_correction_removes_what_noise_explains() {
        // two plants that differ only by noise of known std: the corrected radius is (nearly)
        // zero, the raw one is not
        let freq = log_grid(0.1, 10.0, 30).unwrap();
        let g = |s: C64| 1.0 / (s + 1.0);
        let nominal: Vec<DMatrix<C64>> =
            siso(&freq, g).response.iter().map(|v| DMatrix::from_element(1, 1, *v)).collect();
        let mut r = SeededRng::new(4, Stream::Study(71));
        let set: Vec<Frf> = (0..5)
            .map(|_| {
                let mut f = siso(&freq, g);
                let std: Vec<f64> = f.response.iter().map(|v| 0.01 * v.norm()).collect();
                for (v, s) in f.response.iter_mut().zip(&std) {
                    *v += C64::new(r.normal(), r.normal()) * (s * std::f64::consts::FRAC_1_SQRT_2);
                }
                f.std = Some(std);
                f
            })
            .collect();
        let rad = radii(Structure::Additive, &nominal, &set, Some(0.999)).unwrap();
        let (c, _) = rad.corrected.unwrap();
        assert!(rad.radius.iter().all(|v| *v > 0.0));
        assert!(c.iter().filter(|v| **v > 0.0).count() <= 2, "{c:?}");
        assert!(radii(Structure::Additive, &nominal, &set, Some(1.5)).is_err());
    }

    #[test]
    fn robust_margins_of_a_first_order_loop_are_analytic() {
        // G = 1/(s + 1), K = k: T = k/(s + 1 + k) peaks at ω → 0: ‖w T‖∞ = a k/(1 + k) for a
        // constant weight a; additive with w_A = a/(s + 1): w K S = a k/(s + 1 + k), the same peak
        let (a, k) = (0.3, 4.0);
        let freq = log_grid(1e-5, 100.0, 500).unwrap();
        let nominal: Vec<DMatrix<C64>> =
            freq.iter().map(|&f| DMatrix::from_element(1, 1, 1.0 / C64::new(1.0, TAU * f))).collect();
        let kk: Vec<DMatrix<C64>> =
            freq.iter().map(|_| DMatrix::from_element(1, 1, C64::new(k, 0.0))).collect();
        let want = a * k / (1.0 + k);
        let m =
            robust_peak(Structure::OutputMultiplicative, &freq, &nominal, &kk, &vec![a; freq.len()]).unwrap();
        assert!((m.peak - want).abs() < 1e-6 * want && m.robustly_stable, "{m:?}");
        assert!((m.margin.unwrap() - 1.0 / want).abs() < 1e-6 / want);
        let wa: Vec<f64> = freq.iter().map(|&f| a / C64::new(1.0, TAU * f).norm()).collect();
        let m = robust_peak(Structure::Additive, &freq, &nominal, &kk, &wa).unwrap();
        assert!((m.peak - want).abs() < 1e-6 * want, "{m:?}");
        // inverse multiplicative: ‖a S‖∞ = a (at ω → ∞: S → 1), analytic sup a·|(jω+1)/(jω+1+k)| at the top line
        let m =
            robust_peak(Structure::InverseOutputMultiplicative, &freq, &nominal, &kk, &vec![a; freq.len()])
                .unwrap();
        let w_top = TAU * 100.0;
        let want_s = a * (C64::new(1.0, w_top) / C64::new(1.0 + k, w_top)).norm();
        assert!((m.peak - want_s).abs() < 1e-9 * want_s);
    }

    #[test]
    fn a_zero_weight_has_no_margin_to_report() {
        let g = vec![DMatrix::from_element(1, 1, C64::new(0.5, -0.2))];
        let k = vec![DMatrix::from_element(1, 1, C64::new(2.0, 0.0))];
        let p = robust_peak(Structure::OutputMultiplicative, &[1.0], &g, &k, &[0.0]).unwrap();
        assert_eq!(p.peak, 0.0);
        assert!(p.margin.is_none() && p.robustly_stable);
        assert!(!serde_json::to_string(&p).unwrap().contains("margin"));
    }
}
