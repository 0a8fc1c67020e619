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

#[test]
fn csv_lines_without_breaks_and_huge_fields_are_refused_short_in_bounded_memory() {
    let mut t = Test::new();
    experiment(&mut t);
    t.write("x.json", "previous output");
    let est = |t: &mut Test, file: &str| {
        t.memory_limit_mb(512)
            .cmd(&format!("estimate-frf {file} --signal sig.json --inputs u --outputs y -o x.json"))
            .run()
    };
    // a 64 MB header line, and a 20 MB field after good rows
    t.write("h.csv", "t".repeat(64 << 20));
    let d = est(&mut t, "h.csv");
    assert_eq!(d.out.status.code(), Some(1), "{}", d.stderr());
    assert!(d.stderr().contains("h.csv: line 1 is longer than 1 MiB without a line break"), "{}", d.stderr());
    let text = std::fs::read_to_string(t.path("exp.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[10] = format!("0.18,1,{},2", "9".repeat(20 << 20));
    t.write("f.csv", lines.join("\n"));
    let d = est(&mut t, "f.csv");
    assert_eq!(d.out.status.code(), Some(1), "{}", d.stderr());
    assert!(d.stderr().contains("f.csv: line 11 is longer than 1 MiB"), "{}", d.stderr());
    // a 100 kB bad field is quoted clipped
    lines[10] = format!("0.18,1,{},2", "x".repeat(100_000));
    t.write("g.csv", lines.join("\n"));
    let d = est(&mut t, "g.csv");
    assert!(
        d.stderr().contains("g.csv: line 11, column 'u': 'xxx") && d.stderr().len() < 300,
        "{}",
        d.stderr()
    );
    assert_eq!(t.bytes("x.json"), b"previous output");
}

#[test]
fn unbounded_numbers_are_usage_errors_before_any_work() {
    let mut t = Test::new();
    experiment(&mut t);
    t.fixture("hydraulics/estimated-frf.json", "est.json");
    t.fixture("hydraulics/fitted-model.json", "m.json");
    let big = (1u64 << 40).to_string();
    let cases: Vec<(String, &str)> = vec![
        ("design-signal --fs 50 --period-samples 2147483648 --periods 4 --lines bins:1 -o s2".into(), "--period-samples"),
        (format!("design-signal --fs 50 --period-s 10 --periods {big} --lines 0.1:0.1:5 -o s2"), "--periods"),
        ("estimate-frf exp.csv --fs 50 --period-samples 2147483648 --lines bins:1 --inputs u --outputs y -o x.json".into(), "--period-samples"),
        (format!("estimate-frf exp.csv --fs 50 --method h1 --segment-samples {big} --inputs u --outputs y -o x.json"), "--segment-samples"),
        (format!("estimate-frf exp.csv --fs 50 --method h1 --segment-samples 100 --daniell {big} --inputs u --outputs y -o x.json"), "--daniell"),
        (format!("model bode plant.json --fmin 1 --fmax 10 --points {big} -o x.json"), "--points"),
        ("batch -j 0 exp.csv -- estimate-frf {} --signal sig.json --inputs u --outputs y -o {name}.x.json".into(), "--jobs"),
        ("batch -j 100000 exp.csv -- estimate-frf {} --signal sig.json --inputs u --outputs y -o {name}.x.json".into(), "--jobs"),
        ("estimate-frf exp.csv --signal sig.json --inputs u --outputs y --realisations 0 -o x.json".into(), "--realisations"),
    ];
    for (line, flag) in &cases {
        t.memory_limit_mb(1024).cmd(line).fails(2, &[flag], &["x.json", "s2.json"]);
    }
    // a million noise bins a side: only the P − 1 a 3-period record has are allocated
    t.memory_limit_mb(512)
        .cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y --noise-bins 1000000 -o nb.json")
        .success();
    // a step response of 1e9 s at 1 kHz
    t.args(&[
        "loopshape",
        "est.json",
        "--fs",
        "1000",
        "--loop",
        "1=6e3*pi(0.63)",
        "--loop",
        "2=6e3*pi(0.63)",
    ])
    .args(&["--model", "m.json", "--step-time", "1e9", "-o", "l.json"])
    .memory_limit_mb(1024)
    .fails(2, &["--step-time", "beyond the limit"], &["l.json"]);
    // lines the signal does not excite: refused, not G ≈ 1e14
    t.cmd("estimate-frf exp.csv --fs 50 --period-samples 500 --lines bins:60,70 --inputs u --outputs y --references r1 -o x.json")
        .fails(1, &["line 6 Hz: no reference excitation", "dB below the excitation's mean power per bin"], &["x.json"]);
}
