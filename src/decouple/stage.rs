//! `decouple` as one library call: [`decouple`] ranks every method of §5.2 on a set of FRFs,
//! keeps the chosen one's compensators, and returns the decoupling document, the decoupled FRFs,
//! the figures of §5.2 and the summary.

use super::align::Compensators;
use super::figures::figures;
use super::file::{DecouplingFile, DecouplingFrf, SensitivityComparison};
use super::{
    DecoupleOptions, Method, MethodResult, PlantSet, compare, decoupled_frf, from_rows, measures,
    s11_relative_error, weight_from_table,
};
use crate::C64;
use crate::error::{Error, Result};
use crate::frf::{Frf, line_index};
use crate::io::layout::nest;
use crate::io::names::file_name;
use crate::lti::StateSpace;
use crate::stage::{Figure, Notes};
use nalgebra::DMatrix;

/// Where the ALIGN candidates are computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CandidateLines {
    /// Every line of the FRFs.
    All,
    /// The one line at this frequency (Hz).
    At(f64),
    /// The lines in `[lo, hi]` Hz.
    Band(f64, f64),
}

/// What to decouple.
#[derive(Debug, Clone, PartialEq)]
pub struct DecoupleRequest {
    /// The method whose compensators are kept (all five are ranked).
    pub method: Method,
    /// Where the ALIGN candidates are computed.
    pub lines: CandidateLines,
    /// `W(ω)` as a table `(f Hz, w)`, linear in log f between the points (default: 1), and its
    /// name for messages.
    pub weight: Option<(Vec<(f64, f64)>, String)>,
    /// Weight `ε` of the one-way interaction in the optimal objective.
    pub one_way_weight: f64,
    /// Random starts of the optimal search besides the ALIGN solutions and the identity.
    pub starts: usize,
    /// Seed of the random starts.
    pub seed: u64,
    /// Names of the FRFs (their files), for messages and the document.
    pub names: Vec<String>,
    /// Where each decoupled FRF will be written (recorded in the document), one per FRF.
    pub decoupled_names: Vec<String>,
    /// Draw the figures.
    pub plot: bool,
}

/// A diagonal controller to compare `S_d(1,1)` with `S(1,1)` (eqs. 5.7–5.8).
#[derive(Debug, Clone, Copy)]
pub struct ComparisonController<'a> {
    /// The controller (`n × n`).
    pub model: &'a StateSpace,
    /// Its name (file).
    pub source: &'a str,
}

/// What [`decouple`] found.
#[derive(Debug, Clone)]
pub struct DecoupleReport {
    /// The body of `frfkit/decoupling@1`.
    pub file: DecouplingFile,
    /// `T_y G T_u` for every FRF, in order.
    pub decoupled: Vec<Frf>,
    /// µ per method (Figure 5.2), the decoupled FRFs (Figure 5.3) and, with a controller, the
    /// `S_d` against `S` error (Figure 5.4), when asked for.
    pub figures: Vec<Figure>,
    /// The ranking, the failures and the chosen compensators.
    pub notes: Notes,
}

impl DecoupleReport {
    /// The headline numbers (docs/cli.md, `decouple`): the criterion of every ranked method
    /// (`criterion.{METHOD}`) and the method written (`written`).
    pub fn values(&self) -> crate::stage::Values {
        let mut v = crate::stage::Values::new();
        for r in &self.file.ranking {
            v.insert(format!("criterion.{}", r.method), r.criterion.into());
        }
        v.insert("written".into(), self.file.method.name().into());
        v
    }
}

/// Static decoupling of `frfs`, the same square plant at several operating points (§5.2; the
/// numerics are [`compare`]).
///
/// # Errors
/// FRFs of different channels or lines, a non-square plant, a candidate line that is not one
/// of the FRFs', an empty band, a bad weight table, a controller of the wrong size, or the
/// chosen method failing.
pub fn decouple(
    req: &DecoupleRequest,
    frfs: &[Frf],
    controller: Option<ComparisonController>,
) -> Result<DecoupleReport> {
    if !(req.one_way_weight >= 0.0 && req.one_way_weight.is_finite()) {
        return Err(
            Error::usage("the one-way weight must be a non-negative number").with_field("one_way_weight")
        );
    }
    if req.names.len() != frfs.len() || req.decoupled_names.len() != frfs.len() {
        return Err(Error::usage("one name and one decoupled name per FRF are needed"));
    }
    let set = PlantSet::new(frfs, &req.names)?;
    let weight = match &req.weight {
        Some((table, source)) => weight_from_table(table, &set.freq_hz).map_err(|e| e.context(source))?,
        None => vec![1.0; set.freq_hz.len()],
    };
    let opts = DecoupleOptions {
        lines: candidate_lines(req.lines, &set.freq_hz)?,
        weight,
        one_way_weight: req.one_way_weight,
        random_starts: req.starts,
        seed: req.seed,
    };
    let (ranking, failed) = compare(&set, &opts)?;
    let chosen = req.method;
    let best = ranking.iter().find(|r| r.method == chosen).ok_or_else(|| {
        let why = failed.iter().find(|f| f.starts_with(chosen.name())).cloned().unwrap_or_default();
        Error::numerical(format!("method {} failed: {why}", chosen.name()))
    })?;
    let t = Compensators { tu: from_rows(&best.tu), ty: from_rows(&best.ty) };
    let mut per_frf = Vec::with_capacity(frfs.len());
    let mut decoupled = Vec::with_capacity(frfs.len());
    for (m, frf) in frfs.iter().enumerate() {
        let d = decoupled_frf(frf, &t)?;
        let ms = measures(&set, m, &t).map_err(|e| e.context(&req.names[m]))?;
        let rga: Vec<C64> = crate::frf::flatten_matrices(&ms.rga, set.n, set.n);
        let part = |f: fn(&C64) -> f64| {
            nest(&rga.iter().map(f).collect::<Vec<_>>(), set.n, set.n, rga.len() / (set.n * set.n))
        };
        per_frf.push(DecouplingFrf {
            file: req.names[m].clone(),
            decoupled: req.decoupled_names[m].clone(),
            mu_before: ms.mu_before,
            mu_after: ms.mu_after,
            mu_after_lower: ms.mu_after_lower,
            one_way_before: ms.one_way_before,
            one_way_after: ms.one_way_after,
            condition: ms.condition,
            rga_re: part(|c| c.re),
            rga_im: part(|c| c.im),
        });
        decoupled.push(d);
    }
    let sensitivity = controller
        .map(|c| -> Result<SensitivityComparison> {
            let k = controller_at(c, set.n, &set.freq_hz)?;
            let errors = (0..frfs.len())
                .map(|m| s11_relative_error(&set, m, &k, &t).map_err(|e| e.context(&req.names[m])))
                .collect::<Result<Vec<_>>>()?;
            Ok(SensitivityComparison { controller: c.source.to_string(), s11_relative_error: errors })
        })
        .transpose()?;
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
    let figures = if req.plot { figures(&req.names, &set, &file, &decoupled)? } else { Vec::new() };
    let notes = notes(req, &file, best);
    Ok(DecoupleReport { file, decoupled, figures, notes })
}

fn candidate_lines(lines: CandidateLines, freq: &[f64]) -> Result<Vec<usize>> {
    match lines {
        CandidateLines::All => Ok((0..freq.len()).collect()),
        CandidateLines::At(f) => line_index(freq, f).map(|l| vec![l]).ok_or_else(|| {
            let near = freq.iter().copied().min_by(|x, y| (x - f).abs().total_cmp(&(y - f).abs()));
            Error::usage(format!(
                "{f} Hz is not one of the FRFs' lines (nearest: {} Hz)",
                near.unwrap_or(f64::NAN)
            ))
            .with_field("at_hz")
        }),
        CandidateLines::Band(lo, hi) => {
            let lines: Vec<usize> = (0..freq.len()).filter(|&l| freq[l] >= lo && freq[l] <= hi).collect();
            if lines.is_empty() {
                return Err(
                    Error::usage(format!("no line of the FRFs lies in {lo}:{hi} Hz")).with_field("band")
                );
            }
            Ok(lines)
        }
    }
}

/// The controller's response at the lines, checked to be `n × n`.
fn controller_at(c: ComparisonController, n: usize, freq: &[f64]) -> Result<Vec<DMatrix<C64>>> {
    if c.model.n_inputs() != n || c.model.n_outputs() != n {
        return Err(Error::data(format!(
            "{}: the controller is {}×{}, the plant {n}×{n}",
            c.source,
            c.model.n_outputs(),
            c.model.n_inputs()
        )));
    }
    c.model.frequency_response(freq).map_err(|e| e.context(c.source))
}

fn notes(req: &DecoupleRequest, file: &DecouplingFile, best: &MethodResult) -> Notes {
    let mut n = Notes::new();
    let size = file.inputs.len();
    n.info(format!(
        "decouple: {} FRFs, {size}×{size}, {} lines; eq. (5.9) criterion per method (best first):",
        file.frfs.len(),
        file.freq_hz.len()
    ));
    for r in &file.ranking {
        let at = match (r.at_frf, r.at_hz) {
            (Some(m), Some(f)) => format!(", from {} at {f} Hz", file_name(&req.names[m])),
            _ => String::new(),
        };
        n.info(format!(
            "  {:<13} {:.4e}  (sup µ {:.3e}, sup one-way {:.3e}, σ(T_y)/σ̄(T_y) = {:.3}{at}){}",
            r.method,
            r.criterion,
            r.sup_mu,
            r.sup_one_way,
            r.s_bound_factors[0],
            if r.method == file.method { "  ← written" } else { "" }
        ));
    }
    for f in &file.failed {
        n.warn(f.clone());
    }
    n.info(format!("  T_u = {:?}, T_y = {:?}", best.tu, best.ty));
    n
}
