//! The output-set contract under signals, crashes and concurrency (issue 37): a set is replaced
//! whole or not at all, whatever arrives during its commit. Signal and crash cases stop the
//! commit at a chosen rename with the test-only pause (`FRFKIT_TEST_COMMIT_PAUSE=K`: after K
//! renames the process writes `.frfkit-test-paused` and waits for `.frfkit-test-resume`), not
//! by timing.

use crate::support::Test;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Two experiments of the second-order plant with different noise, and their signal.
fn experiments(t: &mut Test) {
    t.fixture("second-order/plant.json", "plant.json");
    t.cmd("design-signal --fs 50 --period-s 10 --periods 4 --lines 0.1:0.1:5 -o sig").success();
    for (seed, name) in [(1, "a.csv"), (2, "b.csv")] {
        t.cmd(&format!(
            "simulate --plant plant.json --reference sig.csv --signal sig.json --noise 0.005 --seed {seed} -o {name}"
        ))
        .success();
    }
}

/// The estimate of `exp` into g.json, g.svg and r.json (three files, one set).
fn estimate(exp: &str) -> Vec<String> {
    format!(
        "estimate-frf {exp} --signal sig.json --inputs u --outputs y -o g.json --plot g.svg --report r.json"
    )
    .split(' ')
    .map(String::from)
    .collect()
}

const SET: [&str; 3] = ["g.json", "g.svg", "r.json"];

fn spawn(dir: &Path, args: &[String], pause: Option<usize>) -> Child {
    let mut c = Command::new(env!("CARGO_BIN_EXE_frfkit"));
    c.args(args).current_dir(dir).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped());
    if let Some(k) = pause {
        c.env("FRFKIT_TEST_COMMIT_PAUSE", k.to_string());
    }
    c.spawn().unwrap()
}

fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(start.elapsed() < Duration::from_secs(120), "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn set_bytes(t: &Test) -> Vec<Vec<u8>> {
    SET.iter().map(|f| std::fs::read(t.path(f)).unwrap()).collect()
}

/// Files frfkit left besides the set and the inputs: temporaries, backups, journals.
fn leftovers(t: &Test) -> Vec<String> {
    std::fs::read_dir(t.path(""))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".frfkit-"))
        .collect()
}

/// The set `exp` gives on its own (in a fresh directory): the truth of a complete set.
fn alone(exp: &str) -> Vec<Vec<u8>> {
    let mut t = Test::new();
    experiments(&mut t);
    t.args(&estimate(exp).iter().map(String::as_str).collect::<Vec<_>>()).success();
    set_bytes(&t)
}

#[test]
fn a_crash_between_renames_is_rolled_back_by_the_next_run() {
    // issue 37: a SIGKILL between two renames left a mixed set, and the next run in that
    // directory deleted the dead run's backups instead of restoring them
    let mut t = Test::new();
    experiments(&mut t);
    t.args(&estimate("a.csv").iter().map(String::as_str).collect::<Vec<_>>()).success();
    let old = set_bytes(&t);
    let mut child = spawn(&t.path(""), &estimate("b.csv"), Some(1));
    wait_for(&t.path(".frfkit-test-paused"));
    child.kill().unwrap(); // SIGKILL after the first of three renames
    child.wait().unwrap();
    std::fs::remove_file(t.path(".frfkit-test-paused")).unwrap();
    assert_ne!(set_bytes(&t), old, "the killed run had moved one file");
    // any later run writing into the directory restores the previous set
    t.cmd("design-signal --fs 50 --period-s 10 --periods 4 --lines 0.1:0.1:5 -o other").success();
    assert_eq!(set_bytes(&t), old, "the previous set, whole");
    assert_eq!(leftovers(&t), Vec::<String>::new());
}

#[test]
fn a_signal_during_the_commit_waits_and_the_exit_code_says_the_set_is_in_place() {
    // issue 37: SIGINT/SIGTERM during the commit still replaced the outputs but exited 130/143
    let new = alone("b.csv");
    for sig in ["INT", "TERM"] {
        let mut t = Test::new();
        experiments(&mut t);
        t.args(&estimate("a.csv").iter().map(String::as_str).collect::<Vec<_>>()).success();
        let child = spawn(&t.path(""), &estimate("b.csv"), Some(2));
        wait_for(&t.path(".frfkit-test-paused"));
        let pid = child.id().to_string();
        assert!(Command::new("kill").args([&format!("-{sig}"), &pid]).status().unwrap().success());
        // slack for the interrupt thread to take the signal before the commit resumes (the
        // outcome does not depend on it: only which thread says so)
        std::thread::sleep(Duration::from_millis(50));
        std::fs::write(t.path(".frfkit-test-resume"), "").unwrap();
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "SIG{sig}: {err}");
        assert!(err.contains("interrupted after the outputs were written"), "{err}");
        assert_eq!(set_bytes(&t), new, "SIG{sig}: the new set, whole");
        for f in [".frfkit-test-paused", ".frfkit-test-resume"] {
            std::fs::remove_file(t.path(f)).unwrap();
        }
        assert_eq!(leftovers(&t), Vec::<String>::new());
    }
}

#[test]
fn two_runs_writing_the_same_outputs_leave_one_runs_set() {
    // issue 37: two runs writing the same outputs left a mixed set (FRF from one run, report
    // from the other) and both exited 0. The second commit waits for the first's lock
    let second = alone("b.csv");
    let mut t = Test::new();
    experiments(&mut t);
    let first = spawn(&t.path(""), &estimate("a.csv"), Some(1));
    wait_for(&t.path(".frfkit-test-paused"));
    let other = spawn(&t.path(""), &estimate("b.csv"), None);
    // the second run computes, then blocks on the lock the paused first commit holds: its
    // files cannot be in place while the first set is half moved
    std::thread::sleep(Duration::from_millis(300));
    std::fs::write(t.path(".frfkit-test-resume"), "").unwrap();
    let (a, b) = (first.wait_with_output().unwrap(), other.wait_with_output().unwrap());
    assert!(a.status.success() && b.status.success(), "{a:?} {b:?}");
    // whichever committed last, the set is one run's, whole (here: the second's)
    assert_eq!(set_bytes(&t), second);
}

#[test]
fn devices_and_fifos_are_written_not_replaced_and_a_trailing_slash_is_a_directory() {
    // issue 37: as root, -o /dev/null replaced the device with a regular file, a FIFO given as
    // output was replaced too, and -o x/ wrote a regular file x
    use std::os::unix::fs::FileTypeExt;
    let mut t = Test::new();
    experiments(&mut t);
    t.cmd("estimate-frf a.csv --signal sig.json --inputs u --outputs y -o /dev/null").success();
    assert!(std::fs::metadata("/dev/null").unwrap().file_type().is_char_device());
    // a FIFO: a reader gets the FRF; the FIFO stays a FIFO
    assert!(Command::new("mkfifo").arg(t.path("pipe.json")).status().unwrap().success());
    let fifo = t.path("pipe.json");
    let reader = std::thread::spawn(move || std::fs::read(fifo).unwrap());
    t.cmd("estimate-frf a.csv --signal sig.json --inputs u --outputs y -o pipe.json").success();
    let got = String::from_utf8(reader.join().unwrap()).unwrap();
    t.cmd("estimate-frf a.csv --signal sig.json --inputs u --outputs y -o plain.json").success();
    assert!(
        got == t.read_string("plain.json").replace("plain.json", "pipe.json"),
        "the FIFO got another text"
    );
    assert!(std::fs::symlink_metadata(t.path("pipe.json")).unwrap().file_type().is_fifo());
    std::fs::remove_file(t.path("pipe.json")).unwrap(); // `fails` reads every file back
    t.cmd("estimate-frf a.csv --signal sig.json --inputs u --outputs y -o x/").fails(
        2,
        &["x/: ends in '/', a directory name, not a file name"],
        &["x"],
    );
}
