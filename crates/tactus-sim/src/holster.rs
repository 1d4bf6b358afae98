//! Paper 000's holster world: a tool stands in a holster (a fixed frame: a floor and a sleeve
//! around the tool's lower end), and a hand on the robot's arm grasps it, moves, lifts it out
//! and has it pulled at. The holster's pose is the grasp's initial guess; the reflex that
//! corrects it lives in `tactus-grasp` and the protocol that joins them in `tactus-experiments`.
//!
//! The primitives here only move the arm and command the hand; what reaches a skill is the
//! hand's reading ([`tactus_core::Hand::read`]). Tool poses ([`SimHand::object_pose`]) are for
//! judging a trial, never for acting.
use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use tactus_core::{CommandMode, Hand, HandCommand, Pose};

use crate::catalog::{Fingers, ObjectSpec, SeedGrasp};
use crate::error::SimError;
use crate::hands::HandModel;
use crate::mjcf::{Surface, WorldOptions};
use crate::scene::Scene;
use crate::sim_hand::SimHand;
use crate::wrist::WristImpedance;

/// Where the holster is and how its sleeve is built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HolsterParams {
    /// Centre of the holster floor's top face, in the world (m): the holster frame, fixed on
    /// the robot's right hip (axes: the world's).
    pub frame: [f64; 3],
    /// Thickness of the floor and the walls (m).
    pub wall: f64,
    /// Friction of the holster's inside (nylon webbing on the tools' materials; estimate
    /// 0.3 +- 0.1).
    pub friction: f64,
    /// How the arm holds the wrist: Valkyrie's arms are torque-controlled and run impedance
    /// control, so a Cartesian impedance (the default's 5000 N/m, 300 N m/rad) rather than
    /// the MJCF's stiff weld; `None` keeps the weld.
    pub wrist: Option<WristImpedance>,
}

impl Default for HolsterParams {
    fn default() -> Self {
        Self {
            frame: [0.0, 0.0, 0.3],
            wall: 0.005,
            friction: 0.3,
            wrist: Some(WristImpedance::default()),
        }
    }
}

/// A compiled holster world for one hand and one tool.
#[derive(Debug, Clone)]
pub struct HolsterWorld {
    pub scene: Arc<Scene>,
    /// The holster frame (world).
    pub holster: Pose,
    /// Where the tool stands in the holster (world): its true pose at the start of a trial.
    pub tool_pose: Pose,
    /// The tool's grasp (its first three-finger seed).
    pub seed: SeedGrasp,
    /// The palm pose (in the tool frame) of the tool's secure grasp.
    pub grasp_in_tool: Pose,
    /// The hand's open preshape and its closed command (position targets per motor).
    pub open: Vec<f64>,
    pub closed: Vec<f64>,
    /// The arm's wrist law.
    pub wrist: Option<WristImpedance>,
}

impl HolsterWorld {
    /// Builds the holster world of `hand` and `tool`: the tool's `[holster]` section gives the
    /// sleeve, its first three-finger seed the grasp.
    pub fn new(
        hand: HandModel,
        tool: ObjectSpec,
        options: WorldOptions,
        params: &HolsterParams,
    ) -> Result<Self, SimError> {
        let bad = |reason: String| SimError::File {
            path: tool.path.clone(),
            reason,
        };
        let h = tool
            .holster
            .ok_or_else(|| bad("the tool has no [holster] section".into()))?;
        let seed = tool
            .seeds
            .iter()
            .find(|s| s.fingers == Fingers::Three)
            .cloned()
            .ok_or_else(|| bad("the tool has no three-finger (power grasp) seed".into()))?;
        if !(params.wall.is_finite() && params.wall > 0.0)
            || params.frame.iter().any(|v| !v.is_finite())
            || !(params.friction.is_finite() && params.friction > 0.0)
        {
            return Err(SimError::Config {
                what: "holster".into(),
                reason: format!("{params:?} has a non-finite or non-positive value"),
            });
        }
        let mode = hand.mode(Fingers::Three)?.clone();
        let grasp_in_tool = hand.palm_pose(&seed)?;
        let (lo, hi) = tool.footprint_below(h.depth);
        let (blo, _) = tool.bounds(&UnitQuaternion::identity());
        let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        let inner = [
            hi[0] - lo[0] + 2.0 * h.clearance,
            hi[1] - lo[1] + 2.0 * h.clearance,
        ];
        let f = params.frame;
        let t = params.wall;
        let box_at = |name: &str, size: [f64; 3], pos: [f64; 3]| Surface {
            name: name.into(),
            size,
            pos,
            friction: params.friction,
        };
        let wz = f[2] + h.depth / 2.0;
        let surfaces = vec![
            box_at(
                "holster_floor",
                [inner[0] + 2.0 * t, inner[1] + 2.0 * t, t],
                [f[0], f[1], f[2] - t / 2.0],
            ),
            box_at(
                "holster_wall_px",
                [t, inner[1] + 2.0 * t, h.depth],
                [f[0] + (inner[0] + t) / 2.0, f[1], wz],
            ),
            box_at(
                "holster_wall_nx",
                [t, inner[1] + 2.0 * t, h.depth],
                [f[0] - (inner[0] + t) / 2.0, f[1], wz],
            ),
            box_at(
                "holster_wall_py",
                [inner[0], t, h.depth],
                [f[0], f[1] + (inner[1] + t) / 2.0, wz],
            ),
            box_at(
                "holster_wall_ny",
                [inner[0], t, h.depth],
                [f[0], f[1] - (inner[1] + t) / 2.0, wz],
            ),
        ];
        let tool_pose = Pose::new(
            Vector3::new(f[0] - centre[0], f[1] - centre[1], f[2] - blo.z + 0.0005),
            UnitQuaternion::identity(),
        );
        let open = mode.preshape.clone();
        let closed = hand
            .motors
            .iter()
            .zip(&mode.closing)
            .zip(&mode.preshape)
            .map(|((_, c), p)| if c.is_some() { f64::INFINITY } else { *p })
            .collect::<Vec<_>>();
        let scene = Scene::with_surfaces(hand, Some(tool), options, surfaces)?;
        // Closing motors are commanded to the far end of their joint's range: a position servo
        // told to close past the tool presses with its stall torque.
        let closed = closed
            .iter()
            .zip(&scene.index.motors)
            .map(|(c, m)| if c.is_infinite() { m.range[1] } else { *c })
            .collect();
        Ok(Self {
            scene: Arc::new(scene),
            holster: Pose::new(Vector3::from(f), UnitQuaternion::identity()),
            tool_pose,
            seed,
            grasp_in_tool,
            open,
            closed,
            wrist: params.wrist,
        })
    }

    /// The palm pose (world) of the secure grasp of the tool at `tool` (world).
    pub fn grasp_pose(&self, tool: &Pose) -> Pose {
        tool.compose(&self.grasp_in_tool)
    }

    /// The palm pose the robot would take from the holster frame alone: the secure grasp of a
    /// tool standing exactly as the holster holds it. Paper 000: the initial guess.
    pub fn holster_guess(&self) -> Pose {
        self.grasp_pose(&self.tool_pose)
    }

    /// A hand in this world at the start of a trial: tool in the holster, hand open at `palm`.
    pub fn start(&self, palm: &Pose) -> Result<SimHand, SimError> {
        let mut sim = SimHand::new(self.scene.clone());
        sim.set_wrist_impedance(self.wrist)?;
        sim.reset();
        sim.set_object_pose(&self.tool_pose)?;
        sim.set_joint_positions(&self.open);
        sim.teleport_wrist(palm);
        Ok(sim)
    }
}

/// Moves the wrist target from `from` to `to` in a straight line (orientation by slerp) over
/// `seconds`, stepping the physics, as an arm's Cartesian move.
pub fn move_wrist(sim: &mut SimHand, from: &Pose, to: &Pose, seconds: f64) {
    let dt = sim.scene().options.timestep;
    let n = ((seconds / dt).round() as usize).max(1);
    let (q0, q1) = (from.orientation(), to.orientation());
    for k in 1..=n {
        let s = k as f64 / n as f64;
        let p = from.position() + (to.position() - from.position()) * s;
        let q = q0.slerp(&q1, s);
        sim.set_wrist_target(&Pose::new(p, q));
        sim.step();
    }
}

/// Commands every motor to a position target and lets the physics run for `seconds`.
pub fn command_positions(sim: &mut SimHand, targets: &[f64], seconds: f64) -> Result<(), SimError> {
    let mut c = HandCommand::for_spec(sim.spec());
    for (i, &t) in targets.iter().enumerate() {
        c.set(i, CommandMode::Position, t);
    }
    sim.command(&c)?;
    sim.step_for(seconds);
    Ok(())
}

/// The tool's pose in the palm frame (ground truth, for judging).
pub fn tool_in_palm(sim: &SimHand) -> Result<Pose, SimError> {
    Ok(sim.object_pose()?.relative_to(&sim.palm_pose()))
}

/// What a pull test found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PullOutcome {
    /// Whether the tool stayed in the hand under every pull.
    pub held: bool,
    /// Largest shift of the tool in the palm frame over the pulls (m).
    pub max_shift: f64,
    /// Largest opening of a closing joint (rad) during the pulls: how far the fingers were
    /// backdriven.
    pub max_backdrive: f64,
    /// The direction (world) of the first pull that took the tool out, if any.
    pub lost_to: Option<[f64; 3]>,
}

/// The manipulation test: a pull of `force` (N) on the tool's centre of mass along each of
/// `directions` (world, unit), `hold` seconds each with `rest` seconds between. The tool is
/// taken out when its grasp point `point` (tool frame) shifts more than `max_shift` (m) in the
/// palm frame. The caller checks the physics afterwards ([`SimHand::check_stable`]).
#[allow(clippy::too_many_arguments)]
pub fn pull_test(
    sim: &mut SimHand,
    point: &Vector3<f64>,
    force: f64,
    directions: &[[f64; 3]],
    hold: f64,
    rest: f64,
    max_shift: f64,
    closing_joints: &[usize],
) -> Result<PullOutcome, SimError> {
    let start = tool_in_palm(sim)?.transform_point(point);
    let q0: Vec<f64> = closing_joints
        .iter()
        .map(|&m| sim.data().qpos()[sim.scene().index.motors[m].qpos])
        .collect();
    let dt = sim.scene().options.timestep;
    let mut out = PullOutcome {
        held: true,
        max_shift: 0.0,
        max_backdrive: 0.0,
        lost_to: None,
    };
    for d in directions {
        sim.set_object_wrench(d.map(|v| v * force), [0.0; 3])?;
        let n = ((hold + rest) / dt).round() as usize;
        for k in 0..n {
            if k == (hold / dt).round() as usize {
                sim.set_object_wrench([0.0; 3], [0.0; 3])?;
            }
            sim.step();
            let shift = (tool_in_palm(sim)?.transform_point(point) - start).norm();
            out.max_shift = out.max_shift.max(shift);
            for (&m, q) in closing_joints.iter().zip(&q0) {
                let qm = sim.data().qpos()[sim.scene().index.motors[m].qpos];
                out.max_backdrive = out.max_backdrive.max(q - qm);
            }
            if shift > max_shift && out.held {
                out.held = false;
                out.lost_to = Some(*d);
            }
        }
        sim.set_object_wrench([0.0; 3], [0.0; 3])?;
        if !out.held {
            break;
        }
    }
    Ok(out)
}
