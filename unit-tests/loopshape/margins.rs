//! Unit tests of [`frfkit::loopshape::margins`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::loopshape::interp::{Lines, Order, SUBPOINTS, Sub, parabola_vertex};
pub use frfkit::loopshape::margins::*;
pub(crate) use serde::{Deserialize, Serialize};

mod tests {
    use super::*;
    use std::f64::consts::TAU;

    fn sample(l: impl Fn(C64) -> C64, lo: f64, hi: f64, n: usize) -> (Vec<f64>, Vec<C64>) {
        let f = crate::frf::log_grid(lo, hi, n).unwrap();
        let v = f.iter().map(|&f| l(C64::new(0.0, TAU * f))).collect();
        (f, v)
    }

    /// Bisection for the root of a monotone `g` on [a, b].
    fn bisect(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if (g(m) > 0.0) == (g(a) > 0.0) { a = m } else { b = m }
        }
        0.5 * (a + b)
    }

    #[test]
    fn third_order_loop_has_its_analytic_margins() {
        // L(s) = 10/(s(s + 1)(s + 5)): phase −180° at ω = √5 where |L| = 1/3 → GM = 3
        let l = |s: C64| 10.0 / (s * (s + 1.0) * (s + 5.0));
        let (f, v) = sample(l, 0.01 / TAU, 100.0 / TAU, 400);
        let m = margins(&f, &v).unwrap();
        let gm = m.gain_margin.clone().unwrap();
        assert!((gm.gain_margin - 3.0).abs() < 1e-6, "{gm:?}");
        assert!((gm.gain_margin_db - 9.542).abs() < 1e-3);
        assert!((gm.f_hz * TAU - 5f64.sqrt()).abs() < 1e-6 * 5f64.sqrt(), "{gm:?}");
        // exact crossover and phase margin
        let wc = bisect(|w| l(C64::new(0.0, w)).norm() - 1.0, 0.1, 10.0);
        let pm_exact = 180.0 + l(C64::new(0.0, wc)).arg().to_degrees()
            - if l(C64::new(0.0, wc)).arg() > 0.0 { 360.0 } else { 0.0 };
        let pm = m.phase_margin.clone().unwrap();
        assert!((pm.phase_margin_deg - pm_exact).abs() < 0.05, "{} vs {pm_exact}", pm.phase_margin_deg);
        assert!((pm.f_hz * TAU - wc).abs() < 1e-3 * wc);
        // ‖S‖∞ against a dense evaluation
        let dense = crate::frf::log_grid(0.01, 100.0, 200_001).unwrap();
        let ms = dense.iter().map(|&w| 1.0 / (1.0 + l(C64::new(0.0, w))).norm()).fold(0.0, f64::max);
        assert!((m.ms.value - ms).abs() < 1e-3 * ms, "{} vs {ms}", m.ms.value);
        assert!((m.modulus_margin - 1.0 / m.ms.value).abs() < 1e-15);
        let dm = m.delay_margin_s.unwrap();
        assert!((dm - pm_exact.to_radians() / wc).abs() < 1e-3 * dm);
        assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    }

    #[test]
    fn disk_margins_of_known_loops() {
        // L = 1/s: |S − ½| = ½ at every frequency → α = 2: gains [0, ∞), phase ±90°
        let (f, v) = sample(|s: C64| 1.0 / s, 0.01, 100.0, 200);
        let d = margins(&f, &v).unwrap().disk;
        assert!(
            (d.alpha - 2.0).abs() < 1e-12 && d.gain_upper.is_none() && d.gain_lower.abs() < 1e-12,
            "{d:?}"
        );
        assert!((d.phase_deg - 90.0).abs() < 1e-6, "{d:?}");
        // L = 10/(s(s + 1)(s + 5)): α against a dense evaluation; the disk margins never exceed
        // the classical ones
        let l = |s: C64| 10.0 / (s * (s + 1.0) * (s + 5.0));
        let (f, v) = sample(l, 0.01 / TAU, 100.0 / TAU, 400);
        let m = margins(&f, &v).unwrap();
        let dense = crate::frf::log_grid(0.01, 100.0, 200_001).unwrap();
        let peak =
            dense.iter().map(|&w| (1.0 / (1.0 + l(C64::new(0.0, w))) - 0.5).norm()).fold(0.0, f64::max);
        assert!((m.disk.alpha - 1.0 / peak).abs() < 1e-3 / peak, "{} vs {}", m.disk.alpha, 1.0 / peak);
        let gu = m.disk.gain_upper.unwrap();
        assert!(
            gu <= m.gain_margin.unwrap().gain_margin
                && m.disk.phase_deg <= m.phase_margin.unwrap().phase_margin_deg
        );
        // σ = 0 relations: g_l·g_u = 1, φ = 2·atan(α/2)
        assert!((gu * m.disk.gain_lower - 1.0).abs() < 1e-12);
        assert!((m.disk.phase_deg - 2.0 * (m.disk.alpha / 2.0).atan().to_degrees()).abs() < 1e-9);
    }

    #[test]
    fn skewed_disk_margins_touch_the_critical_point() {
        // the critical f* = −1/L(jω) at the peak frequency must lie on the disk boundary:
        // |δ(f*)| = α with δ(f) = (f − 1)/((1 − σ)/2 + f(1 + σ)/2), the inverse of D(α, σ)
        let l = |s: C64| 10.0 / (s * (s + 1.0) * (s + 5.0));
        let (f, v) = sample(l, 0.01 / TAU, 100.0 / TAU, 4000);
        for sigma in [-0.5, 0.5, 1.0] {
            let d = margins_with_skew(&f, &v, sigma).unwrap().disk;
            let fs = -1.0 / l(C64::new(0.0, TAU * d.f_hz));
            let delta = (fs - 1.0) / ((1.0 - sigma) / 2.0 + fs * (1.0 + sigma) / 2.0);
            assert!(
                (delta.norm() - d.alpha).abs() < 1e-4 * d.alpha,
                "σ = {sigma}: |δ| {} vs α {}",
                delta.norm(),
                d.alpha
            );
            assert_eq!(d.skew, sigma);
        }
        // σ = 1: α = 1/‖S‖∞ and the gain range [1/(1 + α), 1/(1 − α)]
        let m = margins_with_skew(&f, &v, 1.0).unwrap();
        assert!((m.disk.alpha - m.modulus_margin).abs() < 1e-12);
        assert!((m.disk.gain_lower - 1.0 / (1.0 + m.disk.alpha)).abs() < 1e-12);
        assert!((m.disk.gain_upper.unwrap() - 1.0 / (1.0 - m.disk.alpha)).abs() < 1e-12);
        assert!(margins_with_skew(&f, &v, f64::NAN).is_err());
    }

    #[test]
    fn two_gain_crossovers_and_a_conditionally_stable_loop() {
        // a resonance pushing |L| above 1 a second time: L = 0.5(s/ω+1)²… two crossovers
        let w0 = 10.0;
        let l2 =
            |s: C64| 2.0 / (s + 1.0) + 0.8 * w0 * w0 / (s * s + 0.02 * w0 * s + w0 * w0) * 3.0 / (s + 1.0);
        let (f, v) = sample(l2, 0.01, 20.0, 2000);
        let m = margins(&f, &v).unwrap();
        assert!(m.gain_crossings.len() >= 3, "{:?}", m.gain_crossings);
        let worst = m.gain_crossings.iter().map(|g| g.phase_margin_deg).fold(f64::INFINITY, f64::min);
        assert_eq!(m.phase_margin.unwrap().phase_margin_deg, worst);
        // conditionally stable: L = k(s + 1)²/(s³(s/10 + 1)…) has the phase below −180° at low
        // frequency and above it near crossover: a lower and an upper gain margin
        let lc = |s: C64| 30.0 * (s + 0.5) * (s + 0.5) / (s * s * s * (s / 20.0 + 1.0) * (s / 50.0 + 1.0));
        let (f, v) = sample(lc, 0.001, 100.0, 2000);
        let m = margins(&f, &v).unwrap();
        let low = m.lower_gain_margin.clone().expect("a lower gain margin");
        let up = m.gain_margin.clone().expect("an upper gain margin");
        assert!(low.gain_margin < 1.0 && up.gain_margin > 1.0 && low.f_hz < up.f_hz, "{m:?}");
        assert_eq!(m.phase_crossings.len(), 2, "{:?}", m.phase_crossings);
    }

    #[test]
    fn the_worst_phase_margin_is_the_crossover_nearest_to_minus_180() {
        // an integrator crossing over near 0.08 Hz, then a lightly damped resonance at 5 rad/s
        // lifting |L| above 1 twice more: on its falling flank ∠L ≈ −270° (PM ≈ −90° when wrapped,
        // 90° from −180°), on its rising flank ∠L ≈ −95°
        let l = |s: C64| 0.5 / s / (s * s / 25.0 + 0.02 * s / 5.0 + 1.0) / (s / 40.0 + 1.0);
        let (f, v) = sample(l, 0.01, 5.0, 300);
        let m = margins(&f, &v).unwrap();
        assert_eq!(m.gain_crossings.len(), 3, "{:?}", m.gain_crossings);
        let nearest = m.gain_crossings.iter().map(|g| g.phase_margin_deg.abs()).fold(f64::INFINITY, f64::min);
        let pm = m.phase_margin.clone().unwrap();
        assert_eq!(pm.phase_margin_deg.abs(), nearest);
        // the smallest signed margin is another crossover: the old rule would have reported it
        let signed = m.gain_crossings.iter().map(|g| g.phase_margin_deg).fold(f64::INFINITY, f64::min);
        assert!(signed < pm.phase_margin_deg, "{:?}", m.gain_crossings);
        assert!(m.check_disk_bound().is_ok());
        assert!(m.disk.phase_deg <= nearest);
        // over several FRFs the worst case is chosen the same way
        let w =
            worst_case(&[m.clone(), margins(&f, &v.iter().map(|x| x * 0.5).collect::<Vec<_>>()).unwrap()])
                .unwrap();
        let p = w.phase_margin.unwrap();
        assert!(p.value.phase_margin_deg.abs() <= nearest);
    }

    #[test]
    fn crossings_outside_the_data_are_not_extrapolated() {
        let l = |s: C64| 10.0 / (s * (s + 1.0) * (s + 5.0));
        // band 5–50 rad/s: |L| < 1 everywhere, the crossover (≈ 1.2 rad/s) lies below it
        let (f, v) = sample(l, 5.0 / TAU, 50.0 / TAU, 50);
        let m = margins(&f, &v).unwrap();
        assert!(m.gain_crossings.is_empty() && m.phase_margin.is_none());
        assert!(m.warnings.iter().any(|w| w.contains("outside data")), "{:?}", m.warnings);
        // widely spaced lines around the crossover
        let f = vec![0.05, 0.5, 5.0];
        let v: Vec<C64> = f.iter().map(|&f| l(C64::new(0.0, TAU * f))).collect();
        let m = margins(&f, &v).unwrap();
        assert!(m.warnings.iter().any(|w| w.contains("widely spaced")), "{:?}", m.warnings);
    }
}

mod at_a_line {
    //! Issue 36: a crossing exactly at a measured line (phase exactly −180°, |L| exactly 1), at
    //! the first or last line, and a tangent — the margins equal those of the same loop on
    //! lines moved by ±1e-9 Hz.
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::{PI, TAU};

    /// `L = k·e^{−jωτ}/(jω(1 + jωT))`.
    fn l_of(k: f64, tau: f64, t: f64) -> impl Fn(f64) -> C64 {
        move |f: f64| {
            let s = C64::new(0.0, TAU * f);
            k * (-s * tau).exp() / (s * (1.0 + s * t))
        }
    }

    /// The frequency in `[lo, hi]` where `h` changes sign (bisection).
    fn root(h: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
        for _ in 0..200 {
            let m = (lo * hi).sqrt();
            if (h(m) > 0.0) == (h(lo) > 0.0) { lo = m } else { hi = m }
        }
        (lo * hi).sqrt()
    }

    /// 60 log-spaced lines over three decades with line `at` exactly at `f0`.
    fn grid_through(f0: f64, at: usize) -> Vec<f64> {
        let r = 10f64.powf(3.0 / 59.0);
        (0..60).map(|i| if i == at { f0 } else { f0 * r.powi(i as i32 - at as i32) }).collect()
    }

    /// The loop's phase crossover, with the lines through it and the value there made exactly
    /// real (phase exactly ±180°).
    fn phase_crossover_on_a_line(k: f64, tau: f64, t: f64, at: usize) -> (Vec<f64>, Vec<C64>) {
        let l = l_of(k, tau, t);
        // phase −π/2 − ωτ − atan(ωT) falls monotonically through −π
        let ph = |f: f64| -PI / 2.0 - TAU * f * tau - (TAU * f * t).atan() + PI;
        let f0 = root(ph, 1e-6, 1e6);
        let f = grid_through(f0, at);
        let mut v: Vec<C64> = f.iter().map(|&x| l(x)).collect();
        v[at] = C64::new(v[at].re, 0.0);
        (f, v)
    }

    fn same(a: &Margins, b: &Margins) {
        let gm = |m: &Margins| m.gain_margin.as_ref().map(|g| (g.f_hz, g.gain_margin));
        let pm = |m: &Margins| m.phase_margin.as_ref().map(|g| (g.f_hz, g.phase_margin_deg));
        match (gm(a), gm(b)) {
            (Some(x), Some(y)) => {
                assert!((x.0 - y.0).abs() < 1e-6 * y.0 && (x.1 - y.1).abs() < 1e-6 * y.1, "{x:?} vs {y:?}")
            }
            (x, y) => assert_eq!(x.is_some(), y.is_some(), "gain margin {x:?} vs {y:?}"),
        }
        match (pm(a), pm(b)) {
            (Some(x), Some(y)) => {
                assert!((x.0 - y.0).abs() < 1e-6 * y.0 && (x.1 - y.1).abs() < 1e-6, "{x:?} vs {y:?}")
            }
            (x, y) => assert_eq!(x.is_some(), y.is_some(), "phase margin {x:?} vs {y:?}"),
        }
        let lower = |m: &Margins| m.lower_gain_margin.as_ref().map(|g| g.gain_margin);
        assert_eq!(lower(a).is_some(), lower(b).is_some(), "{:?} vs {:?}", lower(a), lower(b));
        // a peak between lines is the interpolant's: a nanohertz moves it within its grid error
        assert!((a.ms.value - b.ms.value).abs() < 1e-4 * b.ms.value, "{:?} vs {:?}", a.ms, b.ms);
    }

    #[test]
    fn a_phase_crossover_exactly_at_a_line_is_found_once() {
        // |L| at the crossover, the exact gain margin's inverse
        for at in [0, 1, 30, 58, 59] {
            let (f, v) = phase_crossover_on_a_line(2.0, 0.05, 0.2, at);
            let m = margins(&f, &v).unwrap();
            let gm = m.gain_margin.clone().unwrap_or_else(|| panic!("line {at}: no gain margin: {m:?}"));
            assert!((gm.f_hz - f[at]).abs() < 1e-12 * f[at], "line {at}: {gm:?}");
            assert!((gm.gain_margin - 1.0 / v[at].norm()).abs() < 1e-12 * gm.gain_margin, "{gm:?}");
            let there = m.phase_crossings.iter().filter(|p| (p.f_hz - f[at]).abs() < 1e-6 * f[at]).count();
            assert_eq!(there, 1, "line {at}: {:?}", m.phase_crossings);
        }
    }

    #[test]
    fn a_gain_crossover_exactly_at_a_line_is_found_once() {
        let l = l_of(1.0, 0.02, 0.1);
        let fc = root(|f| l(f).norm() - 1.0, 1e-6, 1e6);
        for at in [0, 30, 59] {
            let f = grid_through(fc, at);
            let mut v: Vec<C64> = f.iter().map(|&x| l(x)).collect();
            let m = v[at].norm();
            v[at] /= m;
            let m = margins(&f, &v).unwrap();
            assert_eq!(m.gain_crossings.len(), 1, "line {at}: {:?}", m.gain_crossings);
            let pm = m.phase_margin.unwrap();
            assert!((pm.f_hz - f[at]).abs() < 1e-9 * f[at], "line {at}: {pm:?}");
            let want = 180.0 + v[at].arg().to_degrees();
            assert!((pm.phase_margin_deg - want).abs() < 1e-9, "{pm:?} vs {want}");
        }
    }

    #[test]
    fn a_tangent_to_minus_180_is_reported_once() {
        // the phase touches −180° at one line from above without crossing: one phase crossover,
        // there
        let f = crate::frf::log_grid(0.1, 10.0, 41).unwrap();
        let v: Vec<C64> = (0..41)
            .map(|k| {
                let d = (k as f64 - 20.0) / 20.0;
                let v = C64::from_polar(0.5, -PI + 0.8 * d * d);
                if k == 20 { C64::new(-0.5, 0.0) } else { v }
            })
            .collect();
        let m = margins(&f, &v).unwrap();
        assert_eq!(m.phase_crossings.len(), 1, "{:?}", m.phase_crossings);
        assert!((m.phase_crossings[0].f_hz - f[20]).abs() < 1e-12 * f[20], "{:?}", m.phase_crossings);
        assert!((m.gain_margin.unwrap().gain_margin - 2.0).abs() < 1e-12);
    }

    #[test]
    fn noise_made_crossings_are_one_band_warning() {
        // issue 36: a noisy loop whose |L| hovers around 1 over a band got one grid-error warning
        // per crossing (~150); now the band is one warning
        let f = crate::frf::log_grid(0.1, 100.0, 2000).unwrap();
        let mut rng = crate::rng::SeededRng::new(7, crate::rng::Stream::Study(40));
        let v: Vec<C64> = f
            .iter()
            .map(|&x| {
                let mag = if (5.0..20.0).contains(&x) { 1.0 + 0.3 * rng.normal() } else { 2.0 / x.sqrt() };
                C64::from_polar(mag.abs(), -std::f64::consts::FRAC_PI_2 - 0.8 * rng.uniform())
            })
            .collect();
        let m = margins(&f, &v).unwrap();
        assert!(m.gain_crossings.len() > 10, "{}", m.gain_crossings.len());
        let notes: Vec<&String> = m
            .warnings
            .iter()
            .filter(|w| w.contains("phase margin") || w.contains("gain crossings"))
            .collect();
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert!(notes[0].contains("a noise band, not crossovers"), "{notes:?}");
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 256,
            failure_persistence: None,
            rng_seed: proptest::test_runner::RngSeed::Fixed(36),
            ..ProptestConfig::default()
        })]
        #[test]
        fn margins_do_not_change_when_the_lines_move_by_a_nanohertz(
            k in 0.3f64..5.0, tau in 0.0f64..0.2, t in 0.05f64..1.0, at in 0usize..60,
            shift in prop_oneof![Just(-1e-9), Just(1e-9)],
        ) {
            let (f, v) = phase_crossover_on_a_line(k, tau, t, at);
            let moved: Vec<f64> = f.iter().map(|x| x + shift).collect();
            let a = margins(&f, &v).unwrap();
            let b = margins(&moved, &v).unwrap();
            same(&a, &b);
        }
    }
}
