//! The library's unit tests, in a test target of their own: `cargo test` compiles the
//! library once, for the binary, the examples and these tests alike. The module tree mirrors
//! `src/` (each module here sees its library twin's items and imports, as a `mod tests`
//! inside the library would).

#![allow(unused_imports, hidden_glob_reexports)]

pub use frfkit::*;
pub(crate) mod compare;
pub(crate) mod control;
pub(crate) mod decouple;
pub(crate) mod error;
pub(crate) mod fit;
pub(crate) mod frf;
pub(crate) mod fuzz;
pub(crate) mod io;
pub(crate) mod limits;
pub(crate) mod loopshape;
pub(crate) mod lti;
pub(crate) mod numerics;
pub(crate) mod plot;
pub(crate) mod rng;
pub(crate) mod signal;
pub(crate) mod sim;
pub(crate) mod spectral;
pub(crate) mod stage;
pub(crate) mod synth;
pub(crate) mod uncertainty;
pub(crate) mod variator;

pub(crate) mod testutil;
