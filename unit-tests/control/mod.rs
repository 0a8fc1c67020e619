//! Unit tests of [`frfkit::control`].

#![allow(unused_imports)]

pub use frfkit::control::*;
pub(crate) mod closed_loop;
pub(crate) mod controller;
pub(crate) mod design;
pub(crate) mod nyquist;
