//! The figures of a run or a comparison (the study's figures 9–23), drawn with plotters into
//! PNG and SVG. Text is rendered with the DejaVu Sans font embedded in the binary
//! (`sim/assets/DejaVuSans.ttf`, Bitstream Vera licence beside it) through plotters'
//! `ab_glyph` backend, so no system font or fontconfig is needed.
//!
//! Each figure is built once as backend-independent data (panels of lines) and rendered to both
//! formats; figures are rendered on two threads.
//!
//! What the figures promise:
//! - every excursion of a signal is drawn: the trace is a min/max envelope per time bucket
//!   ([`Trace`]), drawn as a vertical extent per bucket (as an oscilloscope's peak detect), so
//!   period-2 chattering shows as a band between both phases, not as one phase;
//! - zero-order-hold torques are drawn as steps: τ_k is held over [t_k, t_k + T);
//! - each controller has its own colour *and* dash pattern (solid, dashed, dotted, dash-dot),
//!   and the legends show the same pattern, so overlapping curves stay distinguishable;
//! - values that are not finite are skipped, values beyond ±[`AXIS_LIMIT`] are clipped to it
//!   (the panel title says so), so a diverging run still draws promptly.

use std::path::Path;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

use controllers::{DOF, Law};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::trace::{Bucket, Trace, TracePoint};
use crate::SimError;
use crate::config::{Mode, Scenario};

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Largest magnitude drawn on an axis; larger (or infinite) values are clipped to it.
pub const AXIS_LIMIT: f64 = 1e12;

/// Smallest value drawn on a log axis (smaller magnitudes, e.g. an exact 0, are drawn here).
pub const LOG_FLOOR: f64 = 1e-12;

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` (once per process); false if
/// plotters refused it.
pub(crate) fn register_font() -> bool {
    static OK: OnceLock<bool> = OnceLock::new();
    *OK.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
            && plotters::style::register_font("sans-serif", FontStyle::Bold, FONT).is_ok()
    })
}

/// One figure file pair (`STEM.png`, `STEM.svg`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Figure {
    /// File stem.
    pub stem: &'static str,
    /// Title (also the report caption).
    pub title: &'static str,
}

/// Every figure, in report order.
pub const FIGURES: &[Figure] = &[
    Figure {
        stem: "joint_positions",
        title: "Joint positions q (rad): actual vs desired (wide grey)",
    },
    Figure {
        stem: "position_errors",
        title: "Position errors e = q_d − q (rad)",
    },
    Figure {
        stem: "position_errors_log",
        title: "|e| on a log scale (rad): convergence into the ε bands, metric window start",
    },
    Figure {
        stem: "velocity_errors",
        title: "Velocity errors ė = q̇_d − q̇ (rad/s)",
    },
    Figure {
        stem: "torques",
        title: "Applied torques τ (N·m), min/max envelope, held over each sample",
    },
    Figure {
        stem: "torques_zoom",
        title: "Applied torques τ (N·m), full rate in the zoom window: chattering",
    },
    Figure {
        stem: "sliding_variables",
        title: "Sliding variables s: SMC s = ė + Λe (rad/s), NTSM/FGSTSM s = e + β sig(ė, γ) (rad)",
    },
    Figure {
        stem: "gain_k1",
        title: "Switching gain k1(t) (rad/s²), scheduled for FGSTSM",
    },
    Figure {
        stem: "flange_error",
        title: "Flange position error ‖p_d − p‖ (mm), log scale",
    },
    Figure {
        stem: "flange_xyz",
        title: "Flange position x, y, z (m): actual vs desired (wide grey)",
    },
    Figure {
        stem: "flange_path_3d",
        title: "Flange path in 3D (m): actual vs desired (wide grey)",
    },
    Figure {
        stem: "energy",
        title: "Mechanical energy (J): kinetic T, potential V, and the drift E − E(0) of E = T + V",
    },
];

/// One run to draw.
#[derive(Clone, Copy, Debug)]
pub struct PlotSeries<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Its control law: sets the colour, the unit of s, and whether it has a sliding variable
    /// and a switching gain k1 (computed torque has neither).
    pub law: Law,
    /// Its trace.
    pub trace: &'a Trace,
}

/// What the figures need from the scenario besides the traces.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureContext {
    /// Torque limits τ_max per joint (N·m), drawn as ±τ_max when `saturation` is on.
    pub effort_limit: [f64; DOF],
    /// Whether the scenario clamps the applied torque at ±τ_max.
    pub saturation: bool,
    /// Start of the metric window (s), drawn as a vertical line on the log error figures.
    pub window_start: f64,
    /// The t_ε bands (rad), drawn as horizontal lines on the |e| log figure.
    pub bands: Vec<f64>,
    /// Controller period T (s) when the torque is held (zero-order hold, digital mode): torques
    /// are then drawn as steps over [t_k, t_k + T). `None` (continuous mode): drawn as lines.
    pub hold_period: Option<f64>,
}

impl Default for FigureContext {
    fn default() -> Self {
        Self {
            effort_limit: [f64::INFINITY; DOF],
            saturation: false,
            window_start: 0.0,
            bands: Vec::new(),
            hold_period: None,
        }
    }
}

impl FigureContext {
    /// The context of `scenario` with the plant's torque limits `effort_limit` (N·m).
    pub fn from_scenario(scenario: &Scenario, effort_limit: [f64; DOF]) -> Self {
        Self {
            effort_limit,
            saturation: scenario.saturation,
            window_start: scenario.window_start,
            bands: scenario.bands.clone(),
            hold_period: match scenario.timing.mode {
                Mode::Digital => Some(scenario.timing.period()),
                Mode::Continuous => None,
            },
        }
    }
}

/// Stroke pattern of a line: on/off lengths in pixels, repeated along the line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stroke {
    Solid,
    Dashed,
    Dotted,
    DashDot,
}

impl Stroke {
    const CYCLE: [Stroke; 4] = [
        Stroke::Solid,
        Stroke::Dashed,
        Stroke::Dotted,
        Stroke::DashDot,
    ];

    fn pattern(self) -> &'static [f64] {
        match self {
            Stroke::Solid => &[],
            Stroke::Dashed => &[9.0, 5.0],
            Stroke::Dotted => &[2.0, 4.0],
            Stroke::DashDot => &[10.0, 4.0, 2.0, 4.0],
        }
    }
}

#[derive(Clone, Debug)]
struct Line {
    label: Option<String>,
    color: RGBAColor,
    dash: Stroke,
    /// 1 or 2 (pixels); 4 and more is the wide grey reference.
    width: u32,
    points: Vec<(f64, f64)>,
}

/// A reference line across the panel: horizontal at y, or vertical at x.
#[derive(Clone, Debug)]
struct Mark {
    vertical: bool,
    value: f64,
    label: String,
    color: RGBColor,
}

#[derive(Clone, Debug, Default)]
struct Panel {
    title: String,
    y_label: String,
    log_y: bool,
    lines: Vec<Line>,
    marks: Vec<Mark>,
    /// Fixed x range (s), else the lines' span.
    x_range: Option<(f64, f64)>,
}

/// A 3D polyline: legend label, colour, dash, width, points (x, y, z) in m.
type Line3 = (Option<String>, RGBAColor, Stroke, u32, Vec<(f64, f64, f64)>);

#[derive(Clone, Debug)]
enum FigureData {
    Grid {
        title: String,
        rows: usize,
        cols: usize,
        panels: Vec<Panel>,
    },
    Path3d {
        title: String,
        lines: Vec<Line3>,
    },
}

/// A fixed colour per law (the first series of each law), a palette for the rest.
fn color_for(law: Option<Law>, index: usize) -> RGBColor {
    const PALETTE: [RGBColor; 6] = [
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
        RGBColor(188, 189, 34),
    ];
    match law {
        Some(law) => law_color(law),
        None => PALETTE[index % PALETTE.len()],
    }
}

/// The fixed colour of a law in every figure (single runs and campaigns).
pub fn law_color(law: Law) -> RGBColor {
    match law {
        Law::ComputedTorque => RGBColor(90, 90, 90),
        Law::Smc => RGBColor(214, 39, 40),
        Law::Ntsm => RGBColor(31, 119, 180),
        Law::Fgstsm => RGBColor(44, 160, 44),
        Law::ZeroTorque => RGBColor(0, 0, 0),
        Law::GravityCompensation => RGBColor(160, 110, 0),
    }
}

/// Whether a law has a switching gain k1 (the sliding-mode laws).
fn has_switching_gain(law: Law) -> bool {
    matches!(law, Law::Smc | Law::Ntsm | Law::Fgstsm)
}

/// Colour and dash of every series: the law's colour for the first series of that law, a
/// palette colour for repeats; dash patterns cycle by position so that no two of the first
/// four series look alike even when their colours do.
fn series_styles(series: &[PlotSeries]) -> Vec<(RGBColor, Stroke)> {
    let mut repeats = 0;
    series
        .iter()
        .enumerate()
        .map(|(k, s)| {
            let first_of_law = series[..k].iter().all(|o| o.law != s.law);
            let color = if first_of_law {
                color_for(Some(s.law), k)
            } else {
                repeats += 1;
                color_for(None, repeats - 1)
            };
            (color, Stroke::CYCLE[k % Stroke::CYCLE.len()])
        })
        .collect()
}

const DESIRED: RGBColor = RGBColor(185, 185, 185);
const LIMIT_COLOR: RGBColor = RGBColor(150, 0, 0);
const MARK_COLOR: RGBColor = RGBColor(110, 110, 110);

/// Drops points with a NaN coordinate and clips the rest to ±[`AXIS_LIMIT`] (log axes: to
/// [[`LOG_FLOOR`], `AXIS_LIMIT`]). Returns the points and whether anything was clipped.
fn sanitize(points: impl Iterator<Item = (f64, f64)>, log_y: bool) -> (Vec<(f64, f64)>, bool) {
    let mut clipped = false;
    let mut clip = |v: f64, lo: f64| {
        if v.abs() > AXIS_LIMIT {
            clipped = true;
        }
        v.clamp(lo, AXIS_LIMIT)
    };
    let out = points
        .filter(|(x, y)| !x.is_nan() && !y.is_nan())
        .map(|(x, y)| {
            let x = clip(x, -AXIS_LIMIT);
            let y = if log_y {
                clip(y.abs(), LOG_FLOOR)
            } else {
                clip(y, -AXIS_LIMIT)
            };
            (x, y)
        })
        .collect();
    (out, clipped)
}

/// Scalar signal of a trace point.
type Signal<'a> = &'a dyn Fn(&TracePoint) -> f64;

/// The vertices that draw one envelope bucket of `get`: one vertex for a single sample (two,
/// (t, v) and (t + T, v), when held over T); for several samples, the first value, the extreme
/// nearer to it, the other extreme (both at the bucket's middle) and the last value, so that
/// the bucket's min and max are both on the path. `abs` draws |v| (log axes).
fn bucket_vertices(
    b: &Bucket,
    get: Signal,
    abs: bool,
    hold: Option<f64>,
    out: &mut Vec<(f64, f64)>,
) {
    let (t0, t1) = b.span();
    let (first, last, lo, hi) = if abs {
        let (mn, mx) = (get(&b.min).abs(), get(&b.max).abs());
        (
            get(&b.first).abs(),
            get(&b.last).abs(),
            get(&b.min_abs),
            if mn.is_nan() { mx } else { mn.max(mx) },
        )
    } else {
        (get(&b.first), get(&b.last), get(&b.min), get(&b.max))
    };
    let hold_t = hold.unwrap_or(0.0);
    if b.count <= 1 {
        out.push((t0, first));
        if hold.is_some() {
            out.push((t0 + hold_t, first));
        }
        return;
    }
    let (a, c) = if (first - lo).abs() <= (first - hi).abs() {
        (lo, hi)
    } else {
        (hi, lo)
    };
    let tm = 0.5 * (t0 + t1 + hold_t);
    out.push((t0, first));
    if hold.is_some() {
        out.push((t0 + hold_t, first));
    }
    out.extend([(tm, a), (tm, c), (t1, last)]);
    if hold.is_some() {
        out.push((t1 + hold_t, last));
    }
}

/// The envelope path of `get` over a trace.
fn envelope(trace: &Trace, get: Signal, abs: bool, hold: Option<f64>) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(trace.buckets().len() * 6);
    for b in trace.buckets() {
        bucket_vertices(b, get, abs, hold, &mut out);
    }
    out
}

/// Zero-order-hold steps of full-rate samples: (t_k, v_k) and (t_k + T, v_k) per sample.
fn zoh_steps(samples: impl Iterator<Item = (f64, f64)>, period: f64) -> Vec<(f64, f64)> {
    samples
        .flat_map(|(t, v)| [(t, v), (t + period, v)])
        .collect()
}

/// Builds the panel's lines, noting clipping in the title.
struct PanelBuilder {
    panel: Panel,
    clipped: bool,
    /// Names of the series whose every value was NaN.
    empty: Vec<String>,
}

impl PanelBuilder {
    fn new(title: String, y_label: &str, log_y: bool) -> Self {
        Self {
            panel: Panel {
                title,
                y_label: y_label.to_string(),
                log_y,
                ..Panel::default()
            },
            clipped: false,
            empty: Vec::new(),
        }
    }

    /// Adds a line named `name` (in the legend when `legend`).
    fn line(
        &mut self,
        (name, legend): (&str, bool),
        color: RGBAColor,
        dash: Stroke,
        width: u32,
        points: Vec<(f64, f64)>,
    ) {
        let had_points = !points.is_empty();
        let (points, clipped) = sanitize(points.into_iter(), self.panel.log_y);
        self.clipped |= clipped;
        if had_points && points.is_empty() {
            self.empty.push(name.to_string());
        }
        self.panel.lines.push(Line {
            label: legend.then(|| name.to_string()),
            color,
            dash,
            width,
            points,
        });
    }

    fn mark(&mut self, vertical: bool, value: f64, label: String, color: RGBColor) {
        if value.is_finite()
            && value.abs() <= AXIS_LIMIT
            && (vertical || !self.panel.log_y || value > 0.0)
        {
            self.panel.marks.push(Mark {
                vertical,
                value,
                label,
                color,
            });
        }
    }

    fn finish(mut self) -> Panel {
        if !self.empty.is_empty() {
            let names = self.empty.join(", ");
            self.panel
                .title
                .push_str(&format!(" — no finite values: {names}"));
        }
        if self.clipped {
            self.panel
                .title
                .push_str(&format!(" — values beyond ±{AXIS_LIMIT:e} clipped"));
        }
        self.panel
    }
}

/// Extracts one per-joint signal (joint index 0-based) from a trace point.
type JointSignal<'a> = &'a dyn Fn(&TracePoint, usize) -> f64;

/// What one joint-signal figure draws.
struct JointSpec<'a> {
    y_label: &'a str,
    get: JointSignal<'a>,
    desired: Option<JointSignal<'a>>,
    log_y: bool,
    hold: Option<f64>,
}

fn joint_panel(
    series: &[PlotSeries],
    styles: &[(RGBColor, Stroke)],
    spec: &JointSpec,
    j: usize,
    legend: bool,
    title: String,
) -> PanelBuilder {
    let mut pb = PanelBuilder::new(title, spec.y_label, spec.log_y);
    if let (Some(d), Some(first)) = (spec.desired, series.first()) {
        // Drawn first (underneath), wide and grey, so every actual curve stays visible on it.
        let pts = envelope(first.trace, &|p| d(p, j), spec.log_y, None);
        pb.line(
            ("desired", legend),
            DESIRED.to_rgba(),
            Stroke::Solid,
            5,
            pts,
        );
    }
    for (s, (color, dash)) in series.iter().zip(styles) {
        let pts = envelope(s.trace, &|p| (spec.get)(p, j), spec.log_y, spec.hold);
        pb.line((s.label, legend), color.to_rgba(), *dash, 1, pts);
    }
    pb
}

fn joint_panels(series: &[PlotSeries], spec: &JointSpec) -> Vec<PanelBuilder> {
    let styles = series_styles(series);
    (0..DOF)
        .map(|j| joint_panel(series, &styles, spec, j, j == 0, format!("joint {}", j + 1)))
        .collect()
}

fn grid(title: &str, rows: usize, cols: usize, panels: Vec<PanelBuilder>) -> FigureData {
    FigureData::Grid {
        title: title.to_string(),
        rows,
        cols,
        panels: panels.into_iter().map(PanelBuilder::finish).collect(),
    }
}

fn note_panel(title: &str) -> PanelBuilder {
    PanelBuilder::new(title.to_string(), "", false)
}

/// Whether `series` clips its commanded torque of joint `j` somewhere (saturation engaged).
fn clipped_command(s: &PlotSeries, j: usize, limit: f64) -> bool {
    s.trace
        .buckets()
        .iter()
        .any(|b| b.max.tau_command[j] > limit || b.min.tau_command[j] < -limit)
}

/// Torque panels: applied torque (steps when held), the commanded torque (faint) where it was
/// clipped, and ±τ_max when the scenario saturates.
fn torque_panels(series: &[PlotSeries], ctx: &FigureContext, zoom: bool) -> Vec<PanelBuilder> {
    let styles = series_styles(series);
    (0..DOF)
        .map(|j| {
            let limit = ctx.effort_limit[j];
            let mut pb = PanelBuilder::new(format!("joint {}", j + 1), "τ (N·m)", false);
            let mut cmd_clipped = false;
            for (s, (color, _)) in series.iter().zip(&styles) {
                if !(ctx.saturation && limit.is_finite() && clipped_command(s, j, limit)) {
                    continue;
                }
                // Commanded torque beyond 2 τ_max is drawn at 2 τ_max (noted in the title).
                let cap = 2.0 * limit;
                let mut pts = if zoom {
                    let it = s.trace.zoom().iter().map(|z| (z.t, z.tau_command[j]));
                    match ctx.hold_period {
                        Some(t) => zoh_steps(it, t),
                        None => it.collect(),
                    }
                } else {
                    envelope(s.trace, &|p| p.tau_command[j], false, ctx.hold_period)
                };
                for p in &mut pts {
                    if p.1.abs() > cap {
                        cmd_clipped = true;
                        p.1 = p.1.clamp(-cap, cap);
                    }
                }
                pb.line(
                    (&format!("{} commanded", s.label), j == 0),
                    color.mix(0.35),
                    Stroke::Solid,
                    1,
                    pts,
                );
            }
            for (s, (color, dash)) in series.iter().zip(&styles) {
                let pts = if zoom {
                    let it = s.trace.zoom().iter().map(|z| (z.t, z.tau[j]));
                    match ctx.hold_period {
                        Some(t) => zoh_steps(it, t),
                        None => it.collect(),
                    }
                } else {
                    envelope(s.trace, &|p| p.tau[j], false, ctx.hold_period)
                };
                pb.line((s.label, j == 0), color.to_rgba(), *dash, 1, pts);
            }
            if ctx.saturation && limit.is_finite() {
                let l = tick_label(limit, limit);
                pb.mark(false, limit, format!("+τ_max = {l} N·m"), LIMIT_COLOR);
                pb.mark(false, -limit, format!("−τ_max = −{l} N·m"), LIMIT_COLOR);
            }
            if cmd_clipped {
                pb.panel
                    .title
                    .push_str(" — commanded beyond ±2 τ_max drawn at ±2 τ_max");
            }
            if zoom {
                let (z0, z1) = series
                    .first()
                    .map(|s| s.trace.zoom_window())
                    .unwrap_or((0.0, 1.0));
                pb.panel.x_range = Some((z0, z1 + ctx.hold_period.unwrap_or(0.0)));
            }
            pb
        })
        .collect()
}

/// s panels, one column per unit of s (SMC in rad/s, NTSM/FGSTSM in rad); computed torque has
/// no s and is not drawn.
fn sliding_figure(fig: &Figure, series: &[PlotSeries]) -> FigureData {
    let styles = series_styles(series);
    let group = |laws: &[Law]| -> (Vec<PlotSeries>, Vec<(RGBColor, Stroke)>) {
        series
            .iter()
            .zip(&styles)
            .filter(|(s, _)| laws.contains(&s.law))
            .map(|(s, st)| (*s, *st))
            .unzip()
    };
    let groups: Vec<_> = [
        (group(&[Law::Smc]), "s (rad/s)", "SMC s = ė + Λe"),
        (
            group(&[Law::Ntsm, Law::Fgstsm]),
            "s (rad)",
            "NTSM/FGSTSM s = e + β sig(ė, γ)",
        ),
    ]
    .into_iter()
    .filter(|((g, _), _, _)| !g.is_empty())
    .collect();
    if groups.is_empty() {
        return grid(
            fig.title,
            1,
            1,
            vec![note_panel(
                "no sliding variable: only the sliding-mode laws have one",
            )],
        );
    }
    let mut panels = Vec::new();
    for j in 0..DOF {
        for ((g, st), unit, name) in &groups {
            let spec = JointSpec {
                y_label: unit,
                get: &|p, j| p.s[j],
                desired: None,
                log_y: false,
                hold: None,
            };
            panels.push(joint_panel(
                g,
                st,
                &spec,
                j,
                j == 0,
                format!("joint {}: {name}", j + 1),
            ));
        }
    }
    if groups.len() == 1 {
        grid(fig.title, 3, 2, panels)
    } else {
        grid(fig.title, DOF, 2, panels)
    }
}

fn figure_data(fig: &Figure, series: &[PlotSeries], ctx: &FigureContext) -> FigureData {
    let joints = |spec: JointSpec| grid(fig.title, 3, 2, joint_panels(series, &spec));
    match fig.stem {
        "joint_positions" => joints(JointSpec {
            desired: Some(&|p, j| p.q_d[j]),
            ..plain("q (rad)", &|p, j| p.q[j])
        }),
        "position_errors" => joints(plain("e (rad)", &|p, j| p.e[j])),
        "position_errors_log" => {
            let spec = JointSpec {
                log_y: true,
                ..plain("|e| (rad)", &|p, j| p.e[j])
            };
            let mut panels = joint_panels(series, &spec);
            for pb in &mut panels {
                for &b in &ctx.bands {
                    pb.mark(false, b, format!("ε = {}", log_tick_label(b)), MARK_COLOR);
                }
                pb.mark(
                    true,
                    ctx.window_start,
                    format!("window from {} s", tick_label(ctx.window_start, 1.0)),
                    MARK_COLOR,
                );
            }
            grid(fig.title, 3, 2, panels)
        }
        "velocity_errors" => joints(plain("ė (rad/s)", &|p, j| p.ed[j])),
        "torques" => grid(fig.title, 3, 2, torque_panels(series, ctx, false)),
        "torques_zoom" => grid(fig.title, 3, 2, torque_panels(series, ctx, true)),
        "sliding_variables" => sliding_figure(fig, series),
        "gain_k1" => {
            let with_k1: Vec<PlotSeries> = series
                .iter()
                .filter(|s| has_switching_gain(s.law))
                .copied()
                .collect();
            if with_k1.is_empty() {
                return grid(
                    fig.title,
                    1,
                    1,
                    vec![note_panel(
                        "no switching gain: only the sliding-mode laws have one",
                    )],
                );
            }
            let styles: Vec<_> = series_styles(series)
                .into_iter()
                .zip(series)
                .filter(|(_, s)| has_switching_gain(s.law))
                .map(|(st, _)| st)
                .collect();
            let spec = plain("k1 (rad/s²)", &|p, j| p.k1[j]);
            let panels = (0..DOF)
                .map(|j| {
                    joint_panel(
                        &with_k1,
                        &styles,
                        &spec,
                        j,
                        j == 0,
                        format!("joint {}", j + 1),
                    )
                })
                .collect();
            grid(fig.title, 3, 2, panels)
        }
        "flange_error" => {
            let styles = series_styles(series);
            let mut pb = PanelBuilder::new("flange error".into(), "‖p_d − p‖ (mm)", true);
            for (s, (color, dash)) in series.iter().zip(&styles) {
                let pts = envelope(s.trace, &|p| 1e3 * p.flange_error, true, None);
                pb.line((s.label, true), color.to_rgba(), *dash, 1, pts);
            }
            pb.mark(
                true,
                ctx.window_start,
                format!("window from {} s", tick_label(ctx.window_start, 1.0)),
                MARK_COLOR,
            );
            grid(fig.title, 1, 1, vec![pb])
        }
        "flange_xyz" => {
            let panels = ["x", "y", "z"]
                .iter()
                .enumerate()
                .map(|(a, name)| {
                    let y_label = format!("{name} (m)");
                    let spec = JointSpec {
                        y_label: &y_label,
                        get: &|p, _| p.flange[a],
                        desired: Some(&|p, _| p.flange_d[a]),
                        log_y: false,
                        hold: None,
                    };
                    let styles = series_styles(series);
                    joint_panel(series, &styles, &spec, 0, a == 0, format!("flange {name}"))
                })
                .collect();
            grid(fig.title, 3, 1, panels)
        }
        "energy" => energy_figure(fig, series),
        _ => path3d(fig, series),
    }
}

/// T, V and E − E(0) per run, min/max envelopes; runs that did not record energy are left out.
fn energy_figure(fig: &Figure, series: &[PlotSeries]) -> FigureData {
    let styles = series_styles(series);
    let recorded: Vec<(PlotSeries, (RGBColor, Stroke), f64)> = series
        .iter()
        .zip(styles)
        .filter_map(|(s, st)| {
            let e0 = s.trace.buckets().first()?.first.energy;
            e0.is_finite().then_some((*s, st, e0))
        })
        .collect();
    if recorded.is_empty() {
        return grid(
            fig.title,
            1,
            1,
            vec![note_panel(
                "energy not recorded: set output.energy = true (on by default for the open-loop \
                 laws only)",
            )],
        );
    }
    let panel = |title: &str, unit: &str, get: &dyn Fn(&TracePoint, f64) -> f64| {
        let mut pb = PanelBuilder::new(title.to_string(), unit, false);
        for (s, (color, dash), e0) in &recorded {
            let pts = envelope(s.trace, &|p| get(p, *e0), false, None);
            pb.line((s.label, true), color.to_rgba(), *dash, 1, pts);
        }
        pb
    };
    grid(
        fig.title,
        3,
        1,
        vec![
            panel("kinetic energy T", "T (J)", &|p, _| p.kinetic),
            panel("potential energy V", "V (J)", &|p, _| p.potential),
            panel("drift of E = T + V", "E − E(0) (J)", &|p, e0| {
                p.energy - e0
            }),
        ],
    )
}

/// A linear joint-signal figure without a desired curve.
fn plain<'a>(y_label: &'a str, get: JointSignal<'a>) -> JointSpec<'a> {
    JointSpec {
        y_label,
        get,
        desired: None,
        log_y: false,
        hold: None,
    }
}

fn path3d(fig: &Figure, series: &[PlotSeries]) -> FigureData {
    let finite = |p: &[f64; 3]| p.iter().all(|v| v.is_finite() && v.abs() <= AXIS_LIMIT);
    let path = |tr: &Trace, get: &dyn Fn(&TracePoint) -> [f64; 3]| -> Vec<(f64, f64, f64)> {
        tr.buckets()
            .iter()
            .flat_map(|b| {
                let one = b.count <= 1;
                [Some(get(&b.first)), (!one).then(|| get(&b.last))]
            })
            .flatten()
            .filter(|p| finite(p))
            .map(|p| (p[0], p[1], p[2]))
            .collect()
    };
    let mut lines: Vec<Line3> = Vec::new();
    if let Some(first) = series.first() {
        // Drawn first (underneath) so the actual paths stay visible on top of it.
        lines.push((
            Some("desired".into()),
            DESIRED.to_rgba(),
            Stroke::Solid,
            5,
            path(first.trace, &|p| p.flange_d),
        ));
    }
    for (s, (color, dash)) in series.iter().zip(series_styles(series)) {
        lines.push((
            Some(s.label.to_string()),
            color.to_rgba(),
            dash,
            1,
            path(s.trace, &|p| p.flange),
        ));
    }
    FigureData::Path3d {
        title: fig.title.to_string(),
        lines,
    }
}

/// The y range of a panel: the data's span padded by 5 % (log: whole decades), at least a
/// tiny span around a constant, a default when there is nothing finite. Inputs are clipped to
/// ±[`AXIS_LIMIT`] first, so the range is always finite and bounded.
fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut floored = false;
    for v in values.filter(|v| !v.is_nan()) {
        let v = if log {
            v.abs().clamp(LOG_FLOOR, AXIS_LIMIT)
        } else {
            v.clamp(-AXIS_LIMIT, AXIS_LIMIT)
        };
        if log && v <= LOG_FLOOR {
            // An exact zero (e.g. the error at t = 0) is drawn at the bottom edge; it does not
            // stretch the axis down to the floor.
            floored = true;
            continue;
        }
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return if !log {
            (-1.0, 1.0)
        } else if floored {
            (LOG_FLOOR, 1e3 * LOG_FLOOR)
        } else {
            (1e-3, 1.0)
        };
    }
    if log {
        let lo = 10f64.powf(lo.log10().floor());
        let hi = 10f64.powf(hi.log10().ceil());
        return if hi > lo { (lo, hi) } else { (lo, lo * 10.0) };
    }
    let span = hi - lo;
    let pad = if span > 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
        0.05 * span
    } else {
        1e-6 * (1.0 + lo.abs())
    };
    (lo - pad, hi + pad)
}

type DrawResult = Result<(), String>;

/// Tick text for `v` on a linear axis spanning `span`: the value rounded to 10 significant
/// digits in its shortest form (`0.00025`, `1e-5`), so ticks never show binary round-off like
/// `9.999999e-6`; values within 1e-9 of the span of zero are the rounding residue of the tick
/// grid and print as 0.
fn tick_label(v: f64, span: f64) -> String {
    if v == 0.0 || !v.is_finite() || v.abs() <= 1e-9 * span.abs() {
        return "0".into();
    }
    let rounded: f64 = format!("{v:.9e}").parse().unwrap_or(v);
    zmij::Buffer::new().format_finite(rounded).to_string()
}

/// Tick text on a linear axis: one form per axis, scientific (`5e-5`, `-2.5e-4`) when `sci`
/// (the axis' largest magnitude is below 1e-3 or from 1e6 on), else [`tick_label`]'s decimal.
fn linear_tick_label(v: f64, span: f64, sci: bool) -> String {
    if !sci || v == 0.0 || !v.is_finite() || v.abs() <= 1e-9 * span.abs() {
        return tick_label(v, span);
    }
    let rounded: f64 = format!("{v:.9e}").parse().unwrap_or(v);
    format!("{rounded:e}")
}

/// Tick text on a log axis: always the same form, mantissa `e` exponent (`1e-3`, `2e-5`,
/// `1e0`), rounded to 3 significant digits.
fn log_tick_label(v: f64) -> String {
    if !v.is_finite() || v <= 0.0 {
        return "0".into();
    }
    let rounded: f64 = format!("{v:.2e}").parse().unwrap_or(v);
    format!("{rounded:e}")
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Reduces a pixel polyline to at most four vertices per pixel column (entry, the extreme
/// nearer to it, the other extreme, exit): the same picture, bounded work and file size.
fn reduce_columns(px: impl Iterator<Item = (i32, i32)>) -> Vec<(i32, i32)> {
    let mut out: Vec<(i32, i32)> = Vec::new();
    let mut col: Option<(i32, i32, i32, i32, i32)> = None; // x, first, min, max, last
    let flush = |c: (i32, i32, i32, i32, i32), out: &mut Vec<(i32, i32)>| {
        let (x, f, mn, mx, l) = c;
        let (a, b) = if (f - mn).abs() <= (f - mx).abs() {
            (mn, mx)
        } else {
            (mx, mn)
        };
        for y in [f, a, b, l] {
            if out.last() != Some(&(x, y)) {
                out.push((x, y));
            }
        }
    };
    for (x, y) in px {
        col = match col {
            Some((cx, f, mn, mx, _)) if cx == x => Some((cx, f, mn.min(y), mx.max(y), y)),
            Some(c) => {
                flush(c, &mut out);
                Some((x, y, y, y, y))
            }
            None => Some((x, y, y, y, y)),
        };
    }
    if let Some(c) = col {
        flush(c, &mut out);
    }
    out
}

/// Keeps the vertices at least `min_gap` pixels (Chebyshev) from the previous kept one, and
/// the last: wide lines are polygons, and sub-pixel zig-zags make them ragged.
fn thin_out(px: Vec<(i32, i32)>, min_gap: i32) -> Vec<(i32, i32)> {
    let mut out: Vec<(i32, i32)> = Vec::with_capacity(px.len().min(4096));
    for p in &px {
        match out.last() {
            Some(q) if (p.0 - q.0).abs().max((p.1 - q.1).abs()) < min_gap => {}
            _ => out.push(*p),
        }
    }
    if let (Some(l), Some(o)) = (px.last(), out.last())
        && l != o
    {
        out.push(*l);
    }
    out
}

/// Splits a pixel polyline into the pieces drawn by `pattern` (on/off lengths in pixels along
/// the line; empty = solid). Vertical extents within one pixel column (an envelope's min–max)
/// do not advance the pattern and are drawn whenever the pattern is on or they are 3 px or
/// longer, so no excursion disappears in a gap.
fn dash_pieces(px: &[(i32, i32)], pattern: &[f64]) -> Vec<Vec<(i32, i32)>> {
    if pattern.is_empty() || px.len() < 2 {
        return if px.is_empty() {
            Vec::new()
        } else {
            vec![px.to_vec()]
        };
    }
    let mut pieces: Vec<Vec<(i32, i32)>> = Vec::new();
    let mut run: Vec<(i32, i32)> = Vec::new();
    let (mut idx, mut left) = (0usize, pattern[0]);
    let on = |idx: usize| idx.is_multiple_of(2);
    let flush = |run: &mut Vec<(i32, i32)>, pieces: &mut Vec<Vec<(i32, i32)>>| {
        if run.len() >= 2 {
            pieces.push(std::mem::take(run));
        } else {
            run.clear();
        }
    };
    for w in px.windows(2) {
        let (a, b) = (w[0], w[1]);
        if a.0 == b.0 {
            if on(idx) {
                if run.last() != Some(&a) {
                    flush(&mut run, &mut pieces);
                    run.push(a);
                }
                run.push(b);
            } else if (a.1 - b.1).abs() >= 3 {
                pieces.push(vec![a, b]);
            }
            continue;
        }
        let (ax, ay) = (f64::from(a.0), f64::from(a.1));
        let (dx, dy) = (f64::from(b.0) - ax, f64::from(b.1) - ay);
        let len = dx.hypot(dy);
        let mut done = 0.0;
        while done < len {
            let step = left.min(len - done);
            let s0 = done / len;
            done += step;
            left -= step;
            let s1 = done / len;
            if on(idx) {
                let p0 = ((ax + s0 * dx).round() as i32, (ay + s0 * dy).round() as i32);
                let p1 = ((ax + s1 * dx).round() as i32, (ay + s1 * dy).round() as i32);
                if run.last() != Some(&p0) {
                    flush(&mut run, &mut pieces);
                    run.push(p0);
                }
                run.push(p1);
            }
            if left <= 1e-9 {
                if on(idx) {
                    flush(&mut run, &mut pieces);
                }
                idx = (idx + 1) % pattern.len();
                left = pattern[idx];
            }
        }
    }
    flush(&mut run, &mut pieces);
    pieces
}

/// Draws a data-space polyline (already mapped to pixels relative to `area`) with a dash
/// pattern; width 2 draws each piece a second time one pixel over.
fn draw_pixel_line<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    px: Vec<(i32, i32)>,
    color: RGBAColor,
    dash: Stroke,
    width: u32,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let px = if width >= 3 {
        thin_out(px, 2)
    } else {
        reduce_columns(px.into_iter())
    };
    let pieces = dash_pieces(&px, dash.pattern());
    let style = ShapeStyle::from(color).stroke_width(if width >= 3 { width } else { 1 });
    for piece in pieces {
        if width == 2 {
            let (w, h) = piece.iter().fold((0, 0), |(w, h), p| {
                (
                    w.max((p.0 - piece[0].0).abs()),
                    h.max((p.1 - piece[0].1).abs()),
                )
            });
            let off = if w >= h { (0, 1) } else { (1, 0) };
            let shifted: Vec<_> = piece.iter().map(|p| (p.0 + off.0, p.1 + off.1)).collect();
            area.draw(&PathElement::new(shifted, style)).map_err(err)?;
        }
        area.draw(&PathElement::new(piece, style)).map_err(err)?;
    }
    Ok(())
}

/// A legend sample of a line style: up to four pieces of the dash pattern over 26 px.
fn legend_sample<'a, DB: DrawingBackend + 'a>(
    (x, y): (i32, i32),
    color: RGBAColor,
    dash: Stroke,
    width: u32,
) -> impl IntoDynElement<'a, DB, (i32, i32)> {
    let style = ShapeStyle::from(color).stroke_width(width.clamp(1, 8));
    let mut pieces = dash_pieces(&[(0, 0), (26, 0)], dash.pattern());
    pieces.resize(4, vec![(0, 0)]);
    let mut it = pieces.into_iter();
    let mut next = || PathElement::new(it.next().unwrap_or_default(), style);
    EmptyElement::at((x, y)) + next() + next() + next() + next()
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    x_range: (f64, f64),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let marks_y = p.marks.iter().filter(|m| !m.vertical).map(|m| m.value);
    let (y0, y1) = range(
        p.lines
            .iter()
            .flat_map(|l| l.points.iter().map(|q| q.1))
            .chain(marks_y),
        p.log_y,
    );
    let mut b = ChartBuilder::on(area);
    b.caption(&p.title, ("sans-serif", 16))
        .margin(6)
        .x_label_area_size(34)
        .y_label_area_size(70);
    let x_span = x_range.1 - x_range.0;
    let x_sci = x_range.0.abs().max(x_range.1.abs()) >= 1e6;
    let x_fmt = |v: &f64| linear_tick_label(*v, x_span, x_sci);
    macro_rules! body {
        ($chart:ident, $y_fmt:expr) => {{
            $chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(p.y_label.as_str())
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 13))
                .light_line_style(RGBColor(235, 235, 235))
                .x_label_formatter(&x_fmt)
                .y_label_formatter(&$y_fmt)
                .draw()
                .map_err(err)?;
            let mut legends = Vec::new();
            {
                let plot = $chart.plotting_area().strip_coord_spec();
                let (bx, by) = plot.get_base_pixel();
                let (w, h) = plot.dim_in_pixel();
                let (w, h) = (w as i32, h as i32);
                let to_px = |q: &(f64, f64)| {
                    let (px, py) = $chart.plotting_area().map_coordinate(q);
                    ((px - bx).clamp(-1, w + 1), (py - by).clamp(-1, h + 1))
                };
                let font = ("sans-serif", 12).into_font();
                for m in &p.marks {
                    let (pts, at) = if m.vertical {
                        if m.value < x_range.0 || m.value > x_range.1 {
                            continue;
                        }
                        let pts = vec![(m.value, y0), (m.value, y1)];
                        let bottom = to_px(&(m.value, y0));
                        (pts, (bottom.0 + 4, bottom.1 - 18))
                    } else {
                        let pts = vec![(x_range.0, m.value), (x_range.1, m.value)];
                        let left = to_px(&(x_range.0, m.value));
                        // Above the line, or below it when the line is the top edge.
                        let y = if left.1 < 18 { left.1 + 3 } else { left.1 - 15 };
                        (pts, (left.0 + 4, y))
                    };
                    let px = pts.iter().map(|q| to_px(q)).collect();
                    draw_pixel_line(&plot, px, m.color.to_rgba(), Stroke::Dashed, 1)?;
                    plot.draw(&Text::new(
                        m.label.clone(),
                        at,
                        font.clone().color(&m.color),
                    ))
                    .map_err(err)?;
                }
                for l in draw_order(&p.lines) {
                    let px = l.points.iter().map(|q| to_px(q)).collect();
                    draw_pixel_line(&plot, px, l.color, l.dash, l.width)?;
                }
                for l in &p.lines {
                    if let Some(label) = &l.label {
                        legends.push((label.as_str(), l.color, l.dash, l.width));
                    }
                }
            }
            let any_label = !legends.is_empty();
            for (label, c, d, wd) in legends {
                $chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                    .map_err(err)?
                    .label(label)
                    .legend(move |xy| legend_sample::<DB>(xy, c, d, wd));
            }
            if any_label {
                $chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::UpperRight)
                    .label_font(("sans-serif", 12))
                    .background_style(WHITE.mix(0.85))
                    .border_style(RGBColor(160, 160, 160))
                    .draw()
                    .map_err(err)?;
            }
        }};
    }
    if p.log_y {
        let mut chart = b
            .build_cartesian_2d(x_range.0..x_range.1, (y0..y1).log_scale())
            .map_err(err)?;
        body!(chart, |v: &f64| log_tick_label(*v));
    } else {
        let mut chart = b
            .build_cartesian_2d(x_range.0..x_range.1, y0..y1)
            .map_err(err)?;
        let sci = y0.abs().max(y1.abs()) < 1e-3 || y0.abs().max(y1.abs()) >= 1e6;
        body!(chart, |v: &f64| linear_tick_label(*v, y1 - y0, sci));
    }
    Ok(())
}

/// The order lines are drawn in: wide reference lines first, then by decreasing total
/// variation, so a chattering band lies under the smooth curves instead of hiding them.
fn draw_order(lines: &[Line]) -> Vec<&Line> {
    let variation =
        |l: &Line| -> f64 { l.points.windows(2).map(|w| (w[1].1 - w[0].1).abs()).sum() };
    let mut order: Vec<(bool, f64, &Line)> = lines
        .iter()
        .map(|l| (l.width < 3, -variation(l), l))
        .collect();
    order.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    order.into_iter().map(|(_, _, l)| l).collect()
}

fn x_span(p: &Panel) -> Option<(f64, f64)> {
    if p.x_range.is_some() {
        return p.x_range;
    }
    let mut r: Option<(f64, f64)> = None;
    for l in &p.lines {
        for q in &l.points {
            r = Some(r.map_or((q.0, q.0), |(a, b)| (a.min(q.0), b.max(q.0))));
        }
    }
    r
}

fn render<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, data: &FigureData) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(err)?;
    match data {
        FigureData::Grid {
            title,
            rows,
            cols,
            panels,
        } => {
            let inner = root.titled(title, ("sans-serif", 22)).map_err(err)?;
            let areas = inner.split_evenly((*rows, *cols));
            // A shared time axis for the panels without their own.
            let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
            for p in panels.iter().filter(|p| p.x_range.is_none()) {
                if let Some((a, b)) = x_span(p) {
                    x0 = x0.min(a);
                    x1 = x1.max(b);
                }
            }
            let shared = if x1 > x0 {
                (x0, x1)
            } else if x0.is_finite() {
                (x0, x0 + 1.0)
            } else {
                (0.0, 1.0)
            };
            for (area, p) in areas.iter().zip(panels) {
                let xr = match p.x_range {
                    Some((a, b)) if b > a => (a, b),
                    Some((a, _)) => (a, a + 1.0),
                    None => shared,
                };
                draw_panel(area, p, xr)?;
            }
        }
        FigureData::Path3d { title, lines } => {
            let inner = root.titled(title, ("sans-serif", 22)).map_err(err)?;
            let all = || lines.iter().flat_map(|l| l.4.iter());
            // Equal scales on the three axes (a cube around the paths), so the geometry of the
            // path is not distorted by autoscaling a nearly flat coordinate.
            let rx = range(all().map(|p| p.0), false);
            let ry = range(all().map(|p| p.1), false);
            let rz = range(all().map(|p| p.2), false);
            let half = [rx, ry, rz]
                .iter()
                .map(|r| 0.5 * (r.1 - r.0))
                .fold(1e-6_f64, f64::max);
            let cube = |r: (f64, f64)| {
                let c = 0.5 * (r.0 + r.1);
                (c - half, c + half)
            };
            let ((x0, x1), (y0, y1), (z0, z1)) = (cube(rx), cube(ry), cube(rz));
            let mut chart = ChartBuilder::on(&inner)
                .margin(20)
                .build_cartesian_3d(x0..x1, z0..z1, y0..y1)
                .map_err(err)?;
            chart.with_projection(|mut pb| {
                pb.pitch = 0.45;
                pb.yaw = 0.7;
                pb.scale = 0.85;
                pb.into_matrix()
            });
            let fmt = |v: &f64| tick_label(*v, 2.0 * half);
            chart
                .configure_axes()
                .label_style(("sans-serif", 12))
                .light_grid_style(RGBColor(230, 230, 230))
                .max_light_lines(3)
                .x_formatter(&fmt)
                .y_formatter(&fmt)
                .z_formatter(&fmt)
                .draw()
                .map_err(err)?;
            let mut legends = Vec::new();
            {
                let plot = chart.plotting_area().strip_coord_spec();
                let (bx, by) = plot.get_base_pixel();
                let to_px = |q: (f64, f64, f64)| {
                    let (px, py) = chart.plotting_area().map_coordinate(&q);
                    (px - bx, py - by)
                };
                // Axis titles at the far end of each axis (plot coordinates are (x, z, y)).
                let font = ("sans-serif", 15).into_font();
                for (label, at) in [
                    ("x (m)", (x1, z0, y0)),
                    ("y (m)", (x0, z0, y1)),
                    ("z (m), up", (x0, z1, y0)),
                ] {
                    let (px, py) = to_px(at);
                    plot.draw(&Text::new(label, (px + 6, py - 6), font.clone()))
                        .map_err(err)?;
                }
                for (label, color, dash, width, pts) in lines {
                    // Plot coordinates: (x, z, y) so that z (up) is the vertical axis.
                    let px = pts.iter().map(|p| to_px((p.0, p.2, p.1))).collect();
                    draw_pixel_line(&plot, px, *color, *dash, *width)?;
                    if let Some(label) = label {
                        legends.push((label.as_str(), *color, *dash, *width));
                    }
                }
            }
            for (label, c, d, w) in legends {
                chart
                    .draw_series(std::iter::empty::<PathElement<(f64, f64, f64)>>())
                    .map_err(err)?
                    .label(label)
                    .legend(move |xy| legend_sample::<DB>(xy, c, d, w));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font(("sans-serif", 14))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(160, 160, 160))
                .draw()
                .map_err(err)?;
            inner
                .draw(&Text::new(
                    "base frame; equal scales on x, y, z (m)",
                    (20, 10),
                    ("sans-serif", 13),
                ))
                .map_err(err)?;
        }
    }
    root.present().map_err(err)
}

fn size_of(data: &FigureData) -> (u32, u32) {
    match data {
        FigureData::Grid {
            rows: 1, cols: 1, ..
        } => (1100, 600),
        FigureData::Grid { cols: 1, .. } => (1100, 900),
        FigureData::Grid { rows, .. } if *rows > 3 => (1500, 1900),
        FigureData::Grid { .. } => (1500, 1050),
        FigureData::Path3d { .. } => (1000, 850),
    }
}

/// Draws every figure of [`FIGURES`] for `series` into `dir` as `STEM.png` and `STEM.svg`,
/// with the limits, bands and hold period of `ctx`.
///
/// # Errors
/// [`SimError::Plot`] naming the file when plotters fails.
pub fn draw_figures(
    dir: &Path,
    series: &[PlotSeries],
    ctx: &FigureContext,
) -> Result<Vec<Figure>, SimError> {
    if !register_font() {
        return Err(SimError::Plot {
            path: dir.to_path_buf(),
            message: "the embedded font could not be loaded".into(),
        });
    }
    let next = AtomicUsize::new(0);
    let work = || -> Result<(), SimError> {
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            let Some(fig) = FIGURES.get(i) else {
                return Ok(());
            };
            let data = figure_data(fig, series, ctx);
            let size = size_of(&data);
            let png = dir.join(format!("{}.png", fig.stem));
            render(BitMapBackend::new(&png, size).into_drawing_area(), &data).map_err(
                |message| SimError::Plot {
                    path: png.clone(),
                    message,
                },
            )?;
            let svg = dir.join(format!("{}.svg", fig.stem));
            render(SVGBackend::new(&svg, size).into_drawing_area(), &data).map_err(|message| {
                SimError::Plot {
                    path: svg.clone(),
                    message,
                }
            })?;
        }
    };
    std::thread::scope(|scope| {
        let helper = scope.spawn(work);
        let mine = work();
        let theirs = helper.join().unwrap_or_else(|_| {
            Err(SimError::Plot {
                path: dir.to_path_buf(),
                message: "the plotting thread panicked".into(),
            })
        });
        mine.and(theirs)
    })?;
    Ok(FIGURES.to_vec())
}

#[cfg(test)]
mod tests {
    use std::time::{Duration, Instant};

    use super::*;
    use crate::simulate::{Sample, SampleSink};

    fn trace_of(n: usize, max_points: usize, f: impl Fn(usize, &mut Sample)) -> Trace {
        let mut tr = Trace::new(max_points, 0.0, 0.02);
        for k in 0..n {
            let mut s = Sample {
                t: k as f64 * 1e-3,
                ..Sample::default()
            };
            f(k, &mut s);
            tr.record(&s).unwrap();
        }
        tr
    }

    fn series<'a>(law: Law, label: &'a str, trace: &'a Trace) -> PlotSeries<'a> {
        PlotSeries { label, law, trace }
    }

    fn grid_panels(d: FigureData) -> Vec<Panel> {
        match d {
            FigureData::Grid { panels, .. } => panels,
            FigureData::Path3d { .. } => panic!("not a grid"),
        }
    }

    fn figure(stem: &str) -> &'static Figure {
        FIGURES.iter().find(|f| f.stem == stem).unwrap()
    }

    #[test]
    fn zoh_step_rendering_has_two_vertices_per_sample() {
        let steps = zoh_steps([(0.0, 1.0), (1e-3, -2.0), (2e-3, 3.0)].into_iter(), 1e-3);
        assert_eq!(steps.len(), 6);
        assert_eq!(steps[0], (0.0, 1.0));
        assert_eq!(steps[1], (1e-3, 1.0));
        assert_eq!(steps[2], (1e-3, -2.0));
        // Through the figure: full-rate zoom and an undecimated trace, held over T = 1 ms.
        let tr = trace_of(50, 1000, |k, s| {
            s.tau[0] = if k % 2 == 0 { 50.0 } else { -18.0 }
        });
        let ctx = FigureContext {
            hold_period: Some(1e-3),
            ..FigureContext::default()
        };
        let s = [series(Law::Smc, "smc", &tr)];
        let zoom = grid_panels(figure_data(figure("torques_zoom"), &s, &ctx));
        assert_eq!(tr.zoom().len(), 21);
        assert_eq!(zoom[0].lines[0].points.len(), 2 * tr.zoom().len());
        let full = grid_panels(figure_data(figure("torques"), &s, &ctx));
        let pts = &full[0].lines[0].points;
        assert_eq!(pts.len(), 2 * 50);
        for (k, w) in pts.chunks(2).enumerate() {
            assert_eq!(w[0].1, w[1].1, "held value");
            assert!((w[1].0 - w[0].0 - 1e-3).abs() < 1e-12, "held over T");
            assert!((w[0].0 - k as f64 * 1e-3).abs() < 1e-12);
        }
    }

    #[test]
    fn decimated_chattering_draws_both_phases_in_every_bucket() {
        let tr = trace_of(20_000, 100, |k, s| {
            s.tau[0] = if k % 2 == 0 { 50.0 } else { -18.0 };
            s.signals.s[0] = if k % 2 == 0 { 0.3 } else { -0.3 };
        });
        assert!(tr.buckets().len() <= 100);
        for hold in [None, Some(1e-3)] {
            for b in tr.buckets() {
                for (get, hi, lo) in [
                    (&(|p: &TracePoint| p.tau[0]) as Signal, 50.0, -18.0),
                    (&|p: &TracePoint| p.s[0], 0.3, -0.3),
                ] {
                    let mut v = Vec::new();
                    bucket_vertices(b, get, false, hold, &mut v);
                    assert!(v.iter().any(|p| p.1 >= hi - 1e-12), "{v:?}");
                    assert!(v.iter().any(|p| p.1 <= lo + 1e-12), "{v:?}");
                }
            }
        }
        // The figure's polyline, mapped to pixels, keeps both extremes too.
        let s = [series(Law::Smc, "smc", &tr)];
        let panels = grid_panels(figure_data(
            figure("torques"),
            &s,
            &FigureContext::default(),
        ));
        let pts = &panels[0].lines[0].points;
        let (lo, hi) = pts
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
        assert_eq!((lo, hi), (-18.0, 50.0));
        let flips = pts.windows(2).filter(|w| w[0].1 * w[1].1 < 0.0).count();
        assert!(
            flips >= tr.buckets().len(),
            "a band, not one phase: {flips}"
        );
    }

    #[test]
    fn log_abs_envelope_uses_the_magnitudes() {
        let tr = trace_of(1000, 10, |k, s| {
            s.reference.q[0] = if k % 2 == 0 { 1e-3 } else { -2e-3 };
        });
        let b = tr.buckets()[0];
        let mut v = Vec::new();
        bucket_vertices(&b, &|p| p.e[0], true, None, &mut v);
        let lo = v.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        let hi = v.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert_eq!(
            (lo, hi),
            (1e-3, 2e-3),
            "|e| never reaches 0 between samples"
        );
    }

    #[test]
    fn dash_patterns_split_lines_but_keep_excursions() {
        let line = [(0, 0), (100, 0)];
        assert_eq!(dash_pieces(&line, Stroke::Solid.pattern()).len(), 1);
        for d in [Stroke::Dashed, Stroke::Dotted, Stroke::DashDot] {
            let pieces = dash_pieces(&line, d.pattern());
            assert!(pieces.len() >= 5, "{d:?}: {}", pieces.len());
            // Patterns differ: the lengths of the drawn pieces.
            let on: i32 = pieces.iter().map(|p| p.last().unwrap().0 - p[0].0).sum();
            assert!(on > 10 && on < 90, "{d:?}: {on}");
        }
        // A 40 px vertical excursion in one pixel column is drawn even if it falls in a gap.
        let spike = [(0, 0), (5, 0), (6, 0), (6, 40), (6, 0), (7, 0), (20, 0)];
        for d in [Stroke::Dashed, Stroke::Dotted, Stroke::DashDot] {
            let pieces = dash_pieces(&reduce_columns(spike.into_iter()), d.pattern());
            assert!(
                pieces
                    .iter()
                    .any(|p| p.iter().any(|q| q.1 == 40) && p.iter().any(|q| q.1 == 0)),
                "{d:?}"
            );
        }
        // Column reduction keeps at most 4 vertices per column, min and max included.
        let dense: Vec<_> = (0..1000).map(|k| (k / 100, (k % 7) * 10)).collect();
        let r = reduce_columns(dense.into_iter());
        assert!(r.len() <= 40);
        for x in 0..10 {
            let ys: Vec<_> = r.iter().filter(|p| p.0 == x).map(|p| p.1).collect();
            assert!(ys.contains(&0) && ys.contains(&60), "{ys:?}");
        }
    }

    #[test]
    fn laws_without_k1_or_s_draw_no_such_line() {
        let tr = trace_of(100, 100, |_, s| {
            s.signals.k1 = [5.0; DOF];
            s.signals.s = [0.1; DOF];
        });
        let ct = trace_of(100, 100, |_, _| {});
        let ctx = FigureContext::default();
        let s = [
            series(Law::ComputedTorque, "computed-torque", &ct),
            series(Law::Smc, "smc", &tr),
            series(Law::Fgstsm, "fgstsm", &tr),
        ];
        let k1 = grid_panels(figure_data(figure("gain_k1"), &s, &ctx));
        assert_eq!(k1.len(), DOF);
        for p in &k1 {
            assert_eq!(p.lines.len(), 2);
        }
        assert_eq!(k1[0].lines[0].label.as_deref(), Some("smc"));
        // s: one column per unit (rad/s for SMC, rad for FGSTSM), one joint per row.
        let sv = grid_panels(figure_data(figure("sliding_variables"), &s, &ctx));
        assert_eq!(sv.len(), 2 * DOF);
        for (i, p) in sv.iter().enumerate() {
            assert_eq!(p.lines.len(), 1);
            let unit = if i % 2 == 0 { "s (rad/s)" } else { "s (rad)" };
            assert_eq!(p.y_label, unit);
        }
        assert_eq!(sv[0].lines[0].label.as_deref(), Some("smc"));
        assert_eq!(sv[1].lines[0].label.as_deref(), Some("fgstsm"));
        // Only computed torque: a note, no lines.
        let only = grid_panels(figure_data(figure("gain_k1"), &s[..1], &ctx));
        assert!(only.iter().all(|p| p.lines.is_empty()));
        let only = grid_panels(figure_data(figure("sliding_variables"), &s[..1], &ctx));
        assert!(only.iter().all(|p| p.lines.is_empty()));
    }

    #[test]
    fn overlapping_series_get_distinct_styles() {
        let tr = trace_of(10, 10, |_, _| {});
        let s = [
            series(Law::ComputedTorque, "ct", &tr),
            series(Law::Smc, "smc", &tr),
            series(Law::Ntsm, "ntsm", &tr),
            series(Law::Fgstsm, "fgstsm", &tr),
            series(Law::Fgstsm, "fgstsm-tuned", &tr),
        ];
        let st = series_styles(&s);
        for i in 0..4 {
            for k in 0..i {
                assert_ne!(st[i].1, st[k].1, "dash {i} vs {k}");
                assert_ne!(st[i].0, st[k].0, "colour {i} vs {k}");
            }
        }
        assert_ne!(st[4].0, st[3].0, "a repeated law gets another colour");
    }

    #[test]
    fn error_log_figure_has_bands_window_and_one_tick_format() {
        let tr = trace_of(100, 100, |k, s| {
            s.reference.q[0] = 0.1 * (-(k as f64) / 10.0).exp()
        });
        let ctx = FigureContext {
            window_start: 0.05,
            bands: vec![1e-2, 1e-3, 1e-4, 1e-5],
            ..FigureContext::default()
        };
        let s = [series(Law::Fgstsm, "fgstsm", &tr)];
        let panels = grid_panels(figure_data(figure("position_errors_log"), &s, &ctx));
        for p in &panels {
            assert!(p.log_y);
            let h: Vec<_> = p.marks.iter().filter(|m| !m.vertical).collect();
            assert_eq!(h.len(), 4);
            assert_eq!(h[1].value, 1e-3);
            assert_eq!(h[1].label, "ε = 1e-3");
            let v: Vec<_> = p.marks.iter().filter(|m| m.vertical).collect();
            assert_eq!(v.len(), 1);
            assert_eq!(v[0].value, 0.05);
        }
        for (v, want) in [(1e-3, "1e-3"), (1.0, "1e0"), (2e-5, "2e-5"), (10.0, "1e1")] {
            assert_eq!(log_tick_label(v), want);
        }
        // Linear axes: one form per axis too (no "0.00005" beside "5e-6").
        assert_eq!(linear_tick_label(5e-5, 1e-4, true), "5e-5");
        assert_eq!(linear_tick_label(5e-6, 1e-4, true), "5e-6");
        assert_eq!(linear_tick_label(0.005, 0.02, false), "0.005");
        for v in [1e-12, 1e-7, 3e-4, 0.5, 1.0, 100.0] {
            let l = log_tick_label(v);
            let (m, e) = l.split_once('e').unwrap();
            assert!(m.parse::<f64>().is_ok() && e.parse::<i32>().is_ok(), "{l}");
        }
    }

    #[test]
    fn saturated_torques_show_limits_and_the_commanded_torque() {
        let tr = trace_of(200, 100, |k, s| {
            s.tau_command[1] = if k % 2 == 0 { 400.0 } else { -90.0 };
            s.tau[1] = s.tau_command[1].clamp(-150.0, 150.0);
        });
        let ctx = FigureContext {
            effort_limit: [150.0, 150.0, 150.0, 28.0, 28.0, 28.0],
            saturation: true,
            hold_period: Some(1e-3),
            ..FigureContext::default()
        };
        let s = [series(Law::Smc, "smc", &tr)];
        let panels = grid_panels(figure_data(figure("torques"), &s, &ctx));
        let j2 = &panels[1];
        let limits: Vec<_> = j2.marks.iter().map(|m| m.value).collect();
        assert_eq!(limits, vec![150.0, -150.0]);
        assert_eq!(j2.lines.len(), 2, "commanded and applied");
        let cmd_max = j2.lines[0]
            .points
            .iter()
            .map(|p| p.1)
            .fold(f64::MIN, f64::max);
        assert_eq!(cmd_max, 300.0, "commanded drawn, capped at 2 τ_max");
        assert!(j2.title.contains("2 τ_max"));
        // Joint 1 never clipped: applied only. Without saturation: no limits.
        assert_eq!(panels[0].lines.len(), 1);
        let off = grid_panels(figure_data(
            figure("torques"),
            &s,
            &FigureContext {
                saturation: false,
                ..ctx
            },
        ));
        assert!(off[1].marks.is_empty() && off[1].lines.len() == 1);
    }

    fn wild_trace() -> Trace {
        trace_of(300, 64, |k, s| {
            let v = match k % 5 {
                0 => 1e308,
                1 => f64::NAN,
                2 => -f64::MAX,
                3 => f64::INFINITY,
                _ => 1.0,
            };
            s.q = [v; DOF];
            s.reference.q = [1.0; DOF];
            s.qd = [v; DOF];
            s.tau = [v; DOF];
            s.tau_command = [v; DOF];
            s.signals.s = [v; DOF];
            s.signals.k1 = [if k > 100 { 1e308 } else { 5.0 }; DOF];
            s.flange = [v; 3];
            s.flange_desired = [0.3, 0.1, 0.4];
        })
    }

    #[test]
    fn astronomical_and_non_finite_values_give_bounded_ranges() {
        let tr = wild_trace();
        let nan_only = trace_of(20, 64, |_, s| s.q = [f64::NAN; DOF]);
        let s = [
            series(Law::Smc, "smc", &tr),
            series(Law::Fgstsm, "fgstsm", &nan_only),
        ];
        let ctx = FigureContext {
            effort_limit: [f64::MAX; DOF],
            saturation: true,
            window_start: f64::NAN,
            bands: vec![1e-3, f64::INFINITY, -1.0],
            hold_period: Some(1e-3),
        };
        for fig in FIGURES {
            if let FigureData::Grid { panels, .. } = figure_data(fig, &s, &ctx) {
                for p in &panels {
                    for l in &p.lines {
                        for q in &l.points {
                            assert!(q.0.is_finite() && q.1.abs() <= AXIS_LIMIT, "{}", fig.stem);
                        }
                    }
                    let (y0, y1) = range(
                        p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.1)),
                        p.log_y,
                    );
                    assert!(y0.is_finite() && y1.is_finite() && y1 > y0, "{}", fig.stem);
                    if p.log_y {
                        assert!(
                            y0 >= 0.1 * LOG_FLOOR && y1 <= 10.0 * AXIS_LIMIT,
                            "{}",
                            fig.stem
                        );
                    } else {
                        assert!(y1 - y0 <= 3.0 * AXIS_LIMIT, "{}", fig.stem);
                    }
                }
            }
        }
        let q = grid_panels(figure_data(figure("joint_positions"), &s, &ctx));
        assert!(q[0].title.contains("clipped"), "{}", q[0].title);
        let q = grid_panels(figure_data(figure("joint_positions"), &s[1..], &ctx));
        assert!(q[0].title.contains("no finite values"), "{}", q[0].title);
        assert!(range([f64::NAN, f64::INFINITY].into_iter(), false).1 <= AXIS_LIMIT * 1.1);
    }

    #[test]
    fn astronomical_and_non_finite_values_draw_promptly() {
        let tr = wild_trace();
        let s = [
            series(Law::Smc, "smc", &tr),
            series(Law::ComputedTorque, "computed-torque", &tr),
        ];
        let ctx = FigureContext {
            effort_limit: [150.0, 150.0, 150.0, 28.0, 28.0, 28.0],
            saturation: true,
            window_start: 0.1,
            bands: vec![1e-2, 1e-3],
            hold_period: Some(1e-3),
        };
        let dir = std::env::temp_dir().join(format!("sim-plots-wild-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let start = Instant::now();
        let figs = draw_figures(&dir, &s, &ctx).unwrap();
        let took = start.elapsed();
        for f in &figs {
            assert!(dir.join(format!("{}.png", f.stem)).is_file());
            assert!(dir.join(format!("{}.svg", f.stem)).is_file());
        }
        std::fs::remove_dir_all(&dir).ok();
        // Every figure of a 300-sample trace, PNG + SVG: well under a second in a release
        // build; the bound leaves room for unoptimised test builds on a loaded machine.
        assert!(took < Duration::from_secs(20), "took {took:?}");
    }
}
