//! Unit tests of [`frfkit::fit::figures`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub(crate) use frfkit::error::Result;
pub use frfkit::fit::figures::*;
pub(crate) use frfkit::fit::kung::Realization;
pub(crate) use frfkit::fit::{Fit, FitOptions, residual};
pub(crate) use frfkit::frf::{Frf, log_grid};
pub(crate) use frfkit::lti::Domain;
pub(crate) use frfkit::plot::bode::{Series, Style, bode_with_residual_svg};
pub(crate) use frfkit::plot::xy::{Curve, line_svg};

mod tests {
    use super::unfitted;

    #[test]
    fn the_unfitted_shading_splits_between_lines() {
        let f = [0.1, 0.2, 0.4, 0.8, 1.6];
        // --band 0.2:0.8 as fit() turns it into weights
        let w = [(0.0, 0.2 * (1.0 - 1e-12), 0.0), (0.8 * (1.0 + 1e-12), f64::INFINITY, 0.0)];
        let s = unfitted(&f, &w);
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].0, 0.0);
        assert!((s[0].1 - (0.02f64).sqrt()).abs() < 1e-15);
        assert!((s[1].0 - (1.28f64).sqrt()).abs() < 1e-15 && s[1].1 == f64::INFINITY);
        assert!(unfitted(&f, &[]).is_empty());
    }
}
