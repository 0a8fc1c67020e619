//! `frfkit simulate` end to end, checked against analytic frequency responses.

use crate::support::{Csv, Test, dft_bin, hydraulic_g, inv2, nums, pi_zoh, second_order_zoh};
use frfkit::C64;
use nalgebra::{Matrix2, Vector2};

const HYD_LINES: &str = "0.1:0.1:1.5,2:15";

fn lines(j: &serde_json::Value) -> (Vec<usize>, Vec<f64>) {
    let k = j["lines"]["k"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as usize).collect();
    (k, nums(&j["lines"]["freq_hz"]))
}

/// A directory with the second-order plant and the §3.9.1 multisine (4 periods) designed.
fn second_order_setup() -> Test {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json").cmd("design-signal --fs 50 --period-s 10 --periods 4 --lines 0.1:0.1:0.5,0.7:0.2:1.9,2.5,3:10,14,20 --profile gain:2=3 -o sig");
    t.success();
    t
}

#[test]
fn open_loop_noise_free_y_over_u_is_the_zoh_plant_within_1e_9() {
    let mut t = second_order_setup();
    let d = t
        .cmd(
            "simulate --plant g.json --reference sig.csv --signal sig.json -o exp.csv --true-frf g-true.json",
        )
        .success();
    let csv = d.csv("exp.csv");
    assert_eq!(csv.header, ["t", "r1", "u", "y"]);
    let (ks, f) = lines(&d.json("sig.json"));
    // the last of 4 periods, after the transient (e^{−2.5 t} < 1e−13 after 12 s)
    let u = &csv.col("u")[1500..2000];
    let y = &csv.col("y")[1500..2000];
    let truth = d.json("g-true.json");
    for (i, (&k, &fk)) in ks.iter().zip(&f).enumerate() {
        let g = dft_bin(y, k) / dft_bin(u, k);
        let exact = second_order_zoh(fk, 0.02);
        assert!((g - exact).norm() < 1e-9 * exact.norm(), "line {fk} Hz: {g} vs {exact}");
        let written =
            C64::new(truth["re"][0][0][i].as_f64().unwrap(), truth["im"][0][0][i].as_f64().unwrap());
        assert!((written - exact).norm() < 1e-12 * exact.norm(), "true FRF file at {fk} Hz");
    }
}

#[test]
fn closed_loop_noise_free_recovers_g_and_t_within_1e_9() {
    let mut t = Test::new();
    t.fixture("hydraulics/plant.json", "plant.json")
        .fixture("hydraulics/controller.json", "pi.json")
        .cmd(&format!("design-signal --fs 1000 --period-s 10 --periods 2 --lines {HYD_LINES} --profile prop-f --channels 2 --names pp_ref,ps_ref --offset 7,15 -o sig"))
        .success();
    let run = |t: &mut Test, start: &str| -> Vec<Csv> {
        (1..=2)
            .map(|e| {
                let out = format!("exp{e}-{start}.csv");
                let reference = format!("sig-d{e}.csv");
                let d = t
                    .cmd(&format!("simulate --plant plant.json --controller pi.json --reference {reference}"))
                    .cmd(&format!("--signal sig.json --op pp=7,ps=15 --start {start} -o {out}"))
                    .success();
                d.csv(&out)
            })
            .collect()
    };
    let periodic = run(&mut t, "periodic");
    let from_rest = run(&mut t, "zero");
    assert_eq!(periodic[0].header, ["t", "pp_ref", "ps_ref", "up", "us", "pp", "ps"]);
    let sig: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t.path("sig.json")).unwrap()).unwrap();
    let (ks, f) = lines(&sig);
    // periodic start: the first period; from rest: the second, after the transient
    // (slowest closed-loop pole |z| = 0.9962, so e^{-10 s / 0.27 s} ≈ 1e-16 remains)
    for (exps, period) in [(&periodic, 0..10_000), (&from_rest, 10_000..20_000)] {
        let spectra = |col: &str, k: usize| -> Vec<C64> {
            exps.iter().map(|c| dft_bin(&c.col(col)[period.clone()], k)).collect()
        };
        for (&k, &fk) in ks.iter().zip(&f) {
            let [y1, y2, u1, u2, r1, r2] =
                ["pp", "ps", "up", "us", "pp_ref", "ps_ref"].map(|c| spectra(c, k));
            let ym = Matrix2::new(y1[0], y1[1], y2[0], y2[1]);
            let um = Matrix2::new(u1[0], u1[1], u2[0], u2[1]);
            let rm = Matrix2::new(r1[0], r1[1], r2[0], r2[1]);
            let g_hat = ym * inv2(&um);
            let t_hat = ym * inv2(&rm);
            let g = hydraulic_g(fk);
            let gc = g * Matrix2::from_diagonal(&Vector2::new(pi_zoh(fk), pi_zoh(fk)));
            let t_true = gc * inv2(&(Matrix2::identity() + gc));
            assert!((g_hat - g).norm() < 1e-9 * g.norm(), "G at {fk} Hz ({period:?})");
            assert!((t_hat - t_true).norm() < 1e-9 * t_true.norm(), "T at {fk} Hz ({period:?})");
        }
    }
    // periodic steady state around the operating point: the outputs average to it exactly
    for (col, op) in [("pp", 7.0), ("ps", 15.0)] {
        let mean = periodic[0].col(col)[..10_000].iter().sum::<f64>() / 10_000.0;
        assert!((mean - op).abs() < 1e-10, "{col} mean {mean}");
    }
}

#[test]
fn noise_has_the_requested_level_and_input_noise_does_not_reach_the_plant() {
    let mut t = second_order_setup();
    let base = ["simulate", "--plant", "g.json", "--reference", "sig.csv"];
    let clean = t.args(&base).cmd("-o clean.csv").success().csv("clean.csv");
    let noisy = t
        .args(&base)
        .cmd("--noise y=0.01 --input-noise 0.002 --seed 5 -o noisy.csv")
        .success()
        .csv("noisy.csv");
    let again = t.args(&base).cmd("--noise y=0.01 --input-noise 0.002 --seed 5 -o again.csv").success();
    assert_eq!(
        again.bytes("again.csv"),
        std::fs::read(t.path("noisy.csv")).unwrap(),
        "seeded: byte-identical"
    );
    let n = 2000.0;
    for (col, sd) in [("y", 0.01), ("u", 0.002)] {
        let e: Vec<f64> = noisy.col(col).iter().zip(clean.col(col)).map(|(a, b)| a - b).collect();
        let mean = e.iter().sum::<f64>() / n;
        let var = e.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let lag1 = e.windows(2).map(|w| w[0] * w[1]).sum::<f64>() / (n - 1.0) / var;
        // sample sd has relative sd 1/sqrt(2n) = 1.6 %; mean sd/sqrt(n); lag-1 corr 1/sqrt(n)
        assert!((var.sqrt() / sd - 1.0).abs() < 5.0 * 0.016, "{col}: sd {}", var.sqrt());
        assert!(mean.abs() < 5.0 * sd / n.sqrt(), "{col}: mean {mean}");
        assert!(lag1.abs() < 5.0 / n.sqrt(), "{col}: lag-1 correlation {lag1}");
    }
    // input noise is measurement noise on the log: the plant output is the clean one + output noise only
    let plain = t.args(&base).cmd("--noise y=0.01 --seed 5 -o plain.csv").success().csv("plain.csv");
    assert_eq!(plain.col("y"), noisy.col("y"));
}

#[test]
fn writes_plots_and_gzip_output() {
    let mut t = second_order_setup();
    let d = t
        .cmd("simulate --plant g.json --reference sig.csv --signal sig.json -o exp.csv.gz --true-frf g.json.out --plot")
        .success();
    let csv = d.csv("exp.csv.gz");
    assert_eq!(csv.col("y").len(), 2000);
    for f in ["exp.svg", "g.json.svg"] {
        let svg = String::from_utf8(d.bytes(f)).unwrap();
        assert!(svg.starts_with("<svg"), "{f}");
    }
}

// ---- bad input ---------------------------------------------------------------------------

#[test]
fn algebraic_loop_is_rejected() {
    let plant = r#"{"schema": "frfkit/model@1", "domain": "discrete", "dt": 0.001,
        "state_space": {"a": [[0.5]], "b": [[1]], "c": [[1]], "d": [[0.2]]}}"#;
    let ctrl = r#"{"schema": "frfkit/model@1", "domain": "continuous", "transfer_function": {"num": [2, 1], "den": [1, 0]}}"#;
    Test::new()
        .write("p.json", plant)
        .write("c.json", ctrl)
        .write("r.csv", "t,r\n0,1\n0.001,1\n0.002,1\n")
        .cmd("simulate --plant p.json --controller c.json --reference r.csv -o e.csv")
        .fails(1, &["algebraic loop", "both have direct feed-through"], &["e.csv"]);
}

#[test]
fn unstable_closed_loop_is_rejected() {
    let ctrl = r#"{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["ep", "es"], "outputs": ["up", "us"],
        "transfer_function": {"num": [[[-0.5, -50]], [[0]]], "den": [[[1, 0]], [[1]]]}}"#;
    let ctrl = ctrl
        .replace("[[[-0.5, -50]], [[0]]]", "[[[-0.5, -50], [0]], [[0], [-0.5, -50]]]")
        .replace("[[[1, 0]], [[1]]]", "[[[1, 0], [1]], [[1], [1, 0]]]");
    Test::new()
        .fixture("hydraulics/plant.json", "p.json")
        .write("c.json", ctrl)
        .write("r.csv", "t,a,b\n0,0,0\n0.001,1,1\n0.002,1,1\n")
        .cmd("simulate --plant p.json --controller c.json --reference r.csv -o e.csv")
        .fails(1, &["r.csv (closed loop): the closed loop is unstable"], &["e.csv"]);
}

#[test]
fn reference_problems_name_file_line_and_column() {
    let cases: [(&str, &str, &[&str]); 5] = [
        ("t,r1\n0,1\n0.02,NaN\n", "", &["r.csv: line 3, column 'r1': NaN is not a finite number"]),
        ("t,r1\n0,1\n0.02,1\n0.05,1\n0.06,1\n", "", &["r.csv: line 4, column 't': sampling is not uniform"]),
        (
            "t,r1\n0,1\n0.02,1\n0.04\n",
            "",
            &["r.csv: line 4 has 1 fields but the header has 2 (truncated file?)"],
        ),
        ("r1\n1\n2\n", "", &["r.csv: no 't' column; give the sample rate (--fs)"]),
        ("t,r1,r2\n0,1,1\n0.02,1,1\n", "", &["2 reference channels given but the open loop needs 1"]),
    ];
    for (csv, _, needles) in cases {
        Test::new()
            .fixture("second-order/plant.json", "g.json")
            .write("r.csv", csv)
            .cmd("simulate --plant g.json --reference r.csv -o e.csv")
            .fails(1, needles, &["e.csv"]);
    }
}

#[test]
fn model_problems_are_reported_with_the_file() {
    let mut t = Test::new();
    t.write("trunc.json", r#"{"schema": "frfkit/model@1", "domain": "continuous", "transfer_function": {"num": [1], "den": [1, 5"#)
        .write("frf.json", r#"{"schema": "frfkit/frf@1"}"#)
        .fixture("hydraulics/plant.json", "hyd.json")
        .write("r.csv", "t,a\n0,1\n0.02,1\n");
    t.cmd("simulate --plant trunc.json --reference r.csv -o e.csv");
    t.fails(1, &["trunc.json: invalid JSON: EOF while parsing"], &["e.csv"]);
    t.cmd("simulate --plant frf.json --reference r.csv -o e.csv");
    t.fails(1, &["frf.json: expected schema frfkit/model@1, found frfkit/frf@1"], &["e.csv"]);
    t.cmd("simulate --plant hyd.json --reference r.csv -o e.csv");
    t.fails(1, &["hyd.json: discrete model has sample time 0.001 s but the data need 0.02 s"], &["e.csv"]);
    t.cmd("simulate --plant missing.json --reference r.csv -o e.csv");
    t.fails(1, &["missing.json: cannot read"], &["e.csv"]);
}

#[test]
fn option_problems_are_usage_errors() {
    let mut t = second_order_setup();
    t.cmd("simulate --plant g.json --reference sig.csv --noise z=0.1 -o e.csv");
    t.fails(2, &["--noise: no channel 'z' (channels: y)"], &["e.csv"]);
    t.cmd("simulate --plant g.json --reference sig.csv --start periodic -o e.csv");
    t.fails(2, &["a periodic start needs the signal", "(--signal)"], &["e.csv"]);
    t.cmd("simulate --plant g.json --reference sig.csv --fs 40 -o e.csv");
    t.fails(1, &["sig.csv: column 't' gives a sample rate of 50 Hz but 40 Hz is expected"], &["e.csv"]);
}
