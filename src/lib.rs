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
//! ## Library API: one call per stage
//!
//! Every subcommand is one library call: a request struct in, a report out, in the stage's
//! domain module, with the stage's file format beside it (`<module>/file.rs`). The CLI only
//! maps flags to the request, reads the inputs, calls, and writes the report's files.
//!
//! | subcommand | call | request → report |
//! | --- | --- | --- |
//! | `design-signal` | [`signal::design`] | [`signal::SignalSpec`] → [`signal::Signal`] (`frfkit/signal@1`) |
//! | `simulate` | [`sim::run`] | [`sim::SimRequest`] + plant + reference → [`sim::SimReport`] |
//! | `simulate --variator` | [`variator::simulate_experiment`] | [`variator::VariatorSimRequest`] → [`variator::VariatorSimReport`] |
//! | `estimate-frf` | [`frf::estimate`] | [`frf::EstimateRequest`] + experiment sources → [`frf::EstimateReport`] (`frfkit/frf@1`) |
//! | `fit` | [`fit::fit`] | [`fit::FitRequest`] + [`frf::Frf`] → [`fit::FitOutput`] (`frfkit/model@1`) |
//! | `realize` | [`fit::realization`] | [`fit::RealizationRequest`] + step or impulse record → [`fit::RealizationOutput`] (`frfkit/model@1`) |
//! | `model bode` / `model step` | [`frf::bode`] / [`sim::step`] | [`frf::BodeRequest`] / [`sim::StepRequest`] + [`lti::StateSpace`] |
//! | `decouple` | [`decouple::decouple`] | [`decouple::DecoupleRequest`] + FRFs → [`decouple::DecoupleReport`] (`frfkit/decoupling@1`) |
//! | `loopshape` | [`loopshape::design()`] then [`loopshape::analyse`] | [`loopshape::DesignRequest`] → [`control::Design`]; [`loopshape::AnalyseRequest`] + FRFs → [`loopshape::AnalyseReport`] (`frfkit/loopshape@1`) |
//! | `loopshape export` | [`loopshape::export()`] | [`loopshape::ExportRequest`] + [`control::AnyController`] → [`loopshape::ExportReport`] |
//! | `hinf` | [`synth::synthesize_on`] | [`synth::SynthRequest`] + [`lti::StateSpace`] (+ FRFs) → [`synth::SynthReport`] (`frfkit/model@1` with a [`synth::SynthesisFile`] block) |
//! | `uncertainty` | [`uncertainty::build`] / [`uncertainty::check`] | [`uncertainty::BuildRequest`] + FRFs → [`uncertainty::BuildReport`] (`frfkit/uncertainty@1`) |
//! | `variator-fit` | [`variator::kappa_from_equilibrium`], [`variator::fit_models`] | [`variator::VariatorFitRequest`] + FRFs → [`variator::VariatorFitReport`] |
//! | `compare` | [`compare::compare`] | two documents + [`compare::Tolerances`] → [`compare::Report`] |
//!
//! Reports carry their summary as [`stage::Notes`] (information and warnings, never printed
//! here), their headline numbers as [`stage::Values`] (`values()`, what `--json` prints) and
//! their SVG figures as strings; long stages report progress through a
//! [`stage::Progress`] callback. Errors are [`Error`] with an [`ErrorKind`] and, where one
//! applies, the request field at fault ([`Error::field`]). [`io`] sits at the bottom: the
//! envelope, the file formats, the experiment readers (CSV, MCAP, MDF4, MAT, UFF) and atomic
//! output; it imports no domain module. The library compiles without the command-line crates
//! (`default-features = false`: the `cli` feature gates them).
//! The example `examples/workflow.rs` runs estimate → fit → loopshape in one process.
//!
//! Layers, bottom up (no module imports one above it, and no two import each other):
//! [`numerics`] and [`rng`]; [`io`] (formats and readers, `open_experiment` in a registry above
//! the readers); [`plot`], which draws curves, bands and loci from plain arrays and knows no
//! domain type; [`lti`] (models, block algebra, feedback); [`control`] (the one controller
//! notion, [`control::AnyController`], and the one per-line closed loop,
//! [`control::closed_loop()`], with the Nyquist count); then the stages. Each stage keeps its
//! figures in `<module>/figures.rs`, taking plain parameters rather than the stage's request.
//!
//! Equation numbers `(3.28)` etc. refer to the MSc thesis that defines the workflow: J. Elfring,
//! *System Identification and Multivariable Control of a Hydraulically Actuated Pushbelt CVT*,
//! MSc thesis, Eindhoven University of Technology, Department of Mechanical Engineering,
//! Control Systems Technology group, report DCT 2009.078, August 2009 (in this repository's
//! workspace as `shared/seed/000_2dd10872ac37ea24.txt`). Other sources are cited where they are
//! used.

#![warn(missing_docs, clippy::missing_errors_doc, clippy::missing_panics_doc)]

pub mod compare;
pub mod control;
pub mod decouple;
pub mod error;
pub mod fit;
pub mod frf;
#[doc(hidden)]
pub mod fuzz;
pub mod io;
pub mod limits;
pub mod loopshape;
pub mod lti;
pub mod numerics;
pub mod plot;
pub mod rng;
pub mod signal;
pub mod sim;
pub mod spectral;
pub mod stage;
pub mod synth;
pub mod uncertainty;
pub mod variator;

pub use error::{Error, ErrorKind, Result};

/// Complex double, the scalar type of every frequency response.
pub type C64 = num_complex::Complex64;
