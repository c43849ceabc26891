//! `report.html` of a comparison: scenario, metrics table, d̄ check, per-run notes and every
//! figure (PNG embedded by relative path, with a link to its SVG). Plain HTML + inline CSS, no
//! scripts, so it renders from the file system in any browser.

use std::fmt::Write as _;
use std::path::Path;

use super::plots::Figure;
use super::table::{MISSING, fmt_num, joint_tables, missing_notes, table_cells};
use crate::SimError;
use crate::config::Scenario;
use crate::simulate::RunResult;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn vec_cells(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("<td>{}</td>", fmt_num(*x)))
        .collect::<String>()
}

/// Writes `dir/report.html` for `results` on `scenario` with `figures` already in `dir`.
///
/// # Errors
/// [`SimError::Write`].
pub fn write_report(
    dir: &Path,
    scenario: &Scenario,
    results: &[RunResult],
    figures: &[Figure],
) -> Result<(), SimError> {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>sim compare {name}</title>\n<style>\
         body{{font-family:sans-serif;margin:2em;max-width:1500px;color:#222}}\
         table{{border-collapse:collapse;margin:1em 0;font-size:14px}}\
         th,td{{border:1px solid #bbb;padding:4px 8px;text-align:right}}\
         th{{background:#eee}} td:first-child,th:first-child{{text-align:left}}\
         figure{{margin:2em 0}} img{{max-width:100%;border:1px solid #ddd}}\
         figcaption{{font-size:14px;color:#444}} .bad{{color:#b00}} code{{background:#f4f4f4}}\
         </style></head><body>\n<h1>Scenario <code>{name}</code></h1>\n<p>{desc}</p>\n",
        name = esc(&scenario.name),
        desc = esc(&scenario.description)
    );
    let _ = write!(
        h,
        "<p>Robot <code>{}</code>, duration {} s, {} mode at {} Hz ({}, delay {} \
         sample(s)), seed {}. Metric window starts at {} s. Torques {}clamped at the effort \
         limits. Source: <code>{}</code>.</p>",
        scenario.robot.name(),
        scenario.duration,
        match scenario.timing.mode {
            crate::config::Mode::Digital => "digital (ZOH)",
            crate::config::Mode::Continuous => "continuous (Dormand–Prince 5(4))",
        },
        scenario.timing.rate,
        match results.first().and_then(|r| r.facts.substeps) {
            Some(n) => format!("{n} RK4 substep(s) per period"),
            None => "adaptive step".to_string(),
        },
        scenario.timing.delay_samples,
        scenario.seed,
        scenario.window_start,
        if scenario.saturation { "" } else { "not " },
        esc(&scenario.origin)
    );
    h.push('\n');

    h.push_str("<h2>Metrics</h2>\n<p>Per-joint metrics are the worst joint, named in brackets; effort, TV and HF are summed over joints; t_ε is measured from t = 0 (docs/metrics.md). The per-joint tables follow; every value is also in each run's <code>summary.json</code>. A dash (—) is a metric that was not computed, with the reason below the table.</p>\n<table><tr>");
    let (head, rows) = table_cells(results);
    for c in &head {
        let _ = write!(h, "<th>{}</th>", esc(c));
    }
    h.push_str("</tr>\n");
    for r in &rows {
        h.push_str("<tr>");
        for c in r {
            let class = if c.starts_with("diverged")
                || c.starts_with("step collapse")
                || c.starts_with("interrupted")
                || c == MISSING
            {
                " class=\"bad\""
            } else {
                ""
            };
            let _ = write!(h, "<td{class}>{}</td>", esc(c));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table>\n");
    let energy = super::table::energy_lines(results);
    if !energy.is_empty() {
        h.push_str("<p>Mechanical energy E = T + V of the plant:</p>\n<ul>\n");
        for n in energy {
            let _ = writeln!(h, "<li>{}</li>", esc(&n));
        }
        h.push_str("</ul>\n");
    }
    let notes = missing_notes(results);
    if !notes.is_empty() {
        h.push_str("<p>Missing (—):</p>\n<ul>\n");
        for n in notes {
            let _ = writeln!(h, "<li>{}</li>", esc(&n));
        }
        h.push_str("</ul>\n");
    }
    h.push_str("<h3>Per joint</h3>\n");
    for t in joint_tables(results) {
        let _ = write!(
            h,
            "<table><caption>{}</caption><tr><th>controller</th>",
            esc(&t.title)
        );
        for j in 1..=6 {
            let _ = write!(h, "<th>joint {j}</th>");
        }
        h.push_str("</tr>\n");
        for row in &t.rows {
            h.push_str("<tr>");
            for c in row {
                let _ = write!(h, "<td>{}</td>", esc(c));
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</table>\n");
    }

    if let Some(first) = results.first() {
        h.push_str("<h2>Uncertainty bound and reaching condition</h2>\n<table><tr><th></th>");
        for j in 1..=6 {
            let _ = write!(h, "<th>joint {j}</th>");
        }
        h.push_str("</tr>\n");
        let _ = write!(
            h,
            "<tr><td>τ̄: design bound + plant friction (N·m)</td>{}</tr>\n<tr><td>d̄ (rad/s²)</td>{}</tr>\n",
            vec_cells(&first.design_torque_bound),
            vec_cells(&first.d_bar)
        );
        for r in results {
            if let (Some(k), Some(ok)) = (r.switching_gain_floor, r.reaching_condition_holds) {
                let _ = write!(h, "<tr><td>{} k1 floor (rad/s²)</td>", esc(&r.label));
                for j in 0..6 {
                    let cls = if ok[j] { "" } else { " class=\"bad\"" };
                    let _ = write!(h, "<td{cls}>{}</td>", fmt_num(k[j]));
                }
                h.push_str("</tr>\n");
            }
        }
        h.push_str("</table>\n<p>Red: k1 ≤ d̄, the reaching condition k1 &gt; d̄ of the convergence proofs (docs/controllers.md §1–§3) does not hold for that joint.</p>\n");
    }

    h.push_str("<h2>Runs</h2>\n<ul>\n");
    for r in results {
        let _ = write!(
            h,
            "<li><b>{}</b> ({}): {} samples, {} plant steps, {} s wall, real-time factor {}; \
             <a href=\"{}/summary.json\">summary.json</a>, <a href=\"{}/timeseries.csv\">timeseries.csv</a>",
            esc(&r.label),
            esc(&r.law),
            r.facts.controller_steps,
            r.facts.plant_steps,
            fmt_num(r.facts.wall_time_s),
            fmt_num(r.facts.real_time_factor),
            esc(&r.label),
            esc(&r.label)
        );
        if let Some(s) = &r.stop {
            let _ = write!(h, " — <span class=\"bad\">{}</span>", esc(&s.to_string()));
        }
        if let Some(a) = &r.facts.adaptive {
            let _ = write!(
                h,
                " — adaptive: {} accepted, {} rejected, smallest step {} s",
                a.accepted,
                a.rejected,
                fmt_num(a.smallest_step)
            );
        }
        h.push_str("</li>\n");
    }
    h.push_str("</ul>\n<h2>Figures</h2>\n");
    for f in figures {
        let _ = write!(
            h,
            "<figure><img src=\"{s}.png\" alt=\"{t}\"><figcaption>{t} — <a href=\"{s}.svg\">SVG</a></figcaption></figure>",
            s = f.stem,
            t = esc(f.title)
        );
        h.push('\n');
    }
    h.push_str("</body></html>\n");
    let path = dir.join("report.html");
    std::fs::write(&path, h).map_err(|source| SimError::Write { path, source })
}
