//! `frfkit design-signal` end to end.

use crate::support::{Test, dft_bin, nums};
use std::f64::consts::PI;

const SECOND_ORDER_LINES: &str = "0.1:0.1:0.5,0.7:0.2:1.9,2.5,3:10,14,20";

#[test]
fn schroeder_multisine_csv_has_exactly_the_requested_spectrum() {
    // §3.9.1: fs = 50 Hz, 10 s period, amplitude ×3 above 2 Hz.
    let mut t = Test::new();
    t.cmd(&format!("design-signal --fs 50 --period-s 10 --periods 2 --lines {SECOND_ORDER_LINES} --profile gain:2=3 --peak 2.5 -o sig"));
    let d = t.success();
    let j = d.json("sig.json");
    assert_eq!(j["schema"], "frfkit/signal@1");
    assert_eq!(j["samples_per_period"], 500);
    let ks: Vec<usize> =
        j["lines"]["k"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap() as usize).collect();
    let expect_k = [1, 2, 3, 4, 5, 7, 9, 11, 13, 15, 17, 19, 25, 30, 40, 50, 60, 70, 80, 90, 100, 140, 200];
    assert_eq!(ks, expect_k);
    let freq = nums(&j["lines"]["freq_hz"]);
    assert_eq!(freq[2], 0.3, "grid frequencies are k·fs/N, not the accumulated range value");
    let csv = d.csv("sig.csv");
    assert_eq!(csv.header, ["t", "r1"]);
    let r = csv.col("r1");
    assert_eq!(r.len(), 1000);
    assert_eq!(r[..500], r[500..], "periods repeat exactly");
    let peak = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!((peak - 2.5).abs() < 1e-12, "scaled to --peak: {peak}");
    let period = &r[..500];
    let spec: Vec<_> = (0..=250).map(|k| dft_bin(period, k)).collect();
    let top = spec.iter().map(|v| v.norm()).fold(0.0, f64::max);
    let amp = nums(&j["channels"][0]["amplitude"]);
    let phase = nums(&j["channels"][0]["phase_rad"]);
    for (k, v) in spec.iter().enumerate() {
        match ks.iter().position(|&kk| kk == k) {
            Some(i) => {
                // requested relative amplitude (×3 above 2 Hz) and Schroeder phase
                let rel = if freq[i] > 2.0 { 3.0 } else { 1.0 };
                assert!((amp[i] / amp[0] - rel).abs() < 1e-12, "line {k}: amplitude ratio");
                assert!(
                    (2.0 * v.norm() / (500f64).sqrt() - amp[i]).abs() < 1e-12 * amp[i],
                    "line {k}: amplitude"
                );
                // Schroeder's phases for this power spectrum: φ_m = −2π Σ_{l<m} (m − l)·p_l,
                // p_l = A_l²/ΣA² (eq. 3.28 when all amplitudes are equal)
                let total: f64 = amp.iter().map(|a| a * a).sum();
                let schroeder =
                    -2.0 * PI * (0..i).map(|l| (i - l) as f64 * amp[l] * amp[l] / total).sum::<f64>();
                let dphi = (v.arg() - schroeder).rem_euclid(2.0 * PI);
                assert!(dphi.min(2.0 * PI - dphi) < 1e-9, "line {k}: phase");
                assert!(
                    (v.arg() - phase[i]).rem_euclid(2.0 * PI).min((phase[i] - v.arg()).rem_euclid(2.0 * PI))
                        < 1e-9
                );
            }
            None => assert!(v.norm() < 1e-10 * top, "bin {k}: {} of peak", v.norm() / top),
        }
    }
    // metrics in the JSON agree with the CSV
    let m = &j["channels"][0]["metrics"];
    let rms = (period.iter().map(|v| v * v).sum::<f64>() / 500.0).sqrt();
    assert!((m["rms"].as_f64().unwrap() - rms).abs() < 1e-12);
    assert!((m["crest_factor"].as_f64().unwrap() - peak / rms).abs() < 1e-12);
    assert!((m["power_ratio"].as_f64().unwrap() - 1.0).abs() < 1e-12, "a multisine has all power in band");
    assert!(d.stderr().contains("crest factor"), "metrics on stderr");
}

#[test]
fn flat_schroeder_crest_is_below_random_phase_and_minimisation_lowers_it() {
    let crest = |extra: &[&str]| {
        let mut args = vec!["design-signal", "--fs", "1000", "--period-s", "2", "--lines", "1:60", "-o", "s"];
        args.extend_from_slice(extra);
        let d = Test::new().args(&args).success();
        let j = d.json("s.json");
        (j["channels"][0]["metrics"]["crest_factor"].as_f64().unwrap(), j)
    };
    let (schroeder, flat) = crest(&[]);
    // equal amplitudes: exactly eq. (3.28), φ_k = −k(k−1)π/F
    let phase = nums(&flat["channels"][0]["phase_rad"]);
    for (i, p) in phase.iter().enumerate() {
        let k = (i + 1) as f64;
        let d = (p + k * (k - 1.0) * PI / 60.0).rem_euclid(2.0 * PI);
        assert!(d.min(2.0 * PI - d) < 1e-9, "line {k}: phase {p}");
    }
    let random: f64 =
        (0..8).map(|s| crest(&["--phases", "random", "--seed", &s.to_string()]).0).sum::<f64>() / 8.0;
    let (opt, j) = crest(&["--crest-iterations", "150"]);
    assert!(schroeder < 1.8 && random > 2.5, "Schroeder {schroeder}, random {random}");
    let rep = &j["channels"][0]["crest_optimization"];
    assert!((rep["before"].as_f64().unwrap() - schroeder).abs() < 1e-12);
    assert!((rep["after"].as_f64().unwrap() - opt).abs() < 1e-12);
    assert!(opt < schroeder - 0.05, "minimised {opt} vs Schroeder {schroeder}");
}

#[test]
fn prbs_has_maximal_period_and_two_valued_autocorrelation() {
    let d = Test::new().cmd("design-signal --kind prbs --fs 100 --order 7 --peak 0.5 -o p").success();
    let j = d.json("p.json");
    assert_eq!(j["samples_per_period"], 127);
    assert_eq!(j["design"]["taps"], serde_json::json!([7, 6]));
    let u = d.csv("p.csv").col("r1").to_vec();
    assert!(u.iter().all(|&v| v == 0.5 || v == -0.5));
    let n = u.len();
    for lag in 0..n {
        let r: f64 = (0..n).map(|i| u[i] * u[(i + lag) % n]).sum();
        let expect = if lag == 0 { 127.0 * 0.25 } else { -0.25 };
        assert!((r - expect).abs() < 1e-12, "lag {lag}: {r}");
    }
    // no shorter period
    assert!((1..n).all(|p| (0..n).any(|i| u[i] != u[(i + p) % n])));
}

#[test]
fn swept_sine_spectrum_lies_in_its_band() {
    let d =
        Test::new().cmd("design-signal --kind swept-sine --fs 200 --period-s 8 --band 1:20 -o s").success();
    let u = d.csv("s.csv").col("r1").to_vec();
    assert_eq!(u.len(), 1600);
    // bins are fs/N = 0.125 Hz apart: the band 1..20 Hz is bins 8..=160
    let power: Vec<f64> = (0..=800).map(|k| dft_bin(&u, k).norm_sqr()).collect();
    let total: f64 = power[1..].iter().sum();
    let band: f64 = power[8..=160].iter().sum();
    assert!(band / total > 0.99, "in band {}", band / total);
    let far: f64 = power[320..].iter().sum();
    assert!(far / total < 1e-6, "beyond twice the top frequency {}", far / total);
}

#[test]
fn prms_holds_bounded_levels() {
    let d = Test::new()
        .cmd("design-signal --kind prms --fs 100 --period-samples 1000 --clock-samples 5 --levels 5 --seed 4 --peak 2 -o p")
        .success();
    let u = d.csv("p.csv").col("r1").to_vec();
    assert!(u.chunks(5).all(|c| c.iter().all(|&v| v == c[0])));
    assert!(u.iter().all(|v| [-2.0, -1.0, 0.0, 1.0, 2.0].contains(v)), "five levels scaled to ±2");
    assert_eq!(u.iter().fold(0.0f64, |m, v| m.max(v.abs())), 2.0);
}

#[test]
fn hadamard_directions_write_one_experiment_per_direction_with_offsets() {
    let d = Test::new()
        .cmd("design-signal --fs 1000 --period-s 10 --lines 0.1:0.1:1.5,2:15 --profile prop-f --channels 2 --directions hadamard --names pp_ref,ps_ref --offset 7,15 -o h")
        .success();
    let j = d.json("h.json");
    assert_eq!(j["directions"], serde_json::json!([[1.0, 1.0], [1.0, -1.0]]));
    assert_eq!(j["experiments"][1]["file"], "h-d2.csv");
    assert!((j["directions_condition"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    let amp = nums(&j["channels"][0]["amplitude"]);
    let f = nums(&j["lines"]["freq_hz"]);
    for i in 0..amp.len() {
        assert!((amp[i] / amp[0] - f[i] / f[0]).abs() < 1e-9, "amplitude ∝ f");
    }
    let e1 = d.csv("h-d1.csv");
    let e2 = d.csv("h-d2.csv");
    for i in 0..e1.col("t").len() {
        let s = e1.col("pp_ref")[i] - 7.0;
        assert!((e1.col("ps_ref")[i] - 15.0 - s).abs() < 1e-12);
        assert!((e2.col("pp_ref")[i] - 7.0 - s).abs() < 1e-12);
        assert!((e2.col("ps_ref")[i] - 15.0 + s).abs() < 1e-12);
    }
}

#[test]
fn zippered_channels_excite_interleaved_line_sets() {
    let d = Test::new()
        .cmd("design-signal --fs 100 --period-s 10 --lines 0.1:0.1:2 --channels 2 --zipper -o z")
        .success();
    let j = d.json("z.json");
    assert_eq!(j["experiments"].as_array().unwrap().len(), 1);
    let a1 = nums(&j["channels"][0]["amplitude"]);
    let a2 = nums(&j["channels"][1]["amplitude"]);
    for i in 0..a1.len() {
        assert!((a1[i] > 0.0) != (a2[i] > 0.0), "line {i} belongs to exactly one channel");
        assert_eq!(a1[i] > 0.0, i % 2 == 0);
    }
    let csv = d.csv("z.csv");
    let ks: Vec<usize> = (1..=20).collect();
    for (c, own) in [("r1", &a1), ("r2", &a2)] {
        let x = csv.col(c);
        for (i, &k) in ks.iter().enumerate() {
            let v = dft_bin(x, k).norm();
            if own[i] == 0.0 {
                assert!(v < 1e-10, "{c}: line {k} should be silent");
            }
        }
    }
}

#[test]
fn random_odd_lists_detection_lines() {
    let d = Test::new()
        .cmd("design-signal --fs 100 --period-s 10 --lines 0.1:0.1:3 --line-set random-odd --phases random --seed 3 -o o")
        .success();
    let j = d.json("o.json");
    let exc: Vec<u64> = j["lines"]["k"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    let kinds: Vec<&str> =
        j["detection_lines"]["kind"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    assert!(exc.iter().all(|k| k % 2 == 1));
    assert_eq!(exc.len(), 10, "15 odd lines, one of every 3 left out");
    assert_eq!(kinds.iter().filter(|k| **k == "odd").count(), 5);
    assert_eq!(kinds.iter().filter(|k| **k == "even").count(), 15);
    let x = d.csv("o.csv").col("r1").to_vec();
    for k in j["detection_lines"]["k"].as_array().unwrap() {
        assert!(dft_bin(&x, k.as_u64().unwrap() as usize).norm() < 1e-10, "detection line {k} is excited");
    }
}

#[test]
fn same_inputs_and_seed_give_byte_identical_files() {
    let args = [
        "design-signal",
        "--fs",
        "1000",
        "--period-s",
        "1",
        "--periods",
        "3",
        "--lines",
        "1:100",
        "--phases",
        "random",
        "--seed",
        "42",
        "--crest-iterations",
        "20",
        "-o",
        "x",
        "--plot",
    ];
    let a = Test::new().args(&args).success();
    let b = Test::new().args(&args).success();
    for f in ["x.json", "x.csv", "x.svg"] {
        assert_eq!(a.bytes(f), b.bytes(f), "{f} differs between runs");
    }
    let c = Test::new()
        .cmd("design-signal --fs 1000 --period-s 1 --lines 1:100 --phases random --seed 43 -o x")
        .success();
    assert_ne!(a.json("x.json")["channels"][0]["phase_rad"], c.json("x.json")["channels"][0]["phase_rad"]);
}

#[test]
fn plot_is_an_svg_with_labelled_axes() {
    let d = Test::new()
        .cmd(&format!("design-signal --fs 50 --period-s 10 --lines {SECOND_ORDER_LINES} -o s --plot"))
        .success();
    let svg = String::from_utf8(d.bytes("s.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("Frequency [Hz]") && svg.contains("Time [s]"));
}

// ---- bad input: one-line error, documented exit code, no output -------------------------

#[test]
fn off_grid_line_names_the_line_and_nearest_valid_ones() {
    Test::new().cmd("design-signal --fs 1000 --period-s 10 --lines 0.1,0.15 -o s").fails(
        2,
        &[
            "line 0.15 Hz is off the grid k·0.1 Hz",
            "nearest: bin 1 = 0.1 Hz, bin 2 = 0.2 Hz",
            "(or give 'bins:1,2')",
        ],
        &["s.json", "s.csv"],
    );
}

#[test]
fn line_at_or_above_nyquist_is_rejected() {
    Test::new().cmd("design-signal --fs 50 --period-s 10 --lines 1,25 -o s").fails(
        2,
        &["25 Hz is at or above the Nyquist frequency fs/2 = 25 Hz"],
        &["s.json", "s.csv"],
    );
}

#[test]
fn non_integer_samples_per_period_is_rejected() {
    Test::new().cmd("design-signal --fs 1000 --period-s 0.0125 --lines 80 -o s").fails(
        2,
        &["a period of 0.0125 s at 1000 Hz", "12.5 samples, not a whole number", "(--period-s)"],
        &["s.json"],
    );
}

#[test]
fn bad_list_and_duplicate_lines_are_rejected() {
    let mut t = Test::new();
    t.cmd("design-signal --fs 100 --period-s 1 --lines 1:x -o s");
    t.fails(2, &["'x' in list '1:x' is not a number"], &["s.json"]);
    t.cmd("design-signal --fs 100 --period-s 1 --lines 1:3,2 -o s");
    t.fails(2, &["line 2 Hz is listed more than once"], &["s.json"]);
}

#[test]
fn prbs_period_mismatch_and_unknown_profile() {
    let mut t = Test::new();
    t.cmd("design-signal --kind prbs --fs 100 --order 5 --period-samples 40 -o s");
    t.fails(2, &["a PRBS of order 5 with 1 samples per bit has a period of 31 samples, not 40"], &["s.json"]);
    t.cmd("design-signal --fs 100 --period-s 1 --lines 1:3 --profile ramp -o s");
    t.fails(2, &["unknown amplitude profile 'ramp'"], &["s.json"]);
}

#[test]
fn profile_table_with_nan_names_file_line_and_column() {
    Test::new()
        .write("prof.csv", "freq_hz,amplitude\n0,1\n5,NaN\n10,2\n")
        .cmd("design-signal --fs 100 --period-s 1 --lines 1:9 --profile-csv prof.csv -o s")
        .fails(
            1,
            &["prof.csv: line 3, column 'amplitude': NaN is not a finite number"],
            &["s.json", "s.csv"],
        );
}

#[test]
fn profile_table_drives_amplitudes() {
    let d = Test::new()
        .write("prof.csv", "freq_hz,amplitude\n0,1\n10,3\n")
        .cmd("design-signal --fs 100 --period-s 1 --lines 1,5,10 --profile-csv prof.csv -o s")
        .success();
    let a = nums(&d.json("s.json")["channels"][0]["amplitude"]);
    assert!((a[1] / a[0] - 2.0 / 1.2).abs() < 1e-12 && (a[2] / a[0] - 3.0 / 1.2).abs() < 1e-12);
}

#[test]
fn a_failed_run_keeps_the_previous_good_output() {
    let mut t = Test::new();
    t.cmd("design-signal --fs 100 --period-s 1 --lines 1:5 -o s");
    let good = t.success();
    let json = good.bytes("s.json");
    let csv = good.bytes("s.csv");
    t.cmd("design-signal --fs 100 --period-s 1 --lines 1:5,0.5 -o s");
    t.fails(2, &["0.5 Hz is off the grid"], &[]);
    assert_eq!(std::fs::read(t.path("s.json")).unwrap(), json);
    assert_eq!(std::fs::read(t.path("s.csv")).unwrap(), csv);
}

#[test]
fn unwritable_output_is_an_io_error() {
    Test::new()
        .write("blocker", "a file, not a directory")
        .cmd("design-signal --fs 100 --period-s 1 --lines 1:5 -o blocker/s")
        .fails(1, &["blocker", "cannot create directory"], &[]);
}

#[test]
fn profile_table_without_amplitude_column_names_the_columns() {
    let mut t = Test::new();
    t.write("prof.csv", "freq_hz,gain\n0,1\n10,2\n")
        .cmd("design-signal --fs 100 --period-s 1 --lines 1:9 --profile-csv prof.csv -o s")
        .fails(1, &["prof.csv: no column 'amplitude' (columns: freq_hz, gain)"], &["s.json", "s.csv"]);
}

#[test]
fn direction_matrix_and_sweep_band_problems() {
    let mut t = Test::new();
    t.cmd("design-signal --fs 100 --period-s 1 --lines 1:9 --channels 3 --directions 1,1;1,-1 -o s").fails(
        2,
        &["the direction matrix has 2 rows but there are 3 channels (--directions)"],
        &["s.json"],
    );
    t.cmd("design-signal --fs 100 --period-s 1 --lines 1:9 --channels 3 --directions hadamard -o s").fails(
        2,
        &["hadamard directions need a power-of-two channel count, not 3"],
        &["s.json"],
    );
    t.cmd("design-signal --kind swept-sine --fs 100 --period-s 4 --band 0.7:10 -o s").fails(
        2,
        &[
            "swept-sine start 0.7 Hz is not a multiple of f0 = 2·fs/N = 0.5 Hz (fs = 100 Hz, N = 400)",
            "nearest: 0.5 Hz, 1 Hz",
        ],
        &["s.json"],
    );
}
