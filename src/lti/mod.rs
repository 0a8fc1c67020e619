//! Linear time-invariant models: state space ([`StateSpace`]) and transfer-function matrices
//! ([`TransferFunction`]), each with an explicit [`Domain`]; frequency-response evaluation,
//! poles, discretisation and its inverse ([`Method`]), impulse and step responses.
//!
//! As in python-control, the two representations are separate types; a transfer function is
//! converted to state space ([`TransferFunction::to_state_space`]) for simulation.

#[doc(hidden)]
pub mod connect;
pub mod delayed;
#[doc(hidden)]
pub mod discretize;
#[doc(hidden)]
pub mod file;
pub mod freqresp;
pub mod norms;
pub mod poly;
pub mod reduce;
#[doc(hidden)]
pub mod statespace;
#[doc(hidden)]
pub mod transfer_function;

pub use connect::Blocks;
pub use delayed::{DelayedRun, DelayedSs};
pub use discretize::{Method, MethodKind, logm};
pub use file::Model;
pub use statespace::StateSpace;
pub use transfer_function::{Rational, TransferFunction};

use crate::C64;

/// Where a model lives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Domain {
    /// Continuous time, evaluated at `s = j2πf`.
    Continuous,
    /// Discrete time with sample time `dt` seconds, evaluated at `z = e^{j2πf·dt}`.
    Discrete {
        /// Sample time in seconds.
        dt: f64,
    },
}

impl Domain {
    /// The complex point at which a model of this domain is evaluated for frequency `f_hz`.
    pub fn point(&self, f_hz: f64) -> C64 {
        let w = std::f64::consts::TAU * f_hz;
        match *self {
            Domain::Continuous => C64::new(0.0, w),
            Domain::Discrete { dt } => C64::from_polar(1.0, w * dt),
        }
    }
    /// Sample time, if discrete.
    pub fn dt(&self) -> Option<f64> {
        match *self {
            Domain::Continuous => None,
            Domain::Discrete { dt } => Some(dt),
        }
    }
}

/// Default signal names `prefix1..prefixN`.
pub fn default_names(prefix: &str, n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("{prefix}{i}")).collect()
}
