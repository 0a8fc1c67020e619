//! Extreme values through every stage that reads numbers (issue 37): any finite value gives
//! the right answer or a one-line data error naming the file (and, for a sample, its column
//! and line) — never a panic, never a silent zero.
//!
//! A seeded family: `FRFKIT_EXTREME_CASES` cases (default 12 in the test command; `just
//! extremes` runs 400). Each case either scales the channels of a periodic record by powers of
//! two spread over 2^±230, across the sample range 1e±60 (the truth: the FRF scales by exactly 2^(k_y − k_u), std with it, the
//! coherence not at all) or puts one sample of ±10^(−300…300) anywhere in it (the truth: a
//! finite estimate whose std is positive everywhere, or the sample named).

use crate::support::Test;
use std::io::Read;

/// The first 5 000 rows (ten periods of 500 samples) of the second-order experiment.
fn record() -> (Vec<String>, Vec<[f64; 4]>) {
    let mut text = String::new();
    flate2::read::GzDecoder::new(
        std::fs::File::open(crate::support::repo().join("fixtures/second-order/experiment.csv.gz")).unwrap(),
    )
    .read_to_string(&mut text)
    .unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .take(5000)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3]]
        })
        .collect();
    (header, rows)
}

fn write_csv(t: &mut Test, name: &str, header: &[String], rows: &[[f64; 4]]) {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&format!("{},{},{},{}\n", r[0], r[1], r[2], r[3]));
    }
    t.write(name, s);
}

/// xorshift64*: a deterministic stream without an RNG crate.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
    fn uniform(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The family's size: `FRFKIT_EXTREME_CASES` (default 12) shared out over `parts` tests.
fn cases(parts: usize) -> usize {
    std::env::var("FRFKIT_EXTREME_CASES")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .unwrap_or(12)
        .div_ceil(parts)
}

const METHODS: [&str; 4] = [
    "--signal sig.json --method indirect --references r1",
    "--signal sig.json --method direct",
    "--signal sig.json --method lpm",
    "--method h1 --segment-samples 500",
];

fn arr(v: &serde_json::Value, key: &str) -> Vec<f64> {
    let mut out = Vec::new();
    fn walk(v: &serde_json::Value, out: &mut Vec<f64>) {
        match v {
            serde_json::Value::Array(a) => a.iter().for_each(|x| walk(x, out)),
            serde_json::Value::Number(n) => out.push(n.as_f64().unwrap()),
            _ => {}
        }
    }
    walk(&v[key], &mut out);
    out
}

/// The error of a run that failed: one line, short, naming the file.
fn check_error(err: &str, what: &str) {
    let line = err.trim_end();
    assert_eq!(line.lines().count(), 1, "{what}: more than one line:\n{err}");
    assert!(line.starts_with("frfkit: error: "), "{what}: {err}");
    assert!(line.contains("x.csv"), "{what}: the error does not name the file: {err}");
    assert!(line.chars().count() < 240, "{what}: {} characters: {err}", line.chars().count());
    assert!(!line.contains("internal error"), "{what}: {err}");
}

#[test]
fn any_finite_sample_gives_the_right_estimate_or_names_the_sample() {
    let cases = cases(1);
    let (header, rows) = record();
    let mut t = Test::new();
    t.fixture("second-order/signal.json", "sig.json");
    write_csv(&mut t, "x.csv", &header, &rows);
    let base: Vec<serde_json::Value> = METHODS
        .iter()
        .map(|m| {
            t.cmd(&format!("estimate-frf x.csv {m} --inputs u --outputs y -o b.json")).success();
            t.json("b.json")
        })
        .collect();
    let mut rng = Rng(0x37_37_37_37);
    let (mut scaled_ok, mut outliers_ok, mut refused) = (0, 0, 0);
    for case in 0..cases {
        let mut rows = rows.clone();
        let scaling = case % 2 == 0;
        let mut k = [0i32; 3]; // r1, u, y
        let mut outlier = None;
        if scaling {
            for kc in k.iter_mut() {
                *kc = rng.below(461) as i32 - 230;
            }
            for r in rows.iter_mut() {
                for c in 0..3 {
                    r[c + 1] *= 2f64.powi(k[c]);
                }
            }
        } else {
            let row = rng.below(rows.len() as u64) as usize;
            let col = 1 + rng.below(3) as usize;
            let v = 10f64.powf(600.0 * rng.uniform() - 300.0) * if rng.below(2) == 0 { 1.0 } else { -1.0 };
            rows[row][col] = v;
            outlier = Some((row, col, v));
        }
        write_csv(&mut t, "x.csv", &header, &rows);
        for (m, method) in METHODS.iter().enumerate() {
            let what = format!("case {case} ({method}): scales 2^{k:?}, outlier {outlier:?}");
            let d = t.cmd(&format!("estimate-frf x.csv {method} --inputs u --outputs y -o s.json")).run();
            let err = d.stderr();
            if !d.out.status.success() {
                check_error(&err, &what);
                assert_eq!(d.out.status.code(), Some(1), "{what}: {err}");
                // a refused sample is named by its line and column
                if let Some((row, col, v)) = outlier.filter(|o| o.2.abs() > 1e60) {
                    let place = format!("line {}, column '{}'", row + 2, header[col]);
                    assert!(err.contains(&place) || !err.contains("sample range"), "{what}: {err}");
                    let _ = v;
                }
                refused += 1;
                continue;
            }
            let s = t.json("s.json");
            let (re, im, sd) = (arr(&s, "re"), arr(&s, "im"), arr(&s, "std"));
            assert!(re.iter().chain(&im).chain(&sd).all(|x| x.is_finite()), "{what}");
            if scaling {
                // the exact truth: powers of two commute with rounding (direct, indirect, H1);
                // LPM's least squares mixes columns of different scales, so to rounding
                let f = 2f64.powi(k[2] - k[1]);
                let (b_re, b_im, b_sd) = (arr(&base[m], "re"), arr(&base[m], "im"), arr(&base[m], "std"));
                let lpm = method.contains("lpm");
                for j in 0..re.len() {
                    let (want, got) = ((b_re[j] * f, b_im[j] * f), (re[j], im[j]));
                    let err = ((want.0 - got.0).powi(2) + (want.1 - got.1).powi(2)).sqrt();
                    let mag = (want.0.powi(2) + want.1.powi(2)).sqrt();
                    if lpm {
                        assert!(
                            err <= 1e-9 * mag + 1e-9 * b_sd[j] * f,
                            "{what}: line {j}: {got:?} vs {want:?}"
                        );
                    } else {
                        assert_eq!(got, want, "{what}: line {j}");
                        assert_eq!(sd[j], b_sd[j] * f, "{what}: std at line {j}");
                    }
                }
                if !lpm && s.get("coherence").is_some_and(|c| !c.is_null()) {
                    assert_eq!(arr(&s, "coherence"), arr(&base[m], "coherence"), "{what}");
                }
                scaled_ok += 1;
            } else {
                // no silent zero: a record with noise has a positive std at every line
                assert!(sd.iter().all(|&x| x > 0.0), "{what}: a zero std");
                outliers_ok += 1;
            }
        }
    }
    // the family exercised both outcomes
    if cases >= 12 {
        assert!(scaled_ok > 0 && outliers_ok > 0 && refused > 0, "{scaled_ok} {outliers_ok} {refused}");
    }
}

#[test]
fn one_flipped_exponent_bit_is_named_not_turned_into_zero() {
    // issue 37: one sample between 1e80 and 1e156 made the periodic estimators fail an
    // assertion (exit 70); one of 1e158 or more gave exit 0 with std = 0 and coherence 1
    let (header, rows) = record();
    let mut t = Test::new();
    t.fixture("second-order/signal.json", "sig.json");
    for v in [1e80, 1e156, 1e158, -1e300] {
        let mut rows = rows.clone();
        rows[3000][2] = v;
        write_csv(&mut t, "x.csv", &header, &rows);
        t.cmd("estimate-frf x.csv --signal sig.json --inputs u --outputs y -o s.json").fails(
            1,
            &["x.csv: line 3002, column 'u': ", "is beyond the sample range ±1e60"],
            &["s.json"],
        );
    }
    // a channel whose peak underflows the range is named, not "singular"
    let mut rows = rows.clone();
    for r in rows.iter_mut() {
        r[3] *= 1e-70;
    }
    write_csv(&mut t, "x.csv", &header, &rows);
    t.cmd("estimate-frf x.csv --signal sig.json --inputs u --outputs y -o s.json").fails(
        1,
        &["x.csv: column 'y' peaks at ", "below the sample range"],
        &["s.json"],
    );
}

#[test]
fn frf_values_beyond_the_range_are_named_in_every_stage() {
    // an FRF value of 1e300 gave "refusing to write a non-finite number" naming no file; a
    // value of 1e40 in fit printed a 54-digit ratio
    let mut t = Test::new();
    t.fixture("second-order/estimated-frf.json", "g.json");
    let mut g = t.json("g.json");
    g["re"][0][0][5] = serde_json::json!(1e300);
    t.write("big.json", serde_json::to_string(&g).unwrap());
    for cmd in ["loopshape big.json --loop 1=tf(1;1) -o l.json", "fit big.json --order 2 -o m.json"] {
        t.cmd(cmd).fails(
            1,
            &["big.json: the response at y ← u at 0.7 Hz is (1e300, ", "beyond the FRF range"],
            &["l.json", "m.json"],
        );
    }
    g["re"][0][0][5] = serde_json::json!(1e40);
    t.write("spike.json", serde_json::to_string(&g).unwrap());
    let d = t.cmd("fit spike.json --order 2 -o m.json").run();
    let err = d.stderr();
    assert!(err.lines().all(|l| l.chars().count() < 300), "{err}");
    assert!(!err.contains("internal error"), "{err}");
}

/// Scale every number of an FRF file that carries the response's units (re, im, std, the
/// confidence radii) by `f`.
fn scale_frf(g: &serde_json::Value, f: f64) -> serde_json::Value {
    fn walk(v: &mut serde_json::Value, f: f64) {
        match v {
            serde_json::Value::Array(a) => a.iter_mut().for_each(|x| walk(x, f)),
            serde_json::Value::Number(n) => *v = serde_json::json!(n.as_f64().unwrap() * f),
            _ => {}
        }
    }
    let mut g = g.clone();
    for key in ["re", "im", "std"] {
        walk(&mut g[key], f);
    }
    walk(&mut g["confidence"]["radius"], f);
    g
}

/// Every key of `a` equal in `b` (numbers bit for bit), except those under a key in `skip`.
fn same(a: &serde_json::Value, b: &serde_json::Value, skip: &[&str], at: &str) {
    match (a, b) {
        (serde_json::Value::Object(x), serde_json::Value::Object(y)) => {
            for (k, v) in x.iter().filter(|(k, _)| !skip.contains(&k.as_str())) {
                same(v, &y[k], skip, &format!("{at}.{k}"));
            }
        }
        (serde_json::Value::Array(x), serde_json::Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{at}");
            for (j, (u, v)) in x.iter().zip(y).enumerate() {
                same(u, v, skip, &format!("{at}[{j}]"));
            }
        }
        _ => assert_eq!(a, b, "{at}"),
    }
}

/// γ and the proved lower end of the bracket of a `hinf` run (description and stderr).
fn gamma_of(k: &serde_json::Value, stderr: &str) -> (f64, f64) {
    let desc = k["description"].as_str().unwrap();
    let gamma: f64 = desc.split("γ = ").nth(1).unwrap().split(',').next().unwrap().parse().unwrap();
    let lower: f64 = stderr.split("γ_opt in (").nth(1).unwrap().split(',').next().unwrap().parse().unwrap();
    (gamma, lower)
}

#[test]
fn frd_and_model_stages_scale_exactly_over_their_range_or_name_the_value() {
    // issue 37 item 1 beyond the estimators: an FRF (and its model) scaled by 2^k anywhere in
    // the FRF range ±1e150 gives the same answers in the response's units: the fit's model
    // scales by exactly 2^k inside the fit's documented range (1e-50…1e50, else refused naming
    // the file), the loop of G·2^k with C·2^-k is the same loop bit for bit (KS and SG scale
    // by 2^∓k), relative uncertainty is unchanged and additive scales by 2^k, and H∞ with the
    // plant and W_KS scaled alike is the same problem (γ unchanged); one value of
    // ±10^(−300…300) in the FRF gives a finite answer or a one-line error naming the file.
    let cases = cases(2);
    let mut t = Test::new();
    t.fixture("second-order/estimated-frf.json", "g.json");
    t.fixture("second-order/fitted-model.json", "m.json");
    let g = t.json("g.json");
    let mut m = t.json("m.json");
    m.as_object_mut().unwrap().remove("transfer_function");
    let (big, small_std) = {
        let (re, im, sd) = (arr(&g, "re"), arr(&g, "im"), arr(&g, "std"));
        let big = re.iter().zip(&im).map(|(a, b)| a.hypot(*b)).fold(0.0, f64::max);
        (big, sd.iter().copied().fold(f64::INFINITY, f64::min))
    };
    let ws = "tf(0.6666666666666666, 10; 1, 0.001)";
    let plant = |f: f64| {
        format!(
            r#"{{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y"],
             "transfer_function": {{"num": [{:e}], "den": [0.025, 1.0025, 10.1, 1]}}}}"#,
            200.0 * f
        )
    };
    let lp = |c: f64| format!("1=tf({c:e};1)*pi(0.3)");
    // the unscaled answers
    t.cmd("fit g.json --order 2 -o f0.json").success();
    t.args(&["loopshape", "g.json", "--loop", &lp(0.5), "-o", "l0.json"]).success();
    for s in ["output-multiplicative", "additive"] {
        t.cmd(&format!("uncertainty g.json --nominal m.json --structure {s} --order 2 -o u0-{s}.json"))
            .success();
    }
    t.write("p0.json", plant(1.0));
    let d = t
        .args(&["hinf", "p0.json", "--ws", ws, "--wks", "1", "--tolerance", "1e-6", "-o", "k0.json"])
        .success();
    let (gamma0, lower0) = gamma_of(&d.json("k0.json"), &d.stderr());
    let (f0, l0) = (t.json("f0.json"), t.json("l0.json"));
    let mut rng = Rng(0x37_0f_2d_01);
    for case in 0..cases {
        let k = rng.below(981) as i32 - 490;
        let f = 2f64.powi(k);
        let what = format!("case {case}: scale 2^{k}");
        t.write("g.json", serde_json::to_string(&scale_frf(&g, f)).unwrap());
        let mut mk = m.clone();
        for key in ["c", "d"] {
            let scaled: Vec<Vec<f64>> = mk["state_space"][key]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap() * f).collect())
                .collect();
            mk["state_space"][key] = serde_json::json!(scaled);
        }
        t.write("mk.json", serde_json::to_string(&mk).unwrap());
        // fit: exact inside its range, refused outside
        let inside = big * f <= 1e50 && small_std * f >= 1e-50;
        let d = t.cmd("fit g.json --order 2 -o f.json").run();
        if inside {
            assert!(d.out.status.success(), "{what}: {}", d.stderr());
            let fk = t.json("f.json");
            let (num0, num) = (arr(&f0["transfer_function"], "num"), arr(&fk["transfer_function"], "num"));
            assert_eq!(num, num0.iter().map(|x| x * f).collect::<Vec<_>>(), "{what}: numerator");
            assert_eq!(fk["transfer_function"]["den"], f0["transfer_function"]["den"], "{what}");
            assert_eq!(fk["fit"]["cost"], f0["fit"]["cost"], "{what}");
        } else {
            assert_eq!(d.out.status.code(), Some(1), "{what}: {}", d.stderr());
            let err = d.stderr();
            assert!(err.contains("g.json: ") && err.contains("the fit takes"), "{what}: {err}");
        }
        // loopshape: the same loop
        t.args(&["loopshape", "g.json", "--loop", &lp(0.5 / f), "-o", "l.json"]).success();
        let lk = t.json("l.json");
        same(&l0["loops"], &lk["loops"], &["controller"], &what);
        same(&l0["closed_loop"], &lk["closed_loop"], &["ks", "sg"], &what);
        for (key, s) in [("ks", 1.0 / f), ("sg", f)] {
            let (a, b) =
                (&l0["closed_loop"][0]["peaks"][key]["value"], &lk["closed_loop"][0]["peaks"][key]["value"]);
            assert_eq!(b.as_f64().unwrap(), a.as_f64().unwrap() * s, "{what}: {key}");
        }
        // uncertainty: relative unchanged, additive scaled
        for (s, scale) in [("output-multiplicative", 1.0), ("additive", f)] {
            t.cmd(&format!("uncertainty g.json --nominal mk.json --structure {s} --order 2 -o u.json"))
                .success();
            let (a, b) = (arr(&t.json(&format!("u0-{s}.json")), "radius"), arr(&t.json("u.json"), "radius"));
            for (x, y) in a.iter().zip(&b) {
                assert!(
                    (y - x * scale).abs() <= 1e-12 * x * scale,
                    "{what}: {s} radius {y} vs {}",
                    x * scale
                );
            }
        }
        // hinf: the same problem, γ to the bisection's tolerance, brackets that overlap
        t.write("p.json", plant(f));
        let d = t
            .args(&[
                "hinf",
                "p.json",
                "--ws",
                ws,
                "--wks",
                &format!("{f:e}"),
                "--tolerance",
                "1e-6",
                "-o",
                "k.json",
            ])
            .success();
        let (gamma, lower) = gamma_of(&d.json("k.json"), &d.stderr());
        assert!((gamma - gamma0).abs() <= 1e-5 * gamma0, "{what}: γ {gamma} vs {gamma0}");
        assert!(lower < gamma0 * (1.0 + 1e-6) && lower0 < gamma * (1.0 + 1e-6), "{what}: brackets");
        // one value anywhere in ±10^(−300…300): a finite answer or a one-line error naming it
        let mut spiked = g.clone();
        let (line, part) = (rng.below(23) as usize, if rng.below(2) == 0 { "re" } else { "im" });
        let v = 10f64.powf(600.0 * rng.uniform() - 300.0) * if rng.below(2) == 0 { 1.0 } else { -1.0 };
        spiked[part][0][0][line] = serde_json::json!(v);
        t.write("s.json", serde_json::to_string(&spiked).unwrap());
        for cmd in [
            "fit s.json --order 2 -o sf.json".to_string(),
            format!("loopshape s.json --loop {} -o sl.json", lp(0.5)),
            "uncertainty s.json --nominal m.json --structure output-multiplicative --order 2 -o su.json"
                .to_string(),
        ] {
            let d = t.cmd(&cmd).run();
            let what = format!("{what}: {part}[{line}] = {v:e}: {cmd}");
            if d.out.status.success() {
                let out = cmd.split("-o ").nth(1).unwrap();
                // JSON has no NaN or infinity: a file that parses holds finite numbers only
                let text = std::fs::read_to_string(t.path(out)).unwrap();
                assert!(serde_json::from_str::<serde_json::Value>(&text).is_ok(), "{what}");
            } else {
                let err = d.stderr();
                assert_eq!(d.out.status.code(), Some(1), "{what}: {err}");
                assert_eq!(err.trim_end().lines().count(), 1, "{what}: {err}");
                assert!(err.contains("s.json"), "{what}: {err}");
                if v.abs() > 1e150 {
                    assert!(err.contains("beyond the FRF range"), "{what}: {err}");
                }
            }
        }
    }
}

#[test]
fn decoupling_is_scale_exact_and_a_simulation_never_writes_what_cannot_be_read() {
    // the RGA and ALIGN of a 2×2 FRF scaled by 2^±400 overflowed ('refusing to write a
    // non-finite number' at rga_im); a plant gain of 1e200 wrote samples of 1e182 that the
    // next stage refused as beyond the sample range
    let cases = cases(3);
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf.json", "h.json");
    let h = t.json("h.json");
    t.cmd("decouple h.json -o d0.json").success();
    let d0 = t.json("d0.json");
    t.cmd("design-signal --fs 50 --period-s 10 --periods 3 --lines 0.1:0.1:5 -o r").success();
    let mut rng = Rng(0x37_de_c0);
    for case in 0..cases {
        let k = rng.below(801) as i32 - 400;
        t.write("h.json", serde_json::to_string(&scale_frf(&h, 2f64.powi(k))).unwrap());
        t.cmd("decouple h.json -o d.json").success();
        same(&d0["ranking"], &t.json("d.json")["ranking"], &[], &format!("case {case}: 2^{k}"));
        let gain = 10f64.powf(600.0 * rng.uniform() - 300.0);
        t.write(
            "p.json",
            format!(
                r#"{{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y"],
                 "transfer_function": {{"num": [{gain:e}], "den": [1, 1]}}}}"#
            ),
        );
        let d = t
            .cmd("simulate --plant p.json --reference r.csv --signal r.json --noise 1e-3 --seed 1 -o e.csv")
            .run();
        let what = format!("case {case}: gain {gain:e}");
        if d.out.status.success() {
            // what was written is read: the FRF of the gain (or the sample named)
            t.cmd("estimate-frf e.csv --signal r.json --inputs u --outputs y -o g.json").success();
        } else {
            let err = d.stderr();
            assert_eq!(d.out.status.code(), Some(1), "{what}: {err}");
            assert!(err.contains("p.json (open loop): the simulated 'y' reaches "), "{what}: {err}");
            assert!(gain > 1e50, "{what}: refused at a gain inside the range: {err}");
        }
    }
}

#[test]
fn the_variator_fit_and_compare_take_any_finite_value() {
    // the remaining stages that read FRF values: one value of ±10^(−300…300) in a measured
    // variator FRF (or in one of two FRFs compared) gives an answer or a one-line data error
    // naming the file — never a panic or a non-finite number written
    let cases = cases(3);
    let mut t = Test::new();
    t.fixture("variator/frf-rs1.0.json", "g.json");
    t.fixture("variator/params.json", "params.json");
    t.fixture("variator/kappa-true.json", "kappa.json");
    let g = t.json("g.json");
    let n = arr(&g, "re").len();
    let mut rng = Rng(0x37_fa_11);
    for case in 0..cases {
        let mut s = g.clone();
        let flat = rng.below(n as u64) as usize;
        let v = 10f64.powf(600.0 * rng.uniform() - 300.0) * if rng.below(2) == 0 { 1.0 } else { -1.0 };
        // the flat index into [output][input][frequency]
        let (nu, nf) = (s["re"][0].as_array().unwrap().len(), s["re"][0][0].as_array().unwrap().len());
        let (o, i, l) = (flat / (nu * nf), flat / nf % nu, flat % nf);
        s["re"][o][i][l] = serde_json::json!(v);
        t.write("s.json", serde_json::to_string(&s).unwrap());
        for cmd in
            ["variator-fit s.json --params params.json --kappa kappa.json -o v.json", "compare g.json s.json"]
        {
            let what = format!("case {case}: re[{o}][{i}][{l}] = {v:e}: {cmd}");
            let d = t.cmd(cmd).run();
            let err = d.stderr();
            assert!(!err.contains("panicked") && !err.contains("internal error"), "{what}: {err}");
            match d.out.status.code() {
                Some(0) if cmd.starts_with("variator") => {
                    let text = std::fs::read_to_string(t.path("v.json")).unwrap();
                    assert!(serde_json::from_str::<serde_json::Value>(&text).is_ok(), "{what}");
                }
                Some(0) => {}
                Some(1) => {
                    let line = err.lines().find(|l| l.starts_with("frfkit: error: ")).unwrap_or("");
                    assert!(line.contains("s.json"), "{what}: {err}");
                }
                c => panic!("{what}: exit {c:?}: {err}"),
            }
        }
    }
}
