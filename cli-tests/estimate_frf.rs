//! `frfkit estimate-frf` end to end: noise-free recovery against analytic responses, the
//! closed-loop bias of the element-wise direct method, outputs, and every bad input.

use crate::support::{Test, hydraulic_g, inv2, nums, pi_zoh, second_order_zoh};
use frfkit::C64;
use nalgebra::{Matrix2, Vector2};
use serde_json::Value;

const SO_LINES: &str = "0.1:0.1:0.5,0.7:0.2:1.9,2.5,3:10,14,20";
const HYD_LINES: &str = "0.1:0.1:1.5,2:15";

/// Element `(o, i)` of an FRF file as complex numbers.
fn element(j: &Value, o: usize, i: usize) -> Vec<C64> {
    nums(&j["re"][o][i]).into_iter().zip(nums(&j["im"][o][i])).map(|(r, m)| C64::new(r, m)).collect()
}

fn open_loop_setup(periods: usize, noise: &str) -> Test {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json")
        .cmd(&format!("design-signal --fs 50 --period-s 10 --periods {periods} --lines {SO_LINES} -o sig"))
        .success();
    t.cmd(&format!("simulate --plant g.json --reference sig.csv --signal sig.json {noise} -o exp.csv --true-frf true.json"))
        .success();
    t
}

#[test]
fn open_loop_siso_noise_free_equals_the_zoh_plant_within_1e_9() {
    let mut t = open_loop_setup(4, "");
    let d = t
        .cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y --method direct -o est.json")
        .success();
    assert!(!d.stderr().contains("warning"), "open-loop data: no closed-loop warning: {}", d.stderr());
    let est = d.json("est.json");
    assert_eq!(est["schema"], "frfkit/frf@1");
    assert_eq!(est["inputs"], serde_json::json!(["u"]));
    let f = nums(&est["freq_hz"]);
    assert_eq!(f.len(), 23);
    for (g, &fk) in element(&est, 0, 0).iter().zip(&f) {
        let exact = second_order_zoh(fk, 0.02);
        assert!((g - exact).norm() < 1e-9 * exact.norm(), "{fk} Hz: {g} vs {exact}");
    }
    let std = nums(&est["std"][0][0]);
    assert!(std.iter().all(|s| *s < 1e-12), "noise-free std {std:?}");
}

#[test]
fn closed_loop_2x2_indirect_noise_free_recovers_g_t_and_cs_within_1e_9() {
    let mut t = Test::new();
    t.fixture("hydraulics/plant.json", "plant.json").fixture("hydraulics/controller.json", "pi.json");
    t.cmd(&format!(
        "design-signal --fs 1000 --period-s 10 --periods 3 --lines {HYD_LINES} --profile prop-f --channels 2 \
         --names pp_ref,ps_ref --offset 7,15 -o sig"
    ))
    .success();
    for e in 1..=2 {
        t.cmd(&format!(
            "simulate --plant plant.json --controller pi.json --reference sig-d{e}.csv --op pp=7,ps=15 -o cl{e}.csv"
        ))
        .success();
    }
    // zero initial state: the first period holds the transient and is discarded (default)
    let d = t
        .cmd("estimate-frf cl1.csv cl2.csv --signal sig.json --inputs up,us --outputs pp,ps -o g.json --t-out t.json --cs-out cs.json")
        .success();
    let (g, tt, cs) = (d.json("g.json"), d.json("t.json"), d.json("cs.json"));
    assert_eq!(tt["inputs"], serde_json::json!(["pp_ref", "ps_ref"]), "references taken from the signal");
    assert_eq!(cs["outputs"], serde_json::json!(["up", "us"]));
    let f = nums(&g["freq_hz"]);
    for (l, &fk) in f.iter().enumerate() {
        let get = |j: &Value| {
            Matrix2::new(element(j, 0, 0)[l], element(j, 0, 1)[l], element(j, 1, 0)[l], element(j, 1, 1)[l])
        };
        let g_true = hydraulic_g(fk);
        let c = Matrix2::from_diagonal(&Vector2::new(pi_zoh(fk), pi_zoh(fk)));
        let s = inv2(&(Matrix2::identity() + g_true * c));
        let (t_true, cs_true) = (g_true * c * s, c * s);
        assert!((get(&g) - g_true).norm() < 1e-9 * g_true.norm(), "G at {fk} Hz");
        assert!((get(&tt) - t_true).norm() < 1e-9 * t_true.norm(), "T at {fk} Hz");
        assert!((get(&cs) - cs_true).norm() < 1e-9 * cs_true.norm(), "CS at {fk} Hz");
    }
}

#[test]
fn elementwise_direct_method_is_biased_on_the_hydraulic_fixture() {
    let mut t = Test::new();
    for f in [
        "closed-loop-identity-d1.csv.gz",
        "closed-loop-identity-d2.csv.gz",
        "signal-identity.json",
        "true-frf.json",
    ] {
        t.fixture(&format!("hydraulics/{f}"), f);
    }
    let base = "estimate-frf closed-loop-identity-d1.csv.gz closed-loop-identity-d2.csv.gz --signal signal-identity.json \
                --inputs up,us --outputs pp,ps --transient-periods 0";
    let ew = t.cmd(&format!("{base} --method direct-elementwise -o ew.json")).success();
    assert!(
        ew.stderr().contains("biased by the interaction (thesis eqs. 4.9–4.10)"),
        "warning: {}",
        ew.stderr()
    );
    let dir = t.cmd(&format!("{base} --method direct -o dir.json")).success();
    assert!(
        dir.stderr().contains("warning: closed-loop data (CS varies over frequency)"),
        "{}",
        dir.stderr()
    );
    let ind = t.cmd(&format!("{base} --method indirect -o ind.json")).success();
    assert!(!ind.stderr().contains("warning"), "{}", ind.stderr());
    let truth = ind.json("true-frf.json");
    let (ew, ind) = (ew.json("ew.json"), ind.json("ind.json"));
    let (mut worst_ew, mut worst_ind, mut outside) = (0.0f64, 0.0f64, 0);
    for o in 0..2 {
        for i in 0..2 {
            let radius = nums(&ew["confidence"]["radius"][o][i]);
            for ((e, n), (g, r)) in element(&ew, o, i)
                .iter()
                .zip(element(&ind, o, i))
                .zip(element(&truth, o, i).iter().zip(&radius))
            {
                worst_ew = worst_ew.max((e - g).norm() / g.norm());
                worst_ind = worst_ind.max((n - g).norm() / g.norm());
                if (e - g).norm() > *r {
                    outside += 1;
                }
            }
        }
    }
    assert!(worst_ew > 0.01, "element-wise direct error {worst_ew}");
    assert!(worst_ind < worst_ew / 3.0, "indirect {worst_ind} vs element-wise {worst_ew}");
    assert!(outside >= 10, "the bias is not noise: only {outside} lines outside the 95 % discs");
}

#[test]
fn noisy_estimate_carries_std_confidence_coherence_and_operating_point() {
    let mut t = open_loop_setup(6, "--noise 0.002 --seed 3");
    let cmd = "estimate-frf exp.csv --signal sig.json --inputs u --outputs y --op speed=1250,ratio=0.97 --confidence 0.9 -o est.json --plot est.svg --plot-coherence coh.svg";
    let d = t.cmd(cmd).success();
    let est = d.json("est.json");
    assert_eq!(est["confidence"]["p"], 0.9);
    assert_eq!(est["dof"], 6.0, "3 noise bins on each side");
    assert_eq!(est["operating_point"], serde_json::json!({"ratio": 0.97, "speed": 1250.0}));
    let (std, radius, coh) =
        (nums(&est["std"][0][0]), nums(&est["confidence"]["radius"][0][0]), nums(&est["coherence"][0][0]));
    assert!(std.iter().zip(&radius).all(|(s, r)| *s > 0.0 && r > s), "radius > std > 0");
    // coherence = |ȳ|² / mean |y_p|² over the 5 periods after the transient, from the CSV
    let y = d.csv("exp.csv").col("y").to_vec();
    let ks: Vec<usize> = nums(&est["freq_hz"]).iter().map(|f| (f * 10.0).round() as usize).collect();
    for (c, &k) in coh.iter().zip(&ks) {
        let per: Vec<C64> = (1..6).map(|p| crate::support::dft_bin(&y[p * 500..(p + 1) * 500], k)).collect();
        let mean = per.iter().sum::<C64>() / 5.0;
        let power = per.iter().map(|v| v.norm_sqr()).sum::<f64>() / 5.0;
        assert!((c - mean.norm_sqr() / power).abs() < 1e-9, "coherence at bin {k}");
    }
    assert!(coh[0] > 0.9 && coh[22] < 0.5, "coherence high at low, low at high frequency: {coh:?}");
    let again = t.cmd(cmd).success();
    assert_eq!(again.bytes("est.json"), d.bytes("est.json"), "deterministic");
    let svg = String::from_utf8(d.bytes("est.svg")).unwrap();
    assert!(svg.contains("from u to y") && svg.contains("90 % confidence"));
    let coh_svg = String::from_utf8(d.bytes("coh.svg")).unwrap();
    assert!(coh_svg.contains("Coherence [-]") && coh_svg.matches("<circle").count() >= 23);
}

#[test]
fn exclusions_drop_lines() {
    let mut t = open_loop_setup(3, "");
    let d = t
        .cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y --exclude-hz 0.3,14 --exclude-harmonics 2.5:3 -o est.json")
        .success();
    let f = nums(&d.json("est.json")["freq_hz"]);
    for gone in [0.3, 14.0, 2.5, 5.0, 7.5] {
        assert!(!f.contains(&gone), "{gone} Hz not dropped");
    }
    assert_eq!(f.len(), 23 - 4, "7.5 Hz is not a line; 0.3, 14, 2.5, 5 are");
    t.cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y --exclude-hz 0.6 -o est2.json")
        .fails(2, &["0.6 Hz is not an excited line (--exclude-hz)"], &["est2.json"]);
}

#[test]
fn without_signal_json_the_excitation_comes_from_flags() {
    let mut t = open_loop_setup(3, "");
    let d = t
        .cmd(&format!("estimate-frf exp.csv --fs 50 --period-samples 500 --lines {SO_LINES} --inputs u --outputs y -o est.json"))
        .success();
    assert_eq!(nums(&d.json("est.json")["freq_hz"]).len(), 23);
    // the same lines by DFT bin index (fs/N = 0.1 Hz): the same FRF, bit for bit
    let bins = "bins:1:5,7:2:19,25,30:10:100,140,200";
    let b = t
        .cmd(&format!("estimate-frf exp.csv --fs 50 --period-samples 500 --lines {bins} --inputs u --outputs y -o bins.json"))
        .success();
    for key in ["freq_hz", "response", "std"] {
        assert_eq!(b.json("bins.json")[key], d.json("est.json")[key], "{key}");
    }
    // the sample rate from the file's time column
    let n = t
        .cmd(&format!(
            "estimate-frf exp.csv --period-samples 500 --lines {SO_LINES} --inputs u --outputs y -o nofs.json"
        ))
        .success();
    for key in ["freq_hz", "response", "std"] {
        assert_eq!(n.json("nofs.json")[key], d.json("est.json")[key], "{key}");
    }
    let text = std::fs::read_to_string(t.path("exp.csv")).unwrap();
    let no_t: String = text.lines().map(|l| l.split_once(',').unwrap().1.to_string() + "\n").collect();
    t.write("no-t.csv", no_t);
    t.cmd(&format!(
        "estimate-frf no-t.csv --period-samples 500 --lines {SO_LINES} --inputs u --outputs y -o e.json"
    ))
    .fails(
        2,
        &["no-t.csv: no time column to take the sample rate from; give it", "(--fs)"],
        &["e.json"],
    );
    t.cmd(
        "estimate-frf exp.csv --fs 50 --period-samples 500 --lines bins:0,3 --inputs u --outputs y -o e.json",
    )
    .fails(2, &["bin 0 is outside 1…249"], &["e.json"]);
    t.cmd(
        "estimate-frf exp.csv --fs 50 --period-samples 500 --lines bins:2.5 --inputs u --outputs y -o e.json",
    )
    .fails(2, &["bin 2.5 in 'bins:2.5' is not a whole number"], &["e.json"]);
    t.cmd(
        "estimate-frf exp.csv --fs 50 --period-samples 500 --lines 0.1,0.15 --inputs u --outputs y -o e.json",
    )
    .fails(
        2,
        &[
            "line 0.15 Hz is off the grid k·0.1 Hz",
            "nearest: bin 1 = 0.1 Hz, bin 2 = 0.2 Hz",
            "(or give 'bins:1,2')",
        ],
        &["e.json"],
    );
}

// ---- bad input -----------------------------------------------------------------------------

#[test]
fn missing_column_names_the_file_and_the_columns() {
    let mut t = open_loop_setup(3, "");
    t.cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs yy -o e.json").fails(
        1,
        &["exp.csv: no column 'yy' (columns: r1, u, y)"],
        &["e.json"],
    );
}

#[test]
fn nan_row_names_file_line_and_column() {
    let mut t = open_loop_setup(3, "");
    let text = std::fs::read_to_string(t.path("exp.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let fields: Vec<&str> = lines[700].split(',').collect();
    lines[700] = format!("{},{},{},NaN", fields[0], fields[1], fields[2]);
    t.write("bad.csv", lines.join("\n") + "\n");
    t.cmd("estimate-frf bad.csv --signal sig.json --inputs u --outputs y -o e.json").fails(
        1,
        &["bad.csv: line 701, column 'y': NaN is not a finite number"],
        &["e.json"],
    );
}

#[test]
fn too_few_periods_and_partial_periods_are_rejected() {
    let mut t = open_loop_setup(1, "");
    t.cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y -o e.json")
        .fails(1, &["exp.csv: 1 period(s) of 500 samples and 1 transient period(s) to discard: none remains; with one period, discard none", "(--transient-periods)"], &["e.json"]);
    t.cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y --transient-periods 0 --noise-estimate periods -o e.json")
        .fails(1, &["exp.csv: 1 period of 500 samples after 0 transient period(s): the spread over periods needs at least 2"], &["e.json"]);
    let mut t = open_loop_setup(2, "");
    let text = std::fs::read_to_string(t.path("exp.csv")).unwrap();
    let cut: Vec<&str> = text.lines().take(1 + 730).collect();
    t.write("cut.csv", cut.join("\n") + "\n");
    t.cmd("estimate-frf cut.csv --signal sig.json --inputs u --outputs y --transient-periods 0 -o e.json")
        .fails(1, &["cut.csv: 730 rows are not a whole number of periods of 500 samples (1 periods and 230 samples)"], &["e.json"]);
    t.cmd("estimate-frf cut.csv --signal sig.json --inputs u --outputs y --transient-periods 0 --noise-estimate periods -o e.json")
        .fails(1, &["cut.csv: 730 samples are not a whole number of periods"], &["e.json"]);
}

#[test]
fn singular_excitation_names_the_line() {
    let mut t = open_loop_setup(3, "");
    // 0.6 Hz lies on the grid but is not excited
    let lines = "0.1:0.1:0.6";
    t.cmd(&format!(
        "estimate-frf exp.csv --fs 50 --period-samples 500 --lines {lines} --inputs u --outputs y -o e.json"
    ))
    .fails(1, &["line 0.6 Hz: no plant input excitation"], &["e.json"]);
    let d = t
        .cmd(&format!("estimate-frf exp.csv --fs 50 --period-samples 500 --lines {lines} --inputs u --outputs y --drop-singular -o e.json"))
        .success();
    assert!(d.stderr().contains("warning: dropped line 0.6 Hz"));
    assert_eq!(nums(&d.json("e.json")["freq_hz"]).len(), 5);
}

#[test]
fn method_needs_its_signals() {
    let mut t = open_loop_setup(3, "");
    t.cmd("estimate-frf exp.csv --signal sig.json --outputs y --method direct -o e.json").fails(
        2,
        &["this method needs the plant input columns (--inputs)"],
        &["e.json"],
    );
    t.cmd("estimate-frf exp.csv --signal sig.json --outputs y --inputs u --method controller -o e.json")
        .fails(2, &["the known-controller method needs the controller (--controller)"], &["e.json"]);
}

#[test]
fn report_shows_odd_distortion_at_odd_detection_lines_only_for_a_cubic_plant() {
    // random-odd multisine: odd detection lines pick up odd-order distortion (a cubic), even
    // detection lines only even-order distortion, which a cubic does not produce
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json");
    t.cmd("design-signal --fs 50 --period-s 10 --periods 9 --lines 0.1:0.1:10 --line-set random-odd --phases random --seed 4 --peak 10 -o sig")
        .success();
    let sig = t.cmd("design-signal --fs 50 --period-s 10 --periods 9 --lines 0.1:0.1:10 --line-set random-odd --phases random --seed 4 --peak 10 -o sig2").success().json("sig2.json");
    let kinds: Vec<String> = sig["detection_lines"]["kind"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k.as_str().unwrap().to_string())
        .collect();
    let ratio = |t: &mut Test, cubic: &str, name: &str| -> (f64, f64) {
        t.cmd(&format!(
            "simulate --plant g.json --reference sig.csv --noise 0.0001 --seed 2 {cubic} -o {name}.csv"
        ))
        .success();
        let d = t.cmd(&format!("estimate-frf {name}.csv --signal sig.json --inputs u --outputs y --method direct --report {name}.json --distortion-threshold -60 -o {name}-g.json")).success();
        let rep = d.json(&format!("{name}.json"));
        let y = &rep["experiments"][0]["channels"][0];
        assert_eq!(y["name"], "y");
        let (lvl, noise) = (nums(&y["detection_level"]), nums(&y["detection_noise"]));
        let median = |odd: bool| {
            let mut r: Vec<f64> = lvl
                .iter()
                .zip(&noise)
                .zip(&kinds)
                .filter(|(_, k)| (k.as_str() == "odd") == odd)
                .map(|((l, n), _)| l / n)
                .collect();
            r.sort_by(f64::total_cmp);
            r[r.len() / 2]
        };
        (median(true), median(false))
    };
    let (lin_odd, lin_even) = ratio(&mut t, "", "lin");
    let (nl_odd, nl_even) = ratio(&mut t, "--output-cubic 10", "nl");
    // the summary: linear plant linear; the cubic one odd, found above the excited band too
    let schema = crate::formats::schema("estimate-report@1.json");
    crate::formats::valid(&schema, &t.json("nl.json"), "report with a distortion summary");
    let lin = &t.json("lin.json")["experiments"][0];
    assert_eq!(lin["distortion"][0]["verdict"], "linear", "{}", lin["distortion"][0]["reason"]);
    assert_eq!(lin["transient"]["steady"], true);
    let nl = &t.json("nl.json")["experiments"][0]["distortion"][0];
    assert_eq!(nl["verdict"], "odd-dominates", "{}", nl["reason"]);
    assert!(nl.get("even_db").is_none(), "a cubic makes no even distortion: {nl}");
    let bands = nl["bands"].as_array().unwrap();
    let above = bands.last().unwrap();
    assert_eq!(above["above_band"], true);
    // 3 × the top line 9.9 Hz, capped below Nyquist (25 Hz)
    assert!((above["f_hi_hz"].as_f64().unwrap() - 24.9).abs() < 1e-9, "{above}");
    let top = &bands[bands.len() - 2];
    let (odd, noise) = (top["odd_level"].as_f64().unwrap(), top["noise_level"].as_f64().unwrap());
    assert!(odd > 10.0 * noise, "odd detection lines in the top band: odd {odd} vs noise {noise}");
    let even = top["even_level"].as_f64().unwrap();
    assert!(even < 2.0 * noise, "no even distortion: {even} vs noise {noise}");
    // with a threshold above the odd level it is linear enough; the plot carries the verdict
    let odd_db = nl["odd_db"].as_f64().unwrap();
    t.cmd(&format!("estimate-frf nl.csv --signal sig.json --inputs u --outputs y --method direct --report nl2.json --distortion-threshold {} --distortion-plot d.svg -o nl2-g.json", odd_db + 5.0))
        .success();
    assert_eq!(t.json("nl2.json")["experiments"][0]["distortion"][0]["verdict"], "linear-enough");
    let svg = String::from_utf8(t.bytes("d.svg")).unwrap();
    assert!(svg.contains("linear enough") && svg.contains("odd non-excited"), "distortion plot");
    t.cmd("estimate-frf nl.csv --signal sig.json --inputs u --outputs y --distortion-plot d.svg -o x.json")
        .fails(2, &["the distortion plot is drawn from the report (--distortion-plot)"], &["x.json"]);
    eprintln!(
        "detection/noise medians: linear odd {lin_odd:.2} even {lin_even:.2}; cubic odd {nl_odd:.1} even {nl_even:.2}"
    );
    assert!(
        lin_odd < 4.0 && lin_even < 4.0,
        "linear plant: detection lines at the noise floor ({lin_odd}, {lin_even})"
    );
    assert!(nl_odd > 10.0, "cubic plant: odd detection lines well above the noise ({nl_odd})");
    assert!(nl_even < 4.0, "cubic plant: even detection lines stay at the noise floor ({nl_even})");
}

#[test]
fn convergence_and_normality_outputs() {
    let mut t = open_loop_setup(12, "--noise 0.002 --seed 9");
    let d = t
        .cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y --report rep.json --normality --convergence conv -o est.json")
        .success();
    let conv = d.json("conv.json");
    assert_eq!(conv["schema"], "frfkit/convergence@1");
    let e = nums(&conv["series"][0]["e_r"]);
    assert_eq!(e.len(), 11);
    assert!(e[10] < 1e-12 && e[0] > e[5] && e[5] > e[10], "e_R decreases to 0: {e:?}");
    assert!(String::from_utf8(d.bytes("conv.svg")).unwrap().contains("Number of periods"));
    let rep = d.json("rep.json");
    let norm = &rep["normality"];
    assert_eq!(norm["tested"], 23);
    assert!(norm["rejected"].as_u64().unwrap() <= 6, "Gaussian noise: few rejections ({})", norm["rejected"]);
    assert!(d.stderr().contains("normality (Lilliefors"));
    // SNR of eq. (3.7) from the report equals |mean|/sd of the per-period DFTs in the CSV
    let y = d.csv("exp.csv").col("y").to_vec();
    let snr = nums(&rep["experiments"][0]["channels"][0]["snr"]);
    let per: Vec<C64> = (1..12).map(|p| crate::support::dft_bin(&y[p * 500..(p + 1) * 500], 1)).collect();
    let mean = per.iter().sum::<C64>() / 11.0;
    let sd = (per.iter().map(|v| (v - mean).norm_sqr()).sum::<f64>() / 10.0).sqrt();
    assert!((snr[0] - mean.norm() / sd).abs() < 1e-9 * snr[0]);
    t.cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y --normality -o x.json").fails(
        2,
        &["the normality tests are part of the report (--normality)"],
        &["x.json"],
    );
}

#[test]
fn h1_on_random_excitation_of_the_second_order_plant() {
    // white (uniform) random excitation: a PRMS held one sample, one 1000 s "period"
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json")
        .cmd("design-signal --kind prms --fs 50 --period-samples 50000 --clock-samples 1 --seed 5 -o noise")
        .success();
    for (name, noise) in [("clean", ""), ("noisy", "--noise 0.003 --seed 8")] {
        t.cmd(&format!("simulate --plant g.json --reference noise.csv {noise} -o {name}.csv")).success();
    }
    let cmd = |name: &str| {
        format!(
            "estimate-frf {name}.csv --method h1 --inputs u --outputs y --segment-samples 1000 --band 0.1:20 -o {name}-g.json"
        )
    };
    let clean = t.cmd(&cmd("clean")).success().json("clean-g.json");
    let coh = nums(&clean["coherence"][0][0]);
    assert!(
        coh.iter().all(|c| *c > 0.99),
        "noise-free coherence {:?}",
        coh.iter().cloned().fold(1.0, f64::min)
    );
    let noisy = t.cmd(&cmd("noisy")).success();
    let est = noisy.json("noisy-g.json");
    let f = nums(&est["freq_hz"]);
    assert_eq!(f.len(), 399, "0.1 .. 20 Hz at fs/L = 0.05 Hz");
    let radius = nums(&est["confidence"]["radius"][0][0]);
    let inside = element(&est, 0, 0)
        .iter()
        .zip(&f)
        .zip(&radius)
        .filter(|((g, fk), r)| (**g - second_order_zoh(**fk, 0.02)).norm() <= **r)
        .count();
    let coverage = inside as f64 / f.len() as f64;
    assert!((0.88..=0.995).contains(&coverage), "95 % discs cover {coverage} of the bins");
    assert!(noisy.stderr().contains("equivalent averages"));
    t.cmd("estimate-frf clean.csv --method h1 --inputs u --outputs y --segment-samples 1000 --window kaiser -o x.json")
        .fails(2, &["unknown window 'kaiser'"], &["x.json"]);
    t.cmd("estimate-frf clean.csv --method h1 --inputs u --outputs y --segment-samples 60000 -o x.json")
        .fails(1, &["clean.csv: the record holds 0 segment(s) of 60000 samples"], &["x.json"]);
}

#[test]
fn a_record_from_rest_biases_the_plain_average_but_not_lpm_or_transient_removal() {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json")
        .cmd("design-signal --fs 50 --period-s 10 --periods 3 --lines 0.1:0.1:8 --phases random --seed 2 -o sig")
        .success();
    t.cmd("simulate --plant g.json --reference sig.csv -o rest.csv").success();
    let base = "estimate-frf rest.csv --signal sig.json --inputs u --outputs y";
    let worst = |j: &Value| {
        let f = nums(&j["freq_hz"]);
        element(j, 0, 0)
            .iter()
            .zip(&f)
            .map(|(g, fk)| (g - second_order_zoh(*fk, 0.02)).norm() / second_order_zoh(*fk, 0.02).norm())
            .fold(0.0, f64::max)
    };
    let plain = worst(
        &t.cmd(&format!("{base} --transient-periods 0 --method direct -o plain.json"))
            .success()
            .json("plain.json"),
    );
    let removed_json = t
        .cmd(&format!(
            "{base} --transient-periods 0 --method direct --transient-degree 2 --noise-bins 2 -o removed.json"
        ))
        .success()
        .json("removed.json");
    let removed = worst(&removed_json);
    // the file's dof is the one the std and discs use: 2D − (degree + 1) = 4 − 3 = 1, and the
    // disc radius is std·sqrt(F⁻¹(p; 2, 2ν)) = std·sqrt(ν((1 − p)^(−1/ν) − 1))
    let nu = removed_json["dof"].as_f64().unwrap();
    assert_eq!(nu, 1.0);
    let p = removed_json["confidence"]["p"].as_f64().unwrap();
    let factor = (nu * ((1.0 - p).powf(-1.0 / nu) - 1.0)).sqrt();
    for (r, s) in
        nums(&removed_json["confidence"]["radius"][0][0]).iter().zip(nums(&removed_json["std"][0][0]))
    {
        assert!((r / s - factor).abs() < 1e-9 * factor, "radius/std {} vs {factor}", r / s);
    }
    let d = t.cmd(&format!("{base} --method lpm -o lpm.json")).success();
    let lpm = worst(&d.json("lpm.json"));
    assert!(plain > 1e-3, "the transient biases the plain average: {plain}");
    assert!(removed < plain / 30.0, "transient removal: {removed} vs {plain}");
    assert!(lpm < plain / 30.0, "LPM: {lpm} vs {plain}");
    assert!(d.stderr().contains("3 period(s) of 500 samples after 0 transient period(s)"), "{}", d.stderr());
    // the steady-state check: the first period of a record from rest leaks into the
    // non-excited bins; with it discarded the later periods agree
    let warned = t.cmd(&format!("{base} --transient-periods 0 --method direct -o plain.json")).success();
    assert!(warned.stderr().contains("not in steady state at its start"), "{}", warned.stderr());
    let settled = t.cmd(&format!("{base} --method direct -o settled.json")).success();
    assert!(!settled.stderr().contains("steady state at its start"), "{}", settled.stderr());
    assert!(settled.stderr().contains("relative to the later periods'"), "{}", settled.stderr());
}

#[test]
fn one_period_records_estimate_with_noise_from_the_even_bins() {
    // one steady period of an odd multisine (odd bins excited, even ones empty), as a rig
    // logs it: the estimate needs no second period, its noise comes from the even bins
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json")
        .cmd("design-signal --fs 50 --period-s 10 --periods 1 --lines bins:1:2:99 -o sig")
        .success();
    t.cmd("simulate --plant g.json --reference sig.csv --signal sig.json --start periodic --noise 0.002 --seed 3 -o one.csv")
        .success();
    let d = t
        .cmd("estimate-frf one.csv --signal sig.json --inputs u --outputs y --transient-periods 0 -o g1.json")
        .success();
    let j = d.json("g1.json");
    assert_eq!(j["dof"].as_f64(), Some(6.0), "2·D = 6 even bins per line");
    let f = nums(&j["freq_hz"]);
    assert_eq!(f.len(), 50);
    let std = nums(&j["std"][0][0]);
    let mut z2 = 0.0;
    for ((g, fk), s) in element(&j, 0, 0).iter().zip(&f).zip(&std) {
        let exact = second_order_zoh(*fk, 0.02);
        z2 += (g - exact).norm_sqr() / (s * s);
    }
    // |e|²/σ̂² averages ν/(ν − 1) = 1.2 over the 50 lines (sd ≈ 0.25)
    let mean = z2 / f.len() as f64;
    assert!((0.5..2.2).contains(&mean), "mean |e|²/σ̂² {mean}");
    assert!(
        d.stderr().contains("one period — ") && d.stderr().contains("transient) component"),
        "{}",
        d.stderr()
    );
    assert!(!d.stderr().contains("warning"), "{}", d.stderr());
    // the same lines given as a user-chosen noise set give the same FRF
    let g2 = t
        .cmd("estimate-frf one.csv --signal sig.json --inputs u --outputs y --transient-periods 0 --noise-lines bins:2:2:100 -o g2.json")
        .success()
        .json("g2.json");
    assert_eq!(g2["re"], j["re"]);
    t.cmd("estimate-frf one.csv --signal sig.json --inputs u --outputs y --transient-periods 0 --noise-lines bins:3 -o g3.json")
        .fails(2, &["--noise-lines", "bin 3) is an excited line"], &["g3.json"]);
    // a record from rest is flagged
    t.cmd("simulate --plant g.json --reference sig.csv --signal sig.json --noise 1e-5 -o rest.csv").success();
    let d = t
        .cmd("estimate-frf rest.csv --signal sig.json --inputs u --outputs y --transient-periods 0 -o r.json")
        .success();
    assert!(d.stderr().contains("the record is not in steady state"), "{}", d.stderr());
}

#[test]
fn lpm_on_random_excitation_without_a_signal_file() {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json")
        .cmd("design-signal --kind prms --fs 50 --period-samples 20000 --clock-samples 1 --seed 6 -o noise")
        .success();
    t.cmd("simulate --plant g.json --reference noise.csv -o rand.csv").success();
    let d = t.cmd("estimate-frf rand.csv --method lpm --inputs u --outputs y --band 0.1:10 --lpm-out side.json -o g-lpm.json").success();
    assert!(d.stderr().contains("local polynomial method: degree 2"));
    let side = d.json("side.json");
    assert_eq!(side["schema"], "frfkit/lpm@1");
    assert!(
        nums(&side["noise_std"][0]).iter().all(|s| *s < 1e-6),
        "noise-free record: only the polynomial misfit remains"
    );
    let j = d.json("g-lpm.json");
    let f = nums(&j["freq_hz"]);
    assert_eq!(f.len(), 3961, "every bin of the 400 s record from 0.1 to 10 Hz (0.0025 Hz apart)");
    let mean: f64 = element(&j, 0, 0)
        .iter()
        .zip(&f)
        .map(|(g, fk)| (g - second_order_zoh(*fk, 0.02)).norm() / second_order_zoh(*fk, 0.02).norm())
        .sum::<f64>()
        / f.len() as f64;
    assert!(mean < 1e-3, "LPM mean relative error on a leaky random record {mean}");
    t.cmd("estimate-frf rand.csv --method lpm --inputs u --outputs y --lpm-half-width 2 -o x.json").fails(
        2,
        &["the LPM window of 5 bins does not exceed the 6 parameters"],
        &["x.json"],
    );
}

#[test]
fn robust_method_reports_nonlinear_distortion_for_a_cubic_plant_only() {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json");
    let m = 6;
    for r in 0..m {
        t.cmd(&format!("design-signal --fs 50 --period-s 10 --periods 5 --lines 0.1:0.1:5 --phases random --seed {r} --peak 20 -o sig{r}")).success();
    }
    let split = |t: &mut Test, cubic: &str, tag: &str| -> (f64, f64) {
        let mut files = Vec::new();
        for r in 0..m {
            let f = format!("{tag}{r}.csv");
            t.cmd(&format!(
                "simulate --plant g.json --reference sig{r}.csv --noise 0.0001 --seed {r} {cubic} -o {f}"
            ))
            .success();
            files.push(f);
        }
        let d = t
            .cmd(&format!("estimate-frf {} --signal sig0.json --inputs u --outputs y --method direct --realisations {m} --report {tag}-rep.json -o {tag}-bla.json", files.join(" ")))
            .success();
        assert!(d.stderr().contains("robust method: 6 realisations"), "{}", d.stderr());
        let rep = d.json(&format!("{tag}-rep.json"));
        let (nl, noise) =
            (nums(&rep["robust"]["nonlinear_std"][0][0]), nums(&rep["robust"]["noise_std"][0][0]));
        let mut ratio: Vec<f64> = nl.iter().zip(&noise).map(|(a, b)| a / b).collect();
        ratio.sort_by(f64::total_cmp);
        let bla = d.json(&format!("{tag}-bla.json"));
        assert_eq!(bla["confidence"]["p"], 0.95);
        (ratio[ratio.len() / 2], ratio[ratio.len() * 9 / 10])
    };
    let (lin_median, lin_p90) = split(&mut t, "", "lin");
    let (nl_median, _) = split(&mut t, "--output-cubic 2", "cub");
    assert!(lin_median < 0.5 && lin_p90 < 1.5, "linear plant: distortion ≈ 0 ({lin_median}, {lin_p90})");
    assert!(nl_median > 3.0, "cubic plant: distortion clearly above the noise ({nl_median})");
    t.cmd("estimate-frf lin0.csv lin1.csv lin2.csv --signal sig0.json --inputs u --outputs y --realisations 2 -o x.json")
        .fails(2, &["3 files cannot form 2 realisations"], &["x.json"]);
}

#[test]
fn exact_confidence_widens_the_discs_at_low_input_snr() {
    let mut t = open_loop_setup(9, "--noise 0.0005 --input-noise 0.5 --seed 4");
    let base = "estimate-frf exp.csv --signal sig.json --inputs u --outputs y --method direct";
    let f = t.cmd(&format!("{base} -o f.json")).success().json("f.json");
    let e = t.cmd(&format!("{base} --confidence-method exact -o e.json")).success().json("e.json");
    let (rf, re) = (nums(&f["confidence"]["radius"][0][0]), nums(&e["confidence"]["radius"][0][0]));
    assert_eq!(nums(&f["re"][0][0]), nums(&e["re"][0][0]), "same estimate");
    let ratios: Vec<f64> = re.iter().zip(&rf).map(|(a, b)| a / b).collect();
    assert!(ratios.iter().all(|r| r.is_finite() && *r > 0.3), "{ratios:?}");
    assert!(
        ratios.iter().any(|r| (r - 1.0).abs() > 0.05),
        "the exact discs differ from the Gaussian ones: {ratios:?}"
    );
    t.cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y --method indirect --confidence-method exact -o x.json")
        .fails(2, &["exact discs apply to one SISO experiment with the direct method", "(--confidence-method)"], &["x.json"]);
}

#[test]
fn zippered_open_loop_experiment_gives_every_column_at_its_own_lines() {
    let mut t = Test::new();
    t.fixture("hydraulics/plant.json", "plant.json");
    t.cmd("design-signal --fs 1000 --period-s 10 --periods 3 --lines 0.1:0.1:3 --channels 2 --zipper -o zip")
        .success();
    t.cmd("simulate --plant plant.json --reference zip.csv --signal zip.json --start periodic -o zexp.csv")
        .success();
    let d = t
        .cmd("estimate-frf zexp.csv --signal zip.json --zipper --inputs up,us --outputs pp,ps --method direct --transient-periods 0 -o zg.json")
        .success();
    assert!(d.stderr().contains("zipper: 15 groups of 2 interleaved lines"), "{}", d.stderr());
    let g = d.json("zg.json");
    let f = nums(&g["freq_hz"]);
    assert_eq!(f.len(), 15);
    for (gi, fk) in f.iter().enumerate() {
        // group gi holds lines 2gi+1 (input 1, odd index) and 2gi+2 (input 2) of 0.1 Hz
        let own = [fk - 0.05, fk + 0.05];
        for o in 0..2 {
            for (i, f_own) in own.iter().enumerate() {
                let exact = hydraulic_g(*f_own)[(o, i)];
                let got = element(&g, o, i)[gi];
                assert!((got - exact).norm() < 1e-9 * exact.norm(), "group {gi} element ({o},{i})");
            }
        }
    }
    t.cmd("estimate-frf zexp.csv --signal zip.json --zipper --inputs up,us --outputs pp,ps --report r.json -o x.json")
        .fails(2, &["zippered excitation works with the direct, indirect and element-wise methods", "(--zipper)"], &["x.json", "r.json"]);
}

#[test]
fn convergence_decreases_on_the_noisy_fixtures() {
    let mut t = Test::new();
    t.fixture("second-order/experiment.csv.gz", "exp.csv.gz").fixture("second-order/signal.json", "sig.json");
    let d = t.cmd("estimate-frf exp.csv.gz --signal sig.json --inputs u --outputs y --method direct --convergence conv -o g.json").success();
    let e = nums(&d.json("conv.json")["series"][0]["e_r"]);
    assert_eq!(e.len(), 49);
    let (early, late) = (e[..5].iter().sum::<f64>() / 5.0, e[40..45].iter().sum::<f64>() / 5.0);
    assert!(early > 4.0 * late && e[48] < 1e-12, "e_R(m) falls with m: {early} → {late}");
    for f in ["closed-loop-identity-d1.csv.gz", "closed-loop-identity-d2.csv.gz", "signal-identity.json"] {
        t.fixture(&format!("hydraulics/{f}"), f);
    }
    let d = t
        .cmd("estimate-frf closed-loop-identity-d1.csv.gz closed-loop-identity-d2.csv.gz --signal signal-identity.json --inputs up,us --outputs pp,ps --transient-periods 0 --convergence hconv -o h.json")
        .success();
    let series = d.json("hconv.json")["series"].as_array().unwrap().len();
    assert_eq!(series, 4, "two outputs of two experiments");
}

#[test]
fn csv_dialects_give_the_same_frf_and_errors_name_the_flag() {
    let mut t = open_loop_setup(3, "");
    let d = t.cmd("estimate-frf exp.csv --signal sig.json --inputs u --outputs y -o est.json").success();
    let want = d.json("est.json");
    let text = std::fs::read_to_string(t.path("exp.csv")).unwrap();
    let (header, rows) = text.split_once('\n').unwrap();
    // semicolons, decimal commas and a trailing separator, as a European spreadsheet writes
    t.write(
        "eu.csv",
        format!(
            "{};\n{}",
            header.replace(',', ";"),
            rows.replace(',', ";").replace('.', ",").replace('\n', ";\n")
        ),
    );
    // no header at all
    t.write("bare.csv", rows);
    let cols = header.trim();
    for (file, flags) in [
        ("eu.csv", "--csv-separator ; --decimal-comma".to_string()),
        ("bare.csv", format!("--no-header --csv-columns {cols}")),
    ] {
        let d = t
            .cmd(&format!("estimate-frf {file} --signal sig.json --inputs u --outputs y {flags} -o got.json"))
            .success();
        for key in ["freq_hz", "response", "std"] {
            assert_eq!(d.json("got.json")[key], want[key], "{file}: {key}");
        }
    }
    t.cmd("estimate-frf eu.csv --signal sig.json --inputs u --outputs y -o x.json").fails(
        1,
        &["eu.csv", "(--csv-separator)"],
        &["x.json"],
    );
    t.cmd("estimate-frf bare.csv --signal sig.json --inputs u --outputs y -o x.json").fails(
        1,
        &["bare.csv", "a file without a header?", "(--csv-columns)"],
        &["x.json"],
    );
}

#[test]
fn one_period_distortion_summary_finds_the_harmonics_above_the_band() {
    // one steady period of a random-odd multisine up to 2 Hz through a cubic output: the odd
    // harmonics land between 2 and 6 Hz; with one period odd is tested against the even bins
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json");
    t.cmd("design-signal --fs 50 --period-s 10 --periods 5 --lines 0.1:0.1:2 --line-set random-odd --phases random --seed 4 --peak 10 -o sig")
        .success();
    for (name, cubic) in [("lin", ""), ("nl", "--output-cubic 10")] {
        // settled: 5 periods from rest (the periodic start is for linear loops), the last kept
        t.cmd(&format!(
            "simulate --plant g.json --reference sig.csv --noise 1e-5 --seed 1 {cubic} -o {name}-all.csv"
        ))
        .success();
        let text = std::fs::read_to_string(t.path(&format!("{name}-all.csv"))).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let kept: Vec<&str> =
            std::iter::once(lines[0]).chain(lines[lines.len() - 500..].iter().copied()).collect();
        t.write(&format!("{name}.csv"), kept.join("\n") + "\n");
    }
    let run = |t: &mut Test, name: &str| -> Value {
        t.cmd(&format!("estimate-frf {name}.csv --signal sig.json --inputs u --outputs y --transient-periods 0 --report {name}-r.json -o {name}-g.json"))
            .success()
            .json(&format!("{name}-r.json"))
    };
    let lin = run(&mut t, "lin");
    let d = &lin["experiments"][0]["distortion"][0];
    assert_eq!(d["verdict"], "linear", "{}", d["reason"]);
    assert!(d["reason"].as_str().unwrap().contains("even distortion is not separable"), "{d}");
    assert_eq!(lin["experiments"][0]["periods"], 1);
    assert_eq!(lin["experiments"][0]["transient"]["check"], "one-period");
    let nl = run(&mut t, "nl");
    let schema = crate::formats::schema("estimate-report@1.json");
    crate::formats::valid(&schema, &lin, "one-period report");
    crate::formats::valid(&schema, &nl, "one-period report with distortion");
    let d = &nl["experiments"][0]["distortion"][0];
    assert_eq!(d["verdict"], "odd-dominates", "{}", d["reason"]);
    let above = d["bands"].as_array().unwrap().last().unwrap().clone();
    assert_eq!(above["above_band"], true);
    let (odd, even) = (above["odd_level"].as_f64().unwrap(), above["even_level"].as_f64().unwrap());
    assert!(odd > 30.0 * even, "harmonics above the band: odd {odd} vs even {even}");
}

/// The weak-input mask of an FRF file, per input.
fn weak_mask(j: &Value) -> Vec<Vec<bool>> {
    j["input_level"]["weak"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_array().unwrap().iter().map(|b| b.as_bool().unwrap()).collect())
        .collect()
}

#[test]
fn weak_input_mask_flags_exactly_the_bins_without_input_power() {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json");
    // H1: a multisine on 0.1 … 5 Hz whose period is the segment, so the Hann window spreads a
    // line only to its two neighbours: bins 1 … 51 carry input power, 52 … 249 none
    t.cmd(
        "design-signal --fs 50 --period-s 10 --periods 20 --lines 0.1:0.1:5 --phases random --seed 3 -o bl",
    )
    .success();
    t.cmd("simulate --plant g.json --reference bl.csv --noise 0.001 --seed 2 -o blx.csv").success();
    let d = t
        .cmd("estimate-frf blx.csv --inputs u --outputs y --method h1 --segment-samples 500 -o h1.json")
        .success();
    let h1 = d.json("h1.json");
    let f = nums(&h1["freq_hz"]);
    let weak = &weak_mask(&h1)[0];
    for (fk, w) in f.iter().zip(weak) {
        let bin = (fk * 10.0).round() as usize;
        assert_eq!(*w, bin >= 52, "H1 bin {bin}: weak = {w}");
    }
    assert!(d.stderr().contains("198 of 249 (input, line) pairs have too weak an input"), "{}", d.stderr());
    crate::formats::valid(&crate::formats::schema("frf@1.json"), &h1, "FRF with an input level");
    // fit skips them (and fits the rest: the plant is second order), unless asked
    let d = t.cmd("fit h1.json --order 2 -o m.json").success();
    assert!(d.stderr().contains("198 line(s) not fitted"), "{}", d.stderr());
    t.cmd("fit h1.json --order 2 --include-weak -o m2.json").success();
    // LPM on a record whose input spectrum is flat up to bin 120 and exactly zero above: a bin
    // is weak exactly when its window (±5 bins) holds no input power
    let n = 2000usize;
    let mut spec = vec![C64::new(0.0, 0.0); n];
    for k in 1..=120usize {
        let ph = 2.399963 * (k * k) as f64; // any phases
        spec[k] = C64::from_polar(1.0, ph);
        spec[n - k] = spec[k].conj();
    }
    let u: Vec<f64> = (0..n)
        .map(|i| {
            spec.iter()
                .enumerate()
                .map(|(k, z)| {
                    (z * C64::from_polar(1.0, std::f64::consts::TAU * (k * i) as f64 / n as f64)).re
                })
                .sum::<f64>()
                / n as f64
        })
        .collect();
    let mut csv = String::from("t,u,y\n");
    for (i, v) in u.iter().enumerate() {
        let y = if i > 0 { 0.5 * v + 0.3 * u[i - 1] } else { 0.5 * v };
        csv.push_str(&format!("{},{v},{y}\n", i as f64 * 0.01));
    }
    t.write("lpm.csv", csv);
    let lpm = t
        .cmd("estimate-frf lpm.csv --inputs u --outputs y --method lpm --lpm-half-width 5 -o lpm.json")
        .success()
        .json("lpm.json");
    let f = nums(&lpm["freq_hz"]);
    for (fk, w) in f.iter().zip(&weak_mask(&lpm)[0]) {
        let bin = (fk * n as f64 * 0.01).round() as usize;
        assert_eq!(*w, bin > 125, "LPM bin {bin}: weak = {w}");
    }
    // periodic: 2.5 Hz left out of the design but asked for; with input noise its SNR is at
    // the noise level, every excited line's far above the 10 dB default
    t.cmd("design-signal --fs 50 --period-s 10 --periods 9 --lines 0.1:0.1:2.4,2.6:0.1:5 -o gap").success();
    t.cmd(
        "simulate --plant g.json --reference gap.csv --noise 0.001 --input-noise 0.001 --seed 5 -o gapx.csv",
    )
    .success();
    let d = t
        .cmd("estimate-frf gapx.csv --fs 50 --period-samples 500 --lines 0.1:0.1:5 --inputs u --outputs y --method direct -o p.json")
        .success();
    let p = d.json("p.json");
    assert_eq!(p["input_level"]["basis"], "snr");
    for (fk, w) in nums(&p["freq_hz"]).iter().zip(&weak_mask(&p)[0]) {
        assert_eq!(*w, (fk - 2.5).abs() < 1e-9, "{fk} Hz: weak = {w}");
    }
    assert!(d.stderr().contains("1 of 50 (input, line) pairs"), "{}", d.stderr());
    t.cmd("estimate-frf gapx.csv --fs 50 --period-samples 500 --lines 0.1:0.1:5 --inputs u --outputs y --weak-input 1e9 -o x.json")
        .fails(2, &["weak-input threshold must lie in", "(--weak-input)"], &["x.json"]);
}

#[test]
fn a_compressed_record_gives_the_estimate_of_the_plain_one_whatever_its_length() {
    // the noise bins need the record's periods before the first is complete: a plain CSV gives
    // them by its last time stamp, a .csv.gz is read once with the design's periods as a guess,
    // and a record of another length (a guess that fails) is read again with the true count —
    // either way the same numbers as the plain file
    let mut t = open_loop_setup(6, "--noise 0.002 --seed 5");
    let text = std::fs::read_to_string(t.path("exp.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let rows_per_period = (lines.len() - 1) / 6;
    let gz = |t: &mut Test, name: &str, body: &str| {
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        std::io::Write::write_all(&mut e, body.as_bytes()).unwrap();
        t.write(name, e.finish().unwrap());
    };
    for (keep, what) in [(6, "the design's 6 periods"), (5, "5 periods"), (4, "4 periods")] {
        let body = lines[..1 + keep * rows_per_period].join("\n") + "\n";
        t.write("plain.csv", body.clone());
        gz(&mut t, "packed.csv.gz", &body);
        // without a time column the plain file cannot be measured without reading it either
        let no_t: String = body.lines().map(|l| l.split_once(',').unwrap().1.to_string() + "\n").collect();
        gz(&mut t, "no-t.csv.gz", &no_t);
        let base = "--signal sig.json --inputs u --outputs y --method direct --noise-bins 2";
        let want =
            t.cmd(&format!("estimate-frf plain.csv {base} -o plain.json")).success().json("plain.json");
        for (file, extra) in [("packed.csv.gz", ""), ("no-t.csv.gz", " --fs 50")] {
            let got =
                t.cmd(&format!("estimate-frf {file} {base}{extra} -o got.json")).success().json("got.json");
            for key in ["re", "im", "std", "dof"] {
                assert_eq!(got[key], want[key], "{file}, {what}: {key}");
            }
        }
    }
    // a record that is not a whole number of periods is still refused, naming the file
    let body = lines[..1 + 4 * rows_per_period + 7].join("\n") + "\n";
    gz(&mut t, "odd.csv.gz", &body);
    t.cmd("estimate-frf odd.csv.gz --signal sig.json --inputs u --outputs y --noise-bins 2 -o x.json").fails(
        1,
        &["odd.csv.gz", "not a whole number of periods"],
        &["x.json"],
    );
}

#[test]
fn one_period_transient_removal_needs_non_excited_bins_near_the_lines_and_says_what_it_did() {
    // issue 36: one period from rest of G = 10/(s + 10), 1 Hz lines. A full grid (every bin
    // 1–59 of 120 excited) has its non-excited bins only above the band, so removing the
    // transient would extrapolate a polynomial tens of bins to the lines (it gave 8–13 % errors
    // with std/|G| ≈ 1e-3 and a summary saying "indirect method"): refused, and the
    // steady-state warning recommends more periods instead. An odd and a random-odd design
    // have empty bins between the lines: the transient is removed to the noise.
    let mut t = Test::new();
    t.write(
        "g.json",
        r#"{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y"], "transfer_function": {"num": [10], "den": [1, 10]}}"#,
    );
    for (stem, lines) in
        [("full", "bins:1:59"), ("odd", "bins:1:2:59"), ("rodd", "bins:1:2:59 --line-set random-odd")]
    {
        t.cmd(&format!("design-signal --fs 240 --period-samples 240 --periods 1 --lines {lines} -o {stem}"))
            .success();
        t.cmd(&format!(
            "simulate --plant g.json --reference {stem}.csv --signal {stem}.json --start zero --noise 1e-5 --seed 4 --true-frf {stem}-true.json -o {stem}-exp.csv"
        ))
        .success();
    }
    let base =
        |stem: &str| format!("estimate-frf {stem}-exp.csv --signal {stem}.json --inputs u --outputs y");
    for extra in ["--method lpm", "--transient-periods 0 --transient-degree 1"] {
        t.cmd(&format!("{} {extra} -o est.json", base("full"))).fails(
            1,
            &[
                "full-exp.csv",
                "the transient cannot be removed at",
                "no non-excited bins near them (variance ×",
                "measure more periods, discard one",
            ],
            &["est.json"],
        );
    }
    let d = t.cmd(&format!("{} --transient-periods 0 -o plain.json", base("full"))).success();
    assert!(d.stderr().contains("not in steady state; measure two or more periods"), "{}", d.stderr());
    assert!(!d.stderr().contains("--transient-degree"), "{}", d.stderr());
    for stem in ["odd", "rodd"] {
        let truth = element(&t.json(&format!("{stem}-true.json")), 0, 0);
        let d = t.cmd(&format!("{} --transient-periods 0 -o plain.json", base(stem))).success();
        assert!(
            d.stderr().contains("not in steady state; remove the transient (--transient-degree 1)"),
            "{}",
            d.stderr()
        );
        let plain = element(&d.json("plain.json"), 0, 0);
        let worst_plain =
            plain.iter().zip(&truth).map(|(g, t)| (g - t).norm() / t.norm()).fold(0.0, f64::max);
        assert!(worst_plain > 0.05, "{stem}: the transient biases the plain estimate: {worst_plain}");
        let d = t.cmd(&format!("{} --method lpm -o lpm.json", base(stem))).success();
        let err = d.stderr();
        assert!(err.contains("with the transient removed at every line (a degree-2 polynomial"), "{err}");
        assert!(
            err.contains("1 line(s) at the edge of the band have non-excited bins on one side only"),
            "{err}"
        );
        assert!(!err.contains("remove the transient (--transient-degree 1)"), "{err}");
        let j = d.json("lpm.json");
        let (g, std) = (element(&j, 0, 0), nums(&j["std"][0][0]));
        let mut rel: Vec<f64> = g.iter().zip(&truth).map(|(g, t)| (g - t).norm() / t.norm()).collect();
        // away from the band edge the error is within the reported std
        for (l, ((g, tr), s)) in g.iter().zip(&truth).zip(&std).enumerate().skip(1) {
            assert!((g - tr).norm() < 3.0 * s, "{stem}: line {l}: error {} vs std {s}", (g - tr).norm());
        }
        rel.sort_by(f64::total_cmp);
        assert!(rel[rel.len() / 2] < 1e-3, "{stem}: median relative error {}", rel[rel.len() / 2]);
    }
}

#[test]
fn indirect_estimate_takes_one_reference_one_input_and_three_outputs() {
    // issue 36: a shaker test (one reference, one measured force, three responses) was refused
    // with "3 outputs, 1 inputs, 1 references". The loop: the §3.9.1 plant under K = 2 + 4/s;
    // the extra responses y2 = 2y and y3 = y − 0.5u have G₂ = 2G and G₃ = G − 0.5
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json");
    t.write(
        "k.json",
        r#"{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["e"], "outputs": ["u"], "transfer_function": {"num": [2, 4], "den": [1, 0]}}"#,
    );
    t.cmd(&format!("design-signal --fs 50 --period-s 10 --periods 2 --lines {SO_LINES} -o sig")).success();
    t.cmd("simulate --plant g.json --controller k.json --reference sig.csv --signal sig.json --start periodic --true-frf true.json -o cl.csv")
        .success();
    let csv = t.read_string("cl.csv");
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (iu, iy) = (col("u"), col("y"));
    let mut out = format!("{},y2,y3\n", head.join(","));
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        out.push_str(&format!("{l},{},{}\n", 2.0 * v[iy], v[iy] - 0.5 * v[iu]));
    }
    t.write("shaker.csv", out);
    let d = t
        .cmd("estimate-frf shaker.csv --signal sig.json --method indirect --inputs u --outputs y,y2,y3 --references r1 --transient-periods 0 -o g3.json")
        .success();
    let j = d.json("g3.json");
    let truth = element(&d.json("true.json"), 0, 0);
    let freq = nums(&j["freq_hz"]);
    assert_eq!(freq.len(), truth.len());
    for (o, map) in [
        (0, Box::new(|g: C64| g) as Box<dyn Fn(C64) -> C64>),
        (1, Box::new(|g| 2.0 * g)),
        (2, Box::new(|g| g - 0.5)),
    ] {
        for (got, g) in element(&j, o, 0).iter().zip(&truth) {
            let want = map(*g);
            assert!((got - want).norm() < 1e-9 * want.norm().max(1e-3), "output {o}: {got} vs {want}");
        }
    }
    t.cmd("estimate-frf shaker.csv --signal sig.json --method indirect --inputs u --outputs y --references r1,y2 --transient-periods 0 -o x.json")
        .fails(2, &["as many references as plant inputs", "1 inputs, 2 references"], &["x.json"]);
}

#[test]
fn lines_auto_finds_the_excited_lines_and_the_detection_lines_from_the_record() {
    // issue 36: without a design file the user typed a 4 kB --lines bins:… list (and the
    // report's detection lines stayed empty); --lines auto finds the lines in the reference's
    // spectrum: the same FRF and report as with the signal file, for random-odd, odd, full-grid
    // and log-spaced designs
    let mut t = Test::new();
    t.write(
        "g.json",
        r#"{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u"], "outputs": ["y"], "transfer_function": {"num": [10], "den": [1, 10]}}"#,
    );
    for (stem, lines) in [
        ("rodd", "bins:1:2:59 --line-set random-odd"),
        ("odd", "bins:1:2:59"),
        ("full", "bins:1:100"),
        ("log", "0.1:0.1:0.5,0.7:0.2:1.9,2.5,3:10,14,20"),
    ] {
        t.cmd(&format!("design-signal --fs 240 --period-samples 2400 --periods 3 --lines {lines} -o {stem}"))
            .success();
        t.cmd(&format!("simulate --plant g.json --reference {stem}.csv --signal {stem}.json --start periodic --noise 1e-3 --seed 3 -o {stem}-e.csv"))
            .success();
        let with = t
            .cmd(&format!("estimate-frf {stem}-e.csv --signal {stem}.json --inputs u --outputs y --references r1 --report r1.json -o a.json"))
            .success();
        let auto = t
            .cmd(&format!("estimate-frf {stem}-e.csv --period-samples 2400 --lines auto --inputs u --outputs y --references r1 --report r2.json -o b.json"))
            .success();
        let (a, b) = (with.json("a.json"), auto.json("b.json"));
        assert_eq!(a["freq_hz"], b["freq_hz"], "{stem}");
        assert_eq!(a["re"], b["re"], "{stem}");
        assert_eq!(a["std"], b["std"], "{stem}");
        let (ra, rb) = (with.json("r1.json"), auto.json("r2.json"));
        assert_eq!(ra["experiments"][0]["detection_hz"], rb["experiments"][0]["detection_hz"], "{stem}");
        if stem == "rodd" {
            assert!(!rb["experiments"][0]["detection_hz"].as_array().unwrap().is_empty());
        }
    }
    // random excitation: no lines stand out
    t.cmd("design-signal --kind prms --fs 240 --period-samples 2400 --clock-samples 1 --seed 5 -o noise")
        .success();
    t.cmd("simulate --plant g.json --reference noise.csv -o n.csv").success();
    t.cmd("estimate-frf n.csv --period-samples 2400 --lines auto --transient-periods 0 --inputs u --outputs y -o x.json")
        .fails(1, &["n.csv: column 'u'", "no excited lines stand out", "use H1 or LPM"], &["x.json"]);
}

#[test]
fn h1_with_an_operating_point_needs_the_detrend() {
    // issue 36: H1 had no detrending, so the mean of an operating point leaked through the
    // window into the first bin (340 disc radii off here); --detrend mean or linear removes it
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json")
        .cmd("design-signal --kind prms --fs 50 --period-samples 50000 --clock-samples 1 --seed 5 -o noise")
        .success();
    t.cmd("simulate --plant g.json --reference noise.csv --noise 0.003 --seed 8 -o clean.csv").success();
    let text = t.read_string("clean.csv");
    let mut lines = text.lines();
    let head = lines.next().unwrap();
    assert_eq!(head, "t,r1,u,y");
    let mut out = format!("{head}\n");
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        out.push_str(&format!("{},{},{},{}\n", v[0], v[1], v[2] + 3.0, v[3] + 50.0));
    }
    t.write("op.csv", out);
    let first_bin = |t: &mut Test, detrend: &str| {
        let j = t
            .cmd(&format!("estimate-frf op.csv --method h1 --inputs u --outputs y --segment-samples 1000 --detrend {detrend} -o h.json"))
            .success()
            .json("h.json");
        let f = nums(&j["freq_hz"]);
        let r = nums(&j["confidence"]["radius"][0][0]);
        let g = element(&j, 0, 0);
        (g[0] - second_order_zoh(f[0], 0.02)).norm() / r[0]
    };
    assert!(first_bin(&mut t, "none") > 10.0);
    for d in ["mean", "linear"] {
        let e = first_bin(&mut t, d);
        assert!(e < 2.0, "--detrend {d}: first bin {e} radii off");
    }
}
