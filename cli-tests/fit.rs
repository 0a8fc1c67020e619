//! `frfkit fit`: FRF files in, model files out, checked against models known exactly.

use crate::formats::{schema, valid};
use crate::support::{Test, nums};
use frfkit::C64;

/// The §3.9.1 line set.
const LINES_391: &str = "0.1:0.1:0.5,0.7:0.2:1.9,2.5,3:10,14,20,30,40";

fn poles(model: &serde_json::Value) -> Vec<C64> {
    model["fit"]["poles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| C64::new(p["re"].as_f64().unwrap(), p["im"].as_f64().unwrap()))
        .collect()
}

fn response(frf: &serde_json::Value, o: usize, i: usize) -> Vec<C64> {
    let re = nums(&frf["re"][o][i]);
    let im = nums(&frf["im"][o][i]);
    re.iter().zip(&im).map(|(&r, &m)| C64::new(r, m)).collect()
}

#[test]
fn noise_free_chain_model_bode_then_fit_recovers_the_plant() {
    // G(s) = 1/(s² + 5s + 100) at the §3.9.1 lines → continuous order-2 fit → its poles are
    // −2.5 ± j√93.75 within 1e-6, and its FRF reproduces the data within 1e-6
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json");
    t.args(&["model", "bode", "g.json", "--lines", LINES_391, "-o", "g.frf.json"]).success();
    let d = t.cmd("fit g.frf.json --order 2 -o fit.json --plot").success();
    let m = d.json("fit.json");
    valid(&schema("model@1.json"), &m, "fitted model");
    assert!(m["state_space"].is_object() && m["transfer_function"].is_object());
    let truth = C64::new(-2.5, 93.75f64.sqrt());
    let p = poles(&m);
    assert_eq!(p.len(), 2);
    for q in p {
        let t = if q.im > 0.0 { truth } else { truth.conj() };
        assert!((q - t).norm() < 1e-6 * t.norm(), "{q}");
    }
    assert!(m["fit"]["warnings"].as_array().unwrap().is_empty(), "{}", m["fit"]["warnings"]);
    assert!(m["fit"]["elements"][0]["rms_rel"].as_f64().unwrap() < 1e-6);
    assert!(d.stderr().contains("fit: order 2, 2 states, 25 lines"), "{}", d.stderr());
    let svg = String::from_utf8(d.bytes("fit.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("Residual [dB]"), "fit plot with its residual panel");
    let d = t.args(&["model", "bode", "fit.json", "--lines-of", "g.frf.json", "-o", "back.json"]).success();
    let (a, b) = (response(&d.json("g.frf.json"), 0, 0), response(&d.json("back.json"), 0, 0));
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).norm() < 1e-6 * x.norm(), "{x} vs {y}");
    }
}

#[test]
fn hydraulic_mimo_fit_in_the_discrete_domain_matches_eq_4_11() {
    let mut t = Test::new();
    t.fixture("hydraulics/plant.json", "hyd.json");
    t.args(&["model", "bode", "hyd.json", "--lines", "0.1:0.1:1.5,2:15,20:10:200", "-o", "hyd.frf.json"])
        .success();
    let d = t.cmd("fit hyd.frf.json --order 2 --domain discrete --fs 1000 -o fit.json").success();
    let m = d.json("fit.json");
    valid(&schema("model@1.json"), &m, "MIMO fit");
    assert_eq!(m["domain"], "discrete");
    assert_eq!(m["dt"].as_f64(), Some(0.001));
    assert!(m["transfer_function"].is_null(), "MIMO fits write the state space only");
    assert_eq!(m["state_space"]["a"].as_array().unwrap().len(), 2, "two states");
    // eigenvalues of A in eq. (4.11), from its trace and determinant
    let (tr, det): (f64, f64) = (0.9952 + 0.9812, 0.9952 * 0.9812 + 0.003555 * 0.00202);
    let disc = (tr * tr / 4.0 - det).sqrt();
    let mut want = [tr / 2.0 + disc, tr / 2.0 - disc];
    let mut got: Vec<f64> = poles(&m).iter().map(|p| p.re).collect();
    got.sort_by(|a, b| b.total_cmp(a));
    want.sort_by(|a, b| b.total_cmp(a));
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() < 1e-6, "{g} vs {w}");
    }
    assert!((want[0] - 0.99467).abs() < 1e-5 && (want[1] - 0.98173).abs() < 1e-5);
    for e in m["fit"]["elements"].as_array().unwrap() {
        assert!(e["max_rel"].as_f64().unwrap() < 1e-6, "{e}");
    }
}

#[test]
fn noisy_estimate_fits_and_a_too_high_order_warns() {
    let mut t = Test::new();
    t.fixture("second-order/estimated-frf.json", "est.json");
    let d = t.cmd("fit est.json --order 2 --domain discrete --fs 50 -o g2.json").success();
    let m = d.json("g2.json");
    let truth = (C64::new(-2.5, 93.75f64.sqrt()) * 0.02).exp();
    let q = poles(&m).into_iter().find(|p| p.im > 0.0).unwrap();
    assert!((q.ln() - truth.ln()).norm() / truth.ln().norm() < 0.02, "{q}");
    assert_eq!(m["fit"]["weighting"], "std");
    let d = t.cmd("fit est.json --order 8 --domain discrete --fs 50 -o g8.json").success();
    let m = d.json("g8.json");
    valid(&schema("model@1.json"), &m, "order-8 fit");
    assert!(poles(&m).iter().all(|p| p.norm() < 1.0), "stable");
    let warnings = m["fit"]["warnings"].as_array().unwrap();
    assert!(
        warnings.iter().any(|w| w.as_str().unwrap().contains("order is probably too high")),
        "{warnings:?}"
    );
    assert!(d.stderr().contains("warning: "), "{}", d.stderr());
    // --lines and --band restrict the fit
    let d = t.cmd("fit est.json --order 2 --lines 0.1:0.1:0.5,0.7:0.2:1.9,2.5,3:10 -o sub.json").success();
    assert_eq!(d.json("sub.json")["fit"]["lines"], 21);
    let d = t.cmd("fit est.json --order 2 --band 0.5:5 --weight 1:2=0.5 -o band.json").success();
    assert_eq!(d.json("band.json")["fit"]["freq_range_hz"][1].as_f64(), Some(5.0));
}

#[test]
fn ill_posed_fits_are_refused_and_write_nothing() {
    let mut t = Test::new();
    t.fixture("second-order/estimated-frf.json", "est.json");
    t.cmd("fit est.json --order 30 -o m.json").fails(2, &["est.json", "order 30", "lines"], &["m.json"]);
    t.cmd("fit est.json --order 2 --domain discrete -o m.json").fails(
        2,
        &["--domain discrete needs --fs"],
        &["m.json"],
    );
    t.cmd("fit est.json --order 2 --domain discrete --fs 10 -o m.json").fails(
        2,
        &["above the Nyquist frequency 5 Hz"],
        &["m.json"],
    );
    t.cmd("fit est.json --order 2 --lines 0.15 -o m.json").fails(
        2,
        &["0.15 Hz is not one of the FRF's"],
        &["m.json"],
    );
    t.cmd("fit est.json --order 2 --relative-degree 3 -o m.json").fails(
        2,
        &["relative degree 3 exceeds the order 2"],
        &["m.json"],
    );
    t.write("bad.json", br#"{"schema": "frfkit/frf@1", "inputs": ["u"], "outputs": ["y"], "freq_hz": [1, 2], "re": [[[1]]], "im": [[[0, 0]]]}"#);
    t.cmd("fit bad.json --order 1 -o m.json").fails(
        1,
        &["bad.json", "'re' must have shape [1][1][2]"],
        &["m.json"],
    );
    let text = std::fs::read_to_string(t.path("est.json")).unwrap();
    t.write("truncated.json", &text[..text.len() / 2]);
    t.cmd("fit truncated.json --order 2 -o m.json").fails(
        1,
        &["truncated.json", "invalid JSON"],
        &["m.json"],
    );
    // a good model is not overwritten by a failed run
    t.cmd("fit est.json --order 2 -o m.json").success();
    let before = std::fs::read(t.path("m.json")).unwrap();
    t.cmd("fit est.json --order 40 -o m.json").fails(2, &["order 40"], &[]);
    assert_eq!(before, std::fs::read(t.path("m.json")).unwrap());
}

#[test]
fn same_input_gives_byte_identical_models() {
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf.json", "est.json");
    let a = t.cmd("fit est.json --order 2 --domain discrete --fs 1000 -o a.json").success().bytes("a.json");
    let b = t.cmd("fit est.json --order 2 --domain discrete --fs 1000 -o a.json").success().bytes("a.json");
    assert_eq!(a, b);
}

#[test]
fn values_frequencies_and_weights_out_of_range_are_refused_not_a_panic() {
    // a value of 1e308, a frequency of 1e300 Hz, a std of 1e-200 and a weight of 1e300 made
    // the least-squares matrix overflow (exit 70, "internal error"); now a one-line data or
    // usage error names the line, and the documented edge (|H| = 1e50 with std 1e-50) fits
    let mut t = Test::new();
    t.fixture("second-order/estimated-frf.json", "e.json");
    let base: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t.path("e.json")).unwrap()).unwrap();
    let edit = |t: &mut Test, name: &str, f: &dyn Fn(&mut serde_json::Value)| {
        let mut v = base.clone();
        f(&mut v);
        t.write(name, v.to_string());
    };
    edit(&mut t, "big.json", &|v| v["re"][0][0][3] = serde_json::json!(1e308));
    edit(&mut t, "far.json", &|v| {
        let n = v["freq_hz"].as_array().unwrap().len();
        v["freq_hz"][n - 1] = serde_json::json!(1e300);
    });
    edit(&mut t, "tiny.json", &|v| v["std"][0][0][3] = serde_json::json!(1e-200));
    edit(&mut t, "edge.json", &|v| {
        v["re"][0][0][3] = serde_json::json!(1e50);
        v["std"][0][0][3] = serde_json::json!(1e-50);
    });
    t.cmd("fit big.json --order 2 -o x.json").fails(
        1,
        &["big.json: the response at y ← u at 0.4 Hz is (1e308, ", "beyond the FRF range"],
        &["x.json"],
    );
    t.cmd("fit far.json --order 2 -o x.json").fails(1, &["far.json: line 23 lies at 1e300 Hz"], &["x.json"]);
    t.cmd("fit tiny.json --order 2 -o x.json").fails(
        1,
        &["tiny.json", "or its std lies outside"],
        &["x.json"],
    );
    t.cmd("fit e.json --order 2 --weight 0:1=1e300 -o x.json").fails(
        2,
        &["weight factor 1e300", "(--weight)"],
        &["x.json"],
    );
    t.cmd("fit edge.json --order 2 -o x.json").success();
    t.cmd("fit edge.json --order 2 --weighting uniform --weight 0:1=1e50 -o x2.json").success();
}

/// A measured-like accelerance table (issue 36): one force, three outputs, modes 5.3, 7.1 and
/// 8.7 Hz (ζ 0.8–1.5 %), 267 lines 2–15 Hz, each output `0.1·s²·Σ φ_k/(s² + 2ζωs + ω²)`, with
/// complex noise of `noise` times the mean magnitude (a fixed pseudo-random sequence).
fn accelerance_table(noise: f64) -> String {
    let modes = [(5.3, 0.012), (7.1, 0.008), (8.7, 0.015)];
    let phi = [[0.9, 0.3, 0.28], [0.72, -0.45, -0.35], [0.27, 0.35, -0.7]];
    let freq: Vec<f64> = (0..267).map(|k| 2.0 + 13.0 * k as f64 / 266.0).collect();
    let h = |o: usize, f: f64| -> C64 {
        let s = C64::new(0.0, std::f64::consts::TAU * f);
        let sum: C64 = modes
            .iter()
            .zip(&phi[o])
            .map(|(&(fk, z), &p)| {
                let w = std::f64::consts::TAU * fk;
                p * s * s / (s * s + 2.0 * z * w * s + w * w)
            })
            .sum();
        0.1 * sum
    };
    let mean = freq.iter().flat_map(|&f| (0..3).map(move |o| h(o, f).norm())).sum::<f64>() / (3.0 * 267.0);
    // a Weyl sequence through a Box–Muller transform: deterministic, no RNG crate needed
    let mut k = 0u64;
    let mut gauss = || {
        k += 1;
        let u1 = ((k as f64 * 0.618_033_988_749_894_9) % 1.0).max(1e-12);
        let u2 = (k as f64 * 0.414_213_562_373_095) % 1.0;
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let mut out =
        String::from("freq_hz,a0/force.re,a0/force.im,a1/force.re,a1/force.im,a2/force.re,a2/force.im\n");
    for &f in &freq {
        out.push_str(&f.to_string());
        for o in 0..3 {
            let v = h(o, f) + C64::new(gauss(), gauss()) * (noise * mean);
            out.push_str(&format!(",{},{}", v.re, v.im));
        }
        out.push('\n');
    }
    out
}

#[test]
fn a_measured_structure_never_panics_and_gets_a_verdict_and_model_zeros() {
    // issue 36: orders 12–24 with the default relative degree panicked ("SVD of a matrix with a
    // non-finite entry", exit 70), order 24+ indexed out of range, and the zeros of high
    // orders were listed at exactly 0 + 0j
    let mut t = Test::new();
    t.write("acc.csv", accelerance_table(0.01));
    for (order, rho) in [(6, 2), (12, 1), (16, 2), (24, 1), (24, 0), (30, 0), (30, 2)] {
        let d = t
            .cmd(&format!("fit acc.csv --order {order} --relative-degree {rho} -o m{order}-{rho}.json"))
            .run();
        assert_eq!(d.out.status.code(), Some(0), "order {order}, ρ {rho}: {}", d.stderr());
        let m = d.json(&format!("m{order}-{rho}.json"));
        valid(&schema("model@1.json"), &m, "fitted model");
        assert!(m["fit"]["verdict"]["grade"].is_string(), "{}", m["fit"]);
        for e in m["fit"]["elements"].as_array().unwrap() {
            let exact_zero =
                e["zeros"].as_array().unwrap().iter().filter(|z| z["re"] == 0.0 && z["im"] == 0.0).count();
            assert_eq!(exact_zero, 0, "order {order}: {}", e["zeros"]);
        }
    }
    // the default relative degree (1) is wrong for an accelerance: graded, with a suggestion
    let d = t.cmd("fit acc.csv --order 6 -o wrong.json").success();
    let v = &d.json("wrong.json")["fit"]["verdict"];
    assert_ne!(v["grade"], "good", "{v}");
    assert_eq!(v["suggestion"]["relative_degree"], 0, "{v}");
    assert!(d.stderr().contains("relative degree 0 fits better"), "{}", d.stderr());
    // at relative degree 0 the three modes come back
    let d = t.cmd("fit acc.csv --order 6 --relative-degree 0 -o right.json").success();
    let m = d.json("right.json");
    let mut f: Vec<f64> =
        m["fit"]["modes"].as_array().unwrap().iter().map(|m| m["f_hz"].as_f64().unwrap()).collect();
    f.sort_by(f64::total_cmp);
    for (g, w) in f.iter().zip([5.3, 7.1, 8.7]) {
        assert!((g - w).abs() < 2e-3 * w, "{f:?}");
    }
}
