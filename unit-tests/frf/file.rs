//! Unit tests of [`frfkit::frf::file`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::frf::file::*;
pub(crate) use frfkit::frf::{Confidence, Frf, InputLevel, LevelBasis};
pub(crate) use frfkit::io::envelope::{Envelope, Provenance};
pub(crate) use frfkit::io::frf_file::{ConfidenceFile, FrfFile, InputLevelFile};
pub(crate) use frfkit::io::layout::{flatten, nest};
pub(crate) use std::path::Path;

mod tests {
    use super::*;

    #[test]
    fn frf_round_trips_exactly() {
        let mut frf = Frf::new(
            vec!["u1".into(), "u2".into()],
            vec!["y1".into()],
            vec![0.1, 0.2, 1.0 / 3.0],
            (0..6).map(|i| C64::new(1.0 / (i as f64 + 0.7), -(i as f64).sqrt())).collect(),
        )
        .unwrap();
        frf.std = Some((0..6).map(|i| 0.1 * i as f64).collect());
        frf.confidence = Some(Confidence { p: 0.95, radius: (0..6).map(|i| 0.3 * i as f64).collect() });
        frf.operating_point.insert("rs".into(), 1.25);
        frf.input_level = Some(InputLevel::relative(&[vec![1.0, 1e-3, 1e-9], vec![2.0, 0.0, 1.0]], -40.0));
        let text = frf.to_envelope(Provenance::new(vec![], vec![])).to_json().unwrap();
        let back = Envelope::<FrfFile>::parse(text.as_bytes()).unwrap();
        let read = Frf::from_file(&back.body).unwrap();
        assert_eq!(read, frf);
        assert_eq!(read.input_level.as_ref().unwrap().weak, vec![false, false, true, false, true, false]);
        assert_eq!(read.input_level.unwrap().level_db[1], -30.0);
        assert_eq!(frf.at(0, 1, 2), frf.response[5]);
    }
}

/// Property test (proptest): any FRF written as `frf@1` reads back equal, bit for bit.
mod properties {
    use super::*;
    use proptest::prelude::*;

    /// Every finite f64 by bit pattern, brought into the FRF range ±[`crate::frf::FRF_MAX`] by
    /// powers of two (subnormals, −0 and the range's ends included).
    fn finite() -> impl Strategy<Value = f64> {
        any::<u64>().prop_map(f64::from_bits).prop_filter("finite", |v| v.is_finite()).prop_map(|mut v| {
            while v.abs() > crate::frf::FRF_MAX {
                v *= 2f64.powi(-600);
            }
            v
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn frf_files_round_trip_bit_for_bit(
            ny in 1usize..3,
            nu in 1usize..3,
            seed in proptest::collection::vec(finite(), 1..40),
            with_std in any::<bool>(),
        ) {
            let nf = seed.len();
            let freq: Vec<f64> = (0..nf).map(|k| (k as f64 + 1.0) * seed[0].abs().clamp(1e-6, 1e6)).collect();
            let freq: Vec<f64> = freq.iter().enumerate().map(|(k, f)| if k > 0 && *f <= freq[k - 1] { freq[k - 1] * 2.0 } else { *f }).collect();
            prop_assume!(freq.iter().all(|f| f.is_finite()));
            let h: Vec<C64> = (0..ny * nu * nf)
                .map(|i| C64::new(seed[i % nf], seed[(i * 7 + 3) % nf]))
                .collect();
            let mut frf = Frf::new(
                (0..nu).map(|i| format!("u{i}")).collect(),
                (0..ny).map(|i| format!("y{i}")).collect(),
                freq,
                h,
            )
            .unwrap();
            if with_std {
                frf.std = Some((0..ny * nu * nf).map(|i| seed[i % nf].abs()).collect());
            }
            let text = frf.to_envelope(Provenance::new(vec![], vec![])).to_json().unwrap();
            let back = Frf::from_file(&Envelope::<FrfFile>::parse(text.as_bytes()).unwrap().body).unwrap();
            let bits = |f: &Frf| f.response.iter().flat_map(|c| [c.re.to_bits(), c.im.to_bits()]).collect::<Vec<_>>();
            prop_assert_eq!(bits(&back), bits(&frf));
            prop_assert_eq!(back.freq_hz.iter().map(|f| f.to_bits()).collect::<Vec<_>>(), frf.freq_hz.iter().map(|f| f.to_bits()).collect::<Vec<_>>());
            prop_assert_eq!(back, frf);
        }
    }
}
