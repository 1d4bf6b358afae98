//! Grasp datasets as Parquet: one row per trial.
//!
//! # Schema, version 2
//! | column | type | meaning |
//! | --- | --- | --- |
//! | `trial_seed`, `trial_index` | u64 | the trial's random stream ([`TrialId`]) |
//! | `hand`, `object` | utf8 | hand model and catalog object |
//! | `configuration` | utf8 | `standing` or `lying` |
//! | `approach` | utf8 | `top_down` or `sideways` (paper 002's gripper orientation) |
//! | `seed_grasp` | u32 | the seed grasp explored (box edge: the grasp's index along the edge) |
//! | `planned_pose`, `true_pose`, `tracked_pose` | fixed list of 7 f64 | object-relative palm pose `[x, y, z, qw, qx, qy, qz]`: aimed for, true after closing, as tracked |
//! | `approach_angle` | f64 | angle between approach vector and gravity (rad) |
//! | `joint_position`, `joint_velocity`, `joint_effort` | fixed list of f64 | hand joints before lifting (rad, rad/s, N m), in the order of the metadata's `joints` |
//! | `tactile_<pad>` | fixed list of u16 | one column per pad: the sensor's raw counts (the pad layout's `scale` gives newtons a count), row-major, cell `(i, j)` at `j * width + i` (see `tactus_core::tactile`) |
//! | `verdict` | utf8 | `held`, `slipped`, `rotated` or `dropped` |
//! | `stable` | bool | `verdict == held`, for spreadsheet and pandas users |
//! | `slip`, `rotation` | f64 | largest displacement (m) and rotation (rad) of the object in the hand |
//! | `peak_contact_force` | f64 | largest contact normal force in the scene during the trial (N) |
//! | `solver_spike` | bool | that force was beyond what the hand's motors can produce: a solver transient, left out of learning |
//!
//! Version 1 stored the cells as ideal newtons (f64); such files are refused with the version
//! they carry, since their features are not what the real sensor reports.
//!
//! The file's key-value metadata `tactus.dataset` holds a JSON [`DatasetMeta`]: schema version,
//! Tactus version, hand, joint names, pad layouts, the collection's parameters, and the world's
//! fingerprints (see [`DatasetMeta::world`]).
//!
//! # Incremental writing
//! A collection writes its trials as they finish into part files beside the dataset
//! (`<file>.parts/part-NNNNN.parquet`, each written whole and renamed into place), so an
//! interrupted collection keeps every finished trial; rerunning it resumes, and
//! [`IncrementalWriter::finish`] merges everything into the dataset file.
use std::collections::{BTreeMap, HashMap};
use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{
    Array, ArrayRef, BooleanArray, FixedSizeListArray, Float64Array, RecordBatch, StringArray,
    UInt16Array, UInt32Array, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use serde::{Deserialize, Serialize};
use tactus_core::{
    Approach, Configuration, GraspRecord, JointState, Outcome, Pose, TactileArray, TactileFrame,
    TactileLayout, TrialId, Verdict,
};

use crate::error::IoError;
pub use crate::trial_set::TrialSet;

/// Layout version of the dataset files this build writes and reads.
pub const SCHEMA_VERSION: u32 = 2;
const META_KEY: &str = "tactus.dataset";
const FORMAT: &str = "Tactus grasp dataset (Parquet)";

/// What a dataset file says about itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetMeta {
    pub schema_version: u32,
    pub tactus_version: String,
    pub hand: String,
    /// Names of the joints, in the order of the joint columns.
    pub joints: Vec<String>,
    /// The pads, in the order of the tactile columns.
    pub pads: Vec<TactileLayout>,
    /// The parameters of the collection that made the data (seed, protocol configuration).
    /// Trials of one dataset all come from the same parameters.
    pub collection: serde_json::Value,
    /// Fingerprints of the world that made the data, by name (`protocol`, `hand:sdh`,
    /// `object:mug`, ...): the collection's parameters do not say what the hand and object
    /// files held, so an edited object file would otherwise resume into a dataset of its old
    /// shape. A dataset extended with new objects gains their entries; an entry present on both
    /// sides must agree. Files written before this field read as an empty map.
    #[serde(default)]
    pub world: BTreeMap<String, String>,
}

impl DatasetMeta {
    /// Metadata for a new dataset of `hand` with these joints, pads and collection parameters.
    pub fn new(
        hand: &str,
        joints: Vec<String>,
        pads: Vec<TactileLayout>,
        collection: serde_json::Value,
    ) -> Self {
        Self {
            schema_version: SCHEMA_VERSION,
            tactus_version: env!("CARGO_PKG_VERSION").into(),
            hand: hand.into(),
            joints,
            pads,
            collection,
            world: BTreeMap::new(),
        }
    }

    /// This metadata with the world fingerprints `world` (see [`DatasetMeta::world`]).
    pub fn with_world(mut self, world: BTreeMap<String, String>) -> Self {
        self.world = world;
        self
    }

    /// The fingerprints both sides have and that differ.
    pub fn world_conflicts(&self, other: &DatasetMeta) -> Vec<String> {
        self.world
            .iter()
            .filter(|(k, v)| other.world.get(*k).is_some_and(|o| o != *v))
            .map(|(k, _)| k.clone())
            .collect()
    }

    /// Whether records of `other` can join a dataset with this metadata, or why not.
    /// Takes in the world fingerprints of `other`, the metadata of the file `path` that is
    /// joined to this dataset, after checking that it comes from the same collection (an error
    /// naming `path` otherwise). Objects collected before keep their fingerprints.
    fn absorb(&mut self, other: &DatasetMeta, path: &Path) -> Result<(), IoError> {
        other
            .check_compatible(self)
            .map_err(|why| IoError::Incompatible {
                path: path.to_path_buf(),
                why,
            })?;
        for (k, v) in &other.world {
            self.world.entry(k.clone()).or_insert_with(|| v.clone());
        }
        Ok(())
    }

    fn check_compatible(&self, other: &DatasetMeta) -> Result<(), String> {
        let same = self.schema_version == other.schema_version
            && self.hand == other.hand
            && self.joints == other.joints
            && self.pads == other.pads
            && self.collection == other.collection;
        if !same {
            return Err(
                "was written by a collection with other parameters (hand, pads or \
                        protocol)"
                    .into(),
            );
        }
        let changed = self.world_conflicts(other);
        if !changed.is_empty() {
            return Err(format!(
                "was written with other world files or protocol ({} changed since)",
                changed.join(", ")
            ));
        }
        Ok(())
    }
}

/// A dataset in memory.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    pub meta: DatasetMeta,
    pub records: Vec<GraspRecord>,
}

fn format_err(path: &Path, reason: impl Into<String>) -> IoError {
    IoError::Format {
        path: path.into(),
        format: FORMAT,
        reason: reason.into(),
    }
}

fn content_err(path: &Path, what: impl Into<String>) -> IoError {
    IoError::Content {
        path: path.into(),
        what: what.into(),
    }
}

fn tactile_column(pad: &TactileLayout) -> String {
    format!("tactile_{}", pad.name)
}

fn item() -> Arc<Field> {
    Arc::new(Field::new("item", DataType::Float64, false))
}

fn list_type(size: usize) -> DataType {
    DataType::FixedSizeList(item(), size as i32)
}

fn count_item() -> Arc<Field> {
    Arc::new(Field::new("item", DataType::UInt16, false))
}

fn counts_type(size: usize) -> DataType {
    DataType::FixedSizeList(count_item(), size as i32)
}

fn schema(meta: &DatasetMeta) -> Result<Schema, serde_json::Error> {
    let nj = meta.joints.len();
    let mut fields = vec![
        Field::new("trial_seed", DataType::UInt64, false),
        Field::new("trial_index", DataType::UInt64, false),
        Field::new("hand", DataType::Utf8, false),
        Field::new("object", DataType::Utf8, false),
        Field::new("configuration", DataType::Utf8, false),
        Field::new("approach", DataType::Utf8, false),
        Field::new("seed_grasp", DataType::UInt32, false),
        Field::new("planned_pose", list_type(7), false),
        Field::new("true_pose", list_type(7), false),
        Field::new("tracked_pose", list_type(7), false),
        Field::new("approach_angle", DataType::Float64, false),
        Field::new("joint_position", list_type(nj), false),
        Field::new("joint_velocity", list_type(nj), false),
        Field::new("joint_effort", list_type(nj), false),
    ];
    for pad in &meta.pads {
        fields.push(Field::new(
            tactile_column(pad),
            counts_type(pad.cells()),
            false,
        ));
    }
    fields.extend([
        Field::new("verdict", DataType::Utf8, false),
        Field::new("stable", DataType::Boolean, false),
        Field::new("slip", DataType::Float64, false),
        Field::new("rotation", DataType::Float64, false),
        Field::new("peak_contact_force", DataType::Float64, false),
        Field::new("solver_spike", DataType::Boolean, false),
    ]);
    let json = serde_json::to_string(meta)?;
    Ok(Schema::new_with_metadata(
        fields,
        HashMap::from([(META_KEY.to_string(), json)]),
    ))
}

/// A fixed-size list column of `size` values a row, over `values` (of item field `item`).
fn list_of(
    item: Arc<Field>,
    values: ArrayRef,
    size: usize,
) -> Result<ArrayRef, arrow_schema::ArrowError> {
    Ok(Arc::new(FixedSizeListArray::try_new(
        item,
        size as i32,
        values,
        None,
    )?))
}

fn fixed_list(values: Vec<f64>, size: usize) -> Result<ArrayRef, arrow_schema::ArrowError> {
    list_of(item(), Arc::new(Float64Array::from(values)), size)
}

fn counts_list(values: Vec<u16>, size: usize) -> Result<ArrayRef, arrow_schema::ArrowError> {
    list_of(count_item(), Arc::new(UInt16Array::from(values)), size)
}

/// The cells of pad `k` of every record as counts, or an error naming the first cell that is
/// not one (a reading in newtons, say).
fn counts_of(path: &Path, records: &[GraspRecord], k: usize) -> Result<Vec<u16>, IoError> {
    let mut out = Vec::new();
    for r in records {
        for (c, &v) in r.tactile.arrays[k].cells().iter().enumerate() {
            if !(v.fract() == 0.0 && (0.0..=f64::from(u16::MAX)).contains(&v)) {
                return Err(content_err(
                    path,
                    format!(
                        "trial {} of {}: pad {k} cell {c} holds {v}, not a sensor count",
                        r.trial.index, r.object
                    ),
                ));
            }
            out.push(v as u16);
        }
    }
    Ok(out)
}

/// Checks that every record fits the metadata's joints and pads.
fn check_records(path: &Path, meta: &DatasetMeta, records: &[GraspRecord]) -> Result<(), IoError> {
    for r in records {
        let what = |m: String| {
            content_err(
                path,
                format!("trial {} of {}: {m}", r.trial.index, r.object),
            )
        };
        if r.hand != meta.hand {
            return Err(what(format!(
                "hand {} differs from the dataset's {}",
                r.hand, meta.hand
            )));
        }
        let nj = meta.joints.len();
        if r.joints.position.len() != nj
            || r.joints.velocity.len() != nj
            || r.joints.effort.len() != nj
        {
            return Err(what(format!("expected {nj} joint values")));
        }
        r.tactile
            .check_layout(&meta.pads)
            .map_err(|e| what(e.to_string()))?;
    }
    Ok(())
}

fn batch(path: &Path, meta: &DatasetMeta, records: &[GraspRecord]) -> Result<RecordBatch, IoError> {
    check_records(path, meta, records)?;
    let nj = meta.joints.len();
    let strings = |f: &dyn Fn(&GraspRecord) -> &str| -> ArrayRef {
        Arc::new(StringArray::from_iter_values(records.iter().map(f)))
    };
    let floats = |f: &dyn Fn(&GraspRecord) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(records.iter().map(f)))
    };
    let flat =
        |f: &dyn Fn(&GraspRecord) -> Vec<f64>| records.iter().flat_map(f).collect::<Vec<_>>();
    let arrow = |e: arrow_schema::ArrowError| content_err(path, e.to_string());
    let mut columns: Vec<ArrayRef> = vec![
        Arc::new(UInt64Array::from_iter_values(
            records.iter().map(|r| r.trial.seed),
        )),
        Arc::new(UInt64Array::from_iter_values(
            records.iter().map(|r| r.trial.index),
        )),
        strings(&|r| r.hand.as_str()),
        strings(&|r| r.object.as_str()),
        strings(&|r| r.configuration.as_str()),
        strings(&|r| r.approach.as_str()),
        Arc::new(UInt32Array::from_iter_values(
            records.iter().map(|r| r.seed_grasp),
        )),
        fixed_list(flat(&|r| r.planned_pose.to_vec7().to_vec()), 7).map_err(arrow)?,
        fixed_list(flat(&|r| r.true_pose.to_vec7().to_vec()), 7).map_err(arrow)?,
        fixed_list(flat(&|r| r.tracked_pose.to_vec7().to_vec()), 7).map_err(arrow)?,
        floats(&|r| r.approach_angle),
        fixed_list(flat(&|r| r.joints.position.clone()), nj).map_err(arrow)?,
        fixed_list(flat(&|r| r.joints.velocity.clone()), nj).map_err(arrow)?,
        fixed_list(flat(&|r| r.joints.effort.clone()), nj).map_err(arrow)?,
    ];
    for (k, pad) in meta.pads.iter().enumerate() {
        let cells = counts_of(path, records, k)?;
        columns.push(counts_list(cells, pad.cells()).map_err(arrow)?);
    }
    columns.extend([
        strings(&|r| r.outcome.verdict.as_str()),
        Arc::new(BooleanArray::from_iter(
            records.iter().map(|r| Some(r.outcome.is_stable())),
        )) as ArrayRef,
        floats(&|r| r.outcome.slip),
        floats(&|r| r.outcome.rotation),
        floats(&|r| r.outcome.peak_contact_force),
        Arc::new(BooleanArray::from_iter(
            records.iter().map(|r| Some(r.outcome.solver_spike)),
        )) as ArrayRef,
    ]);
    let schema = schema(meta).map_err(|e| content_err(path, e.to_string()))?;
    RecordBatch::try_new(Arc::new(schema), columns).map_err(arrow)
}

/// Writes `records` to `path` atomically (see [`crate::atomic`]), in row groups of
/// [`ROW_GROUP_ROWS`] rows.
pub fn write(path: &Path, meta: &DatasetMeta, records: &[GraspRecord]) -> Result<(), IoError> {
    let mut chunks = records.chunks(BATCH_ROWS);
    write_chunks(path, meta, || Ok(chunks.next()))?;
    Ok(())
}

/// The writer's settings for a dataset of `schema`.
///
/// Columns of floats are written without a dictionary: poses, joint states and outcomes
/// hardly repeat a value, so a dictionary only grows (by a value and a hash-table entry for
/// nearly every value, until the row group ends) and the file is no smaller for it. Counts,
/// names and verdicts repeat and keep theirs.
fn writer_properties(schema: &Schema) -> Result<WriterProperties, parquet::errors::ParquetError> {
    let columns = parquet::arrow::ArrowSchemaConverter::new().convert(schema)?;
    let mut builder = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_created_by(format!("tactus {}", env!("CARGO_PKG_VERSION")))
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
        .set_data_page_size_limit(PAGE_BYTES)
        .set_data_page_row_count_limit(PAGE_ROWS);
    for column in columns.columns() {
        if column.physical_type() == parquet::basic::Type::DOUBLE {
            builder = builder.set_column_dictionary_enabled(column.path().clone(), false);
        }
    }
    Ok(builder.build())
}

/// Rows of a row group. The Parquet writer keeps a row group's encoded pages in memory until
/// the group is full, so one group for the whole file made memory grow with the trials; with
/// fixed groups a write holds one group's pages (a few hundred bytes a trial), whatever the
/// dataset's size. Files of one large group (written before) read as well.
const ROW_GROUP_ROWS: usize = 1024;

/// Bytes of a data page: the writer collects a page's values and levels (a pad's column holds
/// hundreds of values a trial) before it encodes them, so the default of 1 MiB a column let
/// memory grow for the first thousand trials.
const PAGE_BYTES: usize = 64 * 1024;

/// Rows of a data page at most. [`PAGE_BYTES`] alone does not bound a page of a
/// dictionary-encoded column: the writer compares the limit with the page's *encoded* size,
/// a few bits a value for a pad's counts (mostly zeros, few distinct values), while it holds
/// every value's dictionary index as 8 bytes until the page is cut. A page of a pad's
/// column of the SDH then took hundreds of trials: at 1000 trials the indices held 4.5 MB
/// (heaptrack of a merge), most of what a collection's and a merge's memory grew by from 100
/// to 1000 trials. Cut by rows, a page holds one batch of trials.
const PAGE_ROWS: usize = BATCH_ROWS;

/// Rows of the batches handed to the Parquet writer, and decoded at a time by a streaming
/// read. A batch holds its records decoded (several kB a trial with the pads' cells), so a
/// batch far smaller than a row group keeps a write, and a merge holding a batch of each of
/// its files, small. Every write cuts the rows into these batches from the first row on, so the
/// pages, and the file, come out the same however the rows were handed over (all at once, or
/// streamed from shards): a merge gives the one machine's bytes.
const BATCH_ROWS: usize = 64;

/// [`write`] of the records `next` yields one at a time, holding at most [`BATCH_ROWS`] of
/// them decoded and one row group encoded. The same bytes as [`write`] of them all. Returns
/// the number of records.
fn write_streamed(
    path: &Path,
    meta: &DatasetMeta,
    mut next: impl FnMut() -> Result<Option<GraspRecord>, IoError>,
) -> Result<usize, IoError> {
    let mut done = false;
    write_chunks(path, meta, || {
        let mut chunk = Vec::with_capacity(BATCH_ROWS);
        while !done && chunk.len() < BATCH_ROWS {
            match next()? {
                Some(r) => chunk.push(r),
                None => done = true,
            }
        }
        Ok((!chunk.is_empty()).then_some(chunk))
    })
}

/// Writes the chunks (of [`BATCH_ROWS`] records each, but the last) that `next` yields to
/// `path` atomically, in row groups of [`ROW_GROUP_ROWS`]. Returns the number of records.
fn write_chunks<C: AsRef<[GraspRecord]>>(
    path: &Path,
    meta: &DatasetMeta,
    mut next: impl FnMut() -> Result<Option<C>, IoError>,
) -> Result<usize, IoError> {
    let schema = Arc::new(schema(meta).map_err(|e| content_err(path, e.to_string()))?);
    let parquet = |e: parquet::errors::ParquetError| content_err(path, e.to_string());
    let mut count = 0;
    crate::atomic::write_with(path, |file| {
        let properties = writer_properties(&schema).map_err(parquet)?;
        let mut writer = ArrowWriter::try_new(file, schema, Some(properties)).map_err(parquet)?;
        while let Some(chunk) = next()? {
            let chunk = chunk.as_ref();
            count += chunk.len();
            writer.write(&batch(path, meta, chunk)?).map_err(parquet)?;
        }
        if count == 0 {
            // An empty dataset still has its schema and metadata.
            writer.write(&batch(path, meta, &[])?).map_err(parquet)?;
        }
        Ok(writer.into_inner().map_err(parquet)?)
    })?;
    Ok(count)
}

fn column<'a, T: 'static>(path: &Path, b: &'a RecordBatch, name: &str) -> Result<&'a T, IoError> {
    b.column_by_name(name)
        .ok_or_else(|| format_err(path, format!("missing column {name}")))?
        .as_any()
        .downcast_ref::<T>()
        .ok_or_else(|| format_err(path, format!("column {name} has the wrong type")))
}

/// Row `i` of a fixed-size list column of `size` values of arrow type `A`, as f64.
fn typed_row<A>(
    path: &Path,
    b: &RecordBatch,
    name: &str,
    size: usize,
    i: usize,
) -> Result<Vec<f64>, IoError>
where
    A: arrow_array::types::ArrowPrimitiveType,
    A::Native: Into<f64>,
{
    let col = column::<FixedSizeListArray>(path, b, name)?;
    if col.value_length() as usize != size {
        return Err(format_err(
            path,
            format!(
                "column {name} holds {} values a row, expected {size}",
                col.value_length()
            ),
        ));
    }
    let row = col.value(i);
    let values = row
        .as_any()
        .downcast_ref::<arrow_array::PrimitiveArray<A>>()
        .ok_or_else(|| {
            let ty = A::DATA_TYPE;
            format_err(path, format!("column {name} does not hold {ty} values"))
        })?;
    Ok(values.values().iter().map(|&v| v.into()).collect())
}

/// Row `i` of a fixed-size list column of `size` f64 values, every one finite (a NaN joint
/// angle would otherwise reach the features and the models unannounced).
fn list_row(
    path: &Path,
    b: &RecordBatch,
    name: &str,
    size: usize,
    i: usize,
) -> Result<Vec<f64>, IoError> {
    let values = typed_row::<arrow_array::types::Float64Type>(path, b, name, size, i)?;
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(values),
        Some(k) => Err(content_err(
            path,
            format!("row {i}: {name}[{k}] is {}, not a finite number", values[k]),
        )),
    }
}

/// Row `i` of a fixed-size list column of `size` counts, as f64.
fn counts_row(
    path: &Path,
    b: &RecordBatch,
    name: &str,
    size: usize,
    i: usize,
) -> Result<Vec<f64>, IoError> {
    typed_row::<arrow_array::types::UInt16Type>(path, b, name, size, i)
}

fn parse_named<T>(
    path: &Path,
    what: &str,
    s: &str,
    parse: fn(&str) -> Option<T>,
    row: usize,
) -> Result<T, IoError> {
    parse(s).ok_or_else(|| content_err(path, format!("row {row}: unknown {what} {s:?}")))
}

/// Row `i` of the pose column `name`: the position, then the orientation (w, x, y, z).
fn pose_row(path: &Path, b: &RecordBatch, name: &str, i: usize) -> Result<Pose, IoError> {
    let v = list_row(path, b, name, 7, i)?;
    Pose::from_arrays([v[0], v[1], v[2]], [v[3], v[4], v[5], v[6]])
        .map_err(|e| content_err(path, format!("row {i}: {name}: {e}")))
}

fn records_of(
    path: &Path,
    meta: &DatasetMeta,
    b: &RecordBatch,
) -> Result<Vec<GraspRecord>, IoError> {
    let nj = meta.joints.len();
    let seed = column::<UInt64Array>(path, b, "trial_seed")?;
    let index = column::<UInt64Array>(path, b, "trial_index")?;
    let hand = column::<StringArray>(path, b, "hand")?;
    let object = column::<StringArray>(path, b, "object")?;
    let configuration = column::<StringArray>(path, b, "configuration")?;
    let approach = column::<StringArray>(path, b, "approach")?;
    let seed_grasp = column::<UInt32Array>(path, b, "seed_grasp")?;
    let angle = column::<Float64Array>(path, b, "approach_angle")?;
    let verdict = column::<StringArray>(path, b, "verdict")?;
    let slip = column::<Float64Array>(path, b, "slip")?;
    let rotation = column::<Float64Array>(path, b, "rotation")?;
    let peak = column::<Float64Array>(path, b, "peak_contact_force")?;
    let spike = column::<BooleanArray>(path, b, "solver_spike")?;
    let mut out = Vec::with_capacity(b.num_rows());
    for i in 0..b.num_rows() {
        let mut arrays = Vec::with_capacity(meta.pads.len());
        for pad in &meta.pads {
            let cells = counts_row(path, b, &tactile_column(pad), pad.cells(), i)?;
            arrays.push(
                TactileArray::from_cells(pad.width, pad.length, cells)
                    .map_err(|e| content_err(path, format!("row {i}: pad {}: {e}", pad.name)))?,
            );
        }
        let finite = |what: &str, v: f64| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(content_err(path, format!("row {i}: {what} is not finite")))
            }
        };
        out.push(GraspRecord {
            trial: TrialId {
                seed: seed.value(i),
                index: index.value(i),
            },
            hand: hand.value(i).to_string(),
            object: object.value(i).to_string(),
            configuration: parse_named(
                path,
                "configuration",
                configuration.value(i),
                Configuration::parse,
                i,
            )?,
            approach: parse_named(path, "approach", approach.value(i), Approach::parse, i)?,
            seed_grasp: seed_grasp.value(i),
            planned_pose: pose_row(path, b, "planned_pose", i)?,
            true_pose: pose_row(path, b, "true_pose", i)?,
            tracked_pose: pose_row(path, b, "tracked_pose", i)?,
            approach_angle: finite("approach_angle", angle.value(i))?,
            joints: JointState {
                position: list_row(path, b, "joint_position", nj, i)?,
                velocity: list_row(path, b, "joint_velocity", nj, i)?,
                effort: list_row(path, b, "joint_effort", nj, i)?,
            },
            tactile: TactileFrame { time: 0.0, arrays },
            outcome: Outcome {
                verdict: parse_named(path, "verdict", verdict.value(i), Verdict::parse, i)?,
                slip: finite("slip", slip.value(i))?,
                rotation: finite("rotation", rotation.value(i))?,
                peak_contact_force: finite("peak_contact_force", peak.value(i))?,
                solver_spike: spike.value(i),
            },
        });
    }
    Ok(out)
}

/// Reads a dataset, checking its schema version and every value. A dataset that does not
/// exist yet because its collection was interrupted (only its part files do) is an error that
/// says so, not a bare "No such file or directory" ([`read_collected`] reads such a one).
pub fn read(path: &Path) -> Result<Dataset, IoError> {
    let mut stream = RecordStream::open(path)?;
    let mut records = Vec::new();
    while let Some(r) = stream.next()? {
        records.push(r);
    }
    Ok(Dataset {
        meta: stream.meta,
        records,
    })
}

/// A dataset file's records one at a time, decoded [`BATCH_ROWS`] at a time, after its
/// metadata (checked as [`read`] checks it).
struct RecordStream {
    path: PathBuf,
    meta: DatasetMeta,
    reader: parquet::arrow::arrow_reader::ParquetRecordBatchReader,
    decoded: std::collections::VecDeque<GraspRecord>,
}

impl RecordStream {
    fn open(path: &Path) -> Result<Self, IoError> {
        let file = File::open(path).map_err(|e| {
            let parts = part_files(&part_dir(path)).map_or(0, |p| p.len());
            if e.kind() == std::io::ErrorKind::NotFound && parts > 0 {
                content_err(
                    path,
                    format!(
                        "is an unfinished collection: {parts} part files in {} and no dataset \
                         yet; rerun the collection to finish it (tactus data summary reads it \
                         as it is)",
                        part_dir(path).display()
                    ),
                )
            } else {
                IoError::io(path, e)
            }
        })?;
        let builder = ParquetRecordBatchReaderBuilder::try_new(file)
            .map_err(|e| format_err(path, e.to_string()))?;
        let json = builder.schema().metadata().get(META_KEY).ok_or_else(|| {
            format_err(
                path,
                format!("no {META_KEY} metadata: not a Tactus dataset"),
            )
        })?;
        let version: serde_json::Value =
            serde_json::from_str(json).map_err(|e| format_err(path, format!("metadata: {e}")))?;
        let found = version.get("schema_version").and_then(|v| v.as_u64());
        if found != Some(u64::from(SCHEMA_VERSION)) {
            return Err(IoError::Version {
                path: path.into(),
                format: FORMAT,
                found: found.map_or("none".into(), |v| v.to_string()),
                supported: SCHEMA_VERSION.to_string(),
            });
        }
        let meta: DatasetMeta = serde_json::from_value(version)
            .map_err(|e| format_err(path, format!("metadata: {e}")))?;
        let reader = builder
            .with_batch_size(BATCH_ROWS)
            .build()
            .map_err(|e| format_err(path, e.to_string()))?;
        Ok(Self {
            path: path.into(),
            meta,
            reader,
            decoded: Default::default(),
        })
    }

    fn next(&mut self) -> Result<Option<GraspRecord>, IoError> {
        while self.decoded.is_empty() {
            match self.reader.next() {
                None => return Ok(None),
                Some(b) => {
                    let b = b.map_err(|e| format_err(&self.path, e.to_string()))?;
                    self.decoded.extend(records_of(&self.path, &self.meta, &b)?);
                }
            }
        }
        Ok(self.decoded.pop_front())
    }
}

/// Key of a trial within a dataset: trials are identified by object and index.
fn key(r: &GraspRecord) -> (String, TrialId) {
    (r.object.clone(), r.trial)
}

/// Writes a collection as it goes, and resumes one that was interrupted.
#[derive(Debug)]
pub struct IncrementalWriter {
    path: PathBuf,
    parts: PathBuf,
    meta: DatasetMeta,
    next_part: usize,
    done: TrialSet,
}

impl IncrementalWriter {
    /// Opens `path` for a collection with `meta`. Trials already in `path` or in its part files
    /// count as done ([`IncrementalWriter::is_done`]); they must come from the same collection
    /// parameters, or this is an error that says so.
    pub fn open(path: &Path, mut meta: DatasetMeta) -> Result<Self, IoError> {
        let parts = part_dir(path);
        let mut done = TrialSet::default();
        let mut next_part = 0;
        let mut sources = Vec::new();
        if path.exists() {
            sources.push(path.to_path_buf());
        }
        let part_list = part_files(&parts)?;
        next_part += part_list.len();
        sources.extend(part_list);
        for file in &sources {
            let mut stream = RecordStream::open(file)?;
            meta.absorb(&stream.meta, file)?;
            while let Some(r) = stream.next()? {
                done.insert(&r.object, r.trial);
            }
        }
        Ok(Self {
            path: path.into(),
            parts,
            meta,
            next_part,
            done,
        })
    }

    /// Whether the trial `index` of `object` is already written.
    pub fn is_done(&self, object: &str, trial: TrialId) -> bool {
        self.done.contains(object, trial)
    }

    /// The trials already written (a copy: about a bit a trial).
    pub fn done(&self) -> TrialSet {
        self.done.clone()
    }

    /// Number of trials already written.
    pub fn done_count(&self) -> usize {
        self.done.len()
    }

    /// Writes a batch of finished trials as a new part file.
    pub fn append(&mut self, records: &[GraspRecord]) -> Result<(), IoError> {
        if records.is_empty() {
            return Ok(());
        }
        fs::create_dir_all(&self.parts).map_err(|e| IoError::io(&self.parts, e))?;
        let file = self
            .parts
            .join(format!("part-{:05}.parquet", self.next_part));
        write(&file, &self.meta, records)?;
        self.next_part += 1;
        for r in records {
            self.done.insert(&r.object, r.trial);
        }
        Ok(())
    }

    /// Merges the dataset file and all parts into the dataset file, trials ordered by object
    /// (as first seen) and index, and removes the parts. The files are streamed (see
    /// [`merge_files`]): memory does not grow with the trials.
    pub fn finish(self) -> Result<Finished, IoError> {
        let trials = merge_files(
            &self.path,
            &self.meta,
            &sources(&self.path)?,
            Repeats::LaterWins,
        )?;
        if self.parts.exists() {
            fs::remove_dir_all(&self.parts).map_err(|e| IoError::io(&self.parts, e))?;
        }
        Ok(Finished {
            meta: self.meta,
            trials,
        })
    }
}

/// What [`IncrementalWriter::finish`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Finished {
    /// The dataset's metadata.
    pub meta: DatasetMeta,
    /// Trials in the dataset.
    pub trials: usize,
}

/// The dataset file (when it exists) and its part files, in order.
fn sources(path: &Path) -> Result<Vec<PathBuf>, IoError> {
    let mut sources = Vec::new();
    if path.exists() {
        sources.push(path.to_path_buf());
    }
    sources.extend(part_files(&part_dir(path))?);
    Ok(sources)
}

/// How a merge treats a trial found in two of its files.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Repeats {
    /// The later file's copy wins (a trial rewritten by a resumed collection).
    LaterWins,
    /// An error naming the later file (the shards of a collection split its trials).
    Refuse,
}

fn repeated(path: &Path, r: &GraspRecord) -> IoError {
    content_err(
        path,
        format!(
            "trial {} of {} is in another shard too",
            r.trial.index, r.object
        ),
    )
}

/// A trial's place in a merged dataset: its object's rank, seed and index.
type SortKey = (usize, u64, u64);

/// The order of a merged dataset: objects as first seen over its files, then seed and index;
/// whether every file already lists its trials in that order, so that the files merge as
/// sorted streams; and where each file starts in it.
struct MergeOrder {
    objects: Vec<String>,
    sorted: bool,
    /// The key of each file's first trial (`None` for a file without trials).
    first: Vec<Option<SortKey>>,
}

impl MergeOrder {
    /// Reads `sources` once, a batch at a time (checking every value as [`read`] does).
    fn of(sources: &[PathBuf]) -> Result<Self, IoError> {
        let mut order = Self {
            objects: Vec::new(),
            sorted: true,
            first: Vec::with_capacity(sources.len()),
        };
        let mut local_orders = Vec::with_capacity(sources.len());
        for path in sources {
            let mut stream = RecordStream::open(path)?;
            let mut local: Vec<String> = Vec::new();
            let mut last: Option<SortKey> = None;
            let mut first = None;
            while let Some(r) = stream.next()? {
                if !order.objects.contains(&r.object) {
                    order.objects.push(r.object.clone());
                }
                // A rank, once given, never changes: the first key is final.
                first = first.or_else(|| Some(order.key(&r)));
                let rank = match local.iter().position(|o| *o == r.object) {
                    Some(i) => i,
                    None => {
                        local.push(r.object.clone());
                        local.len() - 1
                    }
                };
                let k = (rank, r.trial.seed, r.trial.index);
                order.sorted &= last.is_none_or(|l| l < k);
                last = Some(k);
            }
            order.first.push(first);
            local_orders.push(local);
        }
        // A file's own object order must agree with the merged one for its stream to be sorted.
        order.sorted &= local_orders
            .iter()
            .all(|l| l.windows(2).all(|w| order.rank(&w[0]) < order.rank(&w[1])));
        Ok(order)
    }

    fn rank(&self, object: &str) -> usize {
        self.objects
            .iter()
            .position(|x| x == object)
            .unwrap_or(usize::MAX)
    }

    fn key(&self, r: &GraspRecord) -> SortKey {
        (self.rank(&r.object), r.trial.seed, r.trial.index)
    }
}

/// An open file of a streamed merge: its place among the sources, its stream and the record
/// at its head.
struct Head {
    source: usize,
    stream: RecordStream,
    record: GraspRecord,
}

/// Writes the trials of `sources` to `out` with `meta`, each trial once (`repeats` says what a
/// trial in two files is), ordered by object (as first seen) and index. Returns the number of
/// trials.
///
/// Files that list their trials in that order (as a collection's parts, a shard or a merge
/// write them) are streamed: read twice a batch at a time, once for the order and once to
/// write, merged by their heads. A file is opened when the merge reaches its first trial and
/// closed after its last, so that the many part files of a long collection, which follow one
/// another, are open one or two at a time, and shards, which interleave, all at once: memory
/// holds a row group and a batch per open file, whatever the number of trials. Other files
/// are read whole.
fn merge_files(
    out: &Path,
    meta: &DatasetMeta,
    sources: &[PathBuf],
    repeats: Repeats,
) -> Result<usize, IoError> {
    let order = MergeOrder::of(sources)?;
    if !order.sorted {
        let mut records = Vec::new();
        let mut seen = TrialSet::default();
        for path in sources {
            for r in read(path)?.records {
                if repeats == Repeats::Refuse && !seen.insert(&r.object, r.trial) {
                    return Err(repeated(path, &r));
                }
                records.push(r);
            }
        }
        let records = ordered(records);
        write(out, meta, &records)?;
        return Ok(records.len());
    }
    let mut pending: Vec<(SortKey, usize)> = order
        .first
        .iter()
        .enumerate()
        .filter_map(|(i, k)| k.map(|k| (k, i)))
        .collect();
    // Latest first, so that the next file to open is the last one.
    pending.sort_by(|a, b| b.cmp(a));
    // Open files, by their place among the sources (a later copy of a trial wins).
    let mut open: Vec<Head> = Vec::new();
    write_streamed(out, meta, || {
        loop {
            let least = open.iter().map(|h| order.key(&h.record)).min();
            match pending.last() {
                Some(&(first, source)) if least.is_none_or(|l| first <= l) => {
                    pending.pop();
                    let mut stream = RecordStream::open(&sources[source])?;
                    if let Some(record) = stream.next()? {
                        let at = open.partition_point(|h| h.source < source);
                        open.insert(
                            at,
                            Head {
                                source,
                                stream,
                                record,
                            },
                        );
                    }
                }
                _ => break,
            }
        }
        let Some(least) = open.iter().map(|h| order.key(&h.record)).min() else {
            return Ok(None);
        };
        let mut taken: Option<GraspRecord> = None;
        let mut i = 0;
        while i < open.len() {
            if order.key(&open[i].record) != least {
                i += 1;
                continue;
            }
            let source = open[i].source;
            let r = match open[i].stream.next()? {
                Some(next) => {
                    i += 1;
                    std::mem::replace(&mut open[i - 1].record, next)
                }
                // Closed after its last trial (before the file is replaced, when it is one
                // of the sources).
                None => open.remove(i).record,
            };
            if taken.is_some() && repeats == Repeats::Refuse {
                return Err(repeated(&sources[source], &r));
            }
            taken = Some(r);
        }
        Ok(taken)
    })
}

/// `records`, each trial once (a later copy wins), ordered by object (as first seen) and
/// index.
fn ordered(records: impl IntoIterator<Item = GraspRecord>) -> Vec<GraspRecord> {
    let mut all: BTreeMap<(String, TrialId), GraspRecord> = BTreeMap::new();
    let mut order: Vec<String> = Vec::new();
    for r in records {
        if !order.contains(&r.object) {
            order.push(r.object.clone());
        }
        all.insert(key(&r), r);
    }
    let rank = |o: &str| order.iter().position(|x| x == o).unwrap_or(usize::MAX);
    let mut records: Vec<GraspRecord> = all.into_values().collect();
    records.sort_by_key(|r| (rank(&r.object), r.trial.seed, r.trial.index));
    records
}

/// The key of a shard in a dataset's collection parameters (`{"index": K, "count": N}`, as
/// `tactus sim collect --shard K/N` writes it).
pub const SHARD_KEY: &str = "shard";

/// What [`merge_shards`] joined.
#[derive(Debug, Clone, PartialEq)]
pub struct Merged {
    /// The merged dataset's metadata.
    pub meta: DatasetMeta,
    /// Trials written.
    pub trials: usize,
    /// Shards joined (N of K/N).
    pub shards: usize,
}

/// Joins the `N` shard datasets of one collection (each made by `--shard K/N`, every K once,
/// in any order) into `out`: the dataset one machine would have collected, byte for byte (the
/// same metadata without the shard, the same trials in the same order). Shards of different
/// collections (other parameters, hand, pads or world fingerprints), a missing or repeated
/// shard, or a trial found in two shards are errors that name the file.
///
/// The shards are streamed (see [`merge_files`]): memory holds a batch of records, one
/// record a shard and one row group being encoded, not the trials; a trial in two shards is
/// found where their streams meet.
pub fn merge_shards(out: &Path, shards: &[PathBuf]) -> Result<Merged, IoError> {
    let shard_of = |path: &Path, meta: &DatasetMeta| -> Result<(usize, usize), IoError> {
        let s = &meta.collection[SHARD_KEY];
        let field = |k: &str| s[k].as_u64().map(|v| v as usize);
        match (field("index"), field("count")) {
            (Some(k), Some(n)) if k >= 1 && k <= n => Ok((k, n)),
            _ => Err(content_err(
                path,
                "is not a shard of a collection (no shard K/N in its collection parameters)",
            )),
        }
    };
    let mut read_shards = Vec::with_capacity(shards.len());
    for path in shards {
        let meta = RecordStream::open(path)?.meta;
        let (k, n) = shard_of(path, &meta)?;
        read_shards.push((k, n, path.clone(), meta));
    }
    read_shards.sort_by_key(|(k, ..)| *k);
    let Some((_, n, first_path, first)) = read_shards.first() else {
        return Err(content_err(out, "no shards to merge"));
    };
    let n = *n;
    let strip = |meta: &DatasetMeta| {
        let mut m = meta.clone();
        if let Some(c) = m.collection.as_object_mut() {
            c.remove(SHARD_KEY);
        }
        m
    };
    let mut meta = strip(first);
    for (i, (k, count, path, shard_meta)) in read_shards.iter().enumerate() {
        if *count != n {
            return Err(content_err(
                path,
                format!(
                    "is shard {k}/{count}, but {} is a shard of {n}",
                    first_path.display()
                ),
            ));
        }
        if *k != i + 1 {
            let missing = if *k > i + 1 { i + 1 } else { *k };
            return Err(content_err(
                path,
                format!(
                    "shard {missing}/{n} is {}",
                    if *k > i + 1 { "missing" } else { "given twice" }
                ),
            ));
        }
        meta.absorb(&strip(shard_meta), path)?;
    }
    if read_shards.len() != n {
        return Err(content_err(
            out,
            format!(
                "{} of {n} shards given: shard {}/{n} is missing",
                read_shards.len(),
                read_shards.len() + 1
            ),
        ));
    }
    let sources: Vec<PathBuf> = read_shards.into_iter().map(|(.., path, _)| path).collect();
    let trials = merge_files(out, &meta, &sources, Repeats::Refuse)?;
    Ok(Merged {
        meta,
        trials,
        shards: n,
    })
}

/// What [`read_collected`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct Collected {
    pub data: Dataset,
    /// Part files of an unfinished collection that were read (0 for a finished dataset).
    pub parts: usize,
}

/// Reads `path` as a collection leaves it: the dataset file, merged with the part files of a
/// collection that was interrupted before it finished (then the file itself may not exist
/// yet). Nothing is written: resuming the collection merges the parts for good. Parts that
/// come from another collection than the file's are an error naming the part.
pub fn read_collected(path: &Path) -> Result<Collected, IoError> {
    let sources = sources(path)?;
    let Some(first) = sources.first() else {
        return Err(IoError::io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                "no such dataset, and no part files of an unfinished collection beside it",
            ),
        ));
    };
    let first = read(first)?;
    let mut meta = first.meta;
    let mut records = first.records;
    for file in &sources[1..] {
        let d = read(file)?;
        meta.absorb(&d.meta, file)?;
        records.extend(d.records);
    }
    let parts = sources.len() - usize::from(path.exists());
    Ok(Collected {
        data: Dataset {
            meta,
            records: ordered(records),
        },
        parts,
    })
}

/// The directory of `path`'s part files (`<file>.parts`).
pub fn part_dir(path: &Path) -> PathBuf {
    let mut name = path
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".parts");
    path.with_file_name(name)
}

fn part_files(dir: &Path) -> Result<Vec<PathBuf>, IoError> {
    if !dir.exists() {
        return Ok(Vec::new());
    }
    let mut files: Vec<PathBuf> = fs::read_dir(dir)
        .map_err(|e| IoError::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("parquet"))
        .collect();
    files.sort();
    Ok(files)
}
