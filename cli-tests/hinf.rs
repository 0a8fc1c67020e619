//! `frfkit hinf` end to end: Skogestad & Postlethwaite's mixed-sensitivity example through the
//! binary, its controller read back as a model, and bad setups refused with nothing written.

use crate::formats::{schema, valid};
use crate::support::Test;
use frfkit::C64;
use frfkit::lti::StateSpace;

const PLANT: &str = r#"{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y"],
 "transfer_function": {"num": [200], "den": [0.025, 1.0025, 10.1, 1]}}"#;
const WS: &str = "tf(0.6666666666666666, 10; 1, 0.001)";

#[test]
fn mixed_sensitivity_of_skogestad_postlethwaite_example_2_11() {
    let mut t = Test::new();
    t.write("g.json", PLANT);
    let d = t
        .args(&["hinf", "g.json", "--ws", WS, "--wks", "1", "--tolerance", "1e-6", "-o", "k.json", "--json"])
        .success();
    let k = d.json("k.json");
    valid(&schema("model@1.json"), &k, "hinf controller");
    let run: serde_json::Value = serde_json::from_slice(&d.out.stdout).unwrap();
    crate::values::check("hinf", &run["values"]);
    // the controller file read back: ‖[W_S S; KS]‖∞ from the frequency responses ≤ γ and
    // γ ≈ 1.36593 (SLICOT SB10AD: 1.3659253); γ is a number in the file's synthesis block and
    // in --json's values, the bisection bracket holds SLICOT's γ_opt
    let kss = StateSpace::read(&t.path("k.json")).unwrap();
    let gss = StateSpace::read(&t.path("g.json")).unwrap();
    let syn = &k["synthesis"];
    let gamma = syn["gamma"].as_f64().unwrap();
    assert_eq!(run["values"]["gamma"].as_f64(), Some(gamma));
    assert_eq!(syn["problem"], "mixed-sensitivity");
    let [lo, hi] = [0, 1].map(|i| syn["gamma_bracket"][i].as_f64().unwrap());
    assert_eq!(hi, gamma);
    assert_eq!(run["values"]["gamma_lower"].as_f64(), Some(lo));
    const SLICOT: f64 = 1.3659252693690367;
    assert!(lo <= SLICOT * (1.0 + 1e-7) && SLICOT <= hi * (1.0 + 1e-7), "[{lo}, {hi}] vs {SLICOT}");
    // (the bracket's lower end is the largest γ *proved* infeasible: wider than the tolerance
    // where the bisection's midpoints near γ_opt were undetermined)
    assert!(lo < hi && (hi - lo) <= 1e-3 * hi, "[{lo}, {hi}]");
    assert!(((gamma - SLICOT) / SLICOT).abs() <= 1e-5, "{syn}");
    assert_eq!(syn["order"].as_u64(), Some(kss.n_states() as u64));
    assert_eq!(syn["full_order"], syn["order"]);
    let achieved = syn["achieved"].as_f64().unwrap();
    // ‖T_zw‖∞ is computed to its own relative accuracy (1e-6): a controller at γ reaches γ
    assert!(achieved <= gamma * (1.0 + 1e-6) && achieved > lo * (1.0 - 1e-9), "{syn}");
    assert!(syn.get("truncation_bound").is_none());
    let mut peak: f64 = 0.0;
    for i in 0..=4000 {
        let s = C64::new(0.0, 10f64.powf(-3.0 + 6.0 * i as f64 / 4000.0));
        let (g, kk) = (gss.eval_at(s).unwrap()[(0, 0)], kss.eval_at(s).unwrap()[(0, 0)]);
        let sens = 1.0 / (1.0 + g * kk);
        let ws = (s / 1.5 + 10.0) / (s + 1e-3);
        peak = peak.max(((ws * sens).norm_sqr() + (kk * sens).norm_sqr()).sqrt());
    }
    assert!(peak <= gamma * (1.0 + 1e-6) && peak >= 0.99 * gamma, "peak {peak} vs γ {gamma}");
}

#[test]
fn bad_setups_name_the_assumption_and_write_nothing() {
    let mut t = Test::new();
    t.write("g.json", PLANT);
    // no weight on KS: D12 = 0
    t.args(&["hinf", "g.json", "--ws", WS, "-o", "k.json"]).fails(1, &["g.json", "D12", "KS"], &["k.json"]);
    // an infeasible range
    t.args(&["hinf", "g.json", "--ws", WS, "--wks", "1", "--gamma-range", "0.5:1", "-o", "k.json"]).fails(
        1,
        &["not achievable", "range"],
        &["k.json"],
    );
    // a weight with the wrong number of channels
    t.args(&["hinf", "g.json", "--ws", WS, "--wks", "1", "--wks", "2", "-o", "k.json"]).fails(
        2,
        &["weight on KS", "2 expressions for 1 channels"],
        &["k.json"],
    );
    // an unstable weight
    t.args(&["hinf", "g.json", "--ws", "int", "--wks", "1", "-o", "k.json"]).fails(
        1,
        &["not stable"],
        &["k.json"],
    );
    // no weight at all
    t.args(&["hinf", "g.json", "-o", "k.json"]).fails(2, &["at least one"], &["k.json"]);
    // a plant whose unstable mode (s = +1) its output does not see, or its input does not reach
    let plant = |a: &str, b: &str, c: &str| {
        format!(
            r#"{{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y"],
             "state_space": {{"a": {a}, "b": {b}, "c": {c}, "d": [[0.0]]}}}}"#
        )
    };
    t.write("undetectable.json", plant("[[-1.0, 0.0], [0.0, 1.0]]", "[[1.0], [1.0]]", "[[1.0, 0.0]]"));
    t.write("unreachable.json", plant("[[-1.0, 0.0], [0.0, 1.0]]", "[[1.0], [0.0]]", "[[1.0, 1.0]]"));
    for (file, what) in
        [("undetectable.json", "outputs do not see"), ("unreachable.json", "inputs do not reach")]
    {
        for problem in ["mixsyn", "four-block"] {
            let args: Vec<&str> = match problem {
                "mixsyn" => vec!["hinf", file, "--ws", WS, "--wks", "1", "-o", "k.json"],
                _ => vec!["hinf", file, "--problem", "four-block", "--wy", "1", "--wu", "1", "-o", "k.json"],
            };
            t.args(&args).fails(1, &[file, what, "unstable mode"], &["k.json"]);
        }
    }
    // a plant with more outputs than inputs: S cannot be small in every output direction
    t.write(
        "tall.json",
        r#"{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y1", "y2"],
         "state_space": {"a": [[-1.0, 0.0], [0.0, -2.0]], "b": [[1.0], [1.0]], "c": [[1.0, 0.0], [0.0, 1.0]], "d": [[0.0], [0.0]]}}"#,
    );
    let d = t.args(&["hinf", "tall.json", "--ws", WS, "--wks", "1", "-o", "k.json"]).fails(
        2,
        &["tall.json", "2 outputs and 1 input", "γ ≥ ", "four-block"],
        &["k.json"],
    );
    assert_eq!(d.stderr().lines().count(), 1, "{}", d.stderr());
    // weighting S on as many outputs as there are inputs works, and so does the four-block problem
    t.args(&["hinf", "tall.json", "--ws", WS, "--ws", "0", "--wks", "1", "-o", "k.json"]).success();
    t.args(&["hinf", "tall.json", "--problem", "four-block", "--wy", "1", "--wu", "0.1", "-o", "k4.json"])
        .success();
}

/// The thesis' 2×2 hydraulics (discrete, 1 kHz) with a full H∞ controller: every stage that
/// takes a controller takes it, and agrees with a direct computation.
#[test]
fn a_full_hinf_controller_is_analysed_and_simulated_like_any_other() {
    let mut t = Test::new();
    t.fixture("hydraulics/plant.json", "g.json");
    t.args(&["hinf", "g.json", "--ws", "tf(0.5, 43.98; 1, 0.04398)", "--wks", "0.05", "-o", "k.json"])
        .success();
    let g = StateSpace::read(&t.path("g.json")).unwrap();
    let k = StateSpace::read(&t.path("k.json")).unwrap();
    assert!(k.n_states() >= 4 && k.domain == g.domain, "order {}", k.n_states());
    assert!(
        k.d[(0, 1)].abs() + k.c.row(0).norm() > 0.0
            && k.eval_at(C64::new(0.9, 0.1)).unwrap()[(0, 1)].norm() > 1e-6,
        "a full (coupled) controller"
    );
    // S and T on FRFs made from the model: loopshape vs (I + GK)⁻¹ directly
    t.cmd("model bode g.json --fmin 0.1 --fmax 400 --points 60 -o g.frf.json").success();
    // the criterion on those FRFs: below γ (the lines bound the norm from below), no warning
    let d = t
        .args(&[
            "hinf",
            "g.json",
            "--ws",
            "tf(0.5, 43.98; 1, 0.04398)",
            "--wks",
            "0.05",
            "--frf",
            "g.frf.json",
            "-o",
            "k.json",
        ])
        .success();
    assert!(d.stderr().contains("on g.frf.json:") && !d.stderr().contains("warning"), "{}", d.stderr());
    let d = t.cmd("loopshape g.frf.json --controller k.json --closed-loop-frfs -o ls.json").success();
    assert!(d.stderr().contains("full controller"), "{}", d.stderr());
    let freq = crate::support::nums(&d.json("g.frf.json")["freq_hz"]);
    for (name, which) in [("ls-cl/g.frf-S.json", 0), ("ls-cl/g.frf-T.json", 1)] {
        let f = d.json(name);
        let mut worst: f64 = 0.0;
        for (l, &hz) in freq.iter().enumerate() {
            let z = g.domain.point(hz);
            let gk = g.eval_at(z).unwrap() * k.eval_at(z).unwrap();
            let s = (nalgebra::DMatrix::<C64>::identity(2, 2) + &gk).try_inverse().unwrap();
            let want = if which == 0 { s.clone() } else { &gk * &s };
            for o in 0..2 {
                for i in 0..2 {
                    let got =
                        C64::new(f["re"][o][i][l].as_f64().unwrap(), f["im"][o][i][l].as_f64().unwrap());
                    worst = worst.max((got - want[(o, i)]).norm() / want.norm());
                }
            }
        }
        assert!(worst <= 1e-9, "{name}: {worst:e}");
    }
    // simulate with it: a step on the first reference, against the closed-loop recursion
    let n = 400;
    let mut csv = String::from("t,r1,r2\n");
    for i in 0..n {
        csv += &format!("{},{},0\n", i as f64 * 0.001, if i >= 10 { 1.0 } else { 0.0 });
    }
    t.write("r.csv", csv);
    let d = t.cmd("simulate --plant g.json --controller k.json --reference r.csv -o y.csv").success();
    let y = d.csv("y.csv");
    let (pp, ps) = (y.col("pp"), y.col("ps"));
    let (mut xp, mut xk) =
        (nalgebra::DVector::<f64>::zeros(g.n_states()), nalgebra::DVector::<f64>::zeros(k.n_states()));
    let mut worst: f64 = 0.0;
    for i in 0..n {
        let yv = &g.c * &xp;
        let r = nalgebra::DVector::from_row_slice(&[if i >= 10 { 1.0 } else { 0.0 }, 0.0]);
        let e = &r - &yv;
        let u = &k.c * &xk + &k.d * &e;
        worst = worst.max((pp[i] - yv[0]).abs()).max((ps[i] - yv[1]).abs());
        xp = &g.a * &xp + &g.b * &u;
        xk = &k.a * &xk + &k.b * &e;
    }
    assert!(worst <= 1e-9, "simulate vs the closed-loop recursion: {worst:e}");
    // and the robust-stability check takes it too
    t.fixture("hydraulics/uncertainty.json", "unc.json");
    t.cmd("uncertainty check unc.json --controller k.json -o rs.json").success();
    // exported to C: the compiled code equals the controller's state space to 1e-9
    let d = t.cmd("loopshape export k.json -o kx.json").success();
    let kx = d.json("kx.json");
    valid(&schema("discrete-controller@2.json"), &kx, "exported H∞ controller");
    crate::support::c_controller_matches_its_state_space(&mut t, "kx", &kx, 2000, "H∞ (discrete)");
    // the JSON's state space is the controller itself
    let back = frfkit::control::AnyController::read(&t.path("kx.json")).unwrap().design.full.unwrap();
    for hz in [0.3, 7.0, 120.0] {
        let z = k.domain.point(hz);
        let (a, b) = (k.eval_at(z).unwrap(), back.eval_at(z).unwrap());
        assert!((a - &b).norm() <= 1e-12 * b.norm(), "{hz} Hz");
    }
    // a continuous controller needs a rate; a discrete one at another rate is refused
    t.cmd("loopshape export k.json --fs 500 -o k2.json").fails(
        2,
        &["1000 Hz", "500 Hz"],
        &["k2.json", "k2.c"],
    );
}

#[test]
fn a_continuous_hinf_controller_exports_at_a_given_rate() {
    let mut t = Test::new();
    t.write("g.json", PLANT);
    t.args(&["hinf", "g.json", "--ws", WS, "--wks", "1", "-o", "k.json"]).success();
    t.cmd("loopshape export k.json -o kc.json").fails(2, &["give --fs"], &["kc.json"]);
    let d = t.cmd("loopshape export k.json --fs 200 --discretize tustin -o kc.json").success();
    let kc = d.json("kc.json");
    crate::support::c_controller_matches_its_state_space(&mut t, "kc", &kc, 1000, "H∞ (Tustin at 200 Hz)");
}

#[test]
fn compare_gives_every_controller_the_analysis_it_gets_alone() {
    let mut t = Test::new();
    t.fixture("hydraulics/plant.json", "g.json");
    t.fixture("hydraulics/controller-slc.json", "slc.json");
    // the same SLC design exported as a discrete state space (FOH at 1 kHz, as the design says)
    t.fixture("hydraulics/controller-slc-1khz.json", "slcx.json");
    t.args(&["hinf", "g.json", "--ws", "tf(0.5, 43.98; 1, 0.04398)", "--wks", "0.05", "-o", "k.json"])
        .success();
    t.cmd("model bode g.json --fmin 0.1 --fmax 400 --points 60 -o g.frf.json").success();
    let common = "--model g.json --step-time 1";
    let d = t
        .cmd(&format!(
            "loopshape g.frf.json --controller k.json --compare slc.json --compare slcx.json {common} -o a.json --plot"
        ))
        .success();
    assert!(d.stderr().contains("comparison of the controllers"), "{}", d.stderr());
    assert!(d.path_exists("a-compare-t.svg") && d.path_exists("a-step.svg"));
    let a = d.json("a.json");
    valid(&schema("loopshape@1.json"), &a, "a loopshape analysis with --compare");
    let b = t
        .cmd(&format!("loopshape g.frf.json --controller slc.json {common} -o b.json"))
        .success()
        .json("b.json");
    let c = t
        .cmd(&format!("loopshape g.frf.json --controller k.json {common} -o c.json"))
        .success()
        .json("c.json");
    // the design and each compared controller get exactly what they get when analysed alone
    let cmp = &a["compared"][0];
    assert_eq!(cmp["controller"], "slc.json");
    for (x, y, what) in [
        (&a["closed_loop"], &c["closed_loop"], "design: closed loop"),
        (&a["loops"], &c["loops"], "design: loops"),
        (&a["time_domain"]["metrics"], &c["time_domain"]["metrics"], "design: steps"),
        (&cmp["closed_loop"], &b["closed_loop"], "compared: closed loop"),
        (&cmp["loops"], &b["loops"], "compared: loops"),
        (&cmp["step_metrics"], &b["time_domain"]["metrics"], "compared: steps"),
        (&cmp["max_pole_abs"], &b["time_domain"]["max_pole_abs"], "compared: poles"),
    ] {
        assert_eq!(x, y, "{what}");
    }
    // its step responses are the ones of its own analysis, sample for sample
    let (sa, sb) =
        (crate::support::Csv::read(&t.path("a-step.csv")), crate::support::Csv::read(&t.path("b-step.csv")));
    for (i, j) in [(1, 1), (1, 2), (2, 1), (2, 2)] {
        assert_eq!(sa.col(&format!("slc.json: y{i}<-r{j}")), sb.col(&format!("design: y{i}<-r{j}")));
    }
    // one controller in two files (blocks evaluated by FOH, its exported state space): the same
    // closed loop and steps to 1e-9
    let (p0, p1) = (&a["compared"][0], &a["compared"][1]);
    let close = |x: &serde_json::Value, y: &serde_json::Value, what: &str| {
        let f = |v: &serde_json::Value| v.as_f64().map_or_else(|| crate::support::nums(v), |x| vec![x]);
        let (u, v) = (f(x), f(y));
        assert_eq!(u.len(), v.len(), "{what}");
        for (p, q) in u.iter().zip(&v) {
            assert!((p - q).abs() <= 1e-9 * p.abs().max(1.0), "{what}: {p} vs {q}");
        }
    };
    for k in ["s", "t", "ks", "sg"] {
        close(&p0["closed_loop"][0]["peaks"][k]["value"], &p1["closed_loop"][0]["peaks"][k]["value"], k);
    }
    for i in 0..2 {
        for j in 0..2 {
            for m in ["peak", "error_2norm", "error_inf", "final_value"] {
                close(&p0["step_metrics"][i][j][m], &p1["step_metrics"][i][j][m], m);
            }
        }
    }
    assert!(a["time_domain"]["max_pole_abs"].as_f64().unwrap() < 1.0);
    assert!(p0["max_pole_abs"].as_f64().unwrap() < 1.0);
    // a controller for other channels: one line naming it, nothing written
    t.write("other.json", std::fs::read_to_string(t.path("slc.json")).unwrap().replace("\"pp\"", "\"p1\""));
    t.cmd(&format!(
        "loopshape g.frf.json --controller k.json --compare other.json {common} -o e.json --plot"
    ))
    .fails(1, &["other.json", "the controller is for"], &["e.json", "e-step.csv", "e-compare-t.svg"]);
}

#[test]
fn the_gamma_bracket_says_only_what_was_proved_and_a_reduced_controller_carries_its_hankel_values() {
    // issue 36: with --gamma-range LO:HI above the optimum (γ_opt ≈ 1.366) the info line claimed
    // γ_opt in (LO, …]; the lower end is what a failed γ proved (here the D₁₁ floor, 0)
    let mut t = Test::new();
    t.write("g.json", PLANT);
    let d = t
        .args(&["hinf", "g.json", "--ws", WS, "--wks", "1", "--gamma-range", "2:3", "-o", "k.json"])
        .success();
    let line = d.stderr().lines().find(|l| l.contains("γ_opt in")).unwrap().to_string();
    let lower: f64 = line.split("γ_opt in (").nth(1).unwrap().split(',').next().unwrap().parse().unwrap();
    assert!(lower < 1.3659, "{line}");
    // --order: the reduced controller's file holds the Hankel values and the bound, and its
    // error against the full controller lies between σ_{r+1} and 2Σσ
    t.args(&["hinf", "g.json", "--ws", WS, "--wks", "1", "-o", "full.json"]).success();
    let d = t.args(&["hinf", "g.json", "--ws", WS, "--wks", "1", "--order", "2", "-o", "k2.json"]).success();
    let k2 = d.json("k2.json");
    valid(&schema("model@1.json"), &k2, "reduced controller");
    let red = &k2["reduction"];
    assert_eq!(red["method"], "balanced-truncation");
    assert_eq!(red["states"], 2);
    let hsv: Vec<f64> =
        red["hankel_singular_values"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let n = red["states_before"].as_u64().unwrap() as usize;
    assert_eq!(hsv.len(), n);
    let bound = red["bound"].as_f64().unwrap();
    assert!((bound - 2.0 * hsv[2..].iter().sum::<f64>()).abs() <= 1e-12 * bound);
    let syn = &k2["synthesis"];
    assert_eq!((syn["order"].as_u64(), syn["full_order"].as_u64()), (Some(2), Some(n as u64)));
    assert_eq!(syn["truncation_bound"].as_f64(), Some(bound));
    let (full, k2) =
        (StateSpace::read(&t.path("full.json")).unwrap(), StateSpace::read(&t.path("k2.json")).unwrap());
    let err = frfkit::lti::norms::hinf_norm(&full.minus(&k2).unwrap()).unwrap().value;
    assert!(
        err >= hsv[2] * (1.0 - 1e-6) && err <= bound * (1.0 + 1e-6),
        "{err} not in [{}, {bound}]",
        hsv[2]
    );
}
