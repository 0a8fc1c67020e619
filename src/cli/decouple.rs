//! `frfkit decouple`: static decoupling of measured square MIMO FRFs (thesis §5.2).

use super::common::{self, Context};
use clap::ValueEnum;
use frfkit::decouple::align::Compensators;
use frfkit::decouple::file::{DecouplingFile, DecouplingFrf, SensitivityComparison};
use frfkit::decouple::{self, DecoupleOptions, Method, PlantSet};
use frfkit::frf::Frf;
use frfkit::io::OutputSet;
use frfkit::io::envelope::Envelope;
use frfkit::io::experiment::read_table;
use frfkit::plot::bode::{Series, Style, bode_svg};
use frfkit::plot::xy::{Curve, semilogx_panels_svg};
use frfkit::{C64, Error, Result};
use nalgebra::DMatrix;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MethodChoice {
    /// minimise sup µ(E(ω))·W(ω) over T_u and T_y (eq. 5.6), worst case over the FRFs
    Optimal,
    /// ALIGN on the eigenvectors of G at the chosen line: T_y ≈ W⁻¹, T_u ≈ W
    AlignEig,
    /// ALIGN on the singular vectors: T_y ≈ Uᴴ, T_u ≈ V
    Svd,
    /// ALIGN on G itself: T_u ≈ G⁻¹, T_y = I
    AlignDirect,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TyChoice {
    /// a free post-compensator
    Free,
    /// T_y = I (pre-compensator only, §5.2.2; with --method optimal)
    Identity,
}

/// Static decoupling of a square plant measured at several operating points (§5.2).
///
/// Computes real constant compensators with G_d = T_y·G·T_u nearly diagonal for every FRF, by
/// the five methods of §5.2.1–5.2.3 — optimal (eq. 5.6), optimal with T_y = I, ALIGN on the
/// eigenvectors, on the singular vectors, and on G directly — and ranks them by the criterion
/// of eq. (5.9): the 2-norm over the lines of the worst µ-interaction across the FRFs. The
/// ALIGN methods take their candidate from the (FRF, line) pair that scores best (eq. 5.9 steps
/// 1–5) among --at-hz / --band; the optimal ones start from those and from seeded random
/// points. The chosen method's T_u, T_y, the ranking, µ and one-way interaction before and
/// after, the RGA and condition number per line go to OUT (frfkit/decoupling@1); the decoupled
/// FRFs to --decoupled-dir, one per input FRF, ready for loop shaping.
///
/// µ-interaction: µ of E = (G − Ĝ)Ĝ⁻¹, Ĝ = diag(G) (eq. 5.5), for a diagonal complex Δ —
/// exact for 2×2, the D-scaling upper bound for larger plants (with the lower bound in the file).
///
/// Examples:
///   frfkit decouple rs*.frf.json -o dec.json --plot
///   frfkit decouple rs*.frf.json --method optimal --ty identity --band 0.1:10 -o dec-pre.json
///   frfkit decouple hyd.frf.json --method align-eig --at-hz 5 --controller pi.json -o dec.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// FRFs of the same square plant at different operating points (frfkit/frf@1)
    #[arg(value_name = "FRF", required = true)]
    pub frfs: Vec<PathBuf>,
    /// Method whose compensators are written (all five are ranked)
    #[arg(long, value_enum, default_value = "optimal")]
    pub method: MethodChoice,
    /// Post-compensator of --method optimal
    #[arg(long, value_enum, default_value = "free")]
    pub ty: TyChoice,
    /// Compute the ALIGN candidates at this line only (Hz, one of the FRFs' lines)
    #[arg(long, value_name = "HZ", conflicts_with = "band")]
    pub at_hz: Option<f64>,
    /// Compute the ALIGN candidates at the lines in F1:F2 Hz [default: every line]
    #[arg(long, value_name = "F1:F2")]
    pub band: Option<String>,
    /// W(ω) table: CSV with two columns, frequency in Hz and weight (linear in log f between rows)
    #[arg(long, value_name = "FILE")]
    pub weight: Option<PathBuf>,
    /// Weight ε of the one-way interaction in the optimal objective (tie-break; 0: pure µ)
    #[arg(long, value_name = "EPS", default_value_t = 1e-3)]
    pub one_way_weight: f64,
    /// Random starts of the optimal search besides the ALIGN solutions and the identity
    #[arg(long, value_name = "N", default_value_t = 8)]
    pub starts: usize,
    /// Seed of the random starts
    #[arg(long, value_name = "SEED", default_value_t = 0)]
    pub seed: u64,
    /// Diagonal controller (frfkit/model@1, n×n) to compare S_d(1,1) with S(1,1) (eqs. 5.7–5.8)
    #[arg(long, value_name = "FILE")]
    pub controller: Option<PathBuf>,
    /// Decoupling file to write (frfkit/decoupling@1)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
    /// Directory of the decoupled FRFs [default: OUT without .json, plus "-frfs"]
    #[arg(long, value_name = "DIR")]
    pub decoupled_dir: Option<PathBuf>,
    /// Also write SVGs beside OUT: µ per method (Figure 5.2), decoupled FRFs (Figure 5.3), and
    /// with --controller the S_d vs S error (Figure 5.4)
    #[arg(long)]
    pub plot: bool,
}

fn method(a: &Args) -> Result<Method> {
    Ok(match (a.method, a.ty) {
        (MethodChoice::Optimal, TyChoice::Free) => Method::Optimal,
        (MethodChoice::Optimal, TyChoice::Identity) => Method::OptimalPre,
        (m, TyChoice::Identity) => {
            return Err(Error::usage(format!(
                "--ty identity is for --method optimal ({} fixes T_y itself)",
                m.to_possible_value().map_or("?".into(), |v| v.get_name().to_string())
            )));
        }
        (MethodChoice::AlignEig, _) => Method::AlignEig,
        (MethodChoice::Svd, _) => Method::Svd,
        (MethodChoice::AlignDirect, _) => Method::AlignDirect,
    })
}

fn candidate_lines(a: &Args, freq: &[f64]) -> Result<Vec<usize>> {
    if let Some(f) = a.at_hz {
        return frfkit::frf::line_index(freq, f).map(|l| vec![l]).ok_or_else(|| {
            let near = freq.iter().copied().min_by(|x, y| (x - f).abs().total_cmp(&(y - f).abs()));
            Error::usage(format!(
                "--at-hz {f}: not one of the FRFs' lines (nearest: {} Hz)",
                near.unwrap_or(f64::NAN)
            ))
        });
    }
    if let Some(b) = &a.band {
        let (lo, hi) = common::band("--band", b)?;
        let lines: Vec<usize> = (0..freq.len()).filter(|&l| freq[l] >= lo && freq[l] <= hi).collect();
        if lines.is_empty() {
            return Err(Error::usage(format!("--band {b}: no line of the FRFs lies in it")));
        }
        return Ok(lines);
    }
    Ok((0..freq.len()).collect())
}

fn weight(a: &Args, freq: &[f64]) -> Result<Vec<f64>> {
    let Some(path) = &a.weight else { return Ok(vec![1.0; freq.len()]) };
    let t = read_table(path)?;
    if t.columns.len() < 2 {
        return Err(Error::data(format!(
            "{}: the weight table needs two columns (frequency, weight)",
            path.display()
        )));
    }
    let table: Vec<(f64, f64)> = t.columns[0].iter().copied().zip(t.columns[1].iter().copied()).collect();
    decouple::weight_from_table(&table, freq).map_err(|e| e.context(path.display()))
}

fn decoupled_dir(a: &Args) -> PathBuf {
    a.decoupled_dir.clone().unwrap_or_else(|| common::with_suffix(&common::json_stem(&a.out), "-frfs"))
}

/// The controller's response at the lines, checked to be n × n.
fn controller_at(path: &Path, n: usize, freq: &[f64]) -> Result<Vec<DMatrix<C64>>> {
    let c = frfkit::lti::StateSpace::read(path)?;
    if c.n_inputs() != n || c.n_outputs() != n {
        return Err(Error::data(format!(
            "{}: the controller is {}×{}, the plant {n}×{n}",
            path.display(),
            c.n_outputs(),
            c.n_inputs()
        )));
    }
    c.frequency_response(freq).map_err(|e| e.context(path.display()))
}

pub fn run(mut a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    a.frfs = common::expand_inputs(&a.frfs)?;
    let chosen = method(&a)?;
    if !(a.one_way_weight >= 0.0 && a.one_way_weight.is_finite()) {
        return Err(Error::usage("--one-way-weight must be a non-negative number").into());
    }
    let frfs: Vec<Frf> = a.frfs.iter().map(|p| frfkit::frf::Frf::read(p)).collect::<Result<_>>()?;
    let names: Vec<String> = a.frfs.iter().map(|p| p.display().to_string()).collect();
    let set = PlantSet::new(&frfs, &names)?;
    let opts = DecoupleOptions {
        lines: candidate_lines(&a, &set.freq_hz)?,
        weight: weight(&a, &set.freq_hz)?,
        one_way_weight: a.one_way_weight,
        random_starts: a.starts,
        seed: a.seed,
    };
    let (ranking, failed) = decouple::compare(&set, &opts)?;
    let best = ranking.iter().find(|r| r.method == chosen).ok_or_else(|| {
        let why = failed.iter().find(|f| f.starts_with(chosen.name())).cloned().unwrap_or_default();
        Error::numerical(format!("method {} failed: {why}", chosen.name()))
    })?;
    let t = Compensators { tu: decouple::from_rows(&best.tu), ty: decouple::from_rows(&best.ty) };

    let dir = decoupled_dir(&a);
    let mut set_out = OutputSet::new();
    let mut per_frf = Vec::with_capacity(frfs.len());
    let mut decoupled = Vec::with_capacity(frfs.len());
    let mut seen = std::collections::BTreeSet::new();
    for (m, (frf, path)) in frfs.iter().zip(&a.frfs).enumerate() {
        let name = common::file_name(path);
        if !seen.insert(name.clone()) {
            return Err(Error::usage(format!(
                "two input FRFs are named {name}: their decoupled FRFs would collide in {}",
                dir.display()
            ))
            .into());
        }
        let d = decouple::decoupled_frf(frf, &t)?;
        let out_path = dir.join(&name);
        common::write_json(&mut set_out, &out_path, &d.to_envelope(ctx.provenance(&[path])?))?;
        let ms = decouple::measures(&set, m, &t).map_err(|e| e.context(path.display()))?;
        let nest = |part: fn(&C64) -> f64| -> Vec<Vec<Vec<f64>>> {
            (0..set.n)
                .map(|i| (0..set.n).map(|j| ms.rga.iter().map(|r| part(&r[(i, j)])).collect()).collect())
                .collect()
        };
        per_frf.push(DecouplingFrf {
            file: path.display().to_string(),
            decoupled: out_path.display().to_string(),
            mu_before: ms.mu_before.clone(),
            mu_after: ms.mu_after.clone(),
            mu_after_lower: ms.mu_after_lower.clone(),
            one_way_before: ms.one_way_before.clone(),
            one_way_after: ms.one_way_after.clone(),
            condition: ms.condition.clone(),
            rga_re: nest(|c| c.re),
            rga_im: nest(|c| c.im),
        });
        decoupled.push(d);
    }
    let sensitivity = match &a.controller {
        Some(p) => {
            let c = controller_at(p, set.n, &set.freq_hz)?;
            let errors = (0..frfs.len())
                .map(|m| decouple::s11_relative_error(&set, m, &c, &t).map_err(|e| e.context(&names[m])))
                .collect::<Result<Vec<_>>>()?;
            Some(SensitivityComparison { controller: p.display().to_string(), s11_relative_error: errors })
        }
        None => None,
    };
    let mut inputs: Vec<&Path> = a.frfs.iter().map(PathBuf::as_path).collect();
    if let Some(w) = &a.weight {
        inputs.push(w);
    }
    if let Some(c) = &a.controller {
        inputs.push(c);
    }
    let file = DecouplingFile {
        method: chosen,
        inputs: frfs[0].inputs.clone(),
        outputs: frfs[0].outputs.clone(),
        tu: best.tu.clone(),
        ty: best.ty.clone(),
        freq_hz: set.freq_hz.clone(),
        weight: opts.weight.clone(),
        ranking: ranking.clone(),
        failed: failed.clone(),
        frfs: per_frf,
        sensitivity,
    };
    common::write_json(&mut set_out, &a.out, &Envelope::new(file.clone(), Some(ctx.provenance(&inputs)?)))?;
    if a.plot {
        plots(&a, &set, &file, &decoupled, &mut set_out)?;
    }
    ctx.say(format!(
        "decouple: {} FRFs, {}×{}, {} lines; eq. (5.9) criterion per method (best first):",
        frfs.len(),
        set.n,
        set.n,
        set.freq_hz.len()
    ));
    for r in &ranking {
        let at = match (r.at_frf, r.at_hz) {
            (Some(m), Some(f)) => format!(", from {} at {f} Hz", common::file_name(&a.frfs[m])),
            _ => String::new(),
        };
        ctx.say(format!(
            "  {:<13} {:.4e}  (sup µ {:.3e}, sup one-way {:.3e}, σ(T_y)/σ̄(T_y) = {:.3}{at}){}",
            r.method,
            r.criterion,
            r.sup_mu,
            r.sup_one_way,
            r.s_bound_factors[0],
            if r.method == chosen { "  ← written" } else { "" }
        ));
    }
    for f in &failed {
        ctx.say(format!("warning: {f}"));
    }
    for r in &ranking {
        ctx.value(&format!("criterion.{}", r.method), r.criterion);
    }
    ctx.value("written", chosen.name());
    ctx.say(format!("  T_u = {:?}, T_y = {:?}", best.tu, best.ty));
    common::commit(ctx, set_out)?;
    Ok(())
}

fn plots(
    a: &Args,
    set: &PlantSet,
    file: &DecouplingFile,
    decoupled: &[Frf],
    out: &mut OutputSet,
) -> Result<()> {
    let stem = common::json_stem(&a.out);
    let labels: Vec<String> = a.frfs.iter().map(|p| common::file_name(p)).collect();
    // µ(E(ω)) per FRF for each method (Figure 5.2 a–e), the plant without decoupling first
    let mut mus: Vec<(String, Vec<Vec<f64>>)> =
        vec![("no decoupling".into(), file.frfs.iter().map(|f| f.mu_before.clone()).collect())];
    for r in &file.ranking {
        let t = Compensators { tu: decouple::from_rows(&r.tu), ty: decouple::from_rows(&r.ty) };
        mus.push((format!("{} (criterion {:.3e})", r.method, r.criterion), set.mu(&t)));
    }
    let panels: Vec<(String, Vec<Curve>)> = mus
        .iter()
        .map(|(caption, per)| {
            let curves =
                per.iter().zip(&labels).map(|(y, l)| Curve { label: l, x: &set.freq_hz, y }).collect();
            (caption.clone(), curves)
        })
        .collect();
    let svg = semilogx_panels_svg("µ-interaction µ(E(ω)) per method", "µ(E)", &panels, 2)?;
    out.write_bytes(&common::with_suffix(&stem, "-mu.svg"), svg.as_bytes())?;
    let series: Vec<Series> =
        decoupled.iter().zip(&labels).map(|(d, l)| Series { label: l, frf: d, style: Style::Line }).collect();
    let svg = bode_svg(&format!("Decoupled plants ({})", file.method), &series)?;
    out.write_bytes(&common::with_suffix(&stem, "-decoupled.svg"), svg.as_bytes())?;
    if let Some(s) = &file.sensitivity {
        let curves: Vec<Curve> = s
            .s11_relative_error
            .iter()
            .zip(&labels)
            .map(|(y, l)| Curve { label: l, x: &set.freq_hz, y })
            .collect();
        let svg = semilogx_panels_svg(
            "Relative error of |S_d(1,1)| against |S(1,1)|",
            "| |S_d(1,1)| − |S(1,1)| | / |S(1,1)|",
            &[(format!("controller {}", common::file_name(Path::new(&s.controller))), curves)],
            1,
        )?;
        out.write_bytes(&common::with_suffix(&stem, "-sensitivity.svg"), svg.as_bytes())?;
    }
    Ok(())
}
