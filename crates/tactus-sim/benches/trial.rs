//! One grasp trial, and the pieces of it: bare `mj_step` on the same scene while the hand holds
//! the object, the servoed step, and a tactile read. The share of a trial spent outside MuJoCo
//! is `1 - steps * mj_step / trial`, with the steps a trial takes printed below.
use std::hint::black_box;
use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use tactus_core::{Hand, HandReading, TrialId};
use tactus_sim::trial::{TrialConfig, exploration_spec, run_trial};
use tactus_sim::{Catalog, HandModel, Scene, SimHand};

fn setup() -> (SimHand, tactus_sim::TrialSpec, TrialConfig) {
    let catalog = Catalog::default_catalog().expect("catalog");
    let object = catalog.get("detergent_bottle").expect("object").clone();
    let hand = HandModel::resolve("sdh").expect("the built-in SDH");
    let config = TrialConfig::default();
    let scene = Scene::new(hand.clone(), Some(object.clone()), config.world()).expect("scene");
    let sim = SimHand::new(Arc::new(scene));
    let id = TrialId { seed: 1, index: 7 };
    let spec = exploration_spec(&mut id.rng(), id, &hand, &object, &config)
        .expect("a seed the SDH can make");
    (sim, spec, config)
}

const INTEGRATION: u32 = tactus_sim::mujoco_rs::prelude::MjtState::mjSTATE_INTEGRATION as u32;

/// Steps of a run from the holding state.
const RUN: u64 = 100;

/// The time of `iters` calls of `step`, in runs of [`RUN`] steps that each start from the
/// holding state `saved` (restoring it is not timed). Both step benches so time the same
/// stretch of the hold: run on without a restore, the bare `mj_step`, whose controls stay as
/// the servos last set them, drifts into other contacts than the servoed step, and the two
/// figures stop being comparable.
fn from_holding(
    sim: &mut SimHand,
    saved: &[f64],
    iters: u64,
    step: impl Fn(&mut SimHand),
) -> Duration {
    let mut total = Duration::ZERO;
    let mut left = iters;
    while left > 0 {
        let n = left.min(RUN);
        sim.data_mut()
            .set_state(saved, INTEGRATION)
            .expect("the saved state");
        let start = Instant::now();
        for _ in 0..n {
            step(sim);
        }
        total += start.elapsed();
        left -= n;
    }
    total
}

fn bench(c: &mut Criterion) {
    let (mut sim, spec, config) = setup();
    let mut g = c.benchmark_group("grasp");
    g.sample_size(20);
    g.bench_function("trial (detergent bottle)", |b| {
        b.iter(|| {
            let mut rng = spec.id.rng();
            black_box(run_trial(&mut sim, &spec, &config, &mut rng).expect("trial"))
        })
    });
    g.finish();
    let steps = (sim.time() / config.timestep).round();
    eprintln!(
        "a trial takes {steps} physics steps of {} s",
        config.timestep
    );

    // The state after a trial: the hand holds the lifted bottle.
    let mut rng = spec.id.rng();
    run_trial(&mut sim, &spec, &config, &mut rng).expect("trial");
    let saved = sim.data().state(INTEGRATION);
    let mut g = c.benchmark_group("step while holding");
    g.bench_function("mj_step", |b| {
        b.iter_custom(|iters| from_holding(&mut sim, &saved, iters, |sim| sim.data_mut().step()))
    });
    g.bench_function("SimHand::step (servos + mj_step)", |b| {
        b.iter_custom(|iters| from_holding(&mut sim, &saved, iters, SimHand::step))
    });
    let mut reading = HandReading::for_spec(sim.spec());
    g.bench_function("tactile and joint read", |b| {
        b.iter(|| sim.read(black_box(&mut reading)).expect("read"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
