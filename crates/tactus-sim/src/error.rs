//! Errors of the simulation.
use std::path::PathBuf;

use thiserror::Error;

/// What can go wrong while building or running a simulated scene.
#[derive(Debug, Error)]
pub enum SimError {
    /// MuJoCo's offscreen renderer could not draw (no OpenGL context: no EGL driver, no GPU and
    /// no software rasteriser) or could not write the picture.
    #[error("cannot render a picture of the simulation: {reason}")]
    Render { reason: String },
    /// An object name the catalog does not hold.
    #[error("unknown object {name:?}; the catalog ({dir}) holds: {known}")]
    UnknownObject {
        name: String,
        dir: PathBuf,
        known: String,
    },
    /// A hand name Tactus has no model for.
    #[error("unknown hand {name:?}; known hands: {known}")]
    UnknownHand { name: String, known: String },
    /// A hand description file with a wrong, missing or unknown key, or one its MJCF
    /// contradicts.
    #[error("{path}: {key}: {reason}")]
    HandFile {
        path: PathBuf,
        key: String,
        reason: String,
    },
    /// A catalog or configuration file that cannot be read or is invalid.
    #[error("{path}: {reason}")]
    File { path: PathBuf, reason: String },
    /// A configuration value that cannot work.
    #[error("invalid {what}: {reason}")]
    Config { what: String, reason: String },
    /// MuJoCo refused the generated scene.
    #[error("MuJoCo cannot load the scene of hand {hand} with {object}: {reason}")]
    Model {
        hand: String,
        object: String,
        reason: String,
    },
    /// The model lacks an element Tactus needs (a joint, pad or body of the hand file).
    #[error("the {hand} model has no {kind} named {name:?}")]
    Missing {
        hand: String,
        kind: &'static str,
        name: String,
    },
    /// The physics diverged (NaN state or MuJoCo's bad-acceleration warning).
    #[error("simulation of {object} became unstable at t = {time:.3} s: {reason}")]
    Unstable {
        object: String,
        time: f64,
        reason: String,
    },
    /// Bad data handed to a core type.
    #[error(transparent)]
    Core(#[from] tactus_core::CoreError),
}
