//! Paper 004, sections VII-B and VIII, in MuJoCo: do the mapped postures of the held-out power
//! grasps close the simulated robot hands on an object, and do their fingers run into each
//! other ("certain poses of the human hand 'lock' the manipulator hand")?
//!
//! For every test demonstration of the two power grasps (the toy car's large diameter grasp and
//! the glass's small diameter grasp, section VII-A), the posture at the grasp's completion is
//! mapped two ways: by the trained network from the glove's nine features (Eq. 1, what the
//! paper's system commands) and by the demonstrator's correspondence rule from the true human
//! joint angles (the network's training target, [`super::mapping::teacher`]). Each posture is
//! driven on the hand (`assets/hands/barrett.toml` for both Barrett schemes,
//! `assets/hands/robonaut.toml`) palm up with a cylinder lying across the palm
//! ([`tactus_sim::posture`]), and the check records how many fingers touch the object at the end
//! and whether two fingers touched at any instant of the move. The paper's objects are not
//! cylinders: the car and the glass stand in as the 8 cm and 6 cm power wraps the demonstrated
//! postures were shaped for ([`super::config::GraspShapes`]).
use serde::{Deserialize, Serialize};
use tactus_core::Hand;
use tactus_grasp::demonstration::Grasp;
use tactus_grasp::demonstration::features::feature_series;
use tactus_learn::mlp::MlpModel;
use tactus_sim::posture::{Cylinder, Execution, PostureOutcome, PostureParams, PostureRig};
use tactus_sim::{BuiltinHand, HandModel, SimHand};

use super::config::LfdConfig;
use super::generate::{self, Set};
use super::mapping::{self, BarrettCorrespondence, ContactCalibration, Scheme, Teacher};
use crate::error::ExperimentError;

/// The objects and the check's timing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationConfig {
    /// The large diameter grasp's object (the toy car's stand-in): an 8 cm cylinder, the wrap
    /// the demonstrated posture is shaped for (estimate); 16 cm long so that every finger of
    /// either hand lies over it, 0.2 kg, friction 0.8 against the hand's rubber (estimates).
    pub large_diameter: Cylinder,
    /// The small diameter grasp's object (the glass's stand-in): a 6 cm cylinder, 0.15 kg.
    pub small_diameter: Cylinder,
    /// Placement and timing ([`PostureParams`]).
    pub rig: PostureParams,
    /// Fingers that must touch the object for the grasp to count as closed; every finger of
    /// the hand when absent.
    pub min_fingers: Option<usize>,
    /// How a posture is executed: position control to the posture (the default, what the
    /// paper's simulator shows), or a close whose fingers stop where they first touch the
    /// object ([`Execution::StopAtContact`]).
    pub execution: Execution,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        Self {
            large_diameter: Cylinder {
                radius: 0.04,
                length: 0.16,
                mass: 0.2,
                friction: 0.8,
            },
            small_diameter: Cylinder {
                radius: 0.03,
                length: 0.16,
                mass: 0.15,
                friction: 0.8,
            },
            rig: PostureParams::default(),
            min_fingers: None,
            execution: Execution::Position,
        }
    }
}

impl SimulationConfig {
    /// The object of a power grasp, or `None` for the precision grasps (not simulated).
    pub fn object(&self, g: Grasp) -> Option<&Cylinder> {
        match g {
            Grasp::LargeDiameter => Some(&self.large_diameter),
            Grasp::SmallDiameter => Some(&self.small_diameter),
            Grasp::FourFingerThumb | Grasp::LateralPinch => None,
        }
    }
}

/// Where a simulated posture came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The network's output for the glove's features (what the paper's system commands).
    Mapped,
    /// The demonstrator's correspondence applied to the true human posture (the target).
    Teacher,
}

impl Source {
    pub const ALL: [Source; 2] = [Source::Mapped, Source::Teacher];

    pub fn name(self) -> &'static str {
        match self {
            Source::Mapped => "mapped",
            Source::Teacher => "teacher",
        }
    }
}

/// The hand a scheme drives.
pub fn hand_of(scheme: Scheme) -> BuiltinHand {
    match scheme {
        Scheme::Barrett | Scheme::BarrettSpread => BuiltinHand::Barrett,
        Scheme::Robonaut => BuiltinHand::Robonaut,
    }
}

/// One scheme, posture source and grasp over the held-out demonstrations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulatedGrasps {
    pub scheme: Scheme,
    /// The Barrett correspondence of the teacher and the network (`None`: Robonaut-like).
    pub correspondence: Option<BarrettCorrespondence>,
    pub hand: String,
    pub source: Source,
    pub grasp: Grasp,
    /// The demonstrated object and the cylinder standing in for it.
    pub object: String,
    pub cylinder: Cylinder,
    /// The hand's fingers, in the order of `finger_contact_share`.
    pub fingers: Vec<String>,
    /// Fingers that must touch for a grasp to count as closed.
    pub min_fingers: usize,
    pub grasps: usize,
    /// Grasps with at least `min_fingers` fingers on the object at the end.
    pub closed: usize,
    pub closed_share: f64,
    /// Grasps in which two fingers that are not neighbours ran into each other during the move
    /// (section VIII's locking).
    pub finger_collisions: usize,
    pub finger_collision_share: f64,
    /// Grasps in which two neighbouring fingers touched side by side.
    pub neighbour_contacts: usize,
    pub neighbour_contact_share: f64,
    pub mean_fingers_on_object: f64,
    /// For each finger, the share of grasps in which it touches the object at the end.
    pub finger_contact_share: Vec<f64>,
    /// How often each pair of fingers touched (`[a, b, grasps]`, finger indices).
    pub finger_pairs: Vec<[usize; 3]>,
    /// Mean distance the object was pushed from where it settled (m; 0 when it is held).
    pub mean_object_moved: f64,
}

/// How far the network's postures are from the teacher's on these demonstrations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SchemeGap {
    pub scheme: Scheme,
    pub correspondence: Option<BarrettCorrespondence>,
    pub grasp: Grasp,
    /// RMS of mapped minus teacher joint angles, degrees, over every joint and demonstration.
    pub rms_deg: f64,
    /// Mean posture of each source, degrees, in the scheme's joint order.
    pub mean_mapped_deg: Vec<f64>,
    pub mean_teacher_deg: Vec<f64>,
}

/// The simulation's figures, `simulation` in `lfd.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationResult {
    pub rows: Vec<SimulatedGrasps>,
    pub gaps: Vec<SchemeGap>,
    /// MuJoCo runs made (one a posture).
    pub runs: usize,
    /// How the postures were executed.
    pub execution: Execution,
    /// The contact correspondence's first-contact angles, when it was used.
    pub calibration: Option<ContactCalibration>,
}

/// Joint angles of several postures, degrees, one row a posture.
type Postures = Vec<Vec<f64>>;

/// The postures of one scheme for one grasp's test demonstrations: mapped and teacher, degrees.
fn postures(
    cfg: &LfdConfig,
    seed: u64,
    teacher: &Teacher,
    net: &MlpModel,
    grasp: Grasp,
) -> Result<(Postures, Postures), ExperimentError> {
    let to_learn =
        |e: tactus_learn::LearnError| ExperimentError::from(tactus_grasp::GraspError::from(e));
    let (mut mapped, mut teachers) = (Vec::new(), Vec::new());
    for i in 0..cfg.test_per_grasp {
        let demo = generate::demonstration(cfg, seed, Set::Test, grasp, i);
        let (_, last) = feature_series(&demo).pop().ok_or_else(|| {
            ExperimentError::Params(format!("demonstration {:?} has no features", demo.trial))
        })?;
        let x: Vec<f64> = last.iter().flatten().copied().collect();
        mapped.push(net.predict(&x).map_err(to_learn)?);
        let closed = generate::plan(cfg, seed, Set::Test, grasp, i).closed;
        teachers.push(teacher.posture(&cfg.anatomy.clamp(&closed)));
    }
    Ok((mapped, teachers))
}

fn summarise(
    teacher: &Teacher,
    source: Source,
    grasp: Grasp,
    cylinder: Cylinder,
    fingers: &[String],
    min_fingers: usize,
    outcomes: &[PostureOutcome],
) -> SimulatedGrasps {
    let n = outcomes.len();
    let share = |k: usize| k as f64 / n.max(1) as f64;
    let closed = outcomes
        .iter()
        .filter(|o| o.fingers_on_object >= min_fingers)
        .count();
    let collisions = outcomes.iter().filter(|o| o.fingers_collided).count();
    let side = outcomes.iter().filter(|o| o.neighbours_touched).count();
    let mut pairs: Vec<[usize; 3]> = Vec::new();
    for o in outcomes {
        for &(a, b) in &o.finger_pairs {
            match pairs.iter_mut().find(|p| p[0] == a && p[1] == b) {
                Some(p) => p[2] += 1,
                None => pairs.push([a, b, 1]),
            }
        }
    }
    pairs.sort_unstable();
    SimulatedGrasps {
        scheme: teacher.scheme,
        correspondence: teacher.correspondence,
        hand: hand_of(teacher.scheme).name().to_string(),
        source,
        grasp,
        object: grasp.object().to_string(),
        cylinder,
        fingers: fingers.to_vec(),
        min_fingers,
        grasps: n,
        closed,
        closed_share: share(closed),
        finger_collisions: collisions,
        finger_collision_share: share(collisions),
        neighbour_contacts: side,
        neighbour_contact_share: share(side),
        mean_fingers_on_object: outcomes.iter().map(|o| o.fingers_on_object).sum::<usize>() as f64
            / n.max(1) as f64,
        finger_contact_share: (0..fingers.len())
            .map(|f| share(outcomes.iter().filter(|o| o.on_object[f]).count()))
            .collect(),
        finger_pairs: pairs,
        mean_object_moved: outcomes.iter().map(|o| o.object_moved).sum::<f64>() / n.max(1) as f64,
    }
}

fn mean(rows: &[Vec<f64>]) -> Vec<f64> {
    let k = rows.first().map_or(0, Vec::len);
    (0..k)
        .map(|j| rows.iter().map(|r| r[j]).sum::<f64>() / rows.len() as f64)
        .collect()
}

/// The contact correspondence's calibration: the Barrett, spread 0, closes every finger at its
/// speed towards its full 140 degrees on each power grasp's held cylinder, each finger stopping
/// where it first touches ([`Execution::StopAtContact`]); the stopped angles, degrees. A
/// finger that never touches is an error (the cylinder does not fit the hand).
pub fn calibrate(cfg: &LfdConfig) -> Result<ContactCalibration, ExperimentError> {
    let sc = &cfg.simulation;
    let mut angles = [[0.0; 3]; 2];
    for (k, cylinder) in [&sc.large_diameter, &sc.small_diameter].iter().enumerate() {
        let mut rig = PostureRig::new(
            HandModel::builtin(BuiltinHand::Barrett)?,
            Some(cylinder),
            sc.rig,
        )?;
        let upper: Vec<f64> = rig.sim().spec().actuators.iter().map(|a| a.upper).collect();
        // Motor order f1, f2, f3, spread (Scheme::joints); the spread stays at 0.
        let mut targets = upper.clone();
        if let Some(s) = targets.get_mut(3) {
            *s = 0.0;
        }
        let out = rig.run_with(&targets, Execution::StopAtContact)?;
        for (f, a) in angles[k].iter_mut().enumerate() {
            let stopped = out.stopped_at.get(f).copied().flatten().ok_or_else(|| {
                ExperimentError::Params(format!(
                    "lfd contact calibration: Barrett finger F{} closed to its limit without \
                     touching the {:.0} mm cylinder",
                    f + 1,
                    2000.0 * cylinder.radius
                ))
            })?;
            *a = stopped.to_degrees();
        }
    }
    Ok(ContactCalibration {
        large_diameter_deg: angles[0],
        small_diameter_deg: angles[1],
    })
}

/// Runs the check for every teacher and its trained network on the power grasps' test
/// demonstrations of the run seeded by `seed`; `calibration` is recorded with the result.
pub fn run(
    cfg: &LfdConfig,
    seed: u64,
    nets: &[(Teacher, MlpModel)],
    calibration: Option<ContactCalibration>,
) -> Result<SimulationResult, ExperimentError> {
    run_watched(cfg, seed, nets, calibration, &mut |_| {})
}

/// One posture of the check, just run: for pictures.
pub struct PostureRun<'a> {
    pub teacher: &'a Teacher,
    pub source: Source,
    pub grasp: Grasp,
    /// The test demonstration's index.
    pub index: usize,
    /// The posture driven (degrees, in the scheme's joint order) and what it did.
    pub posture: &'a [f64],
    /// The hand's fingers, in the order of the outcome's.
    pub fingers: &'a [String],
    pub outcome: &'a PostureOutcome,
    /// The hand as the posture left it (to read or draw; the next posture starts from a reset).
    pub sim: &'a mut SimHand,
}

/// [`run`], showing `watch` every posture as it ends. The check is the same as unwatched.
pub fn run_watched(
    cfg: &LfdConfig,
    seed: u64,
    nets: &[(Teacher, MlpModel)],
    calibration: Option<ContactCalibration>,
    watch: &mut dyn FnMut(PostureRun),
) -> Result<SimulationResult, ExperimentError> {
    let sc = &cfg.simulation;
    let mut rows = Vec::new();
    let mut gaps = Vec::new();
    let mut runs = 0;
    for grasp in Grasp::ALL {
        let Some(cylinder) = sc.object(grasp) else {
            continue;
        };
        // One rig a hand and object, shared by the schemes that drive that hand.
        let mut rigs: Vec<(BuiltinHand, PostureRig)> = Vec::new();
        for (teacher, net) in nets {
            let hand = hand_of(teacher.scheme);
            if !rigs.iter().any(|(h, _)| *h == hand) {
                let model = HandModel::builtin(hand)?;
                rigs.push((hand, PostureRig::new(model, Some(cylinder), sc.rig)?));
            }
            let rig = rigs
                .iter_mut()
                .find(|(h, _)| *h == hand)
                .map(|(_, r)| r)
                .ok_or_else(|| ExperimentError::Params("posture rig missing".into()))?;
            let fingers = rig.fingers().names.clone();
            let min_fingers = sc.min_fingers.unwrap_or(fingers.len()).min(fingers.len());
            let (mapped, taught) = postures(cfg, seed, teacher, net, grasp)?;
            gaps.push(SchemeGap {
                scheme: teacher.scheme,
                correspondence: teacher.correspondence,
                grasp,
                rms_deg: mapping::rms_between(&mapped, &taught),
                mean_mapped_deg: mean(&mapped),
                mean_teacher_deg: mean(&taught),
            });
            for source in Source::ALL {
                let set = match source {
                    Source::Mapped => &mapped,
                    Source::Teacher => &taught,
                };
                let mut outcomes = Vec::with_capacity(set.len());
                for (index, p) in set.iter().enumerate() {
                    let q: Vec<f64> = p.iter().map(|d| d.to_radians()).collect();
                    let outcome = rig.run_with(&q, sc.execution)?;
                    watch(PostureRun {
                        teacher,
                        source,
                        grasp,
                        index,
                        posture: p,
                        fingers: &fingers,
                        outcome: &outcome,
                        sim: rig.sim_mut(),
                    });
                    outcomes.push(outcome);
                    runs += 1;
                }
                rows.push(summarise(
                    teacher,
                    source,
                    grasp,
                    *cylinder,
                    &fingers,
                    min_fingers,
                    &outcomes,
                ));
            }
        }
    }
    Ok(SimulationResult {
        rows,
        gaps,
        runs,
        execution: sc.execution,
        calibration,
    })
}
