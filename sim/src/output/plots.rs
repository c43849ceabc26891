//! The figures of a run or a comparison (the study's figures 9–23), drawn with plotters into
//! PNG and SVG. Text is rendered with the DejaVu Sans font embedded in the binary
//! (`sim/assets/DejaVuSans.ttf`, Bitstream Vera licence beside it) through plotters'
//! `ab_glyph` backend, so no system font or fontconfig is needed.
//!
//! Each figure is built once as backend-independent data (panels of lines) and rendered to both
//! formats; figures are rendered on two threads.

use std::path::Path;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

use controllers::DOF;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::trace::{Trace, TracePoint};
use crate::SimError;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

fn register_font() -> bool {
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
        title: "Joint positions q (rad): actual vs desired (dashed)",
    },
    Figure {
        stem: "position_errors",
        title: "Position errors e = q_d − q (rad)",
    },
    Figure {
        stem: "position_errors_log",
        title: "|e| on a log scale (rad): convergence and t_ε",
    },
    Figure {
        stem: "velocity_errors",
        title: "Velocity errors ė = q̇_d − q̇ (rad/s)",
    },
    Figure {
        stem: "torques",
        title: "Applied torques τ (N·m)",
    },
    Figure {
        stem: "torques_zoom",
        title: "Applied torques τ (N·m), full rate in the zoom window: chattering",
    },
    Figure {
        stem: "sliding_variables",
        title: "Sliding variables s (rad/s for SMC, rad for NTSM/FGSTSM)",
    },
    Figure {
        stem: "gain_k1",
        title: "Switching gain k1(t) (rad/s²), scheduled for FGSTSM",
    },
    Figure {
        stem: "flange_xyz",
        title: "Flange position x, y, z (m): actual vs desired (dashed)",
    },
    Figure {
        stem: "flange_path_3d",
        title: "Flange path in 3D (m): actual vs desired (wide grey)",
    },
];

/// One run to draw.
#[derive(Clone, Copy, Debug)]
pub struct PlotSeries<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Its trace.
    pub trace: &'a Trace,
}

#[derive(Clone, Debug)]
struct Line {
    label: Option<String>,
    color: RGBColor,
    dashed: bool,
    points: Vec<(f64, f64)>,
}

#[derive(Clone, Debug)]
struct Panel {
    title: String,
    y_label: String,
    log_y: bool,
    lines: Vec<Line>,
}

/// A 3D polyline: legend label, colour, points (x, y, z) in m.
type Line3 = (Option<String>, RGBColor, Vec<(f64, f64, f64)>);

/// Extracts one per-joint signal from a trace point.
type JointSignal<'a> = &'a dyn Fn(&TracePoint) -> [f64; DOF];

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

/// A fixed colour per known law, a palette for the rest.
fn color_for(label: &str, index: usize) -> RGBColor {
    const PALETTE: [RGBColor; 8] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
    ];
    match label {
        "computed-torque" => RGBColor(127, 127, 127),
        "smc" => RGBColor(214, 39, 40),
        "ntsm" => RGBColor(31, 119, 180),
        "fgstsm" => RGBColor(44, 160, 44),
        _ => PALETTE[(index + 3) % PALETTE.len()],
    }
}

const DESIRED: RGBColor = RGBColor(0, 0, 0);
const DESIRED_3D: RGBColor = RGBColor(170, 170, 170);

fn finite_points(it: impl Iterator<Item = (f64, f64)>) -> Vec<(f64, f64)> {
    it.filter(|(x, y)| x.is_finite() && y.is_finite()).collect()
}

fn joint_panels(
    series: &[PlotSeries],
    y_label: &str,
    get: impl Fn(&TracePoint) -> [f64; DOF],
    desired: Option<JointSignal>,
    log_y: bool,
) -> Vec<Panel> {
    (0..DOF)
        .map(|j| {
            let mut lines = Vec::new();
            for (k, s) in series.iter().enumerate() {
                let pts = s.trace.points.iter().map(|p| {
                    let v = get(p)[j];
                    (p.t, if log_y { v.abs().max(1e-12) } else { v })
                });
                lines.push(Line {
                    label: (j == 0).then(|| s.label.to_string()),
                    color: color_for(s.label, k),
                    dashed: false,
                    points: finite_points(pts),
                });
            }
            if let (Some(d), Some(first)) = (desired, series.first()) {
                lines.push(Line {
                    label: (j == 0).then(|| "desired".to_string()),
                    color: DESIRED,
                    dashed: true,
                    points: finite_points(first.trace.points.iter().map(|p| (p.t, d(p)[j]))),
                });
            }
            Panel {
                title: format!("joint {}", j + 1),
                y_label: y_label.to_string(),
                log_y,
                lines,
            }
        })
        .collect()
}

fn figure_data(fig: &Figure, series: &[PlotSeries]) -> FigureData {
    let grid = |panels: Vec<Panel>| FigureData::Grid {
        title: fig.title.to_string(),
        rows: 3,
        cols: 2,
        panels,
    };
    match fig.stem {
        "joint_positions" => grid(joint_panels(
            series,
            "q (rad)",
            |p| p.q,
            Some(&|p: &TracePoint| p.q_d),
            false,
        )),
        "position_errors" => grid(joint_panels(series, "e (rad)", |p| p.e, None, false)),
        "position_errors_log" => grid(joint_panels(series, "|e| (rad)", |p| p.e, None, true)),
        "velocity_errors" => grid(joint_panels(series, "ė (rad/s)", |p| p.ed, None, false)),
        "torques" => grid(joint_panels(series, "τ (N·m)", |p| p.tau, None, false)),
        "sliding_variables" => grid(joint_panels(series, "s", |p| p.s, None, false)),
        "gain_k1" => grid(joint_panels(series, "k1 (rad/s²)", |p| p.k1, None, false)),
        "torques_zoom" => {
            let panels = (0..DOF)
                .map(|j| Panel {
                    title: format!("joint {}", j + 1),
                    y_label: "τ (N·m)".into(),
                    log_y: false,
                    lines: series
                        .iter()
                        .enumerate()
                        .map(|(k, s)| Line {
                            label: (j == 0).then(|| s.label.to_string()),
                            color: color_for(s.label, k),
                            dashed: false,
                            points: finite_points(s.trace.zoom.iter().map(|(t, tau)| (*t, tau[j]))),
                        })
                        .collect(),
                })
                .collect();
            grid(panels)
        }
        "flange_xyz" => {
            let panels = ["x", "y", "z"]
                .iter()
                .enumerate()
                .map(|(a, name)| {
                    let mut lines: Vec<Line> = series
                        .iter()
                        .enumerate()
                        .map(|(k, s)| Line {
                            label: (a == 0).then(|| s.label.to_string()),
                            color: color_for(s.label, k),
                            dashed: false,
                            points: finite_points(
                                s.trace.points.iter().map(|p| (p.t, p.flange[a])),
                            ),
                        })
                        .collect();
                    if let Some(first) = series.first() {
                        lines.push(Line {
                            label: (a == 0).then(|| "desired".to_string()),
                            color: DESIRED,
                            dashed: true,
                            points: finite_points(
                                first.trace.points.iter().map(|p| (p.t, p.flange_d[a])),
                            ),
                        });
                    }
                    Panel {
                        title: format!("flange {name}"),
                        y_label: format!("{name} (m)"),
                        log_y: false,
                        lines,
                    }
                })
                .collect();
            FigureData::Grid {
                title: fig.title.to_string(),
                rows: 3,
                cols: 1,
                panels,
            }
        }
        _ => {
            let mut lines: Vec<_> = series
                .iter()
                .enumerate()
                .map(|(k, s)| {
                    let pts = s
                        .trace
                        .points
                        .iter()
                        .map(|p| (p.flange[0], p.flange[1], p.flange[2]))
                        .filter(|(x, y, z)| x.is_finite() && y.is_finite() && z.is_finite())
                        .collect();
                    (Some(s.label.to_string()), color_for(s.label, k), pts)
                })
                .collect();
            if let Some(first) = series.first() {
                let pts = first
                    .trace
                    .points
                    .iter()
                    .map(|p| (p.flange_d[0], p.flange_d[1], p.flange_d[2]))
                    .collect();
                // Drawn first (underneath) so the actual paths stay visible on top of it.
                lines.insert(0, (Some("desired".into()), DESIRED_3D, pts));
            }
            FigureData::Path3d {
                title: fig.title.to_string(),
                lines,
            }
        }
    }
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return if log { (1e-12, 1.0) } else { (-1.0, 1.0) };
    }
    if log {
        let lo = 10f64.powf(lo.max(1e-12).log10().floor());
        let hi = 10f64.powf(hi.max(1e-12).log10().ceil());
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

/// A tick label: the value rounded to 10 significant digits, in its shortest form
/// (`0.00025`, `1e-5`), so axis ticks never show binary round-off like `9.999999e-6`.
/// Tick text for `v` on an axis spanning `span`; values within 1e-9 of the span of zero are the
/// rounding residue of the tick grid and print as 0.
fn tick_label(v: f64, span: f64) -> String {
    if v == 0.0 || !v.is_finite() || v.abs() <= 1e-9 * span.abs() {
        return "0".into();
    }
    let rounded: f64 = format!("{v:.9e}").parse().unwrap_or(v);
    zmij::Buffer::new().format_finite(rounded).to_string()
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    x_range: (f64, f64),
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let (y0, y1) = range(
        p.lines.iter().flat_map(|l| l.points.iter().map(|q| q.1)),
        p.log_y,
    );
    let mut b = ChartBuilder::on(area);
    b.caption(&p.title, ("sans-serif", 16))
        .margin(6)
        .x_label_area_size(34)
        .y_label_area_size(70);
    macro_rules! body {
        ($chart:ident) => {{
            $chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc(p.y_label.as_str())
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 13))
                .light_line_style(RGBColor(235, 235, 235))
                .y_label_formatter(&|v| tick_label(*v, y1 - y0))
                .draw()
                .map_err(err)?;
            let mut any_label = false;
            for l in &p.lines {
                let style = ShapeStyle::from(&l.color).stroke_width(if l.dashed { 1 } else { 1 });
                let anno = if l.dashed {
                    $chart
                        .draw_series(DashedLineSeries::new(l.points.iter().copied(), 6, 4, style))
                        .map_err(err)?
                } else {
                    $chart
                        .draw_series(LineSeries::new(l.points.iter().copied(), style))
                        .map_err(err)?
                };
                if let Some(label) = &l.label {
                    any_label = true;
                    let c = l.color;
                    anno.label(label.as_str()).legend(move |(x, y)| {
                        PathElement::new(
                            vec![(x, y), (x + 18, y)],
                            ShapeStyle::from(&c).stroke_width(2),
                        )
                    });
                }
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
        body!(chart);
    } else {
        let mut chart = b
            .build_cartesian_2d(x_range.0..x_range.1, y0..y1)
            .map_err(err)?;
        body!(chart);
    }
    Ok(())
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
            let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
            for p in panels {
                for l in &p.lines {
                    if let (Some(a), Some(b)) = (l.points.first(), l.points.last()) {
                        x0 = x0.min(a.0);
                        x1 = x1.max(b.0);
                    }
                }
            }
            if x1.partial_cmp(&x0) != Some(std::cmp::Ordering::Greater) {
                (x0, x1) = (0.0, 1.0);
            }
            for (area, p) in areas.iter().zip(panels) {
                draw_panel(area, p, (x0, x1))?;
            }
        }
        FigureData::Path3d { title, lines } => {
            let inner = root.titled(title, ("sans-serif", 22)).map_err(err)?;
            let all = || lines.iter().flat_map(|l| l.2.iter());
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
            chart
                .configure_axes()
                .label_style(("sans-serif", 12))
                .light_grid_style(RGBColor(230, 230, 230))
                .max_light_lines(3)
                .draw()
                .map_err(err)?;
            for (label, color, pts) in lines {
                // Plot coordinates: (x, z, y) so that z (up) is the vertical axis.
                let anno = chart
                    .draw_series(LineSeries::new(
                        pts.iter().map(|p| (p.0, p.2, p.1)),
                        ShapeStyle::from(color).stroke_width(if *color == DESIRED_3D {
                            5
                        } else {
                            1
                        }),
                    ))
                    .map_err(err)?;
                if let Some(label) = label {
                    let c = *color;
                    anno.label(label.as_str()).legend(move |(x, y)| {
                        PathElement::new(
                            vec![(x, y), (x + 18, y)],
                            ShapeStyle::from(&c).stroke_width(2),
                        )
                    });
                }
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
                    "axes: x (m), z up (m), y (m), base frame",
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
        FigureData::Grid { cols: 1, .. } => (1100, 900),
        FigureData::Grid { .. } => (1500, 1050),
        FigureData::Path3d { .. } => (1000, 850),
    }
}

/// Draws every figure of [`FIGURES`] for `series` into `dir` as `STEM.png` and `STEM.svg`.
///
/// # Errors
/// [`SimError::Plot`] naming the file when plotters fails.
pub fn draw_figures(dir: &Path, series: &[PlotSeries]) -> Result<Vec<Figure>, SimError> {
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
            let data = figure_data(fig, series);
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
