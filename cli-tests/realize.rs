//! `frfkit realize` on impulse and step experiments simulated by `frfkit simulate`.

use crate::formats::{schema, valid};
use crate::support::Test;

/// A reference CSV at 1 kHz, `n` samples, columns r1, r2: `shape(k)` on `column`, 0 on the other.
fn reference(n: usize, column: usize, shape: impl Fn(usize) -> f64) -> String {
    let mut s = String::from("t,r1,r2\n");
    for k in 0..n {
        let (a, b) = if column == 0 { (shape(k), 0.0) } else { (0.0, shape(k)) };
        s.push_str(&format!("{},{a},{b}\n", k as f64 / 1000.0));
    }
    s
}

#[test]
fn hydraulic_model_is_realised_from_impulse_and_step_experiments() {
    let mut t = Test::new();
    t.fixture("hydraulics/plant.json", "hyd.json");
    for (name, imp) in [("imp", true), ("step", false)] {
        for j in 0..2 {
            // pulse height 2 / step size 0.5, after 10 baseline samples
            let r = reference(400, j, |k| match (imp, k) {
                (true, 10) => 2.0,
                (true, _) => 0.0,
                (false, k) if k >= 10 => 0.5,
                _ => 0.0,
            });
            t.write(&format!("{name}-r{j}.csv"), r);
            t.args(&["simulate", "--plant", "hyd.json", "--reference", &format!("{name}-r{j}.csv")])
                .args(&["-o", &format!("{name}-{j}.csv")])
                .success();
        }
        let d = t
            .args(&["realize", &format!("{name}-0.csv"), &format!("{name}-1.csv")])
            .cmd(&format!("--inputs up,us --outputs pp,ps --pretrigger 10 -o {name}.json --plot"))
            .success();
        let m = d.json(&format!("{name}.json"));
        valid(&schema("model@1.json"), &m, name);
        let r = &m["realization"];
        assert_eq!(r["order"], 2, "{r}");
        assert_eq!(r["response"], if imp { "impulse" } else { "step" });
        assert_eq!(r["runs"], serde_json::json!([1, 1]));
        // the realised model's step response equals the plant's (Markov parameters summed)
        t.cmd(&format!("model step hyd.json --t-end 0.3 -o truth-{name}.csv")).success();
        let d = t.cmd(&format!("model step {name}.json --t-end 0.3 -o got-{name}.csv")).success();
        let (a, b) = (d.csv(&format!("truth-{name}.csv")), d.csv(&format!("got-{name}.csv")));
        let tol = if imp { 1e-9 } else { 1e-8 };
        for col in ["pp/up", "pp/us", "ps/up", "ps/us"] {
            for (x, y) in a.col(col).iter().zip(b.col(col)) {
                assert!((x - y).abs() < tol * x.abs().max(1.0), "{name} {col}: {x} vs {y}");
            }
        }
        assert!(d.path_exists(&format!("{name}.svg")));
    }
}

#[test]
fn repeated_noisy_runs_are_averaged() {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json");
    let mut r = String::from("t,r\n");
    for k in 0..500 {
        r.push_str(&format!("{},1\n", k as f64 / 50.0));
    }
    t.write("step.csv", r);
    let mut files = Vec::new();
    for seed in 1..=4 {
        let name = format!("run{seed}.csv");
        t.args(&["simulate", "--plant", "g.json", "--reference", "step.csv", "--noise", "0.005"])
            .args(&["--seed", &seed.to_string(), "-o", &name])
            .success();
        files.push(name);
    }
    let d = t
        .args(&["realize"])
        .args(&files.iter().map(String::as_str).collect::<Vec<_>>())
        .cmd("--inputs u --outputs y --order 2 -o g.json")
        .success();
    let m = d.json("g.json");
    assert_eq!(m["realization"]["runs"], serde_json::json!([4]));
    assert_eq!(m["realization"]["order_rule"], "fixed");
    assert!(d.stderr().contains("4 runs per input"), "{}", d.stderr());
}

#[test]
fn ill_posed_realisations_are_refused() {
    let mut t = Test::new();
    t.fixture("hydraulics/plant.json", "hyd.json");
    t.write("r.csv", reference(100, 0, |k| if k == 0 { 1.0 } else { 0.0 }));
    t.cmd("simulate --plant hyd.json --reference r.csv -o e.csv").success();
    t.cmd("realize e.csv --inputs up --outputs pp,ps --rows 60 --cols 60 -o m.json").fails(
        2,
        &["needs 121 samples, the record has 100"],
        &["m.json"],
    );
    t.cmd("realize e.csv --inputs up --outputs pp,ps --rows 4 --order 9 -o m.json").fails(
        2,
        &["order 9 exceeds"],
        &["m.json"],
    );
    t.cmd("realize e.csv --inputs up,us --outputs pp,ps -o m.json").fails(
        2,
        &["no experiment excites input 'us'"],
        &["m.json"],
    );
    t.cmd("realize e.csv --inputs up --outputs pp,pz -o m.json").fails(
        1,
        &["e.csv", "no column 'pz'"],
        &["m.json"],
    );
    t.write("both.csv", "t,u1,u2,y\n0,1,1,0\n0.001,0,0,1\n0.002,0,0,0.5\n0.003,0,0,0.25\n");
    t.cmd("realize both.csv --inputs u1,u2 --outputs y -o m.json").fails(
        1,
        &["both.csv", "more than one input is excited (u1, u2)"],
        &["m.json"],
    );
    t.write("ramp.csv", "t,u,y\n0,1,0\n0.001,2,1\n0.002,3,0.5\n0.003,4,0.25\n");
    t.cmd("realize ramp.csv --inputs u --outputs y -o m.json").fails(
        1,
        &["ramp.csv", "column 'u' is not an impulse or a step"],
        &["m.json"],
    );
    t.write("nan.csv", "t,u,y\n0,1,0\n0.001,0,NaN\n0.002,0,0.5\n");
    t.cmd("realize nan.csv --inputs u --outputs y -o m.json").fails(
        1,
        &["nan.csv", "line 3", "'y'"],
        &["m.json"],
    );
}
