//! `frfkit decouple` on plants with a known exact decoupling, on the hydraulic fixtures, and on
//! bad input.

use crate::formats::{schema, valid};
use crate::support::{Test, nums};

/// A continuous model `P·diag(k1/(1 + s/w1), k2/(1 + s/w2))·Q` as model@1 JSON.
fn mixed_plant(p: [[f64; 2]; 2], q: [[f64; 2]; 2], (k1, f1, k2, f2): (f64, f64, f64, f64)) -> String {
    let (w1, w2) = (std::f64::consts::TAU * f1, std::f64::consts::TAU * f2);
    // ẋ = −w x + diag(k w) Q u, y = P x
    let b = [[k1 * w1 * q[0][0], k1 * w1 * q[0][1]], [k2 * w2 * q[1][0], k2 * w2 * q[1][1]]];
    format!(
        r#"{{"schema": "frfkit/model@1", "domain": "continuous", "inputs": ["u1", "u2"], "outputs": ["y1", "y2"],
           "state_space": {{"a": [[{}, 0], [0, {}]], "b": {b:?}, "c": {p:?}, "d": [[0, 0], [0, 0]]}}}}"#,
        -w1, -w2
    )
}

const LINES: &str = "0.1:0.1:2,3:10";

#[test]
fn optimal_decoupling_of_a_mixed_diagonal_plant_is_exact_and_chains_into_fit() {
    let (p, q) = ([[1.0, 0.6], [-0.8, 1.3]], [[0.9, -0.4], [0.5, 1.1]]);
    let mut t = Test::new();
    let ops = [(1.0, 2.0, 3.0, 5.0), (2.0, 1.0, 1.5, 8.0), (0.7, 4.0, 2.2, 3.0)];
    let mut files = Vec::new();
    for (k, op) in ops.iter().enumerate() {
        t.write(&format!("g{k}.json"), mixed_plant(p, q, *op));
        t.args(&["model", "bode", &format!("g{k}.json"), "--lines", LINES, "-o", &format!("op{k}.json")])
            .success();
        files.push(format!("op{k}.json"));
    }
    let d = t
        .args(&["decouple"])
        .args(&files.iter().map(String::as_str).collect::<Vec<_>>())
        .cmd("-o dec.json --plot --starts 4")
        .success();
    let dec = d.json("dec.json");
    valid(&schema("decoupling@1.json"), &dec, "decoupling");
    assert_eq!(dec["method"], "optimal");
    assert_eq!(dec["ranking"].as_array().unwrap().len(), 5);
    assert_eq!(dec["ranking"][0]["method"], "optimal");
    for f in dec["frfs"].as_array().unwrap() {
        assert!(nums(&f["mu_before"]).iter().all(|&m| m > 0.05), "coupled before");
        for m in nums(&f["mu_after"]) {
            assert!(m < 1e-6, "µ after decoupling {m}");
        }
    }
    let err = d.stderr();
    assert!(err.contains("optimal") && err.contains("align-eig") && err.contains("← written"), "{err}");
    for svg in ["dec-mu.svg", "dec-decoupled.svg"] {
        assert!(d.path_exists(svg), "{svg}");
    }
    // the decoupled FRF is diagonal: fitting it recovers the two first-order poles of op 0
    let g = d.json("dec-frfs/op0.json");
    valid(&schema("frf@1.json"), &g, "decoupled FRF");
    assert_eq!(g["inputs"], serde_json::json!(["u1_T", "u2_T"]));
    let d = t.cmd("fit dec-frfs/op0.json --order 2 -o fit.json").success();
    let mut poles: Vec<f64> = d.json("fit.json")["fit"]["poles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["f_hz"].as_f64().unwrap())
        .collect();
    poles.sort_by(f64::total_cmp);
    assert!((poles[0] - 2.0).abs() < 1e-5 && (poles[1] - 5.0).abs() < 1e-5, "{poles:?}");
}

#[test]
fn hydraulic_fixtures_are_ranked_and_compared_with_the_controller() {
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf.json", "est.json");
    t.fixture("hydraulics/true-frf.json", "true.json");
    t.fixture("hydraulics/controller.json", "pi.json");
    let d = t.cmd("decouple est.json true.json --controller pi.json --method optimal --ty identity -o pre.json --plot").success();
    let dec = d.json("pre.json");
    valid(&schema("decoupling@1.json"), &dec, "hydraulic decoupling");
    assert_eq!(dec["method"], "optimal-pre");
    assert_eq!(dec["ty"], serde_json::json!([[1.0, 0.0], [0.0, 1.0]]));
    let methods: Vec<&str> =
        dec["ranking"].as_array().unwrap().iter().map(|r| r["method"].as_str().unwrap()).collect();
    for m in ["optimal", "optimal-pre", "align-eig", "svd", "align-direct"] {
        assert!(methods.contains(&m), "{methods:?}");
    }
    // with T_y = I the two sensitivities are equal (eq. 5.8 with T_y = I)
    for e in dec["sensitivity"]["s11_relative_error"].as_array().unwrap() {
        assert!(nums(e).iter().all(|&v| v < 1e-12), "{e}");
    }
    // the optimal search beats ALIGN on its own objective, sup µ
    let sup = |m: &str| {
        dec["ranking"].as_array().unwrap().iter().find(|r| r["method"] == m).unwrap()["sup_mu"]
            .as_f64()
            .unwrap()
    };
    assert!(sup("optimal") <= sup("align-eig") && sup("optimal-pre") <= sup("align-direct"));
    assert!(d.path_exists("pre-sensitivity.svg"));
    // a W(ω) table: weights interpolated at the lines and written back
    t.write("w.csv", "f,w\n0.1,1\n1,1\n10,4\n");
    let d = t.cmd("decouple est.json --weight w.csv --band 0.5:5 -o weighted.json").success();
    let w = nums(&d.json("weighted.json")["weight"]);
    let f = nums(&d.json("weighted.json")["freq_hz"]);
    for (wi, fi) in w.iter().zip(&f) {
        let want = if *fi <= 1.0 { 1.0 } else { 1.0 + 3.0 * fi.log10().min(1.0) };
        assert!((wi - want).abs() < 1e-12, "{fi} Hz: {wi} vs {want}");
    }
    t.write("bad-w.csv", "f,w\n1,1\n0.5,2\n");
    t.cmd("decouple est.json --weight bad-w.csv -o x.json").fails(1, &["bad-w.csv", "row 2"], &["x.json"]);
    // align-eig at a chosen line
    let d = t.cmd("decouple est.json true.json --method align-eig --at-hz 5 -o eig.json").success();
    let r = &d.json("eig.json")["ranking"];
    let eig = r.as_array().unwrap().iter().find(|r| r["method"] == "align-eig").unwrap();
    assert_eq!(eig["at_hz"].as_f64(), Some(5.0));
}

#[test]
fn bad_plants_are_refused() {
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf.json", "est.json");
    t.fixture("second-order/estimated-frf.json", "siso.json");
    t.fixture("hydraulics/plant.json", "hyd.json");
    t.cmd("decouple siso.json -o d.json").fails(1, &["siso.json", "square plant"], &["d.json"]);
    t.cmd("model bode hyd.json --lines 1:5 -o other.json").success();
    t.cmd("decouple est.json other.json -o d.json").fails(
        1,
        &["other.json: its lines differ from est.json's"],
        &["d.json"],
    );
    let renamed = std::fs::read_to_string(t.path("est.json")).unwrap().replacen("\"up\"", "\"ux\"", 1);
    t.write("renamed.json", renamed);
    t.cmd("decouple est.json renamed.json -o d.json").fails(1, &["renamed.json: channels"], &["d.json"]);
    t.write(
        "zero.json",
        r#"{"schema": "frfkit/frf@1", "inputs": ["a", "b"], "outputs": ["x", "y"], "freq_hz": [1, 2],
            "re": [[[1, 0], [0.5, 0.5]], [[0.2, 0.1], [1, 1]]], "im": [[[0, 0], [0, 0]], [[0, 0], [0, 0]]]}"#,
    );
    t.cmd("decouple zero.json -o d.json").fails(1, &["zero.json", "G(1, 1) is zero at 2 Hz"], &["d.json"]);
    t.cmd("decouple est.json --at-hz 0.15 -o d.json").fails(
        2,
        &["0.15 Hz is not one of", "nearest", "(--at-hz)"],
        &["d.json"],
    );
    t.cmd("decouple est.json --method svd --ty identity -o d.json").fails(
        2,
        &["--ty identity is for --method optimal"],
        &["d.json"],
    );
}

#[test]
fn operating_point_folders_with_the_same_file_names_go_through_by_glob() {
    // the demo's layout: one folder per variator ratio, the same file names in each
    let mut t = Test::new();
    t.fixture("hydraulics/estimated-frf-identity.json", "hydraulics/estimated-frf-identity.json");
    for r in ["0.60", "2.10"] {
        t.fixture(
            &format!("hydraulics/r{r}/estimated-frf-identity.json"),
            &format!("hydraulics/r{r}/estimated-frf-identity.json"),
        );
    }
    t.fixture("hydraulics/controller-slc.json", "slc.json");
    let frfs = "hydraulics/estimated-frf-identity.json hydraulics/r*/estimated-frf-identity.json";
    let d = t.cmd(&format!("decouple {frfs} --method align-eig -o dec.json")).success();
    for name in
        ["hydraulics-estimated-frf-identity", "r0.60-estimated-frf-identity", "r2.10-estimated-frf-identity"]
    {
        assert!(d.path_exists(&format!("dec-frfs/{name}.json")), "{name}");
    }
    let d = t
        .cmd(&format!("loopshape {frfs} --controller slc.json --closed-loop-frfs -o ls.json --plot"))
        .success();
    for name in
        ["hydraulics-estimated-frf-identity", "r0.60-estimated-frf-identity", "r2.10-estimated-frf-identity"]
    {
        for tag in ["S", "T", "KS", "SG"] {
            assert!(d.path_exists(&format!("ls-cl/{name}-{tag}.json")), "{name}-{tag}");
        }
    }
    // the plots' legends tell the operating points apart
    let svg = std::fs::read_to_string(d.dir.join("ls-loop1.svg")).unwrap();
    assert!(
        svg.contains("r0.60/estimated-frf-identity.json")
            && svg.contains("r2.10/estimated-frf-identity.json")
    );
    // the same file given twice is still refused: nothing tells the two apart
    t.cmd("decouple hydraulics/estimated-frf-identity.json hydraulics/estimated-frf-identity.json -o twice.json")
        .fails(2, &["would collide"], &["twice.json"]);
}
