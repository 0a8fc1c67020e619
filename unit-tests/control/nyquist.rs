//! Unit tests of [`frfkit::control::nyquist`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::control::nyquist::*;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use nalgebra::DMatrix;
pub(crate) use serde::{Deserialize, Serialize};

mod tests {
    use super::*;
    use crate::lti::{DelayedSs, Domain, StateSpace, default_names};
    use crate::rng::{SeededRng, Stream};

    #[test]
    fn the_sampled_count_agrees_with_the_closed_loop_eigenvalues() {
        // random 2×2 plants (some unstable) with delayed controllers (some unstable, some with
        // integrators): Z from the count equals the number of closed-loop eigenvalues outside
        // the unit circle of the shift-register realisation (an independent computation)
        let dt = 0.01;
        let (mut checked, mut unstable) = (0, 0);
        for seed in 0..40u64 {
            let mut rng = SeededRng::new(seed, Stream::Study(7));
            let mut g = |r, c, s: f64| DMatrix::from_fn(r, c, |_, _| s * rng.normal());
            let a = {
                let a0 = g(3, 3, 1.0);
                let r = 0.7 + 0.5 * (seed % 3) as f64 / 2.0; // spectral norm bound 0.7 … 1.2
                &a0 * (r / a0.norm())
            };
            let plant = StateSpace::new(
                a,
                g(3, 2, 1.0),
                g(2, 3, 1.0),
                DMatrix::zeros(2, 2),
                Domain::Discrete { dt },
                default_names("u", 2),
                default_names("y", 2),
            )
            .unwrap();
            let mut ka = g(2, 2, 0.5);
            if seed % 4 == 0 {
                ka = DMatrix::identity(2, 2); // two integrators
            }
            let rational = StateSpace::new(
                ka,
                g(2, 2, 0.3),
                g(2, 2, 0.3),
                g(2, 2, 0.2),
                Domain::Discrete { dt },
                default_names("e", 2),
                default_names("c", 2),
            )
            .unwrap();
            let k = DelayedSs::new(
                rational,
                vec![(seed % 5) as usize, 3 + (seed % 7) as usize],
                g(2, 2, 1.0),
                default_names("u", 2),
            )
            .unwrap();
            let Ok(v) = discrete_loop_verdict(&plant, &k) else { continue };
            if v.verdict == Verdict::Inconclusive {
                continue;
            }
            let cl = plant.feedback(&k.to_dense().unwrap()).unwrap();
            let outside = cl.poles().iter().filter(|q| q.norm() > 1.0 + 1e-9).count() as i64;
            // a closed-loop pole at z = 1 (integrators) is not outside
            assert_eq!(v.closed_loop_unstable, outside, "seed {seed}: {v:?}");
            checked += 1;
            unstable += usize::from(outside > 0);
        }
        assert!(
            checked >= 30 && unstable >= 5 && unstable + 5 <= checked,
            "{checked} checked, {unstable} unstable"
        );
    }
}
