//! Fixture models for the unit tests, parsed exactly as the CLI parses the committed files.

use crate::io::envelope::Envelope;
use crate::io::model_file::ModelFile;
use crate::lti::StateSpace;

/// A model file's text as a state-space model.
pub fn fixture(text: &str) -> StateSpace {
    let f = Envelope::<ModelFile>::parse(text.as_bytes()).unwrap().body;
    crate::lti::Model::from_file(&f).unwrap().to_state_space().unwrap()
}

/// An FRF file's text as an FRF.
pub fn frf_fixture(text: &str) -> crate::frf::Frf {
    let f = Envelope::<crate::io::frf_file::FrfFile>::parse(text.as_bytes()).unwrap().body;
    crate::frf::Frf::from_file(&f).unwrap()
}

/// The §3.9.1 plant G(s) = 1/(s² + 5s + 100), ZOH at 50 Hz.
pub fn second_order() -> StateSpace {
    fixture(include_str!("../fixtures/second-order/plant.json")).c2d_zoh(0.02).unwrap()
}

/// The hydraulic nominal model, eqs. (4.11)–(4.12), fs = 1 kHz.
pub fn hydraulics() -> StateSpace {
    fixture(include_str!("../fixtures/hydraulics/plant.json"))
}

/// The fixture's diagonal PI `(P s + I)/s`, ZOH at 1 kHz.
pub fn hydraulic_pi() -> StateSpace {
    fixture(include_str!("../fixtures/hydraulics/controller.json")).c2d_zoh(0.001).unwrap()
}

/// The §3.9.1 plant, ZOH with sample time `dt`.
pub fn second_order_at(dt: f64) -> StateSpace {
    fixture(include_str!("../fixtures/second-order/plant.json")).c2d_zoh(dt).unwrap()
}

/// The scalar model `x⁺ = a x + b u` (or `ẋ = …`), `y = c x + d u`, named `u1` → `y1`.
pub fn scalar(a: f64, b: f64, c: f64, d: f64, domain: crate::lti::Domain) -> StateSpace {
    use crate::lti::default_names;
    use nalgebra::DMatrix;
    let m = |v: f64| DMatrix::from_element(1, 1, v);
    StateSpace::new(m(a), m(b), m(c), m(d), domain, default_names("u", 1), default_names("y", 1)).unwrap()
}
