//! MuJoCo simulation for Tactus: hand models, the object catalog, scenes, tactile readout, and
//! the grasp-trial protocols of the papers. [`SimHand`] implements `tactus_core::Hand`, so skills
//! drive the simulated hand exactly as they drive a real one.

pub mod catalog;
pub mod collect;
pub mod error;
pub mod explore;
pub mod faults;
pub mod fingers;
pub mod hand_check;
pub mod hands;
pub mod holster;
pub mod mjcf;
pub mod monitor;
pub mod posture;
pub mod render;
pub mod scene;
pub mod sim_hand;
pub mod tactile;
pub mod trial;
pub mod wrist;

use std::path::PathBuf;

pub use catalog::{Catalog, Fingers, ObjectSpec};
pub use error::SimError;
pub use faults::{Fault, FaultKind, FaultPlan, Faulty};
pub use fingers::{FingerContacts, HandFingers, finger_contacts};
pub use hands::{BuiltinHand, HandModel};
pub use mjcf::{FrictionCone, Surface};
pub use monitor::{HeldObjectMonitor, Landing, MonitorLimits, Support};
pub use scene::{Scene, SurfaceId};
pub use sim_hand::{Sensors, SimHand};
pub use trial::{TrialConfig, TrialSpec, run_trial};
pub use wrist::WristImpedance;

/// Re-export of the MuJoCo binding, for protocols that reach into the physics.
pub use mujoco_rs;

/// The directory holding `hands/` and `objects/`: `TACTUS_ASSETS` when set, else the
/// repository's `assets/`.
pub fn assets_dir() -> PathBuf {
    let dir = std::env::var_os("TACTUS_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets")));
    // A clean path for messages; the directory as given when it cannot be resolved.
    std::fs::canonicalize(&dir).unwrap_or(dir)
}
