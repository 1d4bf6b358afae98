//! Errors of presenting results: tables, charts, the report and the files they are written to.
use std::path::PathBuf;

use thiserror::Error;

/// What can go wrong in a table, a plot or the report.
///
/// Chart variants name the chart by its title and say which piece of data is at fault, so a
/// message like `chart "Learning curves": series "SOM" y[3] is not finite` points straight at
/// the culprit.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A chart was given nothing to draw where it needs data.
    #[error("chart {chart:?}: {what} is empty")]
    EmptyData { chart: String, what: String },
    /// A value that must be a finite number is NaN or infinite.
    #[error("chart {chart:?}: {what}[{index}] is not finite")]
    NonFinite {
        chart: String,
        what: String,
        index: usize,
    },
    /// Two pieces of data that must have the same length do not.
    #[error("chart {chart:?}: {what} has length {found}, expected {expected}")]
    LengthMismatch {
        chart: String,
        what: String,
        expected: usize,
        found: usize,
    },
    /// A chart description is inconsistent in another way (a range upside down, a probability
    /// outside [0, 1], more series than the palette can tell apart, a figure too small).
    #[error("chart {chart:?}: {reason}")]
    InvalidChart { chart: String, reason: String },
    /// The drawing backend failed while rendering a valid chart.
    #[error("rendering {path}: {reason}")]
    Plot { path: PathBuf, reason: String },
    /// A table was built with a row of the wrong width, or a cell that cannot be shown.
    #[error("table {table:?}: {reason}")]
    Table { table: String, reason: String },
    /// A report refers to something it cannot include (a missing image, one outside the
    /// report's directory tree that no relative link can reach).
    #[error("report {title:?}: {reason}")]
    Report { title: String, reason: String },
    /// A file could not be written.
    #[error(transparent)]
    File(#[from] tactus_io::IoError),
    /// A file or directory could not be created.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl ReportError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        ReportError::Io {
            path: path.into(),
            source,
        }
    }
}
