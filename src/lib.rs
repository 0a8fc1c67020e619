//! # frfkit — frequency-domain system identification and control design
//!
//! The library holds every computation; the `frfkit` binary (`src/cli/`) only parses
//! arguments, calls into this crate and writes files. Nothing here prints or exits.
//!
//! ## Conventions (they hold in every module and every file format)
//!
//! * **DFT scaling.** The discrete Fourier transform of one period of `N` samples is
//!   `U(k) = 1/√N · Σ_{n=0}^{N-1} u(n) e^{-j2πnk/N}` (thesis eq. 3.1) and its inverse carries the
//!   same `1/√N` (eq. 3.2). With this scaling Parseval reads `Σ|U(k)|² = Σ u(n)²`. A cosine
//!   `A cos(2πkn/N + φ)` has `U(k) = √N·A/2·e^{jφ}`.
//! * **One-sided spectra.** Only bins `0 ≤ k ≤ N/2` are stored; real signals are implied by
//!   conjugate symmetry. Line frequencies are `f_k = k·fs/N` in **Hz**; every frequency in a file
//!   is in Hz, angular frequency `ω = 2πf` appears only inside computations.
//! * **Phase sign.** `e^{+jωt}` time dependence: a cosine `cos(ωt + φ)` has phase `+φ`; a delay
//!   has negative phase. Phases in files are in radians unless the field name says `_deg`.
//! * **Array layout.** Responses are indexed `[output][input][frequency]` (MATLAB and
//!   python-control order), so `G[i][j][f]` is the transfer from input `j` to output `i`.
//! * **Domains.** Every model says whether it is continuous (`s = jω`) or discrete with sample
//!   time `dt` (`z = e^{jω·dt}`); see [`lti::Domain`].
//! * **Floats in files** are written in the shortest form that round-trips exactly (Rust's `{}`
//!   for `f64` in CSV, `ryu` through `serde_json` in JSON), so re-reading a file gives back the
//!   same bits and fixtures can be compared exactly.
//! * **Randomness** is always seeded and value-stable: ChaCha8 streams (see [`rng`]).
//!
//! Equation numbers `(3.28)` etc. refer to the MSc thesis that defines the workflow
//! (`shared/seed/000_2dd10872ac37ea24.txt`); other sources are cited where they are used.

pub mod compare;
pub mod control;
pub mod decouple;
pub mod error;
pub mod fit;
pub mod frf;
pub mod io;
pub mod loopshape;
pub mod lti;
pub mod numerics;
pub mod plot;
pub mod rng;
pub mod signal;
pub mod sim;
pub mod spectral;
pub mod stage;
#[cfg(test)]
mod testutil;
pub mod uncertainty;
pub mod variator;

pub use error::{Error, ErrorKind, Result};

/// Complex double, the scalar type of every frequency response.
pub type C64 = num_complex::Complex64;
