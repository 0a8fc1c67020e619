//! Unit tests of [`frfkit::loopshape`].

#![allow(unused_imports)]

pub use frfkit::loopshape::*;
pub(crate) mod design;
pub(crate) mod export;
pub(crate) mod interp;
pub(crate) mod margins;
pub(crate) mod slc;
pub(crate) mod time;
