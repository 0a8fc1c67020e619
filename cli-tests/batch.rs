//! `frfkit batch`: independent jobs in parallel give the same files as one at a time, and a
//! failing job is reported without stopping the others.

use crate::support::Test;

#[test]
fn jobs_in_parallel_write_what_jobs_in_sequence_write() {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "plant.json");
    t.cmd("design-signal --fs 50 --period-s 10 --periods 4 --lines 0.1:0.1:5 -o sig").success();
    for k in 1..=4 {
        t.cmd(&format!(
            "simulate --plant plant.json --reference sig.csv --signal sig.json --noise 0.005 --seed {k} -o runs/e{k}.csv"
        ))
        .success();
    }
    let files = "runs/e1.csv runs/e2.csv runs/e3.csv runs/e4.csv";
    let template = "-- estimate-frf {} --signal sig.json --inputs u --outputs y -o {stem}.frf.json --plot {dir}/{name}.svg";
    let d = t.cmd(&format!("batch --jobs 1 {files} {template}")).success();
    let one: Vec<Vec<u8>> = (1..=4).map(|k| d.bytes(&format!("runs/e{k}.frf.json"))).collect();
    let err = d.stderr();
    assert!(
        err.contains("runs/e3.csv: wrote runs/e3.frf.json") && err.contains("batch: 4 job(s) done"),
        "{err}"
    );
    let d = t.cmd(&format!("batch -j 2 {files} {template}")).success();
    for k in 1..=4 {
        assert_eq!(
            d.bytes(&format!("runs/e{k}.frf.json")),
            one[k - 1],
            "e{k} differs between --jobs 1 and 2"
        );
        assert!(d.path_exists(&format!("runs/e{k}.svg")));
    }
    assert_eq!(d.stderr(), err, "the messages come in file order whatever the jobs");
    assert!(!err.contains('█'), "no progress bar when stderr is not a terminal:\n{err}");
    // on a terminal (a pty from script(1)) the bar is drawn on stderr
    let bin = env!("CARGO_BIN_EXE_frfkit");
    let tty = std::process::Command::new("script")
        .args(["-qec", &format!("'{bin}' batch -j 2 {files} {template}"), "/dev/null"])
        .current_dir(t.path(""))
        .output()
        .expect("script(1) from util-linux");
    let shown = String::from_utf8_lossy(&tty.stdout);
    assert!(tty.status.success() && shown.contains("4/4 jobs"), "{shown}");
    assert!(!shown.contains("files"), "the jobs draw no bars of their own: {shown}");
    // a pattern that the shell did not expand is expanded by frfkit (sorted), for every stage
    let d = t.cmd(&format!("batch -j 2 runs/e?.csv {template}")).success();
    assert_eq!(d.stderr(), err, "the pattern gives the same jobs in the same order");
    let d =
        t.cmd("estimate-frf runs/e[12].csv --signal sig.json --inputs u --outputs y -o both.json").success();
    let v = d.json("both.json");
    assert_eq!(v["provenance"]["inputs"][0]["file"], "runs/e1.csv");
    assert_eq!(v["provenance"]["inputs"][1]["file"], "runs/e2.csv");
    t.cmd("estimate-frf runs/x*.csv --signal sig.json --inputs u --outputs y -o none.json").fails(
        1,
        &["'runs/x*.csv': no file matches"],
        &["none.json"],
    );
    // compare jobs: their reports come with the job's messages, in file order
    let d = t.cmd("batch -j 2 runs/e1.frf.json runs/e2.frf.json -- compare {} runs/e1.frf.json").fails(
        1,
        &["batch: 1 of 2 job(s) failed", "runs/e2.frf.json and runs/e1.frf.json differ"],
        &[],
    );
    assert!(d.out.stdout.is_empty(), "{}", String::from_utf8_lossy(&d.out.stdout));
    // --json lists every job's outputs
    let d = t.cmd(&format!("--json batch -j 2 {files} {template}")).success();
    let v: serde_json::Value = serde_json::from_slice(&d.out.stdout).unwrap();
    assert_eq!(v["outputs"].as_array().unwrap().len(), 8, "{v}");
    assert_eq!(v["outputs"][2], "runs/e2.frf.json");
    // each job is its own run: its provenance names its own file
    let v = d.json("runs/e2.frf.json");
    assert_eq!(v["provenance"]["inputs"][0]["file"], "runs/e2.csv");
    // a failing job: the others are written, the error names the job
    t.write("runs/bad.csv", "t,u\n0,1\n0.02,2\n");
    let d = t
        .cmd("batch --jobs 2 runs/e1.csv runs/bad.csv -- estimate-frf {} --signal sig.json --inputs u --outputs y -o {stem}.g.json")
        .run();
    assert_eq!(d.out.status.code(), Some(1));
    let err = d.stderr();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("batch: 1 of 2 job(s) failed") && err.contains("runs/bad.csv: no column 'y'"),
        "{err}"
    );
    assert!(!t.path("runs/bad.g.json").exists());
    assert!(t.path("runs/e1.g.json").exists(), "the good job's output is written");
    t.cmd("batch runs/e1.csv -- demo").fails(2, &["batch cannot run 'demo'"], &[]);
    t.cmd("batch runs/e1.csv -- fit - -o x.json").fails(2, &["standard input"], &[]);
}
