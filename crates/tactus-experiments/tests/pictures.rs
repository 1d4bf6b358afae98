//! Pictures of the simulation: the runs drawn are rerun and end as recorded, and each picture
//! is a PNG of the stated size with the scene in it (or the reason it cannot be drawn is
//! given).
use std::path::Path;

use tactus_experiments::collection::collect_dataset;
use tactus_experiments::control::{self, Batch, ControllerKind, PickPlaceConfig};
use tactus_experiments::correction::execute::{Job, execute};
use tactus_experiments::pictures::{
    HEIGHT, Pictures, Series, Studio, WIDTH, explored_spec, grasp_pictures, rerun_drawn,
};
use tactus_experiments::progress::Silent;
use tactus_experiments::reflex::{self, ReflexConfig, Variant};
use tactus_sim::collect::{CollectionParams, Protocol};
use tactus_sim::holster::HolsterWorld;
use tactus_sim::mjcf::WorldOptions;
use tactus_sim::trial::{TrialConfig, TrialPhase};
use tactus_sim::{BuiltinHand, Catalog, HandModel, Scene, SimHand};

/// Decodes `path` and checks it is a `WIDTH` x `HEIGHT` picture with something in it: more than
/// a tenth of its pixels differ from its commonest colour (the sky), and it has many colours.
fn check_png(path: &Path) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(
        (info.width as usize, info.height as usize),
        (WIDTH, HEIGHT),
        "{}",
        path.display()
    );
    let px = info.color_type.samples();
    let pixels: Vec<&[u8]> = buf[..info.buffer_size()].chunks(px).collect();
    let mut counts = std::collections::HashMap::new();
    for p in &pixels {
        *counts.entry(*p).or_insert(0usize) += 1;
    }
    let commonest = counts.values().max().copied().unwrap_or(0);
    assert!(
        commonest < pixels.len() * 9 / 10,
        "{}: {commonest} of {} pixels one colour",
        path.display(),
        pixels.len()
    );
    assert!(
        counts.len() > 50,
        "{}: {} colours",
        path.display(),
        counts.len()
    );
}

fn check_series(series: &Series) {
    assert!(series.reproduced, "{}", series.title);
    assert!(!series.shots.is_empty(), "{}", series.title);
    for shot in &series.shots {
        check_png(&shot.image);
        if let Some(t) = &shot.tactile {
            assert_eq!(t.arrays.len(), shot.pads.len());
        }
    }
}

fn sdh_params(seed: u64) -> CollectionParams {
    CollectionParams {
        hand: "sdh".into(),
        seed,
        protocol: Protocol::Explore,
        trial: TrialConfig::default(),
        shard: None,
    }
}

#[test]
fn a_stable_and_a_failed_grasp_are_rerun_and_drawn() {
    let catalog = Catalog::default_catalog().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let params = sdh_params(4);
    let file = dir.path().join("g.parquet");
    let (data, _) =
        collect_dataset(&catalog, &params, &[("mug".into(), 8)], &file, &Silent).unwrap();
    let stable = data
        .records
        .iter()
        .filter(|r| r.outcome.is_stable())
        .count();
    match grasp_pictures(&catalog, &params, &data.records, &["mug"], dir.path()).unwrap() {
        Pictures::Drawn(p) => {
            let expected = usize::from(stable > 0) + usize::from(stable < data.records.len());
            assert_eq!(p.len(), expected);
            for pic in &p {
                assert!(pic.reproduced, "{pic:?}");
                check_png(&pic.image);
                let rec = data.records.iter().find(|r| r.trial == pic.trial).unwrap();
                assert_eq!(pic.tactile, rec.tactile);
            }
        }
        Pictures::Missing { reason } => eprintln!("no offscreen rendering here: {reason}"),
    }
}

/// The drawn reruns are the runs: an explored grasp drawn again is the dataset's record, and a
/// corrected grasp drawn is the record `execute` (the correction experiment's path) made.
#[test]
fn drawn_reruns_reproduce_the_recorded_grasps() {
    let catalog = Catalog::default_catalog().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let params = sdh_params(5);
    let file = dir.path().join("g.parquet");
    let (data, _) =
        collect_dataset(&catalog, &params, &[("mug".into(), 4)], &file, &Silent).unwrap();
    let hand = HandModel::resolve("sdh").unwrap();
    let object = catalog.get("mug").unwrap().clone();
    let scene = std::sync::Arc::new(
        Scene::new(hand.clone(), Some(object.clone()), params.trial.world()).unwrap(),
    );
    let mut studio = Studio::new();
    studio.load(&scene).unwrap();
    let record = &data.records[1];
    let phases = [
        (TrialPhase::Closed, dir.path().join("closed.png")),
        (TrialPhase::Lifted, dir.path().join("lifted.png")),
    ];
    let mut sim = SimHand::new(scene.clone());
    let run = explored_spec(record, &hand, &object, &params.trial).unwrap();
    let (mut again, drawn) =
        rerun_drawn(&mut studio, &mut sim, run, &params.trial, &phases).unwrap();
    // The dataset file keeps a frame's cells, not its time.
    again.tactile.time = record.tactile.time;
    assert_eq!(again, *record);
    // A moved grasp, as a correction would execute it.
    let mut pose = record.planned_pose;
    pose = pose.compose(&tactus_core::Pose::new(
        nalgebra::Vector3::new(0.0, 0.0, 0.01),
        nalgebra::UnitQuaternion::identity(),
    ));
    let job = Job {
        object: "mug".into(),
        configuration: record.configuration,
        seed_grasp: record.seed_grasp,
        pose,
        id: tactus_core::TrialId { seed: 77, index: 3 },
    };
    let executed = execute(
        &catalog,
        "sdh",
        &params.trial,
        std::slice::from_ref(&job),
        &Silent,
    )
    .unwrap();
    let mut sim = SimHand::new(scene);
    let (drawn_rec, _) = rerun_drawn(
        &mut studio,
        &mut sim,
        job.spec(&object).unwrap(),
        &params.trial,
        &phases,
    )
    .unwrap();
    assert_eq!(executed[0].record.as_ref(), Some(&drawn_rec));
    if studio.ready() {
        assert_eq!(drawn, [TrialPhase::Closed, TrialPhase::Lifted]);
        for (_, p) in &phases {
            check_png(p);
        }
    } else {
        assert!(drawn.is_empty());
    }
}

#[test]
fn a_pick_and_place_trial_is_drawn_stage_by_stage() {
    let catalog = Catalog::default_catalog().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let cfg = PickPlaceConfig::default();
    let kind = ControllerKind::Improved;
    let controllers = vec![(kind.name().to_string(), kind.config(cfg.sensor_rate_hz))];
    let results = Batch {
        catalog: &catalog,
        cfg: &cfg,
        objects: &["pringles_can"],
        controllers: &controllers,
        trials: 2,
        seed: 1,
        shard: None,
    }
    .run(&Silent)
    .unwrap();
    let trial = control::pictures::choose(&results, "pringles_can", kind.name()).unwrap();
    let pictures =
        control::pictures::stage_pictures(&catalog, &cfg, trial, &controllers[0].1, dir.path())
            .unwrap();
    match pictures {
        Pictures::Drawn(series) => {
            assert_eq!(series.len(), 1);
            check_series(&series[0]);
            let shots = &series[0].shots;
            // A trial that placed its object went through every stage drawn, in order.
            if trial.success() {
                assert_eq!(shots.len(), control::pictures::STAGES.len());
                for (shot, (stage, _)) in shots.iter().zip(control::pictures::STAGES) {
                    assert!(shot.label.starts_with(stage.name()), "{}", shot.label);
                }
            }
            // The reading shown is the hand's: before the grasp closes the pads read less
            // than once it has closed and loaded.
            let total = |i: usize| {
                shots[i]
                    .tactile
                    .as_ref()
                    .unwrap()
                    .arrays
                    .iter()
                    .map(|a| a.total())
                    .sum::<f64>()
            };
            assert!(
                shots.len() >= 2 && total(0) < total(1),
                "{} {}",
                total(0),
                total(1)
            );
        }
        Pictures::Missing { reason } => eprintln!("no offscreen rendering here: {reason}"),
    }
}

#[test]
fn the_reflex_steps_are_drawn_from_the_rerun_trial() {
    let hand = HandModel::builtin(BuiltinHand::Ability).unwrap();
    let catalog = Catalog::default_catalog().unwrap();
    let cfg = ReflexConfig {
        placements: 3,
        readings: 2,
        tools: vec!["drill".into()],
        impractical: vec![],
        multi_tools: vec!["drill".into()],
        ..ReflexConfig::default()
    };
    let run = reflex::run(&hand, &catalog, &cfg, &[Variant::Faithful], 3, 3).unwrap();
    let records = &run.records[&Variant::Faithful];
    let trial = reflex::pictures::choose(records).unwrap();
    let tool = catalog.get("drill").unwrap().clone();
    let world = HolsterWorld::new(hand, tool, WorldOptions::default(), &cfg.holster).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let model = &run.models[&Variant::Faithful];
    match reflex::pictures::step_pictures(&world, &cfg, model, 3, trial, dir.path()).unwrap() {
        Pictures::Drawn(series) => {
            check_series(&series[0]);
            // One picture a decision, labelled with the state the model read.
            let shots = &series[0].shots;
            assert_eq!(shots.len(), trial.steps.len());
            for (shot, step) in shots.iter().zip(&trial.steps) {
                assert!(
                    shot.label.contains(&step.state.to_string()),
                    "{}",
                    shot.label
                );
            }
        }
        Pictures::Missing { reason } => eprintln!("no offscreen rendering here: {reason}"),
    }
}
