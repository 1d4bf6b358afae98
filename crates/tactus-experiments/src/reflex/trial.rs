//! One tool in its holster: the reference secure configuration, section IV-B's labelled
//! placements, and section IV-C's servo trial (guess, grasp, read, decide, move, repeat; then
//! lift and pull).
use nalgebra::{UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tactus_core::{Hand, HandReading, Pose, seed};
use tactus_grasp::reflex::{Action, Guard, GuardParams, LabelledReading, ReflexModel, State};
use tactus_sim::holster::{HolsterWorld, command_positions, move_wrist, pull_test, tool_in_palm};
use tactus_sim::{SimError, SimHand};

use super::config::ReflexConfig;
use crate::error::ExperimentError;

/// A standard normal draw (Box-Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let a: f64 = 1.0 - rng.random::<f64>();
    let b: f64 = rng.random();
    (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
}

/// A palm pose offset from `palm` by `t` along the basis directions (m) and turned by `turn`
/// (rad) about the second basis direction (the approach), all in the palm frame.
pub fn offset_pose(cfg: &ReflexConfig, palm: &Pose, t: [f64; 3], turn: f64) -> Pose {
    let b = cfg.basis.map(Vector3::from);
    let shift = b[0] * t[0] + b[1] * t[1] + b[2] * t[2];
    let r = UnitQuaternion::from_scaled_axis(b[1] * turn);
    palm.compose(&Pose::new(shift, r))
}

/// The pose change an action asks for, in the palm frame.
fn apply(cfg: &ReflexConfig, palm: &Pose, a: Action) -> Pose {
    match a {
        Action::Stay => *palm,
        Action::Translate(t) => offset_pose(cfg, palm, t, 0.0),
        Action::Rotate(r) => {
            let b = cfg.basis.map(Vector3::from);
            let v = b[0] * r[0] + b[1] * r[1] + b[2] * r[2];
            palm.compose(&Pose::new(
                Vector3::zeros(),
                UnitQuaternion::from_scaled_axis(v),
            ))
        }
    }
}

/// Joints and pressures of a reading, as the reflex takes them.
pub fn reflex_inputs(reading: &HandReading, joints: &mut [f64], pressures: &mut [f64]) {
    joints.copy_from_slice(&reading.joints.position);
    for (p, a) in pressures.iter_mut().zip(&reading.tactile.arrays) {
        *p = tactus_grasp::reflex::features::pressure(a.cells());
    }
}

/// Approaches `palm` from `approach_back` behind it (along the palm's -z) and closes.
fn grasp_at(
    world: &HolsterWorld,
    cfg: &ReflexConfig,
    palm: &Pose,
    sensor_rng: ChaCha8Rng,
) -> Result<SimHand, ExperimentError> {
    let back = palm.compose(&Pose::new(
        Vector3::new(0.0, 0.0, -cfg.approach_back),
        UnitQuaternion::identity(),
    ));
    let mut sim = world.start(&back)?;
    sim.set_sensor_rng(sensor_rng);
    command_positions(&mut sim, &world.open, 0.0)?;
    move_wrist(&mut sim, &back, palm, cfg.approach_time);
    command_positions(&mut sim, &world.closed, cfg.close_time)?;
    Ok(sim)
}

/// Takes `n` readings one physics step apart.
fn readings(sim: &mut SimHand, n: usize) -> Result<Vec<HandReading>, ExperimentError> {
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        sim.step();
        let mut r = HandReading::for_spec(sim.spec());
        sim.read(&mut r).map_err(SimError::from)?;
        out.push(r);
    }
    Ok(out)
}

/// The tool's reference secure configuration q*_k (section IV-C: the tool placed in the hand
/// once): the mean of `readings` joint readings of the grasp at the holster's secure pose. With
/// `reference_grasps` above 1 (beyond the paper), the mean over that many grasps: the first at
/// the secure pose, the others offset by up to `reference_jitter` along each basis direction,
/// so that q*_k is the middle of the tool's secure grasps rather than one of them.
pub fn reference_configuration(
    world: &HolsterWorld,
    cfg: &ReflexConfig,
    run_seed: u64,
) -> Result<Vec<f64>, ExperimentError> {
    let tool = &world
        .scene
        .object()
        .map_or("", |o| o.name.as_str())
        .to_string();
    let secure = world.holster_guess();
    let mut offsets = seed::stream(
        seed::sub_seed(run_seed, &format!("reference-poses:{tool}")),
        0,
    );
    let mut q: Vec<f64> = Vec::new();
    let grasps = cfg.reference_grasps.max(1);
    for g in 0..grasps {
        let palm = if g == 0 {
            secure
        } else {
            let j = cfg.reference_jitter;
            let mut u = || j * (2.0 * offsets.random::<f64>() - 1.0);
            offset_pose(cfg, &secure, [u(), u(), u()], 0.0)
        };
        let rng = seed::stream(
            seed::sub_seed(run_seed, &format!("reference:{tool}")),
            g as u64,
        );
        let mut sim = grasp_at(world, cfg, &palm, rng)?;
        sim.check_stable()?;
        let rs = readings(&mut sim, cfg.readings)?;
        let n = (rs.len() * grasps) as f64;
        if q.is_empty() {
            q = vec![0.0; rs[0].joints.position.len()];
        }
        for r in &rs {
            for (a, b) in q.iter_mut().zip(&r.joints.position) {
                *a += b / n;
            }
        }
    }
    Ok(q)
}

/// A training placement of the hand in `state` relative to the secure pose `secure` (section
/// IV-B): secure placements anywhere within `secure_jitter` of it along each direction, a
/// state's placements `offset_range` along its direction and within `jitter` along the others,
/// no-contact ones `no_contact_range` back along the approach. Returns the pose, and the
/// offset along the basis (m) and the turn (rad) it was drawn at.
fn offset_pose_for(
    cfg: &ReflexConfig,
    secure: &Pose,
    state: State,
    rng: &mut ChaCha8Rng,
) -> (Pose, [f64; 3], f64) {
    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
    let j = cfg.jitter;
    let mut t = [u(-j, j), u(-j, j), u(-j, j)];
    let mut turn = 0.0;
    match state {
        State::SecureGrasp => {
            let s = cfg.secure_jitter;
            t = [u(-s, s), u(-s, s), u(-s, s)];
        }
        State::NoContact => {
            t[1] = -u(cfg.no_contact_range[0], cfg.no_contact_range[1]);
        }
        _ => {
            if let Some((d, r)) = state.displacement() {
                if r.iter().any(|v| *v != 0.0) {
                    let [lo, hi] = cfg.rotation_range_deg;
                    turn = r[1].signum() * u(lo, hi).to_radians();
                } else {
                    let k = (0..3).find(|&k| d[k] != 0.0).unwrap_or(0);
                    t[k] = d[k].signum() * u(cfg.offset_range[0], cfg.offset_range[1]);
                }
            }
        }
    }
    (offset_pose(cfg, secure, t, turn), t, turn)
}

/// Ground truth of one training placement, for analysis only (the model never sees it): where
/// the hand was told to go, where it ended up after closing (the arm's wrist is compliant, so a
/// palm pushed into the tool stops short of its command), how hard it pressed the tool, and,
/// when the teacher judged it, whether the grasp held the lift and the pulls.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlacementTruth {
    pub tool: String,
    pub state: State,
    pub placement: usize,
    /// Draws made for this placement (the teacher's checks redraw a placement that is not in
    /// its state).
    pub draws: usize,
    /// Commanded offset from the secure grasp along the basis (m) and turn about the approach
    /// (degrees).
    pub commanded: [f64; 3],
    pub turn_deg: f64,
    /// The palm's offset from the secure grasp along the basis after closing (m).
    pub actual: [f64; 3],
    /// Normal force (N) of the hand on the tool after closing, and the fingers (tactile
    /// arrays' fingers) pressing it with more than [`TOUCH_FORCE`].
    pub contact_force: f64,
    pub fingers_touching: usize,
    /// Whether the grasp held the lift and the pulls (when judged).
    pub held: Option<bool>,
    /// Left out of the training data (`drop_unchecked`: no draw passed its state's check).
    #[serde(default)]
    pub dropped: bool,
    /// The arm's wrist force along the approach after closing (N, [`wrist_push`]; absent
    /// without a wrist impedance).
    #[serde(default)]
    pub wrist_push: Option<f64>,
}

/// The force (N) with which the arm pushes the palm along the approach when its wrist target
/// is `commanded` and the palm is at `palm`: the impedance's stiffness times the palm's
/// shortfall from the command (the static part of the arm's own law, which the arm computes;
/// its damping is negligible once the palm is at rest). `None` for a welded wrist.
pub fn wrist_push(
    world: &HolsterWorld,
    cfg: &ReflexConfig,
    commanded: &Pose,
    palm: &Pose,
) -> Option<f64> {
    let w = world.wrist?;
    Some(-w.stiffness * basis_offset(cfg, commanded, palm)[1])
}

/// A finger presses the tool when its contacts carry more than this normal force (N): well
/// above the solver's resting contacts and far below a grasp's (several N).
pub const TOUCH_FORCE: f64 = 0.2;

/// Section IV-B's training data for one tool, with the ground truth of every placement.
#[derive(Debug, Clone, Default)]
pub struct Collected {
    pub readings: Vec<LabelledReading>,
    pub placements: Vec<PlacementTruth>,
}

/// The hand's grip on the tool as the teacher sees it: the total normal force and how many
/// fingers press with more than [`TOUCH_FORCE`].
fn touch(sim: &SimHand) -> (f64, usize) {
    let n = sim.spec().tactile.len();
    let mut by_part = vec![0.0; n + 1];
    let total = sim.forces_on_object(&mut by_part);
    let fingers = by_part[..n].iter().filter(|f| **f > TOUCH_FORCE).count();
    (total, fingers)
}

/// Section IV-B's training data for one tool: for each state, `placements` placements of the
/// hand in that state relative to the tool's secure grasp, `readings` readings at each, labelled
/// with the state and the tool's reference configuration. With `only`, just that state's
/// placements (the same readings as in a full collection). With `judge_all`, every kept
/// placement's grasp is also lifted and pulled (after its readings, so they are unchanged) and
/// the outcome recorded in its [`PlacementTruth`].
pub fn collect(
    world: &HolsterWorld,
    cfg: &ReflexConfig,
    states: &[State],
    reference: &[f64],
    run_seed: u64,
    only: Option<usize>,
    judge_all: bool,
) -> Result<Collected, ExperimentError> {
    let tool = world
        .scene
        .object()
        .map_or("", |o| o.name.as_str())
        .to_string();
    let secure = world.holster_guess();
    if cfg.press_force.is_some() && world.wrist.is_none() {
        return Err(ExperimentError::Params(
            "reflex config: press_force needs the holster's wrist impedance".into(),
        ));
    }
    let mut out = Collected::default();
    for (si, &state) in states.iter().enumerate() {
        if only.is_some_and(|o| o != si) {
            continue;
        }
        for placement in 0..cfg.placements {
            let index = (si * cfg.placements + placement) as u64;
            let mut rng = seed::stream(seed::sub_seed(run_seed, &format!("collect:{tool}")), index);
            // The teacher's checks (ground truth used for labels only), each up to its number
            // of draws, the last draw kept if none passes: a secure placement must hold the
            // lift and the pulls (section IV-A.2's "variations of secure grasps" are secure
            // grasps); with `state_checks`, a placement of a state that needs a move must touch
            // the tool with at least `min_fingers` fingers and must not hold (section III-A:
            // the states are disjoint regions), and a no-contact one must touch nothing.
            let attempts = match state {
                State::SecureGrasp => cfg.secure_attempts.max(1),
                _ if cfg.state_checks => cfg.state_attempts.max(1),
                _ => 1,
            };
            for attempt in 0..attempts {
                let (pose, commanded, turn) = offset_pose_for(cfg, &secure, state, &mut rng);
                let stream = match attempt {
                    0 => format!("sensors:{tool}"),
                    a => format!("sensors:{tool}:{a}"),
                };
                let srng = seed::stream(seed::sub_seed(run_seed, &stream), index);
                let mut sim = grasp_at(world, cfg, &pose, srng)?;
                sim.check_stable()?;
                let (contact_force, fingers_touching) = touch(&sim);
                let actual = basis_offset(cfg, &secure, &sim.palm_pose());
                let push = wrist_push(world, cfg, &pose, &sim.palm_pose());
                // With `press_force`, whether the palm presses the handle decides "too close"
                // and bars "secure".
                let pressed = cfg.press_force.zip(push).map(|(f, p)| p > f);
                let rs = readings(&mut sim, cfg.readings)?;
                let last = attempt + 1 == attempts;
                let touches = fingers_touching >= cfg.min_fingers;
                let passes_contact = match (state, pressed) {
                    (State::SecureGrasp, p) => p != Some(true),
                    (State::NoContact, _) => !cfg.state_checks || fingers_touching == 0,
                    (State::TooClose, Some(p)) => !cfg.state_checks || (touches && p),
                    _ => !cfg.state_checks || touches,
                };
                if !last && !passes_contact {
                    continue;
                }
                let needs_hold = match (state, pressed) {
                    (State::SecureGrasp, _) => attempts > 1,
                    (State::NoContact, _) | (State::TooClose, Some(_)) => false,
                    _ => cfg.state_checks,
                };
                let mut held = None;
                if (needs_hold && (!last || cfg.drop_unchecked)) || judge_all {
                    held = Some(lift_and_pull(world, cfg, &mut sim, &pose)?.manipulation);
                }
                let passes_hold = match (state, held) {
                    (_, None) => true,
                    (State::SecureGrasp, Some(h)) => h || !needs_hold,
                    (State::NoContact, _) => true,
                    (_, Some(h)) => !h || !needs_hold,
                };
                if !last && !passes_hold {
                    continue;
                }
                // Beyond the paper: a placement no draw of which is in its state is left out
                // rather than kept under a label the physics contradicts.
                let dropped = cfg.drop_unchecked
                    && state != State::SecureGrasp
                    && !(passes_contact && passes_hold);
                out.placements.push(PlacementTruth {
                    tool: tool.clone(),
                    state,
                    placement,
                    draws: attempt + 1,
                    commanded,
                    turn_deg: turn.to_degrees(),
                    actual,
                    contact_force,
                    fingers_touching,
                    held,
                    dropped,
                    wrist_push: push,
                });
                if dropped {
                    break;
                }
                for r in rs {
                    let mut joints = vec![0.0; r.joints.position.len()];
                    let mut pressure = vec![0.0; r.tactile.arrays.len()];
                    reflex_inputs(&r, &mut joints, &mut pressure);
                    out.readings.push(LabelledReading {
                        tool: tool.clone(),
                        state,
                        placement,
                        joints,
                        pressure,
                        reference: reference.to_vec(),
                    });
                }
                break;
            }
        }
    }
    Ok(out)
}

/// Whether the physics diverged since simulated time `since`: MuJoCo's bad-acceleration
/// warning, or its automatic reset after one (which sets the time back to 0).
fn diverged(sim: &SimHand, since: f64) -> bool {
    sim.check_stable().is_err() || sim.time() < since
}

/// How far (m) the tool may shift in the palm during the lift and still count as in hand.
pub const IN_HAND_SHIFT: f64 = 0.05;

/// One decision of a servo run, as recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// Simulated time of the reading (s).
    pub time: f64,
    pub joints: Vec<f64>,
    pub pressures: Vec<f64>,
    pub probabilities: Vec<f64>,
    pub state: State,
    pub secure: bool,
    pub action: Action,
}

/// How a servo trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The reflex called the grasp secure and the tool was lifted.
    Secure,
    /// The step budget ran out first; the tool stays in the holster.
    BudgetExceeded,
}

/// One trial of Table I.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    pub tool: String,
    pub trial: usize,
    pub outcome: Outcome,
    /// Adjustments made.
    pub moves: usize,
    /// The tool came out of the holster and was not dropped.
    pub in_hand: bool,
    /// The pulls did not take it out of the hand.
    pub manipulation: bool,
    /// Ground truth for analysis: the guess's offset from the secure grasp along the basis (m)
    /// and its turn (degrees); and the hand's offset when the reflex stopped.
    pub guess_offset: [f64; 3],
    pub guess_turn_deg: f64,
    pub final_offset: [f64; 3],
    pub max_backdrive: f64,
    /// The physics diverged during the trial (MuJoCo's bad-acceleration warning): the trial
    /// stopped there and counts as a failure.
    pub unstable: bool,
    pub steps: Vec<Step>,
}

/// What the lift out of the holster and the pulls found (ground truth, for judging a trial).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Judged {
    /// The tool rose with the hand and stayed where the grasp held it.
    pub in_hand: bool,
    /// ... and no pull took it out of the hand.
    pub manipulation: bool,
    /// How far the tool rose (m) and how far its grasp point moved in the palm during the lift
    /// (m).
    pub rise: f64,
    pub lift_shift: f64,
    /// The world direction of the first pull that took it out, if any.
    pub lost_to: Option<[f64; 3]>,
    pub max_backdrive: f64,
    /// The physics diverged while judging.
    pub unstable: bool,
}

/// Lifts the tool out of the holster from the grasp at `palm` and, when it came out in the
/// hand, pulls at it (section IV-C's in-hand and manipulation tests).
pub fn lift_and_pull(
    world: &HolsterWorld,
    cfg: &ReflexConfig,
    sim: &mut SimHand,
    palm: &Pose,
) -> Result<Judged, ExperimentError> {
    let mut j = Judged::default();
    let up = Pose::new(
        palm.position() + Vector3::new(0.0, 0.0, cfg.lift),
        palm.orientation(),
    );
    let point = world.seed.point;
    let grip = tool_in_palm(sim)?.transform_point(&point);
    let t0 = sim.time();
    move_wrist(sim, palm, &up, cfg.lift_time);
    sim.step_for(cfg.hold_time);
    j.unstable = diverged(sim, t0);
    let tool_now = sim.object_pose()?;
    j.rise = tool_now.position().z - world.tool_pose.position().z;
    // Out of the holster with the hand, and still where the grasp held it (not dropped, not
    // hanging by a fingertip): its grasp point within `IN_HAND_SHIFT` of where it was in the
    // palm.
    j.lift_shift = (tool_in_palm(sim)?.transform_point(&point) - grip).norm();
    j.in_hand = !j.unstable && j.rise > 0.5 * cfg.lift && j.lift_shift < IN_HAND_SHIFT;
    if !j.in_hand {
        return Ok(j);
    }
    let closing: Vec<usize> = world
        .open
        .iter()
        .zip(&world.closed)
        .enumerate()
        .filter(|(_, (o, c))| o != c)
        .map(|(i, _)| i)
        .collect();
    let dirs = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let t0 = sim.time();
    let p = pull_test(
        sim,
        &point,
        cfg.pull_force,
        &dirs,
        cfg.pull_hold,
        cfg.pull_rest,
        cfg.max_shift,
        &closing,
    )?;
    j.unstable = diverged(sim, t0);
    j.manipulation = p.held && !j.unstable;
    j.max_backdrive = p.max_backdrive;
    j.lost_to = p.lost_to;
    Ok(j)
}

/// The grasp at a known offset from the tool's secure grasp, judged: grasped once (no reflex)
/// at `offset` along the basis (m) and `turn` (rad) about the approach, then lifted and pulled.
/// It maps how far from the reference pose a grasp still holds, which is what Eq. 3's 3 cm step
/// presumes (section IV-A.1: a step that does not overshoot a secure grasp).
pub fn grasp_test(
    world: &HolsterWorld,
    cfg: &ReflexConfig,
    offset: [f64; 3],
    turn: f64,
    run_seed: u64,
    index: u64,
) -> Result<Judged, ExperimentError> {
    let tool = world
        .scene
        .object()
        .map_or("", |o| o.name.as_str())
        .to_string();
    let palm = offset_pose(cfg, &world.holster_guess(), offset, turn);
    let srng = seed::stream(seed::sub_seed(run_seed, &format!("region:{tool}")), index);
    let mut sim = grasp_at(world, cfg, &palm, srng)?;
    if diverged(&sim, cfg.approach_time) {
        return Ok(Judged {
            unstable: true,
            ..Judged::default()
        });
    }
    lift_and_pull(world, cfg, &mut sim, &palm)
}

/// The palm's offset from `secure` along the basis (m).
fn basis_offset(cfg: &ReflexConfig, secure: &Pose, palm: &Pose) -> [f64; 3] {
    let d = palm.relative_to(secure).position();
    cfg.basis.map(|b| Vector3::from(b).dot(&d))
}

/// Section IV-C's trial `trial` of `world`'s tool: an initial guess from the holster frame with
/// noise, the reflex servo under `model` with the tool's `reference`, then (when secure) the lift
/// out of the holster and the pull test.
///
/// With `guard`, the servo moves by the guarded policy (beyond the paper) instead of Eq. 3.
pub fn servo_trial(
    world: &HolsterWorld,
    cfg: &ReflexConfig,
    model: &ReflexModel,
    reference: &[f64],
    guard: Option<GuardParams>,
    run_seed: u64,
    trial: usize,
) -> Result<TrialRecord, ExperimentError> {
    servo_trial_watched(
        world,
        cfg,
        model,
        reference,
        guard,
        run_seed,
        trial,
        &mut |_, _, _| {},
    )
}

/// [`servo_trial`], showing `watch` each decision as it is made: the step recorded, the
/// reading it was made from and the simulation (to draw the grasp; a watcher must not change
/// it). The trial is the same as unwatched.
#[allow(clippy::too_many_arguments)]
pub fn servo_trial_watched(
    world: &HolsterWorld,
    cfg: &ReflexConfig,
    model: &ReflexModel,
    reference: &[f64],
    guard: Option<GuardParams>,
    run_seed: u64,
    trial: usize,
    watch: &mut dyn FnMut(&Step, &HandReading, &mut SimHand),
) -> Result<TrialRecord, ExperimentError> {
    let tool = world
        .scene
        .object()
        .map_or("", |o| o.name.as_str())
        .to_string();
    let mut rng = seed::stream(
        seed::sub_seed(run_seed, &format!("trial:{tool}")),
        trial as u64,
    );
    let mut n = || normal(&mut rng);
    let g = [
        n() * cfg.guess_sigma,
        n() * cfg.guess_sigma,
        n() * cfg.guess_sigma,
    ];
    let turn = n() * cfg.guess_rotation_sigma_deg.to_radians();
    let secure_pose = world.holster_guess();
    let mut palm = offset_pose(cfg, &secure_pose, g, turn);
    let srng = seed::stream(
        seed::sub_seed(run_seed, &format!("trial-sensors:{tool}")),
        trial as u64,
    );
    let mut sim = grasp_at(world, cfg, &palm, srng)?;
    let mut unstable = diverged(&sim, cfg.approach_time);
    let nj = sim.spec().joints.len();
    let na = sim.spec().tactile.len();
    let mut joints = vec![0.0; nj];
    let mut pressures = vec![0.0; na];
    let mut probs = vec![0.0; model.states.len()];
    let mut scratch = model.scratch();
    let mut reading = HandReading::for_spec(sim.spec());
    let mut steps = Vec::new();
    let mut outcome = Outcome::BudgetExceeded;
    let mut moves = 0;
    let mut guard = guard.map(Guard::new);
    while !unstable {
        sim.read(&mut reading).map_err(SimError::from)?;
        reflex_inputs(&reading, &mut joints, &mut pressures);
        let (mut state, secure, mut action) =
            model.decide_into(&joints, &pressures, reference, &mut scratch, &mut probs)?;
        if let (Some(g), false) = (guard.as_mut(), secure) {
            (state, action) = g.choose(model, &probs);
        }
        steps.push(Step {
            time: reading.time,
            joints: joints.clone(),
            pressures: pressures.clone(),
            probabilities: probs.clone(),
            state,
            secure,
            action,
        });
        if let Some(step) = steps.last() {
            watch(step, &reading, &mut sim);
        }
        if secure {
            outcome = Outcome::Secure;
            break;
        }
        // The guarded policy stays only when every pose within its leash has been tried.
        if moves >= model.params.step_budget || (guard.is_some() && action == Action::Stay) {
            break;
        }
        moves += 1;
        // Open, move the arm by the action, close again.
        let t0 = sim.time();
        command_positions(&mut sim, &world.open, cfg.open_time)?;
        let next = apply(cfg, &palm, action);
        move_wrist(&mut sim, &palm, &next, cfg.move_time);
        palm = next;
        command_positions(&mut sim, &world.closed, cfg.close_time)?;
        unstable = diverged(&sim, t0);
    }
    let final_offset = basis_offset(cfg, &secure_pose, &palm);
    let mut judged = Judged::default();
    if outcome == Outcome::Secure && !unstable {
        judged = lift_and_pull(world, cfg, &mut sim, &palm)?;
        unstable = judged.unstable;
    }
    let Judged {
        in_hand,
        manipulation,
        max_backdrive,
        ..
    } = judged;
    Ok(TrialRecord {
        tool,
        trial,
        outcome,
        moves,
        in_hand,
        manipulation,
        guess_offset: g,
        guess_turn_deg: turn.to_degrees(),
        final_offset,
        max_backdrive,
        unstable,
        steps,
    })
}
