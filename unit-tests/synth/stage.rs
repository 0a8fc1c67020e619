//! Unit tests of [`frfkit::synth::stage`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::control::{Controller, closed_loop};
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::frf::Frf;
pub(crate) use frfkit::lti::reduce::balanced_truncation;
pub(crate) use frfkit::lti::{Domain, Method, StateSpace};
pub(crate) use frfkit::numerics::linalg::sigma_max;
pub(crate) use frfkit::stage::Notes;
pub(crate) use frfkit::synth::file::{OnFrfFile, SynthesisFile};
pub(crate) use frfkit::synth::hinf::{HinfRequest, hinfsyn};
pub(crate) use frfkit::synth::ncf::ncfsyn;
pub(crate) use frfkit::synth::plant::{four_block, mixed_sensitivity};
pub use frfkit::synth::stage::*;
pub(crate) use nalgebra::DMatrix;

mod tests {
    use super::*;
    use crate::frf::log_grid;

    fn request(problem: Problem) -> SynthRequest {
        SynthRequest { problem, tolerance: 1e-6, gamma_range: None, prewarp_hz: None, order: None }
    }

    #[test]
    fn the_criterion_on_frfs_of_the_model_reaches_the_design_norm_from_below() {
        // noise-free FRFs of the model itself on a dense grid: the criterion at the lines never
        // exceeds the closed loop's H∞ norm and comes within 1e-4 of it — for a discrete model
        // only if the weights are evaluated at the Tustin-warped frequencies the design used
        let g = StateSpace::read(std::path::Path::new("fixtures/hydraulics/plant.json")).unwrap();
        let mixed = Problem::MixedSensitivity {
            s: Some(vec!["tf(0.5, 43.98; 1, 0.04398)".into()]),
            ks: Some(vec!["0.05".into()]),
            t: Some(vec!["tf(0.0159, 0; 0.00159, 1)".into()]),
        };
        let four = Problem::FourBlock {
            wy: Some(vec!["lp1(20)".into()]),
            wu: Some(vec!["0.1".into()]),
            v1: None,
            v2: None,
        };
        for (problem, prewarp) in [(mixed.clone(), None), (mixed, Some(7.0)), (four, None)] {
            let req = SynthRequest { prewarp_hz: prewarp, ..request(problem) };
            let frf = crate::frf::Frf::from_model(&g, &log_grid(0.01, 499.0, 4000).unwrap()).unwrap();
            let rep = synthesize_on(&req, &g, &[(&frf, "model")]).unwrap();
            let (peak, f) = rep.on_frfs[0];
            assert!(peak <= rep.achieved * (1.0 + 1e-9), "{peak} > {} at {f} Hz", rep.achieved);
            assert!(
                peak >= rep.achieved * (1.0 - 1e-4),
                "{:?} {prewarp:?}: {peak} vs {} at {f} Hz",
                req.problem,
                rep.achieved
            );
        }
    }
}
