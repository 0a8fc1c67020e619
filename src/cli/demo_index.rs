//! The demo's `index.html`: every plot with a one-line caption (the step that drew it) and the
//! key numbers read back from the results (margins, µ ranking, γ and robust stability, the
//! controllers side by side, σ_CMM table).

use serde_json::Value;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// Every `.svg` below `root`, relative to it, sorted.
pub fn svgs(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else { continue };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "svg") {
                out.push(p.strip_prefix(root).unwrap_or(&p).to_path_buf());
            }
        }
    }
    out.sort();
    out
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn read(root: &Path, rel: &str) -> Option<Value> {
    serde_json::from_slice(&std::fs::read(root.join(rel)).ok()?).ok()
}

fn num(v: Option<&Value>, digits: usize) -> String {
    v.and_then(Value::as_f64).map_or("–".into(), |x| format!("{x:.digits$}"))
}

fn sci(v: Option<&Value>) -> String {
    v.and_then(Value::as_f64).map_or("–".into(), |x| format!("{x:.4e}"))
}

fn margins(root: &Path, rel: &str, loops: &str, title: &str, out: &mut String) {
    let Some(v) = read(root, rel) else { return };
    let _ = writeln!(
        out,
        "<h3>{title}: <code>{}</code></h3>\n<table><tr><th>loop</th><th>controller</th><th>PM [°] (worst)</th><th>at [Hz]</th><th>‖S‖∞ [dB]</th><th>‖T‖∞ [dB]</th><th>delay margin [s]</th><th>disk α</th></tr>",
        esc(rel)
    );
    for l in v.pointer(loops).and_then(Value::as_array).into_iter().flatten() {
        let w = &l["worst"];
        let first = &l["per_frf"][0];
        let _ = writeln!(
            out,
            "<tr><td>{}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            l["index"],
            esc(l["controller"].as_str().unwrap_or("")),
            num(w.pointer("/phase_margin/value/phase_margin_deg"), 1),
            num(w.pointer("/phase_margin/value/f_hz"), 2),
            num(w.pointer("/ms/value/db"), 2),
            num(w.pointer("/mt/value/db"), 2),
            num(first.get("delay_margin_s"), 4),
            num(first.pointer("/disk/alpha"), 3),
        );
    }
    out.push_str("</table>\n");
}

/// §5.4: the controllers of a `--compare` analysis side by side — the comparison table, the H∞
/// design's γ, the overlaid |T_ij| (Figure 5.11) and step (Figure 5.13) figures, the C sources.
fn comparison(root: &Path, rel: &str, hinf: &str, out: &mut String) {
    use frfkit::io::envelope::Envelope;
    use frfkit::loopshape::file::LoopshapeFile;
    let Ok(Envelope { body: f, .. }) = Envelope::<LoopshapeFile>::read(&root.join(rel)) else { return };
    if f.compared.is_empty() {
        return;
    }
    let (names, rows) = f.comparison();
    let _ = writeln!(
        out,
        "<h3>SLC vs H∞ (§5.3–5.4): <code>{}</code></h3>\n<p>Every controller analysed on the same {} measured FRFs (three ratios), the fitted model and the uncertainty model.",
        esc(rel),
        f.frfs.len()
    );
    if let Some(d) = read(root, hinf).and_then(|v| v["description"].as_str().map(str::to_string)) {
        let _ = write!(out, " <code>{}</code>: {}.", esc(hinf), esc(&d));
    }
    out.push_str("</p>\n<table><tr><th></th>");
    for n in &names {
        let _ = write!(out, "<th><code>{}</code></th>", esc(n));
    }
    out.push_str("</tr>\n");
    for (label, cells) in &rows {
        let _ = write!(out, "<tr><td style=\"text-align:left\">{}</td>", esc(label));
        for c in cells {
            let _ = write!(out, "<td>{}</td>", esc(c));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n<div style=\"display:flex;gap:1em\">");
    let stem = rel.trim_end_matches(".json");
    for (fig, what) in [
        ("-compare-t.svg", "|T_ij| on the fitted model (Figure 5.11)"),
        ("-step.svg", "steps on the fitted model (Figure 5.13)"),
    ] {
        let src = format!("{stem}{fig}");
        if root.join(&src).exists() {
            let _ = write!(
                out,
                "<figure style=\"flex:1\"><img src=\"{0}\" alt=\"{0}\"><figcaption>{1}</figcaption></figure>",
                esc(&src),
                esc(what)
            );
        }
    }
    out.push_str("</div>\n<p>C sources for the real-time target:");
    for c in ["hydraulics/controller-slc-1khz.c", "hydraulics/controller-hinf-1khz.c"] {
        if root.join(c).exists() {
            let _ = write!(out, " <a href=\"{0}\"><code>{0}</code></a>", esc(c));
        }
    }
    out.push_str("</p>\n");
}

fn ranking(root: &Path, rel: &str, out: &mut String) {
    let Some(v) = read(root, rel) else { return };
    let _ = writeln!(
        out,
        "<h3>Decoupling ranking (eq. 5.9): <code>{}</code></h3>\n<table><tr><th>method</th><th>criterion</th><th>sup µ</th><th>sup one-way</th></tr>",
        esc(rel)
    );
    for r in v["ranking"].as_array().into_iter().flatten() {
        let _ = writeln!(
            out,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(r["method"].as_str().unwrap_or("")),
            sci(r.get("criterion")),
            sci(r.get("sup_mu")),
            sci(r.get("sup_one_way"))
        );
    }
    out.push_str("</table>\n");
}

fn uncertainty(root: &Path, out: &mut String) {
    let (Some(u), Some(r)) =
        (read(root, "hydraulics/uncertainty.json"), read(root, "hydraulics/robust-check.json"))
    else {
        return;
    };
    let _ = writeln!(
        out,
        "<h3>Uncertainty and robust stability: <code>hydraulics/uncertainty.json</code>, <code>robust-check.json</code></h3>\n<p>{} uncertainty of the model fitted at r<sub>s</sub> = 1.22 against the estimates at the three ratios 0.60, 1.22, 2.10: static bound γ = {} (Figure 4.15), order-{} rational weight.</p>\n<table><tr><th>weight</th><th>peak of {}</th><th>at [Hz]</th><th>margin</th><th>robustly stable</th></tr>",
        esc(u["structure"].as_str().unwrap_or("")),
        num(u.get("static_bound"), 4),
        u.pointer("/weight/order").map_or("–".into(), |v| v.to_string()),
        esc(r.pointer("/check/test").and_then(Value::as_str).unwrap_or("")),
    );
    for (what, key) in
        [("radius at the lines", "lines"), ("static bound γ", "static_bound"), ("rational weight", "weight")]
    {
        let p = &r["check"][key];
        let _ = writeln!(
            out,
            "<tr><td>{what}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            num(p.get("peak"), 4),
            num(p.get("f_hz"), 2),
            num(p.get("margin"), 2),
            p["robustly_stable"]
        );
    }
    out.push_str("</table>\n");
}

fn variator(root: &Path, rel: &str, out: &mut String) {
    let Some(v) = read(root, rel) else { return };
    let _ = writeln!(
        out,
        "<h3>Variator models: <code>{}</code></h3>\n<table><tr><th>r_s</th><th>F_s [N]</th><th>σ_CMM</th><th>pole [Hz]</th><th>CMM error (fitted)</th><th>Shafai error</th></tr>",
        esc(rel)
    );
    let fitted = |p: &Value| {
        p["errors"]
            .as_array()
            .and_then(|e| e.iter().find(|x| x["fitted"] == true))
            .and_then(|x| x["rms_log_error"].as_f64())
    };
    let cmm = v["cmm"]["points"].as_array().cloned().unwrap_or_default();
    let sh = v["shafai"]["points"].as_array().cloned().unwrap_or_default();
    for (c, s) in cmm.iter().zip(&sh) {
        let _ = writeln!(
            out,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            num(c.get("rs"), 3),
            num(c.get("fs_n"), 0),
            sci(c.get("value")),
            num(c.get("pole_hz"), 3),
            fitted(c).map_or("–".into(), |x| format!("{x:.3}")),
            fitted(s).map_or("–".into(), |x| format!("{x:.3}")),
        );
    }
    let _ = writeln!(
        out,
        "</table>\n<p>Shafai: one c<sub>r</sub> = {} N·s/m for every point; worst fit at r<sub>s</sub> = {}.</p>",
        sci(v.pointer("/shafai/cr")),
        num(v.pointer("/shafai/worst_rs"), 3)
    );
}

/// The page: key numbers, then every plot under `root` with its caption (`captions`: plot →
/// the step that drew it).
pub fn page(root: &Path, captions: &[(PathBuf, String)]) -> String {
    let mut out = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>frfkit demo</title>\n<style>body{font-family:sans-serif;max-width:1200px;margin:auto}table{border-collapse:collapse;margin-bottom:1em}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}figure{margin:1em 0}img{max-width:100%;border:1px solid #eee}figcaption{font-size:90%;color:#333}</style></head><body>\n<h1>frfkit demo</h1>\n<p>The thesis workflow on the embedded fixture data: excitation signals, the §3.9.1 second-order example, the §4.7 hydraulic 2×2 closed loop through decoupling and loop shaping, and the §6.3–6.4 variator. Every JSON file beside these plots is documented in docs/formats.md.</p>\n<h2>Key numbers</h2>\n",
    );
    margins(root, "hydraulics/loopshape.json", "/loops", "SLC margins (eqs. 5.12–5.14)", &mut out);
    margins(
        root,
        "hydraulics/loopshape-tuned.json",
        "/tuning/loops",
        "Margins after the eq. 5.15 gain tuning",
        &mut out,
    );
    ranking(root, "hydraulics/decoupling.json", &mut out);
    uncertainty(root, &mut out);
    comparison(root, "hydraulics/loopshape-hinf.json", "hydraulics/controller-hinf.json", &mut out);
    variator(root, "variator/variator.json", &mut out);
    out.push_str("<h2>Plots</h2>\n");
    let mut section = String::new();
    for rel in svgs(root) {
        let dir = rel.parent().map(|p| p.display().to_string()).unwrap_or_default();
        if dir != section {
            let _ = writeln!(out, "<h3>{}/</h3>", esc(&dir));
            section = dir;
        }
        let caption = captions.iter().find(|(p, _)| *p == rel).map_or("", |(_, c)| c.as_str());
        let shown = rel.display().to_string();
        let _ = writeln!(
            out,
            "<figure><img src=\"{0}\" alt=\"{0}\" loading=\"lazy\"><figcaption><code>{0}</code> — {1}</figcaption></figure>",
            esc(&shown),
            esc(caption)
        );
    }
    out.push_str("</body></html>\n");
    out
}
