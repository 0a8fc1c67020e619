//! Controllers, below every stage that uses one: SISO controllers written in a block language
//! ([`controller`]: gain, integrator, PI, PID, poles, low-pass filters, lead, notch, general
//! transfer functions and delays, continuous or discretised) and the MIMO structure
//! `K = T_u · diag(C_i) · T_y` ([`mimo`]) with its discretisation and closing order ([`Design`],
//! in `frfkit/controller@1` files: [`mod@file`]) that loop shaping designs and uncertainty checks;
//! the discretised controller for a real-time target ([`discrete`], in
//! `frfkit/discrete-controller@2` files: [`discrete_file`]); any controller file frfkit reads
//! ([`any`]: a design, an exported controller or a full state-space model); and the one
//! closed loop per line that every stage analyses with (S, T, KS, SG: [`closed_loop()`]) and
//! its stability count ([`nyquist`]).

pub mod any;
pub mod closed_loop;
pub mod controller;
#[doc(hidden)]
pub mod design;
pub mod discrete;
pub mod discrete_file;
pub mod file;
pub mod mimo;
pub mod nyquist;

pub use any::{AnyController, ControllerKind};
pub use closed_loop::{ClosedLoop, closed_loop};
pub use controller::{Controller, Evaluation};
pub use design::Design;
pub use discrete::{DiscreteController, DiscreteLoop};
pub use discrete_file::{DiscreteControllerFile, DiscreteLoopFile};
pub use file::ControllerFile;
pub use mimo::MimoController;
