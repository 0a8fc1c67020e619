//! Every file frfkit writes (and every fixture) validates against its JSON Schema in
//! `docs/schema/`, so the documented contract and the code cannot drift apart.

use crate::support::{Test, repo};
use serde_json::Value;

pub fn schema(name: &str) -> jsonschema::Validator {
    let text = std::fs::read_to_string(repo().join("docs/schema").join(name)).expect("schema file");
    let v: Value = serde_json::from_str(&text).expect("schema is JSON");
    jsonschema::validator_for(&v).expect("schema compiles")
}

#[track_caller]
pub fn valid(schema: &jsonschema::Validator, doc: &Value, what: &str) {
    let errors: Vec<String> =
        schema.iter_errors(doc).map(|e| format!("{} at {}", e, e.instance_path)).collect();
    assert!(errors.is_empty(), "{what}: {errors:#?}");
}

#[test]
fn outputs_and_fixtures_match_their_schemas() {
    let signal = schema("signal@1.json");
    let frf = schema("frf@1.json");
    let model = schema("model@1.json");
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "g.json");
    for args in [
        vec![
            "design-signal",
            "--fs",
            "50",
            "--period-s",
            "10",
            "--periods",
            "2",
            "--lines",
            "0.1:0.1:2",
            "--line-set",
            "random-odd",
            "--crest-iterations",
            "5",
            "-o",
            "a",
        ],
        vec!["design-signal", "--kind", "prbs", "--fs", "50", "--order", "6", "--band", "0:10", "-o", "b"],
        vec![
            "design-signal",
            "--kind",
            "swept-sine",
            "--fs",
            "50",
            "--period-s",
            "10",
            "--band",
            "0.2:10",
            "-o",
            "c",
        ],
        vec![
            "design-signal",
            "--kind",
            "prms",
            "--fs",
            "50",
            "--period-samples",
            "500",
            "--clock-samples",
            "5",
            "-o",
            "d",
        ],
        vec![
            "design-signal",
            "--fs",
            "50",
            "--period-s",
            "10",
            "--lines",
            "0.1:0.1:2",
            "--channels",
            "2",
            "--zipper",
            "-o",
            "e",
        ],
    ] {
        let stem = args[args.len() - 1];
        let d = t.args(&args).success();
        valid(&signal, &d.json(&format!("{stem}.json")), stem);
    }
    let d = t
        .cmd("simulate --plant g.json --reference a.csv --signal a.json -o x.csv --true-frf g-true.json")
        .success();
    valid(&frf, &d.json("g-true.json"), "true FRF");
    let d = t
        .cmd("estimate-frf x.csv --signal a.json --inputs u --outputs y --transient-periods 0 --op speed=3 -o est.json")
        .success();
    valid(&frf, &d.json("est.json"), "estimated FRF");
    let d = t
        .cmd("estimate-frf x.csv --signal a.json --inputs u --outputs y --transient-periods 0 --report rep.json --convergence conv -o est2.json")
        .success();
    valid(&schema("estimate-report@1.json"), &d.json("rep.json"), "report");
    valid(&schema("convergence@1.json"), &d.json("conv.json"), "convergence");
    let d = t
        .cmd("estimate-frf x.csv --method lpm --inputs u --outputs y --band 0.5:5 --lpm-out lpm.json -o est3.json")
        .success();
    valid(&schema("lpm@1.json"), &d.json("lpm.json"), "lpm side output");
    valid(&frf, &d.json("est3.json"), "LPM FRF");
    for rel in [
        "second-order/plant.json",
        "second-order/fitted-model.json",
        "second-order/realized-model.json",
        "hydraulics/plant.json",
        "hydraulics/controller.json",
        "hydraulics/fitted-model.json",
    ] {
        let v: Value =
            serde_json::from_str(&std::fs::read_to_string(repo().join("fixtures").join(rel)).unwrap())
                .unwrap();
        valid(&model, &v, rel);
    }
    for rel in
        ["second-order/signal.json", "hydraulics/signal-identity.json", "hydraulics/signal-hadamard.json"]
    {
        let v: Value =
            serde_json::from_str(&std::fs::read_to_string(repo().join("fixtures").join(rel)).unwrap())
                .unwrap();
        valid(&signal, &v, rel);
    }
    let v: Value = serde_json::from_str(
        &std::fs::read_to_string(repo().join("fixtures/hydraulics/decoupling.json")).unwrap(),
    )
    .unwrap();
    valid(&schema("decoupling@1.json"), &v, "hydraulics/decoupling.json");
    for (rel, name) in [
        ("hydraulics/loopshape.json", "loopshape@1.json"),
        ("hydraulics/loopshape-tuned.json", "loopshape@1.json"),
        ("hydraulics/loopshape-hinf.json", "loopshape@1.json"),
        ("hydraulics/controller-slc.json", "controller@1.json"),
        ("hydraulics/controller-slc-1khz.json", "discrete-controller@2.json"),
        ("variator/params.json", "variator-params@1.json"),
        ("variator/kappa-true.json", "kappa@1.json"),
        ("hydraulics/uncertainty.json", "uncertainty@1.json"),
        ("hydraulics/robust-check.json", "robust-check@1.json"),
        ("variator/variator.json", "variator@1.json"),
        ("variator/signal.json", "signal@1.json"),
    ] {
        let v: Value =
            serde_json::from_str(&std::fs::read_to_string(repo().join("fixtures").join(rel)).unwrap())
                .unwrap();
        valid(&schema(name), &v, rel);
    }
    for rel in ["second-order/true-frf.json", "hydraulics/true-frf.json", "variator/frf-rs1.0.json"] {
        let v: Value =
            serde_json::from_str(&std::fs::read_to_string(repo().join("fixtures").join(rel)).unwrap())
                .unwrap();
        valid(&frf, &v, rel);
    }
}

#[test]
fn schemas_reject_what_the_reader_rejects() {
    let frf = schema("frf@1.json");
    let bad: Value = serde_json::json!({"schema": "frfkit/frf@1", "inputs": ["u"], "outputs": ["y"], "freq_hz": [1.0], "re": [[[1.0]]]});
    assert!(!frf.is_valid(&bad), "missing 'im'");
    let model = schema("model@1.json");
    let neither: Value = serde_json::json!({"schema": "frfkit/model@1", "domain": "continuous"});
    assert!(!model.is_valid(&neither), "neither state_space nor transfer_function");
    let both: Value = serde_json::json!({"schema": "frfkit/model@1", "domain": "continuous",
        "state_space": {"a": [], "b": [], "c": [[]], "d": [[1.0]]},
        "transfer_function": {"num": [1.0], "den": [1.0]}});
    assert!(model.is_valid(&both), "both representations of one model");
    let mut unknown = both.clone();
    unknown["fit"] = serde_json::json!({"method": "sk+lm"});
    assert!(!model.is_valid(&unknown), "an incomplete fit block");
    // fields out of range (issue 19): the schemas refuse what the readers refuse
    let good: Value = serde_json::json!({"schema": "frfkit/frf@1", "inputs": ["u"], "outputs": ["y"],
        "freq_hz": [1.0], "re": [[[1.0]]], "im": [[[0.0]]], "coherence": [[[0.5]]], "dof": 4.0});
    assert!(frf.is_valid(&good), "a valid FRF");
    for (field, v) in [
        ("dof", serde_json::json!(-3.0)),
        ("dof", serde_json::json!(0.0)),
        ("coherence", serde_json::json!([[[2.0]]])),
    ] {
        let mut b = good.clone();
        b[field] = v.clone();
        assert!(!frf.is_valid(&b), "{field} = {v}");
    }
    let empty: Value = serde_json::json!({"schema": "frfkit/model@1", "domain": "continuous",
        "transfer_function": {"num": [], "den": [1.0]}});
    assert!(!model.is_valid(&empty), "an empty numerator");
}
