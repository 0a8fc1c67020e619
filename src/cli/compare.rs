//! `frfkit compare`: two result files against each other with tolerances (library
//! `frfkit::compare`), the regression check for CI.

use super::common::Context;
use frfkit::compare::{Tolerances, compare};
use frfkit::{Error, Result};
use std::path::{Path, PathBuf};

/// Compare two frfkit files (FRF, model, margins, decoupling, uncertainty, variator, ...) with
/// tolerances; print the worst differences; exit 1 when any value is beyond them.
///
/// Numbers pass when |a − b| ≤ --atol + --rtol·max(|a|, |b|); strings and the shape of the
/// documents must be equal; provenance blocks are skipped. FRF responses compare as complex
/// numbers: relative difference within --rtol, or magnitude within --mag-db and phase within
/// --phase-deg.
///
/// Examples:
///   frfkit compare fixtures/hydraulics/estimated-frf.json new/estimated-frf.json --rtol 1e-9
///   frfkit compare a.json b.json --mag-db 0.1 --phase-deg 1 --show 20
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// The reference file
    #[arg(value_name = "A")]
    pub a: PathBuf,
    /// The file compared with it
    #[arg(value_name = "B")]
    pub b: PathBuf,
    /// Relative tolerance
    #[arg(long, value_name = "R", default_value_t = 1e-9)]
    pub rtol: f64,
    /// Absolute tolerance
    #[arg(long, value_name = "A", default_value_t = 0.0)]
    pub atol: f64,
    /// Magnitude tolerance of FRF responses in dB (with --phase-deg)
    #[arg(long, value_name = "DB", requires = "phase_deg")]
    pub mag_db: Option<f64>,
    /// Phase tolerance of FRF responses in degrees (with --mag-db)
    #[arg(long, value_name = "DEG", requires = "mag_db")]
    pub phase_deg: Option<f64>,
    /// How many of the worst differences to print
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub show: usize,
}

fn read(path: &Path) -> Result<serde_json::Value> {
    let bytes = frfkit::io::read_bytes(path)?;
    frfkit::io::json::parse_strict(&bytes)
        .map_err(|e| Error::data(format!("{}: invalid JSON: {e}", path.display())))
}

pub fn run(a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    let (va, vb) = (read(&a.a)?, read(&a.b)?);
    let t = Tolerances { rtol: a.rtol, atol: a.atol, mag_db: a.mag_db, phase_deg: a.phase_deg };
    let r =
        compare(&va, &vb, &t).map_err(|e| e.context(format!("{} vs {}", a.a.display(), a.b.display())))?;
    ctx.values(r.values());
    if r.differences.is_empty() {
        ctx.report(format!(
            "{} and {} agree: {} values, worst {:.3} of the tolerance",
            a.a.display(),
            a.b.display(),
            r.compared,
            r.worst_ratio
        ));
        ctx.print_report()?;
        return Ok(());
    }
    ctx.report(format!(
        "{} and {} differ: {} of {} values beyond the tolerance; the worst:",
        a.a.display(),
        a.b.display(),
        r.differences.len(),
        r.compared
    ));
    for d in r.differences.iter().take(a.show) {
        let by = if d.excess.is_finite() {
            format!("{:.3}× the tolerance", d.excess)
        } else {
            "structure".into()
        };
        ctx.report(format!("  {}: {} vs {} ({by})", d.path, d.a, d.b));
    }
    let worst = &r.differences[0];
    ctx.print_report()?;
    Err(crate::cli::error::Failure::Mismatch(format!(
        "{} and {} differ in {} value(s), worst at {}",
        a.a.display(),
        a.b.display(),
        r.differences.len(),
        worst.path
    )))
}
