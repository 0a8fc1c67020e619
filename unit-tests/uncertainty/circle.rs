//! Unit tests of [`frfkit::uncertainty::circle`].

#![allow(unused_imports)]

pub(crate) use frfkit::C64;
pub use frfkit::uncertainty::circle::*;

mod tests {
    use super::*;
    use crate::rng::{SeededRng, Stream};

    /// Brute force: the smallest of all circles through two or three points that contain all.
    fn brute(p: &[C64]) -> f64 {
        let mut best = f64::INFINITY;
        let ok = |c: &Circle| p.iter().all(|&q| (q - c.center).norm() <= c.radius * (1.0 + 1e-9) + 1e-15);
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                let c = two(p[i], p[j]);
                if ok(&c) {
                    best = best.min(c.radius);
                }
                for k in j + 1..p.len() {
                    if let Some(c) = three(p[i], p[j], p[k])
                        && ok(&c)
                    {
                        best = best.min(c.radius);
                    }
                }
            }
        }
        best
    }

    #[test]
    fn welzl_equals_brute_force() {
        let mut r = SeededRng::new(1, Stream::Study(70));
        for n in [2usize, 3, 4, 7, 15, 30] {
            for _ in 0..40 {
                let p: Vec<C64> = (0..n).map(|_| C64::new(r.normal(), 3.0 * r.normal())).collect();
                let c = minimal_enclosing_circle(&p);
                let b = brute(&p);
                assert!((c.radius - b).abs() < 1e-9 * b.max(1.0), "n = {n}: {} vs {b}", c.radius);
                assert!(p.iter().all(|&q| (q - c.center).norm() <= c.radius * (1.0 + 1e-9)));
            }
        }
        // degenerate sets: one point, duplicates, collinear points
        let one = minimal_enclosing_circle(&[C64::new(2.0, 1.0)]);
        assert_eq!((one.center, one.radius), (C64::new(2.0, 1.0), 0.0));
        let line: Vec<C64> = (0..6).map(|k| C64::new(k as f64, 2.0 * k as f64)).collect();
        let c = minimal_enclosing_circle(&line);
        assert!((c.radius - 0.5 * (5f64.powi(2) + 10f64.powi(2)).sqrt()).abs() < 1e-12);
        let dup = minimal_enclosing_circle(&[C64::new(1.0, 1.0); 4]);
        assert_eq!(dup.radius, 0.0);
    }
}
