//! Paper 003's pick-and-place scenario end to end: a trial runs the controller through the
//! `Hand` trait on the simulated ReFlex, records, replays, and the table is the same on one or
//! two threads.
use tactus_experiments::control::{self, ControllerKind, PickPlaceConfig, TrialSetup, summaries};
use tactus_experiments::progress::Silent;
use tactus_grasp::controller::{EventKind, Phase};
use tactus_grasp::recording::Recording;
use tactus_grasp::replay::{ReplayRequest, replay};
use tactus_sim::Catalog;

#[test]
fn a_trial_runs_the_controller_through_every_phase_and_records_it() {
    let catalog = Catalog::default_catalog().unwrap();
    let cfg = PickPlaceConfig::default();
    let world = control::world(&catalog, &cfg, "water_bottle").unwrap();
    // Trial 3 of `tactus control table --seed 2`: the 0.52 kg bottle of the thesis's
    // experiment A.
    let seed = tactus_core::seed::sub_seed(2, "water_bottle");
    let setup = TrialSetup::draw(&cfg, &world.object, seed, 3);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let c = ControllerKind::Improved.config(cfg.sensor_rate_hz);
    let m = control::run_trial(&world, &cfg, &c, "improved", &setup, Some(&path)).unwrap();
    assert!(m.failure.is_none(), "{m:?}");
    assert_eq!(m.final_phase, Phase::Done, "{m:?}");
    // Picked, carried through the knock and the pull without losing it, placed on the platform
    // after a touch-down the controller found itself, and left standing.
    assert!(m.picked && !m.dropped && m.lost_during.is_none(), "{m:?}");
    assert!(m.touch_down_detected() && !m.released_early, "{m:?}");
    assert!(m.on_platform && m.upright && !m.crushed, "{m:?}");
    assert!(m.success(), "{m:?}");
    let rec = Recording::open(&path).unwrap();
    // The hand's 20 Hz: one control cycle a period, each with the newest frame, taken on the
    // 50 ms grid; the driver delivers late and loses one frame in a hundred, so a few cycles
    // see no new frame (a gap of 0) and a few a gap of two periods or more.
    assert!(rec.cycles.len() > 60, "{} cycles", rec.cycles.len());
    let gaps: Vec<f64> = rec
        .cycles
        .windows(2)
        .map(|w| (w[1].time - w[0].time) / 0.05)
        .collect();
    assert!(
        gaps.iter()
            .all(|g| *g > -1e-6 && (g - g.round()).abs() < 1e-6),
        "{gaps:?}"
    );
    let single = gaps.iter().filter(|g| g.round() == 1.0).count();
    assert!(single as f64 >= 0.9 * gaps.len() as f64, "{gaps:?}");
    assert!(rec.cycles.iter().all(|c| c.pressure_raw[0].len() == 14));
    assert!(rec.cycles.iter().all(|c| c.accel.is_some()));
    let contacts = rec
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::Contact { .. }))
        .count();
    assert_eq!(
        contacts, 3,
        "every finger touched the bottle: {:?}",
        rec.events
    );
    let phases: Vec<Phase> = rec
        .events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::Transition { to, .. } => Some(to),
            _ => None,
        })
        .collect();
    assert_eq!(phases.first(), Some(&Phase::Load), "{phases:?}");
    assert_eq!(phases.last(), Some(&Phase::Done), "{phases:?}");
    // Replays of the recording: the thesis's 10 Hz low-pass is refused at 20 Hz, naming the
    // Nyquist limit; 9 Hz works.
    let bad = ReplayRequest {
        lowpass_hz: vec![1.0, 5.0, 10.0],
        ..ReplayRequest::default()
    };
    let e = replay(&rec, &bad).unwrap_err();
    assert!(e.to_string().contains("Nyquist"), "{e}");
    let ok = ReplayRequest {
        lowpass_hz: vec![1.0, 5.0, 9.0],
        highpass_hz: vec![5.0, 10.0, 15.0, 25.0],
        rate_hz: Some(100.0),
        finger: 0,
    };
    let r = replay(&rec, &ok).unwrap();
    assert_eq!((r.lowpass.len(), r.highpass.len()), (3, 4));
    assert_eq!(r.time.len(), r.pressure[0].len());
}

#[test]
fn the_table_is_the_same_on_one_or_two_threads() {
    let catalog = Catalog::default_catalog().unwrap();
    let cfg = PickPlaceConfig::default();
    let controllers = control::both_controllers(cfg.sensor_rate_hz);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                control::Batch {
                    catalog: &catalog,
                    cfg: &cfg,
                    objects: &["paper_cup"],
                    controllers: &controllers,
                    trials: 2,
                    seed: 11,
                    shard: None,
                }
                .run(&Silent)
                .unwrap()
            })
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one.len(), 4);
    assert_eq!(one, two);
    // Trials are ordered (object, controller, index) and the same draws go to both controllers.
    assert_eq!(one[0].setup, one[2].setup);
    assert_eq!(one[0].controller, "faithful");
    assert_eq!(one[2].controller, "improved");
    let rows = summaries(&one);
    assert_eq!(rows.len(), 2);
    assert_eq!(rows.iter().map(|r| r.trials).sum::<usize>(), 4);
}

/// The improved controller's reason to exist, on the table's own seeded trials (seed 1, the
/// first four pringles cans): the faithful controller, gripping at its contact pressure, loses
/// the can during the lift or the carry every time; the improved one carries and places most of
/// them, reporting the touch-down of every can it brings down in its grip.
/// Every lost object says where it was lost, every trial where its peak force was pressed.
#[test]
fn the_improved_controller_places_the_can_the_faithful_one_drops() {
    let catalog = Catalog::default_catalog().unwrap();
    let cfg = PickPlaceConfig::default();
    let results = control::Batch {
        catalog: &catalog,
        cfg: &cfg,
        objects: &["pringles_can"],
        controllers: &control::both_controllers(cfg.sensor_rate_hz),
        trials: 16,
        seed: 1,
        shard: None,
    }
    .run(&Silent)
    .unwrap();
    let (faithful, improved) = results.split_at(16);
    use control::ScriptStage;
    for m in &results {
        assert!(m.failure.is_none(), "{m:?}");
        // The peak force is pressed while the hand holds the object, never after the script.
        assert_ne!(m.peak_force_during, ScriptStage::Finished, "{m:?}");
        // Dropped: picked, then lost. An object the lift leaves behind is lost too, in the
        // lift, without ever being picked.
        assert_eq!(m.dropped, m.picked && m.lost_during.is_some(), "{m:?}");
        if !m.picked && m.lost_during.is_some() {
            assert_eq!(m.lost_during, Some(ScriptStage::Lift), "{m:?}");
        }
        // An object is lost between the lift and the touch-down.
        if let Some(stage) = m.lost_during {
            assert!(
                !matches!(
                    stage,
                    ScriptStage::Grasp | ScriptStage::Release | ScriptStage::Finished
                ),
                "{m:?}"
            );
        }
    }
    let dropped = results.iter().filter(|m| m.dropped).count();
    let lost: usize = ScriptStage::ALL
        .iter()
        .map(|&s| {
            results
                .iter()
                .filter(|m| m.picked && m.lost_during == Some(s))
                .count()
        })
        .sum();
    assert_eq!(lost, dropped);
    assert!(faithful.iter().all(|m| !m.success()), "{faithful:?}");
    let placed = improved.iter().filter(|m| m.success()).count();
    assert!(placed >= 3, "improved placed {placed} of 16: {improved:?}");
    // It lets none go in the air. A can it brings down in its grip and never feels touch down
    // (the platform pushes it up the pads into the palm, and neither the Weber slip cue nor
    // the palm's 0.04 g notices) is set down by the arm's overtravel and its timeout: counted
    // as on the platform, never as placed.
    assert!(improved.iter().all(|m| !m.released_early), "{improved:?}");
    for m in improved.iter().filter(|m| m.picked && !m.dropped) {
        if m.place_timed_out {
            assert!(!m.touch_down_detected() && !m.success(), "{m:?}");
        } else {
            assert!(m.touch_down_detected(), "{m:?}");
        }
    }
}

/// Three machines each run a shard of a table; the merged trials are the one machine's, in its
/// order, and shards that do not make one table are refused, naming the file.
#[test]
fn a_table_run_in_shards_merges_into_the_one_machine_table() {
    use std::path::PathBuf;
    use tactus_experiments::control::shard::{TableRun, TableShard, merge};
    use tactus_sim::collect::Shard;
    let catalog = Catalog::default_catalog().unwrap();
    let cfg = PickPlaceConfig::default();
    let controllers = control::both_controllers(cfg.sensor_rate_hz);
    let batch = |shard: Option<Shard>| {
        control::Batch {
            catalog: &catalog,
            cfg: &cfg,
            objects: &["paper_cup"],
            controllers: &controllers,
            trials: 4,
            seed: 5,
            shard,
        }
        .run(&Silent)
        .unwrap()
    };
    let whole = batch(None);
    let run = TableRun {
        cfg: cfg.clone(),
        objects: vec!["paper_cup".into()],
        controllers: controllers.clone(),
        trials: 4,
        seed: 5,
    };
    let dir = tempfile::tempdir().unwrap();
    let mut shards = Vec::new();
    for k in 1..=3 {
        let shard = Shard::new(k, 3).unwrap();
        let results = batch(Some(shard));
        // Trials 0 and 3 are shard 1's, 1 shard 2's, 2 shard 3's: of both controllers.
        assert_eq!(results.len(), if k == 1 { 4 } else { 2 });
        let path = dir.path().join(format!("shard{k}.json"));
        TableShard::new(shard, run.clone(), results)
            .write(&path)
            .unwrap();
        shards.push((path.clone(), TableShard::read(&path).unwrap()));
    }
    // In any order of the files.
    shards.reverse();
    let (merged_run, merged) = merge(&shards).unwrap();
    assert_eq!(merged_run, run);
    assert_eq!(merged, whole);

    let name = |e: String, file: &PathBuf| {
        assert!(e.contains(&file.display().to_string()), "{e}");
    };
    // A shard given twice, one missing, one of another table.
    let twice = vec![shards[0].clone(), shards[1].clone(), shards[0].clone()];
    let e = merge(&twice).unwrap_err().to_string();
    assert!(e.contains("is also"), "{e}");
    name(e, &shards[0].0);
    let e = merge(&shards[..2]).unwrap_err().to_string();
    assert!(e.contains("missing") && e.contains("1/3"), "{e}");
    let mut other = shards.clone();
    other[1].1.run.seed = 6;
    let e = merge(&other).unwrap_err().to_string();
    assert!(e.contains("another table"), "{e}");
    name(e, &other[1].0);
    // A trial moved into a shard it does not belong to.
    let mut moved = shards.clone();
    let stray = moved[2].1.results.pop().unwrap();
    moved[0].1.results.push(stray);
    let e = merge(&moved).unwrap_err().to_string();
    assert!(e.contains("is not shard"), "{e}");
    // A file of another kind.
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, r#"{"format": "tactus.dataset", "version": 1}"#).unwrap();
    let e = TableShard::read(&bad).unwrap_err().to_string();
    assert!(
        e.contains("bad.json") && e.contains("tactus.pick_place.shard"),
        "{e}"
    );
}

#[test]
fn bad_scenarios_are_refused() {
    let catalog = Catalog::default_catalog().unwrap();
    let cfg = PickPlaceConfig {
        hand: "reflex9".into(),
        ..PickPlaceConfig::default()
    };
    assert!(control::world(&catalog, &cfg, "water_bottle").is_err());
    let cfg = PickPlaceConfig::default();
    assert!(control::world(&catalog, &cfg, "no_such_object").is_err());
    let e = PickPlaceConfig::from_toml("sensor_rate_hz = -1.0").unwrap_err();
    assert!(e.to_string().contains("sensor_rate_hz"), "{e}");
    let e = PickPlaceConfig::from_toml("wrist = { kind = \"impedance\", stiffness = 0.0 }")
        .unwrap_err();
    assert!(e.to_string().contains("stiffness"), "{e}");
    let e = PickPlaceConfig::from_toml("wrist = { kind = \"impedance\", stifness = 5000.0 }")
        .unwrap_err();
    assert!(e.to_string().contains("stifness"), "{e}");
    let weld = PickPlaceConfig::from_toml("wrist = { kind = \"weld\" }").unwrap();
    assert_eq!(weld.wrist.impedance(), None);
}

/// Once the hand lets go, the arm holds the wrist where it measures it: it no longer presses
/// the placed object into the platform by its impedance's lag while the fingers open.
#[test]
fn the_arm_stops_where_it_is_when_the_hand_lets_go() {
    let catalog = Catalog::default_catalog().unwrap();
    let press = |hold_measured: bool| {
        let cfg = PickPlaceConfig {
            hold_measured_on_release: hold_measured,
            ..PickPlaceConfig::default()
        };
        let world = control::world(&catalog, &cfg, "water_bottle").unwrap();
        let seed = tactus_core::seed::sub_seed(2, "water_bottle");
        let setup = TrialSetup::draw(&cfg, &world.object, seed, 3);
        let c = ControllerKind::Improved.config(cfg.sensor_rate_hz);
        // The arm's downward push on the wrist over the first 0.2 s of the release.
        let (mut sum, mut n) = (0.0, 0);
        let mut start = None;
        let mut tracer = |stage: control::ScriptStage, sim: &tactus_sim::SimHand| {
            if stage == control::ScriptStage::Release {
                let t0 = *start.get_or_insert(sim.time());
                if sim.time() - t0 < 0.2 {
                    sum += (-sim.wrist_force().unwrap().z).max(0.0);
                    n += 1;
                }
            }
        };
        let m = control::run_trial_traced(&world, &cfg, &c, "improved", &setup, None, &mut tracer)
            .unwrap();
        assert!(m.success(), "{m:?}");
        sum / n as f64
    };
    let (measured, target) = (press(true), press(false));
    // 5.6 N against 9.8 N on this trial: the palm still moves as the arm stops, and the
    // impedance's damping holds it back.
    assert!(
        target > measured + 3.0 && measured < 0.7 * target,
        "{target} N against {measured} N"
    );
}

/// The firm regulated grip (configs/variants/regulated_firm.toml) places the glass jar of trial
/// 0 of `tactus control table --seed 2`, which the improved controller does not place. Its grip
/// sits on the fingertips and the pads read a few counts: without the slip detector's floor,
/// their quantisation noise passes the Weber threshold as soon as the placement's blanking ends,
/// and the hand lets the jar go above the platform.
#[test]
fn the_firm_regulated_grip_places_the_jar_and_its_slip_floor_keeps_it_from_letting_go_early() {
    let catalog = Catalog::default_catalog().unwrap();
    let cfg = PickPlaceConfig::default();
    let world = control::world(&catalog, &cfg, "glass_jar").unwrap();
    let seed = tactus_core::seed::sub_seed(2, "glass_jar");
    let setup = TrialSetup::draw(&cfg, &world.object, seed, 0);
    let text = include_str!("../../../configs/variants/regulated_firm.toml");
    let firm = tactus_grasp::controller::ControllerConfig::from_toml(text).unwrap();
    let run = |c: &tactus_grasp::controller::ControllerConfig| {
        control::run_trial(&world, &cfg, c, "regulated_firm", &setup, None).unwrap()
    };
    let m = run(&firm);
    assert!(m.success() && !m.released_early && !m.crushed, "{m:?}");
    let improved = run(&ControllerKind::Improved.config(cfg.sensor_rate_hz));
    assert!(!improved.success(), "{improved:?}");
    let mut unfloored = firm.clone();
    unfloored.variant.slip_floor_counts = 0.0;
    let m = run(&unfloored);
    assert!(m.picked && m.released_early && !m.success(), "{m:?}");
}
