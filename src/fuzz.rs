//! Fuzzing entry points (issue 19): each function feeds arbitrary bytes to one family of
//! readers the way the CLI uses them and checks what every reader promises — it returns (no
//! panic, no abort, no hang, bounded memory: the fuzzer's limits catch those) and any error is
//! one line that names the file it came from.
//!
//! The `fuzz/` crate drives these with libFuzzer (`just fuzz`, nightly `cargo fuzz`); the test
//! `fuzz_corpus_replays` replays the committed corpus and every regression input on the stable
//! toolchain in `cargo test`, so a crash once found stays fixed.
//!
//! Each returns whether the input was accepted (the replay test requires seeds that are).
//!
//! Not part of the stable API.

use crate::error::Result;
use std::path::{Path, PathBuf};

/// The scratch file for this process and `name` (under the system temp directory).
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("frfkit-fuzz-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    dir.join(name)
}

/// Panics (the fuzzer's finding) unless `err` is one line naming `path`'s file name.
#[doc(hidden)]
pub fn check_error(path: &Path, err: &crate::Error) {
    let text = err.to_string();
    let name = path.file_name().unwrap().to_string_lossy();
    assert!(!text.contains('\n'), "error of more than one line: {text:?}");
    assert!(text.contains(&*name), "error does not name {name}: {text}");
}

/// Open `path` as an experiment and read all of it, every column, as `estimate-frf` does.
#[doc(hidden)]
pub fn read_experiment(
    path: &Path,
    options: &crate::io::experiment::ReadOptions,
    fs_hz: Option<f64>,
) -> Result<()> {
    let mut src = crate::io::experiment::open_experiment_with(path, options)?;
    let cols: Vec<usize> = (0..src.names().len()).collect();
    let _ = src.sample_rate_hint();
    let rows = src.count_rows(&cols, fs_hz)?;
    let mut seen = 0usize;
    src.stream(&cols, fs_hz, &mut |r| {
        assert_eq!(r.len(), cols.len(), "a row of the wrong width reached the sink");
        seen += 1;
        Ok(())
    })?;
    // the up-front count is what estimators size their buffers by: it must be exact
    assert_eq!(rows, seen, "count_rows disagrees with the rows streamed");
    src.sha256_hex()?;
    Ok(())
}

/// CSV experiments. The first byte selects the variant: bit 0 gzip (`.csv.gz`), bit 1 the
/// European dialect (`;`, decimal comma), bit 2 a given sample rate instead of the time column.
pub fn csv(data: &[u8]) -> bool {
    let Some((&sel, body)) = data.split_first() else { return false };
    crate::io::begin_run();
    let name = if sel & 1 == 1 { "f.csv.gz" } else { "f.csv" };
    let path = scratch(name);
    std::fs::write(&path, body).expect("scratch file");
    let mut options = crate::io::experiment::ReadOptions::default();
    if sel & 2 == 2 {
        options.csv.separator = b';';
        options.csv.decimal_comma = true;
    }
    let fs_hz = (sel & 4 == 4).then_some(1000.0);
    read_experiment(&path, &options, fs_hz).map_err(|e| check_error(&path, &e)).is_ok()
}

/// MCAP experiments, CRCs checked (bit 0 of the first byte set: `--mcap-no-crc`, which must
/// still never panic or over-allocate on a damaged file).
pub fn mcap(data: &[u8]) -> bool {
    let Some((&sel, body)) = data.split_first() else { return false };
    crate::io::begin_run();
    let path = scratch("f.mcap");
    std::fs::write(&path, body).expect("scratch file");
    let options = crate::io::experiment::ReadOptions { mcap_skip_crc: sel & 1 == 1, ..Default::default() };
    read_experiment(&path, &options, None).map_err(|e| check_error(&path, &e)).is_ok()
}

/// MATLAB MAT-file experiments (timed by `t`).
pub fn mat(data: &[u8]) -> bool {
    crate::io::begin_run();
    let path = scratch("f.mat");
    std::fs::write(&path, data).expect("scratch file");
    let options = crate::io::experiment::ReadOptions::default();
    read_experiment(&path, &options, None).map_err(|e| check_error(&path, &e)).is_ok()
}

/// ASAM MDF 4 experiments (timed by their master channels).
pub fn mdf(data: &[u8]) -> bool {
    crate::io::begin_run();
    let path = scratch("f.mf4");
    std::fs::write(&path, data).expect("scratch file");
    let options = crate::io::experiment::ReadOptions::default();
    read_experiment(&path, &options, None).map_err(|e| check_error(&path, &e)).is_ok()
}

/// Universal files of FRFs (dataset 58, ASCII and binary) and FRF tables, as `Frf::read`
/// reads them. The first byte selects: bit 0 a CSV table, else a universal file.
pub fn frf_text(data: &[u8]) -> bool {
    let Some((&sel, body)) = data.split_first() else { return false };
    let parsed = if sel & 1 == 1 {
        crate::io::frf_table::read_table("f.csv", body)
    } else {
        crate::io::uff::read_uff("f.uff", body)
    };
    match parsed.and_then(|f| crate::frf::Frf::from_file(&f)) {
        Ok(_) => true,
        Err(e) => {
            let text = e.to_string();
            // (the FRF's own checks do not name the file: `Frf::read` adds it)
            assert!(!text.contains('\n'), "error of more than one line: {text:?}");
            false
        }
    }
}

/// Every JSON file format frfkit reads: FRF, model (TF/SS), controller, signal, uncertainty
/// model, variator parameters, κ curve, decoupling, and `compare`'s strict parse.
pub fn json(data: &[u8]) -> bool {
    crate::io::begin_run();
    let path = scratch("f.json");
    std::fs::write(&path, data).expect("scratch file");
    let results: [Result<()>; 8] = [
        crate::frf::Frf::read(&path).map(drop),
        crate::lti::Model::read(&path).map(drop),
        crate::control::ControllerFile::read(&path).map(drop),
        crate::io::signal_file::SignalFile::read(&path).map(drop),
        crate::uncertainty::Model::read(&path).map(drop),
        crate::variator::file::VariatorParamsFile::read(&path).map(drop),
        crate::variator::file::KappaFile::read_curve(&path).map(drop),
        crate::io::envelope::Envelope::<crate::decouple::file::DecouplingFile>::read(&path).map(drop),
    ];
    for r in &results {
        if let Err(e) = r {
            check_error(&path, e);
        }
    }
    let _ = crate::io::json::parse_strict(data);
    results.iter().any(Result::is_ok)
}

/// The controller block language (`--loop`, `expr` in controller files), the line list
/// language (`--lines`) and the profile language, on arbitrary text.
pub fn expr(data: &[u8]) -> bool {
    let Ok(text) = std::str::from_utf8(data) else { return false };
    let parsed = crate::control::Controller::parse(text);
    let errors = [
        parsed.as_ref().err().map(ToString::to_string),
        crate::signal::lines::Lines::parse(text).err().map(|e| e.to_string()),
        crate::signal::profile::Profile::parse(text).err().map(|e| e.to_string()),
    ];
    let accepted = errors.iter().any(Option::is_none);
    for msg in errors.into_iter().flatten() {
        assert!(!msg.contains('\n'), "error of more than one line: {msg:?}");
    }
    if let Ok(c) = parsed {
        // a parsed controller evaluates and realises without panicking
        let _ = c.eval_continuous(crate::C64::new(0.0, std::f64::consts::TAU));
        let _ = c.state_space();
    }
    accepted
}
