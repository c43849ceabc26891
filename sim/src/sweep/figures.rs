//! The figures of a campaign, drawn with plotters into `STEM.png` and `STEM.svg`: a headline
//! metric and the failure rate versus the swept parameter (one numeric grid axis), heat maps of
//! medians and paired differences (two numeric grid axes), empirical CDFs and an
//! error–chattering scatter (Monte Carlo, R > 1), and the failure rate per controller (always).
//!
//! What the figures promise:
//! - every data point is drawn (no decimation): every grid point, every run of a CDF or scatter;
//! - failed runs (diverged, integrator failure) are excluded from the metric figures, and each
//!   caption says how many runs each curve covers;
//! - a missing value is never drawn as 0: it breaks the line and is marked × on the x axis, or
//!   its heat-map cell is grey and hatched, and the caption names it; values that are not
//!   finite are left out and counted; values beyond ±[`AXIS_LIMIT`] are drawn at it (noted);
//! - a figure without any value is a "no data" panel saying why, never an empty axis;
//! - each controller has its own colour, marker and line pattern (solid, dashed, dotted, long
//!   dashes), shown the same in the legend, so curves lying on top of each other stay visible;
//! - log axes only where every value is positive and they span more than 1.5 decades.
//!
//! Text uses the DejaVu Sans font embedded in the binary, registered with plotters' `ab_glyph`
//! backend as in `output/plots.rs`; each controller keeps the per-law colour of those figures.

use std::collections::HashMap;
use std::path::Path;

use controllers::Law;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::columns::HEADLINE_METRICS;
use super::runs::{ParamValue, RunRow, RunStatus, RunTable};
use super::stats::Stats;
use super::summary::{CampaignInfo, GridGroup, SweepSummary};
use crate::SimError;
use crate::output::{AXIS_LIMIT, fmt_num};

/// Metrics drawn as heat maps, CDFs and the scatter: tracking error and chattering.
const ERROR_METRIC: &str = "rms_error_max_rad";
const CHATTER_METRIC: &str = "chattering_index_nm_per_s";

/// A log axis needs its values to span more than this many decades.
const LOG_DECADES: f64 = 1.5;

/// Captions list at most this many missing values, then say how many more.
const MAX_LISTED: usize = 12;

/// One campaign figure: `STEM.png` and `STEM.svg` in the output folder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SweepFigure {
    /// File stem.
    pub stem: String,
    /// Title, drawn at the top of the figure.
    pub title: String,
    /// What is drawn, over which runs, and which values are missing (the report's caption).
    pub caption: String,
}

use crate::output::register_font;

/// Marker shape of a controller (cycled by position, so equal colours stay distinguishable).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shape {
    Circle,
    Square,
    Triangle,
    Cross,
}

const SHAPES: [Shape; 4] = [Shape::Circle, Shape::Square, Shape::Triangle, Shape::Cross];

/// Line pattern of a controller (cycled by position, as in the single-run figures), so that
/// curves lying on top of each other stay visible.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stroke {
    Solid,
    Dashed,
    Dotted,
    LongDash,
}

const STROKES: [Stroke; 4] = [
    Stroke::Solid,
    Stroke::Dashed,
    Stroke::Dotted,
    Stroke::LongDash,
];

impl Stroke {
    /// (on, off) lengths in pixels; `None` for solid.
    fn pattern(self) -> Option<(i32, i32)> {
        match self {
            Stroke::Solid => None,
            Stroke::Dashed => Some((9, 5)),
            Stroke::Dotted => Some((3, 3)),
            Stroke::LongDash => Some((16, 5)),
        }
    }
}

/// How one controller is drawn: colour, marker shape and size, line pattern. Earlier
/// controllers get larger markers, so a later marker on the same spot leaves a rim visible.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Style {
    color: RGBColor,
    shape: Shape,
    stroke: Stroke,
    marker_size: i32,
}

/// The colour of the single-run figures for `law` (`output/plots.rs`), if it is a known law.
fn law_color(law: &str) -> Option<RGBColor> {
    Some(crate::output::law_color(law.parse::<Law>().ok()?))
}

/// Per controller, in campaign order: the law's colour for the first controller of each law, a
/// palette colour for repeats and unknown laws (as the single-run figures), shapes cycling.
fn controller_styles(c: &CampaignInfo) -> Vec<Style> {
    const PALETTE: [RGBColor; 6] = [
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
        RGBColor(188, 189, 34),
    ];
    let mut repeats = 0;
    c.controllers
        .iter()
        .enumerate()
        .map(|(k, ctrl)| {
            let first_of_law = c.controllers[..k].iter().all(|o| o.law != ctrl.law);
            let color = match law_color(&ctrl.law) {
                Some(col) if first_of_law => col,
                _ => {
                    repeats += 1;
                    PALETTE[(repeats - 1) % PALETTE.len()]
                }
            };
            Style {
                color,
                shape: SHAPES[k % SHAPES.len()],
                stroke: STROKES[k % STROKES.len()],
                marker_size: 6 - k.min(2) as i32,
            }
        })
        .collect()
}

/// One controller's curve on an x–y panel.
#[derive(Clone, Debug)]
struct XySeries {
    label: String,
    style: Style,
    /// Polyline pieces: a missing value breaks the line.
    pieces: Vec<Vec<(f64, f64)>>,
    /// Shaded band pieces (x, low, high).
    bands: Vec<Vec<(f64, f64, f64)>>,
    /// Markers, one per data point.
    markers: Vec<(f64, f64)>,
    /// Marker radius (px) and opacity.
    marker_size: i32,
    marker_alpha: f64,
    /// x of the points without a value, marked × on the x axis.
    missing_x: Vec<f64>,
}

impl XySeries {
    fn new(label: &str, style: Style) -> Self {
        Self {
            label: label.to_string(),
            style,
            pieces: Vec::new(),
            bands: Vec::new(),
            markers: Vec::new(),
            marker_size: style.marker_size,
            marker_alpha: 1.0,
            missing_x: Vec::new(),
        }
    }

    fn is_empty(&self) -> bool {
        self.markers.is_empty() && self.pieces.iter().all(Vec::is_empty)
    }

    fn xs(&self) -> impl Iterator<Item = f64> + '_ {
        let lines = self.pieces.iter().flatten().map(|p| p.0);
        let marks = self.markers.iter().map(|p| p.0);
        lines.chain(marks).chain(self.missing_x.iter().copied())
    }

    fn ys(&self) -> impl Iterator<Item = f64> + '_ {
        let lines = self.pieces.iter().flatten().map(|p| p.1);
        let bands = self.bands.iter().flatten().flat_map(|b| [b.1, b.2]);
        lines.chain(bands).chain(self.markers.iter().map(|p| p.1))
    }

    /// Clamps every coordinate to ±[`AXIS_LIMIT`]; true if anything was beyond it.
    fn clamp_to_limit(&mut self) -> bool {
        let mut clipped = false;
        let mut c = |v: &mut f64| {
            if v.abs() > AXIS_LIMIT {
                clipped = true;
                *v = v.clamp(-AXIS_LIMIT, AXIS_LIMIT);
            }
        };
        for p in self.pieces.iter_mut().flatten().chain(&mut self.markers) {
            c(&mut p.0);
            c(&mut p.1);
        }
        for b in self.bands.iter_mut().flatten() {
            c(&mut b.0);
            c(&mut b.1);
            c(&mut b.2);
        }
        self.missing_x.iter_mut().for_each(&mut c);
        clipped
    }
}

/// An x–y panel: curves, bands, markers, scatter points.
#[derive(Clone, Debug)]
struct XyPanel {
    title: String,
    x_label: String,
    y_label: String,
    log_x: bool,
    log_y: bool,
    /// A fixed y range (rates, CDF), else the data's.
    y_fixed: Option<(f64, f64)>,
    series: Vec<XySeries>,
}

/// How heat-map values map to colours.
#[derive(Clone, Copy, Debug, PartialEq)]
enum ColorScale {
    /// Viridis over [lo, hi].
    Linear(f64, f64),
    /// Viridis over [lo, hi] in log10 (0 < lo < hi).
    Log(f64, f64),
    /// Blue–white–red over [−m, m], white at 0.
    Diverging(f64),
}

/// A heat map over a two-axis grid (cells[ix][iy], `None` = missing).
#[derive(Clone, Debug)]
struct HeatPanel {
    title: String,
    x_label: String,
    y_label: String,
    x_ticks: Vec<String>,
    y_ticks: Vec<String>,
    cells: Vec<Vec<Option<f64>>>,
    scale: ColorScale,
    bar_label: String,
}

/// One bar of a bar panel: `percent` `None` = no runs (drawn as text, not as 0 %).
#[derive(Clone, Debug)]
struct Bar {
    label: String,
    color: RGBColor,
    percent: Option<f64>,
    text: String,
}

/// Percentages per controller.
#[derive(Clone, Debug)]
struct BarPanel {
    title: String,
    y_label: String,
    bars: Vec<Bar>,
}

#[derive(Clone, Debug)]
enum Panel {
    Xy(XyPanel),
    Heat(HeatPanel),
    Bars(BarPanel),
    /// Nothing to draw: a framed message saying why.
    NoData {
        title: String,
        message: String,
    },
}

/// A figure as backend-independent data, rendered to both formats.
#[derive(Clone, Debug)]
struct FigureData {
    title: String,
    cols: usize,
    panels: Vec<Panel>,
}

/// A figure's description and its data.
#[derive(Clone, Debug)]
struct Built {
    figure: SweepFigure,
    data: FigureData,
}

fn built(stem: &str, title: &str, caption: String, cols: usize, panels: Vec<Panel>) -> Built {
    Built {
        figure: SweepFigure {
            stem: stem.to_string(),
            title: title.to_string(),
            caption,
        },
        data: FigureData {
            title: title.to_string(),
            cols,
            panels,
        },
    }
}

fn no_data(title: &str, message: &str) -> Panel {
    Panel::NoData {
        title: title.to_string(),
        message: message.to_string(),
    }
}

/// The table and axis label of a headline metric (its column name if it is not one).
fn metric_label(metric: &str) -> &str {
    HEADLINE_METRICS
        .iter()
        .find(|(name, _)| *name == metric)
        .map_or(metric, |(_, label)| label)
}

/// Whether log10 can draw `v`: finite and at least the smallest normal number.
fn log_drawable(v: f64) -> bool {
    v.is_finite() && v >= f64::MIN_POSITIVE
}

/// Whether a log axis suits `values`: there is one, every finite one is positive, and they
/// span more than [`LOG_DECADES`] decades.
fn wants_log(values: impl IntoIterator<Item = f64>) -> bool {
    let (mut lo, mut hi, mut any) = (f64::INFINITY, 0.0_f64, false);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        if !log_drawable(v) {
            return false;
        }
        any = true;
        lo = lo.min(v);
        hi = hi.max(v);
    }
    any && (hi / lo).log10() > LOG_DECADES
}

/// The drawn range of an axis holding `values`: linear, the span padded by 5 % (a constant
/// gets ±5 % of its magnitude, or ±1 around 0); log, the positive values' span padded by 4 %
/// of its decades, or whole decades when that holds no power of ten (plotters labels only
/// those). Non-finite values are ignored, a default range is returned for none, and the result
/// is always finite with lo < hi.
fn axis_range(values: impl IntoIterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        let ok = if log { log_drawable(v) } else { v.is_finite() };
        if ok {
            let v = v.clamp(-AXIS_LIMIT, AXIS_LIMIT);
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if lo > hi {
        return if log { (1e-3, 1.0) } else { (0.0, 1.0) };
    }
    if log {
        let f = 10f64.powf(0.04 * (hi / lo).log10().max(0.5));
        let (a, b) = ((lo / f).max(1e-300), hi * f);
        if a.log10().ceil() <= b.log10().floor() {
            return (a, b);
        }
        let a = 10f64.powf(lo.log10().floor()).max(1e-300);
        let b = 10f64.powf(hi.log10().ceil());
        return if b > a { (a, b) } else { (a, 10.0 * a) };
    }
    let span = hi - lo;
    let mag = lo.abs().max(hi.abs());
    let pad = if span > 1e-9 * mag {
        0.05 * span
    } else if mag > 0.0 {
        0.05 * mag
    } else {
        1.0
    };
    (lo - pad, hi + pad)
}

/// Tick text on a linear axis spanning `span`: scientific (`5e-5`) when `sci`, else the
/// shortest decimal; rounded to 10 significant digits so that binary round-off never shows.
fn linear_tick(v: f64, span: f64, sci: bool) -> String {
    if v == 0.0 || !v.is_finite() || v.abs() <= 1e-9 * span.abs() {
        return "0".into();
    }
    let rounded: f64 = format!("{v:.9e}").parse().unwrap_or(v);
    if sci {
        format!("{rounded:e}")
    } else {
        let text = zmij::Buffer::new().format_finite(rounded).to_string();
        text.strip_suffix(".0").map_or(text.clone(), str::to_string)
    }
}

/// Whether a linear axis over [lo, hi] labels its ticks in scientific form.
fn sci_axis(lo: f64, hi: f64) -> bool {
    let m = lo.abs().max(hi.abs());
    !(1e-3..1e6).contains(&m)
}

/// Tick text on a log axis: mantissa `e` exponent (`1e-3`, `2e-5`).
fn log_tick(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return "0".into();
    }
    let rounded: f64 = format!("{v:.2e}").parse().unwrap_or(v);
    format!("{rounded:e}")
}

/// `items` joined by ", ", at most [`MAX_LISTED`] of them, then how many more.
fn listing(items: &[String]) -> String {
    let shown = items[..items.len().min(MAX_LISTED)].join(", ");
    if items.len() > MAX_LISTED {
        format!("{shown} … and {} more", items.len() - MAX_LISTED)
    } else {
        shown
    }
}

/// Runs of one controller behind a curve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Tally {
    runs: usize,
    failed: usize,
    with_value: usize,
}

impl Tally {
    /// "LABEL: n of N runs (f failed, k completed without a value)".
    fn describe(&self, label: &str) -> String {
        let mut s = format!("{label}: {} of {} runs", self.with_value, self.runs);
        let completed = self.runs - self.failed;
        let mut notes = Vec::new();
        if self.failed > 0 {
            notes.push(format!("{} failed", self.failed));
        }
        if completed > self.with_value {
            notes.push(format!(
                "{} completed without a value",
                completed - self.with_value
            ));
        }
        if !notes.is_empty() {
            s.push_str(&format!(" ({})", notes.join(", ")));
        }
        s
    }
}

/// A point of a curve over the swept parameter: x, the value, the band.
#[derive(Clone, Copy, Debug, PartialEq)]
struct CurvePoint {
    x: f64,
    mid: Option<f64>,
    band: Option<(f64, f64)>,
}

/// Splits `items` into the runs of consecutive `Some`.
fn pieces<T: Copy>(items: impl Iterator<Item = Option<T>>) -> Vec<Vec<T>> {
    let mut out: Vec<Vec<T>> = vec![Vec::new()];
    for item in items {
        match item {
            Some(v) => out.last_mut().map_or((), |p| p.push(v)),
            None if out.last().is_some_and(|p| !p.is_empty()) => out.push(Vec::new()),
            None => {}
        }
    }
    out.retain(|p| !p.is_empty());
    out
}

/// A curve through `points` (sorted by x here), lines broken where a value is missing.
fn curve(label: &str, style: Style, mut points: Vec<CurvePoint>, band: bool) -> XySeries {
    points.sort_by(|a, b| a.x.total_cmp(&b.x));
    let mut s = XySeries::new(label, style);
    s.pieces = pieces(points.iter().map(|p| p.mid.map(|m| (p.x, m))));
    if band {
        s.bands = pieces(
            points
                .iter()
                .map(|p| p.band.filter(|_| p.mid.is_some()).map(|b| (p.x, b.0, b.1))),
        );
    }
    s.markers = points
        .iter()
        .filter_map(|p| p.mid.map(|m| (p.x, m)))
        .collect();
    s.missing_x = points
        .iter()
        .filter(|p| p.mid.is_none())
        .map(|p| p.x)
        .collect();
    s
}

/// The median and 5–95 % band of `st` (each only if finite).
/// Adds "`label` at `axis` = x, …" to `missing` for the points of a curve without a value.
fn note_missing(points: &[CurvePoint], label: &str, axis: &str, missing: &mut Vec<String>) {
    let absent: Vec<String> = points
        .iter()
        .filter(|p| p.mid.is_none())
        .map(|p| ParamValue::Number(p.x).to_string())
        .collect();
    if !absent.is_empty() {
        missing.push(format!("{label} at {axis} = {}", listing(&absent)));
    }
}

fn quantile_point(x: f64, st: Option<&Stats>) -> CurvePoint {
    let finite = |v: Option<f64>| v.filter(|v| v.is_finite());
    let mid = st.and_then(|s| finite(s.q50));
    let band = st.and_then(|s| Some((finite(s.q05)?, finite(s.q95)?)));
    CurvePoint { x, mid, band }
}

/// The single grid axis' value of a group, if it is a finite number.
fn grid_x(g: &GridGroup) -> Option<f64> {
    g.values
        .first()
        .and_then(ParamValue::as_f64)
        .filter(|x| x.is_finite())
}

/// The only grid axis, if there is exactly one and all its values are numbers.
fn one_numeric_axis(c: &CampaignInfo) -> bool {
    c.grid.len() == 1 && c.grid[0].values.iter().all(|v| v.as_f64().is_some())
}

/// Whether there are exactly two grid axes, both with numbers only.
fn two_numeric_axes(c: &CampaignInfo) -> bool {
    c.grid.len() == 2
        && c.grid
            .iter()
            .all(|a| a.values.iter().all(|v| v.as_f64().is_some()))
}

/// Groups whose axis value is not a finite number: not drawn, said in the caption.
fn undrawn_axis_note(s: &SweepSummary) -> Option<String> {
    let bad: Vec<String> = s
        .groups
        .iter()
        .filter(|g| grid_x(g).is_none())
        .filter_map(|g| g.values.first().map(ToString::to_string))
        .collect();
    (!bad.is_empty()).then(|| {
        format!(
            "Grid values that are not finite numbers are not drawn: {}.",
            listing(&bad)
        )
    })
}

/// Log-axis and clipping notes of an x–y panel, for its caption.
fn axis_notes(p: &mut XyPanel) -> Vec<String> {
    let mut notes = Vec::new();
    if p.log_x {
        notes.push(format!(
            "Log x axis: the values are positive and span more than {LOG_DECADES} decades."
        ));
    }
    if p.log_y {
        notes.push(format!(
            "Log y axis: the values are positive and span more than {LOG_DECADES} decades."
        ));
    }
    let clipped = p
        .series
        .iter_mut()
        .fold(false, |acc, s| s.clamp_to_limit() | acc);
    if clipped {
        notes.push(format!(
            "Values beyond ±{AXIS_LIMIT:e} are drawn at ±{AXIS_LIMIT:e}."
        ));
    }
    notes
}

/// A headline metric versus the single numeric grid axis, per controller: median line and
/// markers, the 5–95 % band when R > 1, missing grid points marked × on the x axis.
fn param_metric_figure(s: &SweepSummary, styles: &[Style], metric: &str) -> Built {
    let c = &s.campaign;
    let axis = &c.grid[0];
    let label = metric_label(metric);
    let band = c.replicates > 1;
    let mut series = Vec::new();
    let (mut covered, mut missing) = (Vec::new(), Vec::new());
    for (ctrl, style) in c.controllers.iter().zip(styles) {
        let mut tally = Tally::default();
        let mut points = Vec::new();
        for g in &s.groups {
            let Some(x) = grid_x(g) else { continue };
            let cg = g.controller(&ctrl.label);
            let st = cg.and_then(|cg| cg.metrics.get(metric));
            tally.runs += cg.map_or(0, |cg| cg.runs);
            tally.failed += cg.map_or(0, |cg| cg.failures);
            tally.with_value += st.map_or(0, |st| st.n);
            points.push(quantile_point(x, st));
        }
        note_missing(&points, &ctrl.label, &axis.name, &mut missing);
        covered.push(tally.describe(&ctrl.label));
        series.push(curve(&ctrl.label, *style, points, band));
    }
    let title = format!("{label} versus {}", axis.name);
    let stem = format!("param_{metric}");
    let mut caption = vec![format!(
        "Median of {label} over the completed runs at each value of {} (markers joined by \
         lines){}, per controller. Failed runs (diverged, integrator failure) are excluded.",
        axis.name,
        if band {
            format!(
                ", with the 5–95 % quantile band shaded ({} replicates per point)",
                c.replicates
            )
        } else {
            " (one replicate per point: no band)".to_string()
        }
    )];
    caption.push(format!(
        "Runs with a value / runs present: {}.",
        listing(&covered)
    ));
    if !missing.is_empty() {
        caption.push(format!(
            "Missing (no run present, none completed with a value, or a median that is not \
             finite; × on the x axis, line broken): {}.",
            missing.join("; ")
        ));
    }
    caption.extend(undrawn_axis_note(s));
    if series.iter().all(XySeries::is_empty) {
        caption.push("No value to draw.".into());
        let msg = format!("no grid point has a finite median of {label}");
        return built(&stem, &title, caption.join(" "), 1, vec![no_data("", &msg)]);
    }
    let mut panel = XyPanel {
        title: String::new(),
        x_label: axis.name.clone(),
        y_label: label.to_string(),
        log_x: wants_log(series.iter().flat_map(XySeries::xs)),
        log_y: wants_log(series.iter().flat_map(XySeries::ys)),
        y_fixed: None,
        series,
    };
    caption.extend(axis_notes(&mut panel));
    built(&stem, &title, caption.join(" "), 1, vec![Panel::Xy(panel)])
}

/// The failure rate (0–100 %) versus the single numeric grid axis, per controller.
fn param_failure_figure(s: &SweepSummary, styles: &[Style]) -> Built {
    let c = &s.campaign;
    let axis = &c.grid[0];
    let mut series = Vec::new();
    let (mut counts, mut missing) = (Vec::new(), Vec::new());
    for (ctrl, style) in c.controllers.iter().zip(styles) {
        let (mut runs, mut failed) = (0, 0);
        let mut points = Vec::new();
        for g in &s.groups {
            let Some(x) = grid_x(g) else { continue };
            let cg = g.controller(&ctrl.label);
            runs += cg.map_or(0, |cg| cg.runs);
            failed += cg.map_or(0, |cg| cg.failures);
            let rate = cg.and_then(|cg| cg.failure_rate).map(|f| 100.0 * f);
            points.push(CurvePoint {
                x,
                mid: rate,
                band: None,
            });
        }
        note_missing(&points, &ctrl.label, &axis.name, &mut missing);
        counts.push(format!("{}: {failed} of {runs} runs failed", ctrl.label));
        series.push(curve(&ctrl.label, *style, points, false));
    }
    let title = format!("Failure rate versus {}", axis.name);
    let mut caption = vec![format!(
        "Share of the runs at each value of {} that did not complete (diverged or integrator \
         failure), per controller, out of the {} replicate(s) per point present in runs.csv. \
         In all: {}.",
        axis.name,
        c.replicates,
        listing(&counts)
    )];
    if !missing.is_empty() {
        caption.push(format!(
            "Missing (no run present; × on the x axis, line broken): {}.",
            missing.join("; ")
        ));
    }
    caption.extend(undrawn_axis_note(s));
    let stem = "param_failure_rate";
    if series.iter().all(XySeries::is_empty) {
        let msg = "no run is present at any grid point";
        return built(stem, &title, caption.join(" "), 1, vec![no_data("", msg)]);
    }
    let mut panel = XyPanel {
        title: String::new(),
        x_label: axis.name.clone(),
        y_label: "failure rate (%)".into(),
        log_x: wants_log(series.iter().flat_map(XySeries::xs)),
        log_y: false,
        y_fixed: Some((-3.0, 103.0)),
        series,
    };
    caption.extend(axis_notes(&mut panel));
    built(stem, &title, caption.join(" "), 1, vec![Panel::Xy(panel)])
}

/// The sequential colour scale of `values` (finite ones): log when [`wants_log`], a padded
/// range around a constant, [0, 1] when there are none.
fn sequential_scale(values: &[f64]) -> ColorScale {
    let finite = || values.iter().copied().filter(|v| v.is_finite());
    let lo = finite().fold(f64::INFINITY, f64::min);
    let hi = finite().fold(f64::NEG_INFINITY, f64::max);
    if lo > hi {
        return ColorScale::Linear(0.0, 1.0);
    }
    if wants_log(finite()) {
        return ColorScale::Log(lo, hi);
    }
    if hi > lo {
        return ColorScale::Linear(lo, hi);
    }
    let pad = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
    ColorScale::Linear(lo - pad, hi + pad)
}

/// The diverging scale of `values`: symmetric about 0 over the largest finite magnitude.
fn diverging_scale(values: &[f64]) -> ColorScale {
    let m = values
        .iter()
        .filter(|v| v.is_finite())
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    ColorScale::Diverging(if m > 0.0 { m } else { 1.0 })
}

/// A value per cell of the 2-D grid (cells[ix][iy]) from `get` on each grid group.
fn grid_cells(s: &SweepSummary, get: &dyn Fn(&GridGroup) -> Option<f64>) -> Vec<Vec<Option<f64>>> {
    let c = &s.campaign;
    let (nx, ny) = (c.grid[0].values.len(), c.grid[1].values.len());
    let mut cells = vec![vec![None; ny]; nx];
    for g in &s.groups {
        let Some(gi) = g.grid else { continue };
        let idx = c.grid_indices(gi);
        if let Some(cell) = cells.get_mut(idx[0]).and_then(|col| col.get_mut(idx[1])) {
            *cell = get(g);
        }
    }
    cells
}

/// Drops non-finite cells (listing them with `missing`) and clamps the rest to
/// ±[`AXIS_LIMIT`]; returns the cells, the missing cells' names and whether any was clamped.
fn clean_cells(
    s: &SweepSummary,
    cells: Vec<Vec<Option<f64>>>,
) -> (Vec<Vec<Option<f64>>>, Vec<String>, bool) {
    let c = &s.campaign;
    let mut missing = Vec::new();
    let mut clipped = false;
    let cleaned = cells
        .into_iter()
        .enumerate()
        .map(|(ix, col)| {
            col.into_iter()
                .enumerate()
                .map(|(iy, v)| {
                    let v = v.filter(|v| v.is_finite());
                    if v.is_none() {
                        missing.push(format!(
                            "{} = {}, {} = {}",
                            c.grid[0].name,
                            c.grid[0].values[ix],
                            c.grid[1].name,
                            c.grid[1].values[iy]
                        ));
                    }
                    v.map(|v| {
                        clipped |= v.abs() > AXIS_LIMIT;
                        v.clamp(-AXIS_LIMIT, AXIS_LIMIT)
                    })
                })
                .collect()
        })
        .collect();
    (cleaned, missing, clipped)
}

/// A heat panel over the two grid axes.
fn heat_panel(
    s: &SweepSummary,
    title: &str,
    cells: Vec<Vec<Option<f64>>>,
    scale: ColorScale,
    bar_label: &str,
) -> HeatPanel {
    let c = &s.campaign;
    let ticks = |k: usize| c.grid[k].values.iter().map(ToString::to_string).collect();
    HeatPanel {
        title: title.to_string(),
        x_label: c.grid[0].name.clone(),
        y_label: c.grid[1].name.clone(),
        x_ticks: ticks(0),
        y_ticks: ticks(1),
        cells,
        scale,
        bar_label: bar_label.to_string(),
    }
}

/// A heat-map figure of a grid without points (an axis without values).
fn empty_grid_figure(stem: &str, title: &str) -> Built {
    let caption = "The grid has no points: an axis has no values.".to_string();
    built(
        stem,
        title,
        caption,
        1,
        vec![no_data("", "the grid has no points")],
    )
}

/// Columns of a figure of `n` heat panels.
fn heat_cols(n: usize) -> usize {
    n.clamp(1, 2)
}

/// The median of `metric` per controller over the 2-D grid, one panel per controller on one
/// shared colour scale; missing cells grey and hatched.
fn heat_metric_figure(s: &SweepSummary, metric: &str) -> Built {
    let c = &s.campaign;
    let label = metric_label(metric);
    let (ax, ay) = (&c.grid[0].name, &c.grid[1].name);
    let title = format!("Median {label} over {ax} × {ay}");
    let stem = format!("heat_{metric}");
    if c.grid_points() == 0 {
        return empty_grid_figure(&stem, &title);
    }
    let mut per_ctrl = Vec::new();
    let (mut missing, mut covered) = (Vec::new(), Vec::new());
    let mut clipped = false;
    for ctrl in &c.controllers {
        let median = |g: &GridGroup| {
            g.controller(&ctrl.label)
                .and_then(|cg| cg.metrics.get(metric))
                .and_then(|st| st.q50)
        };
        let (cells, absent, clip) = clean_cells(s, grid_cells(s, &median));
        clipped |= clip;
        if !absent.is_empty() {
            missing.push(format!(
                "{}: {} cell(s) ({})",
                ctrl.label,
                absent.len(),
                listing(&absent)
            ));
        }
        covered.push(controller_tally(s, &ctrl.label, metric).describe(&ctrl.label));
        per_ctrl.push((ctrl.label.clone(), cells));
    }
    let values: Vec<f64> = per_ctrl
        .iter()
        .flat_map(|(_, cells)| cells.iter().flatten().flatten().copied())
        .collect();
    let scale = sequential_scale(&values);
    let mut caption = vec![format!(
        "Median of {label} over the completed runs of each grid point ({} replicate(s) per \
         point), one panel per controller on one shared colour scale{}. Failed runs are \
         excluded. Runs with a value / runs present: {}.",
        c.replicates,
        if matches!(scale, ColorScale::Log(..)) {
            format!(" (log: the values span more than {LOG_DECADES} decades)")
        } else {
            String::new()
        },
        listing(&covered)
    )];
    caption.push(if missing.is_empty() {
        "No cell is missing.".to_string()
    } else {
        format!(
            "Grey hatched cells are missing (no run present, none completed with a value, or \
             a median that is not finite): {}.",
            missing.join("; ")
        )
    });
    if clipped {
        caption.push(format!(
            "Values beyond ±{AXIS_LIMIT:e} are drawn at ±{AXIS_LIMIT:e}."
        ));
    }
    if per_ctrl.is_empty() {
        let panel = no_data("", "the campaign has no controllers");
        return built(&stem, &title, caption.join(" "), 1, vec![panel]);
    }
    let n = per_ctrl.len();
    let panels = per_ctrl
        .into_iter()
        .map(|(name, cells)| Panel::Heat(heat_panel(s, &name, cells, scale, label)))
        .collect();
    built(&stem, &title, caption.join(" "), heat_cols(n), panels)
}

/// Runs of controller `label` over all grid groups, with the number that have `metric`.
fn controller_tally(s: &SweepSummary, label: &str, metric: &str) -> Tally {
    let mut t = Tally::default();
    for cg in s.groups.iter().filter_map(|g| g.controller(label)) {
        t.runs += cg.runs;
        t.failed += cg.failures;
        t.with_value += cg.metrics.get(metric).map_or(0, |st| st.n);
    }
    t
}

/// The mean paired difference a − b of `metric` over the 2-D grid, one panel per pair, each on
/// its own colour scale symmetric about 0.
fn heat_pair_figure(s: &SweepSummary, metric: &str) -> Built {
    let c = &s.campaign;
    let label = metric_label(metric);
    let (ax, ay) = (&c.grid[0].name, &c.grid[1].name);
    let title = format!("Paired difference a − b of {label} over {ax} × {ay}");
    let stem = format!("heat_diff_{metric}");
    if c.grid_points() == 0 {
        return empty_grid_figure(&stem, &title);
    }
    let (mut panels, mut missing, mut counts) = (Vec::new(), Vec::new(), Vec::new());
    let mut clipped = false;
    for (p, [a, b]) in c.pairs.iter().enumerate() {
        let mean = |g: &GridGroup| {
            g.pairs
                .get(p)
                .and_then(|pg| pg.metrics.get(metric))
                .and_then(|d| d.mean)
        };
        let pairs_n: usize = s
            .groups
            .iter()
            .filter_map(|g| g.pairs.get(p).and_then(|pg| pg.metrics.get(metric)))
            .map(|d| d.n)
            .sum();
        counts.push(format!("{a} − {b}: {pairs_n} pairs"));
        let (cells, absent, clip) = clean_cells(s, grid_cells(s, &mean));
        clipped |= clip;
        if !absent.is_empty() {
            missing.push(format!(
                "{a} − {b}: {} cell(s) ({})",
                absent.len(),
                listing(&absent)
            ));
        }
        let values: Vec<f64> = cells.iter().flatten().flatten().copied().collect();
        let scale = diverging_scale(&values);
        let bar = format!("mean {label}, a − b");
        panels.push(Panel::Heat(heat_panel(
            s,
            &format!("a = {a}, b = {b}"),
            cells,
            scale,
            &bar,
        )));
    }
    let mut caption = vec![format!(
        "Mean paired difference a − b of {label} per grid point, over the replicates where both \
         controllers completed (same plant, disturbance and noise draws; {} replicate(s) per \
         point). Blue: a lower than b; red: a higher; white: no difference; each panel's \
         colour scale is symmetric about 0. Pairs in all: {}.",
        c.replicates,
        listing(&counts)
    )];
    caption.push(if missing.is_empty() {
        "No cell is missing.".to_string()
    } else {
        format!(
            "Grey hatched cells are missing (no sample where both completed with a value, or \
             a mean that is not finite): {}.",
            missing.join("; ")
        )
    });
    if clipped {
        caption.push(format!(
            "Values beyond ±{AXIS_LIMIT:e} are drawn at ±{AXIS_LIMIT:e}."
        ));
    }
    let n = panels.len();
    built(&stem, &title, caption.join(" "), heat_cols(n), panels)
}

/// The rows of each campaign controller (in campaign order), in one pass over the table.
fn rows_by_controller<'a>(c: &CampaignInfo, table: &'a RunTable) -> Vec<Vec<&'a RunRow>> {
    let index: HashMap<&str, usize> = c
        .controllers
        .iter()
        .enumerate()
        .map(|(k, ctrl)| (ctrl.label.as_str(), k))
        .collect();
    let mut out = vec![Vec::new(); c.controllers.len()];
    for r in &table.rows {
        if let Some(&k) = index.get(r.controller.as_str()) {
            out[k].push(r);
        }
    }
    out
}

/// The values of one metric over one controller's runs, sorted by kind.
#[derive(Clone, Debug, Default, PartialEq)]
struct RunValues {
    runs: usize,
    failed: usize,
    /// Completed runs without the metric.
    absent: usize,
    nan: usize,
    neg_inf: usize,
    pos_inf: usize,
    /// Finite values, ascending.
    finite: Vec<f64>,
}

impl RunValues {
    fn of(rows: &[&RunRow], column: Option<usize>) -> Self {
        let mut v = RunValues {
            runs: rows.len(),
            ..RunValues::default()
        };
        for r in rows {
            if r.status != RunStatus::Completed {
                v.failed += 1;
                continue;
            }
            match column.and_then(|k| r.metrics.get(k).copied().flatten()) {
                None => v.absent += 1,
                Some(x) if x.is_nan() => v.nan += 1,
                Some(x) if x == f64::INFINITY => v.pos_inf += 1,
                Some(x) if x == f64::NEG_INFINITY => v.neg_inf += 1,
                Some(x) => v.finite.push(x),
            }
        }
        v.finite.sort_by(f64::total_cmp);
        v
    }

    /// The caption fragment: how many runs the curve covers, and what was left out.
    fn describe(&self, label: &str) -> String {
        let drawn = self.finite.len() + self.pos_inf + self.neg_inf;
        let mut notes = Vec::new();
        if self.failed > 0 {
            notes.push(format!("{} failed", self.failed));
        }
        if self.absent > 0 {
            notes.push(format!("{} completed without a value", self.absent));
        }
        if self.nan > 0 {
            notes.push(format!("{} NaN left out", self.nan));
        }
        if self.pos_inf + self.neg_inf > 0 {
            notes.push(format!(
                "{} infinite, counted beyond the axis ends",
                self.pos_inf + self.neg_inf
            ));
        }
        let notes = if notes.is_empty() {
            String::new()
        } else {
            format!(" ({})", notes.join(", "))
        };
        format!("{label}: {drawn} of {} runs{notes}", self.runs)
    }

    /// The ECDF step curve: for the i-th smallest value x_i, (x_i, (m + i)/n) and
    /// (x_i, (m + i + 1)/n), with m runs at −∞ and n counting the infinite values too (+∞ keeps
    /// the curve below 1). Two vertices per run: every run is drawn.
    fn ecdf(&self) -> Vec<(f64, f64)> {
        let n = (self.finite.len() + self.neg_inf + self.pos_inf) as f64;
        let m = self.neg_inf as f64;
        self.finite
            .iter()
            .enumerate()
            .flat_map(|(i, &x)| [(x, (m + i as f64) / n), (x, (m + i as f64 + 1.0) / n)])
            .collect()
    }
}

/// "pooling all G grid points" when there is more than one.
fn pooling_note(c: &CampaignInfo) -> String {
    if c.grid_points() > 1 {
        format!(
            ", pooling all {} grid points ({} replicates each)",
            c.grid_points(),
            c.replicates
        )
    } else {
        String::new()
    }
}

/// The empirical CDF of `metric` per controller over every completed run in the table.
fn cdf_figure(s: &SweepSummary, table: &RunTable, styles: &[Style], metric: &str) -> Built {
    let c = &s.campaign;
    let label = metric_label(metric);
    let column = table.metrics.iter().position(|m| m == metric);
    let by_ctrl = rows_by_controller(c, table);
    let mut series = Vec::new();
    let mut covered = Vec::new();
    for ((ctrl, style), rows) in c.controllers.iter().zip(styles).zip(&by_ctrl) {
        let v = RunValues::of(rows, column);
        covered.push(v.describe(&ctrl.label));
        let mut line = XySeries::new(&ctrl.label, *style);
        let steps = v.ecdf();
        if !steps.is_empty() {
            line.pieces = vec![steps];
        }
        series.push(line);
    }
    let title = format!("Empirical CDF of {label}");
    let stem = format!("cdf_{metric}");
    let mut caption = vec![format!(
        "Empirical cumulative distribution of {label} per controller: the share of runs with a \
         value ≤ x, one step per run, over all completed runs in runs.csv{}. Failed runs are \
         excluded. Runs drawn / runs present: {}.",
        pooling_note(c),
        listing(&covered)
    )];
    if column.is_none() {
        caption.push(format!("runs.csv has no column {metric}."));
    }
    if series.iter().all(XySeries::is_empty) {
        let msg = format!("no completed run has a finite value of {label}");
        return built(&stem, &title, caption.join(" "), 1, vec![no_data("", &msg)]);
    }
    let mut panel = XyPanel {
        title: String::new(),
        x_label: label.to_string(),
        y_label: "share of runs ≤ x".into(),
        log_x: wants_log(series.iter().flat_map(XySeries::xs)),
        log_y: false,
        y_fixed: Some((-0.02, 1.02)),
        series,
    };
    caption.extend(axis_notes(&mut panel));
    built(&stem, &title, caption.join(" "), 1, vec![Panel::Xy(panel)])
}

/// Tracking error against chattering, one point per completed run, one colour per controller.
fn scatter_figure(s: &SweepSummary, table: &RunTable, styles: &[Style]) -> Built {
    let c = &s.campaign;
    let col = |m: &str| table.metrics.iter().position(|n| n == m);
    let (kx, ky) = (col(ERROR_METRIC), col(CHATTER_METRIC));
    let by_ctrl = rows_by_controller(c, table);
    let mut series = Vec::new();
    let mut covered = Vec::new();
    for ((ctrl, style), rows) in c.controllers.iter().zip(styles).zip(&by_ctrl) {
        let value =
            |r: &RunRow, k: Option<usize>| k.and_then(|k| r.metrics.get(k).copied().flatten());
        let completed = rows.iter().filter(|r| r.status == RunStatus::Completed);
        let points: Vec<(f64, f64)> = completed
            .clone()
            .filter_map(|r| Some((value(r, kx)?, value(r, ky)?)))
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let done = completed.count();
        let mut note = format!("{}: {} of {} runs", ctrl.label, points.len(), rows.len());
        let mut left_out = Vec::new();
        if rows.len() > done {
            left_out.push(format!("{} failed", rows.len() - done));
        }
        if done > points.len() {
            left_out.push(format!(
                "{} completed without both values finite",
                done - points.len()
            ));
        }
        if !left_out.is_empty() {
            note.push_str(&format!(" ({})", left_out.join(", ")));
        }
        covered.push(note);
        let mut dots = XySeries::new(&ctrl.label, *style);
        dots.markers = points;
        dots.marker_size = 3;
        dots.marker_alpha = 0.6;
        series.push(dots);
    }
    let title = "Tracking error versus chattering, every completed run";
    let stem = "scatter_error_chattering";
    let (lx, ly) = (metric_label(ERROR_METRIC), metric_label(CHATTER_METRIC));
    let mut caption = vec![format!(
        "{lx} against {ly}, one point per completed run{}, one colour and marker per \
         controller. Failed runs and runs without both values finite are not drawn. Runs drawn \
         / runs present: {}.",
        pooling_note(c),
        listing(&covered)
    )];
    if series.iter().all(XySeries::is_empty) {
        let msg = "no completed run has both values finite";
        return built(stem, title, caption.join(" "), 1, vec![no_data("", msg)]);
    }
    let mut panel = XyPanel {
        title: String::new(),
        x_label: lx.to_string(),
        y_label: ly.to_string(),
        log_x: wants_log(series.iter().flat_map(XySeries::xs)),
        log_y: wants_log(series.iter().flat_map(XySeries::ys)),
        y_fixed: None,
        series,
    };
    caption.extend(axis_notes(&mut panel));
    built(stem, title, caption.join(" "), 1, vec![Panel::Xy(panel)])
}

/// The group that pools every run: the pool of grid points, or the only grid point.
fn pooled_group(s: &SweepSummary) -> Option<&GridGroup> {
    s.pooled
        .as_ref()
        .or_else(|| (s.groups.len() == 1).then(|| &s.groups[0]))
}

/// The failure rate per controller over every run, as bars labelled "failed/runs".
fn failure_bar_figure(s: &SweepSummary, styles: &[Style]) -> Built {
    let c = &s.campaign;
    let title = "Failure rate per controller";
    let stem = "failure_rate";
    let group = pooled_group(s);
    let mut bars = Vec::new();
    let mut notes = Vec::new();
    for (ctrl, style) in c.controllers.iter().zip(styles) {
        let cg = group.and_then(|g| g.controller(&ctrl.label));
        let (runs, failed) = cg.map_or((0, 0), |cg| (cg.runs, cg.failures));
        let statuses: Vec<String> = cg
            .into_iter()
            .flat_map(|cg| &cg.statuses)
            .filter(|(name, _)| name.as_str() != RunStatus::Completed.name())
            .map(|(name, n)| format!("{n} {name}"))
            .collect();
        let percent = cg.and_then(|cg| cg.failure_rate).map(|f| 100.0 * f);
        notes.push(match percent {
            Some(p) if statuses.is_empty() => {
                format!("{}: {failed} of {runs} ({} %)", ctrl.label, fmt_num(p))
            }
            Some(p) => format!(
                "{}: {failed} of {runs} ({} %: {})",
                ctrl.label,
                fmt_num(p),
                statuses.join(", ")
            ),
            None => format!("{}: no runs present", ctrl.label),
        });
        bars.push(Bar {
            label: ctrl.label.clone(),
            color: style.color,
            percent,
            text: if percent.is_some() {
                format!("{failed}/{runs}")
            } else {
                "no runs".into()
            },
        });
    }
    let scope = if c.grid_points() > 1 {
        format!(
            "pooled over all {} grid points × {} replicate(s)",
            c.grid_points(),
            c.replicates
        )
    } else {
        format!("over the {} replicate(s)", c.replicates)
    };
    let caption = format!(
        "Share of runs that did not complete (diverged or integrator failure) per controller, \
         {scope}, as present in runs.csv ({} of {} expected runs); each bar is labelled \
         failed/runs. {}. A controller without runs is marked \"no runs\", not 0 %.",
        s.runs_present,
        s.runs_expected,
        if notes.is_empty() {
            "No controllers".to_string()
        } else {
            listing(&notes)
        }
    );
    let panel = if bars.is_empty() {
        no_data("", "the campaign has no controllers")
    } else {
        Panel::Bars(BarPanel {
            title: String::new(),
            y_label: "failure rate (%)".into(),
            bars,
        })
    };
    built(stem, title, caption, 1, vec![panel])
}

/// Every figure of the campaign, in report order (see the module docs for which and when).
fn build_figures(s: &SweepSummary, table: &RunTable) -> Vec<Built> {
    let c = &s.campaign;
    let styles = controller_styles(c);
    let mut out = Vec::new();
    if one_numeric_axis(c) {
        for (metric, _) in HEADLINE_METRICS {
            out.push(param_metric_figure(s, &styles, metric));
        }
        out.push(param_failure_figure(s, &styles));
    }
    if two_numeric_axes(c) {
        for metric in [ERROR_METRIC, CHATTER_METRIC] {
            out.push(heat_metric_figure(s, metric));
        }
        if !c.pairs.is_empty() {
            for metric in [ERROR_METRIC, CHATTER_METRIC] {
                out.push(heat_pair_figure(s, metric));
            }
        }
    }
    if c.replicates > 1 {
        for metric in [ERROR_METRIC, CHATTER_METRIC] {
            out.push(cdf_figure(s, table, &styles, metric));
        }
        out.push(scatter_figure(s, table, &styles));
    }
    out.push(failure_bar_figure(s, &styles));
    out
}

/// Draws every figure of the campaign `summary` (with its runs `table`) into `dir` as
/// `STEM.png` and `STEM.svg`, and returns them in report order:
/// - one numeric grid axis: each headline metric versus it (median, 5–95 % band when R > 1),
///   then the failure rate versus it;
/// - two numeric grid axes: heat maps of the median tracking error and chattering per
///   controller, and of their mean paired differences per pair;
/// - R > 1: empirical CDFs of tracking error and chattering, and their scatter, per controller
///   over all completed runs;
/// - always: the failure rate per controller over all runs.
///
/// # Errors
/// [`SimError::Plot`] naming the file when plotters fails (e.g. `dir` is not writable).
pub fn write_figures(
    dir: &Path,
    summary: &SweepSummary,
    table: &RunTable,
) -> Result<Vec<SweepFigure>, SimError> {
    if !register_font() {
        return Err(SimError::Plot {
            path: dir.to_path_buf(),
            message: "the embedded font could not be loaded".into(),
        });
    }
    let figures = build_figures(summary, table);
    for b in &figures {
        render_files(dir, b)?;
    }
    Ok(figures.into_iter().map(|b| b.figure).collect())
}

/// Renders one figure to `STEM.png` and `STEM.svg` in `dir`.
fn render_files(dir: &Path, b: &Built) -> Result<(), SimError> {
    let size = size_of(&b.data);
    let png = dir.join(format!("{}.png", b.figure.stem));
    render(BitMapBackend::new(&png, size).into_drawing_area(), &b.data).map_err(|message| {
        SimError::Plot {
            path: png.clone(),
            message,
        }
    })?;
    let svg = dir.join(format!("{}.svg", b.figure.stem));
    render(SVGBackend::new(&svg, size).into_drawing_area(), &b.data).map_err(|message| {
        SimError::Plot {
            path: svg.clone(),
            message,
        }
    })
}

/// Pixel size of a figure: 1100 × 640 for one panel (800 × 640 for one heat map), 640 × 520
/// per heat panel.
fn size_of(data: &FigureData) -> (u32, u32) {
    let n = data.panels.len().max(1);
    match data.panels.first() {
        Some(Panel::Heat(_)) if n == 1 => return (800, 640),
        _ if n == 1 => return (1100, 640),
        _ => {}
    }
    let cols = data.cols.clamp(1, n);
    let rows = n.div_ceil(cols);
    (640 * cols as u32, 520 * rows as u32 + 50)
}

type DrawResult = Result<(), String>;

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn render<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, data: &FigureData) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    let (w, _) = root.dim_in_pixel();
    let (title, size) = fit_title(&root, &data.title, w as i32 - 24);
    let inner = root.titled(&title, ("sans-serif", size)).map_err(err)?;
    let n = data.panels.len().max(1);
    let cols = data.cols.clamp(1, n);
    let areas = inner.split_evenly((n.div_ceil(cols), cols));
    for (area, panel) in areas.iter().zip(&data.panels) {
        match panel {
            Panel::Xy(p) => draw_xy(area, p)?,
            Panel::Heat(p) => draw_heat(area, p)?,
            Panel::Bars(p) => draw_bars(area, p)?,
            Panel::NoData { title, message } => draw_no_data(area, title, message)?,
        }
    }
    root.present().map_err(err)
}

/// The title and its font size: 22 px, smaller (down to 13 px) when that is wider than
/// `width`, and cut with an ellipsis only when even 13 px is too wide.
fn fit_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    width: i32,
) -> (String, f64) {
    for size in (13..=22).rev().map(f64::from) {
        if text_width(area, title, size) <= width {
            return (title.to_string(), size);
        }
    }
    let mut n = title.chars().count();
    while n > 1 && text_width(area, &truncate(title, n), 13.0) > width {
        n -= 1;
    }
    (truncate(title, n), 13.0)
}

/// A marker of `shape` at `at`, radius `size` px.
fn marker<'a, DB: DrawingBackend + 'a, C: Clone + 'a>(
    at: C,
    shape: Shape,
    size: i32,
    style: ShapeStyle,
) -> DynElement<'a, DB, C> {
    let here = EmptyElement::at(at);
    match shape {
        Shape::Circle => (here + Circle::new((0, 0), size, style)).into_dyn(),
        Shape::Square => (here + Rectangle::new([(-size, -size), (size, size)], style)).into_dyn(),
        Shape::Triangle => (here + TriangleMarker::new((0, 0), size + 1, style)).into_dyn(),
        Shape::Cross => (here + Cross::new((0, 0), size, style.stroke_width(2))).into_dyn(),
    }
}

/// Width in pixels of `text` in `font` on `area` (an estimate of 7 px per char on failure).
fn text_width<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, text: &str, size: f64) -> i32 {
    let style = TextStyle::from(("sans-serif", size).into_font());
    area.estimate_text_size(text, &style)
        .map_or(7 * text.chars().count() as i32, |(w, _)| w as i32)
}

/// `text` cut to `max` characters with an ellipsis.
fn truncate(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        text.to_string()
    } else {
        let cut: String = text.chars().take(max.saturating_sub(1)).collect();
        format!("{cut}…")
    }
}

fn draw_xy<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &XyPanel) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let legend: Vec<LegendEntry> = p
        .series
        .iter()
        .map(|s| LegendEntry {
            label: if s.is_empty() {
                format!("{} (no data)", s.label)
            } else {
                s.label.clone()
            },
            style: s.style,
            line: s.is_empty() || !s.pieces.is_empty(),
            marker: s.is_empty() || !s.markers.is_empty(),
        })
        .collect();
    let (w, _) = area.dim_in_pixel();
    let widest = legend
        .iter()
        .map(|e| text_width(area, &e.label, 13.0))
        .max()
        .unwrap_or(0);
    let legend_w = (widest + 60).clamp(120, (w as i32) / 3);
    let (plot, side) = area.split_horizontally(w as i32 - legend_w);
    let (x0, x1) = axis_range(p.series.iter().flat_map(XySeries::xs), p.log_x);
    let (y0, y1) = p
        .y_fixed
        .unwrap_or_else(|| axis_range(p.series.iter().flat_map(XySeries::ys), p.log_y));
    let (xs, ys) = (sci_axis(x0, x1), sci_axis(y0, y1));
    let x_fmt = move |v: &f64| {
        if p.log_x {
            log_tick(*v)
        } else {
            linear_tick(*v, x1 - x0, xs)
        }
    };
    let y_fmt = move |v: &f64| {
        if p.log_y {
            log_tick(*v)
        } else {
            linear_tick(*v, y1 - y0, ys)
        }
    };
    let fmts: Formatters = (&x_fmt, &y_fmt);
    match (p.log_x, p.log_y) {
        (false, false) => xy_chart(&plot, p, x0..x1, y0..y1, fmts, y0),
        (true, false) => xy_chart(&plot, p, (x0..x1).log_scale(), y0..y1, fmts, y0),
        (false, true) => xy_chart(&plot, p, x0..x1, (y0..y1).log_scale(), fmts, y0),
        (true, true) => xy_chart(
            &plot,
            p,
            (x0..x1).log_scale(),
            (y0..y1).log_scale(),
            fmts,
            y0,
        ),
    }?;
    draw_legend(&side, &legend, legend_w)
}

/// Tick label formatters of the x and y axes.
type Formatters<'a> = (&'a dyn Fn(&f64) -> String, &'a dyn Fn(&f64) -> String);

/// Draws the axes, bands, lines, markers and missing marks of `p` on coordinates `xr` × `yr`;
/// missing values are marked × just above `bottom` (the y range's lower end).
fn xy_chart<DB, X, Y>(
    area: &DrawingArea<DB, Shift>,
    p: &XyPanel,
    xr: X,
    yr: Y,
    (x_fmt, y_fmt): Formatters,
    bottom: f64,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let mut b = ChartBuilder::on(area);
    b.margin(10).x_label_area_size(50).y_label_area_size(90);
    if !p.title.is_empty() {
        b.caption(&p.title, ("sans-serif", 16));
    }
    let mut chart = b.build_cartesian_2d(xr, yr).map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .max_light_lines(4)
        .x_label_formatter(x_fmt)
        .y_label_formatter(y_fmt)
        .draw()
        .map_err(err)?;
    for s in &p.series {
        let shade = s.style.color.mix(0.18);
        for band in &s.bands {
            if band.len() == 1 {
                let (x, lo, hi) = band[0];
                let bar = PathElement::new(vec![(x, lo), (x, hi)], shade.stroke_width(10));
                chart.draw_series(std::iter::once(bar)).map_err(err)?;
                continue;
            }
            let upper = band.iter().map(|b| (b.0, b.2));
            let lower = band.iter().rev().map(|b| (b.0, b.1));
            let polygon = Polygon::new(upper.chain(lower).collect::<Vec<_>>(), shade.filled());
            chart.draw_series(std::iter::once(polygon)).map_err(err)?;
        }
    }
    for s in &p.series {
        let stroke = s.style.color.stroke_width(2);
        for piece in &s.pieces {
            let points = piece.iter().copied();
            match s.style.stroke.pattern() {
                None => chart.draw_series(LineSeries::new(points, stroke)),
                Some((on, off)) => {
                    chart.draw_series(DashedLineSeries::new(points, on, off, stroke))
                }
            }
            .map_err(err)?;
        }
        let fill = s.style.color.mix(s.marker_alpha).filled();
        let size = s.marker_size;
        let at = s.markers.iter().map(|&at| EmptyElement::at(at));
        match s.style.shape {
            Shape::Circle => chart.draw_series(at.map(|e| e + Circle::new((0, 0), size, fill))),
            Shape::Square => chart
                .draw_series(at.map(|e| e + Rectangle::new([(-size, -size), (size, size)], fill))),
            Shape::Triangle => {
                chart.draw_series(at.map(|e| e + TriangleMarker::new((0, 0), size + 1, fill)))
            }
            Shape::Cross => {
                chart.draw_series(at.map(|e| e + Cross::new((0, 0), size, fill.stroke_width(2))))
            }
        }
        .map_err(err)?;
        let cross = s.style.color.stroke_width(2);
        chart
            .draw_series(
                s.missing_x
                    .iter()
                    .map(|&x| EmptyElement::at((x, bottom)) + Cross::new((0, -7), 5, cross)),
            )
            .map_err(err)?;
    }
    Ok(())
}

/// One legend line: the label and what the series draws (a line, markers, or both).
struct LegendEntry {
    label: String,
    style: Style,
    line: bool,
    marker: bool,
}

/// The legend beside a panel: per controller its line and/or marker, and its label.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    width: i32,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let font = ("sans-serif", 13).into_font();
    let max_chars = ((width - 50) / 7).max(4) as usize;
    for (i, e) in entries.iter().enumerate() {
        let (y, st) = (60 + 24 * i as i32, e.style);
        if e.line {
            let ends = [(4, y), (38, y)];
            let stroke = st.color.stroke_width(2);
            match st.stroke.pattern() {
                None => area.draw(&PathElement::new(ends, stroke)),
                Some((on, off)) => area.draw(&DashedPathElement::new(ends, on, off, stroke)),
            }
            .map_err(err)?;
        }
        if e.marker {
            let m = marker::<DB, (i32, i32)>((21, y), st.shape, 4, st.color.filled());
            area.draw(&m).map_err(err)?;
        }
        let text = Text::new(
            truncate(&e.label, max_chars),
            (44, y),
            font.clone()
                .into_text_style(area)
                .pos(Pos::new(HPos::Left, VPos::Center)),
        );
        area.draw(&text).map_err(err)?;
    }
    Ok(())
}

/// Viridis at t ∈ [0, 1] (five stops, linear between them).
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    interpolate(&STOPS, t)
}

/// Blue–white–red at t ∈ [0, 1], white at 0.5.
fn diverging(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (33.0, 102.0, 172.0),
        (103.0, 169.0, 207.0),
        (247.0, 247.0, 247.0),
        (239.0, 138.0, 98.0),
        (178.0, 24.0, 43.0),
    ];
    interpolate(&STOPS, t)
}

fn interpolate(stops: &[(f64, f64, f64)], t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let h = t * (stops.len() - 1) as f64;
    let k = (h.floor() as usize).min(stops.len() - 2);
    let f = h - k as f64;
    let (a, b) = (stops[k], stops[k + 1]);
    let mix = |x: f64, y: f64| (x + f * (y - x)).round().clamp(0.0, 255.0) as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

impl ColorScale {
    /// The value at position t ∈ [0, 1] of the scale.
    fn value_at(self, t: f64) -> f64 {
        match self {
            ColorScale::Linear(lo, hi) => lo + t * (hi - lo),
            ColorScale::Log(lo, hi) => lo * (hi / lo).powf(t),
            ColorScale::Diverging(m) => m * (2.0 * t - 1.0),
        }
    }

    /// The position in [0, 1] of `v` (clamped; NaN in the middle).
    fn position(self, v: f64) -> f64 {
        if v.is_nan() {
            return 0.5;
        }
        let t = match self {
            ColorScale::Linear(lo, hi) => (v - lo) / (hi - lo),
            ColorScale::Log(lo, hi) => (v.max(lo) / lo).ln() / (hi / lo).ln(),
            ColorScale::Diverging(m) => 0.5 * (v / m + 1.0),
        };
        if t.is_nan() { 0.5 } else { t.clamp(0.0, 1.0) }
    }

    fn color_at(self, t: f64) -> RGBColor {
        match self {
            ColorScale::Diverging(_) => diverging(t),
            _ => viridis(t),
        }
    }

    fn color_of(self, v: f64) -> RGBColor {
        self.color_at(self.position(v))
    }

    fn bounds(self) -> (f64, f64) {
        (self.value_at(0.0), self.value_at(1.0))
    }
}

/// Black or white, whichever reads on `bg`.
fn text_color_on(bg: RGBColor) -> RGBColor {
    let l = 0.299 * f64::from(bg.0) + 0.587 * f64::from(bg.1) + 0.114 * f64::from(bg.2);
    if l > 140.0 { BLACK } else { WHITE }
}

const MISSING_FILL: RGBColor = RGBColor(215, 215, 215);
const HATCH: RGBColor = RGBColor(120, 120, 120);

/// Hatch lines x + y = ix + iy + d (d = 0.25, 0.5, …, 1.75) clipped to cell (ix, iy).
fn hatch(ix: f64, iy: f64) -> Vec<PathElement<(f64, f64)>> {
    (1..8)
        .map(|k| {
            let d = 0.25 * f64::from(k);
            let pts = if d <= 1.0 {
                vec![(ix + d, iy), (ix, iy + d)]
            } else {
                vec![(ix + 1.0, iy + d - 1.0), (ix + d - 1.0, iy + 1.0)]
            };
            PathElement::new(pts, HATCH.stroke_width(1))
        })
        .collect()
}

fn draw_heat<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &HeatPanel) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (w, _) = area.dim_in_pixel();
    let (cells_area, bar_area) = area.split_horizontally(w as i32 - 118);
    let (nx, ny) = (p.x_ticks.len().max(1), p.y_ticks.len().max(1));
    let widest_y = p
        .y_ticks
        .iter()
        .map(|t| text_width(area, t, 12.0))
        .max()
        .unwrap_or(10);
    let widest_x = p
        .x_ticks
        .iter()
        .map(|t| text_width(area, t, 12.0))
        .max()
        .unwrap_or(10);
    let mut b = ChartBuilder::on(&cells_area);
    b.margin(8)
        .x_label_area_size(52)
        .y_label_area_size(widest_y.clamp(20, 160) + 40);
    let all_missing = p.cells.iter().flatten().all(Option::is_none);
    let title = if all_missing {
        format!("{} — no data", p.title)
    } else {
        p.title.clone()
    };
    b.caption(&title, ("sans-serif", 16));
    let mut chart = b
        .build_cartesian_2d(0f64..nx as f64, 0f64..ny as f64)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(0)
        .y_labels(0)
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .axis_desc_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    let (cell_w, cell_h) = (pw as f64 / nx as f64, ph as f64 / ny as f64);
    let annotate = cell_w >= 52.0 && cell_h >= 22.0;
    for (ix, col) in p.cells.iter().enumerate() {
        for (iy, v) in col.iter().enumerate() {
            let (x, y) = (ix as f64, iy as f64);
            let fill = v.map_or(MISSING_FILL, |v| p.scale.color_of(v));
            let rect = Rectangle::new([(x, y), (x + 1.0, y + 1.0)], fill.filled());
            chart.draw_series(std::iter::once(rect)).map_err(err)?;
            if v.is_none() {
                chart.draw_series(hatch(x, y)).map_err(err)?;
            }
            let edge = Rectangle::new([(x, y), (x + 1.0, y + 1.0)], WHITE.stroke_width(1));
            chart.draw_series(std::iter::once(edge)).map_err(err)?;
            if annotate {
                let text = v.map_or(crate::output::MISSING.to_string(), fmt_num);
                let style = ("sans-serif", 12)
                    .into_font()
                    .color(&text_color_on(fill))
                    .pos(Pos::new(HPos::Center, VPos::Center));
                let label = Text::new(text, (x + 0.5, y + 0.5), style);
                chart.draw_series(std::iter::once(label)).map_err(err)?;
            }
        }
    }
    let (bx, by) = cells_area.get_base_pixel();
    let font = ("sans-serif", 12).into_font();
    let step_x = ((f64::from(widest_x) + 12.0) / cell_w).ceil().max(1.0) as usize;
    for (ix, t) in p.x_ticks.iter().enumerate().step_by(step_x) {
        let (px, py) = chart.backend_coord(&(ix as f64 + 0.5, 0.0));
        let style = font
            .clone()
            .into_text_style(area)
            .pos(Pos::new(HPos::Center, VPos::Top));
        cells_area
            .draw(&Text::new(t.clone(), (px - bx, py - by + 6), style))
            .map_err(err)?;
    }
    let step_y = (18.0 / cell_h).ceil().max(1.0) as usize;
    for (iy, t) in p.y_ticks.iter().enumerate().step_by(step_y) {
        let (px, py) = chart.backend_coord(&(0.0, iy as f64 + 0.5));
        let style = font
            .clone()
            .into_text_style(area)
            .pos(Pos::new(HPos::Right, VPos::Center));
        cells_area
            .draw(&Text::new(t.clone(), (px - bx - 6, py - by), style))
            .map_err(err)?;
    }
    draw_color_bar(&bar_area, p.scale, &p.bar_label)
}

/// The colour bar of `scale`: a strip of 128 steps with ticks on its right and `label`.
fn draw_color_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: ColorScale,
    label: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (lo, hi) = scale.bounds();
    let mut b = ChartBuilder::on(area);
    b.margin_top(40)
        .margin_bottom(62)
        .margin_left(4)
        .margin_right(18)
        .set_label_area_size(LabelAreaPosition::Right, 74);
    let sci = sci_axis(lo, hi);
    // a no-break space keeps the label off its tick mark (SVG drops plain leading spaces)
    let fmt = move |v: &f64| match scale {
        ColorScale::Log(..) => format!("\u{a0}{}", log_tick(*v)),
        _ => format!("\u{a0}{}", linear_tick(*v, hi - lo, sci)),
    };
    match scale {
        ColorScale::Log(..) => color_bar_chart(b, (lo..hi).log_scale(), scale, label, &fmt),
        _ => color_bar_chart(b, lo..hi, scale, label, &fmt),
    }
}

fn color_bar_chart<DB, Y>(
    mut b: ChartBuilder<DB>,
    yr: Y,
    scale: ColorScale,
    label: &str,
    fmt: &dyn Fn(&f64) -> String,
) -> DrawResult
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    Y: AsRangedCoord<Value = f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    const STEPS: usize = 128;
    let mut chart = b.build_cartesian_2d(0f64..1f64, yr).map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(0)
        .y_labels(6)
        .y_desc(label)
        .label_style(("sans-serif", 12))
        .axis_desc_style(("sans-serif", 13))
        .y_label_formatter(fmt)
        .draw()
        .map_err(err)?;
    let strip = (0..STEPS).map(|k| {
        let (t0, t1) = (k as f64 / STEPS as f64, (k + 1) as f64 / STEPS as f64);
        let corners = [(0.0, scale.value_at(t0)), (1.0, scale.value_at(t1))];
        Rectangle::new(corners, scale.color_at(0.5 * (t0 + t1)).filled())
    });
    chart.draw_series(strip).map_err(err)?;
    Ok(())
}

fn draw_bars<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &BarPanel) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let n = p.bars.len().max(1);
    let mut b = ChartBuilder::on(area);
    b.margin(10).x_label_area_size(50).y_label_area_size(90);
    if !p.title.is_empty() {
        b.caption(&p.title, ("sans-serif", 16));
    }
    let mut chart = b
        .build_cartesian_2d(0f64..n as f64, 0f64..108f64)
        .map_err(err)?;
    let y_fmt = |v: &f64| format!("{} %", linear_tick(*v, 108.0, false));
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_desc(p.y_label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .max_light_lines(1)
        .y_label_formatter(&y_fmt)
        .draw()
        .map_err(err)?;
    let above = ("sans-serif", 14)
        .into_font()
        .into_text_style(area)
        .pos(Pos::new(HPos::Center, VPos::Bottom));
    for (i, bar) in p.bars.iter().enumerate() {
        let x = i as f64;
        let top = bar.percent.map_or(0.0, |v| v.clamp(0.0, 100.0));
        if bar.percent.is_some() {
            let rect = Rectangle::new([(x + 0.2, 0.0), (x + 0.8, top)], bar.color.filled());
            chart.draw_series(std::iter::once(rect)).map_err(err)?;
        }
        let text =
            EmptyElement::at((x + 0.5, top)) + Text::new(bar.text.clone(), (0, -4), above.clone());
        chart.draw_series(std::iter::once(text)).map_err(err)?;
    }
    let (pw, _) = chart.plotting_area().dim_in_pixel();
    let max_chars = ((pw as f64 / n as f64) / 7.5).max(4.0) as usize;
    let (bx, by) = area.get_base_pixel();
    let font = ("sans-serif", 13).into_font();
    for (i, bar) in p.bars.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(i as f64 + 0.5, 0.0));
        let style = font
            .clone()
            .into_text_style(area)
            .pos(Pos::new(HPos::Center, VPos::Top));
        let text = Text::new(
            truncate(&bar.label, max_chars),
            (px - bx, py - by + 8),
            style,
        );
        area.draw(&text).map_err(err)?;
    }
    Ok(())
}

fn draw_no_data<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    message: &str,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let frame = Rectangle::new(
        [(12, 12), (w - 12, h - 12)],
        RGBColor(170, 170, 170).stroke_width(1),
    );
    area.draw(&frame).map_err(err)?;
    let centre = |size: f64, color: RGBColor| {
        ("sans-serif", size)
            .into_font()
            .color(&color)
            .pos(Pos::new(HPos::Center, VPos::Center))
    };
    let heading = if title.is_empty() { "no data" } else { title };
    area.draw(&Text::new(
        heading.to_string(),
        (w / 2, h / 2 - 16),
        centre(20.0, BLACK),
    ))
    .map_err(err)?;
    area.draw(&Text::new(
        message.to_string(),
        (w / 2, h / 2 + 16),
        centre(15.0, RGBColor(90, 90, 90)),
    ))
    .map_err(err)?;
    Ok(())
}

/// Synthetic campaigns for the tests of the figures and the report: rows built by hand,
/// summarised with [`super::summary::summarise`].
#[cfg(test)]
pub(crate) mod fixtures {
    use std::path::PathBuf;

    use super::super::columns::HEADLINE_METRICS;
    use super::super::runs::{ParamValue, RunRow, RunStatus, RunTable};
    use super::super::summary::{
        CampaignInfo, ControllerInfo, GridAxisInfo, RandomAxisInfo, SweepSummary, mix_seed,
        summarise,
    };

    /// A controller label that must be escaped in HTML.
    pub(crate) const ODD_LABEL: &str = "fgstsm<&>tuned";
    /// A description that must be escaped in HTML.
    pub(crate) const ODD_DESCRIPTION: &str = "Synthetic <campaign> & \"test\"";

    /// A summarised campaign and its rows.
    pub(crate) struct Case {
        pub(crate) summary: SweepSummary,
        pub(crate) table: RunTable,
    }

    /// Deterministic uniform number in [0, 1) from two keys.
    pub(crate) fn uniform(a: u64, b: u64) -> f64 {
        (mix_seed(a, b) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn axis(name: &str, values: &[f64]) -> GridAxisInfo {
        GridAxisInfo {
            name: name.into(),
            path: format!("scenario.{name}"),
            mode: "set".into(),
            values: values.iter().map(|&v| ParamValue::Number(v)).collect(),
        }
    }

    fn campaign(grid: Vec<GridAxisInfo>, random: Vec<RandomAxisInfo>, r: u64) -> CampaignInfo {
        let ctrl = |label: &str, law: &str| ControllerInfo {
            label: label.into(),
            law: law.into(),
        };
        CampaignInfo {
            name: "synthetic".into(),
            description: ODD_DESCRIPTION.into(),
            scenario: "builtin:nominal".into(),
            robot: "ur5".into(),
            duration_s: 2.0,
            seed: 7,
            replicates: r,
            grid,
            random,
            controllers: vec![
                ctrl("computed-torque", "computed-torque"),
                ctrl("smc", "smc"),
                ctrl(ODD_LABEL, "fgstsm"),
            ],
            pairs: vec![[ODD_LABEL.into(), "smc".into()]],
            bootstrap: 200,
        }
    }

    /// Headline metric values of controller `k` at error factor `e` and chattering factor
    /// `ch` with draw `u`, in [`HEADLINE_METRICS`] order; the settling time is never computed.
    fn headline(k: usize, e: f64, ch: f64, u: f64) -> Vec<Option<f64>> {
        let rms = 1e-3 * (1.0 + k as f64) * e * (0.8 + 0.4 * u);
        let chatter = [5.0, 5e3, 50.0][k % 3] * ch * (0.5 + u);
        HEADLINE_METRICS
            .iter()
            .map(|(name, _)| match *name {
                "rms_error_max_rad" => Some(rms),
                "max_error_max_rad" => Some(3.0 * rms),
                "rms_error_hold_max_rad" => Some(0.5 * rms),
                "cartesian_rms_mm" => Some(400.0 * rms),
                "chattering_index_nm_per_s" => Some(chatter),
                "hf_total_nm" => Some(chatter / 100.0),
                "effort_total_n2m2s" => Some(200.0 + 50.0 * u),
                "peak_torque_max_nm" => Some(80.0 + 20.0 * u),
                _ => None,
            })
            .collect()
    }

    /// One run's outcome: its status and metric values (`None` = the run is not in the table).
    type Outcome = Option<(RunStatus, Vec<Option<f64>>)>;

    /// Rows for every (sample, controller) of `info`, as `run(k, g, r)` says.
    fn table(info: &CampaignInfo, run: &dyn Fn(usize, u64, u64) -> Outcome) -> RunTable {
        let mut params: Vec<String> = info.grid.iter().map(|a| a.name.clone()).collect();
        params.extend(info.random.iter().flat_map(|a| a.columns.clone()));
        let mut rows = Vec::new();
        for s in 0..info.samples() {
            let (g, r) = (s / info.replicates, s % info.replicates);
            let mut values = info.grid_values(g);
            values.extend(
                info.random
                    .iter()
                    .map(|_| ParamValue::Number(0.8 + 0.4 * uniform(99, r))),
            );
            for (k, c) in info.controllers.iter().enumerate() {
                let Some((status, metrics)) = run(k, g, r) else {
                    continue;
                };
                rows.push(RunRow {
                    sample: s,
                    grid: g,
                    replicate: r,
                    params: values.clone(),
                    controller: c.label.clone(),
                    law: c.law.clone(),
                    status,
                    stop_time_s: if status == RunStatus::Completed {
                        2.0
                    } else {
                        0.7
                    },
                    substeps: Some(1),
                    h_rho: Some(0.2),
                    metrics,
                });
            }
        }
        RunTable {
            params,
            metrics: HEADLINE_METRICS
                .iter()
                .map(|(n, _)| n.to_string())
                .collect(),
            rows,
        }
    }

    fn case(info: CampaignInfo, table: RunTable) -> Case {
        let expected = info.samples() * info.controllers.len() as u64;
        Case {
            summary: summarise(&info, &table, expected, None),
            table,
        }
    }

    const GAINS: [f64; 4] = [1.0, 10.0, 100.0, 1000.0];

    /// One logspace axis `gain` (1 … 1000), R = 3: `smc` diverges in every replicate at the
    /// largest gain (a missing median), one run has an infinite HF torque; complete.
    pub(crate) fn one_axis() -> Case {
        let info = campaign(vec![axis("gain", &GAINS)], Vec::new(), 3);
        let t = table(&info, &|k, g, r| {
            let gain = GAINS[g as usize];
            if k == 1 && g == 3 {
                return Some((RunStatus::Diverged, vec![None; HEADLINE_METRICS.len()]));
            }
            let mut m = headline(k, gain.powf(-0.8), gain.powf(0.3), uniform(g, r));
            if k == 2 && g == 1 && r == 0 {
                m[6] = Some(f64::INFINITY);
            }
            Some((RunStatus::Completed, m))
        });
        case(info, t)
    }

    /// Values of the 2-D grid's axes.
    pub(crate) const MASS: [f64; 3] = [0.8, 1.0, 1.2];
    pub(crate) const NOISE: [f64; 4] = [1e-4, 1e-3, 1e-2, 1e-1];

    /// Axes `mass-scale` × `noise`, R = 1: the odd-label controller diverges at (1.2, 0.1);
    /// computed torque's run at grid point 0 is missing, so the campaign is incomplete.
    pub(crate) fn two_axes() -> Case {
        let info = campaign(
            vec![axis("mass-scale", &MASS), axis("noise", &NOISE)],
            Vec::new(),
            1,
        );
        let t = table(&info, &|k, g, r| {
            let idx = info.grid_indices(g);
            let (mass, noise) = (MASS[idx[0]], NOISE[idx[1]]);
            if k == 0 && g == 0 {
                return None;
            }
            if k == 2 && idx == [2, 3] {
                return Some((
                    RunStatus::IntegratorFailed,
                    vec![None; HEADLINE_METRICS.len()],
                ));
            }
            let m = headline(k, mass * (1.0 + 1e3 * noise), 1.0 + noise, uniform(g, r));
            Some((RunStatus::Completed, m))
        });
        case(info, t)
    }

    /// No grid, one random axis, R = 50; a few runs diverge.
    pub(crate) fn monte_carlo() -> Case {
        let random = vec![RandomAxisInfo {
            name: "mass".into(),
            path: "plant.mass_scale".into(),
            distribution: "uniform(0.8, 1.2), scale".into(),
            columns: vec!["mass".into()],
        }];
        let info = campaign(Vec::new(), random, 50);
        let t = table(&info, &|k, _, r| {
            if k == 1 && r % 10 == 3 {
                return Some((RunStatus::Diverged, vec![None; HEADLINE_METRICS.len()]));
            }
            let u = uniform(k as u64, r);
            Some((RunStatus::Completed, headline(k, 1.0 + u, 1.0, u)))
        });
        case(info, t)
    }

    /// One grid point (one axis, one value), R = 2, every run diverged, every metric missing.
    pub(crate) fn degenerate() -> Case {
        let info = campaign(vec![axis("gain", &[1.0])], Vec::new(), 2);
        let t = table(&info, &|_, _, _| {
            Some((RunStatus::Diverged, vec![None; HEADLINE_METRICS.len()]))
        });
        case(info, t)
    }

    /// A fresh, empty folder under the system temp dir.
    pub(crate) fn fresh_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("sim-sweep-{name}-{}", std::process::id()));
        std::fs::remove_dir_all(&dir).ok();
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{self, Case, ODD_LABEL};
    use super::*;

    const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

    /// Writes the figures of `case` into a fresh folder, checks that every file is a real
    /// PNG / SVG, and returns the figures (the folder is removed).
    fn write_and_check(name: &str, case: &Case) -> Vec<SweepFigure> {
        let dir = fixtures::fresh_dir(name);
        let figs = write_figures(&dir, &case.summary, &case.table).unwrap();
        for f in &figs {
            let png = std::fs::read(dir.join(format!("{}.png", f.stem))).unwrap();
            assert_eq!(png[..8], PNG_SIGNATURE, "{}.png", f.stem);
            assert!(png.len() > 5_000, "{}.png has {} bytes", f.stem, png.len());
            let svg = std::fs::read_to_string(dir.join(format!("{}.svg", f.stem))).unwrap();
            assert!(svg.contains("<svg"), "{}.svg", f.stem);
            assert!(svg.len() > 500, "{}.svg has {} bytes", f.stem, svg.len());
            assert!(!f.caption.is_empty() && !f.title.is_empty(), "{}", f.stem);
        }
        std::fs::remove_dir_all(&dir).ok();
        figs
    }

    fn stems(figs: &[SweepFigure]) -> Vec<String> {
        figs.iter().map(|f| f.stem.clone()).collect()
    }

    fn expected(parts: &[&str]) -> Vec<String> {
        parts.iter().map(|s| s.to_string()).collect()
    }

    fn param_stems() -> Vec<String> {
        let mut v: Vec<String> = HEADLINE_METRICS
            .iter()
            .map(|(m, _)| format!("param_{m}"))
            .collect();
        v.push("param_failure_rate".into());
        v
    }

    fn monte_carlo_stems() -> Vec<String> {
        expected(&[
            "cdf_rms_error_max_rad",
            "cdf_chattering_index_nm_per_s",
            "scatter_error_chattering",
        ])
    }

    fn find<'a>(built: &'a [Built], stem: &str) -> &'a Built {
        built.iter().find(|b| b.figure.stem == stem).unwrap()
    }

    fn xy(b: &Built) -> &XyPanel {
        match &b.data.panels[..] {
            [Panel::Xy(p)] => p,
            other => panic!("{}: not one x–y panel: {other:?}", b.figure.stem),
        }
    }

    fn heat(b: &Built) -> Vec<&HeatPanel> {
        b.data
            .panels
            .iter()
            .map(|p| match p {
                Panel::Heat(h) => h,
                other => panic!("{}: not a heat panel: {other:?}", b.figure.stem),
            })
            .collect()
    }

    fn is_no_data(b: &Built) -> bool {
        matches!(&b.data.panels[..], [Panel::NoData { .. }])
    }

    #[test]
    fn one_axis_campaign_draws_lines_with_bands_log_axes_and_gaps() {
        let case = fixtures::one_axis();
        let figs = write_and_check("one-axis", &case);
        let mut want = param_stems();
        want.extend(monte_carlo_stems());
        want.push("failure_rate".into());
        assert_eq!(stems(&figs), want);

        let built = build_figures(&case.summary, &case.table);
        let rms = find(&built, "param_rms_error_max_rad");
        let p = xy(rms);
        assert!(p.log_x, "gain 1 … 1000 spans 3 decades");
        assert!(p.log_y, "error ∝ gain^−0.8 spans 2.4 decades");
        assert_eq!(p.series.len(), 3);
        for s in &p.series {
            assert!(!s.bands.is_empty(), "{}: R = 3 draws a band", s.label);
            for b in s.bands.iter().flatten() {
                assert!(b.1 <= b.2, "{}: band low ≤ high", s.label);
            }
        }
        // every grid point of computed torque drawn; smc's all-failed last point is a gap
        assert_eq!(p.series[0].markers.len(), 4);
        assert_eq!(p.series[1].markers.len(), 3);
        assert_eq!(p.series[1].missing_x, vec![1000.0]);
        assert!(
            rms.figure.caption.contains("smc at gain = 1000"),
            "{}",
            rms.figure.caption
        );
        assert!(rms.figure.caption.contains("smc: 9 of 12 runs (3 failed)"));
        assert!(
            rms.figure
                .caption
                .contains("computed-torque: 12 of 12 runs")
        );
        // the settling time is never computed: a "no data" panel, not a line at 0
        assert!(is_no_data(find(&built, "param_settle_1e-3_max_s")));
        // effort is constant-ish (200 … 250): linear axes
        let effort = xy(find(&built, "param_effort_total_n2m2s"));
        assert!(effort.log_x && !effort.log_y);
        // failure rate: smc 0 % … 100 %
        let fail = xy(find(&built, "param_failure_rate"));
        let smc: Vec<f64> = fail.series[1].markers.iter().map(|m| m.1).collect();
        assert_eq!(smc, vec![0.0, 0.0, 0.0, 100.0]);
        assert_eq!(fail.y_fixed, Some((-3.0, 103.0)));
        // pooled over 4 grid points, said so
        let cdf = find(&built, "cdf_rms_error_max_rad");
        assert!(cdf.figure.caption.contains("pooling all 4 grid points"));
    }

    #[test]
    fn two_axis_campaign_draws_heat_maps_with_missing_cells_named() {
        let case = fixtures::two_axes();
        assert!(!case.summary.complete);
        let figs = write_and_check("two-axes", &case);
        assert_eq!(
            stems(&figs),
            expected(&[
                "heat_rms_error_max_rad",
                "heat_chattering_index_nm_per_s",
                "heat_diff_rms_error_max_rad",
                "heat_diff_chattering_index_nm_per_s",
                "failure_rate",
            ])
        );
        let built = build_figures(&case.summary, &case.table);
        let rms = find(&built, "heat_rms_error_max_rad");
        let panels = heat(rms);
        assert_eq!(panels.len(), 3);
        assert_eq!(panels[2].title, ODD_LABEL);
        for p in &panels {
            assert_eq!((p.cells.len(), p.cells[0].len()), (3, 4));
            assert_eq!(p.scale, panels[0].scale, "one shared colour scale");
        }
        assert!(
            matches!(panels[0].scale, ColorScale::Log(..)),
            "{:?}",
            panels[0].scale
        );
        // the failed cell of the odd label and computed torque's absent run are missing
        assert_eq!(panels[2].cells[2][3], None);
        assert_eq!(panels[0].cells[0][0], None);
        let present = |p: &HeatPanel| p.cells.iter().flatten().filter(|c| c.is_some()).count();
        assert_eq!(
            [present(panels[0]), present(panels[1]), present(panels[2])],
            [11, 12, 11]
        );
        let cap = &rms.figure.caption;
        assert!(cap.contains("mass-scale = 1.2, noise = 0.1"), "{cap}");
        assert!(cap.contains("mass-scale = 0.8, noise = 0.0001"), "{cap}");
        // the paired difference: fgstsm's error is 3×, smc's 2× the base: a − b > 0
        let diff = find(&built, "heat_diff_rms_error_max_rad");
        let d = heat(diff);
        assert_eq!(d.len(), 1);
        assert!(matches!(d[0].scale, ColorScale::Diverging(m) if m > 0.0));
        assert_eq!(d[0].cells[2][3], None);
        assert!(d[0].cells[0][0].unwrap() > 0.0);
        assert!(
            diff.figure
                .caption
                .contains("mass-scale = 1.2, noise = 0.1")
        );
    }

    #[test]
    fn monte_carlo_campaign_draws_every_run() {
        let case = fixtures::monte_carlo();
        let figs = write_and_check("monte-carlo", &case);
        let mut want = monte_carlo_stems();
        want.push("failure_rate".into());
        assert_eq!(stems(&figs), want);
        let built = build_figures(&case.summary, &case.table);
        let cdf = find(&built, "cdf_chattering_index_nm_per_s");
        let p = xy(cdf);
        assert!(p.log_x, "chattering 2.5 … 7500 spans decades");
        // two vertices per completed run: computed torque 50, smc 45, odd label 50
        let vertices: Vec<usize> = p.series.iter().map(|s| s.pieces.concat().len()).collect();
        assert_eq!(vertices, vec![100, 90, 100]);
        for s in &p.series {
            let ys: Vec<f64> = s.pieces.concat().iter().map(|q| q.1).collect();
            assert_eq!(ys.first(), Some(&0.0));
            assert_eq!(ys.last(), Some(&1.0));
            assert!(ys.windows(2).all(|w| w[0] <= w[1]), "{}: monotone", s.label);
        }
        assert!(cdf.figure.caption.contains("smc: 45 of 50 runs (5 failed)"));
        assert!(!cdf.figure.caption.contains("pooling"), "one grid point");
        let scatter = xy(find(&built, "scatter_error_chattering"));
        let dots: Vec<usize> = scatter.series.iter().map(|s| s.markers.len()).collect();
        assert_eq!(dots, vec![50, 45, 50]);
        assert!(scatter.log_y);
        let Panel::Bars(bars) = &find(&built, "failure_rate").data.panels[0] else {
            panic!("bars")
        };
        let pct: Vec<Option<f64>> = bars.bars.iter().map(|b| b.percent).collect();
        assert_eq!(pct, vec![Some(0.0), Some(10.0), Some(0.0)]);
        assert_eq!(bars.bars[1].text, "5/50");
    }

    #[test]
    fn degenerate_campaign_draws_no_data_panels_and_full_failure() {
        let case = fixtures::degenerate();
        let figs = write_and_check("degenerate", &case);
        let mut want = param_stems();
        want.extend(monte_carlo_stems());
        want.push("failure_rate".into());
        assert_eq!(stems(&figs), want);
        let built = build_figures(&case.summary, &case.table);
        for (m, _) in HEADLINE_METRICS {
            let b = find(&built, &format!("param_{m}"));
            assert!(is_no_data(b), "{m}");
            assert!(
                b.figure.caption.contains("0 of 2 runs (2 failed)"),
                "{}",
                b.figure.caption
            );
        }
        for stem in monte_carlo_stems() {
            assert!(is_no_data(find(&built, &stem)), "{stem}");
        }
        let fail = xy(find(&built, "param_failure_rate"));
        for s in &fail.series {
            assert_eq!(s.markers, vec![(1.0, 100.0)], "{}", s.label);
        }
    }

    #[test]
    fn empty_table_draws_no_runs_not_zero_percent() {
        let mut case = fixtures::monte_carlo();
        case.table.rows.clear();
        case.summary = super::super::summary::summarise(
            &case.summary.campaign,
            &case.table,
            case.summary.runs_expected,
            None,
        );
        let figs = write_and_check("empty", &case);
        assert_eq!(figs.len(), 4);
        let built = build_figures(&case.summary, &case.table);
        let bars = find(&built, "failure_rate");
        let Panel::Bars(p) = &bars.data.panels[0] else {
            panic!("bars")
        };
        assert!(
            p.bars
                .iter()
                .all(|b| b.percent.is_none() && b.text == "no runs")
        );
        assert!(bars.figure.caption.contains("smc: no runs present"));
        assert!(is_no_data(find(&built, "scatter_error_chattering")));
    }

    #[test]
    fn hostile_values_draw_without_panicking_and_are_counted() {
        let mut case = fixtures::monte_carlo();
        let k = case
            .table
            .metrics
            .iter()
            .position(|m| m == ERROR_METRIC)
            .unwrap();
        let wild = [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e300,
            0.0,
            -1.0,
        ];
        for (row, v) in case.table.rows.iter_mut().zip(wild.iter().cycle()) {
            row.metrics[k] = Some(*v);
        }
        case.summary = super::super::summary::summarise(
            &case.summary.campaign,
            &case.table,
            case.summary.runs_expected,
            None,
        );
        write_and_check("hostile", &case);
        let built = build_figures(&case.summary, &case.table);
        let cdf = find(&built, "cdf_rms_error_max_rad");
        let p = xy(cdf);
        assert!(!p.log_x, "zeros and negatives: linear");
        for q in p.series.iter().flat_map(|s| s.pieces.concat()) {
            assert!(q.0.abs() <= AXIS_LIMIT && q.1.is_finite(), "{q:?}");
        }
        let cap = &cdf.figure.caption;
        assert!(cap.contains("NaN left out"), "{cap}");
        assert!(
            cap.contains("infinite, counted beyond the axis ends"),
            "{cap}"
        );
        assert!(cap.contains("drawn at ±1e12"), "{cap}");
        // a 1 × 1 grid and a grid with an empty axis still draw
        let mut one = fixtures::two_axes();
        for a in &mut one.summary.campaign.grid {
            a.values.truncate(1);
        }
        one.table.rows.retain(|r| r.grid == 0);
        one.summary = super::super::summary::summarise(&one.summary.campaign, &one.table, 3, None);
        assert_eq!(write_and_check("one-cell", &one).len(), 5);
        one.summary.campaign.grid[1].values.clear();
        one.table.rows.clear();
        one.summary = super::super::summary::summarise(&one.summary.campaign, &one.table, 0, None);
        let figs = write_and_check("no-cell", &one);
        assert_eq!(figs.len(), 5);
        assert!(figs[0].caption.contains("no points"));
    }

    #[test]
    fn an_unwritable_folder_is_a_plot_error_naming_the_file() {
        let case = fixtures::degenerate();
        let dir = fixtures::fresh_dir("unwritable").join("no-such-folder");
        match write_figures(&dir, &case.summary, &case.table) {
            Err(SimError::Plot { path, .. }) => assert!(path.starts_with(&dir), "{path:?}"),
            other => panic!("expected a plot error, got {other:?}"),
        }
        std::fs::remove_dir_all(dir.parent().unwrap()).ok();
    }

    #[test]
    fn ranges_and_log_choices_survive_zeros_negatives_and_non_finite_values() {
        assert!(!wants_log([0.0, 1.0, 1e3]), "a zero rules out log");
        assert!(!wants_log([-1.0, 1.0, 1e3]), "a negative rules out log");
        assert!(!wants_log([1.0, 10.0]), "one decade is not enough");
        assert!(!wants_log(std::iter::empty()), "nothing to draw");
        assert!(wants_log([1e-3, 1.0, f64::NAN, f64::INFINITY]));
        for (values, log) in [
            (vec![], false),
            (vec![], true),
            (vec![f64::NAN, f64::INFINITY], false),
            (vec![0.0, -1.0], true),
            (vec![3.0, 3.0], false),
            (vec![0.0], false),
            (vec![-f64::MAX, f64::MAX], false),
            (vec![5e-324, 1e300], true),
            (vec![2e-3, 2e-3], true),
        ] {
            let (lo, hi) = axis_range(values.iter().copied(), log);
            assert!(
                lo.is_finite() && hi.is_finite() && lo < hi,
                "{values:?}: {lo} {hi}"
            );
            if log {
                assert!(lo > 0.0, "{values:?}");
            }
        }
        // log: padded around the data, a power of ten inside; else whole decades
        let (lo, hi) = axis_range([2e-3, 0.5], true);
        assert!(lo < 2e-3 && lo > 1e-3 && hi > 0.5 && hi < 1.0, "{lo} {hi}");
        assert_eq!(axis_range([2e-3, 3e-3], true), (1e-3, 1e-2));
        assert_eq!(linear_tick(100.0, 100.0, false), "100");
        assert_eq!(linear_tick(2.5, 10.0, false), "2.5");
        assert_eq!(linear_tick(5e-5, 1e-4, true), "5e-5");
        let c = ColorScale::Log(1e-3, 1.0);
        assert!((c.position(0.03162) - 0.5).abs() < 1e-3);
        assert_eq!(c.position(f64::NAN), 0.5);
        assert_eq!(sequential_scale(&[f64::NAN]), ColorScale::Linear(0.0, 1.0));
        assert_eq!(sequential_scale(&[0.0, 0.0]), ColorScale::Linear(-1.0, 1.0));
        assert_eq!(diverging_scale(&[-2.0, 0.5]), ColorScale::Diverging(2.0));
        assert_eq!(diverging_scale(&[0.0]), ColorScale::Diverging(1.0));
        assert_eq!(
            ColorScale::Diverging(2.0).color_of(0.0),
            RGBColor(247, 247, 247)
        );
    }

    #[test]
    fn ecdf_counts_infinities_and_curves_break_at_gaps() {
        let v = RunValues {
            runs: 5,
            neg_inf: 1,
            pos_inf: 1,
            finite: vec![1.0, 2.0],
            ..RunValues::default()
        };
        assert_eq!(
            v.ecdf(),
            vec![(1.0, 0.25), (1.0, 0.5), (2.0, 0.5), (2.0, 0.75)]
        );
        assert_eq!(
            v.describe("x"),
            "x: 4 of 5 runs (2 infinite, counted beyond the axis ends)"
        );
        let p = pieces([Some(1), None, None, Some(2), Some(3), None].into_iter());
        assert_eq!(p, vec![vec![1], vec![2, 3]]);
        assert_eq!(
            listing(&(0..14).map(|i| i.to_string()).collect::<Vec<_>>())
                .split(", ")
                .count(),
            12
        );
        assert!(
            listing(&(0..14).map(|i| i.to_string()).collect::<Vec<_>>()).ends_with("… and 2 more")
        );
    }

    #[test]
    fn controllers_keep_the_single_run_colours_and_get_distinct_shapes() {
        let case = fixtures::one_axis();
        let st = controller_styles(&case.summary.campaign);
        assert_eq!(st[0].color, RGBColor(90, 90, 90));
        assert_eq!(st[1].color, RGBColor(214, 39, 40));
        assert_eq!(st[2].color, RGBColor(44, 160, 44));
        assert_ne!(st[0].shape, st[1].shape);
        let mut c = case.summary.campaign.clone();
        c.controllers.push(c.controllers[2].clone());
        c.controllers[3].label = "fgstsm-2".into();
        let st = controller_styles(&c);
        assert_ne!(
            st[3].color, st[2].color,
            "a repeated law gets another colour"
        );
    }
}
