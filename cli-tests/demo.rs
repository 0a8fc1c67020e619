//! `frfkit demo` runs on the embedded fixture data, and its data outputs are the committed
//! fixtures, byte for byte (the CI regression check on fixtures; regenerate with `just fixtures`).

use crate::support::{Test, repo};
use std::fs;
use std::path::PathBuf;

#[test]
fn demo_writes_everything_and_reproduces_the_fixtures_exactly() {
    let mut t = Test::new();
    t.cmd("demo --out d --json");
    let done = t.success();
    // --json lists every file the demo wrote (its steps' outputs too), ending with index.html
    let run: serde_json::Value = serde_json::from_slice(&done.out.stdout).unwrap();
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
            let name = entry.unwrap().file_name().to_string_lossy().into_owned();
            if name.ends_with(".svg") {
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
    ] {
        assert!(index.contains(key), "index.html lacks {key}");
    }
    let mut compared = 0;
    let fixtures = repo().join("fixtures");
    let mut stack: Vec<PathBuf> =
        ["second-order", "hydraulics", "variator"].map(|d| fixtures.join(d)).to_vec();
    while let Some(dir) = stack.pop() {
        for entry in fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let rel = p.strip_prefix(&fixtures).unwrap().to_path_buf();
            let fresh = fs::read(t.path("d").join(&rel))
                .unwrap_or_else(|_| panic!("demo did not write {}", rel.display()));
            assert!(
                fresh == fs::read(&p).unwrap(),
                "fixtures/{} differs from what the demo writes: run `just fixtures`",
                rel.display()
            );
            compared += 1;
        }
    }
    assert!(compared >= 30, "only {compared} fixture files compared");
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
