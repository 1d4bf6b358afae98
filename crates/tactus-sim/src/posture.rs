//! Driving a hand into a joint posture around an object and seeing what it touches: does the
//! grasp close on the object, and do the fingers run into each other on the way?
//!
//! This is the simulated check of paper 004's posture mapping (section VII-B, and section VIII's
//! fingers that "lock" into each other): a posture comes from somewhere else (a network's
//! output, a teacher's target), the hand is held palm up, a cylinder lies across its palm, and
//! every motor moves from the open hand to its target at the motor's own speed limit. The
//! object is free: a grasp that closes on one side only pushes it away.
use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tactus_core::{CommandMode, Hand, HandCommand, Pose};

use crate::catalog::{ObjectSpec, Part, Shape};
use crate::error::SimError;
use crate::fingers::{HandFingers, finger_contacts};
use crate::hands::HandModel;
use crate::mjcf::WorldOptions;
use crate::scene::Scene;
use crate::sim_hand::SimHand;

/// A cylinder lying across the palm, its axis along the hand's x (across the fingers' closing
/// planes): the object of a power grasp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cylinder {
    /// m.
    pub radius: f64,
    /// m, along its axis.
    pub length: f64,
    /// kg.
    pub mass: f64,
    /// Sliding friction against the hand.
    pub friction: f64,
}

impl Cylinder {
    fn validate(&self) -> Result<(), SimError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if ok(self.radius) && ok(self.length) && ok(self.mass) && ok(self.friction) {
            Ok(())
        } else {
            Err(SimError::Config {
                what: "posture check cylinder".into(),
                reason: format!("{self:?}: every value must be positive and finite"),
            })
        }
    }

    /// The cylinder as a catalog object named `name` (its axis along the object's x).
    pub fn object(&self, name: &str) -> ObjectSpec {
        ObjectSpec {
            name: name.to_string(),
            description: format!(
                "a cylinder of {:.0} mm diameter and {:.0} mm length",
                2000.0 * self.radius,
                1000.0 * self.length
            ),
            source: "posture check (tactus_sim::posture)".into(),
            mass: self.mass,
            com: Vector3::zeros(),
            friction: self.friction,
            crush_force: None,
            parts: vec![Part {
                shape: Shape::Cylinder {
                    radius: self.radius,
                    height: self.length,
                },
                pos: [0.0; 3],
                euler: [0.0, 90.0, 0.0],
            }],
            seeds: Vec::new(),
            exploration: None,
            holster: None,
            path: "posture-check".into(),
        }
    }
}

/// Timing and placement of a posture check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PostureParams {
    /// Height of the palm above the table (m): far enough that no finger reaches the table.
    pub palm_height: f64,
    /// Time a free object has to settle on the open palm before the hand moves (s; a held
    /// object needs none).
    pub settle_s: f64,
    /// Time the hand holds its posture once the slowest motor's ramp has reached its target
    /// (s): the servos settle, a finger stopped by the object presses.
    pub hold_s: f64,
    /// Whether the object is held where it was placed (as by a fixture: after every step it is
    /// put back at rest), so that the check asks only whether the posture closes on it; a free
    /// object is pushed, rolled or tipped off the palm by a grasp that closes from one side.
    pub hold_object: bool,
    /// Fingers whose bases lie closer than this in the open hand are neighbours, side by side
    /// (m): their touching is side contact, not one finger running into another. A human
    /// hand's finger bases are about 2 cm apart; the shipped hands' neighbours are 2.3 cm
    /// apart and their fingers that close against each other at least 4.5 cm (estimate).
    pub neighbour_distance: f64,
    /// A finger is on the object at the end when it touched the object at any step of this
    /// last part of the hold (s): a finger pressed against a held object by its torque-limited
    /// servo while other fingers press from the other side makes and breaks contact from step
    /// to step (seen on the Barrett's F3 opposite F1 and F2), so one step's contacts undercount.
    /// 0 takes the last step alone.
    pub contact_window_s: f64,
}

impl Default for PostureParams {
    fn default() -> Self {
        Self {
            palm_height: 0.3,
            settle_s: 0.3,
            hold_s: 0.3,
            hold_object: true,
            neighbour_distance: 0.03,
            contact_window_s: 0.05,
        }
    }
}

/// What one posture did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PostureOutcome {
    /// For each finger ([`HandFingers::names`]), whether it touches the object at the end.
    pub on_object: Vec<bool>,
    /// HandFingers touching the object at the end.
    pub fingers_on_object: usize,
    /// Whether two fingers that are not neighbours ran into each other at any step of the move
    /// (paper 004, section VIII's locking).
    pub fingers_collided: bool,
    /// Whether two neighbouring fingers touched side by side at any step.
    pub neighbours_touched: bool,
    /// Every pair of fingers that touched during the move, `(a, b)` with `a < b`, neighbours
    /// or not.
    pub finger_pairs: Vec<(usize, usize)>,
    /// How far the object moved from where it settled (m).
    pub object_moved: f64,
    /// For each motor, the joint angle (rad) at which [`Execution::StopAtContact`] stopped it
    /// on the object; `None` for a motor that never stopped (and always under
    /// [`Execution::Position`]).
    pub stopped_at: Vec<Option<f64>>,
}

/// A hand palm up over the table, with or without a cylinder on its palm, ready to take
/// postures.
pub struct PostureRig {
    sim: SimHand,
    fingers: HandFingers,
    params: PostureParams,
    palm: Pose,
    object_start: Option<Pose>,
    /// Pairs of neighbouring fingers, `(a, b)` with `a < b`.
    neighbours: Vec<(usize, usize)>,
}

impl PostureRig {
    /// Builds the scene of `hand` and `cylinder` (or the hand alone). The cylinder's axis lies
    /// over the centre of the hand's first grasp mode (its `centre`'s x and y), resting on the
    /// palm face (z = 0 of the hand frame).
    pub fn new(
        hand: HandModel,
        cylinder: Option<&Cylinder>,
        params: PostureParams,
    ) -> Result<Self, SimError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        let fine = ok(params.palm_height)
            && params.settle_s >= 0.0
            && ok(params.hold_s)
            && params.neighbour_distance >= 0.0
            && params.contact_window_s.is_finite()
            && params.contact_window_s >= 0.0
            && params.contact_window_s <= params.hold_s;
        if !fine {
            return Err(SimError::Config {
                what: "posture check".into(),
                reason: format!(
                    "{params:?}: heights and times must be positive and finite, the contact \
                     window at most the hold"
                ),
            });
        }
        let centre = hand
            .modes()
            .first()
            .map(|(_, m)| m.centre)
            .unwrap_or_else(Vector3::zeros);
        let object = match cylinder {
            Some(c) => {
                c.validate()?;
                Some(c.object("posture_cylinder"))
            }
            None => None,
        };
        let scene = Arc::new(Scene::new(hand, object, WorldOptions::default())?);
        let fingers = HandFingers::of(&scene);
        let palm = Pose::new(
            Vector3::new(0.0, 0.0, params.palm_height),
            UnitQuaternion::identity(),
        );
        let object_start = cylinder.map(|c| {
            let at = Vector3::new(centre.x, centre.y, c.radius + 0.001);
            Pose::new(palm.transform_point(&at), UnitQuaternion::identity())
        });
        let mut sim = SimHand::new(scene);
        sim.teleport_wrist(&palm);
        let open = open_posture(sim.spec());
        sim.set_joint_positions(&open);
        let base = |f: usize| Vector3::from(sim.data().xpos()[fingers.roots[f]]);
        let mut neighbours = Vec::new();
        for a in 0..fingers.len() {
            for b in a + 1..fingers.len() {
                if (base(a) - base(b)).norm() < params.neighbour_distance {
                    neighbours.push((a, b));
                }
            }
        }
        Ok(Self {
            sim,
            fingers,
            params,
            palm,
            object_start,
            neighbours,
        })
    }

    /// Puts a held object back where it was placed, at rest, for the next step (without
    /// recomputing the state now: the next step does).
    fn hold(&mut self) {
        let (true, Some(p), Some(o)) = (
            self.params.hold_object,
            &self.object_start,
            self.sim.scene().index.object,
        ) else {
            return;
        };
        let q = p.orientation();
        let data = self.sim.data_mut();
        let qpos = &mut data.qpos_mut()[o.qpos..o.qpos + 7];
        qpos[..3].copy_from_slice(&p.position_array());
        qpos[3..].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        data.qvel_mut()[o.dof..o.dof + 6].fill(0.0);
    }

    /// Pairs of neighbouring fingers (see [`PostureParams::neighbour_distance`]).
    pub fn neighbours(&self) -> &[(usize, usize)] {
        &self.neighbours
    }

    /// The hand's fingers, in the order of [`PostureOutcome::on_object`].
    pub fn fingers(&self) -> &HandFingers {
        &self.fingers
    }

    /// The simulated hand (its scene, its state after the last posture).
    pub fn sim(&self) -> &SimHand {
        &self.sim
    }

    /// The simulated hand, to read or draw its state after the last posture (the next posture
    /// starts from a reset, so what is done here does not reach it).
    pub fn sim_mut(&mut self) -> &mut SimHand {
        &mut self.sim
    }

    /// Opens the hand (every motor at 0, clamped to its range), lets a free object settle on
    /// the palm, then moves every motor towards `targets` (rad, one per motor, clamped to the
    /// motors' ranges) at its speed limit and holds there for [`PostureParams::hold_s`] after
    /// the slowest motor has arrived ([`Execution::Position`]).
    pub fn run(&mut self, targets: &[f64]) -> Result<PostureOutcome, SimError> {
        self.run_with(targets, Execution::Position)
    }

    /// [`Self::run`] under the given execution: with [`Execution::StopAtContact`] a motor whose
    /// finger touches the object stops its ramp where its joint is at that instant (the
    /// position a BarrettHand's finger reports when its TorqueSwitch/breakaway stalls it on the
    /// object), and the outcome records those joint angles.
    pub fn run_with(
        &mut self,
        targets: &[f64],
        execution: Execution,
    ) -> Result<PostureOutcome, SimError> {
        let spec = self.sim.spec().clone();
        if targets.len() != spec.actuators.len() || targets.iter().any(|t| !t.is_finite()) {
            return Err(SimError::Config {
                what: "posture".into(),
                reason: format!(
                    "{} finite targets for the {} motors of hand {}",
                    targets.len(),
                    spec.actuators.len(),
                    spec.name
                ),
            });
        }
        let open = open_posture(&spec);
        let goal: Vec<f64> = spec
            .actuators
            .iter()
            .zip(targets)
            .map(|(a, t)| t.clamp(a.lower, a.upper))
            .collect();
        self.sim.reset();
        self.sim.teleport_wrist(&self.palm);
        self.sim.set_joint_positions(&open);
        if let Some(p) = &self.object_start {
            self.sim.set_object_pose(p)?;
        }
        let dt = self.sim.scene().options.timestep;
        if !self.params.hold_object {
            self.sim.step_for(self.params.settle_s);
        }
        let settled = match self.object_start {
            Some(_) => Some(self.sim.object_pose()?.position()),
            None => None,
        };
        let ramp = spec
            .actuators
            .iter()
            .zip(open.iter().zip(&goal))
            .map(|(a, (o, g))| (g - o).abs() / a.max_velocity)
            .fold(0.0, f64::max);
        let steps = ((ramp + self.params.hold_s) / dt).ceil() as usize;
        let motors = self.sim.scene().index.motors.clone();
        let dof_body = self.sim.scene().model.dof_bodyid();
        // The finger each motor moves (the finger of its joint's body); a spread motor turns a
        // knuckle block that belongs to no finger and never stops at contact.
        let motor_finger: Vec<Option<usize>> = motors
            .iter()
            .map(|m| {
                usize::try_from(dof_body[m.dof])
                    .ok()
                    .and_then(|b| self.fingers.finger_of_body(b))
            })
            .collect();
        let mut stopped: Vec<Option<f64>> = vec![None; spec.actuators.len()];
        let window = (self.params.contact_window_s / dt).round() as usize;
        let mut touched = vec![false; self.fingers.len()];
        let mut command = HandCommand::for_spec(&spec);
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        for k in 1..=steps {
            let t = k as f64 * dt;
            for (i, a) in spec.actuators.iter().enumerate() {
                let reach = a.max_velocity * t;
                let q = stopped[i].unwrap_or(open[i] + (goal[i] - open[i]).clamp(-reach, reach));
                command.set(i, CommandMode::Position, q);
            }
            self.sim.command(&command)?;
            self.sim.step();
            self.hold();
            let now = finger_contacts(&self.sim, &self.fingers);
            if k + window >= steps {
                for (t, on) in touched.iter_mut().zip(&now.on_object) {
                    *t |= *on;
                }
            }
            if execution == Execution::StopAtContact {
                let qpos = self.sim.data().qpos();
                for (i, f) in motor_finger.iter().enumerate() {
                    // Only a motor still on its way stops: a spread already turned (or never
                    // turned) is not what the object stalls.
                    let ramping = spec.actuators[i].max_velocity * t < (goal[i] - open[i]).abs();
                    if let (None, Some(f), true) = (stopped[i], f, ramping)
                        && now.on_object[*f]
                    {
                        stopped[i] = Some(qpos[motors[i].qpos]);
                    }
                }
            }
            for p in now.finger_pairs {
                if !pairs.contains(&p) {
                    pairs.push(p);
                }
            }
        }
        self.sim.check_stable()?;
        pairs.sort_unstable();
        let object_moved = match settled {
            Some(s) => (self.sim.object_pose()?.position() - s).norm(),
            None => 0.0,
        };
        let crossing = pairs.iter().any(|p| !self.neighbours.contains(p));
        Ok(PostureOutcome {
            fingers_on_object: touched.iter().filter(|t| **t).count(),
            on_object: touched,
            fingers_collided: crossing,
            neighbours_touched: pairs.iter().any(|p| self.neighbours.contains(p)),
            finger_pairs: pairs,
            object_moved,
            stopped_at: stopped,
        })
    }
}

/// How the rig executes a posture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Execution {
    /// Every motor ramps to its target and its position loop holds it there; a finger the
    /// object blocks presses on it with the servo's torque (up to the motor's limit).
    #[default]
    Position,
    /// Every motor ramps towards its target, and a motor still on its way stops where its
    /// finger (the finger of its joint's body) first touches the object: a BarrettHand closing
    /// until the object stalls each finger. Motors of no finger ramp on; a motor that has
    /// arrived (or had nowhere to go, as a spread held at 0) never stops.
    StopAtContact,
}

/// The open hand: every motor at 0, clamped to its range.
fn open_posture(spec: &tactus_core::HandSpec) -> Vec<f64> {
    spec.actuators
        .iter()
        .map(|a| 0.0_f64.clamp(a.lower, a.upper))
        .collect()
}
