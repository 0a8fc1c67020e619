//! Unit tests of [`frfkit::spectral`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::spectral::*;
pub(crate) use realfft::RealFftPlanner;

mod tests {
    use super::*;

    fn test_signal(n: usize) -> Vec<f64> {
        (0..n).map(|i| ((i * 7919) % 101) as f64 / 50.0 - 1.0 + (i as f64 * 0.37).sin()).collect()
    }

    #[test]
    fn fast_dft_matches_naive_oracle() {
        for n in [1usize, 2, 7, 16, 100, 243] {
            let x = test_signal(n);
            let fast = dft(&x);
            let slow = dft_naive(&x);
            let scale = x.iter().map(|v| v.abs()).sum::<f64>();
            for k in 0..=n / 2 {
                assert!((fast[k] - slow[k]).norm() < 1e-13 * scale, "n={n} k={k}");
            }
            let bins: Vec<usize> = (0..=n / 2).collect();
            let sel = dft_bins(&x, &bins);
            for k in 0..=n / 2 {
                assert!((sel[k] - slow[k]).norm() < 1e-13 * scale, "bins n={n} k={k}");
            }
        }
    }

    #[test]
    fn parseval_and_inverse() {
        let n = 64;
        let x = test_signal(n);
        let full = dft_naive(&x);
        let e_time: f64 = x.iter().map(|v| v * v).sum();
        let e_freq: f64 = full.iter().map(|v| v.norm_sqr()).sum();
        assert!((e_time - e_freq).abs() < 1e-12 * e_time);
        let back = idft(&dft(&x), n);
        for (a, b) in x.iter().zip(&back) {
            assert!((a - b).abs() < 1e-14);
        }
    }

    #[test]
    fn cosine_has_documented_coefficient() {
        // A cos(2πkn/N + φ) ↦ U(k) = √N·A/2·e^{jφ}
        let (n, k, a, phi) = (50usize, 3usize, 1.7, 0.4);
        let x: Vec<f64> =
            (0..n).map(|i| a * (std::f64::consts::TAU * (k * i) as f64 / n as f64 + phi).cos()).collect();
        let u = dft(&x);
        let expect = C64::from_polar((n as f64).sqrt() * a / 2.0, phi);
        assert!((u[k] - expect).norm() < 1e-13);
    }
}

mod period_tests {
    use super::*;

    #[test]
    fn period_dft_matches_naive_dft_at_its_bins() {
        let n = 120;
        let x: Vec<f64> = (0..2 * n).map(|i| ((i * 37) % 11) as f64 - (i as f64 * 0.2).cos()).collect();
        let bins = [1usize, 7, 33, 60];
        let mut pd = PeriodDft::new(n, &bins);
        let mut out = Vec::new();
        pd.transform(&x[..n], &mut out);
        pd.transform(&x[n..], &mut out);
        for (p, chunk) in out.chunks(bins.len()).enumerate() {
            let full = dft_naive(&x[p * n..(p + 1) * n]);
            for (v, &k) in chunk.iter().zip(&bins) {
                assert!((v - full[k]).norm() < 1e-12, "period {p} bin {k}");
            }
        }
    }
}

mod window_tests {
    use super::*;

    #[test]
    fn windows_have_their_textbook_shapes() {
        let l = 64;
        let hann = Window::Hann.samples(l);
        assert_eq!(hann[0], 0.0);
        assert!((hann[32] - 1.0).abs() < 1e-15);
        // coherent gain (mean) of the periodic windows: 0.5, 0.54, 0.42, 0.5
        for (w, gain) in
            [(Window::Hann, 0.5), (Window::Hamming, 0.54), (Window::Blackman, 0.42), (Window::Bartlett, 0.5)]
        {
            let mean = w.samples(l).iter().sum::<f64>() / l as f64;
            assert!((mean - gain).abs() < 1e-12, "{w:?}: {mean}");
        }
        assert_eq!(Window::Tukey(0.0).samples(8), vec![1.0; 8]);
        let t1 = Window::Tukey(1.0).samples(l);
        for (a, b) in t1.iter().zip(&hann) {
            assert!((a - b).abs() < 1e-12, "tukey(1) = hann");
        }
        assert!(Window::parse("tukey:2").is_err() && Window::parse("kaiser").is_err());
    }
}
