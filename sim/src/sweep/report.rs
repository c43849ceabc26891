//! Campaign report (placeholder until the figures branch lands).
use std::path::Path;
/// Writes the report.
pub fn write_report(
    _dir: &Path,
    _s: &super::summary::SweepSummary,
    _f: &[super::figures::SweepFigure],
    _m: &str,
) -> Result<(), crate::SimError> {
    Ok(())
}
