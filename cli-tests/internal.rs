//! How a run ends when frfkit itself fails or its reader goes away: a panic (a bug) is one error
//! line and exit 70, in a batch one failed job while the others finish; a closed standard output
//! ends the run quietly with exit 0.

use crate::support::Test;
use std::process::{Command, Stdio};

#[test]
fn a_panic_inside_a_stage_is_one_line_and_exit_70() {
    let mut t = Test::new();
    t.fixture("second-order/true-frf.json", "g.json");
    t.env("FRFKIT_PANIC_FOR_TEST", "fit");
    let d = t.cmd("fit g.json --order 2 -o m.json").fails(
        70,
        &["internal error: FRFKIT_PANIC_FOR_TEST asked fit to panic", "please report it"],
        &["m.json"],
    );
    assert!(!d.stderr().contains("panicked at"), "{}", d.stderr());
    // with --json the summary says so too
    let d = t.cmd("fit g.json --order 2 -o m.json --json").run();
    assert_eq!(d.out.status.code(), Some(70));
    let v: serde_json::Value = serde_json::from_slice(&d.out.stdout).unwrap();
    assert_eq!((v["exit"].as_i64(), v["error"]["kind"].as_str()), (Some(70), Some("internal")));
}

#[test]
fn a_batch_with_one_panicking_job_runs_the_others() {
    let mut t = Test::new();
    for name in ["a", "b", "c"] {
        t.fixture("second-order/plant.json", &format!("{name}.json"));
    }
    t.env("FRFKIT_PANIC_FOR_TEST", "model:b.json");
    let d =
        t.cmd("batch -j 2 a.json b.json c.json -- model bode {} --lines 1,2 -o out/{name}.frf.json").run();
    let err = d.stderr();
    assert_eq!(d.out.status.code(), Some(70), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("batch: 1 of 3 job(s) failed") && err.contains("internal error"), "{err}");
    assert!(d.path_exists("out/a.frf.json") && d.path_exists("out/c.frf.json"));
    assert!(!d.path_exists("out/b.frf.json"));
}

#[test]
fn a_closed_standard_output_ends_the_run_quietly() {
    // the reader is gone before frfkit writes: the write fails with EPIPE
    let mut child = Command::new(env!("CARGO_BIN_EXE_frfkit"))
        .args(["completions", "bash"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
    // and as a user types it
    let out = Command::new("bash")
        .args([
            "-c",
            &format!(
                "'{}' completions bash | head -1; exit ${{PIPESTATUS[0]}}",
                env!("CARGO_BIN_EXE_frfkit")
            ),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stderr.is_empty(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 1);
}
