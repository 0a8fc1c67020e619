//! Unit tests of [`frfkit::frf::estimate`].

#![allow(unused_imports)]

pub use frfkit::frf::estimate::*;
pub(crate) mod detect;
