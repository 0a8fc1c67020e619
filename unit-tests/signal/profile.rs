//! Unit tests of [`frfkit::signal::profile`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub(crate) use frfkit::signal::lines::show;
pub use frfkit::signal::profile::*;

mod tests {
    use super::*;

    #[test]
    fn profiles() {
        let f = [1.0, 2.0, 2.5, 10.0];
        assert_eq!(Profile::parse("gain:2=3").unwrap().amplitudes(&f).unwrap(), vec![1.0, 1.0, 3.0, 3.0]);
        assert_eq!(Profile::PropF.amplitudes(&f).unwrap(), f.to_vec());
        let t = Profile::Table(vec![(0.0, 1.0), (4.0, 3.0), (10.0, 3.0)]);
        assert_eq!(t.amplitudes(&f).unwrap(), vec![1.5, 2.0, 2.25, 3.0]);
        assert!(t.amplitudes(&[11.0]).is_err());
        assert!(Profile::parse("ramp").is_err());
        assert!(Profile::parse("gain:2=-1").is_err());
    }
}
