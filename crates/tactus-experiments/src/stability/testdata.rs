//! Synthetic grasp records for the stability tests: SDH-shaped pads, a pose offset along x and
//! a pressure, with stability depending on both (as on the detergent bottle), plus a little
//! label noise from the index so that no model is perfect.
use tactus_core::{Configuration, GraspRecord};
use tactus_grasp::stability::StabilityParams;

use super::study::{ObjectStudy, study_object};
use crate::progress::Silent;

/// Record `index` of `object`.
pub fn record(object: &str, index: u64) -> GraspRecord {
    let pressure = 0.5 + (index % 7) as f64 * 0.4;
    let x = ((index * 13) % 11) as f64 * 0.006 - 0.03;
    let stable = (pressure > 1.4 && x.abs() < 0.02) != (index % 17 == 5);
    let configuration = if index.is_multiple_of(2) {
        Configuration::Standing
    } else {
        Configuration::Lying
    };
    tactus_grasp::testing::record(object, index, configuration, pressure, x, stable)
}

/// `n` records of each object, interleaved.
pub fn records(objects: &[&str], n: u64) -> Vec<GraspRecord> {
    (0..n)
        .flat_map(|i| objects.iter().map(move |o| record(o, i)))
        .collect()
}

/// Writes `records` (all on the SDH-shaped pads of [`record`]) as a grasp dataset.
pub fn write_parquet(path: &std::path::Path, records: &[GraspRecord]) {
    use tactus_core::{SensorScale, TactileLayout};
    let pads = (0..6)
        .map(|k| TactileLayout {
            name: format!("pad{k}"),
            width: 6,
            length: if k % 2 == 0 { 14 } else { 13 },
            pitch: [0.0034, 0.0034],
            scale: SensorScale {
                newtons_per_count: 0.01,
                max_count: 4095,
            },
        })
        .collect();
    let joints = (0..7).map(|j| format!("j{j}")).collect();
    let meta = tactus_io::dataset::DatasetMeta::new(
        "sdh",
        joints,
        pads,
        serde_json::json!({ "seed": 1, "protocol": "test" }),
    );
    tactus_io::dataset::write(path, &meta, records).expect("dataset written");
}

/// A small grid (two `sigma_t`, two `c`) that keeps the tests fast.
pub fn small_params() -> StabilityParams {
    StabilityParams {
        sigma_t: vec![1.0, 3.0],
        c: vec![1.0, 0.01],
        ..StabilityParams::default()
    }
}

/// A study of 60 synthetic grasps of the detergent bottle (the records hold a mug's too).
pub fn small_study() -> (Vec<GraspRecord>, ObjectStudy) {
    let recs = records(&["detergent_bottle", "mug"], 60);
    let s = study_object(&recs, "detergent_bottle", &small_params(), &Silent)
        .expect("the synthetic study runs");
    (recs, s)
}
