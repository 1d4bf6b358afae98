//! The generator of the corpus's binary files: grasp datasets (Parquet) and controller
//! recordings (MCAP) that are broken in one way each. Each starts from a valid file made with
//! Tactus's own writers and changes one thing, so the file is wrong only where its name says.
use std::collections::{BTreeMap, HashMap};
use std::path::Path;
use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use arrow_schema::{Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use tactus_core::{
    Approach, Configuration, GraspRecord, JointState, Outcome, Pose, SensorScale, TactileArray,
    TactileFrame, TactileLayout, TrialId, Verdict,
};
use tactus_grasp::recording::{CYCLE_TOPIC, FORMAT, RUN_TOPIC, SCHEMA_VERSION};
use tactus_io::dataset::{self, DatasetMeta};
use tactus_io::mcap::McapWriter;

const META_KEY: &str = "tactus.dataset";

fn meta() -> DatasetMeta {
    let pad = TactileLayout {
        name: "pad".into(),
        width: 2,
        length: 2,
        pitch: [0.003, 0.003],
        scale: SensorScale {
            newtons_per_count: 0.01,
            max_count: 255,
        },
    };
    DatasetMeta::new(
        "corpus_hand",
        vec!["j0".into(), "j1".into()],
        vec![pad],
        serde_json::json!({ "seed": 1 }),
    )
}

fn record(index: u64) -> GraspRecord {
    let pose = Pose::from_arrays([0.01, 0.0, 0.1], [1.0, 0.0, 0.0, 0.0]).unwrap();
    let cells = vec![0.0, 3.0, 7.0, 1.0];
    GraspRecord {
        trial: TrialId { seed: 7, index },
        hand: "corpus_hand".into(),
        object: "mug".into(),
        configuration: Configuration::Standing,
        approach: Approach::TopDown,
        seed_grasp: 0,
        planned_pose: pose,
        true_pose: pose,
        tracked_pose: pose,
        approach_angle: 0.5,
        joints: JointState {
            position: vec![0.1, 0.2],
            velocity: vec![0.0, 0.0],
            effort: vec![1.0, 0.5],
        },
        tactile: TactileFrame {
            time: 0.0,
            arrays: vec![TactileArray::from_cells(2, 2, cells).unwrap()],
        },
        outcome: Outcome {
            verdict: Verdict::Held,
            slip: 0.001,
            rotation: 0.01,
            peak_contact_force: 12.0,
            solver_spike: false,
        },
    }
}

/// Rewrites the Parquet file `path` with its one batch and metadata passed through `change`.
fn rewrite(path: &Path, change: impl FnOnce(&mut Vec<(String, ArrayRef)>, &mut String)) {
    let file = std::fs::File::open(path).unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let mut json = builder.schema().metadata()[META_KEY].clone();
    let batch = builder.build().unwrap().next().unwrap().unwrap();
    let schema = batch.schema();
    let mut columns: Vec<(String, ArrayRef)> = schema
        .fields()
        .iter()
        .zip(batch.columns())
        .map(|(f, c)| (f.name().clone(), c.clone()))
        .collect();
    change(&mut columns, &mut json);
    write_table(path, &columns, Some(&json));
}

/// Writes `columns` as a flat Parquet table, with the dataset metadata `json` if given.
fn write_table(path: &Path, columns: &[(String, ArrayRef)], json: Option<&str>) {
    let fields: Vec<Field> = columns
        .iter()
        .map(|(n, c)| Field::new(n, c.data_type().clone(), false))
        .collect();
    let metadata = json
        .map(|j| HashMap::from([(META_KEY.to_string(), j.to_string())]))
        .unwrap_or_default();
    let schema = Arc::new(Schema::new_with_metadata(fields, metadata));
    let batch = RecordBatch::try_new(
        schema.clone(),
        columns.iter().map(|(_, c)| c.clone()).collect(),
    )
    .unwrap();
    let mut w = ArrowWriter::try_new(std::fs::File::create(path).unwrap(), schema, None).unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
}

fn replace(columns: &mut [(String, ArrayRef)], name: &str, with: ArrayRef) {
    let c = columns.iter_mut().find(|(n, _)| n == name).unwrap();
    c.1 = with;
}

fn datasets(dir: &Path) -> Vec<String> {
    let valid = |name: &str, records: &[GraspRecord], meta: &DatasetMeta| {
        dataset::write(&dir.join(name), meta, records).unwrap();
    };
    let two = [record(0), record(1)];
    let mut made = Vec::new();
    let mut add = |name: &str| made.push(name.to_string());

    valid("dataset_truncated.parquet", &two, &meta());
    let path = dir.join("dataset_truncated.parquet");
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    add("dataset_truncated.parquet");

    std::fs::write(
        dir.join("dataset_not_parquet.parquet"),
        "trial,verdict\n0,held\n",
    )
    .unwrap();
    add("dataset_not_parquet.parquet");
    std::fs::write(dir.join("dataset_empty.parquet"), b"").unwrap();
    add("dataset_empty.parquet");

    let x: ArrayRef = Arc::new(Float64Array::from(vec![1.0, 2.0]));
    write_table(
        &dir.join("dataset_no_metadata.parquet"),
        &[("x".into(), x.clone())],
        None,
    );
    add("dataset_no_metadata.parquet");
    let json = serde_json::to_string(&meta()).unwrap();
    write_table(
        &dir.join("dataset_wrong_schema.parquet"),
        &[("x".into(), x)],
        Some(&json),
    );
    add("dataset_wrong_schema.parquet");

    for (name, version) in [
        ("dataset_version_1.parquet", 1),
        ("dataset_version_99.parquet", 99),
    ] {
        let mut m = meta();
        m.schema_version = version;
        valid(name, &two, &m);
        add(name);
    }

    let mut nan = record(0);
    nan.outcome.slip = f64::NAN;
    valid("dataset_nan_slip.parquet", &[nan], &meta());
    add("dataset_nan_slip.parquet");
    let mut inf = record(0);
    inf.joints.effort[1] = f64::INFINITY;
    valid("dataset_inf_effort.parquet", &[inf], &meta());
    add("dataset_inf_effort.parquet");

    type Change = fn(&mut Vec<(String, ArrayRef)>, &mut String);
    let changes: [(&str, Change); 6] = [
        ("dataset_bad_verdict.parquet", |c, _| {
            replace(
                c,
                "verdict",
                Arc::new(StringArray::from(vec!["exploded"; 2])),
            );
        }),
        ("dataset_wrong_column_type.parquet", |c, _| {
            replace(c, "trial_seed", Arc::new(StringArray::from(vec!["7"; 2])));
        }),
        ("dataset_missing_column.parquet", |c, _| {
            c.retain(|(n, _)| n != "solver_spike");
        }),
        ("dataset_joints_mismatch.parquet", |_, json| {
            *json = json.replace(r#""joints":["j0","j1"]"#, r#""joints":["j0","j1","j2"]"#);
        }),
        ("dataset_bad_metadata.parquet", |_, json| {
            *json = "{ this is not json".into();
        }),
        ("dataset_unknown_configuration.parquet", |c, _| {
            replace(
                c,
                "configuration",
                Arc::new(StringArray::from(vec!["upside_down"; 2])),
            );
        }),
    ];
    for (name, change) in changes {
        valid(name, &two, &meta());
        rewrite(&dir.join(name), change);
        add(name);
    }
    made
}

/// A recording of kind `format`, layout `version`, with `messages` (topic, JSON text) on
/// channels of their own.
fn recording(path: &Path, format: &str, version: u32, messages: &[(&str, &str)]) {
    let mut w = McapWriter::create(path, format, version).unwrap();
    let mut channels = BTreeMap::new();
    for (t, (topic, json)) in messages.iter().enumerate() {
        let id = *channels
            .entry(*topic)
            .or_insert_with(|| w.add_json_channel(topic, "corpus", "{}").unwrap());
        let value: serde_json::Value = serde_json::from_str(json).unwrap();
        w.write(id, t as f64 * 0.05, &value).unwrap();
    }
    w.finish().unwrap();
}

fn recordings(dir: &Path) -> Vec<String> {
    let mut made = Vec::new();
    let mut add = |name: &str| made.push(name.to_string());
    let run = [(RUN_TOPIC, r#"{"hand": "reflex2"}"#)];
    std::fs::write(dir.join("recording_not_mcap.mcap"), "not an MCAP file\n").unwrap();
    add("recording_not_mcap.mcap");
    recording(
        &dir.join("recording_wrong_kind.mcap"),
        "tactus-something-else",
        1,
        &run,
    );
    add("recording_wrong_kind.mcap");
    recording(&dir.join("recording_newer_version.mcap"), FORMAT, 99, &run);
    add("recording_newer_version.mcap");
    recording(
        &dir.join("recording_wrong_schema.mcap"),
        FORMAT,
        SCHEMA_VERSION,
        &run,
    );
    add("recording_wrong_schema.mcap");
    recording(
        &dir.join("recording_no_run.mcap"),
        FORMAT,
        SCHEMA_VERSION,
        &[(CYCLE_TOPIC, r#"{"time": 0.0}"#)],
    );
    add("recording_no_run.mcap");
    let path = dir.join("recording_truncated_header.mcap");
    recording(&path, FORMAT, SCHEMA_VERSION, &run);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..12]).unwrap();
    add("recording_truncated_header.mcap");
    made
}

/// Writes every binary corpus file into `dir`, returning their names.
pub fn write_all(dir: &Path) -> Vec<String> {
    let mut names = datasets(dir);
    names.extend(recordings(dir));
    names
}
