//! The summary of a loop-shaping analysis, in the order of Tables 4.1/5.1.

use super::file::{ClosedLoopResult, LoopResult, LoopshapeFile};
use super::time::StepMetrics;
use crate::control::nyquist::Verdict;
use crate::stage::Notes;

impl LoopshapeFile {
    /// The summary in the order of Tables 4.1/5.1: every loop's worst case, the loop-at-a-time
    /// margins, the closed loop per FRF, the step figures, the robust check and the tuning;
    /// `labels` name the FRFs.
    pub fn notes(&self, labels: &[String]) -> Notes {
        let mut n = Notes::new();
        for r in &self.loops {
            loop_table(&mut n, r, labels, "");
        }
        if !self.loop_at_a_time.is_empty() {
            n.info("loop-at-a-time (each loop broken, all others closed):");
            for r in &self.loop_at_a_time {
                let w = &r.worst;
                let pm = w
                    .phase_margin
                    .as_ref()
                    .map_or("—".into(), |p| format!("{:.1}°", p.value.phase_margin_deg));
                let gm = w
                    .gain_margin
                    .as_ref()
                    .map_or("—".into(), |g| format!("{:.2} dB", g.value.gain_margin_db));
                let disk = r.per_frf.iter().map(|m| m.disk.alpha).fold(f64::INFINITY, f64::min);
                n.info(format!(
                    "  loop {}: PM {pm}, GM {gm}, ‖S‖∞ {:.2} dB (between lines), disk α {disk:.3} (worst over FRFs)",
                    r.index, w.ms.value.db
                ));
            }
        }
        n.info("closed loop K = T_u·diag(C_i)·T_y, generalised Nyquist on det(I + L):");
        for (c, l) in self.closed_loop.iter().zip(labels) {
            let v = &c.nyquist;
            n.info(format!(
                "  {l}: {}; σ̄(S) {:.2} dB @ {:.3} Hz, σ̄(T) {:.2} dB @ {:.3} Hz (at the lines)",
                v.headline(),
                c.peaks.s.db,
                c.peaks.s.f_hz,
                c.peaks.t.db,
                c.peaks.t.f_hz
            ));
            for w in &v.warnings {
                n.warn(format!("{l}: {w}"));
            }
        }
        if let Some(t) = &self.time_domain {
            n.info(format!("step responses on {} at {} Hz ({}):", t.model, t.fs_hz, t.method));
            step_lines(&mut n, &t.metrics);
        }
        if let Some(r) = &self.robust {
            n.extend(r.notes());
        }
        if !self.compared.is_empty() {
            let (names, rows) = self.comparison();
            n.info(format!("comparison of the controllers (§5.4) over {} FRF(s):", self.frfs.len()));
            let w0 = rows.iter().map(|(l, _)| l.chars().count()).max().unwrap_or(0);
            let widths: Vec<usize> = (0..names.len())
                .map(|k| {
                    rows.iter()
                        .map(|(_, v)| v[k].chars().count())
                        .chain([names[k].chars().count()])
                        .max()
                        .unwrap_or(0)
                })
                .collect();
            let line = |label: &str, cells: &[String]| {
                let mut s = format!("  {label}{}", " ".repeat(w0 - label.chars().count()));
                for (c, w) in cells.iter().zip(&widths) {
                    s += &format!("  {}{c}", " ".repeat(w - c.chars().count()));
                }
                s
            };
            n.info(line("", &names));
            for (label, cells) in &rows {
                n.info(line(label, cells));
            }
        }
        if let Some(t) = &self.tuning {
            n.info(format!(
                "gain tuning (eq. 5.15, weights {:?}): cost {:.4} → {:.4} in {} evaluations, gains ×{:?}",
                t.weights, t.cost_start, t.cost, t.evaluations, t.gains
            ));
            step_lines(&mut n, &t.metrics);
            for r in &t.loops {
                loop_table(&mut n, r, labels, "tuned ");
            }
            for v in &t.violations {
                n.warn(format!("the tuned design violates {v}"));
            }
        }
        n
    }
}

impl LoopshapeFile {
    /// The comparison of the design with the `--compare` controllers (Table 5.2 for every
    /// controller, thesis §5.4): the controller names, then rows of (what, one value per
    /// controller): worst-case peaks of σ̄(S), σ̄(T), σ̄(KS) and the off-diagonal `|T_ij|` over the
    /// FRFs, the generalised Nyquist count, per loop the worst PM, GM and `‖S‖∞`, with a model
    /// the step figures, with an uncertainty model the robust-stability peak.
    pub fn comparison(&self) -> (Vec<String>, Vec<(String, Vec<String>)>) {
        let mut names = vec![super::file::compared_label(self.controller.as_deref())];
        let mut cols = vec![Col {
            loops: &self.loops,
            closed: &self.closed_loop,
            steps: self.time_domain.as_ref().map(|t| &t.metrics),
            radius: self.time_domain.as_ref().and_then(|t| t.max_pole_abs),
            robust: self.robust.as_ref(),
        }];
        for c in &self.compared {
            names.push(crate::io::names::file_name(&c.controller));
            cols.push(Col {
                loops: &c.loops,
                closed: &c.closed_loop,
                steps: c.step_metrics.as_ref(),
                radius: c.max_pole_abs,
                robust: c.robust.as_ref(),
            });
        }
        let n = self.closed_loop.first().map_or(0, |c| c.t_peaks.len());
        let mut rows = closed_loop_rows(&cols, n);
        rows.extend(loop_rows(&cols));
        rows.extend(model_rows(&cols));
        (names, rows)
    }
}

/// One controller's column of the comparison.
struct Col<'a> {
    loops: &'a [LoopResult],
    closed: &'a [ClosedLoopResult],
    steps: Option<&'a Vec<Vec<StepMetrics>>>,
    radius: Option<f64>,
    robust: Option<&'a crate::uncertainty::file::RobustCheck>,
}

type Rows = Vec<(String, Vec<String>)>;

/// Worst-case peaks of σ̄(S), σ̄(T), σ̄(KS) and the off-diagonal `|T_ij|` over the FRFs (`n`
/// outputs), and the generalised Nyquist count.
fn closed_loop_rows(cols: &[Col], n: usize) -> Rows {
    let mut rows: Rows = Vec::new();
    let worst = |c: &Col, f: &dyn Fn(&ClosedLoopResult) -> (f64, f64)| {
        let (db, at) =
            c.closed.iter().map(f).fold((f64::NEG_INFINITY, 0.0), |a, b| if b.0 > a.0 { b } else { a });
        format!("{db:.2} dB @ {at:.2} Hz")
    };
    for (label, pick) in [
        (
            "worst σ̄(S)",
            (|r: &ClosedLoopResult| (r.peaks.s.db, r.peaks.s.f_hz)) as fn(&ClosedLoopResult) -> (f64, f64),
        ),
        ("worst σ̄(T)", |r| (r.peaks.t.db, r.peaks.t.f_hz)),
        ("worst σ̄(KS)", |r| (r.peaks.ks.db, r.peaks.ks.f_hz)),
    ] {
        rows.push((label.into(), cols.iter().map(|c| worst(c, &pick)).collect()));
    }
    for i in 0..n {
        for j in (0..n).filter(|&j| j != i) {
            rows.push((
                format!("worst |T_{}{}|", i + 1, j + 1),
                cols.iter()
                    .map(|c| worst(c, &|r: &ClosedLoopResult| (r.t_peaks[i][j].db, r.t_peaks[i][j].f_hz)))
                    .collect(),
            ));
        }
    }
    rows.push((
        "generalised Nyquist".into(),
        cols.iter()
            .map(|c| {
                let count = |v: Verdict| c.closed.iter().filter(|r| r.nyquist.verdict == v).count();
                let (s, u, i) =
                    (count(Verdict::Stable), count(Verdict::Unstable), count(Verdict::Inconclusive));
                let mut parts = vec![format!("{s} stable")];
                if u > 0 {
                    parts.push(format!("{u} UNSTABLE"));
                }
                if i > 0 {
                    parts.push(format!("{i} inconclusive"));
                }
                parts.join(", ")
            })
            .collect(),
    ));
    rows
}

/// Per loop the worst PM, GM and `‖S‖∞`. Loops by index: loop i of a design of loops closes
/// (T_y·G·T_u)_ii, of a full controller it is broken at plant input i.
fn loop_rows(cols: &[Col]) -> Rows {
    let mut indices: Vec<usize> = cols.iter().flat_map(|c| c.loops.iter().map(|r| r.index)).collect();
    indices.sort_unstable();
    indices.dedup();
    type Cell = fn(&LoopResult) -> String;
    let per_loop: [(&str, Cell); 3] = [
        ("worst PM", |r| {
            r.worst.phase_margin.as_ref().map_or("—".into(), |p| {
                format!("{:.1}° @ {:.2} Hz", p.value.phase_margin_deg, p.value.f_hz)
            })
        }),
        ("worst GM", |r| {
            r.worst.gain_margin.as_ref().map_or("none in the band".into(), |g| {
                format!("{:.2} dB @ {:.2} Hz", g.value.gain_margin_db, g.value.f_hz)
            })
        }),
        ("worst ‖S‖∞", |r| format!("{:.2} dB @ {:.2} Hz", r.worst.ms.value.db, r.worst.ms.value.f_hz)),
    ];
    let mut rows: Rows = Vec::new();
    for i in indices {
        for (what, f) in per_loop {
            let cells = cols
                .iter()
                .map(|c| c.loops.iter().find(|r| r.index == i).map_or("—".to_string(), f))
                .collect();
            rows.push((format!("loop {i}: {what}"), cells));
        }
    }
    rows
}

/// With a model, the closed loop's largest pole and the step figures; with an uncertainty
/// model, the robust-stability peak.
fn model_rows(cols: &[Col]) -> Rows {
    let mut rows: Rows = Vec::new();
    if cols.iter().any(|c| c.radius.is_some()) {
        rows.push((
            "closed loop on the model".into(),
            cols.iter()
                .map(|c| {
                    c.radius.map_or("—".to_string(), |r| {
                        format!("{} (max |z| = {r:.6})", if r < 1.0 { "stable" } else { "UNSTABLE" })
                    })
                })
                .collect(),
        ));
    }
    let n = cols.iter().find_map(|c| c.steps.map(Vec::len)).unwrap_or(0);
    for i in 0..n {
        for j in 0..n {
            let cell = |c: &Col, f: &dyn Fn(&StepMetrics) -> String| {
                c.steps.and_then(|m| m.get(i)).and_then(|r| r.get(j)).map_or("—".to_string(), f)
            };
            let (label, cells) = if i == j {
                (
                    format!("step y{0}←r{0}: rise / overshoot", i + 1),
                    cols.iter()
                        .map(|c| {
                            cell(c, &|e| {
                                format!(
                                    "{} / {}",
                                    e.rise_time_s.map_or("—".into(), |t| format!("{t:.3} s")),
                                    e.overshoot_pct.map_or("—".into(), |o| format!("{o:.1} %"))
                                )
                            })
                        })
                        .collect(),
                )
            } else {
                (
                    format!("step y{}←r{}: peak interaction", i + 1, j + 1),
                    cols.iter()
                        .map(|c| {
                            cell(c, &|e| {
                                if e.peak.abs() < 1e-3 {
                                    format!("{:.2e}", e.peak)
                                } else {
                                    format!("{:.4}", e.peak)
                                }
                            })
                        })
                        .collect(),
                )
            };
            rows.push((label, cells));
        }
    }
    if cols.iter().any(|c| c.robust.is_some()) {
        rows.push((
            "robust: peak with the weight".into(),
            cols.iter()
                .map(|c| {
                    c.robust.map_or("—".to_string(), |r| {
                        format!(
                            "{:.3}{}",
                            r.weight.peak,
                            if r.weight.robustly_stable { " (stable)" } else { " (NOT robust)" }
                        )
                    })
                })
                .collect(),
        ));
    }
    rows
}

fn step_lines(n: &mut Notes, m: &[Vec<StepMetrics>]) {
    for (i, row) in m.iter().enumerate() {
        for (j, e) in row.iter().enumerate() {
            if i == j {
                n.info(format!(
                    "  y{0}←r{0}: rise {1}, overshoot {2}, settling {3}, final {4:.4}",
                    i + 1,
                    e.rise_time_s.map_or("—".into(), |t| format!("{:.4} s", t)),
                    e.overshoot_pct.map_or("—".into(), |o| format!("{o:.1} %")),
                    e.settling_time_s.map_or("—".into(), |t| format!("{t:.3} s")),
                    e.final_value
                ));
            } else {
                n.info(format!(
                    "  y{}←r{}: peak interaction {:.4} @ {:.4} s",
                    i + 1,
                    j + 1,
                    e.peak,
                    e.peak_time_s
                ));
            }
        }
    }
}

fn loop_table(n: &mut Notes, r: &LoopResult, labels: &[String], prefix: &str) {
    let closed = if r.closed_before.is_empty() {
        String::new()
    } else if r.controller.starts_with("K (full controller)") {
        format!(", plant input(s) {:?} closed through K", r.closed_before)
    } else {
        format!(" on the equivalent plant with loop(s) {:?} closed (eq. 5.13)", r.closed_before)
    };
    n.info(format!(
        "{prefix}loop {}: C = {}{closed}; worst case over {} FRF(s):",
        r.index,
        r.controller,
        r.per_frf.len()
    ));
    let w = &r.worst;
    match &w.gain_margin {
        Some(g) => n.info(format!(
            "  GM      {:>8.2} dB  @ {:>8.3} Hz  ({})",
            g.value.gain_margin_db, g.value.f_hz, labels[g.frf]
        )),
        None => n.info("  GM      no phase crossover in the data"),
    }
    match &w.phase_margin {
        Some(p) => n.info(format!(
            "  PM      {:>8.2} °   @ {:>8.3} Hz  ({})",
            p.value.phase_margin_deg, p.value.f_hz, labels[p.frf]
        )),
        None => n.info("  PM      no gain crossover in the data"),
    }
    n.info(format!(
        "  ‖S‖∞    {:>8.2} dB  @ {:>8.3} Hz  ({})",
        w.ms.value.db, w.ms.value.f_hz, labels[w.ms.frf]
    ));
    n.info(format!(
        "  ‖T‖∞    {:>8.2} dB  @ {:>8.3} Hz  ({})",
        w.mt.value.db, w.mt.value.f_hz, labels[w.mt.frf]
    ));
    let disk = r.per_frf.iter().zip(labels).min_by(|a, b| a.0.disk.alpha.total_cmp(&b.0.disk.alpha));
    if let Some((m, l)) = disk {
        let upper = m.disk.gain_upper.map_or("∞".to_string(), |g| format!("{:.2} dB", 20.0 * g.log10()));
        // a zero lower gain (the disk reaches the origin: any gain reduction is tolerated) is 0,
        // −∞ dB, not the logarithm of a floor
        let lower = if m.disk.gain_lower > 0.0 {
            format!("{:.2} dB", 20.0 * m.disk.gain_lower.log10())
        } else {
            "0 (−∞ dB)".to_string()
        };
        n.info(format!(
            "  disk    α = {:.3} (σ = {}): gain {lower} … {upper}, phase ±{:.1}°  @ {:.3} Hz  ({l})",
            m.disk.alpha, m.disk.skew, m.disk.phase_deg, m.disk.f_hz
        ));
    }
    for (iv, l) in r.intervals.iter().zip(labels) {
        if let Some(iv) = iv {
            let pm = iv.phase_margin_deg.map_or("—".into(), |p| format!("[{:.2}, {:.2}]°", p[0], p[1]));
            let gm = iv.gain_margin_db.map_or("—".into(), |g| format!("[{:.2}, {:.2}] dB", g[0], g[1]));
            n.info(format!(
                "  {:.0} % intervals ({l}, {} samples): PM {pm}, GM {gm}, ‖S‖∞ [{:.2}, {:.2}] dB",
                iv.level * 100.0,
                iv.samples,
                iv.ms_db[0],
                iv.ms_db[1]
            ));
        }
    }
    for (m, l) in r.per_frf.iter().zip(labels) {
        if m.lower_gain_margin.is_some() {
            n.warn(format!("loop {} on {l} is conditionally stable (a lower gain margin exists)", r.index));
        }
        for wmsg in &m.warnings {
            n.warn(format!("loop {} on {l}: {wmsg}", r.index));
        }
    }
}
