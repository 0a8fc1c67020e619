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
