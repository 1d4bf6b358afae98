//! Faults injected into the simulated ReFlex during a pick-and-place the improved controller
//! otherwise completes (trial 1 of `tactus control table --seed 3` on the crisps can): the
//! monitor names each, and the controller goes to the safe state of the phase.
use tactus_experiments::control::trial::{InjectAt, Injection, run_faulty_trial};
use tactus_experiments::control::{self, ControllerKind, PickPlaceConfig, ScriptStage, TrialSetup};
use tactus_grasp::controller::{FaultClass, Phase, SafeResponse};
use tactus_sim::Catalog;
use tactus_sim::faults::FaultKind;

fn trial(
    kind: FaultKind,
    at: InjectAt,
    monitor: bool,
) -> Result<control::TrialMetrics, tactus_experiments::ExperimentError> {
    let catalog = Catalog::default_catalog().unwrap();
    let cfg = PickPlaceConfig::default();
    let world = control::world(&catalog, &cfg, "pringles_can").unwrap();
    let seed = tactus_core::seed::sub_seed(3, "pringles_can");
    let setup = TrialSetup::draw(&cfg, &world.object, seed, 1);
    let mut c = ControllerKind::Improved.config(cfg.sensor_rate_hz);
    c.monitor.enabled = monitor;
    let injection = Injection {
        kind,
        at,
        after: 0.3,
    };
    run_faulty_trial(&world, &cfg, &c, "improved", &setup, None, Some(injection))
}

#[test]
fn a_fault_while_holding_keeps_the_grip_and_stops_the_arm() {
    let m = trial(FaultKind::Nan { pad: 2 }, InjectAt::LiftHold, true).unwrap();
    let f = m.fault.expect("the NaN was reported");
    let started = m.fault_started.expect("the fault began");
    assert_eq!(f.class, FaultClass::Nan, "{m:?}");
    assert_eq!(f.response, SafeResponse::HoldStopArm, "{m:?}");
    assert_eq!(f.phase, Phase::LiftHold);
    // Within two sensor cycles of the fault (the driver's latency is one).
    assert!(
        f.time >= started && f.time - started <= 2.0 / 20.0 + 1e-9,
        "{m:?}"
    );
    // The arm stopped with the can still in the hand: not dropped, not crushed, not placed.
    assert!(
        m.lost_during.is_none() && !m.crushed && !m.on_platform,
        "{m:?}"
    );
    assert_eq!(m.final_phase, Phase::LiftHold, "{m:?}");
}

#[test]
fn a_fault_while_closing_opens_the_hand_and_a_fault_while_placing_sets_down() {
    let m = trial(
        FaultKind::Dead { pad: 1, cell: None },
        InjectAt::Close,
        true,
    )
    .unwrap();
    let f = m.fault.expect("the dead finger was reported");
    assert_eq!(f.class, FaultClass::Dead, "{m:?}");
    assert_eq!(f.response, SafeResponse::Open, "{m:?}");
    assert!(!m.picked && !m.crushed, "{m:?}");
    assert!(matches!(m.final_phase, Phase::Open | Phase::Done), "{m:?}");

    let m = trial(FaultKind::Stale, InjectAt::Replace, true).unwrap();
    let f = m.fault.expect("the stale frames were reported");
    assert_eq!(f.class, FaultClass::Stale, "{m:?}");
    assert_eq!(f.response, SafeResponse::SetDown, "{m:?}");
    // Set down where the arm planned, then let go on the arm's word: on the platform, upright.
    assert!(m.picked && !m.dropped && !m.crushed, "{m:?}");
    assert!(m.on_platform && m.upright, "{m:?}");
}

#[test]
fn without_the_monitor_a_nan_is_an_error_not_a_number_in_the_law() {
    let e = trial(FaultKind::Nan { pad: 2 }, InjectAt::LiftHold, false).unwrap_err();
    assert!(e.to_string().contains("tactile pad 2"), "{e}");
}

/// A finger whose motor loses power as the arm lifts leaves a grip that may not hold: the
/// controller keeps what it has and asks the arm to set the can back down where it picked it,
/// and the arm goes back and lowers it. On this trial the two fingers left hold the can until it
/// stands on the table again: the ground truth calls that a set-down, slow and still in the
/// hand, not a fall.
#[test]
fn a_finger_lost_while_lifting_asks_the_arm_to_set_the_object_down() {
    let m = trial(
        FaultKind::MotorPowerLoss { actuator: 0 },
        InjectAt::LiftHold,
        true,
    )
    .unwrap();
    let f = m.fault.expect("the motor was reported");
    assert_eq!(f.class, FaultClass::MotorPower, "{m:?}");
    assert_eq!(f.response, SafeResponse::SetDown, "{m:?}");
    assert_eq!(f.phase, Phase::LiftHold);
    let l = m.landing.expect("back on a support");
    assert!(!l.on_platform && l.during == ScriptStage::Lowering, "{m:?}");
    assert!(
        l.set_down && l.hand_parts > 0 && l.speed < 0.05,
        "set down from the hand: {m:?}"
    );
    assert_eq!(m.fell_during, None, "{m:?}");
    assert!(m.upright && !m.crushed && !m.on_platform, "{m:?}");
}

/// Trial `index` of the crisps can, seed 1, with `c`: a cell at full scale in half the samples
/// from 0.2 s into the grasp (the fault table's spikes while closing).
fn spikes_while_closing(
    index: u64,
    c: &tactus_grasp::controller::ControllerConfig,
) -> control::TrialMetrics {
    let catalog = Catalog::default_catalog().unwrap();
    let cfg = PickPlaceConfig::default();
    let world = control::world(&catalog, &cfg, "pringles_can").unwrap();
    let seed = tactus_core::seed::sub_seed(1, "pringles_can");
    let setup = TrialSetup::draw(&cfg, &world.object, seed, index);
    let injection = Injection {
        kind: FaultKind::Spikes {
            probability: 0.5,
            counts: 255.0,
        },
        at: InjectAt::Close,
        after: 0.2,
    };
    run_faulty_trial(&world, &cfg, c, "variant", &setup, None, Some(injection)).unwrap()
}

/// Spikes while the fingers close (half the samples put a cell at full scale) read as a
/// contact before the fingers reach the can. A Load that settles on a stalled finger
/// (`stall_gap_rad`) must not take a finger still closing freely, and lagging its command,
/// for a stalled one: with the stillness check (`stall_still_rad`) trial 7 of seed 1 places
/// the can; counting every lagging finger as stalled (the check off), Load ends with the
/// fingers still closing on air and the grip that follows loses the can in the carry.
#[test]
fn spikes_while_closing_do_not_end_load_on_fingers_still_in_the_air() {
    let text = include_str!("../../../configs/variants/stall_settle.toml");
    let stall = tactus_grasp::controller::ControllerConfig::from_toml(text).unwrap();
    let m = spikes_while_closing(7, &stall);
    let f = m.fault.expect("the spikes were reported");
    assert_eq!(f.class, FaultClass::Spikes, "{m:?}");
    assert!(m.picked && !m.dropped && m.on_platform, "{m:?}");
    let mut unchecked = stall.clone();
    unchecked.variant.stall_still_rad = 1e9;
    let m = spikes_while_closing(7, &unchecked);
    assert!(m.dropped, "{m:?}");
}

/// Spikes while closing stop the firm regulated grip's fingers on false contacts in the air,
/// and its bounded step would take them to the can only after the lift has begun: with
/// `recheck_contacts_on_spikes` the report sends every finger closing again from where it is
/// (trial 4 of seed 1: the can placed); without it the lift leaves the can on the table.
#[test]
fn spikes_while_closing_send_the_firm_grip_back_to_find_its_contacts() {
    let text = include_str!("../../../configs/variants/regulated_firm.toml");
    let firm = tactus_grasp::controller::ControllerConfig::from_toml(text).unwrap();
    assert!(firm.monitor.recheck_contacts_on_spikes);
    let m = spikes_while_closing(4, &firm);
    assert_eq!(m.fault.map(|f| f.class), Some(FaultClass::Spikes), "{m:?}");
    assert!(m.picked && !m.dropped && m.on_platform, "{m:?}");
    let mut without = firm.clone();
    without.monitor.recheck_contacts_on_spikes = false;
    let m = spikes_while_closing(4, &without);
    assert!(!m.picked, "{m:?}");
}
