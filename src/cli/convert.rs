//! `frfkit convert`: an FRF from one file form to another — `frfkit/frf@1` JSON and the CSV
//! FRF table (library `frfkit::io::frf_table`), or out to a MATLAB MAT-file (`frfkit::io::mat`)
//! — with its Bode plot.

use super::common::{self, Context};
use super::error::CliResult;
use frfkit::Error;
use frfkit::frf::Frf;
use frfkit::frf::is_table;
use frfkit::io::OutputSet;
use frfkit::io::envelope::schema_of;
use frfkit::io::model_file::MODEL_SCHEMA;
use frfkit::lti::StateSpace;
use frfkit::plot::bode::{Series, Style, bode_svg};
use std::path::PathBuf;

/// Convert an FRF between frfkit/frf@1 JSON and a CSV table, export it or a model to MATLAB,
/// draw it.
///
/// The table: a header, then one line per frequency — freq_hz, then per element the columns
/// OUTPUT/INPUT.re and OUTPUT/INPUT.im (and .std, .coherence where the FRF has them). Reading
/// also takes a magnitude (.mag, or .mag_db = 20·log10|G|) with a phase (.phase_deg or
/// .phase_rad) instead of .re/.im, as analysers and spreadsheets export them. A file is a table
/// when its name ends in .csv, a universal file of datasets 58 (UFF, from modal analysers;
/// read only) when it ends in .uff or .unv, else JSON; an output ending in .mat is a MATLAB MAT-file
/// (level 5: response ny×nu×nf complex, freq_hz, std, coherence, inputs, outputs), for
///   load g.mat; G = frd(response, freq_hz, 'FrequencyUnit', 'Hz', 'InputName', inputs, 'OutputName', outputs) Tables keep response, std and coherence; degrees of
/// freedom, confidence discs, input levels and the operating point stay in the JSON. Every
/// command that reads an FRF (fit, decouple, loopshape, uncertainty, ...) also reads a table
/// directly. A model (frfkit/model@1; a transfer function is realised) converts to a MAT-file
/// with A, B, C, D, Ts (0: continuous) and the names, for
///   load m.mat; sys = ss(A, B, C, D, Ts, 'InputName', inputs, 'OutputName', outputs)
/// See docs/formats.md.
///
/// Examples:
///   frfkit convert analyser.csv -o g.json --plot g.svg
///   frfkit convert modal-test.uff -o g.json
///   frfkit convert fixtures/hydraulics/estimated-frf.json -o g.csv
///   frfkit convert g.json -o g.mat
///   frfkit convert fixtures/hydraulics/fitted-model.json -o plant.mat
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// The FRF to convert (frfkit/frf@1 JSON, a .csv table, or a .uff/.unv universal file), or
    /// a model (frfkit/model@1) to export to .mat
    #[arg(value_name = "FRF")]
    pub input: PathBuf,
    /// Where to write it (.csv: a table; .mat: a MATLAB MAT-file; else frfkit/frf@1 JSON)
    #[arg(short, long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also draw its Bode plot, with confidence discs where it has them (SVG)
    #[arg(long, value_name = "SVG")]
    pub plot: Option<PathBuf>,
}

pub fn run(a: Args, ctx: &Context) -> CliResult<()> {
    if is_model(&a.input)? {
        return model_to_mat(&a, ctx);
    }
    let frf = Frf::read(&a.input)?;
    let mut set = OutputSet::new();
    if is_table(&a.out) {
        set.write_bytes(&a.out, frf.to_table()?.as_bytes())?;
    } else if a.out.extension().is_some_and(|e| e.eq_ignore_ascii_case("mat")) {
        set.write_bytes(&a.out, &frf.to_mat()?)?;
    } else {
        common::write_json(&mut set, &a.out, &frf.to_envelope(ctx.provenance(&[a.input.as_path()])?))?;
    }
    if let Some(p) = &a.plot {
        let label = common::file_name(&a.input);
        let svg = bode_svg(
            &format!("FRF {label}"),
            &[Series { label: &label, data: frf.plot_data(), style: Style::Markers }],
        )?;
        set.write_bytes(p, svg.as_bytes())?;
    }
    ctx.values(frf.values());
    common::commit(ctx, set)?;
    Ok(())
}

/// Whether `path` is a `frfkit/model@1` file (by its schema tag).
fn is_model(path: &std::path::Path) -> CliResult<bool> {
    if is_table(path) {
        return Ok(false);
    }
    let bytes = frfkit::io::read_bytes(path)?;
    Ok(schema_of(&bytes).as_deref() == Some(MODEL_SCHEMA))
}

/// A model out to a MAT-file for `ss` (transfer functions realised as state space).
fn model_to_mat(a: &Args, ctx: &Context) -> CliResult<()> {
    if !a.out.extension().is_some_and(|e| e.eq_ignore_ascii_case("mat")) {
        return Err(Error::usage(format!(
            "{}: a model converts to a MATLAB MAT-file (-o FILE.mat); for its FRF use frfkit model bode",
            a.input.display()
        ))
        .into());
    }
    if a.plot.is_some() {
        return Err(
            Error::usage("--plot draws FRFs; for a model's Bode plot use frfkit model bode --plot").into()
        );
    }
    let ss = StateSpace::read(&a.input)?;
    let mut set = OutputSet::new();
    set.write_bytes(&a.out, &ss.to_mat().map_err(|e| e.context(a.input.display()))?)?;
    ctx.values(ss.values());
    common::commit(ctx, set)?;
    Ok(())
}
