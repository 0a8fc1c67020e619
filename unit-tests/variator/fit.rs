//! Unit tests of [`frfkit::variator::fit`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::frf::Frf;
pub(crate) use frfkit::lti::StateSpace;
pub(crate) use frfkit::variator::Params;
pub use frfkit::variator::fit::*;
pub(crate) use frfkit::variator::kappa::KappaCurve;
pub(crate) use frfkit::variator::transient::{self, OperatingPoint};

mod tests {
    use super::*;
    use crate::variator::{example, geometry, test_curve};
    use frfkit::variator::simulate::{Cmm, SigmaCurve};

    /// σ_CMM(r_s) of the demo: flat at low ratios, rising to 0.013 at r_s = 1.9.
    pub(crate) fn sigma_truth() -> SigmaCurve {
        SigmaCurve {
            rs: vec![0.5, 0.9, 1.0, 1.1, 1.5, 1.9],
            sigma: vec![0.004, 0.0036, 0.004, 0.0047, 0.009, 0.013],
        }
    }

    /// The exact linearised-model FRF (inputs Fp, Fs; outputs xs, rs) at the demo's operating
    /// points: p_p = 20 bar, N_p = 2000 rpm up to r_s = 1 and lower above.
    fn frfs(kind: Kind, value: &dyn Fn(f64) -> f64) -> Vec<Frf> {
        let p = example();
        let kappa = test_curve::table();
        let freq: Vec<f64> = (1..=40).map(|k| 0.05 * k as f64).collect();
        [(0.5, 2000.0), (0.9, 2000.0), (1.0, 2000.0), (1.1, 1800.0), (1.5, 1350.0), (1.9, 1050.0)]
            .iter()
            .map(|&(rs, np)| {
                let sigma = sigma_truth();
                let cmm = Cmm { params: &p, kappa: &kappa, sigma: &sigma, np_rpm: np };
                let ps = cmm.equilibrium_ps(rs, 20e5).unwrap();
                let fs = p.secondary_force(ps, rs * np, geometry::radii(&p, rs).unwrap().1);
                let (lk, dlk) = kappa.at(rs).unwrap();
                let op = OperatingPoint {
                    rs,
                    fs_n: fs,
                    omega_p: np / 60.0 * std::f64::consts::TAU,
                    ln_kappa: lk,
                    dln_kappa: dlk,
                };
                let mut m = model(&p, &op, kind, value(rs)).unwrap();
                m.inputs = vec!["Fp".into(), "Fs".into()];
                m.outputs = vec!["xs".into(), "rs".into()];
                let mut f = Frf::from_model(&m, &freq).unwrap();
                f.operating_point =
                    [("rs", rs), ("Fs", fs), ("Np", np)].map(|(k, v)| (k.to_string(), v)).into();
                f
            })
            .collect()
    }

    fn points(frfs: &[Frf]) -> Vec<PointData> {
        let kappa = test_curve::table();
        frfs.iter().map(|f| point_data(f, &Naming::default(), &kappa, &example()).unwrap()).collect()
    }

    #[test]
    fn sigma_per_point_is_exact_on_the_model_and_shafai_needs_one_cr() {
        let p = example();
        let truth = sigma_truth();
        let pts = points(&frfs(Kind::Cmm, &|rs| truth.at(rs)));
        let fs_xs = (0, 1);
        let cmm = fit_points(&p, &pts, Kind::Cmm, fs_xs, (1e-4, 1e-1)).unwrap();
        for (f, d) in cmm.iter().zip(&pts) {
            assert!((f.value / truth.at(d.op.rs) - 1.0).abs() < 1e-7, "{f:?}");
            for e in f.errors.iter().flatten() {
                assert!(e.unwrap().rms_log_error < 1e-7, "{e:?}");
            }
        }
        // an FRF of the fitted element alone (F_s → x_s) gives the same σ; the other elements
        // are then simply not validated
        let alone: Vec<Frf> = frfs(Kind::Cmm, &|rs| truth.at(rs))
            .into_iter()
            .map(|f| {
                let mut g = Frf::new(
                    vec!["Fs".into()],
                    vec!["xs".into()],
                    f.freq_hz.clone(),
                    f.element(0, 1).to_vec(),
                )
                .unwrap();
                g.operating_point = f.operating_point.clone();
                g
            })
            .collect();
        let single = fit_points(&p, &points(&alone), Kind::Cmm, fs_xs, (1e-4, 1e-1)).unwrap();
        for (a, b) in single.iter().zip(&cmm) {
            assert!((a.value / b.value - 1.0).abs() < 1e-12, "{} vs {}", a.value, b.value);
            assert!(a.errors[0][1].is_some() && a.errors[1][0].is_none() && a.errors[0][0].is_none());
        }
        let wrong = fit_points(&p, &points(&alone), Kind::Cmm, (1, 0), (1e-4, 1e-1)).unwrap_err().to_string();
        assert!(wrong.contains("no element Fp → rs"), "{wrong}");
        // the pole moves up near r_s = 1 (Figures 6.4, 6.6)
        let pole: Vec<f64> = cmm.iter().map(|f| f.pole_hz).collect();
        assert!(pole[2] > 3.0 * pole[0] && pole[2] > 3.0 * pole[5], "{pole:?}");
        // the linearised Shafai model is CMM with σ = F_p/(c_r ω_p ∂x_p/∂r_s): per point it
        // fits exactly...
        let sh = fit_points(&p, &pts, Kind::Shafai { mass_kg: 0.0 }, fs_xs, (1e4, 1e9)).unwrap();
        for f in &sh {
            assert!(f.errors[0][1].unwrap().rms_log_error < 1e-6, "{f:?}");
        }
        // ...but one c_r for all points cannot: here worst at the lowest ratio, where σ_CMM
        // stays flat while the Shafai-equivalent σ keeps falling
        let (cr, joint) = fit_joint(&p, &pts, Kind::Shafai { mass_kg: 0.0 }, fs_xs, (1e4, 1e9)).unwrap();
        let lo = sh.iter().map(|f| f.value).fold(f64::INFINITY, f64::min);
        let hi = sh.iter().map(|f| f.value).fold(0.0, f64::max);
        assert!(cr > lo && cr < hi, "{cr} in [{lo}, {hi}]");
        let err: Vec<f64> = joint.iter().map(|f| f.errors[0][1].unwrap().rms_log_error).collect();
        assert!(err.iter().all(|e| *e > 1e-3), "{err:?}");
        assert!(err[0] == err.iter().copied().fold(0.0, f64::max), "{err:?}");
        assert!(err[0] > 2.0 * err[2], "{err:?}");
    }

    #[test]
    fn bad_operating_points_are_refused() {
        let kappa = test_curve::table();
        let base = frfs(Kind::Cmm, &|_| 0.004).remove(2);
        let names = Naming::default();
        let with = |k: &str, v: Option<f64>| {
            let mut f = base.clone();
            match v {
                Some(v) => f.operating_point.insert(k.into(), v),
                None => f.operating_point.remove(k),
            };
            point_data(&f, &names, &kappa, &example()).unwrap_err().to_string()
        };
        assert!(with("rs", None).contains("no 'rs'"));
        assert!(with("Np", None).contains("primary speed"));
        assert!(with("rs", Some(2.5)).contains("outside the κ curve"));
        assert!(with("Fs", Some(-3.0)).contains("must be positive"));
        assert!(with("Fp", Some(0.0)).contains("must be positive"));
        // a missing input leaves its elements out; the fitted one must be there
        let other = Naming { fs: "F_sec".into(), ..Naming::default() };
        let d = point_data(&base, &other, &kappa, &example()).unwrap();
        assert!(d.h[0][1].is_none() && d.h[0][0].is_some());
        let e = d.element((0, 1), &other).unwrap_err().to_string();
        assert!(e.contains("no element F_sec → xs"), "{e}");
        let none = Naming { fp: "a".into(), fs: "b".into(), ..Naming::default() };
        let e = point_data(&base, &none, &kappa, &example()).unwrap_err().to_string();
        assert!(e.contains("none of the inputs 'a', 'b'") && e.contains("inputs Fp, Fs"), "{e}");
    }
}
