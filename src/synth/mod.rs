//! Controller synthesis (thesis §5.3): H∞ control of a generalised plant ([`hinf`]), the
//! generalised plants of the mixed-sensitivity and four-block problems ([`plant`]) and
//! Glover–McFarlane robust stabilisation ([`ncf`]), LQR and Kalman gains ([`lqr`]).

pub mod file;
pub mod hinf;
pub mod lqr;
pub mod ncf;
pub mod plant;
pub mod stage;

pub use file::{OnFrfFile, SynthesisFile};
pub use hinf::{HinfRequest, HinfSolution, hinfsyn};
pub use plant::{four_block, mixed_sensitivity};
pub use stage::{Problem, SynthReport, SynthRequest, synthesize, synthesize_on};
