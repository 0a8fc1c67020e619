//! Delays kept as delays (issue 37): a loop delay of `d` samples is a ring buffer in the
//! exported C, in `simulate` and in the step responses, never `d` states; exported controllers
//! are cross-checked against their expressions and run only at their own rate.

use crate::formats::{schema, valid};
use crate::support::Test;

const PLANT: &str = r#"{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y"], "transfer_function": {"num": [1], "den": [1, 5, 100]}}"#;

/// `G = 1/(s² + 5s + 100)` (peak |G| ≈ 0.0207), its FRF, and the loop `20·lp1(5)·delay(10)` at
/// 1 kHz (10 000 samples; |L| ≤ 0.42, stable by the small-gain theorem) saved and exported.
fn delayed_loop(t: &mut Test) {
    t.write("p.json", PLANT);
    t.args(&[
        "model",
        "bode",
        "p.json",
        "--fmin",
        "0.01",
        "--fmax",
        "100",
        "--points",
        "200",
        "-o",
        "p.frf.json",
    ])
    .success();
    t.args(&[
        "loopshape",
        "p.frf.json",
        "--loop",
        "1=20*lp1(5)*delay(10)",
        "--fs",
        "1000",
        "--save-controller",
        "k.json",
        "-o",
        "l.json",
    ])
    .success();
}

#[test]
fn a_ten_second_delay_at_1_khz_is_a_ring_buffer_in_export_analysis_and_simulation() {
    let mut t = Test::new();
    delayed_loop(&mut t);
    // every step under a 512 MiB address-space cap (the dense shift register needed 1.28 GB
    // for 3 000 samples and aborted at 10 000; peak RSS is now ~16 MB, but glibc reserves
    // 64 MiB of address space per thread arena, so a tighter cap only measures that)
    t.memory_limit_mb(512);
    let d = t.args(&["loopshape", "export", "k.json", "-o", "kd.json"]).success();
    let kd = d.json("kd.json");
    valid(&schema("discrete-controller@2.json"), &kd, "delayed export");
    assert_eq!(kd["output_delays"], serde_json::json!([10000]));
    assert_eq!(kd["loops"][0]["delay_samples"], 10000);
    assert_eq!(kd["state_space"]["a"].as_array().unwrap().len(), 1, "the rational part only");
    assert!(d.bytes("kd.json").len() < 4096 && d.bytes("kd.c").len() < 8192);
    assert!(d.stderr().contains("10000 sample(s) in ring buffers"), "{}", d.stderr());
    // the C code: nothing for 10 000 samples, then the filter, as the JSON's model with its
    // delay simulated independently (cli-tests/support.rs)
    t.memory_limit_mb(4096);
    crate::support::c_controller_matches_its_state_space(&mut t, "kd", &kd, 10_600, "delay(10)");
    t.memory_limit_mb(512);
    // analysis: the exported file and the design give the same loop (z^{-k} exactly)
    let a = t
        .args(&["loopshape", "p.frf.json", "--controller", "kd.json", "-o", "la.json"])
        .success()
        .json("la.json");
    let b = t
        .args(&["loopshape", "p.frf.json", "--controller", "k.json", "--fs", "1000", "-o", "lb.json"])
        .success()
        .json("lb.json");
    assert_eq!(a["loops"], b["loops"]);
    assert_eq!(a["closed_loop"][0]["nyquist"], b["closed_loop"][0]["nyquist"]);
    // step responses on the model: zero for exactly 10 000 samples, stability by the count
    let d = t
        .args(&["loopshape", "p.frf.json", "--controller", "kd.json", "--model", "p.json", "-o", "lm.json"])
        .success();
    let td = &d.json("lm.json")["time_domain"];
    assert!(td.get("max_pole_abs").is_none(), "{td}");
    assert!(
        d.stderr().contains("stable (N = 0, P = 0, m = 0, Z = 0) by the Nyquist count on the unit circle"),
        "{}",
        d.stderr()
    );
    let csv = String::from_utf8(d.bytes("lm-step.csv")).unwrap();
    let y: Vec<f64> = csv.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse().unwrap()).collect();
    assert!(y.len() >= 20_000);
    assert!(y[..=10_000].iter().all(|v| *v == 0.0) && y[10_001] > 0.0, "{:?}", &y[9_998..10_003]);
    // the final value approaches K G(0)/(1 + K G(0)) = 0.2/1.2 (the loop rings with period ~20 s)
    assert!((y.last().unwrap() - 0.2 / 1.2).abs() < 0.02, "{}", y.last().unwrap());
    // simulate: the exported file and the design give the same record byte for byte; the
    // periodic start is periodic from the first sample
    t.memory_limit_mb(1024);
    t.args(&[
        "design-signal",
        "--fs",
        "1000",
        "--period-s",
        "2",
        "--periods",
        "12",
        "--lines",
        "0.5:0.5:20",
        "-o",
        "sig",
    ])
    .success();
    t.memory_limit_mb(512);
    let one = t
        .args(&[
            "simulate",
            "--plant",
            "p.json",
            "--controller",
            "kd.json",
            "--reference",
            "sig.csv",
            "-o",
            "s1.csv",
        ])
        .success();
    let two = t
        .args(&[
            "simulate",
            "--plant",
            "p.json",
            "--controller",
            "k.json",
            "--reference",
            "sig.csv",
            "-o",
            "s2.csv",
        ])
        .success();
    assert_eq!(one.bytes("s1.csv"), two.bytes("s2.csv"));
    let col = |text: &str, c: usize| -> Vec<f64> {
        text.lines().skip(1).map(|l| l.split(',').nth(c).unwrap().parse().unwrap()).collect()
    };
    let u = col(&String::from_utf8(one.bytes("s1.csv")).unwrap(), 2);
    assert!(u[..10_000].iter().all(|v| v.abs() < 1e-15) && u[10_050].abs() > 1e-3);
    let p = t
        .args(&[
            "simulate",
            "--plant",
            "p.json",
            "--controller",
            "kd.json",
            "--reference",
            "sig.csv",
            "--signal",
            "sig.json",
            "--start",
            "periodic",
            "-o",
            "sp.csv",
        ])
        .success();
    let y = col(&String::from_utf8(p.bytes("sp.csv")).unwrap(), 3);
    let peak = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let n = 2000;
    for k in 0..n {
        assert!((y[k] - y[y.len() - n + k]).abs() < 1e-12 * peak, "sample {k}");
    }
}

#[test]
fn an_edited_exported_controller_or_one_at_another_rate_is_refused() {
    let mut t = Test::new();
    delayed_loop(&mut t);
    t.args(&["loopshape", "export", "k.json", "-o", "kd.json"]).success();
    let kd = t.run().json("kd.json");
    let edit = |t: &mut Test, f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = kd.clone();
        f(&mut v);
        t.write("bad.json", serde_json::to_string(&v).unwrap());
    };
    let analyse = ["loopshape", "p.frf.json", "--controller", "bad.json", "-o", "x.json"];
    // a section coefficient, the delay, the loop's or the whole state space edited
    edit(&mut t, &|v| {
        v["loops"][0]["sections"][0][0] =
            serde_json::json!(v["loops"][0]["sections"][0][0].as_f64().unwrap() * 1.001)
    });
    t.args(&analyse).fails(1, &["bad.json", "loop 1", "sections differ", "edited"], &["x.json"]);
    edit(&mut t, &|v| v["loops"][0]["delay_samples"] = serde_json::json!(1_000_000_000_000u64));
    t.args(&analyse).fails(
        1,
        &["bad.json", "loop 1", "delay_samples is 1000000000000", "10000 samples"],
        &["x.json"],
    );
    edit(&mut t, &|v| v["loops"][0]["state_space"]["d"][0][0] = serde_json::json!(1.0));
    t.args(&analyse).fails(1, &["bad.json", "loop 1", "state_space differs"], &["x.json"]);
    edit(&mut t, &|v| v["output_delays"] = serde_json::json!([9999]));
    t.args(&analyse).fails(1, &["bad.json", "whole controller", "differs from its loops"], &["x.json"]);
    edit(&mut t, &|v| {
        v["state_space"]["c"][0][0] = serde_json::json!(v["state_space"]["c"][0][0].as_f64().unwrap() * 2.0)
    });
    t.args(&[
        "simulate",
        "--plant",
        "p.json",
        "--controller",
        "bad.json",
        "--reference",
        "p.json",
        "-o",
        "x.csv",
    ])
    .fails(1, &["bad.json", "whole controller"], &["x.csv"]);
    // the unedited file reads; at another loop rate it is refused (as export refuses it)
    t.args(&["loopshape", "p.frf.json", "--controller", "kd.json", "--fs", "1000", "-o", "ok.json"])
        .success();
    t.args(&["loopshape", "p.frf.json", "--controller", "kd.json", "--fs", "500", "-o", "x.json"]).fails(
        2,
        &["kd.json", "runs at 1000 Hz", "500 Hz"],
        &["x.json"],
    );
    t.args(&["loopshape", "export", "kd.json", "--fs", "500", "-o", "x.json"]).fails(
        2,
        &["1000 Hz", "500 Hz"],
        &["x.json"],
    );
}

#[test]
fn a_version_1_export_is_still_read_and_checked() {
    // the fixture written before delays were kept as delays: it reads as the same design as
    // the current export of the same controller, and an edit is refused
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf.json", "est.json");
    t.fixture("legacy/controller-slc-1khz-v1.json", "v1.json");
    t.fixture("hydraulics/controller-slc-1khz.json", "v2.json");
    let a = t
        .args(&["loopshape", "est.json", "--controller", "v1.json", "-o", "a.json"])
        .success()
        .json("a.json");
    let b = t
        .args(&["loopshape", "est.json", "--controller", "v2.json", "-o", "b.json"])
        .success()
        .json("b.json");
    assert_eq!(a["loops"], b["loops"]);
    let mut v = t.run().json("v1.json");
    v["state_space"]["a"][0][0] = serde_json::json!(v["state_space"]["a"][0][0].as_f64().unwrap() + 1e-3);
    t.write("bad.json", serde_json::to_string(&v).unwrap());
    t.args(&["loopshape", "est.json", "--controller", "bad.json", "-o", "x.json"]).fails(
        1,
        &["bad.json", "whole controller"],
        &["x.json"],
    );
}
