//! Throughput and peak memory on thesis-sized data: 1000 s at 1 kHz (100 periods of 10 s,
//! the §4.6 experiments), 2 inputs and 2 outputs. Run with `cargo bench` (or `just bench`).
//!
//! Each case runs in a child process of this binary, so the peak resident set size it reports
//! (`VmHWM` from /proc/self/status, Linux) belongs to that case alone. Timings are printed,
//! never asserted: machines here are noisy.

#[path = "../examples/support/mcap_log.rs"]
mod mcap_log;

use frfkit::C64;
use frfkit::control::Design;
use frfkit::control::controller::Controller;
use frfkit::decouple::{AlignMethod, DecoupleOptions, OptimalOptions, PlantSet, compare, optimal, select};
use frfkit::fit::kung::{OrderRule, Response, realize};
use frfkit::fit::{FitOptions, fit_frf};
use frfkit::frf::Frf;
use frfkit::io::OutputSet;
use frfkit::io::csv::write_experiment;
use frfkit::io::envelope::Envelope;
use frfkit::io::experiment::{ExperimentSource, read_experiment};
use frfkit::io::model_file::ModelFile;
use frfkit::lti::{Domain, Method, StateSpace, default_names};
use frfkit::rng::{SeededRng, Stream};
use frfkit::signal::lines::{LineSet, Lines, parse_list};
use frfkit::signal::profile::Profile;
use frfkit::signal::{Excitation, Layout, Phases, SignalSpec, design};
use frfkit::sim::{SimConfig, Start, simulate};
use frfkit::spectral::dft;
use nalgebra::DMatrix;
use std::f64::consts::TAU;
use std::path::Path;
use std::time::Instant;

const FS: f64 = 1000.0;
const N: usize = 10_000;
const PERIODS: usize = 100;
const SAMPLES: usize = N * PERIODS;

fn spec() -> SignalSpec {
    SignalSpec {
        excitation: Excitation::Multisine {
            lines: Lines::Hz(parse_list("0.1:0.1:1.5,2:15").unwrap()),
            line_set: LineSet::Full,
            phases: Phases::Schroeder,
            profile: Profile::PropF,
            crest_iterations: 0,
        },
        fs_hz: FS,
        samples_per_period: N,
        periods: PERIODS,
        names: vec!["pp_ref".into(), "ps_ref".into()],
        offsets: vec![7.0, 15.0],
        layout: Layout::Directions(DMatrix::identity(2, 2)),
        peak: 1.0,
        seed: 0,
    }
}

fn fixture(text: &str) -> StateSpace {
    let f = Envelope::<ModelFile>::parse(text.as_bytes()).unwrap().body;
    frfkit::lti::Model::from_file(&f).unwrap().to_state_space().unwrap()
}

/// The hydraulic nominal model of eqs. (4.11)–(4.12), from the committed fixture.
fn plant() -> StateSpace {
    fixture(include_str!("../fixtures/hydraulics/plant.json"))
}

/// The fixture's diagonal PI controller, ZOH at 1 kHz.
fn controller() -> StateSpace {
    fixture(include_str!("../fixtures/hydraulics/controller.json")).c2d_zoh(1e-3).unwrap()
}

/// Simulate a closed-loop experiment and write it; returns the path and the write time.
fn experiment(dir: &Path) -> (std::path::PathBuf, f64) {
    let sig = design(&spec()).unwrap();
    let refs = sig.experiment(0);
    let mut cfg = SimConfig::noise_free(2, 2);
    cfg.output_noise_std = vec![0.01, 0.01];
    cfg.y_offset = vec![7.0, 15.0];
    let out = simulate(&plant(), Some(&controller()), &refs, &cfg).unwrap();
    let path = dir.join("exp.csv");
    let names: Vec<String> = ["pp_ref", "ps_ref", "up", "us", "pp", "ps"].map(String::from).to_vec();
    let cols: Vec<&[f64]> = refs.iter().chain(&out.u).chain(&out.y).map(Vec::as_slice).collect();
    let t = Instant::now();
    let mut set = OutputSet::new();
    write_experiment(&mut set, &path, FS, 0.0, &names, &cols, frfkit::io::csv::DEFAULT_GZIP_LEVEL).unwrap();
    set.commit().unwrap();
    (path, t.elapsed().as_secs_f64())
}

/// Run one case; returns (what was processed, unit count, bytes touched, seconds).
fn case(name: &str, dir: &Path) -> (String, f64, f64, f64) {
    let t = Instant::now();
    let (what, units, bytes) = match name {
        "design-signal" => {
            let sig = design(&spec()).unwrap();
            let e: Vec<Vec<f64>> = (0..2).flat_map(|e| sig.experiment(e)).collect();
            assert_eq!(e[0].len(), SAMPLES);
            ("2 experiments × 2 channels × 1e6 samples designed".into(), 4.0 * SAMPLES as f64, 0.0)
        }
        "simulate" => {
            let sig = design(&spec()).unwrap();
            let refs = sig.experiment(0);
            let mut cfg = SimConfig::noise_free(2, 2);
            cfg.output_noise_std = vec![0.01, 0.01];
            cfg.start = Start::Periodic { period: N };
            let out = simulate(&plant(), Some(&controller()), &refs, &cfg).unwrap();
            assert_eq!(out.y[0].len(), SAMPLES);
            ("2×2 closed loop, 1e6 samples (seeded noise, periodic start)".into(), SAMPLES as f64, 0.0)
        }
        "csv-write" => {
            let (p, secs) = experiment(dir);
            let bytes = std::fs::metadata(&p).unwrap().len() as f64;
            return ("write 1e6 rows × 7 columns (t + 6 signals)".into(), SAMPLES as f64, bytes, secs);
        }
        "csv-read" => {
            let p = dir.join("exp.csv");
            let bytes = std::fs::metadata(&p).unwrap().len() as f64;
            let e = read_experiment(&p, None).unwrap();
            assert_eq!(e.len(), SAMPLES);
            ("read 1e6 rows × 7 columns".into(), SAMPLES as f64, bytes)
        }
        "mcap-write" => {
            // the csv-write experiment as three JSON channels, zstd chunks: indexed (with a
            // summary) and streamed (without one)
            let e = read_experiment(&dir.join("exp.csv"), None).unwrap();
            let mut bytes = 0.0;
            for (name, summary) in [("exp.mcap", true), ("exp-nosummary.mcap", false)] {
                bytes += mcap_log::write_mcap(&e, &dir.join(name), summary, 1) as f64;
            }
            ("write 2 MCAP logs of 1e6 × 3 channels × 2 fields (zstd)".into(), 2.0 * SAMPLES as f64, bytes)
        }
        "mcap-indexed" | "mcap-streamed" => {
            let file = if name == "mcap-indexed" { "exp.mcap" } else { "exp-nosummary.mcap" };
            let p = dir.join(file);
            let bytes = std::fs::metadata(&p).unwrap().len() as f64;
            let mut src = frfkit::io::mcap::McapSource::open(&p).unwrap();
            let cols: Vec<usize> = ["valves.up", "sensors.pp"].map(|c| src.column_index(c).unwrap()).to_vec();
            let mut acc = 0.0f64;
            let timing = src
                .stream(&cols, None, &mut |r| {
                    acc += r[0];
                    Ok(())
                })
                .unwrap();
            assert!(timing.rows == SAMPLES && acc.is_finite());
            (format!("{file}: 2 of 6 columns (2 of 3 channels) of 1e6 rows"), SAMPLES as f64, bytes)
        }
        "dft-periods" => {
            let sig = design(&spec()).unwrap();
            let x = &sig.experiment(0)[0];
            let mut acc = 0.0;
            for _ch in 0..6 {
                for p in 0..PERIODS {
                    acc += dft(&x[p * N..(p + 1) * N])[1].norm();
                }
            }
            assert!(acc > 0.0);
            ("DFT of 100 periods × 6 channels (N = 10 000)".into(), 6.0 * SAMPLES as f64, 0.0)
        }
        "prepare-e2e" => {
            let bytes = write_thesis_csv(dir) as f64;
            ("simulate + write the 9-digit thesis-sized CSV".into(), SAMPLES as f64, bytes)
        }
        "estimate-frf" => {
            let p = dir.join("thesis.csv");
            let bytes = std::fs::metadata(&p).unwrap().len() as f64;
            let runs: Vec<f64> = (0..3).map(|_| run_timed(estimate_cmd(dir))).collect();
            let best = runs.iter().cloned().fold(f64::INFINITY, f64::min);
            let rss = children_peak_rss_mib();
            println!(
                "estimate-frf   {best:>7.3} s  end to end (best of 3: {:?}), {:.0} MB/s, peak RSS {rss:.1} MiB (frfkit process)",
                runs.iter().map(|r| (r * 1000.0).round() / 1000.0).collect::<Vec<_>>(),
                bytes / best / 1e6
            );
            std::fs::write(dir.join("frfkit-seconds"), format!("{best}")).unwrap();
            return (String::new(), SAMPLES as f64, bytes, best);
        }
        "pandas" => {
            let script = PANDAS_SCRIPT.replace("{DIR}", dir.to_str().unwrap());
            let t = Instant::now();
            let out = std::process::Command::new("python3").args(["-c", &script]).output();
            let total = t.elapsed().as_secs_f64();
            match out {
                Ok(o) if o.status.success() => {
                    let inner: f64 = String::from_utf8_lossy(&o.stdout).trim().parse().unwrap_or(f64::NAN);
                    let ours: f64 = std::fs::read_to_string(dir.join("frfkit-seconds"))
                        .ok()
                        .and_then(|s| s.parse().ok())
                        .unwrap_or(f64::NAN);
                    println!(
                        "pandas+numpy   {inner:>7.3} s  read_csv + per-period rfft + G (after imports; {total:.3} s with interpreter start), peak RSS {:.1} MiB; frfkit is {:.1}× faster ({:.1}× counting python start-up)",
                        children_peak_rss_mib(),
                        inner / ours,
                        total / ours
                    );
                }
                _ => println!(
                    "pandas+numpy   not run: python3 with pandas and numpy is needed (just bench installs them)"
                ),
            }
            return (String::new(), SAMPLES as f64, 0.0, total);
        }
        "fit-siso-8" => {
            // four lightly damped modes 0.5–300 Hz, 2000 log-spaced lines 0.1–500 Hz, 1 %
            // complex noise with 1/σ weights (so SK and LM do their full work)
            let modes = [(0.5, 0.05), (7.0, 0.02), (60.0, 0.1), (300.0, 0.03)];
            let freq: Vec<f64> = (0..2000).map(|k| 0.1 * 5000f64.powf(k as f64 / 1999.0)).collect();
            let h = |f: f64| -> C64 {
                let s = C64::new(0.0, TAU * f);
                modes
                    .iter()
                    .enumerate()
                    .map(|(k, &(fm, z)): (usize, &(f64, f64))| {
                        let w = TAU * fm;
                        (k as f64 + 1.0) * w * w / (s * s + 2.0 * z * w * s + w * w)
                    })
                    .sum()
            };
            let frf = noisy_frf(&freq, 1, 1, |f, _, _| h(f), 0.01);
            let t = Instant::now();
            let fit = fit_frf(&frf, &FitOptions::new(8, Domain::Continuous)).unwrap();
            let secs = t.elapsed().as_secs_f64();
            assert_eq!(fit.report.states, 8);
            let what = format!(
                "order-8 SISO fit, 2000 lines: SK {} + LM {} iterations, 2V/ν = {:.3}",
                fit.report.sk_iterations, fit.report.lm_iterations, fit.report.normalised_cost
            );
            println!("fit-siso-8     {secs:>7.3} s  peak RSS {:>7.1} MiB  ({what})", peak_rss_mib());
            return (String::new(), 2000.0, 0.0, secs);
        }
        "hinf" => {
            // the thesis' 2×2 hydraulics (discrete, 1 kHz) with S/KS weights (bandwidth ≈ 7 Hz),
            // and the unweighted four-block J = ‖T(G, C)‖∞ of eqs. (5.16–5.17): γ to 1e-4
            let g = StateSpace::read(
                &Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/hydraulics/plant.json"),
            )
            .unwrap();
            let ws = vec!["tf(0.5, 43.98; 1, 0.04398)".to_string()];
            let mixed = frfkit::synth::SynthRequest {
                problem: frfkit::synth::Problem::MixedSensitivity {
                    s: Some(ws),
                    ks: Some(vec!["0.05".into()]),
                    t: None,
                },
                tolerance: 1e-4,
                gamma_range: None,
                prewarp_hz: None,
                order: None,
            };
            let four = frfkit::synth::SynthRequest {
                problem: frfkit::synth::Problem::FourBlock { wy: None, wu: None, v1: None, v2: None },
                ..mixed.clone()
            };
            for (label, req) in [("hinf-mixsyn", &mixed), ("hinf-4block", &four)] {
                let t = Instant::now();
                let rep = frfkit::synth::synthesize(req, &g).unwrap();
                let secs = t.elapsed().as_secs_f64();
                println!(
                    "{label:<14} {secs:>7.3} s  peak RSS {:>7.1} MiB  (2×2 hydraulics, γ = {:.5}, achieved {:.5}, order {})",
                    peak_rss_mib(),
                    rep.gamma,
                    rep.achieved,
                    rep.controller.n_states()
                );
            }
            return (String::new(), 0.0, 0.0, 1.0);
        }
        "fit-mimo-4" => {
            // 2×2 with two shared pairs (3 Hz, ζ 0.1; 40 Hz, ζ 0.05), 500 lines 0.1–200 Hz, 1 % noise
            let pairs = [(3.0, 0.1), (40.0, 0.05)];
            let gains = [[[1.0, 0.5], [-0.3, 2.0]], [[0.2, -1.0], [1.5, 0.7]]];
            let freq: Vec<f64> = (0..500).map(|k| 0.1 * 2000f64.powf(k as f64 / 499.0)).collect();
            let frf = noisy_frf(
                &freq,
                2,
                2,
                |f, o, i| {
                    let s = C64::new(0.0, TAU * f);
                    pairs
                        .iter()
                        .zip(&gains)
                        .map(|(&(fm, z), g)| {
                            let w = TAU * fm;
                            g[o][i] * w * w / (s * s + 2.0 * z * w * s + w * w)
                        })
                        .sum()
                },
                0.01,
            );
            let t = Instant::now();
            let fit = fit_frf(&frf, &FitOptions::new(4, Domain::Continuous)).unwrap();
            let secs = t.elapsed().as_secs_f64();
            let what = format!(
                "order-4 2×2 fit, 500 lines: {} states, SK {} + LM {} iterations, 2V/ν = {:.3}",
                fit.report.states,
                fit.report.sk_iterations,
                fit.report.lm_iterations,
                fit.report.normalised_cost
            );
            println!("fit-mimo-4     {secs:>7.3} s  peak RSS {:>7.1} MiB  ({what})", peak_rss_mib());
            return (String::new(), 500.0, 0.0, secs);
        }
        "realize" => {
            // Kung on the 2×2 hydraulic impulse response, 2000 samples, Hankel 100×100 blocks
            let g = plant().impulse_response(2000);
            let t = Instant::now();
            let r = realize(
                Response::Impulse,
                &g,
                1e-3,
                100,
                100,
                OrderRule::Gap,
                plant().inputs,
                plant().outputs,
            )
            .unwrap();
            let secs = t.elapsed().as_secs_f64();
            assert_eq!(r.report.order, 2);
            println!(
                "realize        {secs:>7.3} s  peak RSS {:>7.1} MiB  (Kung, 2×2 impulse response, 200×200 Hankel matrix)",
                peak_rss_mib()
            );
            return (String::new(), 2000.0, 0.0, secs);
        }
        "loopshape" => {
            // 15 operating points (the hydraulic plant with its gains scaled 0.6…1.4) on 2000
            // lines up to 499 Hz, the eq. 5.12/5.14 SLC design at 1 kHz (FOH): SISO margins,
            // loop-at-a-time, MIMO closed loop with the Nyquist count, 200-sample intervals on
            // one FRF, and eq. 5.15 tuning on the model with 3000-sample step matrices
            let freq = frfkit::frf::log_grid(0.01, 499.0, 2000).unwrap();
            let g = plant().frequency_response(&freq).unwrap();
            let frfs: Vec<Frf> = (0..15)
                .map(|m| {
                    let k = 0.6 + 0.8 * m as f64 / 14.0;
                    let scaled: Vec<DMatrix<C64>> = g.iter().map(|x| x * C64::new(k, 0.0)).collect();
                    let mut f = Frf::from_matrices(
                        vec!["up".into(), "us".into()],
                        vec!["pp".into(), "ps".into()],
                        freq.clone(),
                        &scaled,
                    )
                    .unwrap();
                    f.std = Some(f.response.iter().map(|v| 0.01 * v.norm()).collect());
                    f
                })
                .collect();
            let c = |k: f64| Controller::parse(&format!("{k} * pole(20) * pole(40) * pi(0.63)")).unwrap();
            let design = Design::new(
                vec![Some(c(5e3)), Some(c(6e3))],
                DMatrix::identity(2, 2),
                DMatrix::identity(2, 2),
                Some((1e-3, Method::Foh)),
                vec![1],
                0.0,
            )
            .unwrap();
            let t = Instant::now();
            let loops = design.analyse_loops(&frfs).unwrap();
            let lat = design.loop_at_a_time(&frfs).unwrap();
            let margins_secs = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let stable = frfs.iter().filter(|f| design.closed_loop(f, 0, 0).unwrap().nyquist.stable).count();
            let closed_secs = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let iv = design.intervals(&frfs[7], 1, 200, 0.95, 1).unwrap().unwrap();
            let iv_secs = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let tuned =
                frfkit::loopshape::time::tune_gains(&design, &plant(), Method::Foh, &[1.0; 4], 3000, &|_| {
                    Ok(0.0)
                })
                .unwrap();
            let tune_secs = t.elapsed().as_secs_f64();
            println!(
                "loopshape      {:>7.3} s  peak RSS {:>7.1} MiB  (15 FRFs × 2000 lines, 2×2 SLC: margins of {} loops + loop-at-a-time {} {margins_secs:.3} s, \
                 closed loop + Nyquist ({stable}/15 stable) {closed_secs:.3} s, 200-sample intervals on one FRF {iv_secs:.3} s \
                 (PM {:?}), eq. 5.15 tuning {tune_secs:.3} s in {} evaluations of 3000-sample step matrices)",
                margins_secs + closed_secs + iv_secs + tune_secs,
                peak_rss_mib(),
                loops.len(),
                lat.len(),
                iv.phase_margin_deg,
                tuned.evaluations
            );
            return (String::new(), 0.0, 0.0, 0.0);
        }
        "uncertainty" => {
            // 15 operating points of the hydraulic plant (gains 0.6…1.4, 1 % std) × 2000 lines:
            // additive radii around the centre nominal (2×2 minimal enclosing circles per line),
            // output-multiplicative radii with the noise correction, an order-3 certified weight
            let freq = frfkit::frf::log_grid(0.01, 499.0, 2000).unwrap();
            let g = plant().frequency_response(&freq).unwrap();
            let set: Vec<Frf> = (0..15)
                .map(|m| {
                    let k = 0.6 + 0.8 * m as f64 / 14.0;
                    noisy_frf(
                        &freq,
                        2,
                        2,
                        |f, o, i| g[freq.iter().position(|x| *x == f).unwrap()][(o, i)] * k,
                        0.01,
                    )
                })
                .collect();
            let t = Instant::now();
            let center = frfkit::uncertainty::center_nominal(&set);
            let add =
                frfkit::uncertainty::radii(frfkit::uncertainty::Structure::Additive, &center, &set, None)
                    .unwrap();
            let add_secs = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let mult = frfkit::uncertainty::radii(
                frfkit::uncertainty::Structure::OutputMultiplicative,
                &g,
                &set,
                Some(0.95),
            )
            .unwrap();
            let mult_secs = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let r = mult.corrected.as_ref().unwrap().0.clone();
            let w = frfkit::uncertainty::weight::overbound(&freq, &r, 3).unwrap();
            let w_secs = t.elapsed().as_secs_f64();
            println!(
                "uncertainty    {:>7.3} s  peak RSS {:>7.1} MiB  (15 FRFs × 2000 lines, 2×2: centre nominal + additive radii {add_secs:.3} s \
                 (max {:.3e}), output-multiplicative with noise correction {mult_secs:.3} s, order-3 certified weight {w_secs:.3} s \
                 ({:.2} dB mean excess, {} points))",
                add_secs + mult_secs + w_secs,
                peak_rss_mib(),
                add.radius.iter().copied().fold(0.0, f64::max),
                w.mean_excess_db,
                w.certified_points
            );
            return (String::new(), 0.0, 0.0, 0.0);
        }
        "variator" => {
            // the nonlinear CMM variator for 1000 s at 1 kHz (10⁶ samples, RK4 × 4 substeps, the
            // thesis-size record) driven by a 30-line multisine on p_p; then σ_CMM at six
            // operating points and one Shafai c_r on 30-line 2×2 FRFs
            use frfkit::variator::fit::{Kind, Naming, fit_joint, fit_points, point_data};
            use frfkit::variator::simulate::{Cmm, SigmaCurve};
            use frfkit::variator::{reference_curve, transient::OperatingPoint};
            let params: frfkit::variator::Params = serde_json::from_value(
                serde_json::from_str::<serde_json::Value>(include_str!("../fixtures/variator/params.json"))
                    .unwrap()["params"]
                    .clone(),
            )
            .unwrap();
            let kappa = reference_curve::table(0.4, 2.1, 341);
            let sigma = SigmaCurve { rs: vec![0.5, 1.9], sigma: vec![0.004, 0.013] };
            let cmm = Cmm { params: &params, kappa: &kappa, sigma: &sigma, np_rpm: 2000.0 };
            let n = 1_000_000;
            let pp0 = 20e5;
            let pp: Vec<f64> = (0..n)
                .map(|k| {
                    let t = k as f64 / 1000.0;
                    pp0 + (1..=30)
                        .map(|l| 2e3 * (std::f64::consts::TAU * 0.05 * l as f64 * t + l as f64).cos())
                        .sum::<f64>()
                })
                .collect();
            let ps = vec![cmm.equilibrium_ps(1.0, pp0).unwrap(); n];
            let t = Instant::now();
            let rec = cmm.record(1.0, &pp, &ps, 1e-3, 4).unwrap();
            let sim_secs = t.elapsed().as_secs_f64();
            let freq: Vec<f64> = (1..=30).map(|k| 0.1 * k as f64).collect();
            let frfs: Vec<Frf> = [0.5, 0.9, 1.0, 1.1, 1.5, 1.9]
                .iter()
                .map(|&rs| {
                    let (lk, dlk) = kappa.at(rs).unwrap();
                    let op =
                        OperatingPoint { rs, fs_n: 30_000.0, omega_p: 209.4, ln_kappa: lk, dln_kappa: dlk };
                    let m = frfkit::variator::transient::cmm(&params, &op, sigma.at(rs)).unwrap();
                    let g = m.frequency_response(&freq).unwrap();
                    let mut f = noisy_frf(
                        &freq,
                        2,
                        2,
                        |f, o, i| g[freq.iter().position(|x| *x == f).unwrap()][(o, i)],
                        0.02,
                    );
                    f.inputs = vec!["Fp".into(), "Fs".into()];
                    f.outputs = vec!["xs".into(), "rs".into()];
                    f.operating_point =
                        [("rs", rs), ("Fs", 30_000.0), ("wp", 209.4)].map(|(k, v)| (k.to_string(), v)).into();
                    f
                })
                .collect();
            let t = Instant::now();
            let pts: Vec<_> =
                frfs.iter().map(|f| point_data(f, &Naming::default(), &kappa, &params).unwrap()).collect();
            let fits = fit_points(&params, &pts, Kind::Cmm, (0, 1), (1e-5, 1.0)).unwrap();
            let (cr, _) =
                fit_joint(&params, &pts, Kind::Shafai { mass_kg: 0.0 }, (0, 1), (1e3, 1e10)).unwrap();
            let fit_secs = t.elapsed().as_secs_f64();
            println!(
                "variator       {:>7.3} s  peak RSS {:>7.1} MiB  (nonlinear CMM, 10⁶ samples at 1 kHz with RK4 × 4: {sim_secs:.3} s = {:.1} Msamples/s, \
                 r_s {:.4}…{:.4}; σ_CMM at 6 points + one Shafai c_r on 30-line 2×2 FRFs {fit_secs:.3} s (σ {:.4e}…{:.4e}, c_r {cr:.3e}))",
                sim_secs + fit_secs,
                peak_rss_mib(),
                n as f64 / sim_secs / 1e6,
                rec.rs.iter().copied().fold(f64::INFINITY, f64::min),
                rec.rs.iter().copied().fold(0.0, f64::max),
                fits[0].value,
                fits[5].value,
            );
            return (String::new(), 0.0, 0.0, 0.0);
        }
        "decouple" => {
            // 15 operating points × 40 lines of a 2×2 plant P·diag(g1, g2)·Q with first-order g's
            // whose gains and corners vary, plus 1 % noise: all five methods, optimal with 8 starts
            let p = DMatrix::from_row_slice(2, 2, &[1.0, 0.6, -0.8, 1.3]);
            let q = DMatrix::from_row_slice(2, 2, &[0.9, -0.4, 0.5, 1.1]);
            let freq: Vec<f64> = (0..40).map(|k| 0.1 * 150f64.powf(k as f64 / 39.0)).collect();
            let frfs: Vec<Frf> = (0..15)
                .map(|m| {
                    let (k1, f1, k2, f2) = (
                        1.0 + 0.1 * m as f64,
                        1.0 + 0.3 * m as f64,
                        2.0 - 0.05 * m as f64,
                        4.0 + 0.2 * m as f64,
                    );
                    let pc = p.map(|v| C64::new(v, 0.0));
                    let qc = q.map(|v| C64::new(v, 0.0));
                    noisy_frf(
                        &freq,
                        2,
                        2,
                        |f, o, i| {
                            let d = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![
                                k1 / C64::new(1.0, f / f1),
                                k2 / C64::new(1.0, f / f2),
                            ]));
                            (&pc * d * &qc)[(o, i)]
                        },
                        0.01,
                    )
                })
                .collect();
            let names: Vec<String> = (0..15).map(|m| format!("op{m}")).collect();
            let set = PlantSet::new(&frfs, &names).unwrap();
            let opts = DecoupleOptions {
                lines: (0..40).collect(),
                weight: vec![1.0; 40],
                one_way_weight: 1e-3,
                random_starts: 8,
                seed: 0,
            };
            let t = Instant::now();
            let starts: Vec<_> = [AlignMethod::Eig, AlignMethod::Svd, AlignMethod::Direct]
                .iter()
                .map(|&m| select(&set, m, &opts.lines, &opts.weight).unwrap().t)
                .collect();
            let align_secs = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let o = OptimalOptions { ty_identity: false, one_way_weight: 1e-3, random_starts: 8, seed: 0 };
            let best = optimal(&set, &opts.weight, &starts, &o).unwrap();
            let optimal_secs = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let (ranking, _) = compare(&set, &opts).unwrap();
            let secs = t.elapsed().as_secs_f64();
            println!(
                "decouple       {secs:>7.3} s  peak RSS {:>7.1} MiB  (15 FRFs × 40 lines, 2×2: all five methods, best {} with criterion {:.3e}; \
                 of which: ALIGN selections over 600 candidates {align_secs:.3} s, optimal {optimal_secs:.3} s = {} starts, {} evaluations, sup µ {:.3e})",
                peak_rss_mib(),
                ranking[0].method,
                ranking[0].criterion,
                best.starts,
                best.evaluations,
                best.objective
            );
            return (String::new(), 600.0, 0.0, secs);
        }
        _ => panic!("unknown case {name}"),
    };
    (what, units, bytes, t.elapsed().as_secs_f64())
}

/// An FRF `h(f, o, i)` at `freq` with circular complex noise of relative std `rel` (seeded), and
/// that std attached.
fn noisy_frf(freq: &[f64], ny: usize, nu: usize, h: impl Fn(f64, usize, usize) -> C64, rel: f64) -> Frf {
    let mut rng = SeededRng::new(1, Stream::Study(9));
    let mut response = Vec::new();
    let mut std = Vec::new();
    for o in 0..ny {
        for i in 0..nu {
            for &f in freq {
                let v = h(f, o, i);
                let sd = rel * v.norm();
                response.push(v + C64::new(rng.normal(), rng.normal()) * (sd / 2f64.sqrt()));
                std.push(sd);
            }
        }
    }
    let mut frf = Frf::new(default_names("u", nu), default_names("y", ny), freq.to_vec(), response).unwrap();
    frf.std = Some(std);
    frf
}

/// `%.9g`: 9 significant digits, no trailing zeros (what a logger writing 9 digits produces).
fn g9(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if !(-5..9).contains(&e) {
        return format!("{v:.8e}");
    }
    let s = format!("{:.*}", (8 - e).max(0) as usize, v);
    if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
}

/// The issue's reference file: 1000 s at 1 kHz of the closed-loop hydraulic experiment in
/// direction [1 0] (noise 0.01 bar), t + 6 signals with 9 significant digits.
fn write_thesis_csv(dir: &Path) -> u64 {
    use std::io::Write;
    let sig = design(&spec()).unwrap();
    let refs = sig.experiment(0);
    let mut cfg = SimConfig::noise_free(2, 2);
    cfg.output_noise_std = vec![0.01, 0.01];
    cfg.y_offset = vec![7.0, 15.0];
    cfg.seed = 1;
    let out = simulate(&plant(), Some(&controller()), &refs, &cfg).unwrap();
    let path = dir.join("thesis.csv");
    let mut w = std::io::BufWriter::new(std::fs::File::create(&path).unwrap());
    writeln!(w, "t,pp_ref,ps_ref,up,us,pp,ps").unwrap();
    for (i, r0) in refs[0].iter().enumerate() {
        let row = [*r0, refs[1][i], out.u[0][i], out.u[1][i], out.y[0][i], out.y[1][i]];
        write!(w, "{}", g9(i as f64 / FS)).unwrap();
        for v in row {
            write!(w, ",{}", g9(v)).unwrap();
        }
        writeln!(w).unwrap();
    }
    w.flush().unwrap();
    std::fs::metadata(&path).unwrap().len()
}

fn estimate_cmd(dir: &Path) -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_frfkit"));
    c.current_dir(dir).args([
        "estimate-frf",
        "thesis.csv",
        "--fs",
        "1000",
        "--period-samples",
        "10000",
        "--lines",
        "0.1:0.1:1.5,2:15",
        "--inputs",
        "up",
        "--outputs",
        "pp,ps,us",
        "--references",
        "pp_ref,ps_ref",
        "--method",
        "direct",
        "-o",
        "thesis-frf.json",
    ]);
    c
}

fn run_timed(mut cmd: std::process::Command) -> f64 {
    let t = Instant::now();
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    t.elapsed().as_secs_f64()
}

/// Peak resident set of the largest finished child process (getrusage(RUSAGE_CHILDREN)).
fn children_peak_rss_mib() -> f64 {
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: getrusage writes into the zeroed struct we own
    let rc = unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut ru) };
    if rc == 0 { ru.ru_maxrss as f64 / 1024.0 } else { f64::NAN }
}

/// The same estimate with pandas and numpy: read every column, drop the first period, rfft
/// each period, average at the lines, G = Y/U per output, write JSON. Prints its own time.
const PANDAS_SCRIPT: &str = r#"
import time, json
import numpy as np, pandas as pd
t0 = time.perf_counter()
df = pd.read_csv("{DIR}/thesis.csv")
n, k = 10000, np.r_[1:16, 20:151:10]
def spec(col):
    x = df[col].to_numpy()[n:].reshape(-1, n)
    return (np.fft.rfft(x, axis=1)[:, k] / np.sqrt(n)).mean(axis=0)
u = spec("up")
g = {c: spec(c) / u for c in ["pp", "ps", "us"]}
json.dump({c: [v.real.tolist(), v.imag.tolist()] for c, v in g.items()}, open("{DIR}/pandas-frf.json", "w"))
print(time.perf_counter() - t0)
"#;

fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmHWM:")).map(|l| l.to_string()))
        .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse::<f64>().ok()))
        .map_or(f64::NAN, |kib| kib / 1024.0)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(pos) = args.iter().position(|a| a == "--case") {
        let name = &args[pos + 1];
        let dir = Path::new(&args[pos + 2]);
        let (what, units, bytes, s) = case(name, dir);
        if what.is_empty() {
            return; // the case printed its own line
        }
        let mb = if bytes > 0.0 { format!(", {:.0} MB/s", bytes / s / 1e6) } else { String::new() };
        println!(
            "{name:<14} {s:>7.3} s  {:>7.1} Msamples/s{mb:<12}  peak RSS {:>7.1} MiB  ({what})",
            units / s / 1e6,
            peak_rss_mib()
        );
        return;
    }
    // `cargo bench` passes --bench; everything else is ignored
    let dir = tempfile::tempdir().unwrap();
    println!("frfkit throughput: 1000 s at 1 kHz (100 periods of N = 10 000), 2 inputs, 2 outputs");
    let me = std::env::current_exe().unwrap();
    for name in [
        "design-signal",
        "simulate",
        "dft-periods",
        "csv-write",
        "csv-read",
        "mcap-write",
        "mcap-indexed",
        "mcap-streamed",
        "prepare-e2e",
        "estimate-frf",
        "pandas",
        "fit-siso-8",
        "fit-mimo-4",
        "hinf",
        "realize",
        "decouple",
        "loopshape",
        "uncertainty",
        "variator",
    ] {
        let status = std::process::Command::new(&me)
            .args(["--case", name, dir.path().to_str().unwrap()])
            .status()
            .unwrap();
        assert!(status.success(), "case {name} failed");
    }
}
