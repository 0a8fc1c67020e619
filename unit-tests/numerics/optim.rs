//! Unit tests of [`frfkit::numerics::optim`].

#![allow(unused_imports)]

pub use frfkit::numerics::optim::*;

mod tests {
    use super::*;

    #[test]
    fn rosenbrock_and_a_kinked_maximum() {
        let r = nelder_mead(
            |x| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2),
            &[-1.2, 1.0],
            0.5,
            (1e-14, 1e-10),
            20_000,
        );
        assert!((r.x[0] - 1.0).abs() < 1e-6 && (r.x[1] - 1.0).abs() < 1e-6, "{r:?}");
        // max(|x − 1|, |y + 2|) + 0.1·|x + y + 1|: minimum 0 at (1, −2)
        let k = nelder_mead(
            |x| (x[0] - 1.0).abs().max((x[1] + 2.0).abs()) + 0.1 * (x[0] + x[1] + 1.0).abs(),
            &[0.0, 0.0],
            0.3,
            (1e-14, 1e-12),
            20_000,
        );
        assert!(k.f < 1e-9, "{k:?}");
    }
}
