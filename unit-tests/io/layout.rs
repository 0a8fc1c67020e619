//! Unit tests of [`frfkit::io::layout`].

#![allow(unused_imports)]

pub(crate) use frfkit::error::{Error, Result};
pub use frfkit::io::layout::*;

mod tests {
    use super::*;

    #[test]
    fn nest_and_flatten_are_inverse_and_shapes_are_checked() {
        let flat: Vec<usize> = (0..12).collect();
        let n = nest(&flat, 2, 3, 2);
        assert_eq!(n[1][2], vec![10, 11]);
        assert_eq!(n[0][1], vec![2, 3]);
        assert_eq!(flatten("x", &n, 2, 3, 2).unwrap(), flat);
        assert!(flatten("x", &n, 3, 2, 2).unwrap_err().to_string().contains("'x' must have shape [3][2][2]"));
    }
}
