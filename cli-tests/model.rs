//! `frfkit model bode|discretize|d2c|step` against closed-form results.

use crate::formats::{schema, valid};
use crate::support::{Test, nums, second_order_zoh};
use frfkit::C64;

#[test]
fn bode_of_the_second_order_plant_is_the_analytic_response() {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json");
    let d = t.cmd("model bode g.json --fmin 0.01 --fmax 100 --points 50 -o b.json --plot").success();
    let f = d.json("b.json");
    valid(&schema("frf@1.json"), &f, "model bode");
    let freq = nums(&f["freq_hz"]);
    assert_eq!((freq.len(), freq[0], freq[49]), (50, 0.01, 100.0));
    let (re, im) = (nums(&f["re"][0][0]), nums(&f["im"][0][0]));
    for k in 0..50 {
        let s = C64::new(0.0, std::f64::consts::TAU * freq[k]);
        let g = 1.0 / (s * s + 5.0 * s + 100.0);
        assert!((C64::new(re[k], im[k]) - g).norm() < 1e-13 * g.norm(), "{} Hz", freq[k]);
    }
    assert!(d.path_exists("b.svg"));
}

#[test]
fn discretize_and_d2c_round_trip_and_match_closed_forms() {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json");
    t.cmd("model discretize g.json --fs 50 -o gd.json").success();
    let d = t.cmd("model bode gd.json --lines 0.1,1,5,20 -o gd.frf.json").success();
    valid(&schema("model@1.json"), &d.json("gd.json"), "discretised model");
    let f = d.json("gd.frf.json");
    let (re, im) = (nums(&f["re"][0][0]), nums(&f["im"][0][0]));
    for (k, &hz) in [0.1, 1.0, 5.0, 20.0].iter().enumerate() {
        let want = second_order_zoh(hz, 0.02);
        assert!((C64::new(re[k], im[k]) - want).norm() < 1e-12 * want.norm(), "{hz} Hz");
    }
    // Tustin prewarped at 3 Hz keeps the response at 3 Hz exactly
    t.cmd("model discretize g.json --fs 50 --method tustin --prewarp 3 -o gt.json").success();
    let d = t.cmd("model bode gt.json --lines 3 -o gt.frf.json").success();
    let f = d.json("gt.frf.json");
    let s = C64::new(0.0, std::f64::consts::TAU * 3.0);
    let want = 1.0 / (s * s + 5.0 * s + 100.0);
    let got = C64::new(nums(&f["re"][0][0])[0], nums(&f["im"][0][0])[0]);
    assert!((got - want).norm() < 1e-12 * want.norm(), "{got} vs {want}");
    // d2c (ZOH) of the discrete hydraulic model, discretised again, is the model
    t.fixture("hydraulics/plant.json", "hyd.json");
    t.cmd("model d2c hyd.json -o hc.json").success();
    let d = t.cmd("model discretize hc.json --fs 1000 -o hd.json").success();
    let (a, b) = (d.json("hyd.json"), d.json("hd.json"));
    for m in ["a", "b", "c", "d"] {
        for (x, y) in
            a["state_space"][m].as_array().unwrap().iter().zip(b["state_space"][m].as_array().unwrap())
        {
            for (p, q) in nums(x).iter().zip(nums(y)) {
                assert!((p - q).abs() < 1e-12, "{m}: {p} vs {q}");
            }
        }
    }
    // wrong-domain requests
    t.cmd("model discretize hyd.json --fs 1000 -o x.json").fails(
        2,
        &["hyd.json", "already discrete"],
        &["x.json"],
    );
    t.cmd("model d2c g.json -o x.json").fails(2, &["g.json"], &["x.json"]);
    t.cmd("model discretize g.json --fs 50 --prewarp 3 -o x.json").fails(
        2,
        &["--prewarp is for --method tustin"],
        &["x.json"],
    );
    t.cmd("model bode hyd.json --lines 600 -o x.json").fails(
        2,
        &["above the Nyquist frequency 500 Hz"],
        &["x.json"],
    );
}

#[test]
fn step_response_is_exact_at_the_samples() {
    // y(t) = (1 − e^{−2.5t}(cos ω_d t + 2.5/ω_d sin ω_d t))/100, ω_d = √93.75; a ZOH step is
    // exact at the sample instants
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json");
    let d = t.cmd("model step g.json --t-end 4 --fs 100 -o s.csv --plot").success();
    let c = d.csv("s.csv");
    assert_eq!(c.header, ["t", "y/u"]);
    assert_eq!(c.col("t").len(), 401);
    let wd = 93.75f64.sqrt();
    for (&t, &y) in c.col("t").iter().zip(c.col("y/u")) {
        let want = (1.0 - (-2.5 * t).exp() * ((wd * t).cos() + 2.5 / wd * (wd * t).sin())) / 100.0;
        assert!((y - want).abs() < 1e-14, "t = {t}: {y} vs {want}");
    }
    // MIMO: one column per output/input pair, default span = 8 slowest time constants
    t.fixture("hydraulics/plant.json", "hyd.json");
    let d = t.cmd("model step hyd.json -o hs.csv --plot").success();
    let c = d.csv("hs.csv");
    assert_eq!(c.header, ["t", "pp/up", "pp/us", "ps/up", "ps/us"]);
    let tau = -1e-3 / 0.99467f64.ln();
    assert!((c.col("t").last().unwrap() - 8.0 * tau).abs() < 2e-3, "{}", c.col("t").last().unwrap());
    assert!(d.path_exists("hs.svg"));
    t.cmd("model step hyd.json --fs 100 -o x.csv").fails(
        2,
        &["a sample rate is for continuous models", "(--fs)"],
        &["x.csv"],
    );
}

#[test]
fn models_whose_eigenvalues_stalled_the_old_qr_iteration_finish_at_once() {
    // 1/(s⁴ + 1), 1/(s²⁰ + 1) and a discrete signed 4-cycle: `model step`, `model d2c` and
    // `simulate` looped forever on them (nalgebra's unlimited QR iteration); every run now ends
    // within seconds with a result or a one-line error
    let mut t = Test::new();
    let tf = |den: Vec<f64>| {
        serde_json::json!({"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y"],
            "transfer_function": {"num": [1.0], "den": den}})
        .to_string()
    };
    let mut s20 = vec![1.0];
    s20.extend(std::iter::repeat_n(0.0, 19));
    s20.push(1.0);
    t.write("s4.json", tf(vec![1.0, 0.0, 0.0, 0.0, 1.0])).write("s20.json", tf(s20)).write(
        "cycle.json",
        r#"{"schema": "frfkit/model@1", "domain": "discrete", "dt": 0.01, "inputs": ["w"], "outputs": ["v"],
            "state_space": {"a": [[0,0,0,-1],[1,0,0,0],[0,1,0,0],[0,0,1,0]], "b": [[1],[0],[0],[0]], "c": [[0,0,0,1]], "d": [[0]]}}"#,
    );
    let reference: String = std::iter::once("t,r\n".to_string())
        .chain((0..200).map(|i| format!("{},1\n", i as f64 * 0.01)))
        .collect();
    t.write("r.csv", reference);
    for m in ["s4", "s20"] {
        let start = std::time::Instant::now();
        t.cmd(&format!("model step {m}.json -o {m}-step.csv")).success();
        t.cmd(&format!("model discretize {m}.json --fs 100 -o {m}-d.json")).success();
        t.cmd(&format!("model d2c {m}-d.json -o {m}-c.json")).success();
        t.cmd(&format!("simulate --plant {m}.json --reference r.csv -o {m}-sim.csv")).fails(
            1,
            &["unstable"],
            &[&format!("{m}-sim.csv")],
        );
        assert!(start.elapsed().as_secs() < 60, "{m}: {:?}", start.elapsed());
    }
    t.cmd("model step cycle.json -o cycle.csv").success();
    t.cmd("model d2c cycle.json -o cycle-c.json").success();
}
