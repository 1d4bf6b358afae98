//! The two recordings of paper 003, section 3.2, made in simulation, and their replays through
//! the filters (the analogues of Fig. 3.1 and Fig. 3.2).
//!
//! - Experiment A: a ReFlex TakkTile (9 sensors a finger) repeatedly grasps a water bottle on
//!   the table and lets it go, at the hand's 20 Hz, with the faithful controller (its Close
//!   phase stops each finger at the default tactile threshold). The replay low-passes the first
//!   finger's sensors.
//! - Experiment B: a ReFlex TakkTile 2 lifts the bottle and sets it down on the table three
//!   times, sampled at 100 Hz: the thesis's 10-25 Hz high-pass cutoffs need a rate above 50 Hz
//!   (at the hand's 20 Hz none of them exists, and the replay refuses them). The improved
//!   controller runs it, so its touch-downs end each placement. The replay high-passes the palm
//!   acceleration.
use std::cell::Cell;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::Serialize;
use tactus_core::Hand;
use tactus_grasp::controller::{Controller, EventKind, Phase};
use tactus_grasp::recording::{McapRecorder, Recording, RecordingSummary};
use tactus_grasp::replay::{Replay, ReplayRequest, replay};
use tactus_grasp::runner::{CycleObserver, Runner, RunnerConfig};
use tactus_sim::{Catalog, SurfaceId};

use super::config::PickPlaceConfig;
use super::trajectory::{Descent, Move};
use super::trial::{TrialSetup, palm_down, prepare};
use super::{ControllerKind, world};
use crate::demo::DemoContext;
use crate::error::ExperimentError;

/// Which of the thesis's recordings.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Experiment {
    A,
    B,
}

impl Experiment {
    /// Hand, sampling rate and controller of the recording.
    fn setup(self) -> (&'static str, f64, ControllerKind, usize) {
        match self {
            Experiment::A => ("reflex1", 20.0, ControllerKind::Faithful, 2),
            Experiment::B => ("reflex2", 100.0, ControllerKind::Improved, 3),
        }
    }

    /// The demo's file stem of the recording and its figures.
    pub fn stem(self) -> &'static str {
        match self {
            Experiment::A => "control_a",
            Experiment::B => "control_b",
        }
    }

    /// The replay the thesis made of it.
    pub fn request(self) -> ReplayRequest {
        match self {
            // 10 Hz is the Nyquist frequency of 20 Hz sampling: no filter has that cutoff, so
            // the third cutoff is 9 Hz.
            Experiment::A => ReplayRequest {
                lowpass_hz: vec![1.0, 5.0, 9.0],
                ..ReplayRequest::default()
            },
            Experiment::B => ReplayRequest {
                lowpass_hz: vec![],
                highpass_hz: vec![5.0, 10.0, 15.0, 25.0],
                rate_hz: Some(100.0),
                finger: 0,
            },
        }
    }
}

/// What a recording run wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingReport {
    pub path: PathBuf,
    pub summary: RecordingSummary,
    /// Hand time covered (s).
    pub duration: f64,
    /// Times of the object's true contacts with the table at the set-downs (experiment B).
    pub true_contacts: Vec<f64>,
}

/// One grasp cycle's script for the recordings: hold still while the controller closes and
/// loads, then (experiment A) open after a while, or (experiment B) lift, replace and lower onto
/// the table until the controller lets go; once the hand is open, wait and end the cycle.
struct Cycle {
    experiment: Experiment,
    wrist: Vector3<f64>,
    grasped_at: Option<f64>,
    lift: Option<Move>,
    descent: Option<Descent>,
    done_at: Option<f64>,
}

const HOLD_A: f64 = 3.0;
const HOLD_B: f64 = 0.8;
const REST_AFTER: f64 = 1.0;
const LIFT_B: f64 = 0.05;

/// Records experiment `which` to `path` in simulation, seeded `seed`.
pub fn record(
    catalog: &Catalog,
    which: Experiment,
    path: &Path,
    seed: u64,
) -> Result<RecordingReport, ExperimentError> {
    let (hand, rate, kind, cycles) = which.setup();
    let cfg = PickPlaceConfig {
        hand: hand.into(),
        sensor_rate_hz: rate,
        placement_jitter: 0.0,
        yaw_jitter_deg: 0.0,
        ..PickPlaceConfig::default()
    };
    let w = world(catalog, &cfg, "water_bottle")?;
    let setup = TrialSetup {
        object_heading: 0.0,
        ..TrialSetup::draw(&cfg, &w.object, seed, 0)
    };
    let (mut sim, at) = prepare(&w, &cfg, &setup)?;
    let spec = sim.spec().clone();
    let mut c = kind.config(rate);
    // The thesis's recordings grasped with the contact force (explicit close commands at the
    // default tactile threshold); the bottle is lifted only a few centimetres, slowly, so no
    // grip margin is needed, and a harder squeeze tips it over when it is let go.
    c.variant.grip_margin = 1.0;
    let controller = Controller::new(c, &spec)?;
    let mut runner = Runner::new(
        controller,
        &spec,
        RunnerConfig {
            rate_hz: rate,
            stop_when_done: false,
            ..RunnerConfig::default()
        },
    )?;
    let mut recorder =
        McapRecorder::create(path, runner.controller(), &spec, rate, 512)?.wait_when_full(true);
    let requests = runner.requests();
    let start = sim.time();
    let mut true_contacts = Vec::new();
    let mut sim_error = None;
    for k in 0..cycles {
        if k > 0 {
            // A new grasp: the reset controller takes the next reading as new, so the hand
            // first moves on by one sample (the recording's sample times keep increasing).
            runner.controller_mut().reset();
            sim.step_for(1.0 / rate);
        }
        let phase = Cell::new(Phase::Close);
        let settled = Cell::new(false);
        let mut watch = Watching {
            phase: &phase,
            settled: &settled,
            inner: &mut recorder,
        };
        let mut cycle = Cycle {
            experiment: which,
            wrist: at,
            grasped_at: None,
            lift: None,
            descent: None,
            done_at: None,
        };
        let mut touching = false;
        let max = (30.0 * rate) as u64;
        runner.run_lockstep(&mut sim, &mut watch, max, |h, dt| {
            let t = h.time();
            match cycle.next(t, phase.get(), settled.get()) {
                Action::Continue => {}
                Action::Replace => requests.replace(),
                Action::Open => requests.open(),
                Action::Stop => requests.stop(),
            }
            let steps = (dt / cfg.timestep).round().max(1.0) as usize;
            for _ in 0..steps {
                let target = cycle.wrist_at(h.time());
                h.set_wrist_target(&palm_down(target, setup.hand_yaw));
                h.step();
                let on_table = h.object_surface_force(SurfaceId::Table) > 0.0;
                if on_table && !touching && cycle.descent.is_some() {
                    true_contacts.push(h.time());
                }
                touching = on_table;
            }
            if let Err(e) = h.check_stable() {
                sim_error = Some(e);
                requests.stop();
            }
            Ok(())
        })?;
        if sim_error.is_some() {
            break;
        }
    }
    let duration = sim.time() - start;
    let summary = recorder.finish()?;
    if let Some(e) = sim_error {
        return Err(e.into());
    }
    Ok(RecordingReport {
        path: path.into(),
        summary,
        duration,
        true_contacts,
    })
}

enum Action {
    Continue,
    Replace,
    Open,
    Stop,
}

impl Cycle {
    fn next(&mut self, t: f64, phase: Phase, settled: bool) -> Action {
        if let Some(d) = self.done_at {
            return if t - d >= REST_AFTER {
                Action::Stop
            } else {
                Action::Continue
            };
        }
        if phase == Phase::Done {
            self.done_at = Some(t);
            self.wrist = self.wrist_at(t);
            self.lift = None;
            self.descent = None;
            return Action::Continue;
        }
        if self.grasped_at.is_none() && phase == Phase::LiftHold && settled {
            self.grasped_at = Some(t);
            if self.experiment == Experiment::B {
                let top = self.wrist + Vector3::z() * LIFT_B;
                self.lift = Some(Move::with_peak_accel(self.wrist, top, t, 2.0, 0.5));
            }
            return Action::Continue;
        }
        let Some(g) = self.grasped_at else {
            return Action::Continue;
        };
        match self.experiment {
            Experiment::A if t - g >= HOLD_A && phase == Phase::LiftHold => Action::Open,
            Experiment::B if self.descent.is_none() => {
                let lifted = self.lift.map_or(g, |l| l.end());
                if t - lifted >= HOLD_B {
                    let from = self.wrist_at(t);
                    self.descent = Some(Descent {
                        from,
                        start: t,
                        speed: 0.05,
                        ramp: 0.2,
                        floor: from.z - LIFT_B - 0.02,
                    });
                    Action::Replace
                } else {
                    Action::Continue
                }
            }
            _ => Action::Continue,
        }
    }

    fn wrist_at(&self, t: f64) -> Vector3<f64> {
        if let Some(d) = self.descent {
            return d.at(t);
        }
        if let Some(l) = self.lift {
            return l.at(t);
        }
        self.wrist
    }
}

/// Passes cycles to a recorder and keeps the controller's phase for the script.
struct Watching<'a> {
    phase: &'a Cell<Phase>,
    settled: &'a Cell<bool>,
    inner: &'a mut McapRecorder,
}

impl CycleObserver for Watching<'_> {
    fn observe(
        &mut self,
        controller: &Controller,
        reading: &tactus_core::HandReading,
        command: &tactus_core::HandCommand,
        events: &[tactus_grasp::controller::Event],
    ) {
        self.phase.set(controller.phase());
        if events.iter().any(|e| matches!(e.kind, EventKind::Settled)) {
            self.settled.set(true);
        }
        self.inner.observe(controller, reading, command, events);
    }
}

/// A recording of the demo and its replay through the filters the thesis applied.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DemoRecording {
    pub experiment: Experiment,
    /// The MCAP file.
    pub path: PathBuf,
    pub request: ReplayRequest,
    pub replay: Replay,
    /// Fingers (pressure channels a cycle) the recording holds.
    pub fingers: usize,
}

/// Records experiments A and B into the demo's output directory (`control_a.mcap`,
/// `control_b.mcap`) and replays them.
pub fn demo_recordings(ctx: &DemoContext) -> Result<Vec<DemoRecording>, ExperimentError> {
    std::fs::create_dir_all(&ctx.out).map_err(|e| ExperimentError::io(&ctx.out, e))?;
    let mut out = Vec::new();
    for experiment in [Experiment::A, Experiment::B] {
        let path = ctx.path(&format!("{}.mcap", experiment.stem()));
        record(ctx.catalog, experiment, &path, ctx.seed)?;
        let rec = Recording::open(&path)?;
        let request = experiment.request();
        let replay = replay(&rec, &request)?;
        let fingers = rec.cycles.first().map_or(0, |c| c.f_obs.len());
        out.push(DemoRecording {
            experiment,
            path,
            request,
            replay,
            fingers,
        });
    }
    Ok(out)
}
