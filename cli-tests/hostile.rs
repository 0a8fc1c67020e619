//! Hostile and damaged input (issue 19): every case gives a one-line error naming the file
//! with the documented exit code, within seconds and bounded memory, and leaves earlier
//! outputs byte-identical.

use crate::support::Test;

/// The MCAP magic.
const MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// A periodic experiment `exp.csv` (t, r1, u, y) of the second-order plant and its signal
/// `sig.json`.
fn experiment(t: &mut Test) {
    t.fixture("second-order/plant.json", "plant.json");
    t.cmd("design-signal --fs 50 --period-s 10 --periods 4 --lines 0.1:0.1:5 -o sig").success();
    t.cmd(
        "simulate --plant plant.json --reference sig.csv --signal sig.json --noise 0.005 --seed 1 -o exp.csv",
    )
    .success();
}

#[test]
fn mcap_lengths_beyond_the_file_are_refused_in_bounded_memory() {
    let mut t = Test::new();
    experiment(&mut t);
    t.write("x.json", "previous output");
    for len in [u64::MAX, 1 << 40, 1 << 31, 1 << 27] {
        let mut bytes = MAGIC.to_vec();
        bytes.push(0x01);
        bytes.extend_from_slice(&len.to_le_bytes());
        t.write("h.mcap", &bytes);
        t.memory_limit_mb(256)
            .cmd("estimate-frf h.mcap --signal sig.json --inputs a.u --outputs a.y -o x.json")
            .fails(1, &["h.mcap: truncated or corrupt MCAP", "more than the file can hold"], &[]);
    }
    assert_eq!(t.bytes("x.json"), b"previous output");
}
