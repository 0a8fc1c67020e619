//! Unit tests of [`frfkit::io::mat`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::io::frf_file::FrfFile;
pub use frfkit::io::mat::*;
pub(crate) use frfkit::io::model_file::StateSpaceFile;
pub(crate) mod read;

mod tests {
    use super::*;

    /// The FRF of fixtures/mat/write_fixture.py, by the same IEEE operations.
    fn reference() -> FrfFile {
        let (ny, nu, nf) = (2, 3, 4);
        let cube = |f: &dyn Fn(usize, usize, usize) -> f64| -> Vec<Vec<Vec<f64>>> {
            (0..ny).map(|o| (0..nu).map(|i| (0..nf).map(|k| f(o, i, k)).collect()).collect()).collect()
        };
        FrfFile {
            std: Some(cube(&|o, i, k| 0.01 * (o + i + k + 1) as f64)),
            coherence: Some(cube(&|o, i, k| 1.0 / (o + i + k + 1) as f64)),
            ..FrfFile::response(
                vec!["up".into(), "valves.us".into(), "w".into()],
                vec!["sensors.pp".into(), "ps".into()],
                (0..nf).map(|k| (k + 1) as f64 * 0.1).collect(),
                cube(&|o, i, k| (1 + o + 2 * i + 4 * k) as f64 / 3.0),
                cube(&|_, _, k| -((k + 1) as f64) / 7.0),
            )
        }
    }

    #[test]
    fn the_frf_export_equals_scipys_savemat_byte_for_byte() {
        let ours = write_frf_mat(&reference()).unwrap();
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mat/frf-scipy.mat");
        let scipy = std::fs::read(path).unwrap();
        assert_eq!(&ours[..4], b"MATL");
        assert_eq!(&ours[124..128], &scipy[124..128], "version and endian mark");
        assert_eq!(ours.len(), scipy.len());
        let first = ours.iter().zip(&scipy).skip(128).position(|(a, b)| a != b);
        assert_eq!(first, None, "first differing byte after the header (offset from 128)");
        assert!(!ours[..116].windows(4).any(|w| w == b"2026"), "no date: the file is deterministic");
    }

    #[test]
    fn names_that_are_not_ascii_and_wrong_shapes_are_refused() {
        let mut f = reference();
        f.inputs[0] = "Δp".into();
        assert!(write_frf_mat(&f).unwrap_err().to_string().contains("rename it"));
        let mut f = reference();
        f.re[1][2].pop();
        assert!(write_frf_mat(&f).unwrap_err().to_string().contains("shape"));
    }

    #[test]
    fn the_state_space_export_equals_scipys_savemat_byte_for_byte() {
        // fixtures/mat/write_fixture.py writes the same model: 3 states, 2 inputs, 1 output
        let ss = StateSpaceFile {
            a: (0..3).map(|r| (0..3).map(|c| (r as f64 - 2.0 * c as f64) / 9.0).collect()).collect(),
            b: (0..3).map(|r| (0..2).map(|c| (1 + r + 3 * c) as f64 / 7.0).collect()).collect(),
            c: vec![vec![0.5, -0.25, 0.125]],
            d: vec![vec![0.0, 1e-3]],
        };
        let (inputs, outputs) = (vec!["up".to_string(), "us".to_string()], vec!["pp".to_string()]);
        let ours = write_state_space_mat(&ss, Some(1e-3), &inputs, &outputs).unwrap();
        let scipy = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/mat/ss-scipy.mat")).unwrap();
        assert_eq!(ours.len(), scipy.len());
        let first = ours.iter().zip(&scipy).skip(128).position(|(a, b)| a != b);
        assert_eq!(first, None, "first differing byte after the header (offset from 128)");
        let mut bad = ss.clone();
        bad.c[0].pop();
        let e = write_state_space_mat(&bad, None, &inputs, &outputs).unwrap_err().to_string();
        assert!(e.contains("A 3×3, B 3×2, C 1×3, D 1×2"), "{e}");
    }
}
