//! Campaign figures (placeholder until the figures branch lands).
use std::path::Path;
/// A figure.
pub struct SweepFigure {
    /// stem
    pub stem: String,
    /// title
    pub title: String,
    /// caption
    pub caption: String,
}
/// Writes figures.
pub fn write_figures(
    _dir: &Path,
    _s: &super::summary::SweepSummary,
    _t: &super::runs::RunTable,
) -> Result<Vec<SweepFigure>, crate::SimError> {
    Ok(Vec::new())
}
