//! `frfkit loopshape` on loops with known margins, and chained after `decouple`.

use crate::formats::{schema, valid};
use crate::support::Test;

#[test]
fn analytic_loop_through_model_bode_has_the_textbook_margins() {
    // P(s) = 10/((s + 1)(s + 5)) with C = 1/s: L = 10/(s(s + 1)(s + 5)), GM = 3 at √5 rad/s
    let mut t = Test::new();
    t.write("p.json", r#"{"schema": "frfkit/model@1", "domain": "continuous", "transfer_function": {"num": [10], "den": [1, 6, 5]}}"#);
    let (lo, hi) = (0.01 / std::f64::consts::TAU, 100.0 / std::f64::consts::TAU);
    t.args(&[
        "model",
        "bode",
        "p.json",
        "--fmin",
        &lo.to_string(),
        "--fmax",
        &hi.to_string(),
        "--points",
        "400",
        "-o",
        "p.frf.json",
    ])
    .success();
    let d = t.args(&["loopshape", "p.frf.json", "--loop", "1=int", "-o", "l.json", "--plot"]).success();
    let l = d.json("l.json");
    valid(&schema("loopshape@1.json"), &l, "loopshape");
    let w = &l["loops"][0]["worst"];
    let gm = w["gain_margin"]["value"]["gain_margin_db"].as_f64().unwrap();
    assert!((gm - 20.0 * 3f64.log10()).abs() < 1e-4, "{gm}");
    let f = w["gain_margin"]["value"]["f_hz"].as_f64().unwrap();
    assert!((f * std::f64::consts::TAU - 5f64.sqrt()).abs() < 1e-5);
    let err = d.stderr();
    assert!(err.contains("GM") && err.contains("9.54 dB") && err.contains("PM"), "{err}");
    for svg in ["l-loop1.svg", "l-loop1-nyquist.svg", "l-loop1-st.svg"] {
        assert!(d.path_exists(svg), "{svg}");
    }
    // the same controller discretised at 1 kHz by FOH changes the margins only slightly
    let d =
        t.args(&["loopshape", "p.frf.json", "--loop", "1=int", "--fs", "1000", "-o", "ld.json"]).success();
    let gmd =
        d.json("ld.json")["loops"][0]["worst"]["gain_margin"]["value"]["gain_margin_db"].as_f64().unwrap();
    assert!((gmd - gm).abs() < 0.05, "{gmd} vs {gm}");
}

#[test]
fn decoupled_frfs_chain_into_loopshape() {
    // decouple the hydraulic estimate, then close both loops of G·T_u: once through the
    // decoupling file (T_u applied to G) and once on the decoupled FRF with T_y = I — the same
    // loops, hence the same margins
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf.json", "est.json");
    t.cmd("decouple est.json --method optimal --ty identity -o dec.json").success();
    let loops = ["--loop", "1=0.002 * pi(0.5) * lp1(30)", "--loop", "2=0.004 * pi(0.5) * lp1(30)"];
    let d = t
        .args(&["loopshape", "est.json", "--decoupling", "dec.json"])
        .args(&loops)
        .args(&["-o", "a.json"])
        .success();
    let a = d.json("a.json");
    valid(&schema("loopshape@1.json"), &a, "loopshape with decoupling");
    let d = t.args(&["loopshape", "dec-frfs/est.json"]).args(&loops).args(&["-o", "b.json"]).success();
    let b = d.json("b.json");
    for k in 0..2 {
        for key in ["ms", "mt"] {
            let (x, y) = (
                a["loops"][k]["worst"][key]["value"]["value"].as_f64().unwrap(),
                b["loops"][k]["worst"][key]["value"]["value"].as_f64().unwrap(),
            );
            assert!((x - y).abs() < 1e-12 * x, "loop {k} {key}: {x} vs {y}");
        }
    }
}

#[test]
fn bad_loops_are_refused() {
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf.json", "est.json");
    t.cmd("loopshape est.json --loop 3=int -o l.json").fails(2, &["loop index must be 1..2"], &["l.json"]);
    t.cmd("loopshape est.json --loop 1=polee(3) -o l.json").fails(
        2,
        &["loop 1: unknown block 'polee'", "(--loop)"],
        &["l.json"],
    );
    t.cmd("loopshape est.json --loop 1=int --loop 1=int -o l.json").fails(
        2,
        &["loop 1 is given twice (--loop)"],
        &["l.json"],
    );
    t.cmd("loopshape est.json --loop 1=delay(0.0015) --fs 1000 -o l.json").fails(
        2,
        &["whole number of samples"],
        &["l.json"],
    );
    t.cmd("loopshape est.json --loop 1=int --fs 20 -o l.json").fails(
        2,
        &["above the Nyquist frequency"],
        &["l.json"],
    );
}

#[test]
fn sequential_loop_closing_uses_the_equivalent_plant() {
    let mut t = Test::new();
    // a triangular plant (no path from u1 to y2): closing loop 2 leaves G_eq = G11
    t.write(
        "tri.json",
        r#"{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u1", "u2"], "outputs": ["y1", "y2"],
            "state_space": {"a": [[-1, 0], [0, -5]], "b": [[1, 2], [0, 5]], "c": [[1, 1], [0, 1]], "d": [[0, 0], [0, 0]]}}"#,
    );
    t.cmd("model bode tri.json --fmin 0.01 --fmax 20 --points 200 -o tri.frf.json").success();
    let loops = ["--loop", "1=3 * pi(0.2)", "--loop", "2=2 * pi(0.5)"];
    let a =
        t.args(&["loopshape", "tri.frf.json"]).args(&loops).args(&["-o", "a.json"]).success().json("a.json");
    let b = t
        .args(&["loopshape", "tri.frf.json", "--close", "2"])
        .args(&loops)
        .args(&["-o", "b.json"])
        .success()
        .json("b.json");
    let loop1 = |v: &serde_json::Value| {
        v["loops"].as_array().unwrap().iter().find(|l| l["index"] == 1).unwrap().clone()
    };
    assert_eq!(loop1(&b)["closed_before"], serde_json::json!([2]));
    let (x, y) = (
        loop1(&a)["worst"]["ms"]["value"]["value"].as_f64().unwrap(),
        loop1(&b)["worst"]["ms"]["value"]["value"].as_f64().unwrap(),
    );
    assert!((x - y).abs() < 1e-12 * x, "{x} vs {y}");
    // the hydraulic plant couples both ways: closing loop 2 changes what loop 1 sees
    t.fixture("hydraulics/estimated-frf.json", "est.json");
    let loops = ["--loop", "1=0.1 * pi(15.9)", "--loop", "2=0.1 * pi(15.9)"];
    let d = t.args(&["loopshape", "est.json", "--close", "2"]).args(&loops).args(&["-o", "h.json"]).success();
    let h = d.json("h.json");
    valid(&schema("loopshape@1.json"), &h, "SLC");
    assert_eq!(h["loops"][0]["index"], 2, "the closed loop comes first");
    assert!(d.stderr().contains("equivalent plant with loop(s) [2] closed"), "{}", d.stderr());
    let d0 =
        t.args(&["loopshape", "est.json"]).args(&loops).args(&["-o", "h0.json"]).success().json("h0.json");
    let (x, y) = (
        loop1(&d0)["worst"]["ms"]["value"]["value"].as_f64().unwrap(),
        loop1(&h)["worst"]["ms"]["value"]["value"].as_f64().unwrap(),
    );
    assert!((x - y).abs() > 1e-3 * x, "{x} vs {y}");
    t.cmd("loopshape est.json --loop 1=int --close 2 -o x.json").fails(
        2,
        &["closing order: loop 2 has no controller (--close)"],
        &["x.json"],
    );
}

/// The hydraulic SLC design of eqs. (5.12)/(5.14) on the decoupled estimate, saved as a
/// controller file.
fn slc_design(t: &mut Test, extra: &[&str]) -> crate::support::Done {
    t.fixture("hydraulics/estimated-frf.json", "est.json");
    t.fixture("hydraulics/decoupling.json", "dec.json");
    t.args(&[
        "loopshape",
        "est.json",
        "--decoupling",
        "dec.json",
        "--fs",
        "1000",
        "--close",
        "2",
        "--loop",
        "2=6e3 * pole(20) * pole(40) * pi(0.63)",
        "--loop",
        "1=5e3 * pole(20) * pole(40) * pi(0.63) * delay(0.002)",
        "--save-controller",
        "k.json",
        "-o",
        "slc.json",
    ])
    .args(extra)
    .success()
}

#[test]
fn exported_c_controller_matches_the_state_space_simulation() {
    let mut t = Test::new();
    slc_design(&mut t, &[]);
    valid(&schema("controller@1.json"), &t.run().json("k.json"), "controller file");
    for method in ["foh", "zoh", "tustin"] {
        let d = t.args(&["loopshape", "export", "k.json", "--discretize", method, "-o", "kd.json"]).success();
        let kd = d.json("kd.json");
        valid(&schema("discrete-controller@2.json"), &kd, "discrete controller");
        assert!(d.path_exists("kd.c") && d.path_exists("kd.h"));
        // the C code on a unit step of each error input, 3000 samples, against the JSON's
        // state space
        crate::support::c_controller_matches_its_state_space(&mut t, "kd", &kd, 3000, method);
        // 17 significant digits in the source
        let src = String::from_utf8(t.run().bytes("kd.c")).unwrap();
        let coeffs: Vec<&str> = src
            .split(|c: char| c.is_whitespace() || c == ',' || c == '{' || c == '}' || c == ';')
            .filter(|w| {
                w.contains('.') && w.contains('e') && w.starts_with(|c: char| c == '-' || c.is_ascii_digit())
            })
            .collect();
        assert!(coeffs.len() > 10, "{coeffs:?}");
        for w in coeffs {
            let mantissa = w.trim_start_matches('-').split('e').next().unwrap();
            assert_eq!(mantissa.len(), 18, "17 significant digits: {w}");
        }
    }
    t.cmd("loopshape export k.json -o bad.json --name 9x").fails(
        2,
        &["not a C identifier"],
        &["bad.json", "bad.c"],
    );
}

#[test]
fn controller_files_round_trip_and_are_checked() {
    let mut t = Test::new();
    let a = slc_design(&mut t, &[]).json("slc.json");
    let b = t.cmd("loopshape est.json --controller k.json -o again.json").success().json("again.json");
    assert_eq!(a["loops"], b["loops"], "the controller file reproduces the design");
    let mut k: serde_json::Value = t.run().json("k.json");
    k["loops"][0]["num"][0] = serde_json::json!(1.0);
    t.write("edited.json", serde_json::to_string(&k).unwrap());
    t.cmd("loopshape est.json --controller edited.json -o e.json").fails(
        1,
        &["edited.json", "are not those of expr"],
        &["e.json"],
    );
    t.cmd("loopshape est.json --controller k.json --loop 1=int -o e.json").fails(
        2,
        &["cannot be used with"],
        &["e.json"],
    );
}

#[test]
fn mimo_closed_loop_verdict_follows_the_closed_loop_poles() {
    // the hydraulic plant (discrete, 1 kHz) on a dense grid up to Nyquist; the eq. 5.12 structure
    // at the design gain is stable, at 200× the gain unstable — checked against the eigenvalues of
    // the closed loop built from the same model
    let mut t = Test::new();
    t.fixture("hydraulics/plant.json", "plant.json");
    t.cmd("model bode plant.json --fmin 0.01 --fmax 499.9 --points 3000 -o g.json").success();
    for (gain, stable) in [(1.0, true), (200.0, false)] {
        let k2 = format!("2={} * pole(20) * pole(40) * pi(0.63)", 6e3 * gain);
        let k1 = format!("1={} * pole(20) * pole(40) * pi(0.63)", 5e3 * gain);
        let d = t
            .args(&[
                "loopshape",
                "g.json",
                "--fs",
                "1000",
                "--loop",
                &k1,
                "--loop",
                &k2,
                "--model",
                "plant.json",
            ])
            .args(&["-o", "l.json", "--plot", "--save-controller", "k.json", "--closed-loop-frfs"])
            .success();
        // the closed-loop FRFs: S + T = I at every line, and the |T_ij| peaks are those reported
        let s = frfkit::frf::Frf::read(&t.path("l-cl/g-S.json")).unwrap();
        let tt = frfkit::frf::Frf::read(&t.path("l-cl/g-T.json")).unwrap();
        for (k, (a, b)) in s.response.iter().zip(&tt.response).enumerate() {
            let diag = (k / s.freq_hz.len()).is_multiple_of(3); // [o][i][f] with 2×2: elements 0 and 3
            let want = if diag { 1.0 } else { 0.0 };
            assert!((a + b - frfkit::C64::new(want, 0.0)).norm() < 1e-9, "line {k}");
        }
        assert_eq!(tt.inputs, vec!["r_pp", "r_ps"]);
        for name in ["g-KS.json", "g-SG.json"] {
            assert!(t.path("l-cl").join(name).exists());
        }
        let l = d.json("l.json");
        valid(&schema("loopshape@1.json"), &l, "MIMO loopshape");
        let v = &l["closed_loop"][0]["nyquist"];
        assert_eq!(v["stable"], stable, "{v}");
        assert_eq!(v["integrators"], 2);
        // closed-loop poles from the model and the same discretised controllers
        let cf = frfkit::control::ControllerFile::read(&t.path("k.json")).unwrap();
        let design = cf.to_design().unwrap();
        let plant = frfkit::lti::StateSpace::read(&t.path("plant.json")).unwrap();
        let cl = frfkit::loopshape::time::design_loop(&design, &plant, frfkit::lti::Method::Foh).unwrap();
        let rhp = cl.dense().expect("short delays").poles().iter().filter(|p| p.norm() > 1.0).count() as i64;
        assert_eq!(v["closed_loop_unstable"].as_i64().unwrap(), rhp, "{v}");
        assert_eq!(rhp == 0, stable);
        for svg in ["l-t.svg", "l-det.svg", "l-step.svg"] {
            assert!(d.path_exists(svg), "{svg}");
        }
        if !stable {
            assert!(d.stderr().contains("UNSTABLE") && d.stderr().contains("diverge"), "{}", d.stderr());
        }
    }
}

#[test]
fn step_matrix_and_gain_tuning_on_the_model() {
    let mut t = Test::new();
    t.fixture("hydraulics/fitted-model.json", "m.json");
    let d = slc_design(
        &mut t,
        &[
            "--model",
            "m.json",
            "--step-gains",
            "1=0.5,3",
            "--tune-gains",
            "1,1,1,1",
            "--min-pm",
            "60",
            "--intervals",
            "50",
            "--plot",
        ],
    );
    let l = d.json("slc.json");
    valid(&schema("loopshape@1.json"), &l, "loopshape with time domain");
    let td = &l["time_domain"];
    let m = &td["metrics"];
    for i in 0..2 {
        assert!(
            (m[i][i]["final_value"].as_f64().unwrap() - 1.0).abs() < 1e-3,
            "integral action: {}",
            m[i][i]
        );
        assert!(m[i][i]["rise_time_s"].as_f64().unwrap() > 0.0);
    }
    // the CSV holds the design and both gain variants plus the tuned loop: 1 + 4·4 columns
    let csv = d.csv(td["csv"].as_str().unwrap());
    assert_eq!(csv.col("time").len(), td["samples"].as_u64().unwrap() as usize);
    assert!(csv.col("C1 ×3: y2<-r1").iter().any(|v| v.abs() > 0.0));
    let tu = &l["tuning"];
    assert!(tu["cost"].as_f64().unwrap() < tu["cost_start"].as_f64().unwrap());
    // the constraint holds on every loop at the optimum (to the optimiser's tolerance)
    for lp in tu["loops"].as_array().unwrap() {
        let pm = lp["worst"]["phase_margin"]["value"]["phase_margin_deg"].as_f64().unwrap();
        assert!(pm > 59.5, "{pm}");
    }
    let iv = &l["loops"][0]["intervals"][0];
    let p = crate::support::nums(&iv["phase_margin_deg"]);
    let pm = l["loops"][0]["worst"]["phase_margin"]["value"]["phase_margin_deg"].as_f64().unwrap();
    assert!(p[0] < pm && pm < p[1], "{p:?} around {pm}");
    assert!(d.stderr().contains("gain tuning (eq. 5.15") && d.stderr().contains("peak interaction"));
    // the saved controller is the tuned one
    let k = t.run().json("k.json");
    assert!(k["loops"][0]["expr"].as_str().unwrap().contains(" * 5e3"), "{}", k["loops"][0]["expr"]);
    t.cmd("loopshape est.json --loop 1=int --tune-gains 1,1 -o x.json").fails(2, &["--model"], &["x.json"]);
}

#[test]
fn a_crossing_exactly_at_a_line_and_a_disk_reaching_the_origin() {
    // issue 36: a loop whose phase is exactly −180° at one of its lines got "no phase
    // crossover in the data" (gain margin absent, i.e. infinite); L = 1/s's disk margin printed
    // its zero lower gain as "-6000.00 dB". L = 4/(s(s + 1)(s + 2)): −180° at ω = √2 where
    // |L| = 2/3 (GM = 1.5); the line there holds L exactly real
    let w0 = 2f64.sqrt();
    let f0 = w0 / std::f64::consts::TAU;
    let mut rows = String::from("freq_hz,y/u.re,y/u.im\n");
    for k in -20i32..=20 {
        let f = f0 * 10f64.powf(k as f64 / 10.0);
        let s = frfkit::C64::new(0.0, std::f64::consts::TAU * f);
        let mut l = 4.0 / (s * (s + 1.0) * (s + 2.0));
        if k == 0 {
            l = frfkit::C64::new(-2.0 / 3.0, 0.0);
        }
        rows.push_str(&format!("{f},{},{}\n", l.re, l.im));
    }
    let mut t = Test::new();
    t.write("l.csv", rows);
    let d = t.cmd("loopshape l.csv --loop 1=tf(1;1) -o m.json").success();
    let m = d.json("m.json");
    let gm = &m["loops"][0]["per_frf"][0]["gain_margin"];
    assert!((gm["gain_margin"].as_f64().unwrap() - 1.5).abs() < 1e-12, "{gm}");
    assert!((gm["f_hz"].as_f64().unwrap() - f0).abs() < 1e-12 * f0, "{gm}");
    assert!(!d.stderr().contains("no phase crossover"), "{}", d.stderr());
    let mut rows = String::from("freq_hz,y/u.re,y/u.im\n");
    for k in 0..50 {
        let f = 0.01 * 10f64.powf(k as f64 / 12.25);
        let g = frfkit::C64::new(0.0, std::f64::consts::TAU * f).inv();
        rows.push_str(&format!("{f},{},{}\n", g.re, g.im));
    }
    t.write("int.csv", rows);
    let d = t.cmd("loopshape int.csv --loop 1=tf(1;1) -o i.json").success();
    assert!(d.stderr().contains("gain 0 (−∞ dB) … ∞"), "{}", d.stderr());
    assert_eq!(d.json("i.json")["loops"][0]["per_frf"][0]["disk"]["gain_lower"], 0.0);
}

#[test]
fn a_dense_noisy_loop_gets_a_few_warnings_and_plots_under_a_megabyte() {
    // issue 36: on a noisy 10⁵-line loop the Nyquist SVG was 1.24 MB with arrows along the
    // noise, and loopshape printed ~150 spurious gain-crossing warnings (and one per line pair
    // for the det(I + L) phase): now a noise band is one warning, and every figure stays under
    // a megabyte
    let n = 100_000;
    let mut rows = String::with_capacity(n * 60);
    rows.push_str("freq_hz,y/u.re,y/u.im\n");
    let mut seed = 12345u64;
    let mut gauss = || {
        // xorshift + Box–Muller: deterministic, no RNG crate
        let mut u = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            ((seed >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (a, b) = (u(), u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    };
    for k in 0..n {
        let f = 0.1 * 1000f64.powf(k as f64 / (n - 1) as f64);
        let s = frfkit::C64::new(0.0, std::f64::consts::TAU * f);
        let l = 20.0 / (s * (1.0 + s / 30.0)) * frfkit::C64::new(1.0 + 0.3 * gauss(), 0.3 * gauss());
        rows.push_str(&format!("{f},{},{}\n", l.re, l.im));
    }
    let mut t = Test::new();
    t.write("dense.csv", rows);
    let d = t.cmd("loopshape dense.csv --loop 1=tf(1;1) -o l.json --plot").success();
    let err = d.stderr();
    let warnings = err.lines().filter(|l| l.contains("warning")).count();
    assert!(warnings <= 10, "{warnings} warnings:\n{err}");
    assert!(err.contains("a noise band, not crossovers"), "{err}");
    for svg in ["l-loop1.svg", "l-loop1-nyquist.svg", "l-det.svg", "l-loop1-st.svg", "l-t.svg"] {
        let size = d.bytes(svg).len();
        assert!(size < 1_000_000, "{svg}: {size} bytes");
    }
}

/// Closed-loop poles in the right half plane of plant `g` (D = 0) under `u = K·(r − y)`:
/// the eigenvalues of `[[A − B·D_k·C, B·C_k], [−B_k·C, A_k]]` — the truth of the Nyquist count.
fn closed_loop_rhp(g: &frfkit::lti::StateSpace, k: &frfkit::lti::StateSpace) -> usize {
    let (n, m) = (g.n_states(), k.n_states());
    let mut a = nalgebra::DMatrix::<f64>::zeros(n + m, n + m);
    a.view_mut((0, 0), (n, n)).copy_from(&(&g.a - &g.b * &k.d * &g.c));
    a.view_mut((0, n), (n, m)).copy_from(&(&g.b * &k.c));
    a.view_mut((n, 0), (m, n)).copy_from(&(-&k.b * &g.c));
    a.view_mut((n, n), (m, m)).copy_from(&k.a);
    a.complex_eigenvalues().iter().filter(|z| z.re > 1e-9).count()
}

#[test]
fn the_nyquist_count_includes_the_controllers_unstable_poles() {
    // issue 37: a controller with a right-half-plane pole got "stable (P = 0, Z = 0)" — its own
    // poles were never counted — while the closed loop on the model has a pole at |z| = 1.0049.
    // Stable/unstable plant × stable/unstable controller, with the closed-loop eigenvalues
    // through the models as the truth; the unstable plant (s − 1)/((s − 2)(s + 1)) has its RHP
    // pole between the RHP zeros at 1 and ∞, so no stable controller stabilises it (parity
    // interlacing, Youla et al. 1974) and the H∞ controller `hinf` returns for it is unstable
    use frfkit::control::Controller;
    use frfkit::lti::StateSpace;
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "so.json");
    t.write(
        "pis.json",
        r#"{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y"],
            "transfer_function": {"num": [1, -1], "den": [1, -1, -2]}}"#,
    );
    t.cmd("model bode so.json --fmin 1e-4 --fmax 1e4 --points 3000 -o so.frf.json").success();
    t.cmd("model bode pis.json --fmin 1e-5 --fmax 1e5 --points 4000 -o pis.frf.json").success();
    t.args(&["hinf", "pis.json", "--ws", "tf(0.1;1,0.01)", "--wks", "0.1", "-o", "khinf.json"]).success();
    let khinf = StateSpace::read(&t.path("khinf.json")).unwrap();
    assert!(khinf.poles().iter().filter(|p| p.re > 0.0).count() >= 1, "{:?}", khinf.poles());
    let mut seen = [[false; 2]; 2];
    for (plant, p_plant, ctrl) in [
        ("so", 0, "1=tf(1e-3;1,-5)"),
        ("so", 0, "1=tf(1e-3;1,5)"),
        ("so", 0, "1=20 * tf(1;1,-2)"),
        ("pis", 1, "khinf.json"),
        ("pis", 1, "1=-3 * lp1(5)"),
        ("pis", 1, "1=tf(-3;1,-4)"),
    ] {
        let g = StateSpace::read(&t.path(&format!("{plant}.json"))).unwrap();
        let (k, flag) = match ctrl.strip_prefix("1=") {
            Some(expr) => (Controller::parse(expr).unwrap().state_space().unwrap(), format!("--loop {ctrl}")),
            None => (khinf.clone(), format!("--controller {ctrl}")),
        };
        let p_ctrl = k.poles().iter().filter(|p| p.re > 1e-9).count();
        let truth = closed_loop_rhp(&g, &k);
        let d = t
            .args(&["loopshape", &format!("{plant}.frf.json"), "--open-loop-unstable", &p_plant.to_string()])
            .args(&flag.split_once(' ').map(|(a, b)| vec![a, b]).unwrap())
            .args(&["-o", "l.json"])
            .success();
        let ny = &d.json("l.json")["closed_loop"][0]["nyquist"];
        let what = format!("{plant} with {ctrl}: {ny}\n{}", d.stderr());
        assert_eq!(ny["open_loop_unstable"], p_plant + p_ctrl, "{what}");
        assert_eq!(ny["closed_loop_unstable"], truth, "{what}");
        assert_eq!(ny["stable"], truth == 0, "{what}");
        seen[p_plant][usize::from(p_ctrl > 0)] = true;
    }
    assert!(seen.iter().flatten().all(|&s| s), "{seen:?}");
}
