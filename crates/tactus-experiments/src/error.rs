//! Errors of running experiments.
use std::path::PathBuf;

use thiserror::Error;

/// What can go wrong in an experiment.
#[derive(Debug, Error)]
pub enum ExperimentError {
    /// The simulation could not run.
    #[error(transparent)]
    Sim(#[from] tactus_sim::SimError),
    /// A data file could not be read or written.
    #[error(transparent)]
    File(#[from] tactus_io::IoError),
    /// A grasping method (a stability model, the tactile controller, its recorder) refused its
    /// data or parameters, or failed.
    #[error(transparent)]
    Grasp(#[from] tactus_grasp::GraspError),
    /// Experiment parameters that cannot work.
    #[error("invalid experiment parameters: {0}")]
    Params(String),
    /// A file or directory could not be created, written or renamed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl ExperimentError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        ExperimentError::Io {
            path: path.into(),
            source,
        }
    }
}
