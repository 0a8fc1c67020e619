//! `frfkit batch`: one subcommand over many independent files, `--jobs N` at a time (rayon).
//! Every job is a complete run with its own atomic outputs; the summaries are printed per job in
//! the order of the files, so the output does not depend on `--jobs`.

use super::common::Context;
use frfkit::Error;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Run a subcommand once per file, in parallel.
///
/// The command after `--` is a template: `{}` is the file, `{stem}` the file without its
/// extension (.csv, .csv.gz, .mcap, .mat, .mf4, .json), `{name}` the file name without it and `{dir}` its
/// directory. Jobs are independent: each writes its own outputs atomically; a failed job does
/// not stop the others. Messages are printed per job in file order; when a job fails, the run
/// prints one error line naming the first failing job (in file order), exits with its code, and
/// the jobs that succeeded keep their outputs.
///
/// Examples:
///   frfkit batch --jobs 4 runs/*.csv -- estimate-frf {} --signal sig.json --inputs u \
///       --outputs y -o {stem}.frf.json
///   frfkit batch runs/*.frf.json -- fit {} --order 2 -o {dir}/{name}.model.json
#[derive(clap::Parser, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Input files, one job each
    #[arg(value_name = "FILE", required = true)]
    pub files: Vec<PathBuf>,
    /// Jobs at a time, 1 to 256 (default: the number of CPUs)
    #[arg(long, short = 'j', value_name = "N", value_parser = clap::value_parser!(u16).range(1..=256))]
    pub jobs: Option<u16>,
    /// The subcommand template, after `--`
    #[arg(last = true, required = true, value_name = "COMMAND")]
    pub command: Vec<String>,
}

/// `{}`, `{stem}`, `{name}`, `{dir}` of `file`.
fn fill(template: &[String], file: &Path) -> Vec<String> {
    let full = file.display().to_string();
    let stem = [".csv.gz", ".csv", ".mcap", ".mat", ".mf4", ".json", ".txt"]
        .iter()
        .find_map(|e| full.strip_suffix(e))
        .unwrap_or(&full)
        .to_string();
    let name = Path::new(&stem).file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
    let dir = file.parent().map(|p| p.display().to_string()).filter(|d| !d.is_empty()).unwrap_or(".".into());
    template
        .iter()
        .map(|a| {
            a.replace("{stem}", &stem).replace("{name}", &name).replace("{dir}", &dir).replace("{}", &full)
        })
        .collect()
}

/// Flags whose value is a file a subcommand writes (`--plot FILE` only for `estimate-frf`;
/// elsewhere `--plot` is a switch and outputs derive from `-o`).
const OUTPUT_FLAGS: [&str; 8] = [
    "-o",
    "--out",
    "--report",
    "--cs-out",
    "--t-out",
    "--plot-coherence",
    "--distortion-plot",
    "--save-controller",
];

/// The files job `args` writes by name (`-o`, `--report`, ... with their values), lexically
/// normalised (`./x.json` = `x.json`).
fn named_outputs(args: &[String]) -> Vec<PathBuf> {
    let plot_is_file = args.first().is_some_and(|s| s == "estimate-frf");
    let is_output = |f: &str| OUTPUT_FLAGS.contains(&f) || (plot_is_file && f == "--plot");
    let mut out = Vec::new();
    let mut k = 0;
    while k < args.len() {
        let a = &args[k];
        if let Some((_, value)) = a.split_once('=').filter(|(f, _)| is_output(f)) {
            out.push(value.to_string());
        } else if is_output(a) && k + 1 < args.len() && !args[k + 1].starts_with('-') {
            out.push(args[k + 1].clone());
            k += 1;
        }
        k += 1;
    }
    out.iter()
        .map(|p| Path::new(p).components().filter(|c| !matches!(c, std::path::Component::CurDir)).collect())
        .collect()
}

/// Two jobs that would write the same file (the template's output lacks a placeholder) are
/// refused before any job runs.
fn check_collisions(files: &[PathBuf], jobs: &[Vec<String>]) -> frfkit::Result<()> {
    let mut seen: std::collections::BTreeMap<PathBuf, usize> = std::collections::BTreeMap::new();
    for (j, args) in jobs.iter().enumerate() {
        for out in named_outputs(args) {
            if let Some(&i) = seen.get(&out).filter(|&&i| i != j) {
                return Err(Error::usage(format!(
                    "batch: the jobs of {} and {} would both write {}: put {{name}} (or {{stem}}, {{dir}}) in the output's name",
                    files[i].display(),
                    files[j].display(),
                    out.display()
                )));
            }
            seen.insert(out, j);
        }
    }
    Ok(())
}

pub fn run(mut a: Args, ctx: &Context) -> crate::cli::error::CliResult<()> {
    a.files = super::common::expand_inputs(&a.files)?;
    let sub = a.command.first().map(String::as_str).unwrap_or("");
    if matches!(sub, "batch" | "demo") {
        return Err(Error::usage(format!("batch cannot run '{sub}'")).into());
    }
    if a.files.iter().any(|f| frfkit::io::is_stdio(f)) || a.command.iter().any(|c| c == "-") {
        return Err(Error::usage("batch jobs cannot read standard input or write standard output").into());
    }
    let jobs: Vec<Vec<String>> = a.files.iter().map(|f| fill(&a.command, f)).collect();
    check_collisions(&a.files, &jobs)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.map_or(0, usize::from))
        .build()
        .map_err(|e| Error::usage(format!("--jobs: {e}")))?;
    let parent = super::Inherited {
        verbose: ctx.verbose,
        strict: ctx.strict,
        read: ctx.read.clone(),
        gzip_level: Some(ctx.gzip_level),
    };
    let bar = ctx.progress(jobs.len() as u64, "jobs");
    let results: Vec<super::Outcome> = pool.install(|| {
        jobs.par_iter()
            .map(|args| {
                let r = super::dispatch_collect(args, &parent);
                bar.inc(1);
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut first_error = None;
    let mut failed = 0;
    for (file, job) in a.files.iter().zip(results) {
        for m in job.messages {
            ctx.say(format!("{}: {m}", file.display()));
        }
        ctx.add_outputs(job.outputs);
        if let Err(e) = job.result {
            failed += 1;
            first_error.get_or_insert(e);
        }
    }
    ctx.value("jobs", a.files.len());
    ctx.value("failed", failed);
    match first_error {
        None => {
            ctx.say(format!("batch: {} job(s) done", a.files.len()));
            Ok(())
        }
        // like every failed run: one error line (the jobs that succeeded have written their files)
        // the job is named by its error (which names its file); the others wrote their outputs
        Some(e) => Err(e.context(format!("batch: {failed} of {} job(s) failed; the first", a.files.len()))),
    }
}
