//! The ground truth of a landing: an object the hand lowers onto the table and lets go of there
//! is set down; one it lets go of above the table is dropped.
use std::sync::Arc;

use nalgebra::{UnitQuaternion, Vector3};
use tactus_core::{CommandMode, Hand, HandCommand, Pose};
use tactus_sim::{
    Catalog, HandModel, HeldObjectMonitor, MonitorLimits, Scene, SimHand, Support, SurfaceId,
};

const LIMITS: MonitorLimits = MonitorLimits {
    drop_distance: 0.04,
    impact_window: 0.5,
    crush_steps: 5,
    set_down_speed: 0.2,
    set_down_contacts: 2,
    upright_rad: 0.26,
    clearance: 0.01,
};

fn palm_down(z: f64) -> Pose {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    Pose::new(Vector3::new(0.0, 0.0, z), down)
}

/// A ReFlex TakkTile 2 over a crisps can on the table, its three fingers wound onto the can
/// until their servos stall; returns the hand, the monitor (carry started) and the palm height.
fn grasped_can() -> (SimHand, HeldObjectMonitor<&'static str>, f64) {
    let catalog = Catalog::default_catalog().unwrap();
    let can = catalog.get("pringles_can").unwrap().clone();
    let z = (can.size().z + 0.024).max(0.145);
    let scene = Scene::new(
        HandModel::resolve("reflex2").unwrap(),
        Some(can.clone()),
        Default::default(),
    )
    .unwrap();
    let mut sim = SimHand::new(Arc::new(scene));
    sim.set_object_pose(&can.resting_pose(UnitQuaternion::identity(), 0.0, 0.0, 0.0))
        .unwrap();
    sim.teleport_wrist(&palm_down(z));
    sim.step_for(0.3);
    let mut monitor = HeldObjectMonitor::new(&sim, SurfaceId::Table, LIMITS, "grasp").unwrap();
    let mut c = HandCommand::for_spec(sim.spec());
    for i in 0..3 {
        c.set(i, CommandMode::Velocity, 1.0);
    }
    c.set(3, CommandMode::Position, 0.0);
    sim.command(&c).unwrap();
    run(&mut sim, &mut monitor, 2.0, z, z, false);
    monitor.start_carry(&sim);
    (sim, monitor, z)
}

/// Moves the wrist from height `from` to `to` over `time` seconds, then holds it, sampling
/// the monitor at every step.
fn run(
    sim: &mut SimHand,
    monitor: &mut HeldObjectMonitor<&'static str>,
    time: f64,
    from: f64,
    to: f64,
    released: bool,
) {
    let steps = (time / sim.scene().options.timestep).round() as usize;
    for k in 0..steps {
        let s = ((k + 1) as f64 / steps as f64).min(1.0);
        sim.set_wrist_target(&palm_down(from + (to - from) * s));
        sim.step();
        monitor.sample(sim, released).unwrap();
    }
}

fn open(sim: &mut SimHand) {
    let mut c = HandCommand::for_spec(sim.spec());
    for i in 0..4 {
        c.set(i, CommandMode::Position, 0.0);
    }
    sim.command(&c).unwrap();
}

#[test]
fn a_held_object_lowered_onto_the_table_is_set_down() {
    let (mut sim, mut m, z) = grasped_can();
    m.set_stage("lift");
    run(&mut sim, &mut m, 1.0, z, z + 0.05, false);
    m.judge_lift(&sim, 0.03);
    assert!(
        m.picked() && m.landing().is_none(),
        "lifted clear of the table"
    );
    m.set_stage("lower");
    // Back down to where it was picked and a few millimetres on, as an arm sets down.
    run(&mut sim, &mut m, 1.5, z + 0.05, z - 0.005, false);
    m.set_stage("release");
    open(&mut sim);
    run(&mut sim, &mut m, 1.0, z - 0.005, z - 0.005, true);
    run(&mut sim, &mut m, 0.6, z - 0.005, z + 0.1, true);
    run(&mut sim, &mut m, 0.5, z + 0.1, z + 0.1, true);
    m.finish(&sim).unwrap();
    let l = m.landing().expect("the can met the table again");
    assert_eq!((l.support, l.stage), (Support::Table, "lower"));
    assert!(l.held && l.hand_parts >= 2 && l.speed < 0.2, "{l:?}");
    assert!(l.set_down, "{l:?}");
    assert_eq!(m.fell(), None);
}

#[test]
fn an_object_released_above_the_table_is_dropped() {
    let (mut sim, mut m, z) = grasped_can();
    m.set_stage("lift");
    run(&mut sim, &mut m, 1.0, z, z + 0.05, false);
    m.set_stage("open");
    open(&mut sim);
    run(&mut sim, &mut m, 1.5, z + 0.05, z + 0.05, false);
    m.finish(&sim).unwrap();
    let l = m.landing().expect("the can fell onto the table");
    assert_eq!(l.support, Support::Table);
    assert!(!l.held && !l.set_down, "{l:?}");
    assert_eq!(m.fell(), Some("open"));
}
