//! `frfkit demo`: every subcommand that exists, on the embedded fixture models, into one
//! directory. The `second-order/` and `hydraulics/` data it writes are exactly the committed
//! fixtures (`just fixtures` copies them back; a CLI test checks they agree byte for byte).

use super::common::Context;
use super::demo_index;
use frfkit::Error;
use frfkit::io::OutputSet;
use frfkit::io::csv::write_experiment;
use frfkit::io::envelope::Envelope;
use frfkit::variator::file::KappaFile;
use frfkit::variator::reference_curve;
use std::path::{Path, PathBuf};

/// Run every stage on the embedded fixture data.
///
/// Writes, under --out (default ./frfkit-demo):
///   signals/       one example of every excitation kind, with SVG plots
///   second-order/  the §3.9.1 simulation example: G(s) = 1/(s² + 5s + 100), fs = 50 Hz,
///                  Schroeder multisine, open loop, output noise σ = 5e-3, FRF estimate,
///                  order-2 fit and its step response; step experiments (noise-free and
///                  σ = 5e-3) realised by Kung's algorithm
///   hydraulics/    the 2×2 hydraulic model of eqs. (4.11)–(4.12) under a diagonal PI
///                  controller, fs = 1 kHz, closed-loop experiments in the directions
///                  [1 0], [0 1] (identity) and [1 1], [1 −1] (hadamard); indirect estimate
///                  of G, T, CS from all four, the biased element-wise direct estimate, an
///                  order-2 MIMO fit of G, its step responses and continuous equivalent,
///                  static decoupling by the five methods of §5.2 with the decoupled FRF,
///                  margins of both loops closed through the pre-compensator; the same
///                  experiment set at the ratios r_s = 0.60 and 2.10 (hydraulics/r0.60/,
///                  r2.10/: synthetic plants, the nominal one with a known static
///                  output-multiplicative perturbation), the uncertainty of the nominal model
///                  across the three ratios and the robust check of the SLC design; an H∞
///                  (S/KS/T mixed-sensitivity) controller on the fitted model, analysed beside
///                  the SLC design on all three ratios (Figures 5.11, 5.13), and
///                  both MIMO controllers exported to C
///   variator/      the §6.3–6.4 pushbelt variator: a nonlinear CMM simulation with a synthetic
///                  κ(r_s) and σ_CMM(r_s), an equilibrium record (100 steps), pressure
///                  multisine experiments at r_s = 0.5, 0.9, 1.0, 1.1, 1.5, 1.9, their FRFs
///                  from the forces, and variator-fit (κ curve, σ_CMM table, Shafai c_r)
///   index.html     every plot with its caption and the key numbers (margins, µ ranking,
///                  SLC vs H∞ side by side, σ_CMM table)
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Output directory
    #[arg(short, long, value_name = "DIR", default_value = "frfkit-demo")]
    pub out: PathBuf,
}

/// Fixture models, embedded so the demo runs from the binary alone.
const MODELS: [(&str, &str); 6] = [
    ("second-order/plant.json", include_str!("../../fixtures/second-order/plant.json")),
    ("hydraulics/plant.json", include_str!("../../fixtures/hydraulics/plant.json")),
    ("hydraulics/plant-r0.60.json", include_str!("../../fixtures/hydraulics/plant-r0.60.json")),
    ("hydraulics/plant-r2.10.json", include_str!("../../fixtures/hydraulics/plant-r2.10.json")),
    ("hydraulics/controller.json", include_str!("../../fixtures/hydraulics/controller.json")),
    ("variator/params.json", include_str!("../../fixtures/variator/params.json")),
];

/// The variator operating points: speed ratio and primary speed \[rpm\] (lower at high ratios, as
/// on the thesis' rig, to bound the secondary speed), all at p_p = 20 bar.
const VARIATOR_POINTS: [(&str, &str); 6] =
    [("0.5", "2000"), ("0.9", "2000"), ("1.0", "2000"), ("1.1", "1800"), ("1.5", "1350"), ("1.9", "1050")];

/// σ_CMM(r_s) of the simulated variator: flat at low ratios, rising towards high ratios.
const VARIATOR_SIGMA: &str = "0.5=0.004,0.9=0.0036,1.0=0.004,1.1=0.0047,1.5=0.009,1.9=0.013";

/// Periods per hydraulic experiment. The experiments start in the periodic steady state
/// (`--start periodic`), so both periods are usable; kept small so the committed fixtures
/// stay under 5 MB (each period of the four experiments is ~1.6 MB compressed).
const HYDRAULIC_PERIODS: &str = "2";

/// Samples of the step reference (10 s at 50 Hz, as in §3.9.1).
const STEP_SAMPLES: usize = 500;

/// The demo's steps: a description and a command line (split at whitespace; no value here
/// contains a space).
fn steps() -> Vec<(&'static str, Vec<String>)> {
    let mut steps = signal_and_second_order_steps();
    steps.extend(hydraulic_steps());
    steps.extend(hydraulic_design_steps());
    steps.extend(variator_steps());
    steps
        .into_iter()
        .map(|(what, line)| (what, line.split_whitespace().map(str::to_string).collect()))
        .collect()
}

/// Chapter 3: the signal designs and the §3.9.1 second-order example.
fn signal_and_second_order_steps() -> Vec<(&'static str, String)> {
    let mut steps: Vec<(&'static str, String)> = vec![
        ("Schroeder multisine", "design-signal --fs 1000 --period-s 2 --lines 1:40 -o signals/schroeder --plot".into()),
        (
            "random-phase multisine with crest-factor minimisation",
            "design-signal --fs 1000 --period-s 2 --lines 1:40 --phases random --seed 1 --crest-iterations 200 \
             -o signals/random-phase-crest --plot"
                .into(),
        ),
        (
            "random-odd multisine",
            "design-signal --fs 1000 --period-s 10 --lines 0.1:0.1:15 --line-set random-odd --phases random --seed 2 \
             -o signals/random-odd --plot"
                .into(),
        ),
        (
            "swept sine",
            "design-signal --kind swept-sine --fs 1000 --period-s 20 --band 0.1:15 -o signals/swept-sine --plot".into(),
        ),
        (
            "PRBS",
            "design-signal --kind prbs --fs 1000 --order 10 --clock-samples 10 -o signals/prbs --plot".into(),
        ),
        (
            "PRMS",
            "design-signal --kind prms --fs 1000 --period-samples 10000 --clock-samples 20 --seed 3 \
             -o signals/prms --plot"
                .into(),
        ),
        (
            "zippered two-channel multisine",
            "design-signal --fs 1000 --period-s 10 --lines 0.1:0.1:1.5,2:15 --channels 2 --zipper \
             -o signals/zipper --plot"
                .into(),
        ),
        (
            "§3.9.1 multisine",
            "design-signal --fs 50 --period-s 10 --periods 50 --lines 0.1:0.1:0.5,0.7:0.2:1.9,2.5,3:10,14,20 \
             --profile gain:2=3 -o second-order/signal --plot"
                .into(),
        ),
        (
            "§3.9.1 open-loop simulation",
            "simulate --plant second-order/plant.json --reference second-order/signal.csv \
             --signal second-order/signal.json --noise 0.005 --seed 1 -o second-order/experiment.csv.gz \
             --true-frf second-order/true-frf.json --plot"
                .into(),
        ),
        (
            "§3.9.1 FRF estimate",
            "estimate-frf second-order/experiment.csv.gz --signal second-order/signal.json --inputs u --outputs y \
             --method direct -o second-order/estimated-frf.json --plot second-order/estimated-frf.svg \
             --overlay second-order/true-frf.json --plot-coherence second-order/coherence.svg \
             --report second-order/report.json --normality --convergence second-order/convergence"
                .into(),
        ),
    ];
    steps.extend([
        (
            "§3.9.1 parametric fit (discrete, order 2)",
            "fit second-order/estimated-frf.json --order 2 --domain discrete --fs 50 \
             -o second-order/fitted-model.json --plot"
                .to_string(),
        ),
        (
            "§3.9.1 fitted model's step response",
            "model step second-order/fitted-model.json --t-end 4 -o second-order/fitted-step.csv --plot".into(),
        ),
        (
            "§3.9.1 step experiment, noise-free",
            "simulate --plant second-order/plant.json --reference second-order/step-reference.csv \
             -o second-order/step-noise-free.csv"
                .into(),
        ),
        (
            "§3.4 Kung realisation from the noise-free step",
            "realize second-order/step-noise-free.csv --inputs u --outputs y -o second-order/realized-model.json --plot"
                .into(),
        ),
        (
            "§3.9.1 step experiment, σ = 5e-3",
            "simulate --plant second-order/plant.json --reference second-order/step-reference.csv --noise 0.005 \
             --seed 5 -o second-order/step-noisy.csv"
                .into(),
        ),
        (
            "§3.9.1 Kung realisation from one noisy step (Figure 3.14, M = 1)",
            "realize second-order/step-noisy.csv --inputs u --outputs y -o second-order/realized-model-noisy.json --plot"
                .into(),
        ),
    ]);
    steps
}

/// Chapter 4: the hydraulic actuation system's experiments and FRF estimates.
fn hydraulic_steps() -> Vec<(&'static str, String)> {
    let mut steps: Vec<(&'static str, String)> = Vec::new();
    for dirs in ["identity", "hadamard"] {
        let stem = format!("hydraulics/signal-{dirs}");
        steps.push((
            "§4.7 two-channel multisine",
            format!(
                "design-signal --fs 1000 --period-s 10 --periods {HYDRAULIC_PERIODS} --lines 0.1:0.1:1.5,2:15 \
                 --profile prop-f --channels 2 --directions {dirs} --names pp_ref,ps_ref --offset 7,15 --gzip \
                 -o {stem} --plot"
            ),
        ));
        for d in 1..=2 {
            let seed = if dirs == "identity" { d } else { d + 2 };
            let truth = if seed == 1 { " --true-frf hydraulics/true-frf.json" } else { "" };
            steps.push((
                "§4.7 closed-loop simulation",
                format!(
                    "simulate --plant hydraulics/plant.json --controller hydraulics/controller.json \
                     --reference {stem}-d{d}.csv.gz --signal {stem}.json --op pp=7,ps=15 --noise 0.01 \
                     --seed {seed} --start periodic -o hydraulics/closed-loop-{dirs}-d{d}.csv.gz --plot{truth}"
                ),
            ));
        }
    }
    let all = "hydraulics/closed-loop-identity-d1.csv.gz hydraulics/closed-loop-identity-d2.csv.gz \
               hydraulics/closed-loop-hadamard-d1.csv.gz hydraulics/closed-loop-hadamard-d2.csv.gz";
    steps.push((
        "§4.7 closed-loop FRF estimate (indirect, 4 directions)",
        format!(
            "estimate-frf {all} --signal hydraulics/signal-identity.json --inputs up,us --outputs pp,ps \
             --transient-periods 0 --op pp=7,ps=15 -o hydraulics/estimated-frf.json \
             --t-out hydraulics/estimated-t.json --cs-out hydraulics/estimated-cs.json \
             --plot hydraulics/estimated-frf.svg --overlay hydraulics/true-frf.json"
        ),
    ));
    steps.push((
        "§4.6 element-wise direct estimate (biased in closed loop)",
        "estimate-frf hydraulics/closed-loop-identity-d1.csv.gz hydraulics/closed-loop-identity-d2.csv.gz \
         --signal hydraulics/signal-identity.json --inputs up,us --outputs pp,ps --transient-periods 0 \
         --method direct-elementwise -o hydraulics/elementwise-direct-frf.json \
         --plot hydraulics/elementwise-direct-frf.svg --overlay hydraulics/true-frf.json"
            .into(),
    ));
    for dirs in ["identity", "hadamard"] {
        steps.push((
            "§4.7 repeated measurement: the estimate from one pair of directions",
            format!(
                "estimate-frf hydraulics/closed-loop-{dirs}-d1.csv.gz hydraulics/closed-loop-{dirs}-d2.csv.gz \
                 --signal hydraulics/signal-{dirs}.json --inputs up,us --outputs pp,ps --transient-periods 0 \
                 --op pp=7,ps=15 -o hydraulics/estimated-frf-{dirs}.json"
            ),
        ));
    }
    // §4.7: the same experiment set at the two other ratios of the thesis (synthetic plants:
    // the nominal one with a known output-multiplicative perturbation, fixtures/README.md)
    for (k, ratio) in ["0.60", "2.10"].into_iter().enumerate() {
        for (j, dirs) in ["identity", "hadamard"].into_iter().enumerate() {
            for d in 1..=2 {
                let seed = 11 + 10 * k + 2 * j + d;
                let truth = if j == 0 && d == 1 {
                    format!(" --true-frf hydraulics/r{ratio}/true-frf.json")
                } else {
                    String::new()
                };
                steps.push((
                    "§4.7 closed-loop simulation at another ratio",
                    format!(
                        "simulate --plant hydraulics/plant-r{ratio}.json --controller hydraulics/controller.json \
                         --reference hydraulics/signal-{dirs}-d{d}.csv.gz --signal hydraulics/signal-{dirs}.json \
                         --op pp=7,ps=15 --noise 0.01 --seed {seed} --start periodic \
                         -o hydraulics/r{ratio}/closed-loop-{dirs}-d{d}.csv.gz{truth}"
                    ),
                ));
            }
            let plot = if j == 0 {
                format!(
                    " --plot hydraulics/r{ratio}/estimated-frf-identity.svg --overlay hydraulics/r{ratio}/true-frf.json"
                )
            } else {
                String::new()
            };
            steps.push((
                "§4.7 estimate at another ratio (one pair of directions)",
                format!(
                    "estimate-frf hydraulics/r{ratio}/closed-loop-{dirs}-d1.csv.gz hydraulics/r{ratio}/closed-loop-{dirs}-d2.csv.gz \
                     --signal hydraulics/signal-{dirs}.json --inputs up,us --outputs pp,ps --transient-periods 0 \
                     --op pp=7,ps=15 -o hydraulics/r{ratio}/estimated-frf-{dirs}.json{plot}"
                ),
            ));
        }
    }
    steps
}

/// Chapters 4–5 on the estimated hydraulic FRFs: fit, decoupling, SLC design, uncertainty, the
/// H∞ design and the comparison of §5.4.
fn hydraulic_design_steps() -> Vec<(&'static str, String)> {
    vec![
        (
            "§4.7 parametric MIMO fit (discrete, order 2, rank-1 residues: 2 states)",
            "fit hydraulics/estimated-frf.json --order 2 --domain discrete --fs 1000 --rank-tol 1e-2 \
             -o hydraulics/fitted-model.json --plot"
                .to_string(),
        ),
        (
            "§4.7 fitted model's step responses",
            "model step hydraulics/fitted-model.json --t-end 2 -o hydraulics/fitted-step.csv --plot".into(),
        ),
        (
            "§4.7 continuous equivalent of the fitted model",
            "model d2c hydraulics/fitted-model.json -o hydraulics/fitted-model-continuous.json".into(),
        ),
        (
            "§5.2 static decoupling of the estimate (five methods ranked; T_y = I as chosen in §5.2.4)",
            "decouple hydraulics/estimated-frf.json --method optimal --ty identity \
             --controller hydraulics/controller.json -o hydraulics/decoupling.json --plot"
                .into(),
        ),
        (
            "§5.2.5 SLC with the structure of eqs. 5.12/5.14 (FOH at 1 kHz): loop 2 first, loop 1 on eq. 5.13; \
             margins with 95 % intervals, MIMO closed loop, step matrix on the fitted model with C11 ×0.5 and ×3 (Figure 5.6)",
            "loopshape hydraulics/estimated-frf.json --decoupling hydraulics/decoupling.json --fs 1000 --close 2 \
             --loop 2=6e3*pole(20)*pole(40)*pi(0.63) --loop 1=5e3*pole(20)*pole(40)*pi(0.63) \
             --intervals 200 --model hydraulics/fitted-model.json --step-gains 1=0.5,3 \
             --save-controller hydraulics/controller-slc.json -o hydraulics/loopshape.json --plot"
                .into(),
        ),
        (
            "§5.2.5 gain tuning by eq. 5.15 (weights 1,1,1,1) with PM ≥ 60° on every FRF",
            "loopshape hydraulics/estimated-frf.json --controller hydraulics/controller-slc.json \
             --model hydraulics/fitted-model.json --tune-gains 1,1,1,1 --min-pm 60 \
             -o hydraulics/loopshape-tuned.json --plot"
                .into(),
        ),
        (
            "§4.5 the SLC controller for the real-time target: discrete state space, second-order sections, C source",
            "loopshape export hydraulics/controller-slc.json -o hydraulics/controller-slc-1khz.json".into(),
        ),
        (
            "§3.8.1, §4.7: output-multiplicative uncertainty of the model fitted at r_s = 1.22 against the \
             measurements at the three ratios 0.60, 1.22, 2.10 (two direction pairs each, their noise included), \
             static and order-2 rational bounds (Figures 3.12, 4.15)",
            "uncertainty hydraulics/estimated-frf-identity.json hydraulics/estimated-frf-hadamard.json \
             hydraulics/r0.60/estimated-frf-identity.json hydraulics/r0.60/estimated-frf-hadamard.json \
             hydraulics/r2.10/estimated-frf-identity.json hydraulics/r2.10/estimated-frf-hadamard.json \
             --nominal hydraulics/fitted-model.json --structure output-multiplicative --order 2 \
             -o hydraulics/uncertainty.json --plot"
                .into(),
        ),
        (
            "robust stability of the SLC design against that uncertainty (‖w T‖∞ < 1)",
            "uncertainty check hydraulics/uncertainty.json --controller hydraulics/controller-slc.json \
             -o hydraulics/robust-check.json"
                .into(),
        ),
        (
            "§5.3 H∞ MIMO controller on the fitted model: mixed sensitivity S/KS/T (W_S integral action, \
             W_T for a 7 Hz bandwidth with 40 dB/decade roll-off), its criterion checked on the FRFs at the three ratios",
            format!(
                "hinf hydraulics/fitted-model.json --ws {HINF_WS} --wks {HINF_WKS} --wt {HINF_WT} \
                 --frf hydraulics/estimated-frf.json --frf hydraulics/r0.60/estimated-frf-identity.json \
                 --frf hydraulics/r2.10/estimated-frf-identity.json -o hydraulics/controller-hinf.json"
            ),
        ),
        (
            "§5.4 the H∞ controller beside the SLC design on the FRFs at the three ratios: \
             margins, closed loop, |T_ij| on the fitted model (Figure 5.11), steps (Figure 5.13), robust stability",
            "loopshape hydraulics/estimated-frf.json hydraulics/r0.60/estimated-frf-identity.json \
             hydraulics/r2.10/estimated-frf-identity.json --controller hydraulics/controller-hinf.json \
             --compare hydraulics/controller-slc.json \
             --model hydraulics/fitted-model.json --uncertainty hydraulics/uncertainty.json --step-time 1.5 \
             -o hydraulics/loopshape-hinf.json --plot"
                .into(),
        ),
        (
            "§4.5 the H∞ controller for the real-time target: its discrete state space and C source",
            "loopshape export hydraulics/controller-hinf.json -o hydraulics/controller-hinf-1khz.json".into(),
        ),
    ]
}

/// The demo's H∞ weights (§5.3): `W_S` an approximate integrator (0.5 at high frequency, 1000
/// at DC), `W_KS` a constant, `W_T` two high-pass factors crossing 1 at 7 Hz.
/// (Written without spaces: a demo step is split at whitespace.)
const HINF_WS: &str = "tf(0.5,43.98;1,0.04398)";
const HINF_WKS: &str = "0.05";
const HINF_WT: &str = "tf(0.0227,0;0.00159,1)*tf(0.0227,0;0.00159,1)";

/// Chapter 6 and appendix E: the variator experiments and models.
fn variator_steps() -> Vec<(&'static str, String)> {
    let mut steps: Vec<(&'static str, String)> = Vec::new();
    steps.push((
        "§6.3.2 equilibrium experiment: p_p stepped through 100 equilibria at p_s = 20 bar, speeds logged with noise",
        format!(
            "simulate --variator variator/params.json --kappa variator/kappa-true.json --sigma {VARIATOR_SIGMA} \
             --np 2000 --ps 20e5 --equilibrium 0.45:2:100 --hold-s 15 --fs 20 --noise Np=0.4,Ns=0.3 --seed 7 \
             -o variator/equilibrium.csv.gz --plot"
        ),
    ));
    steps.push((
        "§6.4 two-channel pressure multisine (0.05 Hz base, 20 s period, δp peak 0.5 bar)",
        "design-signal --fs 100 --period-s 20 --periods 4 --lines 0.05:0.05:1,1.2:0.2:3 --channels 2 \
         --directions identity --names dpp,dps --peak 5e4 -o variator/signal"
            .into(),
    ));
    for (rs, np) in VARIATOR_POINTS {
        for d in 1..=2 {
            steps.push((
                "§6.4 variator experiment (nonlinear CMM, periodic start)",
                format!(
                    "simulate --variator variator/params.json --kappa variator/kappa-true.json --sigma {VARIATOR_SIGMA} \
                     --np {np} --rs {rs} --pp 20e5 --reference variator/signal-d{d}.csv --signal variator/signal.json \
                     --start periodic --noise xs=2e-6,rs=1e-4 --seed {d} -o variator/experiment-rs{rs}-d{d}.csv"
                ),
            ));
        }
        steps.push((
            "§6.4 variator FRF from the forces to x_s and r_s, with its operating point",
            format!(
                "estimate-frf variator/experiment-rs{rs}-d1.csv variator/experiment-rs{rs}-d2.csv \
                 --signal variator/signal.json --inputs Fp,Fs --outputs xs,rs --transient-periods 0 \
                 --op-mean rs,Fs,Fp,Np -o variator/frf-rs{rs}.json"
            ),
        ));
    }
    let frfs: Vec<String> =
        VARIATOR_POINTS.iter().map(|(rs, _)| format!("variator/frf-rs{rs}.json")).collect();
    steps.push((
        "§6.3–6.4, appendix E: κ curve from the equilibrium record, σ_CMM per point, one Shafai c_r",
        format!(
            "variator-fit {} --params variator/params.json --equilibrium variator/equilibrium.csv.gz \
             -o variator/variator.json --plot",
            frfs.join(" ")
        ),
    ));
    steps
}

pub fn run(a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    std::fs::create_dir_all(&a.out).map_err(|e| Error::io(&a.out, "create directory", &e))?;
    let root = a.out.canonicalize().map_err(|e| Error::io(&a.out, "resolve", &e))?;
    // Steps use paths relative to the output directory, so every file (provenance included)
    // is the same wherever the demo runs.
    std::env::set_current_dir(&root).map_err(|e| Error::io(&root, "enter directory", &e))?;
    let mut set = OutputSet::new();
    for (path, text) in MODELS {
        set.write_bytes(Path::new(path), text.as_bytes())?;
    }
    // a unit step from t = 0 for the realisation example (10 s at 50 Hz)
    let step = vec![1.0; STEP_SAMPLES];
    write_experiment(
        &mut set,
        Path::new("second-order/step-reference.csv"),
        50.0,
        0.0,
        &["r".into()],
        &[&step],
        ctx.gzip_level,
    )?;
    // the synthetic thrust-ratio curve the variator is simulated with (exact table)
    let truth = KappaFile {
        description: Some(
            "Synthetic thrust-ratio curve of the demo (not measured): ln κ = 0.3 tanh(5 ln r_s) + 0.2 ln r_s, exact table"
                .into(),
        ),
        curve: reference_curve::table(0.4, 2.1, 341),
        points: Vec::new(),
    };
    super::common::write_json(&mut set, Path::new("variator/kappa-true.json"), &Envelope::new(truth, None))?;
    let written = set.commit()?;
    ctx.add_outputs(written.iter().map(|p| root.join(p)).collect());
    let steps = steps();
    let bar = ctx.progress(steps.len() as u64, "steps");
    let mut captions: Vec<(PathBuf, String)> = Vec::new();
    for (k, (what, args)) in steps.iter().enumerate() {
        bar.set_message(*what);
        let step = super::dispatch(args, false);
        step.result.map_err(|e| e.context(format!("demo step '{what}'")))?;
        ctx.value(
            &format!("{:02} {}", k + 1, stage_name(args)),
            serde_json::Value::Object(step.values.into_iter().collect()),
        );
        // the plots a step wrote get its description (the first step wins for a plot drawn twice)
        for p in step.outputs.iter().filter(|p| p.extension().is_some_and(|x| x == "svg")) {
            captions.push((p.clone(), what.to_string()));
        }
        ctx.add_outputs(step.outputs.iter().map(|p| root.join(p)).collect());
        bar.inc(1);
    }
    bar.finish_and_clear();
    let mut set = OutputSet::new();
    set.write_bytes(Path::new("index.html"), demo_index::page(Path::new("."), &captions).as_bytes())?;
    let written = set.commit()?;
    ctx.add_outputs(written.iter().map(|p| root.join(p)).collect());
    ctx.say(format!("frfkit demo: {} steps done; outputs in {}", steps.len(), root.display()));
    for (dir, what) in [
        ("signals", "one example of every excitation kind (JSON, CSV, SVG)"),
        (
            "second-order",
            "§3.9.1: G(s) = 1/(s²+5s+100), Schroeder multisine, open-loop experiment, true and estimated FRF, fitted and realised models",
        ),
        (
            "hydraulics",
            "§4.7: 2×2 hydraulic model under PI control, closed-loop experiments in 4 directions, true FRF, indirect and element-wise direct estimates, fitted model, decoupling, SLC design (margins, closed loop, step matrix, tuning), uncertainty, the H∞ design compared with it (§5.3–5.4) and both exported to C",
        ),
        (
            "variator",
            "§6.3–6.4: nonlinear CMM variator, equilibrium record and κ curve, FRFs at six ratios, σ_CMM per point and one Shafai c_r",
        ),
    ] {
        ctx.say(format!("  {}/  {what}", root.join(dir).display()));
    }
    ctx.say(format!(
        "  plots: {}/*/*.svg, all of them with the key numbers in {}",
        root.display(),
        root.join("index.html").display()
    ));
    Ok(())
}

/// The stage a step runs, as docs/cli.md names it (`model step`, `loopshape export`,
/// `uncertainty check`, or the subcommand).
fn stage_name(args: &[String]) -> String {
    match (args.first().map(String::as_str), args.get(1).map(String::as_str)) {
        (
            Some(c @ ("model" | "loopshape" | "uncertainty")),
            Some(s @ ("step" | "bode" | "discretize" | "d2c" | "export" | "check")),
        ) => {
            format!("{c} {s}")
        }
        (Some(c), _) => c.to_string(),
        (None, _) => String::new(),
    }
}
