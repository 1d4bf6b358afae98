//! Paper 000's experiment on a small budget: the result's schema, its fractions, and the same
//! numbers on a second run.
use tactus_experiments::reflex::{self, ReflexConfig, Variant};
use tactus_sim::{BuiltinHand, Catalog, HandModel};

/// The simulated Ability hand and the default catalog.
fn ability() -> (HandModel, Catalog) {
    (
        HandModel::builtin(BuiltinHand::Ability).unwrap(),
        Catalog::default_catalog().unwrap(),
    )
}

/// Paper 000's configuration on the drill alone, without multi-tool training.
fn drill_only() -> ReflexConfig {
    ReflexConfig {
        tools: vec!["drill".into()],
        multi_tools: vec![],
        ..ReflexConfig::default()
    }
}

fn small() -> ReflexConfig {
    ReflexConfig {
        placements: 3,
        readings: 2,
        tools: vec!["drill".into(), "screwdriver".into()],
        impractical: vec!["screwdriver".into()],
        multi_tools: vec!["drill".into(), "screwdriver".into()],
        ..ReflexConfig::default()
    }
}

#[test]
fn a_small_table_one_has_the_schema_and_repeats() {
    let (hand, catalog) = ability();
    let cfg = small();
    let run = reflex::run(&hand, &catalog, &cfg, &[Variant::Faithful], 2, 3).unwrap();
    let dir = tempfile::tempdir().unwrap();
    reflex::write(&run, dir.path()).unwrap();
    let text = std::fs::read_to_string(dir.path().join("reflex.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for tool in ["drill", "screwdriver"] {
        let t = &v["tools"][tool];
        assert_eq!(t["trials"], 2);
        for k in ["in_hand", "manipulation"] {
            let x = t[k].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&x), "{tool} {k} = {x}");
        }
    }
    for k in ["total", "practical_total"] {
        for m in ["in_hand", "manipulation"] {
            let x = v[k][m].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&x), "{k}.{m} = {x}");
        }
    }
    assert!(v["state_accuracy"].is_number());
    // Again, beside a variant that trains on the same collection: the faithful figures repeat.
    let f = Variant::Faithful;
    let again = reflex::run(&hand, &catalog, &cfg, &[f, Variant::Signed], 2, 3).unwrap();
    assert_eq!(
        again.result.variants["faithful"],
        run.result.variants["faithful"]
    );
    assert_eq!(again.records[&f], run.records[&f]);
    assert_eq!(again.models[&f], run.models[&f]);
    assert_eq!(again.placements[&Variant::Signed], run.placements[&f]);
}

/// Readings of a hand of `joints` joints and `arrays` tactile arrays whose first joint sits
/// `offset` (rad) from the reference, give or take the readings' noise: `placements`
/// placements of 10 readings.
fn readings_at(
    (joints, arrays): (usize, usize),
    state: tactus_grasp::reflex::State,
    offset: f64,
    placements: usize,
    rng: &mut impl rand::Rng,
) -> Vec<tactus_grasp::reflex::LabelledReading> {
    let reference = vec![0.5; joints];
    let mut out = Vec::new();
    for placement in 0..placements {
        let at = offset + 0.02 * (rng.random::<f64>() - 0.5);
        for _ in 0..10 {
            let mut joints = reference.clone();
            for q in joints.iter_mut() {
                *q += 0.003 * (rng.random::<f64>() - 0.5);
            }
            joints[0] += at;
            out.push(tactus_grasp::reflex::LabelledReading {
                tool: "drill".into(),
                state,
                placement,
                joints,
                pressure: vec![0.0; arrays],
                reference: reference.clone(),
            });
        }
    }
    out
}

#[test]
fn the_improved_variant_tells_a_signed_offset_and_leaves_out_a_state_without_data() {
    use rand::SeedableRng;
    use tactus_grasp::reflex::State;
    let (hand, catalog) = ability();
    let cfg = drill_only();
    let worlds = reflex::Worlds::new(&hand, &catalog, &cfg).unwrap();
    // "Too close" and "too far" lie as far from q* each way: |q - q*| cannot tell them apart,
    // q - q* can. No other state has readings (every placement of it left out).
    let spec = &worlds.get("drill").unwrap().scene.spec;
    let size = (spec.joints.len(), spec.tactile.len());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let mut data = reflex::Collected::default();
    for (s, o) in [
        (State::TooClose, 0.2),
        (State::TooFar, -0.2),
        (State::SecureGrasp, 0.0),
    ] {
        data.readings.extend(readings_at(size, s, o, 10, &mut rng));
    }
    let improved_cfg = Variant::Improved.training_config(&cfg).unwrap();
    let improved = reflex::fit_variant(Variant::Improved, &worlds, &improved_cfg, &data).unwrap();
    assert_eq!(
        improved.states,
        vec![State::TooFar, State::TooClose, State::SecureGrasp]
    );
    assert!(
        improved.validation_accuracy > 0.95,
        "{}",
        improved.validation_accuracy
    );
    // The faithful model with the same states left out: close and far read alike.
    let dropping = ReflexConfig {
        drop_unchecked: true,
        ..cfg.clone()
    };
    let faithful = reflex::fit_variant(Variant::Faithful, &worlds, &dropping, &data).unwrap();
    assert_eq!(faithful.states, improved.states);
    assert!(
        faithful.validation_accuracy < 0.8,
        "{}",
        faithful.validation_accuracy
    );
}

#[test]
fn the_drill_held_at_its_secure_grasp_holds_and_far_out_of_reach_does_not() {
    let (hand, catalog) = ability();
    let cfg = drill_only();
    let worlds = reflex::Worlds::new(&hand, &catalog, &cfg).unwrap();
    let tools = vec!["drill".to_string()];
    // 9 cm back along the approach the fingers close on air.
    let points = reflex::region(&worlds, &cfg, &tools, &[-0.09, 0.0], &[], 1).unwrap();
    let at = |k: usize, o: f64| {
        points
            .iter()
            .find(|p| p.offset[k] == o && (0..3).all(|i| i == k || p.offset[i] == 0.0))
            .unwrap()
            .judged
            .clone()
    };
    let held = at(0, 0.0);
    assert!(held.in_hand && held.manipulation, "{held:?}");
    let far = at(1, -0.09);
    assert!(!far.in_hand && !far.manipulation, "{far:?}");
    assert_eq!(points.len(), 6);
}

#[test]
fn a_training_seed_apart_from_the_trials_seed_moves_the_model_not_the_trials() {
    let (hand, catalog) = ability();
    let cfg = ReflexConfig {
        tools: vec!["drill".into()],
        impractical: vec![],
        ..small()
    };
    let own = reflex::run(&hand, &catalog, &cfg, &[Variant::Faithful], 2, 3).unwrap();
    let other = reflex::run(&hand, &catalog, &cfg, &[Variant::Faithful], 2, 4).unwrap();
    let crossed =
        reflex::run_seeded(&hand, &catalog, &cfg, &[Variant::Faithful], 2, 3, Some(4)).unwrap();
    let f = Variant::Faithful;
    assert_eq!(crossed.models[&f], other.models[&f]);
    assert_ne!(crossed.models[&f], own.models[&f]);
    assert_eq!(crossed.placements[&f], other.placements[&f]);
    let guesses = |r: &reflex::ReflexRun| -> Vec<[f64; 3]> {
        r.records[&f].iter().map(|t| t.guess_offset).collect()
    };
    assert_eq!(guesses(&crossed), guesses(&own));
    assert_ne!(guesses(&crossed), guesses(&other));
    assert_eq!(crossed.result.train_seed, Some(4));
}

#[test]
fn the_teachers_checks_keep_only_placements_in_their_state() {
    use tactus_grasp::reflex::State;
    let (hand, catalog) = ability();
    let cfg = ReflexConfig {
        placements: 2,
        readings: 1,
        state_checks: true,
        state_attempts: 4,
        min_fingers: 2,
        ..drill_only()
    };
    let worlds = reflex::Worlds::new(&hand, &catalog, &cfg).unwrap();
    let refs = reflex::references(&worlds, &cfg, 1).unwrap();
    let states = [State::NoContact, State::TooFar, State::SecureGrasp];
    let c = reflex::collect_tool(&worlds, &cfg, "drill", &states, &refs["drill"], 1, true).unwrap();
    assert_eq!(c.placements.len(), 6);
    assert_eq!(c.readings.len(), 6);
    for p in &c.placements {
        // A placement kept before the last draw passed its state's check.
        let passed = p.draws < cfg.state_attempts;
        match p.state {
            State::NoContact => assert_eq!(p.fingers_touching, 0, "{p:?}"),
            State::TooFar if passed => {
                assert!(p.fingers_touching >= 2 && p.held == Some(false), "{p:?}")
            }
            State::SecureGrasp if p.draws < cfg.secure_attempts => {
                assert_eq!(p.held, Some(true), "{p:?}")
            }
            _ => {}
        }
        assert!(p.held.is_some(), "judged: {p:?}");
    }
    // Dropping the placements that never passed leaves their readings out, nothing else.
    let strict = ReflexConfig {
        drop_unchecked: true,
        ..cfg.clone()
    };
    let d =
        reflex::collect_tool(&worlds, &strict, "drill", &states, &refs["drill"], 1, true).unwrap();
    let kept = d.placements.iter().filter(|p| !p.dropped).count();
    assert_eq!(d.readings.len(), kept * strict.readings);
    for (a, b) in d.placements.iter().zip(&c.placements) {
        assert_eq!(a.draws, b.draws);
        if a.dropped {
            assert_eq!(a.draws, strict.state_attempts, "{a:?}");
        }
    }
    // Unchecked, the same streams give the first draws: too far placements 4 to 6.5 cm back
    // whose fingers mostly close on air.
    let plain = ReflexConfig {
        state_checks: false,
        ..cfg.clone()
    };
    let u =
        reflex::collect_tool(&worlds, &plain, "drill", &states, &refs["drill"], 1, false).unwrap();
    assert!(
        u.placements
            .iter()
            .all(|p| p.draws == 1 || p.state == State::SecureGrasp)
    );
    assert!(
        u.placements
            .iter()
            .all(|p| p.held.is_none() || p.state == State::SecureGrasp)
    );
}

#[test]
fn a_pooled_reference_is_the_mean_of_grasps_around_the_secure_pose() {
    let (hand, catalog) = ability();
    let one = drill_only();
    let worlds = reflex::Worlds::new(&hand, &catalog, &one).unwrap();
    let w = worlds.get("drill").unwrap();
    let q1 = reflex::trial::reference_configuration(w, &one, 1).unwrap();
    let near = ReflexConfig {
        reference_grasps: 3,
        reference_jitter: 1e-4,
        ..one.clone()
    };
    let q_near = reflex::trial::reference_configuration(w, &near, 1).unwrap();
    let spread = ReflexConfig {
        reference_grasps: 3,
        reference_jitter: 0.03,
        ..one.clone()
    };
    let q_spread = reflex::trial::reference_configuration(w, &spread, 1).unwrap();
    let gap = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    // Three grasps at the same pose differ only by the readings' noise (0.003 rad).
    assert!(gap(&q1, &q_near) < 0.01, "{q1:?} {q_near:?}");
    assert!(gap(&q1, &q_spread) > 0.01, "{q1:?} {q_spread:?}");
}

#[test]
fn with_a_press_force_too_close_is_where_the_palm_presses_the_handle() {
    use tactus_grasp::reflex::State;
    let (hand, catalog) = ability();
    let cfg = ReflexConfig {
        placements: 2,
        readings: 1,
        press_force: Some(100.0),
        ..drill_only()
    };
    let worlds = reflex::Worlds::new(&hand, &catalog, &cfg).unwrap();
    let refs = reflex::references(&worlds, &cfg, 1).unwrap();
    let states = [State::TooClose, State::SecureGrasp];
    let c =
        reflex::collect_tool(&worlds, &cfg, "drill", &states, &refs["drill"], 1, false).unwrap();
    assert_eq!(c.placements.len(), 4);
    for p in &c.placements {
        let push = p.wrist_push.unwrap();
        match p.state {
            // Pushed 4 to 6.5 cm into the handle, the palm stops at it: the arm presses, and
            // whether the grasp holds is not asked.
            State::TooClose if p.draws < cfg.state_attempts => {
                assert!(push > 100.0 && p.held.is_none(), "{p:?}")
            }
            _ if p.draws < cfg.secure_attempts => {
                assert!(push <= 100.0 && p.held == Some(true), "{p:?}")
            }
            _ => {}
        }
    }
    assert!(
        c.placements
            .iter()
            .any(|p| p.state == State::TooClose && p.draws < cfg.state_attempts)
    );
    // Without the rule the same first draws are judged and redrawn when they hold.
    let plain = ReflexConfig {
        press_force: None,
        ..cfg.clone()
    };
    let u =
        reflex::collect_tool(&worlds, &plain, "drill", &states, &refs["drill"], 1, false).unwrap();
    assert!(
        u.placements
            .iter()
            .any(|p| p.state == State::TooClose && p.draws > 1)
    );
    // A welded wrist has no force to read: a typed error.
    let welded = ReflexConfig {
        holster: tactus_sim::holster::HolsterParams {
            wrist: None,
            ..cfg.holster.clone()
        },
        ..cfg.clone()
    };
    let w = reflex::Worlds::new(&hand, &catalog, &welded).unwrap();
    assert!(reflex::collect_tool(&w, &welded, "drill", &states, &refs["drill"], 1, false).is_err());
}
