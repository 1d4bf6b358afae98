//! The sensors as the real ones: tactile cells carry the raw counts of the hand's sensor model
//! (quantised, noisy, saturating, thresholded), and a sampled hand delivers each sample after
//! its driver's latency.
use std::sync::Arc;

use tactus_core::{Hand, HandReading, TrialId};
use tactus_sim::trial::{TrialConfig, TrialPhase, exploration_spec, run_trial_observed};
use tactus_sim::{Catalog, HandModel, Scene, Sensors, SimHand};

fn sim(hand: &str, object: &str) -> (SimHand, HandModel, tactus_sim::ObjectSpec) {
    let catalog = Catalog::default_catalog().unwrap();
    let object = catalog.get(object).unwrap().clone();
    let hand = HandModel::resolve(hand).unwrap();
    let scene = Scene::new(hand.clone(), Some(object.clone()), Default::default()).unwrap();
    (SimHand::new(Arc::new(scene)), hand, object)
}

/// The ideal and the real reading of one closed grasp, at the same instant.
fn closed_readings(hand: &str, object: &str, index: u64) -> (HandReading, HandReading) {
    let (mut sim, hand, object) = sim(hand, object);
    let config = TrialConfig::default();
    let id = TrialId { seed: 7, index };
    let mut rng = id.rng();
    let spec = exploration_spec(&mut rng, id, &hand, &object, &config).unwrap();
    let mut ideal = HandReading::for_spec(sim.spec());
    let mut real = ideal.clone();
    run_trial_observed(&mut sim, &spec, &config, &mut rng, &mut |phase, sim| {
        if phase == TrialPhase::Closed {
            // The live state, not the last sample delivered (the trial samples the sensors).
            let period = sim.sampling_period();
            sim.set_sampling(None).unwrap();
            sim.set_sensors(Sensors::Ideal);
            sim.read(&mut ideal).unwrap();
            sim.set_sensors(Sensors::Real);
            sim.read(&mut real).unwrap();
            sim.set_sampling(period.map(|p| 1.0 / p)).unwrap();
        }
    })
    .unwrap();
    (ideal, real)
}

#[test]
fn the_sdh_reports_dsa_counts_of_the_contact_force() {
    let (ideal, real) = closed_readings("sdh", "detergent_bottle", 0);
    let hand = HandModel::resolve("sdh").unwrap();
    let (mut counts, mut newtons) = (0.0, 0.0);
    let mut pressed = 0;
    for ((i, r), pad) in ideal
        .tactile
        .arrays
        .iter()
        .zip(&real.tactile.arrays)
        .zip(&hand.pads)
    {
        let s = &pad.sensor;
        for (&f, &c) in i.cells().iter().zip(r.cells()) {
            assert!(
                c.fract() == 0.0 && (0.0..=4095.0).contains(&c),
                "{c} is not a count"
            );
            let exact = (f / s.scale.newtons_per_count).min(4095.0);
            if c > 0.0 {
                // Noise of 5 counts sd: never 6 sd off.
                assert!((c - exact).abs() <= 30.0 || c == 4095.0, "{c} for {exact}");
                assert!(c >= f64::from(s.threshold_counts));
            } else {
                assert!(
                    exact < f64::from(s.threshold_counts) + 30.0,
                    "{exact} read as 0"
                );
            }
            if exact > 100.0 {
                pressed += 1;
            }
            counts += c;
            newtons += f;
        }
    }
    assert!(pressed > 5, "the grasp presses some cells: {pressed}");
    let back = counts * hand.pads[0].sensor.scale.newtons_per_count;
    assert!(
        (back - newtons).abs() < 0.05 * newtons + 0.5,
        "counts sum to {back} N, the pads carry {newtons} N"
    );
}

#[test]
fn an_untouched_sdh_reads_zero_but_for_rare_noise_above_the_threshold() {
    let (mut sim, _, _) = sim("sdh", "mug");
    sim.set_sensor_rng(TrialId { seed: 3, index: 0 }.sensor_rng());
    let mut r = HandReading::for_spec(sim.spec());
    let mut lit = 0;
    for _ in 0..20 {
        sim.step();
        sim.read(&mut r).unwrap();
        for a in &r.tactile.arrays {
            for &c in a.cells() {
                assert!(c == 0.0 || (15.0..40.0).contains(&c), "{c}");
                lit += usize::from(c > 0.0);
            }
        }
    }
    // 486 cells: a cell's noise passes 15 counts (3 sd) about 0.13% of the time.
    assert!(lit < 60, "{lit} of 9720 cell readings lit by noise alone");
}

#[test]
fn a_sampled_hand_delivers_each_sample_after_its_latency() {
    let (mut sim, hand, _) = sim("sdh", "mug");
    let latency = hand.pads[0].sensor.latency_s;
    assert!(latency > 0.0);
    sim.set_sampling(Some(hand.sensor_rate_hz)).unwrap();
    let mut r = HandReading::for_spec(sim.spec());
    let period = 1.0 / hand.sensor_rate_hz;
    let mut seen = Vec::new();
    for _ in 0..500 {
        sim.step();
        sim.read(&mut r).unwrap();
        let age = sim.time() - r.time;
        if sim.time() > 0.2 {
            assert!(age + 1e-9 >= latency, "a sample {age} s old is delivered");
            assert!(
                age <= latency + period + 0.002 + 1e-9,
                "a sample {age} s old"
            );
        }
        if seen.last() != Some(&r.time) {
            seen.push(r.time);
        }
    }
    // One new sample a period.
    let gaps: Vec<f64> = seen.windows(2).skip(1).map(|w| w[1] - w[0]).collect();
    assert!(gaps.iter().all(|g| (g - period).abs() < 0.0021), "{gaps:?}");
}

#[test]
fn a_grasp_is_recorded_from_the_last_sample_the_sensors_delivered() {
    let (mut sim, hand, object) = sim("sdh", "detergent_bottle");
    let config = TrialConfig::default();
    let id = TrialId { seed: 7, index: 1 };
    let mut rng = id.rng();
    let spec = exploration_spec(&mut rng, id, &hand, &object, &config).unwrap();
    let mut sampled = HandReading::for_spec(sim.spec());
    let mut now = 0.0;
    let record = run_trial_observed(&mut sim, &spec, &config, &mut rng, &mut |phase, sim| {
        if phase == TrialPhase::Closed {
            assert_eq!(sim.sampling_period(), Some(1.0 / hand.sensor_rate_hz));
            sim.read(&mut sampled).unwrap();
            now = sim.time();
        }
    })
    .unwrap();
    // The reading is at least the driver's latency old, and it is what the record holds.
    let latency = hand.pads[0].sensor.latency_s;
    assert!(
        now - sampled.time + 1e-9 >= latency,
        "{now} {}",
        sampled.time
    );
    for (a, b) in record.tactile.arrays.iter().zip(&sampled.tactile.arrays) {
        assert_eq!(a.cells(), b.cells());
    }
    assert!(
        record
            .tactile
            .arrays
            .iter()
            .any(|a| a.cells().iter().any(|&c| c > 0.0))
    );
}

/// MuJoCo's offscreen renderer draws the grasp (EGL; Mesa's software rasteriser where there is
/// no GPU). A machine without any OpenGL context gets a typed error, never a panic.
#[test]
fn the_closed_grasp_renders_to_a_picture() {
    use tactus_sim::render::{Camera, View};
    let (mut sim, hand, object) = sim("sdh", "mug");
    let mut camera = match Camera::new(sim.scene(), 160, 120) {
        Ok(c) => c,
        Err(e) => {
            assert!(matches!(e, tactus_sim::SimError::Render { .. }), "{e}");
            eprintln!("no offscreen rendering here: {e}");
            return;
        }
    };
    let config = TrialConfig::default();
    let id = TrialId { seed: 7, index: 0 };
    let mut rng = id.rng();
    let spec = exploration_spec(&mut rng, id, &hand, &object, &config).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("grasp.png");
    let mut drawn = None;
    run_trial_observed(&mut sim, &spec, &config, &mut rng, &mut |phase, sim| {
        if phase == TrialPhase::Closed {
            let o = sim.object_pose().unwrap().position();
            let view = View::three_quarter([o.x, o.y, o.z], 0.6);
            drawn = Some(camera.snapshot(sim, view, &path));
        }
    })
    .unwrap();
    drawn.expect("the observer ran").unwrap();
    let png = std::fs::read(&path).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // Not a blank frame: the PNG of a drawn scene compresses far worse than a uniform one.
    assert!(png.len() > 2000, "{} bytes", png.len());
}
