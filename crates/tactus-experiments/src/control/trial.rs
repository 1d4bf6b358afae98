//! One pick-and-place trial: the world, the arm's script, the controller in the loop, and what
//! is measured against the simulation's ground truth.
//!
//! The controller (paper 003's, through the `Hand` trait) runs in lockstep with the physics: each
//! control cycle reads the hand's latest sensor sample, commands the motors, and the advance
//! closure steps the physics one control period, moving the arm's wrist along its script and
//! applying the disturbances. The arm acts like a task planner that listens to the controller:
//! it lifts once Lift & Hold has settled, sends the replace command above the platform and
//! lowers until the controller reports the touch-down, then retreats once the hand is open.
use std::cell::RefCell;
use std::path::Path;
use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};
use tactus_core::{HandCommand, HandReading, Pose, TactileFrame};
use tactus_grasp::controller::{
    Cause, Controller, ControllerConfig, Event, EventKind, FaultClass, Phase, SafeResponse,
};
use tactus_grasp::recording::McapRecorder;
use tactus_grasp::runner::{CycleObserver, RequestHandle, Runner, RunnerConfig};
use tactus_sim::faults::{Fault, FaultKind, FaultPlan, Faulty};
use tactus_sim::{
    HeldObjectMonitor, MonitorLimits, ObjectSpec, Scene, SimError, SimHand, Support, SurfaceId,
};

use super::config::PickPlaceConfig;
use super::trajectory::{Descent, Move};
use crate::error::ExperimentError;

/// The random draws of one trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrialSetup {
    pub index: u64,
    /// Object position on the table (m) and heading (rad).
    pub object_xy: [f64; 2],
    pub object_heading: f64,
    /// Hand heading about the vertical (rad).
    pub hand_yaw: f64,
    /// Peak acceleration of the arm's moves (m/s^2).
    pub peak_accel: f64,
    /// Knock force (N, world frame) and pull force (N).
    pub knock: [f64; 3],
    pub pull: [f64; 3],
    /// Seed of the sensor noise.
    pub noise_seed: u64,
    /// Where the arm's camera sees the object (m, on the table) and how tall (m): the truth
    /// plus the perception's noise. The arm plans with these alone.
    pub perceived_xy: [f64; 2],
    pub perceived_height: f64,
}

impl TrialSetup {
    /// The draws of trial `index` of a run seeded `seed`: a ChaCha8 stream per (seed, index),
    /// so a trial reruns alone and results do not depend on threads.
    pub fn draw(cfg: &PickPlaceConfig, object: &ObjectSpec, seed: u64, index: u64) -> Self {
        let mut rng = tactus_core::seed::stream(seed, index);
        let uniform = |rng: &mut ChaCha8Rng, r: [f64; 2]| {
            if r[1] > r[0] {
                rng.random_range(r[0]..r[1])
            } else {
                r[0]
            }
        };
        let j = cfg.placement_jitter;
        let object_xy = if j > 0.0 {
            [rng.random_range(-j..j), rng.random_range(-j..j)]
        } else {
            [0.0, 0.0]
        };
        let object_heading = rng.random_range(0.0..std::f64::consts::TAU);
        let yj = cfg.yaw_jitter_deg.to_radians();
        let hand_yaw = if yj > 0.0 {
            rng.random_range(-yj..yj)
        } else {
            0.0
        };
        let peak_accel = uniform(&mut rng, cfg.peak_accel);
        let k_dir = rng.random_range(0.0..std::f64::consts::TAU);
        let k = uniform(&mut rng, cfg.knock.speed) * object.mass / cfg.knock.duration;
        let knock = [k * k_dir.cos(), k * k_dir.sin(), 0.0];
        let weight = object.mass * 9.81;
        let p = uniform(&mut rng, cfg.pull.weight_factor) * weight;
        let tilt = rng.random_range(0.0..=cfg.pull.max_tilt_deg.to_radians());
        let p_dir = rng.random_range(0.0..std::f64::consts::TAU);
        let pull = [
            p * tilt.sin() * p_dir.cos(),
            p * tilt.sin() * p_dir.sin(),
            -p * tilt.cos(),
        ];
        let noise_seed = rng.random();
        let p = &cfg.perception;
        let mut normal = |sd: f64| sd * rng.sample::<f64, _>(StandardNormal);
        let perceived_xy = [
            object_xy[0] + normal(p.position_sd),
            object_xy[1] + normal(p.position_sd),
        ];
        let perceived_height = object.size().z + normal(p.height_sd);
        Self {
            index,
            object_xy,
            object_heading,
            hand_yaw,
            peak_accel,
            knock,
            pull,
            noise_seed,
            perceived_xy,
            perceived_height,
        }
    }
}

/// What one trial did, judged on the simulation's ground truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialMetrics {
    pub object: String,
    pub controller: String,
    pub setup: TrialSetup,
    /// The object was lifted `picked_height` above its start.
    pub picked: bool,
    /// The object left the hand (moved `drop_distance` in it, or touched the table again)
    /// before the hand released it.
    pub dropped: bool,
    /// Where in the arm's script the object left the hand (first moved `drop_distance` in it,
    /// or touched the table again once picked), whether or not it was ever picked: an object
    /// the lift leaves behind is lost in the lift. Says which stage a controller loses objects
    /// to.
    pub lost_during: Option<ScriptStage>,
    /// The hand released the object (Unload or Open began) before it touched the platform.
    pub released_early: bool,
    /// The largest normal force one part of the hand pressed on the object (N): a finger with
    /// every contact of its links, pads and tip, or the palm and knuckles; averaged over
    /// `crush_window` (see [`PickPlaceConfig::crush_window`]). Crushed: it exceeded the
    /// object's crush force.
    pub peak_finger_force: f64,
    pub crushed: bool,
    /// The stage of the script in which that peak force was pressed ...
    pub peak_force_during: ScriptStage,
    /// ... and by which part: the finger of tactile array `k` as `Some(k)`, the palm and
    /// knuckles as `None`.
    pub peak_force_part: Option<usize>,
    /// Slip events of the controller (Lift & Hold).
    pub slips_detected: u32,
    /// The largest displacement of the object in the hand during the carry and hold (m), and
    /// whether it counts as a slip.
    pub in_hand_motion: f64,
    pub slipped: bool,
    /// Time of the first object-platform contact (s, hand time) ...
    pub true_contact: Option<f64>,
    /// ... and of the controller's touch-down event.
    pub touch_down: Option<f64>,
    /// The largest object-platform normal force in the impact window (N).
    pub peak_impact: Option<f64>,
    /// After release and retreat the object rests on the platform, upright.
    pub on_platform: bool,
    pub upright: bool,
    /// The hand was told to open because no touch-down came.
    pub place_timed_out: bool,
    /// The controller's last phase.
    pub final_phase: Phase,
    /// When the physics failed, why (the trial's other results are then meaningless).
    pub failure: Option<String>,
    /// Hand time an injected fault began (see [`Injection`]), if one did ...
    #[serde(default)]
    pub fault_started: Option<f64>,
    /// ... and the first fault the controller's monitor reported, with or without one.
    #[serde(default)]
    pub fault: Option<FaultReport>,
    /// The object's first return onto a support (the table or the platform) after the lift
    /// began, and whether it was set down there or dropped ...
    #[serde(default)]
    pub landing: Option<LandingReport>,
    /// ... and where the object fell, if it did: it moved `drop_distance` in the hand before
    /// any landing, or landed without being set down. Unlike `dropped` and `lost_during` (the
    /// pick-and-place protocol's judgement, for which any table contact after the pick is a
    /// loss), an object the hand sets down on the table on purpose has not fallen.
    #[serde(default)]
    pub fell_during: Option<ScriptStage>,
}

/// How the object came back onto a support (see [`tactus_sim::Landing`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LandingReport {
    /// On the platform (the target surface) or the table.
    pub on_platform: bool,
    pub during: ScriptStage,
    /// Set down: held as it met the support, slowly, and left there upright and at rest.
    pub set_down: bool,
    /// The object's speed as it met the support (m/s) and the parts of the hand touching it.
    pub speed: f64,
    pub hand_parts: usize,
}

/// A fault the controller reported: what, in which phase, how it responded, when (hand time).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FaultReport {
    pub class: FaultClass,
    pub phase: Phase,
    pub response: SafeResponse,
    pub time: f64,
}

/// Where in the arm's script an injected fault begins: `after` seconds into the grasp (the
/// controller closing), the lift (holding) or the lowering (placing).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InjectAt {
    Close,
    LiftHold,
    Replace,
}

impl InjectAt {
    pub const ALL: [InjectAt; 3] = [InjectAt::Close, InjectAt::LiftHold, InjectAt::Replace];

    pub fn name(self) -> &'static str {
        match self {
            InjectAt::Close => "close",
            InjectAt::LiftHold => "lift_hold",
            InjectAt::Replace => "replace",
        }
    }
}

/// A fault injected into a trial through [`Faulty`]: it begins `after` seconds into the stage
/// `at` and lasts to the end of the trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Injection {
    pub kind: FaultKind,
    pub at: InjectAt,
    pub after: f64,
}

/// What the arm does when the controller asks it to stop after a fault: it slows down to a stop
/// at the trial's peak acceleration (an exponential approach: an instant stop would shake the
/// object out of any grip), holds still until this long (s) after the request, then the trial
/// ends with the object in the hand.
pub const HALT_S: f64 = 2.0;

/// Asked to set the object down, the arm turns back once its stop has run this many time
/// constants (less than 1 % of its speed left).
const STOPPED_TAUS: f64 = 5.0;

impl TrialMetrics {
    /// A trial whose physics failed (`reason`) in `final_phase`: it picked, placed and detected
    /// nothing, and counts so in every share.
    pub fn physics_failure(
        object: &str,
        controller: &str,
        setup: &TrialSetup,
        reason: String,
        final_phase: Phase,
    ) -> Self {
        Self {
            object: object.into(),
            controller: controller.into(),
            setup: *setup,
            picked: false,
            dropped: false,
            lost_during: None,
            released_early: false,
            peak_finger_force: 0.0,
            crushed: false,
            peak_force_during: ScriptStage::Grasp,
            peak_force_part: None,
            slips_detected: 0,
            in_hand_motion: 0.0,
            slipped: false,
            true_contact: None,
            touch_down: None,
            peak_impact: None,
            on_platform: false,
            upright: false,
            place_timed_out: false,
            final_phase,
            failure: Some(reason),
            fault_started: None,
            fault: None,
            landing: None,
            fell_during: None,
        }
    }

    /// `touch_down - true_contact` (s): negative when the controller reported it early.
    pub fn touch_down_error(&self) -> Option<f64> {
        Some(self.touch_down? - self.true_contact?)
    }

    /// Touch-down reported at or after the true contact.
    pub fn touch_down_detected(&self) -> bool {
        self.touch_down_error().is_some_and(|e| e >= -1e-9)
    }

    /// Picked, not dropped or crushed, released on the platform after a detected touch-down,
    /// left standing.
    pub fn success(&self) -> bool {
        self.failure.is_none()
            && self.picked
            && !self.dropped
            && !self.crushed
            && !self.released_early
            && self.touch_down_detected()
            && self.on_platform
            && self.upright
    }
}

/// The stages of the arm's script as the metrics name them, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScriptStage {
    /// Holding still while the controller closes and loads.
    Grasp,
    Lift,
    /// From the top of the lift to the hold point.
    Carry,
    /// At the hold point, from the knock until the pull starts ...
    Knock,
    /// ... while the pull lasts ...
    Pull,
    /// ... and the rest of the hold.
    Hold,
    ToPlatform,
    Lowering,
    /// Unloading, opening, the retreat and the final settling.
    Release,
    Finished,
}

impl ScriptStage {
    pub const ALL: [ScriptStage; 10] = [
        ScriptStage::Grasp,
        ScriptStage::Lift,
        ScriptStage::Carry,
        ScriptStage::Knock,
        ScriptStage::Pull,
        ScriptStage::Hold,
        ScriptStage::ToPlatform,
        ScriptStage::Lowering,
        ScriptStage::Release,
        ScriptStage::Finished,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ScriptStage::Grasp => "grasp",
            ScriptStage::Lift => "lift",
            ScriptStage::Carry => "carry",
            ScriptStage::Knock => "knock",
            ScriptStage::Pull => "pull",
            ScriptStage::Hold => "hold",
            ScriptStage::ToPlatform => "to_platform",
            ScriptStage::Lowering => "lowering",
            ScriptStage::Release => "release",
            ScriptStage::Finished => "finished",
        }
    }
}

/// A compiled scene for one object and what the script needs to know about it.
#[derive(Debug, Clone)]
pub struct World {
    pub scene: Arc<Scene>,
    pub object: ObjectSpec,
    /// The surface the object is placed on.
    pub platform: SurfaceId,
}

/// What the controller has shown so far, for the arm's script.
#[derive(Debug, Default)]
struct Watch {
    phase: Option<Phase>,
    settled: bool,
    /// A load-coupled grip's probe secured the grip.
    secured: bool,
    /// Time the controller let go: entered Unload, or Open from Replace.
    released_at: Option<f64>,
    touch_down: Option<f64>,
    fault: Option<FaultReport>,
    /// The last reading's tactile frame, kept for a watcher.
    tactile: Option<TactileFrame>,
}

struct Observer<'a> {
    watch: &'a RefCell<Watch>,
    recorder: Option<&'a mut McapRecorder>,
    keep_tactile: bool,
}

impl CycleObserver for Observer<'_> {
    fn observe(
        &mut self,
        controller: &Controller,
        reading: &HandReading,
        command: &HandCommand,
        events: &[Event],
    ) {
        {
            let mut w = self.watch.borrow_mut();
            w.phase = Some(controller.phase());
            if self.keep_tactile {
                match &mut w.tactile {
                    Some(t) => t.clone_from(&reading.tactile),
                    None => w.tactile = Some(reading.tactile.clone()),
                }
            }
            // A touch-down and a release count from when the controller acted, at this cycle,
            // not from its reading's time: the arm's wrist force is fresher than the tactile
            // frame the sensors' latency delivers, and the hand lets go only now.
            let acted = |e: &Event| controller.clock().unwrap_or(e.time).max(e.time);
            for e in events {
                match e.kind {
                    EventKind::Settled => w.settled = true,
                    EventKind::GripSecured { .. } => w.secured = true,
                    EventKind::TouchDown { .. } => {
                        w.touch_down.get_or_insert(acted(e));
                    }
                    EventKind::FaultDetected {
                        class,
                        phase,
                        response,
                        ..
                    } => {
                        w.fault.get_or_insert(FaultReport {
                            class,
                            phase,
                            response,
                            time: e.time,
                        });
                    }
                    EventKind::Transition { to, cause, .. }
                        if to == Phase::Unload
                            || (to == Phase::Open && cause != Cause::NothingGrasped) =>
                    {
                        w.released_at.get_or_insert(acted(e));
                    }
                    _ => {}
                }
            }
        }
        if let Some(r) = self.recorder.as_deref_mut() {
            r.observe(controller, reading, command, events);
        }
    }
}

/// Stages of the arm's script.
#[derive(Debug, Clone, Copy)]
enum Stage {
    /// Holding still while the controller closes and loads.
    Grasping {
        since: f64,
    },
    /// The probe lift, then a pause until the controller secures its grip.
    Probing {
        lift: Move,
    },
    /// Lift, carry to the hold point.
    ToHold {
        lift: Move,
        carry: Move,
    },
    Holding {
        since: f64,
    },
    /// Stopping at the controller's request after a fault: from where it was (`from`, moving
    /// at `velocity`) it slows down at the trial's peak acceleration, with time constant `tau`;
    /// then it holds still, or, asked to set the object down (`set_down`), goes back to where
    /// it picked it ([`Stage::Returning`]).
    Halted {
        since: f64,
        from: Vector3<f64>,
        velocity: Vector3<f64>,
        tau: f64,
        set_down: bool,
    },
    /// Back above the pick point (`place_clearance` above the grasp), then lowering onto the
    /// table as onto the platform, to `set_down_overtravel` below the grasp height.
    Returning {
        back: Move,
    },
    ToPlatform {
        carry: Move,
    },
    Lowering {
        descent: Descent,
        floor_since: Option<f64>,
        /// Setting down after a fault (on the table, or on the platform once the controller
        /// has asked for it while placing), the descent is guarded: it stops where the palm is
        /// pushed `set_down_guard` further above the wrist's target than it was (this, m) when
        /// the guard began (the arm's own force sensing, as on the approach).
        guard: Option<f64>,
    },
    /// Still, while the hand unloads and opens.
    Releasing,
    Retreating {
        up: Move,
    },
    Settling {
        until: f64,
    },
    Finished,
}

/// The ground truth of a pick-and-place trial, by script stage.
type Monitor = HeldObjectMonitor<ScriptStage>;

/// Height of the table top in every scene (m, `tactus_sim::mjcf`): the robot knows its table
/// from its map, so the arm may plan with it.
pub(crate) const TABLE_TOP: f64 = 0.0;

/// The palm pose of a top-down grasp: palm face down, turned `yaw` about the vertical.
pub(crate) fn palm_down(position: Vector3<f64>, yaw: f64) -> Pose {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    Pose::new(position, turn * down)
}

/// A simulated hand sampled as `cfg` says (its sensors as the hand file models them), the object resting on the table where
/// `setup` puts it, the hand open above it after a guarded top-down approach. Returns the hand
/// and the wrist position it reached.
pub(crate) fn prepare(
    world: &World,
    cfg: &PickPlaceConfig,
    setup: &TrialSetup,
) -> Result<(SimHand, Vector3<f64>), SimError> {
    let mut sim = SimHand::new(world.scene.clone());
    sim.set_sampling(Some(cfg.sensor_rate_hz))?;
    sim.set_sensor_rng(rand_chacha::ChaCha8Rng::seed_from_u64(setup.noise_seed));
    let object = &world.object;
    sim.set_wrist_impedance(cfg.wrist.impedance())?;
    sim.reset();
    let heading = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), setup.object_heading);
    let rest = object.resting_pose(heading, setup.object_xy[0], setup.object_xy[1], 0.0);
    sim.set_object_pose(&rest)?;
    // The grasp is planned on what the camera saw, not on the catalog or the true pose.
    let palm_z = (TABLE_TOP + setup.perceived_height + cfg.knuckle_height + cfg.palm_clearance)
        .max(TABLE_TOP + cfg.min_palm_height);
    let grasp = Vector3::new(setup.perceived_xy[0], setup.perceived_xy[1], palm_z);
    let above = grasp + Vector3::z() * cfg.approach_distance;
    sim.teleport_wrist(&palm_down(above, setup.hand_yaw));
    sim.step_for(cfg.settle_time);
    // A guarded straight approach: it stops where the hand first touches a surface, 5 mm
    // back up (the arm's own force sensing: the KUKA LBR4+ measures joint torques).
    let steps = (cfg.approach_time / cfg.timestep).round().max(1.0) as usize;
    let down = palm_down(above, setup.hand_yaw).orientation();
    let (at, _) = sim.guarded_move(above, grasp, down, steps, Vector3::z() * 0.005);
    sim.step_for(0.1);
    sim.check_stable()?;
    sim.resample();
    Ok((sim, at))
}

/// Runs one trial of `world` with the controller `controller` (named `label` in the results),
/// optionally recording every control cycle to `record`.
pub fn run_trial(
    world: &World,
    cfg: &PickPlaceConfig,
    controller: &ControllerConfig,
    label: &str,
    setup: &TrialSetup,
    record: Option<&Path>,
) -> Result<TrialMetrics, ExperimentError> {
    run_faulty_trial(world, cfg, controller, label, setup, record, None)
}

/// What a watched trial is shown as its script enters each stage: the stage, the tactile frame
/// the controller read last, and the simulation (to draw it; a watcher must not change it).
pub type StageWatcher<'a> = &'a mut dyn FnMut(ScriptStage, &TactileFrame, &mut SimHand);

/// [`run_trial`] (not recorded), showing `watcher` the simulation as each stage of the script
/// begins: the first control period of each, before the next. The trial is the same as
/// unwatched.
pub fn run_trial_watched(
    world: &World,
    cfg: &PickPlaceConfig,
    controller: &ControllerConfig,
    label: &str,
    setup: &TrialSetup,
    watcher: StageWatcher,
) -> Result<TrialMetrics, ExperimentError> {
    let extras = Extras {
        watcher: Some(watcher),
        ..Extras::default()
    };
    run_any_trial(world, cfg, controller, label, setup, extras)
}

/// What a traced trial is shown after every physics step: the script's stage and the
/// simulation (to read its ground truth; a tracer must not change it).
pub type StepTracer<'a> = &'a mut dyn FnMut(ScriptStage, &SimHand);

/// [`run_trial`] (not recorded), showing `tracer` the simulation after every physics step, for
/// ground truth a table does not keep (each finger's force on the object against its motor's
/// torque limit), optionally with a fault injected as [`run_faulty_trial`] does. The trial is
/// the same as untraced.
pub fn run_trial_traced(
    world: &World,
    cfg: &PickPlaceConfig,
    controller: &ControllerConfig,
    label: &str,
    setup: &TrialSetup,
    injection: Option<Injection>,
    tracer: StepTracer,
) -> Result<TrialMetrics, ExperimentError> {
    let extras = Extras {
        tracer: Some(tracer),
        injection,
        ..Extras::default()
    };
    run_any_trial(world, cfg, controller, label, setup, extras)
}

/// [`run_trial`] with a fault injected into the hand's readings or commands.
pub fn run_faulty_trial(
    world: &World,
    cfg: &PickPlaceConfig,
    controller: &ControllerConfig,
    label: &str,
    setup: &TrialSetup,
    record: Option<&Path>,
    injection: Option<Injection>,
) -> Result<TrialMetrics, ExperimentError> {
    let extras = Extras {
        record,
        injection,
        watcher: None,
        tracer: None,
    };
    run_any_trial(world, cfg, controller, label, setup, extras)
}

/// What a trial may do beyond the plain run: record its cycles, inject a fault, show a watcher
/// its stages, show a tracer every physics step.
#[derive(Default)]
struct Extras<'a, 'w> {
    record: Option<&'a Path>,
    injection: Option<Injection>,
    watcher: Option<StageWatcher<'w>>,
    tracer: Option<StepTracer<'w>>,
}

fn run_any_trial(
    world: &World,
    cfg: &PickPlaceConfig,
    controller: &ControllerConfig,
    label: &str,
    setup: &TrialSetup,
    extras: Extras,
) -> Result<TrialMetrics, ExperimentError> {
    let Extras {
        record,
        injection,
        mut watcher,
        mut tracer,
    } = extras;
    let spec = world.scene.spec.clone();
    let object = &world.object;
    let fail = |reason: String, final_phase| {
        TrialMetrics::physics_failure(&object.name, label, setup, reason, final_phase)
    };

    let (sim, at) = match prepare(world, cfg, setup) {
        Ok(x) => x,
        Err(e) => return Ok(fail(e.to_string(), Phase::Close)),
    };
    // The fault waits (far in the future) until the script reaches its stage.
    let plan = FaultPlan {
        seed: setup.noise_seed ^ 0x5fa1_7000,
        faults: injection
            .iter()
            .map(|i| Fault {
                kind: i.kind,
                start: NOT_YET,
                duration: f64::INFINITY,
            })
            .collect(),
    };
    let mut hand = Faulty::new(sim, plan)?;
    let mut runner = Runner::new(
        Controller::new(controller.clone(), &spec)?,
        &spec,
        RunnerConfig {
            rate_hz: cfg.sensor_rate_hz,
            stop_when_done: false,
            ..RunnerConfig::default()
        },
    )?;
    let requests = runner.requests();
    let mut recorder = match record {
        Some(path) => Some(
            McapRecorder::create(path, runner.controller(), &spec, cfg.sensor_rate_hz, 256)?
                .wait_when_full(true),
        ),
        None => None,
    };
    let watch = RefCell::new(Watch::default());
    let mut observer = Observer {
        watch: &watch,
        recorder: recorder.as_mut(),
        keep_tactile: watcher.is_some(),
    };
    let mut monitor = Monitor::new(
        hand.inner(),
        world.platform,
        MonitorLimits {
            drop_distance: cfg.drop_distance,
            impact_window: cfg.impact_window,
            crush_steps: cfg.crush_steps(),
            set_down_speed: cfg.set_down_speed,
            set_down_contacts: cfg.set_down_contacts,
            upright_rad: cfg.upright_deg.to_radians(),
            clearance: cfg.landing_clearance,
        },
        ScriptStage::Grasp,
    )?;
    let mut script = Script {
        cfg,
        setup,
        requests: requests.clone(),
        stage: Stage::Grasping {
            since: hand.inner().time(),
        },
        injection,
        fault_started: None,
        wrist: at,
        pick: at,
        place_timed_out: false,
        // The descent starts with the object's base `place_clearance` above the platform,
        // assuming it sits in the hand where it was grasped (its base on the table then).
        place_start: Vector3::new(
            cfg.platform.pos[0],
            cfg.platform.pos[1],
            cfg.platform.top() + (at.z - TABLE_TOP) + cfg.place_clearance,
        ),
        probes: controller.variant.grip.coupling().is_some(),
        sim_error: None,
        force_noise: ChaCha8Rng::seed_from_u64(setup.noise_seed ^ 0xa2f0_f0ce),
    };
    let mut shown = None;
    let report = runner.run_lockstep(&mut hand, &mut observer, cfg.max_cycles(), |h, dt| {
        script.advance(h, dt, &watch, &mut monitor, &mut tracer);
        if let Some(w) = watcher.as_mut() {
            let stage = script.stage_label(h.inner().time());
            if shown != Some(stage)
                && let Some(tactile) = &watch.borrow().tactile
            {
                shown = Some(stage);
                w(stage, tactile, h.inner_mut());
            }
        }
        Ok(())
    })?;
    let sim = hand.inner();
    if let Some(r) = recorder {
        r.finish()?;
    }
    let final_phase = report.final_phase;
    if let Some(e) = script.sim_error.take() {
        return Ok(fail(e.to_string(), final_phase));
    }
    let w = watch.into_inner();
    monitor.finish(sim)?;
    let landing = monitor.landing().map(|l| LandingReport {
        on_platform: l.support == Support::Target,
        during: l.stage,
        set_down: l.set_down,
        speed: l.speed,
        hand_parts: l.hand_parts,
    });
    let pose = sim.object_pose()?;
    let axis = pose.transform_vector(&Vector3::z());
    let upright = axis.z >= cfg.upright_deg.to_radians().cos();
    let on_platform =
        sim.object_surface_force(world.platform) > 0.0 && monitor.first_contact().is_some();
    let released_early = match (w.released_at, monitor.first_contact()) {
        (Some(r), Some(c)) => r < c,
        (Some(_), None) => true,
        _ => false,
    } && monitor.picked()
        && !monitor.lost();
    let (peak_finger, peak_stage) = monitor.peak_finger();
    let slips = report
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::Slip { .. }))
        .count() as u32;
    Ok(TrialMetrics {
        object: object.name.clone(),
        controller: label.into(),
        setup: *setup,
        picked: monitor.picked(),
        dropped: monitor.picked() && monitor.lost(),
        lost_during: monitor.lost_during(),
        released_early,
        peak_finger_force: peak_finger,
        crushed: object.crush_force.is_some_and(|c| peak_finger > c),
        peak_force_during: peak_stage,
        peak_force_part: monitor.peak_part(),
        slips_detected: slips,
        in_hand_motion: monitor.carry_motion(),
        slipped: monitor.carry_motion() > cfg.slip_distance,
        true_contact: monitor.first_contact(),
        touch_down: w.touch_down,
        peak_impact: monitor.first_contact().map(|_| monitor.peak_impact()),
        on_platform,
        upright,
        place_timed_out: script.place_timed_out,
        final_phase,
        failure: None,
        fault_started: script.fault_started,
        fault: w.fault,
        landing,
        fell_during: monitor.fell(),
    })
}

/// The start time of a fault that has not begun (finite, as a plan's times must be).
const NOT_YET: f64 = 1e9;

/// The arm's script and the disturbances, advanced one control period at a time.
struct Script<'a> {
    cfg: &'a PickPlaceConfig,
    setup: &'a TrialSetup,
    requests: RequestHandle,
    stage: Stage,
    wrist: Vector3<f64>,
    /// Where the wrist grasped the object (the arm's own record of the pick).
    pick: Vector3<f64>,
    place_start: Vector3<f64>,
    /// The controller asks for a probe lift.
    probes: bool,
    place_timed_out: bool,
    sim_error: Option<SimError>,
    injection: Option<Injection>,
    fault_started: Option<f64>,
    /// The noise of the wrist force the arm reports ([`super::Perception::wrist_force_sd`]).
    force_noise: ChaCha8Rng,
}

impl Script<'_> {
    fn advance(
        &mut self,
        hand: &mut Faulty<SimHand>,
        dt: f64,
        watch: &RefCell<Watch>,
        m: &mut Monitor,
        tracer: &mut Option<StepTracer>,
    ) {
        if self.sim_error.is_some() {
            return;
        }
        let (phase, settled, secured, released, fault) = {
            let w = watch.borrow();
            (
                w.phase,
                w.settled,
                w.secured,
                w.released_at.is_some(),
                w.fault.map(|f| f.response),
            )
        };
        self.decide(hand.inner(), phase, settled, secured, fault, m);
        self.inject(hand);
        let sim = hand.inner_mut();
        let steps = (dt / self.cfg.timestep).round().max(1.0) as usize;
        let mut wrist_force = Vector3::zeros();
        for _ in 0..steps {
            let t = sim.time();
            self.wrist = self.wrist_at(t);
            sim.set_wrist_target(&palm_down(self.wrist, self.setup.hand_yaw));
            m.set_stage(self.stage_label(t));
            let (force, torque) = self.disturbance(t);
            if let Err(e) = sim.set_object_wrench(force, torque) {
                self.fail(e);
                return;
            }
            sim.step();
            wrist_force += sim.wrist_force().unwrap_or_default();
            if let Err(e) = m.sample(sim, released) {
                self.fail(e);
                return;
            }
            if let Some(trace) = tracer.as_mut() {
                trace(self.stage_label(t), sim);
            }
        }
        if let Err(e) = sim.check_stable() {
            self.fail(e);
        }
        self.post_planned_acceleration(sim.time());
        if sim.wrist_force().is_some() {
            self.post_wrist_force(wrist_force / steps as f64);
        }
    }

    /// Tells the controller the force the arm's impedance applied to the wrist over the
    /// cycle, in the palm's frame (the arm's commanded orientation), with the noise of
    /// [`super::Perception::wrist_force_sd`].
    fn post_wrist_force(&mut self, mean: Vector3<f64>) {
        let palm = palm_down(Vector3::zeros(), self.setup.hand_yaw).orientation();
        let local = palm.inverse_transform_vector(&mean);
        let sd = self.cfg.perception.wrist_force_sd;
        let mut noisy = |v: f64| v + sd * self.force_noise.sample::<f64, _>(StandardNormal);
        self.requests
            .arm_force([noisy(local.x), noisy(local.y), noisy(local.z)]);
    }

    /// Tells the controller the palm's acceleration the arm plans for the next reading (at
    /// `t`), in the palm's frame (the accelerometer's: its site is not turned in the palm), as
    /// an arm's controller knows it from the path it commands.
    fn post_planned_acceleration(&self, t: f64) {
        let h = self.cfg.timestep;
        let a = (self.wrist_at(t + h) - 2.0 * self.wrist_at(t) + self.wrist_at(t - h)) / (h * h);
        let palm = palm_down(Vector3::zeros(), self.setup.hand_yaw).orientation();
        let local = palm.inverse_transform_vector(&a);
        self.requests.arm_acceleration([local.x, local.y, local.z]);
    }

    /// Starts the injected fault once the script is `after` seconds into its stage.
    fn inject(&mut self, hand: &mut Faulty<SimHand>) {
        let Some(i) = self.injection else { return };
        if self.fault_started.is_some() {
            return;
        }
        let begun = match (i.at, self.stage) {
            (InjectAt::Close, Stage::Grasping { since }) => Some(since),
            (InjectAt::LiftHold, Stage::Probing { lift } | Stage::ToHold { lift, .. }) => {
                Some(lift.start)
            }
            (InjectAt::Replace, Stage::Lowering { descent, .. }) => Some(descent.start),
            _ => None,
        };
        if let Some(since) = begun {
            let start = since + i.after;
            hand.start_fault(0, start);
            self.fault_started = Some(start);
        }
    }

    fn fail(&mut self, e: SimError) {
        self.sim_error = Some(e);
        self.requests.stop();
    }

    /// The next stage, from the controller's phase and the time.
    fn decide(
        &mut self,
        sim: &SimHand,
        phase: Option<Phase>,
        settled: bool,
        secured: bool,
        fault: Option<SafeResponse>,
        m: &mut Monitor,
    ) {
        let cfg = self.cfg;
        let t = sim.time();
        // The controller asked the arm to stop (a fault while holding): it stops where it is,
        // and if asked to set the object down, it then takes it back to where it was picked.
        let set_down = fault == Some(SafeResponse::SetDown);
        if (fault == Some(SafeResponse::HoldStopArm) || set_down)
            && matches!(
                self.stage,
                Stage::Probing { .. }
                    | Stage::ToHold { .. }
                    | Stage::Holding { .. }
                    | Stage::ToPlatform { .. }
            )
        {
            // The arm's velocity now, from its path a physics step ago.
            let h = cfg.timestep;
            let velocity = (self.wrist_at(t) - self.wrist_at(t - h)) / h;
            let tau = (velocity.norm() / self.setup.peak_accel.max(1e-9)).max(0.02);
            self.stage = Stage::Halted {
                since: t,
                from: self.wrist,
                velocity,
                tau,
                set_down,
            };
        }
        let open = matches!(phase, Some(Phase::Open | Phase::Done));
        let accel = self.setup.peak_accel;
        let mv = |from: Vector3<f64>, to: Vector3<f64>, start: f64| {
            Move::with_peak_accel(from, to, start, accel, cfg.min_move_time)
        };
        self.stage = match self.stage {
            Stage::Grasping { since } => {
                if phase == Some(Phase::LiftHold) && settled {
                    // The object's place in the hand at the start of the lift is the reference
                    // every later in-hand displacement is measured from.
                    m.start_carry(sim);
                    if self.probes {
                        let up = self.wrist + Vector3::z() * cfg.probe.height;
                        Stage::Probing {
                            lift: Move {
                                from: self.wrist,
                                to: up,
                                start: t,
                                duration: cfg.probe.duration,
                            },
                        }
                    } else {
                        self.lift(t, cfg.lift_height)
                    }
                } else if open || t - since > cfg.close_timeout {
                    self.requests.open();
                    self.retreat(t)
                } else {
                    Stage::Grasping { since }
                }
            }
            Stage::Probing { lift } => {
                let waited = t - lift.end();
                if open {
                    self.requests.open();
                    self.retreat(t)
                } else if waited >= 0.0 && (secured || waited >= cfg.probe.timeout) {
                    self.lift(t, cfg.lift_height - cfg.probe.height)
                } else {
                    Stage::Probing { lift }
                }
            }
            Stage::ToHold { lift, carry } => {
                if !m.lift_judged() && t >= lift.end() {
                    m.judge_lift(sim, cfg.picked_height);
                }
                if t >= carry.end() {
                    Stage::Holding { since: t }
                } else {
                    Stage::ToHold { lift, carry }
                }
            }
            Stage::Holding { since } => {
                if t - since >= cfg.hold_time {
                    Stage::ToPlatform {
                        carry: mv(self.wrist, self.place_start, t),
                    }
                } else {
                    Stage::Holding { since }
                }
            }
            Stage::Halted {
                since,
                tau,
                set_down,
                ..
            } => {
                if open {
                    self.retreat(t)
                } else if set_down && t - since >= STOPPED_TAUS * tau {
                    // Gently, at the least acceleration the arm is ever given: the grip has
                    // lost a finger.
                    let above = self.pick + Vector3::z() * cfg.place_clearance;
                    Stage::Returning {
                        back: Move::with_peak_accel(
                            self.wrist,
                            above,
                            t,
                            cfg.peak_accel[0],
                            cfg.min_move_time,
                        ),
                    }
                } else if t - since >= HALT_S {
                    self.requests.stop();
                    Stage::Finished
                } else {
                    self.stage
                }
            }
            Stage::Returning { back } => {
                if open {
                    self.retreat(t)
                } else if t >= back.end() {
                    self.lower(
                        t,
                        self.pick.z - cfg.set_down_overtravel,
                        Some(sim.palm_pose().position().z - self.wrist.z),
                    )
                } else {
                    Stage::Returning { back }
                }
            }
            Stage::ToPlatform { carry } => {
                if t >= carry.end() {
                    m.end_carry();
                    self.requests.replace();
                    let floor = self.place_start.z - cfg.place_clearance - cfg.lower_overtravel;
                    self.lower(t, floor, None)
                } else {
                    Stage::ToPlatform { carry }
                }
            }
            Stage::Lowering {
                descent,
                floor_since,
                guard,
            } => {
                // Asked to set the object down after a fault, the arm guards its descent from
                // then on: the hand no longer reports the touch-down.
                let guard = guard.or_else(|| {
                    (fault == Some(SafeResponse::SetDown))
                        .then(|| sim.palm_pose().position().z - self.wrist.z)
                });
                let pressed = guard.is_some_and(|g| {
                    sim.palm_pose().position().z - self.wrist.z - g > cfg.set_down_guard
                });
                if !matches!(phase, Some(Phase::Replace | Phase::LiftHold)) {
                    self.hold_where_measured(sim);
                    Stage::Releasing
                } else if descent.at_floor(t) || pressed {
                    let since = floor_since.unwrap_or(t);
                    if t - since >= cfg.place_timeout {
                        self.place_timed_out = true;
                        self.requests.open();
                        self.hold_where_measured(sim);
                        Stage::Releasing
                    } else {
                        // Hold at the floor of the descent.
                        Stage::Lowering {
                            descent: Descent {
                                floor: self.wrist.z.max(descent.floor),
                                ..descent
                            },
                            floor_since: Some(since),
                            guard,
                        }
                    }
                } else {
                    Stage::Lowering {
                        descent,
                        floor_since,
                        guard,
                    }
                }
            }
            Stage::Releasing => {
                if phase == Some(Phase::Done) {
                    self.retreat(t)
                } else {
                    Stage::Releasing
                }
            }
            Stage::Retreating { up } => {
                if t >= up.end() {
                    Stage::Settling {
                        until: t + cfg.final_settle,
                    }
                } else {
                    Stage::Retreating { up }
                }
            }
            Stage::Settling { until } => {
                if t >= until {
                    self.requests.stop();
                    Stage::Finished
                } else {
                    Stage::Settling { until }
                }
            }
            Stage::Finished => Stage::Finished,
        };
    }

    /// [`PickPlaceConfig::hold_measured_on_release`]: the arm's target becomes the wrist's
    /// measured position, which its encoders give.
    fn hold_where_measured(&mut self, sim: &SimHand) {
        if self.cfg.hold_measured_on_release {
            self.wrist = sim.palm_pose().position();
        }
    }

    /// Straight up by `height` at the trial's acceleration, then on to the hold point.
    fn lift(&self, t: f64, height: f64) -> Stage {
        let accel = self.setup.peak_accel;
        let top = self.wrist + Vector3::z() * height;
        let lift = Move::with_peak_accel(self.wrist, top, t, accel, self.cfg.min_move_time);
        let carry = Move::with_peak_accel(
            top,
            Vector3::from(self.cfg.hold_point),
            lift.end(),
            accel,
            self.cfg.min_move_time,
        );
        Stage::ToHold { lift, carry }
    }

    /// Lowering from the wrist's present place at the script's descent speed and ramp, no lower
    /// than `floor`; `guard` as in [`Stage::Lowering`] (`None`: an unguarded descent).
    fn lower(&self, t: f64, floor: f64, guard: Option<f64>) -> Stage {
        Stage::Lowering {
            descent: Descent {
                from: self.wrist,
                start: t,
                speed: self.cfg.lower_speed,
                ramp: self.cfg.lower_ramp,
                floor,
            },
            floor_since: None,
            guard,
        }
    }

    fn retreat(&self, t: f64) -> Stage {
        let up = self.wrist + Vector3::z() * self.cfg.retreat_height;
        Stage::Retreating {
            up: Move {
                from: self.wrist,
                to: up,
                start: t,
                duration: self.cfg.retreat_time,
            },
        }
    }

    fn wrist_at(&self, t: f64) -> Vector3<f64> {
        match self.stage {
            Stage::ToHold { lift, carry } => {
                if t < lift.end() {
                    lift.at(t)
                } else {
                    carry.at(t)
                }
            }
            Stage::Probing { lift } => lift.at(t),
            Stage::ToPlatform { carry } => carry.at(t),
            Stage::Lowering { descent, .. } => descent.at(t),
            Stage::Retreating { up } => up.at(t),
            Stage::Halted {
                since,
                from,
                velocity,
                tau,
                ..
            } => from + velocity * tau * (1.0 - (-(t - since).max(0.0) / tau).exp()),
            Stage::Returning { back } => back.at(t),
            _ => self.wrist,
        }
    }

    /// The stage at time `t`, for [`TrialMetrics::lost_during`].
    fn stage_label(&self, t: f64) -> ScriptStage {
        match self.stage {
            Stage::Grasping { .. } => ScriptStage::Grasp,
            Stage::Probing { .. } => ScriptStage::Lift,
            Stage::ToHold { lift, .. } if t < lift.end() => ScriptStage::Lift,
            Stage::ToHold { .. } => ScriptStage::Carry,
            Stage::Halted { .. } | Stage::Returning { .. } => ScriptStage::Hold,
            Stage::Holding { since } => {
                let (k, p) = (&self.cfg.knock, &self.cfg.pull);
                let dt = t - since;
                if dt >= k.at && dt < p.at {
                    ScriptStage::Knock
                } else if dt >= p.at && dt < p.at + p.duration {
                    ScriptStage::Pull
                } else {
                    ScriptStage::Hold
                }
            }
            Stage::ToPlatform { .. } => ScriptStage::ToPlatform,
            Stage::Lowering { .. } => ScriptStage::Lowering,
            Stage::Releasing | Stage::Retreating { .. } | Stage::Settling { .. } => {
                ScriptStage::Release
            }
            Stage::Finished => ScriptStage::Finished,
        }
    }

    fn disturbance(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let none = ([0.0; 3], [0.0; 3]);
        let Stage::Holding { since } = self.stage else {
            return none;
        };
        let dt = t - since;
        let (k, p) = (&self.cfg.knock, &self.cfg.pull);
        if dt >= k.at && dt < k.at + k.duration {
            (self.setup.knock, [0.0; 3])
        } else if dt >= p.at && dt < p.at + p.duration {
            (self.setup.pull, [0.0; 3])
        } else {
            none
        }
    }
}
