//! Physics and tactile sanity of the simulated world: what a user would check first.
use std::sync::Arc;

use nalgebra::Vector3;
use tactus_core::{Hand, HandReading, TrialId, Verdict};
use tactus_sim::trial::{TrialConfig, TrialSpec, edge_specs, run_trial};
use tactus_sim::{Catalog, HandModel, Scene, Sensors, SimHand};

fn setup(object: &str) -> (SimHand, HandModel, tactus_sim::ObjectSpec, TrialConfig) {
    let catalog = Catalog::default_catalog().unwrap();
    let spec = catalog.get(object).unwrap().clone();
    let hand = HandModel::resolve("sdh").expect("the built-in SDH");
    let config = TrialConfig::default();
    let scene = Scene::new(hand.clone(), Some(spec.clone()), config.world()).unwrap();
    let mut sim = SimHand::new(Arc::new(scene));
    // Ideal newtons: these tests check the pad model against MuJoCo's contact forces (the
    // sensor model on top of it is tested in tests/sensors.rs).
    sim.set_sensors(Sensors::Ideal);
    (sim, hand, spec, config)
}

/// The box-edge grasps of paper 001 IV-B: index 0 is the middle of the top face, the last one
/// the extremity.
fn edge(
    hand: &HandModel,
    object: &tactus_sim::ObjectSpec,
    n: usize,
    extent: f64,
) -> Vec<TrialSpec> {
    edge_specs(5, hand, object, Vector3::y(), extent, n).unwrap()
}

/// MuJoCo resets the state without failing when the physics diverges; the hand must notice.
#[test]
fn a_diverged_state_that_mujoco_reset_is_reported_unstable() {
    for which in ["velocity", "acceleration"] {
        let (mut sim, ..) = setup("detergent_bottle");
        sim.step_for(0.1);
        sim.check_stable().unwrap();
        let before = sim.data().time();
        match which {
            // A velocity beyond MuJoCo's limit (1e10) is caught before the step.
            "velocity" => sim.data_mut().qvel_mut()[0] = 1e12,
            // A force no integrator survives makes the acceleration bad.
            _ => sim.data_mut().qfrc_applied_mut()[0] = 1e300,
        }
        sim.step();
        let e = sim.check_stable().unwrap_err().to_string();
        assert!(e.contains("reset"), "{which}: {e}");
        assert!(
            sim.data().time() < before,
            "{which}: MuJoCo reset the clock too"
        );
    }
}

#[test]
fn an_object_rests_on_the_table() {
    let (mut sim, _, spec, _) = setup("detergent_bottle");
    let rest = spec.resting_pose(nalgebra::UnitQuaternion::identity(), 0.05, -0.02, 0.0);
    sim.set_object_pose(&rest).unwrap();
    sim.step_for(1.0);
    sim.check_stable().unwrap();
    let after = sim.object_pose().unwrap();
    assert!(
        after.translation_distance(&rest) < 0.002,
        "moved {:?}",
        after.position() - rest.position()
    );
    assert!(after.rotation_distance(&rest) < 0.01);
    // Resting, not sinking: the base is on the table top.
    assert!(
        after.position().z.abs() < 0.002,
        "base at z = {}",
        after.position().z
    );
}

#[test]
fn a_centred_grasp_on_the_box_holds_and_one_at_its_extremity_rotates() {
    let (mut sim, hand, spec, config) = setup("box");
    let specs = edge(&hand, &spec, 12, 0.12);
    let run = |sim: &mut SimHand, s: &TrialSpec| {
        let mut rng = s.id.rng();
        run_trial(sim, s, &config, &mut rng).unwrap()
    };
    let middle = run(&mut sim, &specs[0]);
    assert_eq!(
        middle.outcome.verdict,
        Verdict::Held,
        "{:?}",
        middle.outcome
    );
    assert!(middle.outcome.rotation.to_degrees() < 2.0);
    let extremity = run(&mut sim, &specs[11]);
    assert!(!extremity.outcome.is_stable(), "{:?}", extremity.outcome);
    assert!(
        extremity.outcome.rotation.to_degrees() > config.rotation_threshold_deg,
        "paper 001 Fig. 7: the extremity grasp rotates the box ({:?})",
        extremity.outcome
    );
}

/// Index of the distal pads of fingers 1 and 3, the two-finger grasp's contacts.
const DISTAL: [usize; 2] = [1, 5];

#[test]
fn a_flat_contact_lights_a_patch_and_the_centre_of_pressure_follows_the_contact() {
    let (mut sim, hand, spec, config) = setup("box");
    // The last grasp puts the middle of the pads 1 cm past the box's end (half-length 0.13 m).
    let specs = edge(&hand, &spec, 12, 0.14);
    let percept = |sim: &mut SimHand, s: &TrialSpec| {
        let mut rng = s.id.rng();
        run_trial(sim, s, &config, &mut rng).unwrap().tactile
    };
    // Middle of the top face: the box's flat side covers the distal pads.
    let full = percept(&mut sim, &specs[0]);
    for k in DISTAL {
        let pad = &full.arrays[k];
        assert!(pad.total() > 5.0, "pad {k} carries {} N", pad.total());
        assert!(
            pad.active_cells(0.01) >= 20,
            "a flat face lights a patch, not a few corners: {} cells",
            pad.active_cells(0.01)
        );
    }
    // Past the extremity the box's end crosses the pads: the columns beyond the end go dark
    // and the centre of pressure moves towards the part still on the box.
    let end = percept(&mut sim, &specs[11]);
    let loaded = |a: &tactus_core::TactileArray| {
        (0..a.width())
            .filter(|&i| (0..a.length()).any(|j| a.get(i, j) > 0.01))
            .collect::<Vec<_>>()
    };
    for k in DISTAL {
        let (full_cols, end_cols) = (loaded(&full.arrays[k]), loaded(&end.arrays[k]));
        assert_eq!(full_cols.len(), 6, "pad {k}: {full_cols:?}");
        assert!(
            end_cols.len() < 6,
            "pad {k}: the box's end leaves {end_cols:?} pressed"
        );
        let (i0, _) = full.arrays[k].centre_of_pressure().unwrap();
        let (i1, _) = end.arrays[k].centre_of_pressure().unwrap();
        let mean_pressed = end_cols.iter().sum::<usize>() as f64 / end_cols.len() as f64;
        assert!(
            (i1 - i0) * (mean_pressed - 2.5) > 0.0,
            "pad {k}: centre of pressure column {i0} -> {i1}, pressed columns {end_cols:?}"
        );
    }
    // Grasping 2 cm higher puts the box's top edge across the pads (fingers point down, rows
    // count from the finger's base): the base rows go dark, the centre of pressure moves
    // towards the tip.
    let mut higher = specs[0].clone();
    let p = higher.palm_in_object;
    higher.palm_in_object =
        tactus_core::Pose::new(p.position() + Vector3::z() * 0.02, p.orientation());
    higher.id = TrialId {
        seed: 5,
        index: 100,
    };
    let shallow = percept(&mut sim, &higher);
    for k in DISTAL {
        let (_, j0) = full.arrays[k].centre_of_pressure().unwrap();
        let (_, j1) = shallow.arrays[k].centre_of_pressure().unwrap();
        assert!(
            j1 - j0 > 0.5,
            "pad {k}: centre of pressure row {j0} -> {j1}"
        );
    }
}

#[test]
fn the_hand_trait_reads_and_refuses_bad_commands() {
    let (mut sim, _, _, _) = setup("mug");
    let spec = sim.spec().clone();
    assert_eq!(spec.joints.len(), 7);
    assert_eq!(
        spec.tactile.iter().map(|t| t.cells()).sum::<usize>(),
        3 * (84 + 78)
    );
    let mut reading = HandReading::for_spec(&spec);
    sim.read(&mut reading).unwrap();
    assert!(reading.tactile.arrays.iter().all(|a| a.total() == 0.0));
    let mut command = tactus_core::HandCommand::for_spec(&spec);
    command.set(1, tactus_core::CommandMode::Position, f64::NAN);
    assert!(sim.command(&command).is_err());
    let short = tactus_core::HandCommand {
        torque_limit: vec![],
        mode: vec![],
        value: vec![],
    };
    assert!(sim.command(&short).is_err());
    // A position command moves the joint there (and out-of-range targets are clamped).
    command.set(1, tactus_core::CommandMode::Position, 0.6);
    command.set(5, tactus_core::CommandMode::Position, 9.0);
    sim.command(&command).unwrap();
    sim.step_for(1.0);
    sim.read(&mut reading).unwrap();
    assert!(
        (reading.joints.position[1] - 0.6).abs() < 0.02,
        "{:?}",
        reading.joints.position
    );
    assert!((reading.joints.position[5] - std::f64::consts::FRAC_PI_2).abs() < 0.05);
}
