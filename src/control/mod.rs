//! Controllers, below every stage that uses one: SISO controllers written in a block language
//! ([`controller`]: gain, integrator, PI, PID, poles, low-pass filters, lead, notch, general
//! transfer functions and delays, continuous or discretised) and the MIMO structure
//! `K = T_u · diag(C_i) · T_y` ([`mimo`]) that loop shaping designs and uncertainty checks.

pub mod controller;
pub mod mimo;

pub use controller::{Controller, Evaluation};
pub use mimo::MimoController;
