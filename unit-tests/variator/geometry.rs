//! Unit tests of [`frfkit::variator::geometry`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::variator::Params;
pub use frfkit::variator::geometry::*;
pub(crate) use std::f64::consts::PI;

mod tests {
    use super::*;
    use crate::variator::example;

    #[test]
    fn geometry_round_trips_and_conserves_the_belt_length() {
        let p = example();
        for rg in [0.45, 0.5, 0.9, 1.0, 1.1, 1.5, 1.9, 2.2] {
            let (rp, rs) = radii(&p, rg).unwrap();
            assert!((rp / rs - rg).abs() < 1e-12 * rg);
            let l = belt_length(p.center_distance_m, rp, rs).unwrap();
            assert!((l - p.belt_length_m).abs() < 1e-12 * p.belt_length_m, "rg {rg}: L = {l}");
            let (rp2, rg2) = from_secondary(&p, rs).unwrap();
            assert!((rg2 - rg).abs() < 1e-12 * rg && (rp2 - rp).abs() < 1e-12 * rp, "rg {rg}");
            // ∂R_s/∂r_g against central differences
            let h = 1e-6;
            let fd = (radii(&p, rg + h).unwrap().1 - radii(&p, rg - h).unwrap().1) / (2.0 * h);
            let d = drs_drg(&p, rg).unwrap();
            assert!((d - fd).abs() < 1e-7 * d.abs(), "rg {rg}: {d} vs {fd}");
            assert!(d < 0.0, "a larger ratio has a smaller secondary radius");
        }
        // equal radii at rg = 1: L = 2a + 2πR
        let (_, rs) = radii(&p, 1.0).unwrap();
        assert!((rs - (p.belt_length_m - 2.0 * p.center_distance_m) / (2.0 * PI)).abs() < 1e-15);
        assert!((sheave_position(&p, p.rs_min_m + 0.01) - 0.02 * p.wedge_half_angle_rad.tan()).abs() < 1e-15);
        assert!(radii(&p, 40.0).unwrap_err().to_string().contains("outside"));
        assert!(radii(&p, -1.0).is_err() && from_secondary(&p, 0.5).is_err());
    }
}
