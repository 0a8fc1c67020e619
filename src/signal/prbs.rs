//! Maximum-length pseudo-random binary sequences (m-sequences), §3.4.4.
//!
//! A Fibonacci linear-feedback shift register of `n` bits whose feedback polynomial is
//! primitive over GF(2) runs through all `2^n − 1` non-zero states, so the ±A sequence has
//! period `2^n − 1`, `2^(n−1)` ones and a two-valued periodic autocorrelation
//! (`N·A²` at lag 0, `−A²` elsewhere) — Pintelon & Schoukens (2001), Godfrey (1993,
//! *Perturbation Signals for System Identification*). Each bit is held `clock_samples` samples
//! (clock period `Tc`). Taps from Xilinx application note XAPP052 (Alfke 1996); each is
//! checked primitive in the tests by polynomial arithmetic, and by running the register.

/// Tap positions (1-based, the highest is `n`) of a primitive polynomial of degree `n`.
pub fn taps(order: u32) -> Option<&'static [u32]> {
    const TAPS: [&[u32]; 31] = [
        &[2, 1],
        &[3, 2],
        &[4, 3],
        &[5, 3],
        &[6, 5],
        &[7, 6],
        &[8, 6, 5, 4],
        &[9, 5],
        &[10, 7],
        &[11, 9],
        &[12, 6, 4, 1],
        &[13, 4, 3, 1],
        &[14, 5, 3, 1],
        &[15, 14],
        &[16, 15, 13, 4],
        &[17, 14],
        &[18, 11],
        &[19, 6, 2, 1],
        &[20, 17],
        &[21, 19],
        &[22, 21],
        &[23, 18],
        &[24, 23, 22, 17],
        &[25, 22],
        &[26, 6, 2, 1],
        &[27, 5, 2, 1],
        &[28, 25],
        &[29, 27],
        &[30, 6, 4, 1],
        &[31, 28],
        &[32, 22, 2, 1],
    ];
    if (2..=32).contains(&order) { Some(TAPS[(order - 2) as usize]) } else { None }
}

/// The `2^n − 1` bits of one period of the m-sequence of order `n` (register starts all ones).
///
/// # Panics
/// For an order outside 2..=32 (no tap table).
pub fn m_sequence(order: u32) -> Vec<bool> {
    let taps = taps(order).expect("order in 2..=32");
    // taps [n, a, b, ...] stand for x^n + x^a + x^b + ... + 1, i.e. the recurrence
    // s[k+n] = s[k] ⊕ s[k+a] ⊕ s[k+b] ⊕ ..., with bit j of the state holding s[k+j]
    let mask: u64 = taps[1..].iter().fold(1, |m, &t| m | (1u64 << t));
    let len = (1u64 << order) - 1;
    let mut state: u64 = (1u64 << order) - 1;
    (0..len)
        .map(|_| {
            let out = state & 1 == 1;
            let fb = (state & mask).count_ones() as u64 & 1;
            state = (state >> 1) | (fb << (order - 1));
            out
        })
        .collect()
}

/// One period of the ±1 PRBS with each bit held `clock_samples` samples.
pub fn prbs(order: u32, clock_samples: usize) -> Vec<f64> {
    m_sequence(order)
        .into_iter()
        .flat_map(|b| std::iter::repeat_n(if b { 1.0 } else { -1.0 }, clock_samples))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Multiply polynomials over GF(2) modulo `p` (degree `n`, bit i = coefficient of x^i).
    fn mulmod(a: u64, b: u64, p: u64, n: u32) -> u64 {
        let mut r = 0u64;
        let mut a = a;
        let mut b = b;
        while b != 0 {
            if b & 1 == 1 {
                r ^= a;
            }
            b >>= 1;
            a <<= 1;
            if a >> n & 1 == 1 {
                a ^= p;
            }
        }
        r
    }

    fn powmod(mut e: u64, p: u64, n: u32) -> u64 {
        let mut base = 2u64; // x
        let mut r = 1u64;
        while e > 0 {
            if e & 1 == 1 {
                r = mulmod(r, base, p, n);
            }
            base = mulmod(base, base, p, n);
            e >>= 1;
        }
        r
    }

    fn prime_factors(mut m: u64) -> Vec<u64> {
        let mut f = Vec::new();
        let mut d = 2;
        while d * d <= m {
            if m.is_multiple_of(d) {
                f.push(d);
                while m.is_multiple_of(d) {
                    m /= d;
                }
            }
            d += 1;
        }
        if m > 1 {
            f.push(m);
        }
        f
    }

    #[test]
    fn every_tap_set_is_a_primitive_polynomial() {
        // p(x) = x^n + Σ x^t over the other taps + 1, the characteristic polynomial of the
        // register's recurrence. Primitive ⇔ the order of x modulo p is exactly 2^n − 1.
        for n in 2..=32u32 {
            let mut p: u64 = (1 << n) | 1;
            for &t in &taps(n).unwrap()[1..] {
                p |= 1 << t;
            }
            let ord = (1u64 << n) - 1;
            assert_eq!(powmod(ord, p, n), 1, "order {n}: x^(2^n-1) != 1");
            for q in prime_factors(ord) {
                assert_ne!(powmod(ord / q, p, n), 1, "order {n}: not primitive (factor {q})");
            }
        }
    }

    #[test]
    fn register_runs_through_full_period() {
        for n in 2..=20u32 {
            let s = m_sequence(n);
            let len = (1usize << n) - 1;
            assert_eq!(s.len(), len);
            assert_eq!(s.iter().filter(|&&b| b).count(), 1 << (n - 1), "order {n}");
            // the period is exactly 2^n − 1: no shorter period divides it
            for d in 1..len {
                if len.is_multiple_of(d) {
                    assert!((0..len).any(|i| s[i] != s[(i + d) % len]), "order {n}: period {d}");
                }
            }
        }
    }

    #[test]
    fn periodic_autocorrelation_is_two_valued() {
        for n in [5u32, 9, 11] {
            let u = prbs(n, 1);
            let len = u.len();
            for lag in 0..len {
                let r: f64 = (0..len).map(|i| u[i] * u[(i + lag) % len]).sum();
                let expect = if lag == 0 { len as f64 } else { -1.0 };
                assert_eq!(r, expect, "order {n} lag {lag}");
            }
        }
        let held = prbs(4, 3);
        assert_eq!(held.len(), 45);
        assert!(held.chunks(3).all(|c| c[0] == c[1] && c[1] == c[2]));
    }
}
