//! Unit tests of [`frfkit::numerics`].

#![allow(unused_imports)]

pub use frfkit::numerics::*;
pub(crate) mod complex;
pub(crate) mod linalg;
pub(crate) mod lyapunov;
pub(crate) mod optim;
pub(crate) mod riccati;
