//! Unit tests of [`frfkit::signal`].

#![allow(unused_imports)]

pub use frfkit::signal::*;
pub(crate) mod lines;
pub(crate) mod metrics;
pub(crate) mod multisine;
pub(crate) mod prbs;
pub(crate) mod prms;
pub(crate) mod profile;
pub(crate) mod sweep;
