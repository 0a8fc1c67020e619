//! Phase of complex sequences.

use crate::C64;

/// Phase in degrees, unwrapped along the sequence (jumps of more than 180° between neighbours
/// are taken as wraps) and shifted so the first value lies in (−180, 180].
pub fn unwrapped_phase_deg(values: &[C64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(values.len());
    let mut prev = 0.0;
    for (i, v) in values.iter().enumerate() {
        let mut p = v.arg().to_degrees();
        if i > 0 {
            while p - prev > 180.0 {
                p -= 360.0;
            }
            while p - prev <= -180.0 {
                p += 360.0;
            }
        }
        out.push(p);
        prev = p;
    }
    out
}
