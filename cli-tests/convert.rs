//! `frfkit convert` and FRF tables (CSV) wherever an FRF is read: JSON → table → JSON gives the
//! same doubles, an analyser's magnitude/phase table reads as its complex values, a fit on the
//! table equals the fit on the JSON, and a bad table is refused naming file, line and column
//! with nothing written.

use crate::support::Test;

/// Every number of a nested JSON array, in order.
fn nums(v: &serde_json::Value) -> Vec<f64> {
    match v {
        serde_json::Value::Array(a) => a.iter().flat_map(nums).collect(),
        x => vec![x.as_f64().expect("a number")],
    }
}

#[test]
fn a_table_round_trips_and_every_stage_reads_it() {
    let mut t = Test::new();
    t.fixture("second-order/estimated-frf.json", "g.json");
    t.fixture("hydraulics/estimated-frf.json", "h.json");
    let d = t.cmd("convert h.json -o h.csv").success();
    let csv = String::from_utf8(d.bytes("h.csv")).unwrap();
    assert!(csv.starts_with("freq_hz,pp/up.re,pp/up.im,pp/up.std,pp/us.re,"), "{}", &csv[..80]);
    let d = t.cmd("convert h.csv -o back.json --plot back.svg").success();
    let (a, b) = (d.json("h.json"), d.json("back.json"));
    for key in ["freq_hz", "re", "im", "std"] {
        let bits = |v: &serde_json::Value| nums(&v[key]).iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b), "{key} bit for bit");
    }
    assert_eq!((&a["inputs"], &a["outputs"]), (&b["inputs"], &b["outputs"]));
    assert!(b.get("dof").is_none() && b.get("confidence").is_none(), "a table carries no dof or discs");
    let svg = String::from_utf8(d.bytes("back.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("from up to pp"), "a Bode grid");
    // the coherence of the second-order estimate survives too, and fit reads the table directly
    t.cmd("convert g.json -o g.csv").success();
    let d = t.cmd("fit g.csv --order 2 -o from-csv.json").success();
    let d2 = t.cmd("fit g.json --order 2 -o from-json.json").success();
    let (x, y) = (d.json("from-csv.json"), d2.json("from-json.json"));
    assert_eq!(x["state_space"], y["state_space"], "the same model from the table and the JSON");
    let back = t.cmd("convert g.csv -o g2.json").success().json("g2.json");
    let g = d.json("g.json");
    assert_eq!(nums(&g["coherence"]), nums(&back["coherence"]));
}

#[test]
fn an_analysers_magnitude_and_phase_table_reads_as_its_complex_values() {
    let mut t = Test::new();
    t.fixture("second-order/estimated-frf.json", "g.json");
    let g = t.json("g.json");
    let (f, re, im) = (nums(&g["freq_hz"]), nums(&g["re"]), nums(&g["im"]));
    let mut table = String::from("freq_hz,y/u.mag_db,y/u.phase_deg\n");
    for k in 0..f.len() {
        let z = (re[k], im[k]);
        table.push_str(&format!(
            "{},{},{}\n",
            f[k],
            20.0 * z.0.hypot(z.1).log10(),
            z.1.atan2(z.0).to_degrees()
        ));
    }
    t.write("analyser.csv", table);
    let d = t.cmd("convert analyser.csv -o p.json").success();
    let p = d.json("p.json");
    let (pr, pi) = (nums(&p["re"]), nums(&p["im"]));
    for k in 0..f.len() {
        let err = (pr[k] - re[k]).hypot(pi[k] - im[k]) / re[k].hypot(im[k]);
        assert!(err < 1e-13, "line {k}: {err}");
    }
}

#[test]
fn a_bad_table_is_refused_naming_file_line_and_column_and_nothing_is_written() {
    let mut t = Test::new();
    t.write("old.json", "keep me");
    t.write("bad.csv", "freq_hz,y/u.re,y/u.im\n1,1,1\n2,1,oops\n");
    t.cmd("convert bad.csv -o old.json --plot p.svg").fails(
        1,
        &["bad.csv: line 3, column 'y/u.im': 'oops' is not a finite number"],
        &["p.svg"],
    );
    assert_eq!(t.bytes("old.json"), b"keep me", "the previous output is untouched");
    t.write("part.csv", "freq_hz,y/u.re,y/u.im,y/v.re\n1,1,1,1\n");
    t.cmd("convert part.csv -o x.json").fails(
        1,
        &["part.csv", "y/v needs either y/v.re and y/v.im"],
        &["x.json"],
    );
    t.write("name.csv", "f,y/u.re,y/u.im\n1,1,1\n");
    t.cmd("fit name.csv --order 1 -o m.json").fails(
        1,
        &["name.csv", "the first column must be 'freq_hz'"],
        &["m.json"],
    );
    t.write("short.csv", "freq_hz,y/u.re,y/u.im\n1,1,1\n2,1\n");
    t.cmd("convert short.csv -o y.csv").fails(
        1,
        &["short.csv: line 3 has 2 fields but the header has 3"],
        &["y.csv"],
    );
    t.write("trunc.csv", "freq_hz,y/u.re,y/u.im\n1,1,1\n2,1");
    t.cmd("convert trunc.csv -o y.csv").fails(
        1,
        &["trunc.csv: line 3 does not end with a line break: a truncated file?"],
        &["y.csv"],
    );
}

#[test]
fn a_mat_export_holds_the_frf_in_matlabs_layout_and_is_not_read_back() {
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf.json", "h.json");
    let d = t.cmd("convert h.json -o h.mat").success();
    let mat = d.bytes("h.mat");
    assert!(mat.starts_with(b"MATLAB 5.0 MAT-file, written by frfkit"), "the level-5 header");
    assert_eq!(&mat[124..128], &[0, 1, b'I', b'M'], "version 0x0100, little endian");
    // the response's real part, column-major after its tag: G[0][0][0], G[1][0][0], G[0][1][0], ...
    let h = d.json("h.json");
    let want: Vec<u8> = (0..2)
        .flat_map(|i| (0..2).map(move |o| (o, i)))
        .flat_map(|(o, i)| h["re"][o][i][0].as_f64().unwrap().to_le_bytes())
        .collect();
    assert!(
        mat.windows(want.len()).any(|w| w == want.as_slice()),
        "the first line's real parts, column-major"
    );
    // a second run writes the same bytes (no date in the header)
    let again = t.cmd("convert h.json -o h2.mat").success().bytes("h2.mat");
    assert_eq!(mat, again);
    t.cmd("fit h.mat --order 2 -o m.json").fails(2, &["h.mat: a .mat FRF is an export"], &["m.json"]);
}

#[test]
fn a_model_exports_to_a_mat_file_for_ss() {
    let mut t = Test::new();
    t.fixture("hydraulics/fitted-model.json", "m.json");
    t.fixture("second-order/plant.json", "g.json");
    let d = t.cmd("convert m.json -o m.mat").success();
    assert_eq!(
        t.cmd("convert m.json -o m2.mat").success().bytes("m2.mat"),
        d.bytes("m.mat"),
        "deterministic"
    );
    // read back by frfkit's own MAT reader: the 2 × 2 matrices are two-sample "signals" whose
    // columns are the matrices' columns (column-major), Ts a scalar it leaves out
    let m = frfkit::io::experiment::collect(
        Box::new(frfkit::io::mat::MatSource::open(&t.path("m.mat"), None).unwrap()),
        Some(1.0),
    )
    .unwrap();
    let json = d.json("m.json");
    for (var, key) in [("A", "a"), ("B", "b"), ("C", "c"), ("D", "d")] {
        for j in 0..2 {
            let col: Vec<f64> = (0..2).map(|r| json["state_space"][key][r][j].as_f64().unwrap()).collect();
            assert_eq!(m.column(&format!("{var}.{}", j + 1)).unwrap(), col.as_slice(), "{var}");
        }
    }
    let ts = 1e-3f64.to_le_bytes();
    assert!(d.bytes("m.mat").windows(8).any(|w| w == ts), "Ts = dt");
    // a transfer function is realised; continuous: Ts = 0
    t.cmd("convert g.json -o g.mat").success();
    let g = frfkit::io::experiment::collect(
        Box::new(frfkit::io::mat::MatSource::open(&t.path("g.mat"), None).unwrap()),
        Some(1.0),
    )
    .unwrap();
    // companion form of 1/(s² + 5s + 100): A = [−5 −100; 1 0]
    assert_eq!((g.column("A.1").unwrap(), g.column("A.2").unwrap()), (&[-5.0, 1.0][..], &[-100.0, 0.0][..]));
    t.cmd("convert g.json -o g2.json").fails(2, &["a model converts to a MATLAB MAT-file"], &["g2.json"]);
    t.cmd("convert g.json -o g3.mat --plot g.svg").fails(2, &["--plot draws FRFs"], &["g3.mat", "g.svg"]);
}

#[test]
fn universal_files_from_pyuff_read_wherever_an_frf_is_read() {
    // fixtures/uff: pyuff wrote a 2 × 2 FRF as datasets 58 (ASCII and binary 58b)
    let mut t = Test::new();
    for name in ["frf-uneven.uff", "frf-binary.uff"] {
        t.fixture(&format!("uff/{name}"), name);
        let d = t.cmd(&format!("convert {name} -o g.json --plot g.svg")).success();
        let g = d.json("g.json");
        assert_eq!(g["outputs"], serde_json::json!(["101+Z", "102-Y"]), "{name}");
        assert_eq!(g["inputs"], serde_json::json!(["1+Z", "2+X"]), "{name}");
        assert!(d.bytes("g.svg").starts_with(b"<svg"), "{name}");
        // fit reads the universal file itself, as it reads the converted JSON
        let a = t.cmd(&format!("fit {name} --order 2 -o a.json")).success().json("a.json");
        let b = t.cmd("fit g.json --order 2 -o b.json").success().json("b.json");
        assert_eq!(a["state_space"], b["state_space"], "{name}");
    }
    t.write("x.json", "previous output");
    let text = t.bytes("frf-uneven.uff");
    t.write("cut.uff", &text[..text.len() - 300]);
    t.cmd("fit cut.uff --order 2 -o x.json").fails(1, &["cut.uff: line", "truncated"], &[]);
    assert_eq!(t.bytes("x.json"), b"previous output");
}

/// Per `<g fill="rgb(…)">` group of an SVG, its colour and the circles in it.
fn marker_groups(svg: &str) -> Vec<(String, usize)> {
    svg.split("<g fill=\"")
        .skip(1)
        .map(|g| {
            let colour = g.split('"').next().unwrap().to_string();
            let body = g.split("</g>").next().unwrap();
            (colour, body.matches("<circle").count())
        })
        .filter(|(_, n)| *n > 0)
        .collect()
}

#[test]
fn weak_input_lines_are_the_grey_markers_and_frequency_axes_under_a_decade_are_labelled() {
    // issue 36: the strong lines were drawn grey and the weak ones coloured (with no weak line
    // every point was grey); axes spanning less than a decade got one label or none
    let (n, lo, hi) = (120usize, 5.2, 9.0);
    let f: Vec<f64> = (0..n).map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64).collect();
    let weak: Vec<bool> = f.iter().map(|x| (x - 7.1).abs() < 0.2 || *x > 8.8).collect();
    let n_weak = weak.iter().filter(|w| **w).count();
    let h: Vec<frfkit::C64> = f
        .iter()
        .map(|&x| {
            let s = frfkit::C64::new(0.0, std::f64::consts::TAU * x);
            let w = std::f64::consts::TAU * 7.1;
            0.3 * s * s / (s * s + 0.02 * w * s + w * w)
        })
        .collect();
    let doc = serde_json::json!({
        "schema": "frfkit/frf@1", "inputs": ["force"], "outputs": ["a"], "freq_hz": f,
        "re": [[h.iter().map(|v| v.re).collect::<Vec<_>>()]], "im": [[h.iter().map(|v| v.im).collect::<Vec<_>>()]],
        "input_level": {"basis": "strongest", "threshold_db": -40.0,
            "level_db": [weak.iter().map(|w| if *w { -60.0 } else { -5.0 }).collect::<Vec<_>>()], "weak": [weak]},
    });
    let mut t = Test::new();
    t.write("w.json", serde_json::to_string(&doc).unwrap());
    let d = t.cmd("convert w.json -o w2.json --plot w.svg").success();
    let svg = String::from_utf8(d.bytes("w.svg")).unwrap();
    let groups = marker_groups(&svg);
    let grey: Vec<usize> = groups.iter().filter(|g| g.0 == "rgb(185,185,185)").map(|g| g.1).collect();
    let coloured: Vec<usize> = groups.iter().filter(|g| g.0 != "rgb(185,185,185)").map(|g| g.1).collect();
    // magnitude and phase panels: the weak lines grey, the strong ones coloured (a legend
    // swatch may add one)
    assert_eq!(grey.len(), 2, "{groups:?}");
    assert!(grey.iter().all(|&c| c == n_weak || c == n_weak + 1), "{groups:?}");
    assert!(coloured.iter().all(|&c| c >= n - n_weak), "{groups:?}");
    // 5.2 … 9 Hz: at least three frequency labels (6, 7, 8 at least)
    for label in [">\n6\n<", ">\n7\n<", ">\n8\n<"] {
        assert!(svg.contains(label), "no {label:?} tick label");
    }
    // without weak lines no point is grey
    let mut strong = doc.clone();
    strong["input_level"]["weak"] = serde_json::json!([vec![false; n]]);
    t.write("s.json", serde_json::to_string(&strong).unwrap());
    let d = t.cmd("convert s.json -o s2.json --plot s.svg").success();
    let svg = String::from_utf8(d.bytes("s.svg")).unwrap();
    assert!(marker_groups(&svg).iter().all(|g| g.0 != "rgb(185,185,185)"), "{:?}", marker_groups(&svg));
}
