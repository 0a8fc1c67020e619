//! Throughput and peak memory on thesis-sized data: 1000 s at 1 kHz (100 periods of 10 s,
//! the §4.6 experiments), 2 inputs and 2 outputs. Run with `cargo bench` (or `just bench`).
//!
//! Each case runs in a child process of this binary, so the peak resident set size it reports
//! (`VmHWM` from /proc/self/status, Linux) belongs to that case alone. Timings are printed,
//! never asserted: machines here are noisy.

use frfkit::io::OutputSet;
use frfkit::io::csv::write_experiment;
use frfkit::io::experiment::read_experiment;
use frfkit::io::formats::{MODEL_SCHEMA, ModelFile};
use frfkit::io::json::parse_with_schema;
use frfkit::lti::StateSpace;
use frfkit::signal::lines::{LineSet, parse_list};
use frfkit::signal::profile::Profile;
use frfkit::signal::{Excitation, Layout, Phases, SignalSpec, design};
use frfkit::sim::{SimConfig, Start, simulate};
use frfkit::spectral::dft;
use nalgebra::DMatrix;
use std::path::Path;
use std::time::Instant;

const FS: f64 = 1000.0;
const N: usize = 10_000;
const PERIODS: usize = 100;
const SAMPLES: usize = N * PERIODS;

fn spec() -> SignalSpec {
    SignalSpec {
        excitation: Excitation::Multisine {
            lines_hz: parse_list("0.1:0.1:1.5,2:15").unwrap(),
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
    let f: ModelFile = parse_with_schema(text.as_bytes(), MODEL_SCHEMA).unwrap();
    f.to_model().unwrap().to_state_space().unwrap()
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
    write_experiment(&mut set, &path, FS, 0.0, &names, &cols).unwrap();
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
        _ => panic!("unknown case {name}"),
    };
    (what, units, bytes, t.elapsed().as_secs_f64())
}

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
    for name in ["design-signal", "simulate", "dft-periods", "csv-write", "csv-read"] {
        let status = std::process::Command::new(&me)
            .args(["--case", name, dir.path().to_str().unwrap()])
            .status()
            .unwrap();
        assert!(status.success(), "case {name} failed");
    }
}
