//! `frfkit uncertainty` and `uncertainty check` end to end: experiments at three "operating
//! points" of the hydraulic plant (its input gains ×1, ×0.8, ×1.25) → estimate-frf →
//! uncertainty → check, and the errors for sets that do not fit together.

use crate::formats::{schema, valid};
use crate::support::Test;

/// Simulate and estimate the hydraulic FRF with the plant's B scaled by each factor.
fn operating_points(t: &mut Test) -> Vec<String> {
    t.fixture("hydraulics/plant.json", "plant.json");
    t.fixture("hydraulics/controller.json", "controller.json");
    t.cmd(
        "design-signal --fs 1000 --period-s 10 --periods 4 --lines 0.1:0.1:1.5,2:15 --profile prop-f --channels 2 \
         --directions identity --names pp_ref,ps_ref --offset 7,15 -o sig",
    )
    .success();
    let plant: serde_json::Value = t.run().json("plant.json");
    let mut names = Vec::new();
    for (k, s) in [1.0, 0.8, 1.25].iter().enumerate() {
        let mut p = plant.clone();
        let b = p["state_space"]["b"].as_array().unwrap().clone();
        p["state_space"]["b"] = serde_json::json!(
            b.iter()
                .map(|r| r.as_array().unwrap().iter().map(|v| v.as_f64().unwrap() * s).collect::<Vec<_>>())
                .collect::<Vec<_>>()
        );
        t.write(&format!("plant{k}.json"), serde_json::to_string(&p).unwrap());
        for d in 1..=2 {
            t.cmd(&format!(
                "simulate --plant plant{k}.json --controller controller.json --reference sig-d{d}.csv --signal sig.json \
                 --op pp=7,ps=15 --noise 0.01 --seed {} --start periodic -o cl{k}-d{d}.csv",
                10 * k + d
            ))
            .success();
        }
        t.cmd(&format!(
            "estimate-frf cl{k}-d1.csv cl{k}-d2.csv --signal sig.json --inputs up,us --outputs pp,ps \
             --transient-periods 0 -o g{k}.json"
        ))
        .success();
        names.push(format!("g{k}.json"));
    }
    names
}

#[test]
fn hydraulic_operating_points_give_an_uncertainty_model_and_a_robust_check() {
    let mut t = Test::new();
    let g = operating_points(&mut t);
    // output-multiplicative around the true nominal model: G_p = 0.8 G or 1.25 G → E = 0.25 I
    // (the largest), so the radius is 0.25 up to the estimates' noise
    let d = t
        .args(&["uncertainty"])
        .args(&[g[0].as_str(), &g[1], &g[2]])
        .args(&[
            "--nominal",
            "plant0.json",
            "--structure",
            "output-multiplicative",
            "--order",
            "2",
            "-o",
            "m.json",
            "--plot",
        ])
        .success();
    let m = d.json("m.json");
    valid(&schema("uncertainty@1.json"), &m, "uncertainty");
    for r in crate::support::nums(&m["radius"]) {
        assert!((0.2..0.35).contains(&r), "radius {r}");
    }
    assert_eq!(m["nominal"]["kind"], "model");
    for svg in ["m-radius.svg", "m-nyquist-y1-u1.svg", "m-nyquist-y2-u2.svg"] {
        assert!(d.path_exists(svg), "{svg}");
    }
    // additive around the centre nominal, compared with the measured nominal g0, noise removed
    let d = t
        .args(&["uncertainty"])
        .args(&[g[0].as_str(), &g[1], &g[2]])
        .args(&["--nominal", "center", "--given", "g0.json", "--noise-p", "0.95", "-o", "a.json"])
        .success();
    let a = d.json("a.json");
    valid(&schema("uncertainty@1.json"), &a, "centre uncertainty");
    assert!(a["given_nominal"]["static_reduction_pct"].as_f64().unwrap() > 0.0, "{}", a["given_nominal"]);
    let raw = crate::support::nums(&a["radius"]);
    let cor = crate::support::nums(&a["noise"]["radius"]);
    assert!(raw.iter().zip(&cor).all(|(r, c)| c <= r));
    assert!(d.stderr().contains("less conservative"), "{}", d.stderr());
    // a design and its robust check; loopshape reports the same numbers
    t.args(&["loopshape", "g0.json", "--fs", "1000"])
        .args(&[
            "--loop",
            "2=6e3 * pole(20) * pole(40) * pi(0.63)",
            "--loop",
            "1=5e3 * pole(20) * pole(40) * pi(0.63)",
        ])
        .args(&["--save-controller", "k.json", "-o", "l0.json"])
        .success();
    let d = t.cmd("uncertainty check m.json --controller k.json -o rs.json").success();
    let rs = d.json("rs.json");
    valid(&schema("robust-check@1.json"), &rs, "robust check");
    let peak = rs["check"]["weight"]["peak"].as_f64().unwrap();
    assert!(peak > 0.0 && rs["check"]["weight"]["margin"].as_f64().unwrap() == 1.0 / peak);
    assert!(d.stderr().contains("‖w T‖∞"), "{}", d.stderr());
    let l = t
        .cmd("loopshape g0.json --controller k.json --uncertainty m.json -o l.json")
        .success()
        .json("l.json");
    valid(&schema("loopshape@1.json"), &l, "loopshape with uncertainty");
    assert_eq!(l["robust"], rs["check"]);
}

#[test]
fn sets_that_do_not_fit_together_are_refused() {
    let mut t = Test::new();
    let g = operating_points(&mut t);
    // other lines
    t.cmd("model bode plant0.json --fmin 0.1 --fmax 10 --points 20 -o other.json").success();
    t.args(&["uncertainty", &g[0], "other.json", "--nominal", "center", "-o", "x.json"]).fails(
        1,
        &["other.json", "lines differ"],
        &["x.json"],
    );
    // other channels
    t.write(
        "siso.json",
        r#"{"schema": "frfkit/model@1", "domain": "continuous", "transfer_function": {"num": [1], "den": [1, 1]}}"#,
    );
    t.cmd("model bode siso.json --fmin 0.1 --fmax 10 --points 20 -o siso.frf.json").success();
    t.args(&["uncertainty", &g[0], "siso.frf.json", "--nominal", "center", "-o", "x.json"]).fails(
        1,
        &["siso.frf.json", "channels"],
        &["x.json"],
    );
    // no set, a --given without the centre, a bad confidence
    t.cmd("uncertainty --nominal center -o x.json").fails(2, &["FRF"], &["x.json"]);
    t.args(&["uncertainty", &g[0], "--nominal", "g1.json", "--given", "g2.json", "-o", "x.json"]).fails(
        2,
        &["--given is for --nominal center"],
        &["x.json"],
    );
    t.args(&["uncertainty", &g[0], &g[1], "--nominal", "center", "--noise-p", "1.5", "-o", "x.json"]).fails(
        2,
        &["(0, 1)"],
        &["x.json"],
    );
}
