//! Unit tests of [`frfkit::synth`].

#![allow(unused_imports)]

pub use frfkit::synth::*;
pub(crate) mod hinf;
pub(crate) mod lqr;
pub(crate) mod stage;
