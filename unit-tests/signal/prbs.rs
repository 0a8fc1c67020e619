//! Unit tests of [`frfkit::signal::prbs`].

#![allow(unused_imports)]

pub use frfkit::signal::prbs::*;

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
