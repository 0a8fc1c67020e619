//! Unit tests of [`frfkit::variator::equilibrium`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::variator::equilibrium::*;
pub(crate) use frfkit::variator::{Params, geometry};

mod tests {
    use super::*;
    use crate::variator::example;
    use crate::variator::kappa::KappaCurve;
    use crate::variator::simulate::{Cmm, SigmaCurve, stepped_primary_pressure};

    use crate::variator::test_curve::{self, dln_kappa, ln_kappa};

    #[test]
    fn stepped_primary_pressure_recovers_the_thrust_ratio_curve() {
        // the nonlinear CMM variator with a known κ(r_s), the primary pressure stepped through the
        // equilibria of 120 ratios at p_s = 20 bar; speeds logged with 0.02 % noise
        let p = example();
        let truth = test_curve::table();
        let sigma = SigmaCurve { rs: vec![0.5, 1.9], sigma: vec![0.003, 0.003] };
        let cmm = Cmm { params: &p, kappa: &truth, sigma: &sigma, np_rpm: 2000.0 };
        let ratios: Vec<f64> = (0..120).map(|k| 0.5 + 1.4 * k as f64 / 119.0).collect();
        let (dt, hold) = (0.01, 1500); // 15 s per step
        let ps0 = 20e5;
        let pp = stepped_primary_pressure(&cmm, &ratios, ps0, hold).unwrap();
        let ps = vec![ps0; pp.len()];
        let mut rec = cmm.record(ratios[0], &pp, &ps, dt, 2).unwrap();
        // the thrust-ratio points are exact on the noise-free record's settled samples
        let k = hold - 1;
        let (_, rsm) = geometry::radii(&p, rec.rs[k]).unwrap();
        assert!((rec.fs[k] - p.secondary_force(ps0, rec.ns[k], rsm)).abs() < 1e-9);
        assert!(((rec.fp[k] / rec.fs[k]).ln() - ln_kappa(rec.rs[k])).abs() < 1e-6);
        rec.add_noise(&[0.0, 0.0, 0.4, 0.3, 0.0, 0.0, 0.0, 0.0], 2);
        let (np, ns) = (rec.np.clone(), rec.ns.clone());
        let det = Detection { step_tol: 1e-4, settle: 1000, min_len: 300, drift_tol: 1e-3 };
        let seg = segments(&p, &pp, &ps, &np, &ns, &det).unwrap();
        assert!(seg.len() >= 110, "{} segments", seg.len());
        for s in &seg {
            assert!(
                (s.kappa.ln() - ln_kappa(s.rs)).abs() < 2e-3,
                "r_s = {}: ln κ {} vs {}",
                s.rs,
                s.kappa.ln(),
                ln_kappa(s.rs)
            );
        }
        let c = KappaCurve::fit(
            &seg.iter().map(|s| s.rs).collect::<Vec<_>>(),
            &seg.iter().map(|s| s.kappa).collect::<Vec<_>>(),
            0.2,
        )
        .unwrap();
        for (k, &x) in c.rs.iter().enumerate() {
            if (0.7..=1.7).contains(&x) {
                let want = dln_kappa(x);
                assert!(
                    (c.dln_kappa[k] - want).abs() < 0.05 * want,
                    "r_s = {x}: {} vs {want}",
                    c.dln_kappa[k]
                );
            }
        }
        // the rig's own step labels give the same steps; a measured R_s (here from the logged
        // x_s) replaces the geometry's
        let labels: Vec<f64> = (0..pp.len()).map(|k| (k / hold) as f64).collect();
        let bounds = labelled_steps(&labels);
        assert_eq!(bounds.len(), ratios.len() + 1);
        let rs_m: Vec<f64> = rec.xs.iter().map(|&x| geometry::radius_from_sheave(&p, x)).collect();
        let rec2 = Record { pp: &pp, ps: &ps, np: &np, ns: &ns, rs_m: Some(&rs_m) };
        let seg2 = averaged(&p, &rec2, Some(&bounds), &det).unwrap();
        assert_eq!(seg2.len(), seg.len());
        for (a, b) in seg.iter().zip(&seg2) {
            assert_eq!(a.range, b.range);
            assert!((a.fs - b.fs).abs() < 1e-6 * a.fs, "{} vs {}", a.fs, b.fs);
        }
        assert!(averaged(&p, &rec2, Some(&[0, 5]), &det).unwrap_err().to_string().contains("boundaries"));
        // bad input names the column and row
        let mut bad = np.clone();
        bad[7] = f64::NAN;
        assert!(
            segments(&p, &pp, &ps, &bad, &ns, &det).unwrap_err().to_string().contains("column 'Np', row 8")
        );
    }

    #[test]
    fn noisy_pressures_still_give_the_steps_and_a_slope_within_5_percent() {
        // 200 Pa on both pressures (10⁻⁴ of p_s: the old fixed tolerance split every step), the
        // κ of the reference curve (a tanh bend at r_s = 1: the slope goes 0.5 → 1.7 → 0.4),
        // 10 noise seeds, default settings: every step found, the adaptive curve's slope
        // within 5 % wherever its window is two-sided, and its own std covering the error
        let p = example();
        let truth = test_curve::table();
        let sigma = SigmaCurve { rs: vec![0.5, 1.9], sigma: vec![0.003, 0.003] };
        let cmm = Cmm { params: &p, kappa: &truth, sigma: &sigma, np_rpm: 2000.0 };
        let ratios: Vec<f64> = (0..120).map(|k| 0.5 + 1.4 * k as f64 / 119.0).collect();
        let (dt, hold) = (0.01, 1500);
        let ps0 = 20e5;
        let pp = stepped_primary_pressure(&cmm, &ratios, ps0, hold).unwrap();
        let ps = vec![ps0; pp.len()];
        let clean = cmm.record(ratios[0], &pp, &ps, dt, 2).unwrap();
        let det = Detection { step_tol: 1e-4, settle: 1000, min_len: 300, drift_tol: 1e-3 };
        let (mut worst, mut covered, mut checked) = (0.0f64, 0usize, 0usize);
        for seed in 0..10u64 {
            let mut rec = clean.clone();
            rec.add_noise(&[200.0, 200.0, 0.4, 0.3, 0.0, 0.0, 0.0, 0.0], 10 + seed);
            let r = Record { pp: &rec.pp, ps: &rec.ps, np: &rec.np, ns: &rec.ns, rs_m: None };
            let (seg, rej) = averaged_with_rejections(&p, &r, None, &det).unwrap();
            assert!(seg.len() >= 118, "seed {seed}: {} steps ({rej:?})", seg.len());
            assert!((rej.pressure_noise / 200.0 - 1.0).abs() < 0.05, "noise {}", rej.pressure_noise);
            let rs: Vec<f64> = seg.iter().map(|s| s.rs).collect();
            let kappa: Vec<f64> = seg.iter().map(|s| s.kappa).collect();
            let (c, info) = KappaCurve::fit_adaptive(&rs, &kappa).unwrap();
            let std = c.dln_kappa_std.as_ref().unwrap();
            for (k, &x) in c.rs.iter().enumerate() {
                if info.one_sided[k] {
                    continue;
                }
                let want = dln_kappa(x);
                let err = (c.dln_kappa[k] - want).abs();
                worst = worst.max(err / want);
                assert!(err < 0.05 * want, "seed {seed}, r_s = {x}: {} vs {want}", c.dln_kappa[k]);
                covered += usize::from(err <= 3.0 * std[k]);
                checked += 1;
            }
            let ends = info.one_sided.iter().filter(|o| **o).count();
            assert!(ends <= 12, "seed {seed}: {ends} one-sided points");
        }
        eprintln!(
            "adaptive κ: worst slope error {:.2} %, |error| ≤ 3 std at {covered} of {checked}",
            100.0 * worst
        );
        // the reported std is a noise std (the bias of a local cubic is not in it): it still
        // covers nearly every error at 3 σ
        assert!(covered as f64 >= 0.9 * checked as f64, "{covered} of {checked}");
    }
}
