//! Rig data as it comes (issue 22): experiments from MATLAB MAT-files (and, as they land,
//! the other recorder formats) give the FRF the same experiment gives as CSV, refuse what
//! they cannot read in one line, and stream records larger than the memory a run may use.

use crate::support::Test;
use std::io::{Read, Write};

fn strip_provenance(mut v: serde_json::Value) -> String {
    v.as_object_mut().unwrap().remove("provenance");
    frfkit::io::json::to_pretty_string(&v).unwrap()
}

/// The first `rows` rows of the §3.9.1 experiment as `exp.csv`, and its signal `sig.json`.
fn csv_head(t: &mut Test, rows: usize, header: &str) {
    t.fixture("second-order/signal.json", "sig.json");
    let mut text = String::new();
    flate2::read::GzDecoder::new(
        std::fs::File::open(crate::support::repo().join("fixtures/second-order/experiment.csv.gz")).unwrap(),
    )
    .read_to_string(&mut text)
    .unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "t,r1,u,y");
    t.write("exp.csv", format!("{header}\n{}\n", lines[1..=rows].join("\n")));
}

#[test]
fn mat_files_written_by_scipy_give_the_csvs_frf() {
    // fixtures/mat/write_experiment.py: scipy.io.savemat wrote the first 2000 rows, compressed
    // (v7) and not (v6), as vectors, as an N × 2 matrix and as a row vector
    let mut t = Test::new();
    csv_head(&mut t, 2000, "t,r1,u,y");
    let est = "estimate-frf exp.csv --signal sig.json --inputs u --outputs y --method direct -o a.json";
    let a = strip_provenance(t.cmd(est).success().json("a.json"));
    for name in ["second-order-v7.mat", "second-order-v6.mat"] {
        t.fixture(&format!("mat/{name}"), name);
        for (u, y) in [("u", "y"), ("uy.1", "uy.2"), ("u", "y_row")] {
            let line = format!(
                "estimate-frf {name} --signal sig.json --inputs {u} --outputs {y} --method direct -o b.json"
            );
            let b = strip_provenance(t.cmd(&line).success().json("b.json"));
            let b = b.replace(&format!("\"{u}\""), "\"u\"").replace(&format!("\"{y}\""), "\"y\"");
            assert_eq!(a, b, "{name} {u} {y}");
        }
    }
}

#[test]
fn an_mdf4_recording_exported_by_asammdf_gives_the_csvs_frf() {
    // fixtures/mdf/write_fixture.py: asammdf wrote the first 2000 rows as MDF4 and exported the
    // file to a v7 MAT-file (DGM0_timestamps, DG0_u, DG0_y), the route docs/from-your-rig.md gives
    let mut t = Test::new();
    csv_head(&mut t, 2000, "t,r1,DG0_u,DG0_y");
    let est =
        "estimate-frf exp.csv --signal sig.json --inputs DG0_u --outputs DG0_y --method direct -o a.json";
    let a = strip_provenance(t.cmd(est).success().json("a.json"));
    t.fixture("mdf/second-order-asammdf.mat", "rec.mat");
    let line = "estimate-frf rec.mat --time-column DGM0_timestamps --signal sig.json --inputs DG0_u --outputs DG0_y --method direct -o b.json";
    assert_eq!(a, strip_provenance(t.cmd(line).success().json("b.json")));
}

#[test]
fn a_csv_timed_by_another_column_reads_with_time_column() {
    // asammdf's CSV export names the time column `timestamps`
    let mut t = Test::new();
    csv_head(&mut t, 2000, "t,r1,u,y");
    let est = "estimate-frf exp.csv --signal sig.json --inputs u --outputs y --method direct -o a.json";
    let a = strip_provenance(t.cmd(est).success().json("a.json"));
    let text = String::from_utf8(t.bytes("exp.csv")).unwrap().replacen("t,r1,u,y", "timestamps,r1,u,y", 1);
    t.write("ts.csv", &text);
    let line = "estimate-frf ts.csv --time-column timestamps --signal sig.json --inputs u --outputs y --method direct -o b.json";
    assert_eq!(a, strip_provenance(t.cmd(line).success().json("b.json")));
    // the time column is not a signal, and its errors name it
    t.cmd("estimate-frf ts.csv --time-column timestamps --signal sig.json --inputs timestamps --outputs y -o c.json")
        .fails(1, &["no column 'timestamps'"], &["c.json"]);
    t.write("bad.csv", text.replacen("\n0.04,", "\n0.05,", 1));
    t.cmd("estimate-frf bad.csv --time-column timestamps --signal sig.json --inputs u --outputs y -o c.json")
        .fails(1, &["bad.csv: line 4, column 'timestamps': sampling is not uniform"], &["c.json"]);
}

#[test]
fn mat_files_it_cannot_read_are_refused_in_one_line_and_nothing_is_written() {
    let mut t = Test::new();
    t.fixture("second-order/signal.json", "sig.json");
    t.fixture("mat/second-order-v7.mat", "e.mat");
    t.write("x.json", "previous output");
    let mut v73 =
        b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Thu Dec 24 2026 HDF5 schema 1.00 .".to_vec();
    v73.resize(116, b' ');
    v73.extend_from_slice(&[0; 8]);
    v73.extend_from_slice(&[0x00, 0x02, b'I', b'M']);
    v73.resize(512, 0);
    v73.extend_from_slice(b"\x89HDF\r\n\x1a\n");
    v73.resize(4096, 0);
    t.write("v73.mat", &v73);
    let est =
        |f: &str, u: &str| format!("estimate-frf {f} --signal sig.json --inputs {u} --outputs y -o x.json");
    t.cmd(&est("v73.mat", "u")).fails(
        1,
        &["v73.mat: a MATLAB v7.3 MAT-file (HDF5) is not read; in MATLAB save it with save(file, '-v7')"],
        &[],
    );
    t.cmd(&est("e.mat", "z")).fails(1, &["e.mat: no column 'z'", "'z' is not a signal: complex"], &[]);
    t.cmd(&est("e.mat", "uy")).fails(1, &["'uy' is a matrix: name its columns as 'uy.1'"], &[]);
    let v7 = t.bytes("e.mat");
    t.write("cut.mat", &v7[..v7.len() / 2]);
    t.cmd(&est("cut.mat", "u")).fails(1, &["cut.mat: element", "truncated or corrupt"], &[]);
    t.cmd("estimate-frf e.mat --signal sig.json --inputs u --outputs y --time-column r1 -o x.json").fails(
        1,
        &["e.mat: variable 'r1', sample 3: sampling is not uniform"],
        &[],
    );
    assert_eq!(t.bytes("x.json"), b"previous output");
}

/// Stream a level-5 MAT-file of column vectors `name = value(k)`, `k < n`, to `path`, each
/// variable compressed (as `save -v7` writes) or not; the values are never all in memory.
fn write_mat(path: &std::path::Path, n: usize, vars: &[(&str, &dyn Fn(usize) -> f64)], compress: bool) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut head = b"MATLAB 5.0 MAT-file, written by frfkit's tests".to_vec();
    head.resize(116, b' ');
    head.extend_from_slice(&[0; 8]);
    head.extend_from_slice(&[0x00, 0x01, b'I', b'M']);
    f.write_all(&head).unwrap();
    let u32s = |v: &[u32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    for (name, value) in vars {
        assert!(name.len() > 4 && name.len() <= 8, "one 8-byte name element");
        let mut name8 = name.as_bytes().to_vec();
        name8.resize(8, 0);
        let values = (n * 8) as u32;
        let len = 16 + 16 + 16 + 8 + values;
        let mut element = u32s(&[14, len, 6, 8, 6, 0, 5, 8, n as u32, 1, 1, name.len() as u32]);
        element.extend_from_slice(&name8);
        element.extend(u32s(&[9, values]));
        let write_values = |w: &mut dyn Write| {
            w.write_all(&element).unwrap();
            let mut block = Vec::with_capacity(1 << 16);
            for k in 0..n {
                block.extend_from_slice(&value(k).to_le_bytes());
                if block.len() >= 1 << 16 {
                    w.write_all(&block).unwrap();
                    block.clear();
                }
            }
            w.write_all(&block).unwrap();
        };
        if compress {
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
            write_values(&mut z);
            let z = z.finish().unwrap();
            f.write_all(&u32s(&[15, z.len() as u32])).unwrap();
            f.write_all(&z).unwrap();
        } else {
            write_values(&mut f);
        }
    }
    f.flush().unwrap();
}

#[test]
fn a_mat_record_larger_than_the_memory_cap_streams() {
    // 1.6·10⁷ samples of t, u, y: 384 MB of values, read under a 256 MiB address-space cap.
    // y = 0.5 u + 0.25 u(k − 1) on a periodic u, so G(f) = 0.5 + 0.25 e^{−j2πf/fs} exactly.
    let mut t = Test::new();
    t.cmd("design-signal --fs 1000 --period-s 1 --periods 1 --lines 1:1:100 -o sig").success();
    let period: Vec<f64> = crate::support::Csv::read(&t.path("sig.csv")).col("r1").to_vec();
    let p = period.len();
    assert_eq!(p, 1000);
    let n = 16_000 * p;
    let u = |k: usize| period[k % p];
    let y = |k: usize| 0.5 * period[k % p] + 0.25 * period[(k + p - 1) % p];
    let time = |k: usize| k as f64 / 1000.0;
    for (name, compress) in [("big-v6.mat", false), ("big-v7.mat", true)] {
        write_mat(&t.path(name), n, &[("times", &time), ("input", &u), ("output", &y)], compress);
        let d = t
            .memory_limit_mb(256)
            .cmd(&format!(
                "estimate-frf {name} --time-column times --signal sig.json --inputs input --outputs output --method direct -o g.json"
            ))
            .success();
        let g = d.json("g.json");
        let f = crate::support::nums(&g["freq_hz"]);
        let (re, im) = (crate::support::nums(&g["re"][0][0]), crate::support::nums(&g["im"][0][0]));
        assert_eq!(f.len(), 100, "{name}");
        for k in 0..f.len() {
            let w = -2.0 * std::f64::consts::PI * f[k] / 1000.0;
            let (want_re, want_im) = (0.5 + 0.25 * w.cos(), 0.25 * w.sin());
            let err = ((re[k] - want_re).powi(2) + (im[k] - want_im).powi(2)).sqrt();
            assert!(err < 1e-12, "{name} line {k}: {} {} vs {want_re} {want_im}", re[k], im[k]);
        }
        std::fs::remove_file(t.path(name)).unwrap();
    }
}
