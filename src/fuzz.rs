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
fn check_error(path: &Path, err: &crate::Error) {
    let text = err.to_string();
    let name = path.file_name().unwrap().to_string_lossy();
    assert!(!text.contains('\n'), "error of more than one line: {text:?}");
    assert!(text.contains(&*name), "error does not name {name}: {text}");
}

/// Open `path` as an experiment and read all of it, every column, as `estimate-frf` does.
fn read_experiment(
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

#[cfg(test)]
mod tests {
    /// Replay the committed corpus and regression inputs (`fuzz/corpus/<target>/`,
    /// `fuzz/regressions/<target>/`) through the targets: what the fuzzer once found stays fixed.
    #[test]
    fn fuzz_corpus_replays() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
        // no single allocation above 1 GiB: a reader that believes a hostile length aborts
        let _cap = crate::testutil::cap_allocations(1 << 30);
        type Target = fn(&[u8]) -> bool;
        let targets: [(&str, Target); 7] = [
            ("csv", super::csv),
            ("mcap", super::mcap),
            ("mat", super::mat),
            ("mdf", super::mdf),
            ("frf-text", super::frf_text),
            ("json", super::json),
            ("expr", super::expr),
        ];
        for (name, target) in targets {
            let (mut n, mut accepted) = (0, 0);
            for dir in ["corpus", "regressions"] {
                let Ok(entries) = std::fs::read_dir(root.join(dir).join(name)) else { continue };
                let mut files: Vec<_> = entries.map(|e| e.unwrap().path()).collect();
                files.sort();
                for f in files {
                    let bytes = std::fs::read(&f).unwrap();
                    let r = std::panic::catch_unwind(|| target(&bytes));
                    let ok = r.unwrap_or_else(|_| panic!("fuzz target {name} fails on {}", f.display()));
                    // every seed reads: they start the fuzzer on the paths that accept
                    assert!(ok || dir == "regressions", "seed {} is refused", f.display());
                    accepted += usize::from(ok);
                    n += 1;
                }
            }
            assert!(
                accepted >= 3,
                "fuzz/corpus/{name}: {accepted} of {n} inputs read; the seeds are missing"
            );
        }
    }

    /// Seeded mutations of the MAT-file, universal-file and ROS 2 / Protobuf MCAP seeds (bytes
    /// replaced, inserted, removed, the file cut): no panic, one-line errors naming the file,
    /// bounded allocations. A stable-toolchain stand-in for a fuzzing run of the newest readers.
    #[test]
    fn seeded_mutations_of_the_newer_readers_seeds_never_panic() {
        use crate::rng::{SeededRng, Stream};
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/corpus");
        let _cap = crate::testutil::cap_allocations(1 << 30);
        let dir = tempfile::tempdir().unwrap();
        let mut rng = SeededRng::new(22, Stream::Study(22));
        let mut pick = |n: usize| rng.below(n as u64) as usize;
        let (mut refused, mut runs) = (0, 0);
        for (target, seed) in [
            ("mat", "scipy-v7"),
            ("mat", "scipy-v6"),
            ("frf-text", "frf-uneven"),
            ("frf-text", "frf-binary"),
            ("mcap", "ros2"),
            ("mcap", "protobuf"),
            ("mdf", "asammdf-plain"),
            ("mdf", "asammdf-transposed"),
            ("mdf", "asammdf-groups"),
        ] {
            let original = std::fs::read(root.join(target).join(seed)).unwrap();
            let refused_before = refused;
            for round in 0..600 {
                let mut b = original.clone();
                for _ in 0..1 + pick(4) {
                    let at = pick(b.len());
                    match pick(4) {
                        0 => b[at] = pick(256) as u8,
                        1 => b.insert(at, pick(256) as u8),
                        2 => {
                            b.remove(at);
                        }
                        _ => b[at] ^= 1 << pick(8),
                    }
                }
                if round % 10 == 0 {
                    b.truncate(pick(b.len() + 1));
                }
                runs += 1;
                let ok = match target {
                    "mat" => {
                        let path = dir.path().join("m.mat");
                        std::fs::write(&path, &b).unwrap();
                        let r = std::panic::catch_unwind(|| {
                            super::read_experiment(&path, &Default::default(), None)
                                .map_err(|e| super::check_error(&path, &e))
                                .is_ok()
                        });
                        r.unwrap_or_else(|_| panic!("{seed} round {round}: the MAT reader panicked"))
                    }
                    "mdf" => std::panic::catch_unwind(|| super::mdf(&b))
                        .unwrap_or_else(|_| panic!("{seed} round {round}: the MDF reader panicked")),
                    "mcap" => std::panic::catch_unwind(|| super::mcap(&b))
                        .unwrap_or_else(|_| panic!("{seed} round {round}: the MCAP reader panicked")),
                    _ => std::panic::catch_unwind(|| super::frf_text(&b)).unwrap_or_else(|_| {
                        panic!("{seed} round {round}: the universal-file reader panicked")
                    }),
                };
                refused += usize::from(!ok);
            }
            // each seed's mutations reach its checks: some are refused, some read
            let by_seed = refused - refused_before;
            eprintln!("{target}/{seed}: {by_seed} of 600 mutations refused");
            assert!(by_seed > 30 && by_seed < 600, "{target}/{seed}: {by_seed} of 600 refused");
        }
        // most mutations must be refused (the readers check), some read (values changed)
        assert!(refused > runs / 4 && refused < runs, "{refused} of {runs} refused");
    }

    /// Write the seed corpus `fuzz/corpus/<target>/` from the fixtures (deterministic; run by
    /// `just fuzz-seeds`, the result is committed).
    #[test]
    #[ignore = "writes the committed seed corpus; run by `just fuzz-seeds`"]
    fn write_seed_corpus() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let out = root.join("fuzz").join("corpus");
        let put = |target: &str, name: &str, bytes: &[u8]| {
            let dir = out.join(target);
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(dir.join(name), bytes).unwrap();
        };
        // CSV: the head of the fixture experiments, in each variant the selector byte picks
        let gunzip = |rel: &str, lines: usize| {
            let f = std::fs::File::open(root.join("fixtures").join(rel)).unwrap();
            let mut text = String::new();
            std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(f), &mut text).unwrap();
            text.lines().take(lines).map(|l| format!("{l}\n")).collect::<String>()
        };
        let gzip = |text: &str| {
            let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
            std::io::Write::write_all(&mut e, text.as_bytes()).unwrap();
            e.finish().unwrap()
        };
        let sel = |s: u8, body: &[u8]| [&[s][..], body].concat();
        let plain = gunzip("second-order/experiment.csv.gz", 80);
        put("csv", "plain", &sel(0, plain.as_bytes()));
        put("csv", "gzip", &sel(1, &gzip(&plain)));
        let european = plain.replace(',', ";").replace('.', ",");
        put("csv", "european", &sel(2, european.as_bytes()));
        let no_t: String = plain.lines().map(|l| format!("{}\n", l.split_once(',').unwrap().1)).collect();
        put("csv", "no-time-column", &sel(4, no_t.as_bytes()));
        put(
            "csv",
            "crlf-quoted",
            &sel(0, plain.replace('\n', "\r\n").replacen("t,", "\"t\",", 1).as_bytes()),
        );
        put(
            "csv",
            "closed-loop",
            &sel(0, gunzip("hydraulics/closed-loop-identity-d1.csv.gz", 40).as_bytes()),
        );
        // MCAP: small logs from the mcap writer, every compression, with and without summary
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.mcap");
        for (name, compression) in
            [("none", None), ("zstd", Some(mcap::Compression::Zstd)), ("lz4", Some(mcap::Compression::Lz4))]
        {
            for summary in [true, false] {
                let bytes = small_mcap(&path, compression, summary);
                put(
                    "mcap",
                    &format!("{name}-{}", if summary { "summary" } else { "plain" }),
                    &sel(0, &bytes),
                );
            }
        }
        put("mcap", "zstd-no-crc", &sel(1, &small_mcap(&path, Some(mcap::Compression::Zstd), true)));
        // ROS 2 and Protobuf messages (the official writers' fixtures, cut short), uncompressed
        // and read without CRCs so that mutations reach the message decoders
        for (name, fixture) in
            [("ros2", "second-order-ros2.mcap"), ("protobuf", "second-order-protobuf.mcap")]
        {
            crate::testutil::rewrite_mcap_fixture(fixture, &path, 60, None, true);
            put("mcap", name, &sel(1, &std::fs::read(&path).unwrap()));
        }
        // JSON: every fixture file format, the small files whole
        let mut files: Vec<_> = ["second-order", "hydraulics", "variator"]
            .iter()
            .flat_map(|d| std::fs::read_dir(root.join("fixtures").join(d)).unwrap())
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "json"))
            .filter(|p| std::fs::metadata(p).unwrap().len() <= 21_000)
            .collect();
        files.sort();
        for f in files {
            let parent = f.parent().unwrap().file_name().unwrap().to_string_lossy().into_owned();
            let name = format!("{parent}-{}", f.file_name().unwrap().to_string_lossy());
            let bytes = std::fs::read(&f).unwrap();
            // report files no stage reads are left out
            if super::json(&bytes) {
                put("json", &name, &bytes);
            }
        }
        // expressions: the thesis' controllers, every block, line lists, profiles
        let exprs = [
            "5e3*pole(20)*pole(40)*pi(0.63)",
            "1.15e6 * pole(20) * pole(40) * pi(0.63)",
            "int*lead(1,10)*lp2(50,0.7)",
            "pid(0.5,5,50)*notch(12,0.05,0.5)*lp1(100)",
            "tf(1,2;1,3,5)*delay(0.002)",
            "0.1:0.1:5",
            "bins:1,2:2:199",
            "gain:2=3,5=0.5",
            "prop-f",
        ];
        for (k, e) in exprs.iter().enumerate() {
            put("expr", &format!("seed-{k}"), e.as_bytes());
        }
        // FRF text forms: pyuff's universal files, and a table of each FRF fixture
        for name in ["frf-uneven", "frf-even", "frf-single", "frf-binary"] {
            let bytes = std::fs::read(root.join("fixtures/uff").join(format!("{name}.uff"))).unwrap();
            put("frf-text", name, &sel(0, &bytes));
        }
        for rel in ["second-order/estimated-frf.json", "hydraulics/estimated-frf.json"] {
            let frf = crate::frf::Frf::read(&root.join("fixtures").join(rel)).unwrap();
            let name = format!("table-{}", rel.split('/').next().unwrap());
            put("frf-text", &name, &sel(1, frf.to_table().unwrap().as_bytes()));
        }
    }

    /// A 50-message MCAP log of one JSON channel `a` with a nested field, written to `path`.
    fn small_mcap(path: &Path, compression: Option<mcap::Compression>, summary: bool) -> Vec<u8> {
        crate::testutil::small_mcap(path, compression, summary, &|k| {
            format!("{{\"x\": {}, \"p\": {{\"q\": {}}}}}", 1000 + k, k as f64 * 0.5)
        })
    }

    use std::path::Path;
}
