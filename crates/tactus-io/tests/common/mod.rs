//! Datasets for the tests: a hand of two pads and two joints, records whose every value
//! depends on the trial index.
#![allow(dead_code)]
use tactus_core::{
    Approach, Configuration, GraspRecord, JointState, Outcome, Pose, SensorScale, TactileArray,
    TactileFrame, TactileLayout, TrialId, Verdict,
};
use tactus_io::dataset::DatasetMeta;

pub fn layouts() -> Vec<TactileLayout> {
    ["a", "b"]
        .iter()
        .zip([(2, 3), (1, 4)])
        .map(|(n, (w, l))| TactileLayout {
            name: (*n).into(),
            width: w,
            length: l,
            pitch: [0.003, 0.003],
            scale: SensorScale {
                newtons_per_count: 0.01,
                max_count: 255,
            },
        })
        .collect()
}

pub fn meta(protocol: &str) -> DatasetMeta {
    DatasetMeta::new(
        "testhand",
        vec!["j0".into(), "j1".into()],
        layouts(),
        serde_json::json!({ "seed": 1, "protocol": protocol }),
    )
}

pub fn record(object: &str, index: u64) -> GraspRecord {
    let f = index as f64;
    let pose =
        |k: f64| Pose::from_arrays([0.1 * k, -0.2, 0.3 + f], [0.9, 0.1 * k, 0.2, -0.3]).unwrap();
    let arrays = layouts()
        .iter()
        .map(|l| {
            // Raw counts, as a sensor reports them.
            let cells = (0..l.cells()).map(|c| (3 * c) as f64 + f).collect();
            TactileArray::from_cells(l.width, l.length, cells).unwrap()
        })
        .collect();
    GraspRecord {
        trial: TrialId { seed: 77, index },
        hand: "testhand".into(),
        object: object.into(),
        configuration: if index.is_multiple_of(2) {
            Configuration::Standing
        } else {
            Configuration::Lying
        },
        approach: Approach::Sideways,
        seed_grasp: index as u32 % 3,
        planned_pose: pose(1.0),
        true_pose: pose(2.0),
        tracked_pose: pose(3.0),
        approach_angle: 1.5 - 0.01 * f,
        joints: JointState {
            position: vec![0.1, f],
            velocity: vec![0.0, -0.5],
            effort: vec![2.0, 0.55],
        },
        tactile: TactileFrame { time: 0.0, arrays },
        outcome: Outcome {
            verdict: Verdict::ALL[index as usize % 4],
            slip: 0.001 * f,
            rotation: 0.01 * f,
            peak_contact_force: 20.0 * f,
            solver_spike: index % 5 == 4,
        },
    }
}
