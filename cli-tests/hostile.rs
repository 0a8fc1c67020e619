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
            .fails(1, &["h.mcap: truncated or corrupt MCAP", "more than the file holds"], &[]);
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
    // the same header line gzip'd (64 KB on disk): met after 1 MiB of inflating, not read whole
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    std::io::Write::write_all(&mut gz, "t".repeat(64 << 20).as_bytes()).unwrap();
    t.write("h.csv.gz", gz.finish().unwrap());
    let d = est(&mut t, "h.csv.gz");
    assert_eq!(d.out.status.code(), Some(1), "{}", d.stderr());
    assert!(
        d.stderr().contains("h.csv.gz: line 1 is longer than 1 MiB without a line break"),
        "{}",
        d.stderr()
    );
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
fn hinf_refuses_a_plant_beyond_its_order_limit_before_any_work() {
    // 1001 states (a diagonal A): refused in the request check, not after minutes of Riccati
    let mut t = Test::new();
    let n = 1001;
    let row = |i: usize| {
        format!("[{}]", (0..n).map(|j| if i == j { "-1" } else { "0" }).collect::<Vec<_>>().join(","))
    };
    let a = (0..n).map(row).collect::<Vec<_>>().join(",");
    let col = (0..n).map(|_| "[1]").collect::<Vec<_>>().join(",");
    let c = (0..n).map(|_| "1").collect::<Vec<_>>().join(",");
    t.write(
        "big.json",
        format!(r#"{{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y"], "state_space": {{"a": [{a}], "b": [{col}], "c": [[{c}]], "d": [[0]]}}}}"#),
    );
    t.cmd("hinf big.json --ws tf(0.5,1;1,0.01) --wks 0.1 -o k.json").fails(
        2,
        &["big.json", "1001 states", "limit of 1000"],
        &["k.json"],
    );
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
        // counts beyond usize: refused, not wrapped to nothing (found by fuzzing)
        ("model step plant.json --t-end 1e300 --fs 1e10 -o x.json".into(), "--t-end"),
        ("design-signal --fs 50 --period-s 10 --lines 1:15e77 -o s2".into(), "--lines"),
        // margin intervals and the degree of a weight or controller: refused before the work
        ("loopshape est.json --fs 1000 --loop 1=6e3*pi(0.63) --intervals 10000000 -o x.json".into(), "--intervals"),
        (format!("hinf m.json --ws {} --wks 0.1 -o x.json", ["lp1(10)"; 201].join("*")), "degree beyond the limit of 200"),
        (format!("loopshape est.json --loop 1={} -o x.json", ["lp1(10)"; 201].join("*")), "degree beyond the limit of 200"),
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

#[test]
fn an_output_set_is_all_or_nothing_and_never_replaces_an_input() {
    let mut t = Test::new();
    experiment(&mut t);
    let est = "estimate-frf exp.csv --signal sig.json --inputs u --outputs y";
    t.write("out.json", "previous").write("sub/keep", "x");
    // a report path that is a directory: refused before out.json is replaced
    t.cmd(&format!("{est} -o out.json --report sub")).fails(2, &["sub: is a directory"], &[]);
    // the same file under two names
    t.cmd(&format!("{est} -o out.json --report ./out.json")).fails(2, &["would write this file twice"], &[]);
    assert_eq!(t.bytes("out.json"), b"previous");
    // an output that is an input of the run
    let exp = t.bytes("exp.csv");
    t.cmd(&format!("{est} -o exp.csv")).fails(2, &["exp.csv: is also an input of this run"], &[]);
    t.cmd(&format!("{est} -o sig.json")).fails(2, &["sig.json: is also an input of this run"], &[]);
    t.write("p.csv", "freq_hz,amplitude\n0.5,1\n20,0.1\n");
    t.cmd("design-signal --fs 50 --period-s 10 --lines 1:5 --profile-csv p.csv -o p").fails(
        2,
        &["p.csv: is also an input of this run"],
        &[],
    );
    assert_eq!(t.bytes("exp.csv"), exp);
    // a symlink as the output is written through: its target replaced, the link kept
    std::os::unix::fs::symlink("out.json", t.path("link.json")).unwrap();
    t.cmd(&format!("{est} -o link.json")).success();
    assert!(t.json("out.json")["schema"] == "frfkit/frf@1");
    assert!(std::fs::symlink_metadata(t.path("link.json")).unwrap().file_type().is_symlink());
    // batch jobs that would write one file: refused before any job runs
    std::fs::copy(t.path("exp.csv"), t.path("exp2.csv")).unwrap();
    t.cmd("batch exp.csv exp2.csv -- estimate-frf {} --signal sig.json --inputs u --outputs y -o same.json")
        .fails(
            2,
            &["batch: the jobs of exp.csv and exp2.csv would both write same.json", "{name}"],
            &["same.json"],
        );
}

#[test]
fn standard_output_closed_is_an_error_not_a_success() {
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf.json", "est.json");
    let bin = env!("CARGO_BIN_EXE_frfkit");
    let out = std::process::Command::new("sh")
        .args(["-c", "exec \"$0\" fit est.json --order 2 -o - >&-", bin])
        .current_dir(t.path(""))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("<stdout>") && !err.contains("wrote standard output"), "{err}");
}

#[test]
fn sigterm_leaves_no_temporary_file_and_the_previous_output_intact() {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "plant.json");
    t.cmd("design-signal --fs 1000 --period-s 100 --periods 40 --lines 1:100 -o long").success();
    t.write("sim.csv.gz", "previous");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_frfkit"))
        .args([
            "simulate",
            "--plant",
            "plant.json",
            "--reference",
            "long.csv",
            "--noise",
            "0.01",
            "-o",
            "sim.csv.gz",
        ])
        .current_dir(t.path(""))
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let temporary = |dir: &std::path::Path| {
        std::fs::read_dir(dir)
            .unwrap()
            .any(|e| e.unwrap().file_name().to_string_lossy().contains(".frfkit-tmp-"))
    };
    let start = std::time::Instant::now();
    while !temporary(&t.path("")) {
        assert!(start.elapsed().as_secs() < 120, "no temporary file appeared");
        assert!(child.try_wait().unwrap().is_none(), "simulate ended before it was interrupted");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let kill = std::process::Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(128 + 15), "{status:?}");
    assert!(!temporary(&t.path("")), "a temporary file was left");
    assert_eq!(t.bytes("sim.csv.gz"), b"previous");
}

/// Reads `fixture` as JSON, applies `f` and writes the result as `name`.
fn edited(t: &mut Test, fixture: &str, name: &str, f: &dyn Fn(&mut serde_json::Value)) {
    let text = std::fs::read_to_string(crate::support::repo().join("fixtures").join(fixture)).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    f(&mut v);
    t.write(name, v.to_string());
}

#[test]
fn file_fields_out_of_range_are_data_errors_naming_the_file() {
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf.json", "est.json");
    t.fixture("hydraulics/controller-slc.json", "k.json");
    t.fixture("hydraulics/uncertainty.json", "unc.json");
    t.write("x.json", "previous output");
    // an FRF with dof −3 or a coherence of 2
    edited(&mut t, "second-order/estimated-frf.json", "dof.json", &|v| v["dof"] = serde_json::json!(-3.0));
    edited(&mut t, "second-order/estimated-frf.json", "coh.json", &|v| {
        v["coherence"][0][0][3] = serde_json::json!(2.0)
    });
    t.cmd("fit dof.json --order 2 -o x.json").fails(1, &["dof.json", "dof must be a positive", "-3"], &[]);
    t.cmd("fit coh.json --order 2 -o x.json").fails(1, &["coh.json", "coherence", "2"], &[]);
    // a negative uncertainty radius
    edited(&mut t, "hydraulics/uncertainty.json", "neg.json", &|v| {
        v["elementwise_radius"][0][0][0] = serde_json::json!(-0.1)
    });
    t.cmd("uncertainty check unc.json --controller k.json -o rs.json").success();
    t.cmd("uncertainty check neg.json --controller k.json -o x.json").fails(
        1,
        &["neg.json", "elementwise_radius must be finite and non-negative, found -0.1"],
        &[],
    );
    // an unstable weight pole
    edited(&mut t, "hydraulics/uncertainty.json", "unstable.json", &|v| {
        v["weight"]["weight"]["poles_hz"][0] = serde_json::json!(-5.0)
    });
    t.cmd("uncertainty check unstable.json --controller k.json -o x.json").fails(
        1,
        &["unstable.json", "weight.poles_hz must be positive", "-5"],
        &[],
    );
    // an empty transfer-function numerator
    edited(&mut t, "second-order/plant.json", "empty.json", &|v| {
        v["transfer_function"]["num"] = serde_json::json!([])
    });
    t.cmd("model bode empty.json --fmin 1 --fmax 10 -o x.json").fails(
        1,
        &["empty.json", "numerator has no coefficient"],
        &[],
    );
    // a bad expression inside a controller file is the file's fault: exit 1, not 2
    edited(&mut t, "hydraulics/controller-slc.json", "badk.json", &|v| {
        v["loops"][0]["expr"] = serde_json::json!("5e3*pole(")
    });
    t.cmd("loopshape est.json --controller badk.json -o x.json").fails(1, &["badk.json", "loop 1"], &[]);
    // a duplicate key, refused by every reader, compare included
    let text = std::fs::read_to_string(t.path("est.json")).unwrap();
    t.write("dup.json", text.replacen("{", "{\"dof\": 1, \"dof\": 2,", 1));
    t.cmd("compare dup.json est.json").fails(1, &["dup.json", "duplicate"], &[]);
    t.cmd("fit dup.json --order 2 -o x.json").fails(1, &["dup.json", "duplicate"], &[]);
    assert_eq!(t.bytes("x.json"), b"previous output");
}

#[test]
fn a_newline_inside_an_option_value_stays_one_error_line() {
    // found by fuzzing the expression parsers: the value was echoed with its newline
    let mut t = Test::new();
    t.args(&["design-signal", "--fs", "50", "--period-s", "10", "--lines", "1,\n2x", "-o", "s"]).fails(
        2,
        &["\\n2x", "(--lines)"],
        &["s.json"],
    );
}

#[test]
fn readers_are_strict_where_the_format_allows() {
    // issue 37: a binary UFF 58b with 1–4 bytes deleted from its data block read with exit 0
    // and values like 7.8e174 (the block's end was not checked exactly); an MDF time master
    // with a bit count of 0 was taken as absent and the timing check skipped; an FRF table cut
    // inside a value (21 of 23 lines lost) was accepted
    let mut t = Test::new();
    t.fixture("uff/frf-binary.uff", "b.uff");
    t.write("x.json", "previous output");
    let bytes = t.bytes("b.uff");
    let data = bytes.windows(7).position(|w| w == b"    58b").unwrap();
    // the data block starts after the 58b line and its 11 header lines
    let mut start = data;
    for _ in 0..12 {
        start += bytes[start..].iter().position(|&b| b == b'\n').unwrap() + 1;
    }
    for cut in 1..=4 {
        for at in [start, start + 100, start + 333, start + 600] {
            let mut b = bytes.clone();
            b.drain(at..at + cut);
            t.write("cut.uff", &b);
            t.cmd("fit cut.uff --order 2 -o x.json").fails(
                1,
                &["cut.uff: line", "are not followed by '-1'"],
                &[],
            );
        }
    }
    assert_eq!(t.bytes("x.json"), b"previous output");
    // an FRF table cut inside a value
    t.fixture("second-order/estimated-frf.json", "g.json");
    t.cmd("convert g.json -o g.csv").success();
    let table = t.read_string("g.csv");
    let cut = table.len() - table.lines().last().unwrap().len() / 2 - 1;
    t.write("cut.csv", &table[..cut]);
    let lines = table[..cut].lines().count();
    t.cmd("fit cut.csv --order 2 -o x.json").fails(
        1,
        &[&format!("cut.csv: line {lines} does not end with a line break: a truncated file?")],
        &[],
    );
    // an MDF time master of 0 bits
    t.fixture("second-order/signal.json", "sig.json");
    t.fixture("mdf/second-order.mf4", "m.mf4");
    let mut m = t.bytes("m.mf4");
    let mut patched = 0;
    let mut i = 0;
    while let Some(p) = m[i..].windows(4).position(|w| w == b"##CN") {
        let at = i + p;
        let links = u64::from_le_bytes(m[at + 16..at + 24].try_into().unwrap()) as usize;
        let data = at + 24 + 8 * links;
        if m[data] == 2 {
            m[data + 8..data + 12].copy_from_slice(&0u32.to_le_bytes());
            patched += 1;
        }
        i = at + 4;
    }
    assert_eq!(patched, 1, "one master channel");
    t.write("m0.mf4", &m);
    t.cmd("estimate-frf m0.mf4 --signal sig.json --inputs u --outputs y -o x.json").fails(
        1,
        &["m0.mf4", "its time master channel 'time' cannot be read (a float of 0 bits"],
        &[],
    );
    t.cmd("estimate-frf m.mf4 --signal sig.json --inputs u --outputs y -o y.json").success();
}
