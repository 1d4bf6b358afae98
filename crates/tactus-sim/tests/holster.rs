//! The Ability hand and paper 000's holster: the hand file checks, the secure grasp of the
//! drill lifts it out of its holster, and the fingers give way only above their stall torque.
use tactus_core::{Hand, HandReading};
use tactus_sim::holster::{
    HolsterParams, HolsterWorld, PullOutcome, command_positions, move_wrist, pull_test,
};
use tactus_sim::{BuiltinHand, Catalog, HandModel, SimHand};

/// The Ability hand's holster world of `tool`, or the error that refuses it.
fn try_world(tool: &str) -> Result<HolsterWorld, tactus_sim::SimError> {
    let catalog = Catalog::default_catalog().unwrap();
    HolsterWorld::new(
        HandModel::builtin(BuiltinHand::Ability).unwrap(),
        catalog.get(tool).unwrap().clone(),
        Default::default(),
        &HolsterParams::default(),
    )
}

fn world(tool: &str) -> HolsterWorld {
    try_world(tool).unwrap()
}

/// Grasps at the holster's secure pose and lifts 12 cm.
fn grasp_and_lift(w: &HolsterWorld) -> SimHand {
    let palm = w.holster_guess();
    let mut sim = w.start(&palm).unwrap();
    command_positions(&mut sim, &w.closed, 0.5).unwrap();
    let up = tactus_core::Pose::new(
        palm.position() + nalgebra::Vector3::new(0.0, 0.0, 0.12),
        palm.orientation(),
    );
    move_wrist(&mut sim, &palm, &up, 0.6);
    sim.step_for(0.5);
    sim.check_stable().unwrap();
    sim
}

#[test]
fn the_ability_hand_file_checks() {
    let c = tactus_sim::hand_check::check_hand(&BuiltinHand::Ability.path()).unwrap();
    assert_eq!(c.joint_positions.len(), 6);
    assert_eq!(c.hand.pads.len(), 5);
    assert!(c.hand.pads.iter().all(|p| p.cells() == 6));
}

#[test]
fn the_secure_grasp_lifts_the_drill_out_of_its_holster() {
    let w = world("drill");
    let sim = grasp_and_lift(&w);
    let rose = sim.object_pose().unwrap().position().z - w.tool_pose.position().z;
    assert!(rose > 0.1, "the drill rose {rose} m");
}

#[test]
fn joint_readings_are_quantised_and_noisy_like_the_hands() {
    let w = world("drill");
    let mut sim = w.start(&w.holster_guess()).unwrap();
    command_positions(&mut sim, &w.closed, 0.3).unwrap();
    let mut a = HandReading::for_spec(sim.spec());
    let mut b = HandReading::for_spec(sim.spec());
    sim.read(&mut a).unwrap();
    sim.read(&mut b).unwrap();
    assert_ne!(a.joints.position, b.joints.position, "no reading noise");
    let res = 7.99e-5;
    for q in &a.joints.position {
        let k = q / res;
        assert!((k - k.round()).abs() < 1e-6, "{q} is not a whole count");
    }
}

/// A fresh grasp of the tool lifted out of its holster, then pulled with `force` (N) along
/// each world axis both ways (0.4 s each, 2 cm counts as out).
fn lift_and_pull(w: &HolsterWorld, force: f64) -> PullOutcome {
    let dirs = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ];
    let closing = [0, 1, 2, 3, 4];
    let mut sim = grasp_and_lift(w);
    pull_test(
        &mut sim,
        &w.seed.point,
        force,
        &dirs,
        0.4,
        0.2,
        0.02,
        &closing,
    )
    .unwrap()
}

#[test]
fn fingers_hold_a_light_pull_and_give_way_above_their_torque() {
    let w = world("drill");
    let light = lift_and_pull(&w, 5.0);
    assert!(light.held, "{light:?}");
    let heavy = lift_and_pull(&w, 400.0);
    assert!(!heavy.held, "{heavy:?}");
    assert!(
        heavy.max_backdrive > light.max_backdrive,
        "{heavy:?} {light:?}"
    );
}

#[test]
fn a_tool_without_a_holster_is_refused_by_name() {
    let e = try_world("mug").unwrap_err().to_string();
    assert!(e.contains("mug") && e.contains("holster"), "{e}");
}
