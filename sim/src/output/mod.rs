//! Run outputs: the streaming `timeseries.csv`, `summary.json`, the bounded plot trace, the
//! figures (plotters, PNG + SVG), the printed metrics table and the HTML report.

mod csv;
mod plots;
mod report;
mod summary;
mod table;
mod trace;

pub use csv::{CsvWriter, csv_header};
pub(crate) use plots::register_font;
pub use plots::{
    AXIS_LIMIT, FIGURES, Figure, FigureContext, LOG_FLOOR, PlotSeries, draw_figures, law_color,
};
pub use report::write_report;
pub use summary::{RunSummary, write_json};
pub use table::{
    JointTable, MISSING, fmt_num, joint_tables, metrics_markdown, metrics_table, missing_notes,
    status_cell, table_cells, worst_joint,
};
pub use trace::{Bucket, MAX_ZOOM_SAMPLES, Trace, TracePoint, ZoomPoint};
