//! One grasp trial, as papers 001 (section IV-A) and 002 (section V) run them: place the object,
//! preshape fully open, approach the grasp pose, close every finger with a constant torque until
//! it stops, record what the robot feels and sees, lift 5 cm, hold, and label the grasp.
use nalgebra::{UnitQuaternion, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};
use tactus_core::pose::approach_angle;
use tactus_core::{
    Approach, Configuration, GraspRecord, Hand, HandReading, JointState, Outcome, Pose, TrialId,
    Verdict,
};

use crate::catalog::{Fingers, ObjectSpec};
use crate::error::SimError;
use crate::explore::{ExplorationParams, sample_grasp};
use crate::hands::{HandModel, Link};
use crate::mjcf::{DEFAULT_IMPRATIO, FrictionCone, WorldOptions};
use crate::sim_hand::SimHand;

/// Version of the trial code's behaviour, recorded in every dataset's world fingerprints
/// (`tactus_io::dataset::DatasetMeta::world`). Bump it whenever a change to the trial, the
/// tactile model or the scene changes what a seeded trial does, so that a resumed collection
/// refuses data made by the old code instead of mixing it in.
/// Version 2: lying grasps turned about the object's long axis to top-down after settling.
/// Version 3: tactile cells in the sensors' counts; rim and edge-on contacts spread over a patch.
/// Version 4: the recorded reading is the last sample the sensors delivered (their rate and
/// latency), not the state at the instant of recording.
pub const PROTOCOL_VERSION: u32 = 4;

/// Every constant of the trial protocol. Defaults are the papers' where they give one (lift
/// 5 cm; paper 001 calls a grasp unstable when the object "slipped or rotated" without a measure:
/// more than 1 cm of slip or 10 degrees of rotation in the hand counts) and otherwise documented
/// choices. The pad readout belongs to the hand (its description file's `[pad_model]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrialConfig {
    /// Physics time step (s).
    pub timestep: f64,
    /// Friction of the table top.
    pub table_friction: f64,
    /// Shape of the contacts' friction cones (`cone = "pyramidal"` to trade a little physics
    /// for speed; left out of the serialised configuration when it is the default, so that
    /// datasets collected before it existed keep their collection parameters).
    #[serde(skip_serializing_if = "FrictionCone::is_default")]
    pub cone: FrictionCone,
    /// MuJoCo's `impratio` (friction stiffness over normal stiffness); left out of the
    /// serialised configuration at its default, as `cone` is.
    #[serde(skip_serializing_if = "is_default_impratio")]
    pub impratio: f64,
    /// Exploration spread around the seed grasps (objects may override it).
    pub exploration: ExplorationParams,
    /// The object is placed uniformly within +/- this of the table centre, in x and y (m).
    pub placement_range: f64,
    /// Time the object is left to settle on the table (s).
    pub settle_time: f64,
    /// The approach starts this far back along the approach direction (m).
    pub pregrasp_distance: f64,
    /// Duration of the straight-line approach (s).
    pub approach_time: f64,
    /// How far the hand backs off when the guarded approach touches the table (m): a closing
    /// SDH finger's tip swings about 9 mm further down from the open preshape.
    pub guard_backoff: f64,
    /// Constant closing torque on proximal joints (N m). With the distal torque, about
    /// 18 N at the distal pad; the ratio (about 3.6) lets the distal link close flat on a face
    /// (torque balance about both joints for a contact mid-pad).
    pub close_torque_proximal: f64,
    /// Constant closing torque on distal joints (N m).
    pub close_torque_distal: f64,
    /// Fingers are "stopped" when every closing joint moves slower than this (rad/s) ...
    pub stop_speed: f64,
    /// ... for this long (s).
    pub stop_time: f64,
    /// Closing never ends before this (s) ...
    pub close_min_time: f64,
    /// ... and always ends by this (s).
    pub close_max_time: f64,
    /// Lift height (m): 5 cm in paper 002.
    pub lift_height: f64,
    /// Duration of the lift (s).
    pub lift_time: f64,
    /// Hold after the lift (s).
    pub hold_time: f64,
    /// Displacement of the object relative to the hand that labels a grasp as slipped (m).
    pub slip_threshold: f64,
    /// Rotation of the object relative to the hand that labels a grasp as rotated (degrees).
    pub rotation_threshold_deg: f64,
    /// Tracker noise on the object-relative hand pose: per-axis position sigma (m) ...
    pub tracker_position_sigma: f64,
    /// ... and per-axis rotation sigma (degrees). A model-based monocular tracker at arm's
    /// length, as in paper 001, is good to a few millimetres and degrees.
    pub tracker_rotation_sigma_deg: f64,
}

impl Default for TrialConfig {
    fn default() -> Self {
        let w = WorldOptions::default();
        Self {
            timestep: w.timestep,
            table_friction: w.table_friction,
            cone: w.cone,
            impratio: w.impratio,
            exploration: ExplorationParams::default(),
            placement_range: 0.08,
            settle_time: 0.3,
            pregrasp_distance: 0.1,
            approach_time: 0.5,
            guard_backoff: 0.012,
            close_torque_proximal: 2.0,
            close_torque_distal: 0.55,
            stop_speed: 0.05,
            stop_time: 0.1,
            close_min_time: 0.3,
            close_max_time: 2.0,
            lift_height: 0.05,
            lift_time: 0.5,
            hold_time: 0.5,
            slip_threshold: 0.01,
            rotation_threshold_deg: 10.0,
            tracker_position_sigma: 0.003,
            tracker_rotation_sigma_deg: 2.0,
        }
    }
}

fn is_default_impratio(v: &f64) -> bool {
    *v == DEFAULT_IMPRATIO
}

impl TrialConfig {
    /// The world the scenes of this configuration are built in.
    pub fn world(&self) -> WorldOptions {
        WorldOptions {
            timestep: self.timestep,
            table_friction: self.table_friction,
            cone: self.cone,
            impratio: self.impratio,
        }
    }

    /// Checks every value; the error names the field.
    pub fn validate(&self) -> Result<(), SimError> {
        let fields = [
            ("timestep", self.timestep),
            ("table_friction", self.table_friction),
            ("impratio", self.impratio),
            ("placement_range", self.placement_range),
            ("settle_time", self.settle_time),
            ("pregrasp_distance", self.pregrasp_distance),
            ("approach_time", self.approach_time),
            ("guard_backoff", self.guard_backoff),
            ("close_torque_proximal", self.close_torque_proximal),
            ("close_torque_distal", self.close_torque_distal),
            ("stop_speed", self.stop_speed),
            ("stop_time", self.stop_time),
            ("close_min_time", self.close_min_time),
            ("close_max_time", self.close_max_time),
            ("lift_height", self.lift_height),
            ("lift_time", self.lift_time),
            ("hold_time", self.hold_time),
            ("slip_threshold", self.slip_threshold),
            ("rotation_threshold_deg", self.rotation_threshold_deg),
            ("tracker_position_sigma", self.tracker_position_sigma),
            (
                "tracker_rotation_sigma_deg",
                self.tracker_rotation_sigma_deg,
            ),
        ];
        for (name, v) in fields {
            if !(v.is_finite() && v >= 0.0) {
                return Err(SimError::Config {
                    what: format!("trial configuration field {name}"),
                    reason: format!("{v} is not a finite, non-negative number"),
                });
            }
        }
        let positive = [
            ("timestep", self.timestep),
            ("impratio", self.impratio),
            ("approach_time", self.approach_time),
            ("lift_time", self.lift_time),
            ("close_max_time", self.close_max_time),
        ];
        for (name, v) in positive {
            if v <= 0.0 {
                return Err(SimError::Config {
                    what: format!("trial configuration field {name}"),
                    reason: "must be positive".into(),
                });
            }
        }
        if self.close_min_time > self.close_max_time {
            return Err(SimError::Config {
                what: "trial configuration".into(),
                reason: "close_min_time exceeds close_max_time".into(),
            });
        }
        self.exploration
            .validate()
            .map_err(|reason| SimError::Config {
                what: "trial configuration field exploration".into(),
                reason,
            })
    }
}

/// What one trial will do: which grasp, on which configuration of the object.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialSpec {
    pub id: TrialId,
    /// Index of the object's seed grasp the trial is about (for the box-edge protocol, the
    /// grasp's index along the edge).
    pub seed_grasp: u32,
    /// The seed the hand is shaped for.
    pub fingers: Fingers,
    /// Which of the object's seeds defines the rest configuration.
    pub seed_index: usize,
    pub configuration: Configuration,
    /// The object-relative palm pose to aim for.
    pub palm_in_object: Pose,
}

/// An exploration trial (paper 001 IV-A): a seed chosen uniformly, one of its configurations
/// uniformly, and a grasp drawn around the seed's palm pose (paper 002 Eq. 3).
pub fn exploration_spec<R: Rng + ?Sized>(
    rng: &mut R,
    id: TrialId,
    hand: &HandModel,
    object: &ObjectSpec,
    config: &TrialConfig,
) -> Result<TrialSpec, SimError> {
    let seed_index = rng.random_range(0..object.seeds.len());
    let seed = &object.seeds[seed_index];
    let configuration = seed.configurations[rng.random_range(0..seed.configurations.len())];
    let spread = object.exploration.unwrap_or(config.exploration);
    let palm_in_object = sample_grasp(rng, &hand.palm_pose(seed)?, &spread);
    Ok(TrialSpec {
        id,
        seed_grasp: seed_index as u32,
        fingers: seed.fingers,
        seed_index,
        configuration,
        palm_in_object,
    })
}

/// The box-edge protocol (paper 001 IV-B): `n` grasps spaced evenly from the seed (the middle of
/// the top face) to `extent` metres along `direction` (object frame), the last one at the
/// extremity.
pub fn edge_specs(
    seed: u64,
    hand: &HandModel,
    object: &ObjectSpec,
    direction: Vector3<f64>,
    extent: f64,
    n: usize,
) -> Result<Vec<TrialSpec>, SimError> {
    let s = &object.seeds[0];
    let base = hand.palm_pose(s)?;
    Ok((0..n)
        .map(|k| {
            let offset = if n > 1 {
                extent * k as f64 / (n - 1) as f64
            } else {
                0.0
            };
            let p = base.position() + direction.normalize() * offset;
            TrialSpec {
                id: TrialId {
                    seed,
                    index: k as u64,
                },
                seed_grasp: k as u32,
                fingers: s.fingers,
                seed_index: 0,
                configuration: s.configurations[0],
                palm_in_object: Pose::new(p, base.orientation()),
            }
        })
        .collect())
}

/// A small random rotation: per-axis Gaussian rotation vector of standard deviation `sigma`.
fn small_rotation<R: Rng + ?Sized>(rng: &mut R, sigma: f64) -> UnitQuaternion<f64> {
    let v = Vector3::from_fn(|_, _| sigma * rng.sample::<f64, _>(StandardNormal));
    UnitQuaternion::from_scaled_axis(v)
}

/// A pose as a tracker would see it: per-axis Gaussian position noise and a small random
/// rotation.
pub fn tracked<R: Rng + ?Sized>(rng: &mut R, pose: &Pose, config: &TrialConfig) -> Pose {
    let dp = Vector3::from_fn(|_, _| {
        config.tracker_position_sigma * rng.sample::<f64, _>(StandardNormal)
    });
    let dq = small_rotation(rng, config.tracker_rotation_sigma_deg.to_radians());
    Pose::new(pose.position() + dp, pose.orientation() * dq)
}

/// The moments of a trial an observer is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrialPhase {
    /// The object has settled on the table, the hand is parked.
    Settled,
    /// The hand is at the grasp pose, fingers open.
    Approached,
    /// The fingers have stopped closing; the percepts are about to be recorded.
    Closed,
    /// Lift and hold are over; the verdict is about to be given.
    Lifted,
}

/// `palm` (object frame) turned about the object's long axis (its z) so that, with the object at
/// `object` in the world, the approach points as nearly straight down as the turn allows.
fn top_down_about_long_axis(object: &Pose, palm: &Pose) -> Pose {
    let axis = object.transform_vector(&Vector3::z());
    let a = object.transform_vector(&palm.transform_vector(&Vector3::z()));
    let down = -Vector3::z();
    // Components orthogonal to the axis: the turn aligns them.
    let (a_p, d_p) = (a - axis * axis.dot(&a), down - axis * axis.dot(&down));
    if a_p.norm() < 1e-6 || d_p.norm() < 1e-6 {
        return *palm;
    }
    let angle = a_p.cross(&d_p).dot(&axis).atan2(a_p.dot(&d_p));
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle);
    Pose::new(turn * palm.position(), turn * palm.orientation())
}

/// Runs one trial on `sim` (whose scene holds the trial's object) and returns its record.
pub fn run_trial<R: Rng + ?Sized>(
    sim: &mut SimHand,
    spec: &TrialSpec,
    config: &TrialConfig,
    rng: &mut R,
) -> Result<GraspRecord, SimError> {
    run_trial_observed(sim, spec, config, rng, &mut |_, _| {})
}

/// [`run_trial`], showing `observe` the simulation at each [`TrialPhase`] (for recording,
/// debugging and visualisation).
pub fn run_trial_observed<R: Rng + ?Sized>(
    sim: &mut SimHand,
    spec: &TrialSpec,
    config: &TrialConfig,
    rng: &mut R,
    observe: &mut dyn FnMut(TrialPhase, &mut SimHand),
) -> Result<GraspRecord, SimError> {
    let hand = sim.scene().hand.clone();
    let object = sim
        .scene()
        .object()
        .cloned()
        .ok_or_else(|| SimError::Config {
            what: "trial".into(),
            reason: "the scene has no object to grasp".into(),
        })?;
    let mode = hand.mode(spec.fingers)?.clone();
    sim.reset();
    sim.set_sensor_rng(spec.id.sensor_rng());
    // The hand's sensors deliver at their own rate and latency (the DSA's 30 Hz, 33 ms): the
    // grasp is recorded from the last sample delivered, as a real hand's driver reports it.
    sim.set_sampling(Some(hand.sensor_rate_hz))?;

    // Place the object: the rest orientation of the configuration, a random heading, a random
    // position on the table; the hand parked above, preshaped fully open.
    let seed = &object.seeds[spec.seed_index];
    let heading = UnitQuaternion::from_axis_angle(
        &Vector3::z_axis(),
        rng.random_range(0.0..std::f64::consts::TAU),
    );
    let rest = heading * object.rest_orientation(spec.configuration, seed);
    let r = config.placement_range;
    let (x, y) = (rng.random_range(-r..=r), rng.random_range(-r..=r));
    let placed = object.resting_pose(rest, x, y, 0.0);
    sim.set_object_pose(&placed)?;
    sim.set_joint_positions(&mode.preshape);
    sim.teleport_wrist(&Pose::new(
        placed.position() + Vector3::new(0.0, 0.0, 0.6),
        UnitQuaternion::identity(),
    ));
    sim.step_for(config.settle_time);
    sim.check_stable()?;
    // The spike guard watches the grasp, from the approach on: an object dropped onto the table
    // at placement may bounce hard without touching the hand.
    sim.reset_peak_contact_force();
    observe(TrialPhase::Settled, sim);

    // Plan from the tracked object pose, as the robot does; approach in a straight line. A
    // lying object may have rolled about its long axis while settling (cylinders, a spray
    // head, a handle): the grasp is turned about that axis to come from above again, as the
    // seed was taught for the lying object.
    let seen = tracked(rng, &sim.object_pose()?, config);
    let palm_in_object = match spec.configuration {
        Configuration::Standing => spec.palm_in_object,
        Configuration::Lying => top_down_about_long_axis(&seen, &spec.palm_in_object),
    };
    let target = seen.compose(&palm_in_object);
    let approach = target.transform_vector(&Vector3::z());
    let pregrasp = Pose::new(
        target.position() - approach * config.pregrasp_distance,
        target.orientation(),
    );
    sim.teleport_wrist(&pregrasp);
    // The approach stops where the hand first touches the table, backed off by
    // `guard_backoff`.
    let steps = (config.approach_time / config.timestep).round().max(1.0) as usize;
    let (stopped, touched) = sim.guarded_move(
        pregrasp.position(),
        target.position(),
        target.orientation(),
        steps,
        -(approach * config.guard_backoff),
    );
    let target = if touched {
        Pose::new(stopped, target.orientation())
    } else {
        target
    };
    sim.step_for(0.1);
    observe(TrialPhase::Approached, sim);

    // Close: constant torque on the closing joints until they stop.
    let mut command = tactus_core::HandCommand::for_spec(sim.spec());
    for (i, closing) in mode.closing.iter().enumerate() {
        match closing {
            Some(c) => {
                let tau = match c.link {
                    Link::Proximal => config.close_torque_proximal,
                    Link::Distal => config.close_torque_distal,
                };
                command.set(i, tactus_core::CommandMode::Torque, tau * c.share);
            }
            None => command.set(i, tactus_core::CommandMode::Position, mode.preshape[i]),
        }
    }
    sim.command(&command)?;
    let closing: Vec<usize> = sim
        .scene()
        .index
        .motors
        .iter()
        .enumerate()
        .filter(|(i, _)| mode.closing[*i].is_some())
        .map(|(_, m)| m.dof)
        .collect();
    let (start, mut still) = (sim.time(), 0.0);
    while sim.time() - start < config.close_max_time {
        sim.step();
        let fastest = closing
            .iter()
            .map(|&d| sim.data().qvel()[d].abs())
            .fold(0.0, f64::max);
        still = if fastest < config.stop_speed {
            still + config.timestep
        } else {
            0.0
        };
        if still >= config.stop_time && sim.time() - start >= config.close_min_time {
            break;
        }
    }
    sim.check_stable()?;
    observe(TrialPhase::Closed, sim);

    // Percepts before lifting.
    let mut reading = HandReading::for_spec(sim.spec());
    sim.read(&mut reading)?;
    let palm = sim.palm_pose();
    let object_pose = sim.object_pose()?;
    let true_pose = palm.relative_to(&object_pose);
    let tracked_pose = tracked(rng, &true_pose, config);
    let angle = approach_angle(&palm);

    // Lift and hold, watching the object in the hand frame.
    let in_hand = |sim: &SimHand| -> Result<Pose, SimError> {
        Ok(sim.object_pose()?.relative_to(&sim.palm_pose()))
    };
    let reference = in_hand(sim)?;
    let z0 = object_pose.position().z;
    let (mut slip, mut rotation) = (0.0f64, 0.0f64);
    let lift_steps = (config.lift_time / config.timestep).round().max(1.0) as usize;
    let hold_steps = (config.hold_time / config.timestep).round() as usize;
    for k in 1..=lift_steps + hold_steps {
        let s = (k.min(lift_steps)) as f64 / lift_steps as f64;
        let p = target.position() + Vector3::new(0.0, 0.0, config.lift_height * s);
        sim.set_wrist_target(&Pose::new(p, target.orientation()));
        sim.step();
        let now = in_hand(sim)?;
        slip = slip.max(now.translation_distance(&reference));
        rotation = rotation.max(now.rotation_distance(&reference));
    }
    sim.check_stable()?;
    observe(TrialPhase::Lifted, sim);
    let rise = sim.object_pose()?.position().z - z0;
    let touching = sim.total_pad_force() > 0.0;
    let verdict = if rise < config.lift_height / 2.0 || !touching {
        Verdict::Dropped
    } else if rotation > config.rotation_threshold_deg.to_radians() {
        Verdict::Rotated
    } else if slip > config.slip_threshold {
        Verdict::Slipped
    } else {
        Verdict::Held
    };

    Ok(GraspRecord {
        trial: spec.id,
        hand: hand.name.clone(),
        object: object.name.clone(),
        configuration: spec.configuration,
        approach: Approach::from_angle(angle),
        seed_grasp: spec.seed_grasp,
        planned_pose: palm_in_object,
        true_pose,
        tracked_pose,
        approach_angle: angle,
        joints: JointState {
            position: reading.joints.position,
            velocity: reading.joints.velocity,
            effort: reading.joints.effort,
        },
        tactile: reading.tactile,
        outcome: Outcome {
            verdict,
            slip,
            rotation,
            peak_contact_force: sim.peak_contact_force(),
            solver_spike: sim.peak_contact_force() > hand.max_contact_force,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rolled_lying_grasp_is_turned_back_to_top_down() {
        // An object lying along world x, rolled 40 degrees about its long axis.
        let lying =
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
        let roll = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 40f64.to_radians());
        let object = Pose::new(Vector3::new(0.1, 0.0, 0.03), lying * roll);
        // A palm approaching along the object's -x, which the lying rest would point down.
        let palm = Pose::new(
            Vector3::new(0.15, 0.0, 0.1),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2),
        );
        let before = approach_angle(&object.compose(&palm));
        let turned = top_down_about_long_axis(&object, &palm);
        let after = approach_angle(&object.compose(&turned));
        assert!(before > 0.5, "{before}");
        assert!(after < 1e-9, "{after}");
        // The turn is about the long axis: the grasp point's height along it is kept.
        assert!((turned.position().z - palm.position().z).abs() < 1e-12);
    }

    #[test]
    fn the_shipped_configuration_is_the_default() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../configs/grasp_trial.toml"
        );
        let text = std::fs::read_to_string(path).unwrap();
        let config: TrialConfig = toml::from_str(&text).unwrap();
        assert_eq!(config, TrialConfig::default());
        config.validate().unwrap();
    }

    #[test]
    fn the_step_variants_change_the_step_alone() {
        for (file, timestep) in [("fast_step", 0.004), ("converged_step", 0.001)] {
            let path = format!(
                "{}/../../configs/variants/{file}.toml",
                env!("CARGO_MANIFEST_DIR")
            );
            let text = std::fs::read_to_string(&path).unwrap();
            let config: TrialConfig = toml::from_str(&text).unwrap();
            config.validate().unwrap();
            assert_eq!(
                config,
                TrialConfig {
                    timestep,
                    ..Default::default()
                },
                "{path}"
            );
        }
    }

    #[test]
    fn impratio_is_a_switch_the_default_does_not_write() {
        let default = toml::to_string(&TrialConfig::default()).unwrap();
        assert!(!default.contains("impratio"), "{default}");
        let stiff: TrialConfig = toml::from_str("impratio = 50.0").unwrap();
        assert!(toml::to_string(&stiff).unwrap().contains("impratio = 50.0"));
        for bad in ["impratio = 0.0", "impratio = -1.0", "impratio = nan"] {
            let c: TrialConfig = toml::from_str(bad).unwrap();
            assert!(c.validate().is_err(), "{bad}");
        }
        let hand = HandModel::resolve("sdh").unwrap();
        let impratio = |config: &TrialConfig| {
            let scene = crate::Scene::new(hand.clone(), None, config.world()).unwrap();
            scene.model.opt().impratio
        };
        assert_eq!(impratio(&TrialConfig::default()), 10.0);
        assert_eq!(impratio(&stiff), 50.0);
    }

    #[test]
    fn the_cone_is_a_switch_the_default_does_not_write() {
        // Datasets record their configuration: the default's must read as before the switch.
        let default = toml::to_string(&TrialConfig::default()).unwrap();
        assert!(!default.contains("cone"), "{default}");
        let pyramidal: TrialConfig = toml::from_str("cone = \"pyramidal\"").unwrap();
        assert_eq!(pyramidal.cone, FrictionCone::Pyramidal);
        let written = toml::to_string(&pyramidal).unwrap();
        assert!(written.contains("cone = \"pyramidal\""), "{written}");
        assert!(toml::from_str::<TrialConfig>("cone = \"round\"").is_err());
        // The scene's compiled model takes it.
        let hand = HandModel::resolve("sdh").unwrap();
        let cone = |config: &TrialConfig| {
            let scene = crate::Scene::new(hand.clone(), None, config.world()).unwrap();
            scene.model.opt().cone
        };
        assert_eq!(
            cone(&TrialConfig::default()),
            mujoco_rs::prelude::MjtCone::mjCONE_ELLIPTIC as i32
        );
        assert_eq!(
            cone(&pyramidal),
            mujoco_rs::prelude::MjtCone::mjCONE_PYRAMIDAL as i32
        );
    }

    #[test]
    fn invalid_values_name_their_field() {
        let c = TrialConfig {
            close_torque_distal: -1.0,
            ..Default::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("close_torque_distal")
        );
        let c = TrialConfig {
            close_min_time: 5.0,
            ..Default::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("close_min_time")
        );
        let mut c = TrialConfig::default();
        c.exploration.rotation_sigma_deg = f64::INFINITY;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("exploration")
        );
    }
}
