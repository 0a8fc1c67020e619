//! Unit tests of [`frfkit::frf::distortion`].

#![allow(unused_imports)]

pub(crate) use frfkit::frf::confidence::log_f_critical;
pub use frfkit::frf::distortion::*;

mod tests {
    use super::*;
    use crate::rng::{SeededRng, Stream};

    /// Bins 1..=3·99 of an odd design exciting 1, 3, …, 99 with unit power, noise variance
    /// `s2` of the mean (P periods), plus deterministic odd/even distortion powers.
    fn bins(odd: f64, even: f64, s2: f64, periods: usize, seed: u64) -> Vec<Bin> {
        let mut rng = SeededRng::new(seed, Stream::OutputNoise(9));
        (1..=297)
            .map(|k| {
                let kind = if k % 2 == 0 {
                    BinKind::Even
                } else if k <= 99 && k % 6 != 5 {
                    BinKind::Excited
                } else {
                    BinKind::Odd
                };
                let d = match kind {
                    BinKind::Excited => 1.0,
                    BinKind::Odd => odd,
                    BinKind::Even => even,
                };
                // |d^½ + noise|² with complex noise of variance s2; the spread over P periods
                // gives a variance estimate with P − 1 complex dof
                let z = (d.sqrt() + (s2 / 2.0).sqrt() * rng.normal(), (s2 / 2.0).sqrt() * rng.normal());
                let est = (0..periods - 1)
                    .map(|_| (s2 / 2.0) * (rng.normal().powi(2) + rng.normal().powi(2)))
                    .sum::<f64>()
                    / (periods - 1).max(1) as f64;
                Bin { k, kind, power: z.0 * z.0 + z.1 * z.1, noise: (periods > 1).then_some(est) }
            })
            .collect()
    }

    #[test]
    fn the_verdict_compares_per_bin_levels_band_by_band_not_totals() {
        // issue 36: 3.5× more even than odd bins, the odd level per bin higher in every band
        // that holds both, yet the even bins' mean over all bins higher (their share of the
        // loud low band is larger): odd dominates
        let odd_k = |k: usize| k == 3 || (k >= 22 && k % 6 == 5);
        let bins: Vec<Bin> = (1..=99)
            .map(|k| {
                let kind = if k % 2 == 0 {
                    BinKind::Even
                } else if odd_k(k) {
                    BinKind::Odd
                } else {
                    BinKind::Excited
                };
                let power = match (kind, k) {
                    (BinKind::Excited, _) => 1.0,
                    (BinKind::Odd, k) if k <= 5 => 1e-3,
                    (BinKind::Even, k) if k <= 5 => 9e-4,
                    (BinKind::Even, k) if k <= 21 => 4e-4,
                    (BinKind::Odd, _) => 1e-8,
                    (BinKind::Even, _) => 0.9e-8,
                };
                Bin { k, kind, power, noise: Some(1e-12) }
            })
            .collect();
        let mean = |kind: BinKind| {
            let v: Vec<f64> = bins.iter().filter(|b| b.kind == kind).map(|b| b.power).collect();
            (v.iter().sum::<f64>() / v.len() as f64, v.len())
        };
        let ((odd_mean, n_odd), (even_mean, n_even)) = (mean(BinKind::Odd), mean(BinKind::Even));
        assert!(
            even_mean > odd_mean && n_even > 3 * n_odd,
            "the totals favour even: {even_mean} vs {odd_mean}"
        );
        let s = summarise(&bins, 7.0, -60.0);
        assert_eq!(s.verdict, Verdict::OddDominates, "{}", s.reason);
        assert!((s.odd_db.unwrap() + 30.0).abs() < 1e-6, "{:?}", s.odd_db);
    }

    #[test]
    fn verdicts_follow_the_distortion_that_was_put_in() {
        let s2 = 1e-6;
        // noise only: linear in (nearly) every seed
        let linear = (0..100)
            .filter(|&s| summarise(&bins(0.0, 0.0, s2, 8, s), 7.0, -40.0).verdict == Verdict::Linear)
            .count();
        assert!(linear >= 97, "noise alone judged linear in {linear} of 100");
        // odd distortion 20 dB above the noise, −40 dB… below the output: odd dominates; the
        // excess is measured to within 1 dB
        let s = summarise(&bins(1e-4, 0.0, s2, 8, 1), 7.0, -60.0);
        assert_eq!(s.verdict, Verdict::OddDominates, "{}", s.reason);
        assert!((s.odd_db.unwrap() + 40.0).abs() < 1.0, "{:?}", s.odd_db);
        assert!(s.even_db.is_none());
        let s = summarise(&bins(1e-5, 1e-3, s2, 8, 2), 7.0, -60.0);
        assert_eq!(s.verdict, Verdict::EvenDominates, "{}", s.reason);
        assert!((s.even_db.unwrap() + 30.0).abs() < 1.0);
        // the same odd distortion under a −30 dB threshold is linear enough
        assert_eq!(summarise(&bins(1e-4, 0.0, s2, 8, 1), 7.0, -30.0).verdict, Verdict::LinearEnough);
        // bands: three over the excited band and the one above it, levels near the truth
        let s = summarise(&bins(1e-4, 0.0, s2, 8, 3), 7.0, -60.0);
        assert_eq!(s.bands.len(), 4);
        assert!(s.bands[3].above && s.bands[3].excited.is_none() && s.bands[3].k_hi == 297);
        for b in &s.bands {
            assert!((b.odd.unwrap() / 1e-2 - 1.0).abs() < 0.15, "{b:?}");
            assert!((b.noise.unwrap() / 1e-3 - 1.0).abs() < 0.2, "{b:?}");
        }
        // one period: odd tested against the even bins, even never separable
        let s = summarise(&bins(1e-4, 0.0, s2, 1, 4), 0.0, -60.0);
        assert_eq!(s.verdict, Verdict::OddDominates, "{}", s.reason);
        assert!(s.even_db.is_none() && s.reason.contains("not separable"));
        assert!(s.bands.iter().all(|b| b.noise.is_none()));
        let s = summarise(&bins(0.0, 0.0, s2, 1, 5), 0.0, -60.0);
        assert_eq!(s.verdict, Verdict::Linear, "{}", s.reason);
    }
}
