//! Unit tests of [`frfkit::decouple::mu`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::decouple::mu::*;
pub(crate) use frfkit::numerics::linalg::{sigma_max, spectral_radius};
pub(crate) use frfkit::numerics::optim::nelder_mead;
pub(crate) use frfkit::rng::{SeededRng, Stream};
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;

    fn random(n: usize, seed: u64) -> DMatrix<C64> {
        let mut r = SeededRng::new(seed, Stream::Study(40));
        DMatrix::from_fn(n, n, |_, _| C64::new(r.normal(), r.normal()))
    }

    #[test]
    fn upper_bound_equals_the_two_by_two_closed_form() {
        for seed in 0..20 {
            let mut m = random(2, seed);
            m[(0, 0)] = C64::new(0.0, 0.0);
            m[(1, 1)] = C64::new(0.0, 0.0);
            let exact = mu_2x2_zero_diagonal(&m);
            let (up, _) = mu_upper(&m);
            assert!((up - exact).abs() < 1e-9 * exact, "seed {seed}: {up} vs {exact}");
            let lo = mu_lower(&m, 4);
            assert!((lo - exact).abs() < 1e-9 * exact, "seed {seed}: lower {lo} vs {exact}");
        }
        // one-way interaction: µ = 0, and the bound goes there
        let tri = DMatrix::from_row_slice(
            2,
            2,
            &[C64::new(0.0, 0.0), C64::new(3.0, 1.0), C64::new(0.0, 0.0), C64::new(0.0, 0.0)],
        );
        assert!(mu_upper(&tri).0 < 1e-20);
    }

    #[test]
    fn bounds_bracket_brute_force_mu_on_random_three_by_three() {
        // brute force: µ = max ρ(M U) over U = diag(1, e^{jφ₂}, e^{jφ₃}) on a 240 × 240 grid,
        // refined by a local search around the best grid point
        for seed in 0..6 {
            let m = random(3, 100 + seed);
            let b = mu_bounds(&m);
            let grid = 240;
            let mut best = (0.0, 0.0, 0.0);
            for i in 0..grid {
                for j in 0..grid {
                    let (p2, p3) = (
                        std::f64::consts::TAU * i as f64 / grid as f64,
                        std::f64::consts::TAU * j as f64 / grid as f64,
                    );
                    let u = [C64::new(1.0, 0.0), C64::from_polar(1.0, p2), C64::from_polar(1.0, p3)];
                    let r = rho_with_phases(&m, &u);
                    if r > best.0 {
                        best = (r, p2, p3);
                    }
                }
            }
            let refined = -nelder_mead(
                |p| {
                    -rho_with_phases(
                        &m,
                        &[C64::new(1.0, 0.0), C64::from_polar(1.0, p[0]), C64::from_polar(1.0, p[1])],
                    )
                },
                &[best.1, best.2],
                0.01,
                (1e-15, 1e-12),
                4000,
            )
            .f;
            let mu = refined.max(best.0);
            assert!(b.lower <= mu * (1.0 + 1e-9), "seed {seed}: lower {} > µ {mu}", b.lower);
            assert!(b.upper >= mu * (1.0 - 1e-9), "seed {seed}: upper {} < µ {mu}", b.upper);
            // three complex scalar blocks: the upper bound is µ (Doyle 1982), and the power
            // iteration finds it
            assert!((b.upper - mu).abs() < 1e-6 * mu, "seed {seed}: upper {} vs µ {mu}", b.upper);
            assert!((b.lower - mu).abs() < 1e-6 * mu, "seed {seed}: lower {} vs µ {mu}", b.lower);
        }
    }
}
