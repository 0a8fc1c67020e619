//! Unit tests of [`frfkit::lti::file`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::io::envelope::Envelope;
pub(crate) use frfkit::io::model_file::{
    Coefficients, ModelDomain, ModelFile, StateSpaceFile, TransferFunctionFile,
};
pub use frfkit::lti::file::*;
pub(crate) use frfkit::lti::{Domain, Rational, StateSpace, TransferFunction, default_names};
pub(crate) use frfkit::numerics::linalg::to_rows;
pub(crate) use nalgebra::DMatrix;
pub(crate) use std::path::Path;

mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Model> {
        Model::from_file(&Envelope::<ModelFile>::parse(text.as_bytes())?.body)
    }

    #[test]
    fn model_forms_and_errors() {
        let tf = r#"{"schema": "frfkit/model@1", "domain": "continuous",
                     "transfer_function": {"num": [1], "den": [1, 5, 100]}}"#;
        let ss = parse(tf).unwrap().to_state_space().unwrap();
        assert_eq!(ss.n_states(), 2);
        let text = Envelope::new(ss.to_file(None), None).to_json().unwrap();
        assert_eq!(parse(&text).unwrap(), Model::StateSpace(ss));
        let bad = r#"{"schema": "frfkit/model@1", "domain": "discrete",
                      "state_space": {"a": [[1]], "b": [[1, 2]], "c": [[1]], "d": [[0]]}, "dt": 0.001}"#;
        assert!(
            parse(bad).unwrap_err().to_string().contains("state_space.b: row 1 has 2 entries, expected 1")
        );
        let nodt = r#"{"schema": "frfkit/model@1", "domain": "discrete",
                      "state_space": {"a": [], "b": [], "c": [[]], "d": [[2]]}}"#;
        assert!(parse(nodt).unwrap_err().to_string().contains("positive 'dt'"));
        let other = r#"{"schema": "frfkit/model@1", "domain": "sampled", "state_space": {"a": [], "b": [], "c": [[]], "d": [[2]]}}"#;
        let e = parse(other).unwrap_err().to_string();
        assert!(e.contains("unknown variant `sampled`, expected `continuous` or `discrete`"), "{e}");
    }

    #[test]
    fn both_representations_must_agree() {
        let tf = Rational::new(vec![1.0], vec![1.0, 5.0, 100.0]).unwrap();
        let ss = TransferFunction {
            elements: vec![vec![tf.clone()]],
            domain: Domain::Continuous,
            inputs: vec!["u".into()],
            outputs: vec!["y".into()],
        }
        .to_state_space()
        .unwrap();
        let mut file = ss.to_file(None);
        file.transfer_function = Some(tf.to_file());
        let text = Envelope::new(file.clone(), None).to_json().unwrap();
        assert_eq!(parse(&text).unwrap(), Model::StateSpace(ss.clone()));
        // a transfer function edited by 1e-4 no longer describes the state space
        file.transfer_function = Some(Rational::new(vec![1.0], vec![1.0, 5.0, 100.01]).unwrap().to_file());
        let err = Model::from_file(&file).unwrap_err().to_string();
        assert!(err.contains("describe different models"), "{err}");
        let none = r#"{"schema": "frfkit/model@1", "domain": "continuous"}"#;
        let err = parse(none).unwrap_err().to_string();
        assert!(err.contains("needs 'state_space' or 'transfer_function'"), "{err}");
    }
}
