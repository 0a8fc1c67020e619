//! Unit tests of [`frfkit::variator`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::variator::*;
pub(crate) use serde::{Deserialize, Serialize};
pub(crate) mod equilibrium;
pub(crate) mod fit;
pub(crate) mod geometry;
pub(crate) mod kappa;
pub(crate) mod simulate;
pub(crate) mod transient;

pub(crate) fn example() -> Params {
    // a passenger-car sized variator (orders of magnitude of the thesis' test rig)
    Params {
        center_distance_m: 0.155,
        belt_length_m: 0.7,
        wedge_half_angle_rad: 11f64.to_radians(),
        area_primary_m2: 0.0147,
        area_secondary_m2: 0.0083,
        centrifugal_primary: 0.0025,
        centrifugal_secondary: 0.0026,
        spring_constant_n_per_m: 13_000.0,
        spring_preload_n: 1_700.0,
        rs_max_m: 0.085,
        rs_min_m: 0.03,
    }
}

/// The tests' shorthand for [`reference_curve`]: 601 points on [0.4, 2.1].
pub(crate) mod test_curve {
    pub use super::reference_curve::{dln_kappa, ln_kappa};
    pub fn table() -> super::kappa::KappaCurve {
        super::reference_curve::table(0.4, 2.1, 601)
    }
}

mod tests {
    use super::*;

    #[test]
    fn forces_and_their_gradients() {
        let p = example();
        p.validate().unwrap();
        let (pp, np, ps, ns, rs) = (8e5, 2000.0, 7e5, 1500.0, 0.05);
        let fp = p.primary_force(pp, np);
        assert!((fp - (0.0147 * 8e5 + 0.0025 * 4e6)).abs() < 1e-9);
        let fs = p.secondary_force(ps, ns, rs);
        assert!((fs - (0.0083 * 7e5 + 0.0026 * 2.25e6 + 13_000.0 * 0.035 + 1_700.0)).abs() < 1e-9);
        // gradients against central differences
        let (dpp, dnp) = p.primary_force_gradient(np);
        assert!((dpp - (p.primary_force(pp + 1.0, np) - p.primary_force(pp - 1.0, np)) / 2.0).abs() < 1e-9);
        assert!((dnp - (p.primary_force(pp, np + 1.0) - p.primary_force(pp, np - 1.0)) / 2.0).abs() < 1e-9);
        let (dps, dns, drs) = p.secondary_force_gradient(ns);
        let h = 1e-6;
        assert!(
            (dps - (p.secondary_force(ps + 1.0, ns, rs) - p.secondary_force(ps - 1.0, ns, rs)) / 2.0).abs()
                < 1e-9
        );
        assert!(
            (dns - (p.secondary_force(ps, ns + 1.0, rs) - p.secondary_force(ps, ns - 1.0, rs)) / 2.0).abs()
                < 1e-9
        );
        assert!(
            (drs - (p.secondary_force(ps, ns, rs + h) - p.secondary_force(ps, ns, rs - h)) / (2.0 * h)).abs()
                < 1e-3
        );
        // ratios and slip
        assert_eq!(geometric_ratio(0.06, 0.04), 1.5);
        assert!((speed_ratio(100.0, 147.0) - 1.47).abs() < 1e-15);
        assert!((slip(1.47, 1.5) - 0.02).abs() < 1e-15);
        let mut bad = example();
        bad.belt_length_m = 0.2;
        assert!(bad.validate().unwrap_err().to_string().contains("shorter"));
    }
}

mod file_tests {
    use super::file::VariatorParamsFile;

    #[test]
    fn the_fixture_parameter_file_reads_and_bad_files_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let fixture = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/variator/params.json");
        let p = VariatorParamsFile::read(std::path::Path::new(fixture)).unwrap();
        assert_eq!(p, super::example());
        let text = std::fs::read_to_string(fixture).unwrap();
        for (edit, needle) in [
            (text.replace("\"belt_length_m\": 0.7,", ""), "belt_length_m"),
            (text.replace("\"rs_min_m\": 0.03", "\"rs_min_m\": 0.09"), "rs_min_m must be below"),
            (text.replace("0.19198621771937624", "2.0"), "wedge_half_angle_rad"),
            (text.replace("\"area_primary_m2\": 0.0147", "\"area_primary_m2\": -1"), "area_primary_m2"),
        ] {
            let path = dir.path().join("p.json");
            std::fs::write(&path, edit).unwrap();
            let e = VariatorParamsFile::read(&path).unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains("p.json"), "{e}");
        }
    }
}
