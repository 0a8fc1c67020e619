//! `frfkit simulate --variator` → `estimate-frf --op-mean` → `variator-fit` end to end, checked
//! against the simulated truth (σ_CMM(r_s) and the synthetic κ curve), and the errors for
//! operating points and equilibrium records that cannot be used.

use crate::support::{Test, repo};
use serde_json::Value;

/// The demo's σ_CMM(r_s) (src/cli/demo.rs `VARIATOR_SIGMA`).
const SIGMA: [(f64, f64); 6] =
    [(0.5, 0.004), (0.9, 0.0036), (1.0, 0.004), (1.1, 0.0047), (1.5, 0.009), (1.9, 0.013)];

/// Slope of the synthetic κ curve (fixtures/variator/kappa-true.json).
fn dln_kappa(r: f64) -> f64 {
    let t = (5.0 * r.ln()).tanh();
    (1.5 * (1.0 - t * t) + 0.2) / r
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn fitted_error(p: &Value) -> f64 {
    p["errors"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["fitted"] == true)
        .map(|e| f(&e["rms_log_error"]))
        .unwrap()
}

#[test]
fn the_demo_fit_recovers_the_simulated_truth() {
    // fixtures/variator/variator.json is what the demo writes (checked byte for byte by the demo
    // test): noisy simulations of the nonlinear CMM variator at six ratios, an equilibrium record
    let v: Value = serde_json::from_str(
        &std::fs::read_to_string(repo().join("fixtures/variator/variator.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(v["fitted_element"], serde_json::json!(["Fs", "xs"]));
    let cmm = v["cmm"]["points"].as_array().unwrap();
    assert_eq!(cmm.len(), 6);
    for (p, (rs, sigma)) in cmm.iter().zip(SIGMA) {
        assert!((f(&p["rs"]) - rs).abs() < 1e-3, "{}", p["rs"]);
        let got = f(&p["value"]);
        assert!((got / sigma - 1.0).abs() < 0.03, "r_s = {rs}: σ {got} vs {sigma}");
        // validated on all four elements at the noise level (std/|G| ≈ 2–5 %)
        for e in p["errors"].as_array().unwrap() {
            assert!(f(&e["rms_log_error"]) < 0.08, "r_s = {rs}: {e}");
        }
    }
    // the pole moves up near r_s = 1 (Figures 6.4, 6.6)
    let pole = |k: usize| f(&cmm[k]["pole_hz"]);
    assert!(pole(2) > 3.0 * pole(0) && pole(2) > 3.0 * pole(5));
    // the κ slope from the equilibrium record, away from the ends
    let c = &v["kappa"]["curve"];
    assert!(v["kappa"]["points"].as_array().unwrap().len() >= 90);
    let mut checked = 0;
    for (r, d) in c["rs"].as_array().unwrap().iter().zip(c["dln_kappa"].as_array().unwrap()) {
        let (r, d) = (f(r), f(d));
        if (0.7..=1.7).contains(&r) {
            assert!((d / dln_kappa(r) - 1.0).abs() < 0.05, "r_s = {r}: {d} vs {}", dln_kappa(r));
            checked += 1;
        }
    }
    assert!(checked > 50);
    // Shafai: one c_r for all points, its fit worse at the low ratio (appendix E)
    let sh = &v["shafai"];
    assert!((f(&sh["worst_rs"]) - 0.5).abs() < 1e-3);
    let low = &sh["points"][0];
    assert_eq!(low["value"], sh["cr"]);
    assert!(
        fitted_error(low) > 5.0 * fitted_error(&cmm[0]),
        "{} vs {}",
        fitted_error(low),
        fitted_error(&cmm[0])
    );
    let mid = fitted_error(&sh["points"][2]);
    assert!(fitted_error(low) > 5.0 * mid);
}

/// One operating point at r_s = 1 through the whole CLI chain.
fn one_point(t: &mut Test) {
    t.fixture("variator/params.json", "params.json");
    t.fixture("variator/kappa-true.json", "kappa.json");
    t.cmd(
        "design-signal --fs 50 --period-s 20 --periods 3 --lines 0.05:0.05:1,1.2:0.2:2 --channels 2 \
         --directions identity --names dpp,dps --peak 5e4 -o sig",
    )
    .success();
    for d in 1..=2 {
        t.cmd(&format!(
            "simulate --variator params.json --kappa kappa.json --sigma 0.004 --np 2000 --rs 1.0 --pp 20e5 \
             --reference sig-d{d}.csv --signal sig.json --start periodic --noise xs=2e-6,rs=1e-4 --seed {d} \
             -o e-d{d}.csv"
        ))
        .success();
    }
}

#[test]
fn one_operating_point_through_the_chain_and_bad_operating_points() {
    let mut t = Test::new();
    one_point(&mut t);
    let csv = t.run().csv("e-d1.csv");
    for c in ["pp", "ps", "Np", "Ns", "Fp", "Fs", "xs", "rs", "dpp", "dps"] {
        assert!(!csv.col(c).is_empty(), "{c}");
    }
    t.cmd(
        "estimate-frf e-d1.csv e-d2.csv --signal sig.json --inputs Fp,Fs --outputs xs,rs --transient-periods 0 \
         --op-mean rs,Fs,Np -o g.json",
    )
    .success();
    let d = t.cmd("variator-fit g.json --params params.json --kappa kappa.json -o v.json --plot").success();
    let v = d.json("v.json");
    let sigma = f(&v["cmm"]["points"][0]["value"]);
    assert!((sigma / 0.004 - 1.0).abs() < 0.03, "σ {sigma}");
    for svg in ["v-kappa.svg", "v-sigma.svg", "v-poles.svg", "v-measured.svg", "v-rs1.00.svg"] {
        assert!(d.path_exists(svg), "{svg}");
    }
    // the κ curve can be read back from the variator file
    t.cmd("variator-fit g.json --params params.json --kappa v.json --element Fs:rs -o v2.json").success();
    // FRFs from the pressures (Figure 6.11), the operating point's F_s from p_s by eq. 2.5, and
    // a Shafai model with its mass term
    t.cmd(
        "estimate-frf e-d1.csv e-d2.csv --signal sig.json --inputs pp,ps --outputs xs,rs --transient-periods 0 \
         --op-mean rs,ps,Np -o gp.json",
    )
    .success();
    let d = t
        .cmd("variator-fit gp.json --params params.json --kappa kappa.json --pressure-inputs --element ps:xs --shafai-mass 5 -o vp.json")
        .success();
    let vp = d.json("vp.json");
    assert_eq!(vp["inputs"], "pressures");
    assert_eq!(f(&vp["shafai"]["mass_kg"]), 5.0);
    let sp = f(&vp["cmm"]["points"][0]["value"]);
    assert!((sp / 0.004 - 1.0).abs() < 0.03, "σ from pressures {sp}");
    let fs_force = f(&v["cmm"]["points"][0]["fs_n"]);
    let fs_press = f(&vp["cmm"]["points"][0]["fs_n"]);
    assert!((fs_press / fs_force - 1.0).abs() < 1e-6, "F_s from p_s {fs_press} vs mean F_s {fs_force}");

    // an FRF without its operating point
    t.cmd("estimate-frf e-d1.csv e-d2.csv --signal sig.json --inputs Fp,Fs --outputs xs,rs --transient-periods 0 -o bare.json")
        .success();
    t.cmd("variator-fit bare.json --params params.json --kappa kappa.json -o x.json").fails(
        1,
        &["bare.json", "no 'rs'"],
        &["x.json"],
    );
    // a ratio outside the κ curve, a non-positive force
    let g = d.json("g.json");
    for (key, value, needle) in [("rs", 2.5, "outside the κ curve"), ("Fs", -5.0, "must be positive")] {
        let mut h = g.clone();
        h["operating_point"][key] = serde_json::json!(value);
        t.write("h.json", serde_json::to_string(&h).unwrap());
        t.cmd("variator-fit h.json --params params.json --kappa kappa.json -o x.json").fails(
            1,
            &["h.json", needle],
            &["x.json"],
        );
    }
    // inputs named otherwise
    t.cmd("variator-fit g.json --params params.json --kappa kappa.json --names Fs=F2 -o x.json").fails(
        1,
        &["g.json", "no element F2 → xs, the one fitted (--element)"],
        &["x.json"],
    );
    t.cmd("variator-fit g.json --params params.json --kappa kappa.json --element Fs:ns -o x.json").fails(
        2,
        &["--element 'Fs:ns'"],
        &["x.json"],
    );
    // --op-mean of a column that is not there
    t.cmd("estimate-frf e-d1.csv e-d2.csv --signal sig.json --inputs Fp,Fs --outputs xs,rs --op-mean rs,Tq -o x.json")
        .fails(1, &["e-d1.csv", "no column 'Tq'"], &["x.json"]);
    // an operating point that needs a negative pressure
    t.cmd(
        "simulate --variator params.json --kappa kappa.json --sigma 0.004 --np 2000 --rs 1.9 --pp 1e5 \
         --reference sig-d1.csv -o x.csv",
    )
    .fails(1, &["secondary pressure would be"], &["x.csv"]);
    // a κ table whose ratios do not increase
    let mut k: Value = d.json("kappa.json");
    k["curve"]["rs"][3] = serde_json::json!(0.1);
    t.write("k.json", serde_json::to_string(&k).unwrap());
    t.cmd("variator-fit g.json --params params.json --kappa k.json -o x.json").fails(
        1,
        &["k.json", "point 4", "increasing"],
        &["x.json"],
    );
}

#[test]
fn equilibrium_records_give_the_kappa_curve_or_a_clear_error() {
    let mut t = Test::new();
    one_point(&mut t);
    t.cmd(
        "estimate-frf e-d1.csv e-d2.csv --signal sig.json --inputs Fp,Fs --outputs xs,rs --transient-periods 0 \
         --op-mean rs,Fs,Np -o g.json",
    )
    .success();
    t.cmd(
        "simulate --variator params.json --kappa kappa.json --sigma 0.004 --np 2000 --ps 20e5 \
         --equilibrium 0.6:1.6:40 --hold-s 12 --fs 10 --noise Np=0.4,Ns=0.3 --seed 3 -o eq.csv",
    )
    .success();
    let d = t.cmd("variator-fit g.json --params params.json --equilibrium eq.csv -o v.json").success();
    let v = d.json("v.json");
    assert_eq!(v["kappa"]["points"].as_array().unwrap().len(), 40);
    let p = &v["kappa"]["points"][10];
    let k = f(&p["kappa"]);
    assert!((k - f(&p["fp"]) / f(&p["fs"])).abs() < 1e-12 * k);
    // the same record with 200 Pa on both pressures, default flags: every step still found
    // (the detector's tolerance follows the measured noise), the curve with a slope std
    t.cmd(
        "simulate --variator params.json --kappa kappa.json --sigma 0.004 --np 2000 --ps 20e5 \
         --equilibrium 0.6:1.6:40 --hold-s 12 --fs 10 --noise Np=0.4,Ns=0.3,pp=200,ps=200 --seed 3 -o eqn.csv",
    )
    .success();
    let d = t.cmd("variator-fit g.json --params params.json --equilibrium eqn.csv -o vn.json").success();
    let vn = d.json("vn.json");
    assert_eq!(vn["kappa"]["points"].as_array().unwrap().len(), 40, "{}", d.stderr());
    assert!(d.stderr().contains("40 steady step(s); rejected 0 too short"), "{}", d.stderr());
    let std = vn["kappa"]["curve"]["dln_kappa_std"].as_array().unwrap();
    assert_eq!(std.len(), 40);
    for (a, b) in v["kappa"]["curve"]["dln_kappa"]
        .as_array()
        .unwrap()
        .iter()
        .zip(vn["kappa"]["curve"]["dln_kappa"].as_array().unwrap())
    {
        assert!((f(a) - f(b)).abs() < 0.05 * f(a).abs().max(0.1), "slope with noise {b} vs without {a}");
    }
    // the rig's own step counter and the measured sheave position give the same steps and
    // (x_s is noise-free here; averaged x_s against the radius of the averaged ratio) the same
    // forces to 1e-5
    let text = std::fs::read_to_string(t.path("eq.csv")).unwrap();
    let counted: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| if i == 0 { format!("{l},step\n") } else { format!("{l},{}\n", (i - 1) / 120) })
        .collect();
    t.write("eq-steps.csv", counted);
    let d = t
        .cmd("variator-fit g.json --params params.json --equilibrium eq-steps.csv --step-column step --columns xs=xs -o v3.json")
        .success();
    let v3 = d.json("v3.json");
    assert_eq!(v3["kappa"]["points"].as_array().unwrap().len(), 40);
    for (a, b) in
        v["kappa"]["points"].as_array().unwrap().iter().zip(v3["kappa"]["points"].as_array().unwrap())
    {
        assert_eq!(a["rows"], b["rows"]);
        assert!((f(&a["fs"]) / f(&b["fs"]) - 1.0).abs() < 1e-5, "{} vs {}", a["fs"], b["fs"]);
    }
    // the columns under other names
    let renamed = text.replacen("t,pp,ps,Np,Ns", "t,p1,p2,N1,N2", 1);
    t.write("eq2.csv", &renamed);
    t.cmd("variator-fit g.json --params params.json --equilibrium eq2.csv -o v2.json").fails(
        1,
        &["eq2.csv", "no column 'pp'"],
        &["v2.json"],
    );
    t.cmd("variator-fit g.json --params params.json --equilibrium eq2.csv --columns pp=p1,ps=p2,Np=N1,Ns=N2 -o v2.json")
        .success();
    // a dropped column, a non-finite value, a primary speed of zero
    let lines: Vec<&str> = text.lines().collect();
    let cols: Vec<&str> = lines[0].split(',').collect();
    let ns = cols.iter().position(|c| *c == "Ns").unwrap();
    let np = cols.iter().position(|c| *c == "Np").unwrap();
    let edit = |row: usize, col: usize, value: &str| -> String {
        lines
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let mut f: Vec<String> = l.split(',').map(str::to_string).collect();
                if i == row {
                    f[col] = value.to_string();
                }
                f.join(",") + "\n"
            })
            .collect()
    };
    let drop_ns: String = lines
        .iter()
        .map(|l| {
            let f: Vec<&str> = l.split(',').enumerate().filter(|(i, _)| *i != ns).map(|(_, v)| v).collect();
            f.join(",") + "\n"
        })
        .collect();
    t.write("bad.csv", drop_ns);
    t.cmd("variator-fit g.json --params params.json --equilibrium bad.csv -o x.json").fails(
        1,
        &["bad.csv", "no column 'Ns'"],
        &["x.json"],
    );
    t.write("bad.csv", edit(7, np, "0"));
    t.cmd("variator-fit g.json --params params.json --equilibrium bad.csv -o x.json").fails(
        1,
        &["bad.csv", "column 'Np', row 7", "positive"],
        &["x.json"],
    );
    t.write("bad.csv", edit(9, np, "nan"));
    t.cmd("variator-fit g.json --params params.json --equilibrium bad.csv -o x.json").fails(
        1,
        &["bad.csv", "Np"],
        &["x.json"],
    );
    // too few steady steps
    t.cmd("variator-fit g.json --params params.json --equilibrium eq.csv --settle-s 11.9 -o x.json").fails(
        1,
        &["eq.csv", "steady step"],
        &["x.json"],
    );
}
