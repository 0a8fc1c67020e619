//! Controllers, below every stage that uses one: SISO controllers written in a block language
//! ([`controller`]: gain, integrator, PI, PID, poles, low-pass filters, lead, notch, general
//! transfer functions and delays, continuous or discretised) and the MIMO structure
//! `K = T_u · diag(C_i) · T_y` ([`mimo`]) with its discretisation and closing order ([`Design`],
//! in `frfkit/controller@1` files: [`mod@file`]) that loop shaping designs and uncertainty checks.

pub mod controller;
mod design;
pub mod file;
pub mod mimo;
pub mod nyquist;

pub use controller::{Controller, Evaluation};
pub use design::Design;
pub use file::ControllerFile;
pub use mimo::MimoController;
