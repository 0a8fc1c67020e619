//! The `--json` summary's `values` are a documented contract: every key a stage writes is listed
//! for that stage in docs/cli.md ("Values (`--json`)"), and every stage writes some. The demo
//! (cli-tests/demo.rs) checks its steps through [`check_demo`]; this module runs the stages the
//! demo does not.

use crate::support::{Test, repo};
use std::collections::BTreeMap;

/// The documented key patterns per stage (`{X}` matches one or more characters).
fn documented() -> BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string(repo().join("docs/cli.md")).unwrap();
    let start = text.find("### Values (`--json`)").expect("docs/cli.md has the values section");
    let mut rows: Vec<(Vec<String>, Vec<String>)> = Vec::new();
    for line in text[start..].lines().skip(1).skip_while(|l| !l.starts_with("| stage")).skip(2) {
        if !line.starts_with('|') {
            break;
        }
        let cells: Vec<&str> = line.split(" | ").collect();
        let ticks =
            |s: &str| -> Vec<String> { s.split('`').skip(1).step_by(2).map(str::to_string).collect() };
        rows.push((ticks(cells[0]), ticks(cells[1])));
    }
    let mut map: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for (stages, keys) in &rows {
        for s in stages {
            map.entry(s.clone()).or_default().extend(keys.iter().cloned());
        }
    }
    // a row may include another stage's keys by naming it (`loopshape` → `uncertainty check`)
    let names: Vec<String> = map.keys().cloned().collect();
    for n in &names {
        let included: Vec<String> = map[n].iter().filter(|k| names.contains(k) && *k != n).cloned().collect();
        for i in included {
            let more = map[&i].clone();
            map.get_mut(n).unwrap().extend(more);
        }
    }
    assert!(map.len() >= 15, "{map:?}");
    map
}

/// `key` matches `pattern`, where each `{X}` stands for one or more characters.
fn matches(pattern: &str, key: &str) -> bool {
    let mut parts = pattern.split('{').map(|p| p.split_once('}').map_or(p, |(_, rest)| rest));
    let first = parts.next().unwrap_or("");
    let Some(mut rest) = key.strip_prefix(first) else { return false };
    let tail: Vec<&str> = parts.collect();
    if tail.is_empty() {
        return rest.is_empty();
    }
    for (i, lit) in tail.iter().enumerate() {
        let last = i + 1 == tail.len();
        // a placeholder takes at least one character, then the literal follows
        let found = if last {
            (rest.len() > lit.len() && rest.ends_with(lit)).then(|| rest.len() - lit.len())
        } else {
            rest.get(1..).and_then(|r| r.find(lit)).map(|p| p + 1)
        };
        match found {
            Some(p) => rest = &rest[p + lit.len()..],
            None => return false,
        }
    }
    rest.is_empty()
}

/// Every key of `values` is documented for `stage`, and there is at least one.
pub fn check(stage: &str, values: &serde_json::Value) {
    let docs = documented();
    let patterns = docs.get(stage).unwrap_or_else(|| panic!("docs/cli.md lists no values for `{stage}`"));
    let values = values.as_object().unwrap_or_else(|| panic!("{stage}: values is not an object"));
    assert!(!values.is_empty(), "{stage} records no values");
    for (k, v) in values {
        assert!(patterns.iter().any(|p| matches(p, k)), "{stage}: value `{k}` is not in docs/cli.md");
        assert!(!v.is_null(), "{stage}: {k} is null");
    }
}

/// The demo's `values`: one object per step (`"NN stage"`); each checked with [`check`], and
/// every stage the demo runs is among them.
pub fn check_demo(values: &serde_json::Value) {
    let mut seen = std::collections::BTreeSet::new();
    for (step, v) in values.as_object().unwrap() {
        let (_, stage) = step.split_once(' ').unwrap_or_else(|| panic!("demo value key {step}"));
        check(stage, v);
        seen.insert(stage.to_string());
    }
    for s in [
        "design-signal",
        "simulate",
        "estimate-frf",
        "fit",
        "realize",
        "model step",
        "model d2c",
        "decouple",
        "loopshape",
        "loopshape export",
        "uncertainty",
        "uncertainty check",
        "hinf",
        "variator-fit",
    ] {
        assert!(seen.contains(s), "the demo's values have no {s} step: {seen:?}");
    }
}

#[test]
fn the_pattern_matcher_takes_placeholders_and_literals() {
    assert!(matches("loop{N}.gm_db", "loop1.gm_db"));
    assert!(matches("tuned_loop{N}.gm_db", "tuned_loop12.gm_db"));
    assert!(!matches("loop{N}.gm_db", "loop.gm_db"));
    assert!(!matches("loop{N}.gm_db", "loop1.gm_dbx"));
    assert!(matches("distortion.{FILE}.{CH}", "distortion.a.b.csv.y"));
    assert!(!matches("gamma", "gamma_lower"));
    assert!(matches("sigma_cmm.rs={RS}", "sigma_cmm.rs=0.6"));
}

fn run_json(t: &mut Test, line: &str) -> serde_json::Value {
    let d = t.cmd(&format!("--json {line}")).success();
    let run: serde_json::Value = serde_json::from_slice(&d.out.stdout).unwrap();
    run["values"].clone()
}

#[test]
fn the_stages_the_demo_does_not_run_record_documented_values() {
    let mut t = Test::new();
    t.fixture("second-order/plant.json", "plant.json");
    t.fixture("second-order/estimated-frf.json", "g.json");
    t.fixture("second-order/fitted-model.json", "m.json");
    let v = run_json(&mut t, "model bode m.json --lines-of g.json -o b.json");
    check("model bode", &v);
    assert_eq!(v["lines"], t.json("g.json")["freq_hz"].as_array().unwrap().len());
    let v = run_json(&mut t, "model discretize plant.json --fs 50 -o d.json");
    check("model discretize", &v);
    // G(s) = 1/(s² + 5s + 100): poles −2.5 ± j9.68, so e^{−2.5/50} = 0.951229… in magnitude
    let p = v["max_pole_abs"].as_f64().unwrap();
    assert!((p - (-2.5f64 / 50.0).exp()).abs() < 1e-12, "{p}");
    assert_eq!((v["states"].as_u64(), v["stable"].as_bool()), (Some(2), Some(true)));
    let v = run_json(&mut t, "model d2c d.json -o c.json");
    assert!((v["max_pole_re"].as_f64().unwrap() + 2.5).abs() < 1e-9, "{v}");
    let v = run_json(&mut t, "convert g.json -o g.txt");
    check("convert", &v);
    let v = run_json(&mut t, "compare g.json g.json");
    check("compare", &v);
    assert_eq!(v["differences"], 0);
    let v = run_json(&mut t, "batch g.json -- model bode m.json --lines-of {} -o {name}.bode.json");
    check("batch", &v);
    assert_eq!((v["jobs"].as_u64(), v["failed"].as_u64()), (Some(1), Some(0)));
}
