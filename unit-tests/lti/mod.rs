//! Unit tests of [`frfkit::lti`].

#![allow(unused_imports)]

pub use frfkit::lti::*;
pub(crate) mod connect;
pub(crate) mod delayed;
pub(crate) mod discretize;
pub(crate) mod file;
pub(crate) mod freqresp;
pub(crate) mod norms;
pub(crate) mod poly;
pub(crate) mod reduce;
pub(crate) mod statespace;
pub(crate) mod transfer_function;
