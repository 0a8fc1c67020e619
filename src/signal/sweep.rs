//! Periodic swept sine swept up and down, eq. (3.27) (Brown et al. 1977).
//!
//! The up-sweep `u(t) = sin((a·t + b)·t)` on `0 ≤ t < T0` with `a = π(k2−k1)f0²`,
//! `b = 2πk1·f0`, `f0 = 1/T0` moves its instantaneous frequency `(2at + b)/2π` linearly from
//! `k1·f0` to `k2·f0`. The down-sweep is the point reflection `u(t) = −u(2T0 − t)` on
//! `T0 ≤ t < 2T0`: because the phase at `T0` is `π(k1 + k2)`, a multiple of π, `u(T0) = 0` and
//! the slope is continuous at `T0` and at the period boundary, so the period `2T0` signal is
//! continuously differentiable (no Gibbs leakage from a jump, §3.3.2).

/// One period (`n` samples, `n` even, `T0 = n/(2·fs)`) of the up-and-down sweep from `k1·f0`
/// to `k2·f0`, unit amplitude. Time is `t = i/fs`; the phase is evaluated as
/// `π·((k2−k1)·x² + 2·k1·x)` with `x = t/T0 = 2i/n` so that no large argument is formed.
///
/// # Panics
/// If `n` is odd or `k2 ≤ k1`.
pub fn swept_sine(n: usize, k1: usize, k2: usize) -> Vec<f64> {
    assert!(n.is_multiple_of(2) && k2 > k1);
    let half = n / 2;
    let up = |i: usize| {
        let x = i as f64 / half as f64; // t/T0 in [0, 1]
        let phase = std::f64::consts::PI * ((k2 - k1) as f64 * x * x + 2.0 * k1 as f64 * x);
        phase.sin()
    };
    (0..n).map(|i| if i < half { up(i) } else { -up(n - i) }).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectral::dft;

    #[test]
    fn is_periodic_and_smooth_at_the_joins() {
        let u = swept_sine(2000, 2, 30);
        assert!(u[0].abs() < 1e-15 && u[1000].abs() < 1e-12);
        // slope continuity: first differences on both sides of each join agree
        let d_before = u[1000] - u[999];
        let d_after = u[1001] - u[1000];
        assert!((d_before - d_after).abs() < 1e-3 * d_before.abs().max(1e-3));
        let d_wrap = u[0] - u[1999];
        let d_start = u[1] - u[0];
        assert!((d_wrap - d_start).abs() < 1e-3 * d_start.abs().max(1e-3));
    }

    #[test]
    fn spectrum_lies_in_the_swept_band() {
        // fs = 1000 Hz, T0 = 5 s, f0 = 0.2 Hz, sweep 1 Hz .. 15 Hz (k1 = 5, k2 = 75).
        let n = 10_000;
        let (k1, k2) = (5, 75);
        let u = swept_sine(n, k1, k2);
        let spec = dft(&u);
        // bins of the 2T0 period are f0/2 apart: the band is bins 2k1..=2k2
        let total: f64 = spec.iter().skip(1).map(|v| v.norm_sqr()).sum();
        let in_band: f64 = spec[2 * k1..=2 * k2].iter().map(|v| v.norm_sqr()).sum();
        assert!(in_band / total > 0.99, "in-band fraction {}", in_band / total);
        // and there is essentially nothing far outside (beyond 2x the top frequency)
        let far: f64 = spec[4 * k2..].iter().map(|v| v.norm_sqr()).sum();
        assert!(far / total < 1e-6, "far out of band {}", far / total);
    }
}
