//! `frfkit demo` runs on the embedded fixture data, its data outputs are the committed fixtures
//! within 1e-9 relative (the CI regression check on fixtures; regenerate with `just fixtures`),
//! and two runs write identical bytes.

use crate::support::{Test, repo};
use frfkit::compare::{Tolerances, compare};
use std::fs;
use std::path::{Path, PathBuf};

#[test]
fn demo_writes_everything_reproduces_the_fixtures_and_is_byte_identical_between_runs() {
    let mut t = Test::new();
    t.cmd("demo --out d --json");
    let done = t.success();
    // --json lists every file the demo wrote (its steps' outputs too), ending with index.html
    let run: serde_json::Value = serde_json::from_slice(&done.out.stdout).unwrap();
    crate::values::check_demo(&run["values"]);
    let outputs = run["outputs"].as_array().unwrap();
    assert!(outputs.len() > 150, "{} outputs", outputs.len());
    assert!(outputs.last().unwrap().as_str().unwrap().ends_with("d/index.html"), "{outputs:?}");
    assert!(outputs.iter().all(|p| std::path::Path::new(p.as_str().unwrap()).exists()));
    let err = done.stderr();
    assert!(
        err.contains("outputs in") && err.contains("second-order") && err.contains("hydraulics"),
        "{err}"
    );
    for svg in [
        "signals/schroeder.svg",
        "signals/prbs.svg",
        "second-order/experiment.svg",
        "second-order/true-frf.svg",
        "hydraulics/closed-loop-hadamard-d2.svg",
        "variator/variator-kappa.svg",
        "variator/variator-rs1.00.svg",
    ] {
        assert!(t.path("d").join(svg).exists(), "{svg}");
    }
    // index.html shows every plot and the key numbers
    let index = fs::read_to_string(t.path("d").join("index.html")).unwrap();
    let mut svgs = 0;
    for dir in ["signals", "second-order", "hydraulics", "variator"] {
        for entry in fs::read_dir(t.path("d").join(dir)).unwrap() {
            let entry = entry.unwrap();
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.ends_with(".svg") {
                // plots are for people: small enough to open (issue 17: under 1 MB each)
                let size = entry.metadata().unwrap().len();
                assert!(size < 1_000_000, "{dir}/{name} is {size} bytes");
                assert!(
                    index.contains(&format!("<img src=\"{dir}/{name}\"")),
                    "index.html lacks {dir}/{name}"
                );
                svgs += 1;
            }
        }
    }
    assert!(svgs >= 50, "{svgs} plots");
    assert!(!index.contains("</code> — </figcaption>"), "a plot without a caption");
    for key in [
        "SLC margins",
        "after the eq. 5.15 gain tuning",
        "Decoupling ranking",
        "σ_CMM",
        "Shafai: one c<sub>r</sub>",
        "SLC vs H∞",
        "<img src=\"hydraulics/loopshape-hinf-compare-t.svg\"",
        "controller-hinf-1khz.c",
    ] {
        assert!(index.contains(key), "index.html lacks {key}");
    }
    // §5.4: both MIMO controllers stabilise the fitted model, and the exported H∞ controller's C
    // code is its state space (the SLC one is a fixture, compared token by token below)
    let ls: serde_json::Value =
        serde_json::from_slice(&fs::read(t.path("d").join("hydraulics/loopshape-hinf.json")).unwrap())
            .unwrap();
    assert_eq!(ls["compared"][0]["controller"], "hydraulics/controller-slc.json");
    for r in [&ls["time_domain"]["max_pole_abs"], &ls["compared"][0]["max_pole_abs"]] {
        assert!(r.as_f64().unwrap() < 1.0, "{r}");
    }
    // (the C name is the sanitised file stem; the source includes the header by its file name)
    for (f, to) in [
        ("controller-hinf-1khz.json", "controller-hinf-1khz.json"),
        ("controller-hinf-1khz.c", "controller_hinf_1khz.c"),
        ("controller-hinf-1khz.h", "controller_hinf_1khz.h"),
        ("controller-hinf-1khz.h", "controller-hinf-1khz.h"),
    ] {
        fs::copy(t.path("d").join("hydraulics").join(f), t.path(to)).unwrap();
    }
    let kx: serde_json::Value =
        serde_json::from_slice(&fs::read(t.path("controller-hinf-1khz.json")).unwrap()).unwrap();
    crate::support::c_controller_matches_its_state_space(
        &mut t,
        "controller_hinf_1khz",
        &kx,
        1500,
        "demo H∞",
    );
    // the committed fixtures, within 1e-9 relative (see `tolerance_of`): the regression check holds
    // on another machine (another libm), while the byte comparison of two runs below is the
    // determinism test
    let fixtures = repo().join("fixtures");
    let mut compared = 0;
    for p in files_under(&["second-order", "hydraulics", "variator"].map(|d| fixtures.join(d))) {
        let rel = p.strip_prefix(&fixtures).unwrap().to_path_buf();
        let fresh = t.path("d").join(&rel);
        assert!(fresh.exists(), "demo did not write {}", rel.display());
        if let Err(e) = agree(&p, &fresh) {
            panic!("fixtures/{}: {e}; if the change is intended, run `just fixtures`", rel.display());
        }
        compared += 1;
    }
    assert!(compared >= 30, "only {compared} fixture files compared");
    // same inputs, same bytes: a second run writes every file identically
    t.cmd("demo --out d2 -q").success();
    let first = files_under(&[t.path("d")]);
    let second = files_under(&[t.path("d2")]);
    assert_eq!(first.len(), second.len());
    for (a, b) in first.iter().zip(&second) {
        assert_eq!(a.strip_prefix(t.path("d")).unwrap(), b.strip_prefix(t.path("d2")).unwrap());
        assert!(fs::read(a).unwrap() == fs::read(b).unwrap(), "{} differs between two runs", a.display());
    }
    // §4.7 at three ratios: the plants at 0.60 and 2.10 are the nominal one with a static
    // output-multiplicative perturbation (I + D), so the radius of the fitted nominal against all
    // six estimates is σ̄ of the larger D (2.10) up to noise and fit error, and no line's radius
    // may fall below it by more than the noise
    let sigma_max = |d: [[f64; 2]; 2]| {
        let f2: f64 = d.iter().flatten().map(|x| x * x).sum();
        let det = d[0][0] * d[1][1] - d[0][1] * d[1][0];
        ((f2 + (f2 * f2 - 4.0 * det * det).sqrt()) / 2.0).sqrt()
    };
    let truth = sigma_max([[0.25, -0.10], [0.08, -0.20]]).max(sigma_max([[-0.15, 0.05], [0.03, 0.10]]));
    let u: serde_json::Value =
        serde_json::from_slice(&fs::read(t.path("d").join("hydraulics/uncertainty.json")).unwrap()).unwrap();
    let mut radius = crate::support::nums(&u["radius"]);
    assert!(radius.iter().all(|&r| r > 0.9 * truth), "radius {radius:?} below σ̄(D) = {truth}");
    radius.sort_by(f64::total_cmp);
    let median = radius[radius.len() / 2];
    assert!((median / truth - 1.0).abs() < 0.1, "median radius {median} vs σ̄(D) = {truth}");
    let worst = crate::support::nums(&u["worst_frf"]);
    let at_high = worst.iter().filter(|&&k| k == 4.0 || k == 5.0).count();
    assert!(
        at_high * 10 >= worst.len() * 8,
        "the r_s = 2.10 estimates are the worst at most lines: {worst:?}"
    );
}

/// Every file below `roots`, sorted.
fn files_under(roots: &[PathBuf]) -> Vec<PathBuf> {
    let mut stack = roots.to_vec();
    let mut files = Vec::new();
    while let Some(dir) = stack.pop() {
        for entry in fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() { stack.push(p) } else { files.push(p) }
        }
    }
    files.sort();
    files
}

/// Relative tolerance of the fixture comparison, and the absolute floor for values that are
/// zero up to rounding.
const RTOL: f64 = 1e-9;
const ATOL: f64 = 1e-12;

/// The relative and absolute tolerance of one fixture. Measured: drawing the demo's noise with
/// another libm (the pure-Rust `libm` crate instead of glibc: 10 % of the normals change in the
/// last bit) moves every output by less than 1e-10 relative, except the uncertainty model (1e-9:
/// its weight is a fit to the radii) and the optimal decoupling (1e-4: Nelder–Mead stops on a
/// criterion that is flat to 1e-6 at its minimum). Those two get ten times their measured
/// spread. The H∞ analysis: perturbing the fitted model by one ulp (five random perturbations)
/// moves the central controller's analysis by up to 5e-9 relative and the near-zero
/// interactions of its step responses on that model (≈ 8e-7) by up to 9e-11; it gets 20× and
/// 10× that. (The H∞ controller's state space itself is no fixture: its entries move by 1e-3
/// relative under the same perturbation — the realisation, not the transfer function.)
fn tolerance_of(rel: &Path) -> (f64, f64) {
    match rel.file_name().and_then(|n| n.to_str()) {
        Some("decoupling.json") => (1e-3, ATOL),
        Some("uncertainty.json") => (1e-8, ATOL),
        Some("loopshape-hinf.json") => (1e-7, 1e-9),
        _ => (RTOL, ATOL),
    }
}

/// `fixture` and `fresh` agree: JSON documents through `frfkit compare`'s rules, text (CSV,
/// gzip-compressed or not, and the generated C) token by token with numbers within tolerance.
fn agree(fixture: &Path, fresh: &Path) -> Result<(), String> {
    let name = fixture.to_string_lossy();
    let (rtol, atol) = tolerance_of(fixture);
    if name.ends_with(".json") {
        let read = |p: &Path| serde_json::from_slice::<serde_json::Value>(&fs::read(p).unwrap()).unwrap();
        let tol = Tolerances { rtol, atol, mag_db: None, phase_deg: None };
        let report = compare(&read(fixture), &read(fresh), &tol).map_err(|e| e.to_string())?;
        return match report.differences.first() {
            None if report.compared > 0 => Ok(()),
            None => Err("no number compared".into()),
            Some(d) => Err(format!(
                "{} differences, worst at {}: {} vs {}",
                report.differences.len(),
                d.path,
                d.a,
                d.b
            )),
        };
    }
    let text = |p: &Path| {
        let raw = fs::read(p).unwrap();
        if name.ends_with(".gz") {
            let mut s = String::new();
            std::io::Read::read_to_string(&mut flate2::read::GzDecoder::new(&raw[..]), &mut s).unwrap();
            s
        } else {
            String::from_utf8(raw).unwrap()
        }
    };
    let (a, b) = (text(fixture), text(fresh));
    let (ta, tb) = (tokens(&a), tokens(&b));
    if ta.len() != tb.len() {
        return Err(format!("{} tokens vs {}", ta.len(), tb.len()));
    }
    let mut numbers = 0;
    for (x, y) in ta.iter().zip(&tb) {
        match (x.parse::<f64>(), y.parse::<f64>()) {
            (Ok(u), Ok(v)) => {
                numbers += 1;
                if (u - v).abs() > atol + rtol * u.abs().max(v.abs()) {
                    return Err(format!("{x} vs {y}"));
                }
            }
            _ if x == y => {}
            _ => return Err(format!("'{x}' vs '{y}'")),
        }
    }
    if numbers == 0 { Err("no number compared".into()) } else { Ok(()) }
}

/// Runs of characters that can make up a number or a name, and every other character alone.
fn tokens(s: &str) -> Vec<&str> {
    let word = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '+' | '-' | '_');
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in s.char_indices() {
        match (word(c), start) {
            (true, None) => start = Some(i),
            (false, Some(st)) => {
                out.push(&s[st..i]);
                start = None;
            }
            _ => {}
        }
        if !word(c) && !c.is_whitespace() {
            out.push(&s[i..i + c.len_utf8()]);
        }
    }
    if let Some(st) = start {
        out.push(&s[st..]);
    }
    out
}

#[test]
fn the_fixture_comparison_finds_a_relative_change_of_1e_8_and_passes_1e_16() {
    let dir = tempfile::tempdir().unwrap();
    let fixture = repo().join("fixtures/hydraulics/controller-slc-1khz.c");
    let changed = dir.path().join("controller-slc-1khz.c");
    let text = fs::read_to_string(&fixture).unwrap();
    assert!(agree(&fixture, &fixture).is_ok());
    fs::write(&changed, text.replacen("5.5988969327105054e-1", "5.5988969627105054e-1", 1)).unwrap();
    let e = agree(&fixture, &changed).unwrap_err();
    assert!(e.contains("5.5988969327105054e-1 vs 5.5988969627105054e-1"), "{e}");
    fs::write(&changed, text.replacen("5.5988969327105054e-1", "5.5988969327105055e-1", 1)).unwrap();
    assert!(agree(&fixture, &changed).is_ok(), "a change in the 17th digit is within tolerance");
    fs::write(&changed, text.replacen("reset", "rest", 1)).unwrap();
    assert!(agree(&fixture, &changed).is_err());
    let json = repo().join("fixtures/second-order/fitted-model.json");
    let doc = fs::read_to_string(&json).unwrap();
    let changed = dir.path().join("fitted-model.json");
    let cost = "\"cost\": 29.051376053893684";
    assert!(doc.contains(cost));
    fs::write(&changed, doc.replacen(cost, "\"cost\": 29.051376353893684", 1)).unwrap();
    assert!(agree(&json, &changed).unwrap_err().contains("cost"));
}

#[test]
fn help_lists_only_subcommands_that_exist() {
    let mut t = Test::new();
    t.cmd("--help");
    let d = t.success();
    let out = String::from_utf8_lossy(&d.out.stdout).into_owned();
    for c in [
        "design-signal",
        "simulate",
        "estimate-frf",
        "fit",
        "realize",
        "model",
        "decouple",
        "loopshape",
        "uncertainty",
        "variator-fit",
        "compare",
        "convert",
        "batch",
        "demo",
        "Exit codes",
    ] {
        assert!(out.contains(c), "{out}");
    }
}

#[test]
fn docs_cli_md_covers_every_option_of_every_subcommand() {
    let doc = fs::read_to_string(repo().join("docs/cli.md")).unwrap();
    for sub in [
        "design-signal",
        "simulate",
        "estimate-frf",
        "fit",
        "realize",
        "model bode",
        "model discretize",
        "model d2c",
        "model step",
        "decouple",
        "loopshape",
        "loopshape export",
        "uncertainty",
        "uncertainty check",
        "variator-fit",
        "compare",
        "batch",
        "completions",
        "man",
        "demo",
    ] {
        assert!(doc.contains(&format!("## `frfkit {sub}`")), "docs/cli.md lacks a section for {sub}");
        let mut t = Test::new();
        let d = t.cmd(sub).args(&["--help"]).success();
        let help = String::from_utf8_lossy(&d.out.stdout).into_owned();
        for flag in help.split_whitespace().filter(|w| w.starts_with("--") && w.len() > 2) {
            let end = flag[2..]
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '-'))
                .map_or(flag.len(), |i| i + 2);
            let flag = flag[..end].trim_end_matches('-');
            if flag == "--help" || flag == "--version" {
                continue;
            }
            assert!(doc.contains(&format!("`{flag}")), "docs/cli.md does not document {sub} {flag}");
        }
    }
}

#[test]
fn argument_errors_are_one_line_with_exit_code_2() {
    let mut t = Test::new();
    t.cmd("design-signal --period-s 1 --lines 1 -o s").fails(
        2,
        &["the following required arguments were not provided: --fs <HZ>", "(see --help)"],
        &["s.json"],
    );
    t.cmd("estimate-frf x.csv --outputs y --method nope -o g.json").fails(
        2,
        &["invalid value 'nope' for '--method"],
        &["g.json"],
    );
}
