//! `report.html` of a campaign: what the spec is (base scenario, robot, grid and random axes,
//! replicates, controllers, pairs, runs present and an INCOMPLETE banner when runs are
//! missing), every figure with its caption, and the per-grid-point headline statistics and
//! paired differences as tables built from the summary. Plain HTML with inline CSS, no scripts
//! and no external resources, so it renders from the file system in any browser; every string
//! that comes from the data is HTML-escaped.

use std::fmt::Write as _;
use std::path::Path;

use super::columns::HEADLINE_METRICS;
use super::figures::SweepFigure;
use super::stats::{PairedDifference, Stats};
use super::summary::{CampaignInfo, ControllerGroup, GridGroup, PairGroup, SweepSummary};
use crate::SimError;
use crate::output::{MISSING, fmt_num};

const STYLE: &str = "body{font-family:sans-serif;margin:2em;max-width:1500px;color:#222}\
table{border-collapse:collapse;margin:1em 0;font-size:14px}\
th,td{border:1px solid #bbb;padding:4px 8px;text-align:right;vertical-align:top}\
th{background:#eee} td.l,th.l{text-align:left}\
.scroll{overflow-x:auto}\
figure{margin:2em 0} img{max-width:100%;border:1px solid #ddd}\
figcaption{font-size:14px;color:#444;max-width:1100px}\
.banner{background:#fde2e1;border:2px solid #b00;color:#700;padding:10px 14px;\
font-weight:bold;margin:1em 0}\
.missing{color:#b00} .sub{display:block;color:#777;font-size:12px;white-space:nowrap}\
td code,.nw{white-space:nowrap}\
code{background:#f4f4f4} pre{background:#f8f8f8;padding:1em;overflow-x:auto}";

/// HTML-escapes `s` for text and attribute values.
fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for ch in s.chars() {
        match ch {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A number cell's text: compact number, or the missing mark.
fn num(v: Option<f64>) -> String {
    v.map_or_else(|| MISSING.to_string(), fmt_num)
}

/// Writes `dir/report.html` for the campaign `summary` with its `figures` (already in `dir`)
/// and `metrics_markdown` (the text of `metrics.md`, included verbatim, collapsed).
///
/// # Errors
/// [`SimError::Write`].
pub fn write_report(
    dir: &Path,
    summary: &SweepSummary,
    figures: &[SweepFigure],
    metrics_markdown: &str,
) -> Result<(), SimError> {
    let c = &summary.campaign;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\
         <title>sim sweep {name}</title>\n<style>{STYLE}</style></head><body>\n\
         <h1>Campaign <code>{name}</code></h1>\n",
        name = esc(&c.name)
    );
    h.push_str(&incomplete_banner(summary));
    let _ = writeln!(h, "<p>{}</p>", esc(&c.description));
    h.push_str(&spec_section(summary));
    h.push_str(&figures_section(figures));
    h.push_str(&statistics_section(summary));
    h.push_str(&pairs_section(summary));
    let _ = write!(
        h,
        "<h2>metrics.md</h2>\n<details><summary>The same statistics as Markdown \
         (<code>metrics.md</code>)</summary>\n<pre>{}</pre></details>\n</body></html>\n",
        esc(metrics_markdown)
    );
    let path = dir.join("report.html");
    std::fs::write(&path, h).map_err(|source| SimError::Write { path, source })
}

/// The INCOMPLETE banner when runs are missing, else nothing.
fn incomplete_banner(s: &SweepSummary) -> String {
    if s.complete {
        return String::new();
    }
    format!(
        "<div class=\"banner\">INCOMPLETE: {} of {} expected runs are present in runs.csv. \
         Every statistic, table and figure covers only the runs present; resume the campaign \
         to complete it.</div>\n",
        s.runs_present, s.runs_expected
    )
}

/// The spec facts as a two-column table, then the grid and random axes.
fn spec_section(s: &SweepSummary) -> String {
    let c = &s.campaign;
    let mut rows: Vec<(&str, String)> = vec![
        (
            "base scenario",
            format!("<code>{}</code>", esc(&c.scenario)),
        ),
        ("robot", format!("<code>{}</code>", esc(&c.robot))),
        ("duration", format!("{} s", fmt_num(c.duration_s))),
        ("seed", c.seed.to_string()),
        (
            "grid",
            if c.grid.is_empty() {
                "none (one grid point)".into()
            } else {
                format!(
                    "{} axis/axes, {} grid point(s)",
                    c.grid.len(),
                    c.grid_points()
                )
            },
        ),
        ("replicates per grid point", c.replicates.to_string()),
        ("controllers", controllers_cell(c)),
        ("paired differences", pairs_cell(c)),
        ("bootstrap resamples", c.bootstrap.to_string()),
        ("runs", runs_cell(s)),
    ];
    if let Some([i, n]) = s.shard {
        rows.push(("shard", format!("{i} of {n}")));
    }
    rows.push(("written by", esc(&s.written_by)));
    let mut h = String::from("<h2>Specification</h2>\n<table>\n");
    for (k, v) in rows {
        let _ = writeln!(
            h,
            "<tr><th class=\"l\">{k}</th><td class=\"l\">{v}</td></tr>"
        );
    }
    h.push_str("</table>\n");
    h.push_str(&grid_axes_table(c));
    h.push_str(&random_axes_table(c));
    h
}

fn controllers_cell(c: &CampaignInfo) -> String {
    if c.controllers.is_empty() {
        return MISSING.into();
    }
    c.controllers
        .iter()
        .map(|k| format!("<code>{}</code> ({})", esc(&k.label), esc(&k.law)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn pairs_cell(c: &CampaignInfo) -> String {
    if c.pairs.is_empty() {
        return "none".into();
    }
    c.pairs
        .iter()
        .map(|[a, b]| format!("<code>{}</code> − <code>{}</code>", esc(a), esc(b)))
        .collect::<Vec<_>>()
        .join(", ")
}

fn runs_cell(s: &SweepSummary) -> String {
    let state = if s.complete {
        "complete".to_string()
    } else {
        format!(
            "<span class=\"missing\">INCOMPLETE: {} missing</span>",
            s.runs_expected.saturating_sub(s.runs_present)
        )
    };
    format!(
        "{} present of {} expected ({state})",
        s.runs_present, s.runs_expected
    )
}

fn grid_axes_table(c: &CampaignInfo) -> String {
    if c.grid.is_empty() {
        return String::new();
    }
    let mut h = String::from(
        "<h3>Grid axes</h3>\n<table><tr><th class=\"l\">axis</th><th class=\"l\">sets</th>\
         <th class=\"l\">mode</th><th class=\"l\">values</th></tr>\n",
    );
    for a in &c.grid {
        let values: Vec<String> = a.values.iter().map(|v| esc(&v.to_string())).collect();
        let _ = writeln!(
            h,
            "<tr><td class=\"l\"><code>{}</code></td><td class=\"l\"><code>{}</code></td>\
             <td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
            esc(&a.name),
            esc(&a.path),
            esc(&a.mode),
            if values.is_empty() {
                MISSING.to_string()
            } else {
                values.join(", ")
            }
        );
    }
    h.push_str("</table>\n");
    h
}

fn random_axes_table(c: &CampaignInfo) -> String {
    if c.random.is_empty() {
        return "<p>No random (Monte Carlo) axes.</p>\n".into();
    }
    let mut h = String::from(
        "<h3>Random axes</h3>\n<table><tr><th class=\"l\">axis</th><th class=\"l\">sets</th>\
         <th class=\"l\">distribution</th><th class=\"l\">columns</th></tr>\n",
    );
    for a in &c.random {
        let _ = writeln!(
            h,
            "<tr><td class=\"l\"><code>{}</code></td><td class=\"l\"><code>{}</code></td>\
             <td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
            esc(&a.name),
            esc(&a.path),
            esc(&a.distribution),
            esc(&a.columns.join(", "))
        );
    }
    h.push_str("</table>\n");
    h
}

/// Every figure (SVG, with a link to the PNG) with its caption.
fn figures_section(figures: &[SweepFigure]) -> String {
    let mut h = String::from("<h2>Figures</h2>\n");
    if figures.is_empty() {
        h.push_str("<p>No figures were drawn.</p>\n");
    }
    for f in figures {
        let _ = writeln!(
            h,
            "<figure id=\"{s}\"><img src=\"{s}.svg\" alt=\"{t}\"><figcaption><b>{t}.</b> {c} \
             <a href=\"{s}.png\">PNG</a></figcaption></figure>",
            s = esc(&f.stem),
            t = esc(&f.title),
            c = esc(&f.caption)
        );
    }
    h
}

/// The groups in report order: every grid point, then the pool (if any).
fn report_groups(s: &SweepSummary) -> Vec<&GridGroup> {
    s.groups.iter().chain(s.pooled.as_ref()).collect()
}

/// The header cells naming a group: grid index and the axes' values.
fn group_head(c: &CampaignInfo) -> String {
    let mut h = String::from("<th>grid</th>");
    for a in &c.grid {
        let _ = write!(h, "<th>{}</th>", esc(&a.name));
    }
    h
}

/// The cells naming group `g`, spanning `rows` rows.
fn group_cells(c: &CampaignInfo, g: &GridGroup, rows: usize) -> String {
    let span = if rows > 1 {
        format!(" rowspan=\"{rows}\"")
    } else {
        String::new()
    };
    match g.grid {
        None => format!(
            "<td class=\"l\"{span} colspan=\"{}\">all grid points pooled</td>",
            c.grid.len() + 1
        ),
        Some(i) => {
            let mut h = format!("<td{span}>{i}</td>");
            for v in &g.values {
                let _ = write!(h, "<td{span}>{}</td>", esc(&v.to_string()));
            }
            h
        }
    }
}

/// The median, with "[5 %, 95 %] · n" below it; the missing mark when there is no value.
fn stats_cell(st: Option<&Stats>) -> String {
    let Some(st) = st.filter(|st| st.q50.is_some()) else {
        return format!("<td class=\"missing\">{MISSING}</td>");
    };
    let band = if st.n > 1 {
        format!("[{}, {}] · ", num(st.q05), num(st.q95))
    } else {
        String::new()
    };
    format!(
        "<td>{}<span class=\"sub\">{}n {}</span></td>",
        esc(&num(st.q50)),
        esc(&band),
        st.n
    )
}

/// The failure cell: "f/runs (x %)" with the non-completed statuses below it.
fn failure_cell(cg: &ControllerGroup) -> String {
    let Some(rate) = cg.failure_rate else {
        return format!("<td class=\"missing\">{MISSING} (no runs)</td>");
    };
    let statuses: Vec<String> = cg
        .statuses
        .iter()
        .filter(|(name, _)| name.as_str() != "completed")
        .map(|(name, n)| format!("{n} {name}"))
        .collect();
    let sub = if statuses.is_empty() {
        String::new()
    } else {
        format!("<span class=\"sub\">{}</span>", esc(&statuses.join(", ")))
    };
    format!(
        "<td class=\"nw\">{}/{} ({:.1} %){sub}</td>",
        cg.failures,
        cg.runs,
        100.0 * rate
    )
}

/// The headline statistics of every group and controller, one table.
fn statistics_section(s: &SweepSummary) -> String {
    let c = &s.campaign;
    let mut h = String::from(
        "<h2>Headline statistics per grid point</h2>\n<p>Per controller: the median over the \
         completed runs with a value, below it [5 %, 95 %] quantiles (when n &gt; 1) and n; \
         failure = diverged or integrator failure, excluded from the metrics. ",
    );
    let _ = writeln!(h, "{MISSING} = no value.</p>");
    h.push_str("<div class=\"scroll\"><table>\n<tr>");
    h.push_str(&group_head(c));
    h.push_str("<th class=\"l\">controller</th><th>failed/runs</th>");
    for (_, label) in HEADLINE_METRICS {
        let _ = write!(h, "<th>{}</th>", esc(label));
    }
    h.push_str("</tr>\n");
    for g in report_groups(s) {
        let n = g.controllers.len();
        if n == 0 {
            let _ = writeln!(
                h,
                "<tr>{}<td class=\"l missing\" colspan=\"{}\">no controllers</td></tr>",
                group_cells(c, g, 1),
                HEADLINE_METRICS.len() + 2
            );
        }
        for (k, cg) in g.controllers.iter().enumerate() {
            h.push_str("<tr>");
            if k == 0 {
                h.push_str(&group_cells(c, g, n));
            }
            let _ = write!(
                h,
                "<td class=\"l\"><code>{}</code></td>{}",
                esc(&cg.label),
                failure_cell(cg)
            );
            for (name, _) in HEADLINE_METRICS {
                h.push_str(&stats_cell(cg.metrics.get(*name)));
            }
            h.push_str("</tr>\n");
        }
    }
    h.push_str("</table></div>\n");
    h
}

/// The mean, with its 95 % interval, n and the a < b share below it; the missing mark
/// without pairs.
fn difference_cell(d: Option<&PairedDifference>) -> String {
    let Some(d) = d.filter(|d| d.mean.is_some()) else {
        let n = d.map_or(0, |d| d.n);
        return format!("<td class=\"missing\">{MISSING}<span class=\"sub\">n {n}</span></td>");
    };
    let ci = match (d.ci_low, d.ci_high) {
        (Some(lo), Some(hi)) => format!(
            "<span class=\"sub\">[{}, {}]</span>",
            esc(&fmt_num(lo)),
            esc(&fmt_num(hi))
        ),
        _ => String::new(),
    };
    let share = d
        .a_lower_fraction
        .map_or(MISSING.to_string(), |f| format!("{:.0} %", 100.0 * f));
    format!(
        "<td>{}{ci}<span class=\"sub\">n {} · a&lt;b {}</span></td>",
        esc(&num(d.mean)),
        d.n,
        esc(&share)
    )
}

fn pair_row(c: &CampaignInfo, g: &GridGroup, pg: &PairGroup, first: bool, rows: usize) -> String {
    let mut h = String::from("<tr>");
    if first {
        h.push_str(&group_cells(c, g, rows));
    }
    let _ = write!(
        h,
        "<td class=\"l\"><code>{}</code> − <code>{}</code></td>",
        esc(&pg.a),
        esc(&pg.b)
    );
    for (name, _) in HEADLINE_METRICS {
        h.push_str(&difference_cell(pg.metrics.get(*name)));
    }
    h.push_str("</tr>\n");
    h
}

/// The paired differences of every group and pair, one table.
fn pairs_section(s: &SweepSummary) -> String {
    let c = &s.campaign;
    let mut h = String::from("<h2>Paired differences</h2>\n");
    if c.pairs.is_empty() {
        h.push_str("<p>The campaign compares no pairs.</p>\n");
        return h;
    }
    h.push_str(
        "<p>a − b over the samples where both controllers completed (same plant, disturbance \
         and noise draws): the mean, below it the 95 % percentile-bootstrap interval of the mean \
         (when n &gt; 1), the number of pairs n and the share of pairs where a is lower. ",
    );
    let _ = writeln!(h, "{MISSING} = no pair.</p>");
    h.push_str("<div class=\"scroll\"><table>\n<tr>");
    h.push_str(&group_head(c));
    h.push_str("<th class=\"l\">a − b</th>");
    for (_, label) in HEADLINE_METRICS {
        let _ = write!(h, "<th>{}</th>", esc(label));
    }
    h.push_str("</tr>\n");
    for g in report_groups(s) {
        for (k, pg) in g.pairs.iter().enumerate() {
            h.push_str(&pair_row(c, g, pg, k == 0, g.pairs.len()));
        }
    }
    h.push_str("</table></div>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::super::figures::fixtures::{self, Case, ODD_DESCRIPTION, ODD_LABEL};
    use super::super::figures::write_figures;
    use super::super::summary::summary_markdown;
    use super::*;

    /// Writes the figures and the report of `case` into a fresh folder; returns the figures
    /// and the report's text (the folder is removed).
    fn report_of(name: &str, case: &Case) -> (Vec<SweepFigure>, String) {
        let dir = fixtures::fresh_dir(&format!("report-{name}"));
        let figs = write_figures(&dir, &case.summary, &case.table).unwrap();
        write_report(&dir, &case.summary, &figs, &summary_markdown(&case.summary)).unwrap();
        let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
        for f in &figs {
            assert!(dir.join(format!("{}.svg", f.stem)).is_file(), "{}", f.stem);
        }
        std::fs::remove_dir_all(&dir).ok();
        (figs, html)
    }

    /// What every report must show: each figure, escaped data, the banner iff incomplete.
    fn check_common(case: &Case, figs: &[SweepFigure], html: &str) {
        assert!(html.starts_with("<!DOCTYPE html>") && html.ends_with("</body></html>\n"));
        for f in figs {
            assert!(
                html.contains(&format!("<img src=\"{}.svg\"", f.stem)),
                "{}",
                f.stem
            );
            assert!(
                html.contains(&format!("href=\"{}.png\"", f.stem)),
                "{}",
                f.stem
            );
        }
        assert_eq!(html.matches("<figure ").count(), figs.len());
        assert!(!html.contains(ODD_LABEL), "a raw label from the data");
        assert!(
            !html.contains(ODD_DESCRIPTION),
            "a raw description from the data"
        );
        assert!(html.contains("fgstsm&lt;&amp;&gt;tuned"));
        assert!(html.contains("Synthetic &lt;campaign&gt; &amp; &quot;test&quot;"));
        assert_eq!(
            html.contains("class=\"banner\">INCOMPLETE"),
            !case.summary.complete,
            "banner iff incomplete"
        );
        assert_eq!(html.contains("INCOMPLETE"), !case.summary.complete);
        assert!(
            !html.contains("<script") && !html.contains("http://") && !html.contains("https://")
        );
        // one statistics row per (group, controller): the label's code cell in each
        let groups = case.summary.groups.len() + usize::from(case.summary.pooled.is_some());
        let label_cells = html
            .matches("<td class=\"l\"><code>smc</code></td>")
            .count();
        assert_eq!(label_cells, groups, "smc rows in the statistics table");
        let (_, differences) = html.split_once("<h2>Paired differences</h2>").unwrap();
        let pair_rows = differences
            .matches(
                "<td class=\"l\"><code>fgstsm&lt;&amp;&gt;tuned</code> − <code>smc</code></td>",
            )
            .count();
        assert_eq!(pair_rows, groups, "pair rows in the differences table");
    }

    #[test]
    fn one_axis_report_lists_the_grid_and_every_figure() {
        let case = fixtures::one_axis();
        let (figs, html) = report_of("one-axis", &case);
        check_common(&case, &figs, &html);
        assert!(
            html.contains("<td class=\"l\">1, 10, 100, 1000</td>"),
            "grid values"
        );
        assert!(html.contains("36 present of 36 expected (complete)"));
        // smc failed every run at gain 1000: its metrics are missing, its failures 3/3
        assert!(html.contains("3/3 (100.0 %)<span class=\"sub\">3 diverged</span></td>"));
        assert!(html.contains(&format!("<td class=\"missing\">{MISSING}</td>")));
        assert!(html.contains("No random (Monte Carlo) axes."));
    }

    #[test]
    fn two_axis_report_is_marked_incomplete() {
        let case = fixtures::two_axes();
        let (figs, html) = report_of("two-axes", &case);
        check_common(&case, &figs, &html);
        assert!(html.contains("INCOMPLETE: 35 of 36 expected runs are present"));
        assert!(html.contains("<td class=\"l\">0.8, 1, 1.2</td>"));
        assert!(html.contains("<td class=\"l\">0.0001, 0.001, 0.01, 0.1</td>"));
        assert!(html.contains("1 integrator-failed"));
    }

    #[test]
    fn monte_carlo_report_shows_the_random_axis_and_intervals() {
        let case = fixtures::monte_carlo();
        let (figs, html) = report_of("monte-carlo", &case);
        check_common(&case, &figs, &html);
        assert!(html.contains("<td class=\"l\">uniform(0.8, 1.2), scale</td>"));
        assert!(html.contains("none (one grid point)"));
        assert!(html.contains("5/50 (10.0 %)<span class=\"sub\">5 diverged</span></td>"));
        // R = 50 gives bootstrap intervals: "mean [lo, hi]" cells with n 45 pairs
        assert!(
            html.contains("<span class=\"sub\">n 45 · a&lt;b"),
            "paired n"
        );
        assert!(html.contains("fgstsm&lt;&amp;&gt;tuned</code> (fgstsm)"));
    }

    #[test]
    fn degenerate_report_shows_missing_marks_not_zeros() {
        let case = fixtures::degenerate();
        let (figs, html) = report_of("degenerate", &case);
        check_common(&case, &figs, &html);
        let missing_cells = html
            .matches(&format!("<td class=\"missing\">{MISSING}</td>"))
            .count();
        // every headline metric of every controller (3 × 9 cells)
        assert_eq!(missing_cells, 3 * HEADLINE_METRICS.len());
        let no_pairs =
            format!("<td class=\"missing\">{MISSING}<span class=\"sub\">n 0</span></td>");
        assert_eq!(html.matches(&no_pairs).count(), HEADLINE_METRICS.len());
        assert!(!html.contains("<td>0<span"), "no statistic shown as 0");
    }
}
