//! The minimal enclosing circle of points in the complex plane (Welzl 1991, "Smallest enclosing
//! disks (balls and ellipsoids)", LNCS 555; the iterative move-to-front form), exact up to
//! rounding: the circle through two or three of the points.

use crate::C64;

/// A circle `|z − center| ≤ radius`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Circle {
    /// Center.
    pub center: C64,
    /// Radius.
    pub radius: f64,
}

impl Circle {
    fn contains(&self, p: C64) -> bool {
        (p - self.center).norm() <= self.radius * (1.0 + 1e-12) + 1e-300
    }
}

#[doc(hidden)]
pub fn two(a: C64, b: C64) -> Circle {
    let c = (a + b) * 0.5;
    Circle { center: c, radius: (a - c).norm().max((b - c).norm()) }
}

/// Circumcircle of three points; `None` when (nearly) collinear.
#[doc(hidden)]
pub fn three(a: C64, b: C64, c: C64) -> Option<Circle> {
    let (bx, by) = (b.re - a.re, b.im - a.im);
    let (cx, cy) = (c.re - a.re, c.im - a.im);
    let d = 2.0 * (bx * cy - by * cx);
    let scale = (bx * bx + by * by).max(cx * cx + cy * cy);
    if d.abs() <= 1e-14 * scale {
        return None;
    }
    let (b2, c2) = (bx * bx + by * by, cx * cx + cy * cy);
    let ux = (cy * b2 - by * c2) / d;
    let uy = (bx * c2 - cx * b2) / d;
    let center = C64::new(a.re + ux, a.im + uy);
    let r = [(a - center).norm(), (b - center).norm(), (c - center).norm()].into_iter().fold(0.0, f64::max);
    Some(Circle { center, radius: r })
}

/// The smallest circle containing every point (an empty set gives radius 0 at the origin).
///
/// Deterministic: the points are processed in the given order (Welzl's expected-linear bound
/// needs a random order; for the tens of FRFs per line here the quadratic worst case is
/// irrelevant).
///
/// # Panics
/// Never: the indices stay within `points`.
pub fn minimal_enclosing_circle(points: &[C64]) -> Circle {
    let Some(&first) = points.first() else { return Circle { center: C64::new(0.0, 0.0), radius: 0.0 } };
    let mut c = Circle { center: first, radius: 0.0 };
    for i in 1..points.len() {
        if c.contains(points[i]) {
            continue;
        }
        // points[i] is on the boundary of the circle of points[..=i]
        c = Circle { center: points[i], radius: 0.0 };
        for j in 0..i {
            if c.contains(points[j]) {
                continue;
            }
            // points[i] and points[j] on the boundary
            c = two(points[i], points[j]);
            for k in 0..j {
                if c.contains(points[k]) {
                    continue;
                }
                c = three(points[i], points[j], points[k]).unwrap_or_else(|| {
                    // collinear: the two farthest apart span the circle
                    let cands =
                        [two(points[i], points[j]), two(points[i], points[k]), two(points[j], points[k])];
                    cands.into_iter().max_by(|a, b| a.radius.total_cmp(&b.radius)).expect("three")
                });
            }
        }
    }
    c
}
