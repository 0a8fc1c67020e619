//! Unit tests of [`frfkit::variator::transient`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::lti::{Domain, StateSpace};
pub use frfkit::variator::transient::*;
pub(crate) use frfkit::variator::{Params, geometry};
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::variator::example;

    /// ln κ(r_s) = 0.3 tanh(25 ln r_s) + 0.3 ln r_s: nearly symmetric about r_s = 1 and about
    /// eight times steeper there than away from it (Figure 6.3).
    fn ln_kappa(rs: f64) -> f64 {
        0.3 * (25.0 * rs.ln()).tanh() + 0.3 * rs.ln()
    }
    fn dln_kappa(rs: f64) -> f64 {
        let t = (25.0 * rs.ln()).tanh();
        (0.3 * 25.0 * (1.0 - t * t) + 0.3) / rs
    }

    fn op(rs: f64) -> OperatingPoint {
        OperatingPoint {
            rs,
            fs_n: 12_000.0,
            omega_p: 2000.0 / 60.0 * std::f64::consts::TAU,
            ln_kappa: ln_kappa(rs),
            dln_kappa: dln_kappa(rs),
        }
    }

    #[test]
    fn cmm_linearisation_is_the_jacobian_of_eq_6_1() {
        let p = example();
        let sigma = 0.002;
        for rs in [0.5, 0.9, 1.0, 1.1, 1.5, 1.9] {
            let o = op(rs);
            let m = cmm(&p, &o, sigma).unwrap();
            let f = |r: f64, fp: f64, fs: f64| sigma * o.omega_p * ((fp / fs).ln() - ln_kappa(r));
            let (fp, fs) = (o.fp_n(), o.fs_n);
            assert!(f(rs, fp, fs).abs() < 1e-12, "an equilibrium");
            let h = 1e-6;
            let da = (f(rs + h, fp, fs) - f(rs - h, fp, fs)) / (2.0 * h);
            let dbp = (f(rs, fp * (1.0 + h), fs) - f(rs, fp * (1.0 - h), fs)) / (2.0 * h * fp);
            let dbs = (f(rs, fp, fs * (1.0 + h)) - f(rs, fp, fs * (1.0 - h))) / (2.0 * h * fs);
            assert!((m.a[(0, 0)] - da).abs() < 1e-6 * da.abs(), "A at {rs}");
            assert!((m.b[(0, 0)] - dbp).abs() < 1e-6 * dbp.abs(), "B_p at {rs}");
            assert!((m.b[(0, 1)] - dbs).abs() < 1e-6 * dbs.abs(), "B_s at {rs}");
            // δx_s = 2 tan β ∂R_s/∂r_s δr_s
            let hh = 1e-6;
            let xs = |r: f64| geometry::sheave_position(&p, geometry::radii(&p, r).unwrap().1);
            let dxs = (xs(rs + hh) - xs(rs - hh)) / (2.0 * hh);
            assert!((m.c[(0, 0)] - dxs).abs() < 1e-6 * dxs.abs());
        }
        // Figure 6.4: with σ = 0.002 the pole is near 0.5 Hz at r_s = 1 and a decade lower away
        let pole = |rs: f64| -cmm(&p, &op(rs), sigma).unwrap().a[(0, 0)] / std::f64::consts::TAU;
        assert!((0.3..0.8).contains(&pole(1.0)), "{}", pole(1.0));
        assert!(pole(1.0) > 5.0 * pole(0.5) && pole(1.0) > 5.0 * pole(1.9));
        assert!(cmm(&p, &op(1.0), -1.0).is_err());
    }

    #[test]
    fn shafai_linearisation_is_the_jacobian_of_eq_e_1() {
        let p = example();
        let cr = 1.85e6;
        for rs in [0.5, 1.0, 1.5] {
            let o = op(rs);
            let m = shafai(&p, &o, cr).unwrap();
            // ṙ_s = (F_p − κ F_s)/(c_r ∂x_p/∂r_s), ∂x_p/∂r_s by differences of the geometry
            let xp = |r: f64| 2.0 * p.wedge_half_angle_rad.tan() * geometry::radii(&p, r).unwrap().0;
            let h = 1e-6;
            let dxp = (xp(rs + h) - xp(rs - h)) / (2.0 * h);
            let f = |r: f64, fp: f64, fs: f64| (fp - ln_kappa(r).exp() * fs) / (cr * dxp);
            let (fp, fs) = (o.fp_n(), o.fs_n);
            let da = (f(rs + h, fp, fs) - f(rs - h, fp, fs)) / (2.0 * h);
            assert!((m.a[(0, 0)] - da).abs() < 1e-5 * da.abs(), "A at {rs}: {} vs {da}", m.a[(0, 0)]);
            assert!((m.b[(0, 0)] - 1.0 / (cr * dxp)).abs() < 1e-5 * m.b[(0, 0)].abs());
        }
    }

    #[test]
    fn shafai_mass_term_solves_the_second_order_equation_and_vanishes_with_the_mass() {
        let p = example();
        let (cr, mr) = (1.85e6, 8.0);
        for rs in [0.6, 1.0, 1.6] {
            let o = op(rs);
            let m = shafai_with_mass(&p, &o, cr, mr).unwrap();
            let xp = |r: f64| 2.0 * p.wedge_half_angle_rad.tan() * geometry::radii(&p, r).unwrap().0;
            let h = 1e-6;
            let dxp = (xp(rs + h) - xp(rs - h)) / (2.0 * h);
            let kappa = ln_kappa(rs).exp();
            for f in [0.01, 0.3, 5.0, 80.0] {
                let s = crate::C64::new(0.0, std::f64::consts::TAU * f);
                let g = m.eval_at(s).unwrap();
                // (m x_p' s² + c x_p' s + F_s κ ∂lnκ) δr_s = δF_p − κ δF_s
                let char = s * s * mr * dxp + s * cr * dxp + o.fs_n * kappa * dln_kappa(rs);
                assert!((g[(1, 0)] * char - 1.0).norm() < 1e-5, "r_s = {rs}, {f} Hz");
                assert!((g[(1, 1)] * char + kappa).norm() < 1e-5 * kappa);
            }
            // a vanishing mass gives the first-order model
            let light = shafai_with_mass(&p, &o, cr, 1e-6).unwrap();
            let first = shafai(&p, &o, cr).unwrap();
            let s = crate::C64::new(0.0, std::f64::consts::TAU * 0.5);
            let (a, b) = (light.eval_at(s).unwrap(), first.eval_at(s).unwrap());
            assert!(((a[(0, 1)] - b[(0, 1)]) / b[(0, 1)]).norm() < 1e-6);
        }
        assert!(shafai_with_mass(&p, &op(1.0), cr, -1.0).is_err());
    }

    #[test]
    fn pressure_inputs_add_the_spring_and_centrifugal_feedback() {
        let p = example();
        let o = op(1.2);
        let m = cmm(&p, &o, 0.002).unwrap();
        let np = 2000.0;
        let mp = pressure_inputs(&p, &m, o.rs, np).unwrap();
        assert_eq!(mp.inputs, vec!["dpp", "dps"]);
        assert!((mp.b[(0, 0)] - m.b[(0, 0)] * p.area_primary_m2).abs() < 1e-18);
        // the feedback through F_s(δr_s): d/dr_s of F_s(p_s, r_s·N_p, R_s(r_s)) by differences
        let fs = |r: f64| p.secondary_force(0.0, r * np, geometry::radii(&p, r).unwrap().1);
        let h = 1e-6;
        let dfs = (fs(o.rs + h) - fs(o.rs - h)) / (2.0 * h);
        let want = m.a[(0, 0)] + m.b[(0, 1)] * dfs;
        assert!((mp.a[(0, 0)] - want).abs() < 1e-6 * want.abs(), "{} vs {want}", mp.a[(0, 0)]);
    }
}
