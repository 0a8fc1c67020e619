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
