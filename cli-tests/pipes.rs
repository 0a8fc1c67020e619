//! Stages piped through standard input and output (`-`): the same results as through files.

use crate::support::{Test, nums};

#[test]
fn three_stages_pipe_through_stdin_and_stdout() {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "plant.json");
    t.cmd("design-signal --fs 50 --period-s 10 --periods 4 --lines 0.1:0.1:5 -o sig").success();
    t.cmd(
        "simulate --plant plant.json --reference sig.csv --signal sig.json --noise 0.005 --seed 1 -o exp.csv",
    )
    .success();
    // through files
    t.cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y -o g.json").success();
    t.cmd("fit g.json --order 2 --domain discrete --fs 50 -o m.json").success();
    t.cmd("model bode m.json --lines-of g.json -o b.json").success();
    // through a pipe: estimate-frf → fit → model bode
    let bin = env!("CARGO_BIN_EXE_frfkit");
    let out = std::process::Command::new("bash")
        .arg("-c")
        .arg(format!(
            "set -o pipefail; '{bin}' estimate-frf exp.csv --signal sig.json --inputs u --outputs y -o - \
             | '{bin}' fit - --order 2 --domain discrete --fs 50 -o - \
             | '{bin}' model bode - --lines-of g.json -o -"
        ))
        .current_dir(t.path(""))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    t.write("piped.json", &out.stdout);
    // the piped result is the file result; only the provenance (inputs named `-`) differs
    t.cmd("compare b.json piped.json --rtol 0").success();
    let piped: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(piped["provenance"]["inputs"][0]["file"], "-");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("wrote standard output"), "{stderr}");
    // nothing but the JSON on stdout, and a bad document on stdin is one clear error
    let bad = std::process::Command::new("bash")
        .arg("-c")
        .arg(format!("echo '{{\"schema\": \"frfkit/model@1\"}}' | '{bin}' fit - --order 2 -o x.json"))
        .current_dir(t.path(""))
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(1));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("-: expected schema frfkit/frf@1"), "{err}");
    assert!(!t.path("x.json").exists());
}

#[test]
fn strict_turns_warnings_into_failures_and_quiet_silences_summaries() {
    let mut t = Test::new();
    for f in ["closed-loop-identity-d1.csv.gz", "closed-loop-identity-d2.csv.gz", "signal-identity.json"] {
        t.fixture(&format!("hydraulics/{f}"), f);
    }
    let direct = "estimate-frf closed-loop-identity-d1.csv.gz closed-loop-identity-d2.csv.gz --signal signal-identity.json \
                  --inputs up,us --outputs pp,ps --method direct --transient-periods 0";
    // the direct method on closed-loop data warns (biased) ...
    let d = t.cmd(direct).args(&["-o", "g.json"]).success();
    assert!(d.stderr().contains("frfkit: warning: closed-loop data"), "{}", d.stderr());
    // ... which --strict turns into exit 1 with nothing written
    t.cmd(direct).args(&["-o", "g2.json", "--strict"]).fails(
        1,
        &["--strict: 1 warning(s)", "closed-loop data"],
        &["g2.json"],
    );
    t.cmd("--strict").cmd(direct).args(&["-o", "g2.json"]).fails(1, &["--strict"], &["g2.json"]);
    // the unbiased indirect method passes; --quiet leaves stderr empty
    let d = t
        .cmd(
            "estimate-frf closed-loop-identity-d1.csv.gz closed-loop-identity-d2.csv.gz --signal signal-identity.json \
             --inputs up,us --outputs pp,ps --transient-periods 0 -o g3.json --strict --quiet",
        )
        .success();
    assert!(d.stderr().is_empty(), "{}", d.stderr());
    assert!(d.path_exists("g3.json"));
    // a crossover beyond the data (not extrapolated): a warning, a failure under --strict
    let ls = "loopshape g3.json --fs 1000 --loop 1=1e5*pi(0.63) --loop 2=1e5*pi(0.63)";
    let d = t.cmd(ls).args(&["-o", "ls.json"]).success();
    assert!(d.stderr().contains("a gain crossover above the data is not seen"), "{}", d.stderr());
    t.cmd(ls).args(&["-o", "ls2.json", "--strict"]).fails(
        1,
        &["--strict: 2 warning(s)", "loop 1 on g3.json", "above the data"],
        &["ls2.json"],
    );
}

#[test]
fn json_summaries_on_stdout_for_scripts() {
    let schema = crate::formats::schema("run@1.json");
    let mut t = Test::new();
    let run = |d: &crate::support::Done| -> serde_json::Value {
        let text = String::from_utf8(d.out.stdout.clone()).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"));
        crate::formats::valid(&schema, &v, "run summary");
        v
    };
    let d =
        t.cmd("design-signal --fs 50 --period-s 10 --periods 4 --lines 0.1:0.1:5 -o sig --json").success();
    let v = run(&d);
    assert_eq!((v["ok"].as_bool(), v["exit"].as_i64()), (Some(true), Some(0)));
    assert_eq!(v["outputs"], serde_json::json!(["sig.csv", "sig.json"]));
    assert!(v["messages"][0].as_str().unwrap().starts_with("multisine: fs = 50 Hz"), "{v}");
    // the stderr summary is still there (and --quiet silences it, not the JSON)
    assert!(d.stderr().contains("wrote sig.json"));
    t.fixture("second-order/plant.json", "plant.json");
    t.cmd(
        "simulate --plant plant.json --reference sig.csv --signal sig.json --noise 0.005 --seed 1 -o exp.csv",
    )
    .success();
    let d =
        t.cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y -o g.json --json -q").success();
    assert!(d.stderr().is_empty());
    let v = run(&d);
    assert_eq!(v["values"]["lines"], 50);
    assert_eq!(v["values"]["method"], "indirect");
    // the largest std/|G| of the file written
    let g = d.json("g.json");
    let (re, im, sd) = (nums(&g["re"][0][0]), nums(&g["im"][0][0]), nums(&g["std"][0][0]));
    let worst = (0..re.len()).map(|k| sd[k] / re[k].hypot(im[k])).fold(0.0, f64::max);
    assert_eq!(v["values"]["max_relative_std"].as_f64().unwrap(), worst);
    // a failure: exit 1, the kind and message on stdout, the one line on stderr, nothing written
    let d = t.cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs yy -o x.json --json").fails(
        1,
        &["no column 'yy'"],
        &["x.json"],
    );
    let v = run(&d);
    assert_eq!(v["ok"], false);
    assert_eq!(v["error"]["kind"], "data");
    assert!(v["error"]["message"].as_str().unwrap().contains("exp.csv: no column 'yy'"));
    assert_eq!(v["outputs"], serde_json::json!([]));
    // compare: the report moves into the JSON, whose values count the differences
    let mut g = d.json("g.json");
    g["re"][0][0][3] = serde_json::json!(g["re"][0][0][3].as_f64().unwrap() * 1.01);
    t.write("g2.json", serde_json::to_string(&g).unwrap());
    let d = t.cmd("compare g.json g2.json --json").fails(1, &["differ in 1 value(s)"], &[]);
    let v = run(&d);
    assert_eq!(v["error"]["kind"], "mismatch");
    assert_eq!(v["values"]["differences"], 1);
    assert!(v["report"][1].as_str().unwrap().contains("[0][0][3]"), "{v}");
    // usage errors too, and --json refuses an output on stdout
    let v = run(&t.cmd("estimate-frf --bogus --json").fails(2, &["--bogus"], &[]));
    assert_eq!(v["error"]["kind"], "usage");
    let v = run(&t.cmd("fit g.json --order 2 -o - --json").fails(2, &["--json", "not '-'"], &[]));
    assert_eq!(v["exit"], 2);
}
