//! Public measurement data nobody on the project wrote, through the binary, against another
//! tool's numbers (issue 36). The data are not redistributed here: `just real-data DIR` writes
//! them and the reference (benches/real_data.py) to target/real-data and runs these tests with
//! `--ignored`; `FRFKIT_REAL_DATA` names another directory.

use crate::support::Test;

fn data_dir() -> std::path::PathBuf {
    std::env::var_os("FRFKIT_REAL_DATA")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| crate::support::repo().join("target/real-data"))
}

fn need(name: &str) -> std::path::PathBuf {
    let p = data_dir().join(name);
    assert!(
        p.exists(),
        "{} is missing: run `just real-data PYUFF_DATA_DIR` (benches/real_data.py)",
        p.display()
    );
    p
}

#[test]
#[ignore = "needs pyuff's measured beam (just real-data)"]
fn measured_beam_accelerances_fit_to_the_modes_pyema_finds() {
    // pyuff's free beam: three measured accelerances, 1000 lines of 1 Hz, six modes 52–959 Hz
    // with ζ ≈ 1e-4…6e-4. The default relative degree (1) is wrong for an accelerance: graded,
    // with the suggestion; at relative degree 0 the modes agree with pyEMA's LSCF
    let csv = std::fs::read_to_string(need("beam-accelerance.csv")).unwrap();
    let reference: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(need("beam-pyema.json")).unwrap()).unwrap();
    let mut t = Test::new();
    t.write("beam.csv", csv);
    let d = t.cmd("fit beam.csv --order 12 --band 30:1000 -o wrong.json").success();
    let v = &d.json("wrong.json")["fit"]["verdict"];
    assert_ne!(v["grade"], "good", "{v}");
    assert_eq!(v["suggestion"]["relative_degree"], 0, "{v}");
    let d = t.cmd("fit beam.csv --order 12 --relative-degree 0 --band 30:1000 --plot -o beam.json").success();
    let m = d.json("beam.json");
    assert_eq!(m["fit"]["verdict"]["grade"], "good", "{}", m["fit"]["verdict"]);
    let mut modes: Vec<(f64, f64, f64)> = m["fit"]["modes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| (x["f_hz"].as_f64().unwrap(), x["zeta"].as_f64().unwrap(), x["f_hz_std"].as_f64().unwrap()))
        .collect();
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let f_ref: Vec<f64> = reference["f_hz"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let z_ref: Vec<f64> = reference["zeta"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(modes.len(), f_ref.len(), "{modes:?}");
    for ((f, z, sd), (fr, zr)) in modes.iter().zip(f_ref.iter().zip(&z_ref)) {
        // two estimators of one measurement: the frequencies within 0.02 Hz (a few of frfkit's
        // standard deviations), the damping within 25 %
        assert!((f - fr).abs() < 0.02_f64.max(4.0 * sd), "{f} Hz vs pyEMA {fr} Hz (std {sd})");
        assert!((z - zr).abs() < 0.25 * zr, "ζ {z} vs pyEMA {zr} at {f} Hz");
    }
    // the model written reads back as a model and as an FRF at the data's lines
    t.cmd("model bode beam.json --lines-of beam.csv -o back.json").success();
}
