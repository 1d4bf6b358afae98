//! The data paths of `tactus stability`: a grasp dataset (Parquet, from `tactus sim collect` or
//! a real hand) or a user's numeric CSV table with named label and feature columns, into a
//! [`Dataset`]; and a trained model's probabilities for a file, written as a new CSV file.
//!
//! Every refusal is an [`ExperimentError`] naming the file and what is wrong: a missing
//! column, a label that is not 0/1, a non-finite value (the CSV reader refuses NaN), a dataset
//! of several objects given to a per-object model, a model whose feature layout is not the
//! data's.
use std::path::{Path, PathBuf};

use tactus_core::GraspRecord;
use tactus_grasp::features::FeatureLayout;
use tactus_grasp::stability::{Dataset, StabilityModel, StabilityParams, Variant};
use tactus_io::{csv, dataset};

use crate::error::ExperimentError;

/// Where a stability data set comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// Grasp records: paper 001's features of `variant`, for one object (`None`: the file must
    /// hold only one).
    Grasps {
        path: PathBuf,
        object: Option<String>,
        variant: Variant,
    },
    /// A table, CSV or Parquet (by the extension; [`csv::read_any_table`]): `label` is a column
    /// of two values, `stable_value` the one that means a
    /// stable grasp (`1`, `yes`, `held`: compared as numbers when both are numbers, else as
    /// text); the features are the columns named in `features` and, after them, every other
    /// column whose name starts with one of `prefixes`. Other columns are ignored. With `group` (a
    /// column such as `object`), cross-validation holds whole groups out.
    Table {
        path: PathBuf,
        label: String,
        stable_value: String,
        features: Vec<String>,
        prefixes: Vec<String>,
        group: Option<String>,
    },
}

/// Whether a path names a CSV table (by its extension) rather than a Parquet grasp dataset.
pub fn is_csv(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"))
}

/// Whether a path names a Parquet file (by its extension).
pub fn is_parquet(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("parquet"))
}

fn content(path: &Path, what: String) -> ExperimentError {
    ExperimentError::File(tactus_io::IoError::Content {
        path: path.into(),
        what,
    })
}

/// The records of `object` in `records`, or all of them when the file holds one object only.
pub fn one_object(
    path: &Path,
    records: Vec<GraspRecord>,
    object: Option<&str>,
) -> Result<Vec<GraspRecord>, ExperimentError> {
    let mut objects: Vec<&str> = records.iter().map(|r| r.object.as_str()).collect();
    objects.sort_unstable();
    objects.dedup();
    let list = objects.join(", ");
    match object {
        Some(o) if !objects.contains(&o) => Err(content(
            path,
            format!("no grasps of object {o:?}; the file holds {list}"),
        )),
        Some(o) => Ok(records.into_iter().filter(|r| r.object == o).collect()),
        None if objects.len() > 1 => Err(content(
            path,
            format!(
                "grasps of several objects ({list}); paper 001's models are per object: name \
                 one with --object"
            ),
        )),
        None if objects.is_empty() => Err(content(path, "no grasp records".into())),
        None => Ok(records),
    }
}

fn feature_columns(
    table: &csv::Table,
    features: &[String],
    prefixes: &[String],
    label: Option<&str>,
) -> Vec<String> {
    let mut out = features.to_vec();
    for p in prefixes {
        for c in table.columns() {
            if c.starts_with(p) && Some(c.as_str()) != label && !out.contains(c) {
                out.push(c.clone());
            }
        }
    }
    out
}

/// Loads the data set of `source`.
pub fn load(source: &Source, params: &StabilityParams) -> Result<Dataset, ExperimentError> {
    Ok(load_listing_ignored(source, params)?.0)
}

/// [`load`], and the table's columns that are neither the label, the group nor a feature, in
/// file order (none for a grasp dataset), so a user sees once what the model did not read.
pub fn load_listing_ignored(
    source: &Source,
    params: &StabilityParams,
) -> Result<(Dataset, Vec<String>), ExperimentError> {
    match source {
        Source::Grasps {
            path,
            object,
            variant,
        } => {
            let records = one_object(path, dataset::read(path)?.records, object.as_deref())?;
            Ok((
                Dataset::for_variant(&records, *variant, params)?,
                Vec::new(),
            ))
        }
        Source::Table {
            path,
            label,
            stable_value,
            features,
            prefixes,
            group,
        } => {
            let table = csv::read_any_table(path)?;
            let features = feature_columns(&table, features, prefixes, Some(label));
            // Text columns (an object's name, a verdict) may be in the file; the features used
            // must be numbers throughout.
            for name in &features {
                table.numeric_index(name)?;
            }
            if let Some(g) = group
                && (g == label || features.contains(g))
            {
                return Err(content(
                    path,
                    format!("the group column {g:?} cannot also be the label or a feature"),
                ));
            }
            let rows = with_label_as_01(&table, path, label, stable_value)?;
            let d = Dataset::from_table(
                &path.display().to_string(),
                table.columns(),
                &rows,
                label,
                &features,
            )?;
            let ignored = table
                .columns()
                .iter()
                .filter(|c| *c != label && Some(*c) != group.as_ref() && !features.contains(c))
                .cloned()
                .collect();
            let d = match group {
                Some(g) => {
                    let j = table.column_index(g)?;
                    let names: Vec<String> = table.fields().iter().map(|f| f[j].clone()).collect();
                    d.with_groups(&names)?
                }
                None => d,
            };
            Ok((d, ignored))
        }
    }
}

/// The table's rows with the label column as 1 (the field is `stable_value`) or 0 (the other
/// value). The column must hold exactly those two values, or one of them: anything else (a
/// third value, a typo) is refused, naming the values found.
fn with_label_as_01(
    table: &csv::Table,
    path: &Path,
    label: &str,
    stable_value: &str,
) -> Result<Vec<Vec<f64>>, ExperimentError> {
    let j = table.column_index(label)?;
    let same = |field: &str| match (field.parse::<f64>(), stable_value.parse::<f64>()) {
        (Ok(a), Ok(b)) => a == b,
        _ => field == stable_value,
    };
    let mut others: Vec<&str> = Vec::new();
    for f in table.fields() {
        let v = f[j].as_str();
        if !same(v) && !others.contains(&v) {
            others.push(v);
        }
    }
    if others.len() > 1 {
        return Err(content(
            path,
            format!(
                "label column {label:?} holds {} values other than the stable value \
                 {stable_value:?} ({}): it must hold two (name the stable one with \
                 --stable-value)",
                others.len(),
                others.join(", ")
            ),
        ));
    }
    Ok(table
        .rows()
        .iter()
        .zip(table.fields())
        .map(|(row, fields)| {
            let mut row = row.clone();
            row[j] = f64::from(u8::from(same(&fields[j])));
            row
        })
        .collect())
}

/// A table of predictions, ready to write as CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct Predictions {
    pub columns: Vec<String>,
    /// Rows of already formatted fields.
    pub rows: Vec<Vec<String>>,
    /// `P(stable)` by row.
    pub probabilities: Vec<f64>,
}

/// Name of the added column.
pub const PROBABILITY_COLUMN: &str = "p_stable";

/// `model`'s `P(stable)` for every row of `data`: a CSV table gets the column
/// [`PROBABILITY_COLUMN`] appended to its own, a grasp dataset gives one row per record (trial,
/// object, configuration, observed outcome, probability). A per-object model refuses grasps of
/// another object; `object` keeps only that object's grasps.
pub fn predict(
    model: &StabilityModel,
    data: &Path,
    object: Option<&str>,
) -> Result<Predictions, ExperimentError> {
    match model.layout() {
        FeatureLayout::Columns { names } => {
            // A Parquet file is read as a table here: a grasp dataset lacks the model's columns,
            // which the table reader then names.
            if !is_csv(data) && !is_parquet(data) {
                return Err(content(
                    data,
                    format!(
                        "the model reads the table columns {}; give it a CSV or Parquet table \
                         with them",
                        names.join(", ")
                    ),
                ));
            }
            predict_table(model, names, data)
        }
        FeatureLayout::Grasp { spec, .. } => {
            if is_csv(data) {
                return Err(content(
                    data,
                    "the model reads grasp records (tactile pads and pose); give it a grasp \
                     dataset (Parquet), not a CSV table"
                        .into(),
                ));
            }
            let mut records = dataset::read(data)?.records;
            if let Some(o) = object {
                records = one_object(data, records, Some(o))?;
            }
            if spec.objects.is_none()
                && let Some(r) = records.iter().find(|r| r.object != model.trained_on())
            {
                return Err(content(
                    data,
                    format!(
                        "the model was trained on {:?} only and cannot score grasps of {:?}; \
                         keep one object with --object",
                        model.trained_on(),
                        r.object
                    ),
                ));
            }
            predict_records(model, &records)
        }
    }
}

fn predict_table(
    model: &StabilityModel,
    names: &[String],
    path: &Path,
) -> Result<Predictions, ExperimentError> {
    let table = csv::read_any_table(path)?;
    let idx = names
        .iter()
        .map(|n| table.numeric_index(n))
        .collect::<Result<Vec<_>, _>>()?;
    let mut columns = table.columns().to_vec();
    if columns.iter().any(|c| c == PROBABILITY_COLUMN) {
        return Err(content(
            path,
            format!("already has a column {PROBABILITY_COLUMN:?}"),
        ));
    }
    columns.push(PROBABILITY_COLUMN.into());
    let mut x = vec![0.0; idx.len()];
    let mut rows = Vec::with_capacity(table.rows().len());
    let mut probabilities = Vec::with_capacity(table.rows().len());
    for (row, fields) in table.rows().iter().zip(table.fields()) {
        for (v, &j) in x.iter_mut().zip(&idx) {
            *v = row[j];
        }
        let p = model.predict_features(&x)?;
        // The input's fields as written, then the probability.
        let mut out = fields.clone();
        out.push(p.to_string());
        rows.push(out);
        probabilities.push(p);
    }
    Ok(Predictions {
        columns,
        rows,
        probabilities,
    })
}

fn predict_records(
    model: &StabilityModel,
    records: &[GraspRecord],
) -> Result<Predictions, ExperimentError> {
    let columns = [
        "seed",
        "index",
        "object",
        "configuration",
        "stable",
        PROBABILITY_COLUMN,
    ]
    .map(String::from)
    .to_vec();
    let mut rows = Vec::with_capacity(records.len());
    let mut probabilities = Vec::with_capacity(records.len());
    for r in records {
        let p = model.predict(r)?;
        rows.push(vec![
            r.trial.seed.to_string(),
            r.trial.index.to_string(),
            r.object.clone(),
            r.configuration.as_str().to_string(),
            u8::from(r.outcome.is_stable()).to_string(),
            p.to_string(),
        ]);
        probabilities.push(p);
    }
    Ok(Predictions {
        columns,
        rows,
        probabilities,
    })
}

impl Predictions {
    /// The table as CSV text.
    pub fn to_csv(&self) -> Result<String, ExperimentError> {
        Ok(csv::to_string(&self.columns, &self.rows)?)
    }

    /// Writes the table to `out`, which must not be `input` (predictions go to a new file).
    pub fn write(&self, input: &Path, out: &Path) -> Result<(), ExperimentError> {
        let same = match (input.canonicalize(), out.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => input == out,
        };
        if same {
            return Err(ExperimentError::Params(format!(
                "{}: predictions go to a new file, not over their input",
                out.display()
            )));
        }
        Ok(csv::write(out, &self.columns, &self.rows)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stability::testdata;
    use crate::stability::testdata::small_params;
    use tactus_grasp::stability::{GridPoint, train};

    fn point() -> GridPoint {
        GridPoint {
            sigma_t: Some(2.0),
            sigma_a: Some(0.35),
            c: 0.1,
        }
    }

    #[test]
    fn an_exported_dataset_reads_back_as_a_table_to_learn_from() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("grasps.parquet");
        testdata::write_parquet(&file, &testdata::records(&["mug"], 30));
        let csv_file = dir.path().join("grasps.csv");
        tactus_io::export::write_csv(&dataset::read(&file).unwrap(), &csv_file).unwrap();
        let p = small_params();
        let table = |label: &str, features: &[&str], prefix: Option<&str>| Source::Table {
            path: csv_file.clone(),
            label: label.into(),
            stable_value: "1".into(),
            features: features.iter().map(|f| f.to_string()).collect(),
            prefixes: prefix.map(String::from).into_iter().collect(),
            group: None,
        };
        // The export's text columns (hand, object, verdict) are no obstacle.
        let d = load(&table("stable", &["approach_angle"], Some("tactile_")), &p).unwrap();
        assert_eq!(d.y.len(), 30);
        assert_eq!(d.x.n_cols(), 1 + 486);
        let model = train(&d, &point(), &p).unwrap();
        let pred = predict(&model, &csv_file, None).unwrap();
        // The input's fields as written, text included, then the probability.
        assert_eq!(pred.rows[0][3], "mug");
        // Using a text column as a feature names it and its first line.
        let e = load(&table("stable", &["object"], None), &p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("object") && e.contains("line 2"), "{e}");
    }

    #[test]
    fn grasp_datasets_per_object_train_and_predict() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("grasps.parquet");
        testdata::write_parquet(&file, &testdata::records(&["detergent_bottle", "mug"], 30));
        let p = small_params();
        let src = |object: Option<&str>| Source::Grasps {
            path: file.clone(),
            object: object.map(String::from),
            variant: Variant::TactilePose,
        };
        let e = load(&src(None), &p).unwrap_err().to_string();
        assert!(
            e.contains("several objects") && e.contains("--object"),
            "{e}"
        );
        let e = load(&src(Some("jug")), &p).unwrap_err().to_string();
        assert!(e.contains("no grasps of object \"jug\""), "{e}");
        let d = load(&src(Some("mug")), &p).unwrap();
        assert_eq!(d.y.len(), 30);
        let model = train(&d, &point(), &p).unwrap();
        // Other objects' grasps are refused by a per-object model, unless filtered out.
        let e = predict(&model, &file, None).unwrap_err().to_string();
        assert!(e.contains("trained on \"mug\" only"), "{e}");
        let pred = predict(&model, &file, Some("mug")).unwrap();
        assert_eq!(pred.rows.len(), 30);
        assert_eq!(pred.columns.last().unwrap(), PROBABILITY_COLUMN);
        let out = dir.path().join("out.csv");
        pred.write(&file, &out).unwrap();
        // The predictions read back as a table: names as text, the probability a number.
        let back = csv::read_table(&out).unwrap();
        assert_eq!(back.column(PROBABILITY_COLUMN).unwrap(), pred.probabilities);
        assert!(back.numeric_index("object").is_err());
        let text = std::fs::read_to_string(&out).unwrap();
        assert_eq!(text.lines().count(), 31);
        assert!(pred.write(&file, &file).is_err());
        // A grasp model cannot read a table.
        let table = dir.path().join("t.csv");
        std::fs::write(&table, "a,b\n1,2\n").unwrap();
        assert!(predict(&model, &table, None).is_err());
    }

    fn write_table(path: &Path, rows: usize, nan_at: Option<usize>) {
        let mut s = String::from("id,cell_0,cell_1,stable\n");
        for i in 0..rows {
            let a = (i as f64 * 0.7).sin();
            let b = (i as f64 * 1.3).cos();
            let b = if nan_at == Some(i) {
                "NaN".to_string()
            } else {
                b.to_string()
            };
            let y = u8::from(a > 0.0);
            s.push_str(&format!("{i},{a},{b},{y}\n"));
        }
        std::fs::write(path, s).unwrap();
    }

    #[test]
    fn a_table_with_an_object_column_and_string_labels_is_learnt_from() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("public.csv");
        let mut text = String::from("object,outcome,e0,e1,note\n");
        for i in 0..40 {
            let slipped = i % 3 == 0;
            let e0 = if slipped { 0.2 } else { 0.9 } + 0.01 * i as f64;
            let outcome = if slipped { "slipped" } else { "held" };
            text.push_str(&format!("obj{},{outcome},{e0},{},x\n", i % 4, i % 7));
        }
        std::fs::write(&file, text).unwrap();
        let p = small_params();
        let src = |stable: &str| Source::Table {
            path: file.clone(),
            label: "outcome".into(),
            stable_value: stable.into(),
            features: vec![],
            prefixes: vec!["e".into()],
            group: None,
        };
        let d = load(&src("held"), &p).unwrap();
        assert_eq!((d.y.len(), d.n_stable(), d.x.n_cols()), (40, 26, 2));
        // Several prefixes: each column once, in the order the prefixes find them.
        let two = Source::Table {
            path: file.clone(),
            label: "outcome".into(),
            stable_value: "held".into(),
            features: vec![],
            prefixes: vec!["e1".into(), "e".into()],
            group: None,
        };
        match load(&two, &p).unwrap().layout {
            FeatureLayout::Columns { names } => assert_eq!(names, ["e1", "e0"]),
            other => panic!("a table's layout is its columns: {other:?}"),
        }
        // Grouped by object: each fold tests on objects its training set never saw.
        let grouped = Source::Table {
            path: file.clone(),
            label: "outcome".into(),
            stable_value: "held".into(),
            features: vec![],
            prefixes: vec!["e".into()],
            group: Some("object".into()),
        };
        let g = load(&grouped, &p).unwrap();
        let folds = tactus_grasp::stability::folds_for(
            &g,
            &StabilityParams {
                folds: 4,
                ..p.clone()
            },
        )
        .unwrap();
        let object = |i: usize| i % 4;
        for f in &folds {
            assert!(
                f.test
                    .iter()
                    .all(|&t| f.train.iter().all(|&r| object(r) != object(t)))
            );
        }
        // The other value as stable flips every label.
        assert_eq!(load(&src("slipped"), &p).unwrap().n_stable(), 14);
        // A stable value the column does not hold leaves two "other" values: refused.
        let e = load(&src("yes"), &p).unwrap_err().to_string();
        assert!(
            e.contains("outcome") && e.contains("held") && e.contains("slipped"),
            "{e}"
        );
    }

    #[test]
    fn csv_tables_with_named_columns() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("mine.csv");
        write_table(&file, 40, None);
        let p = small_params();
        let src = |features: &[&str], prefix: Option<&str>, label: &str| Source::Table {
            path: file.clone(),
            label: label.into(),
            stable_value: "1".into(),
            features: features.iter().map(|s| (*s).to_string()).collect(),
            prefixes: prefix.map(String::from).into_iter().collect(),
            group: None,
        };
        let d = load(&src(&[], Some("cell_"), "stable"), &p).unwrap();
        assert_eq!(d.x.n_cols(), 2);
        let e = load(&src(&["cell_9"], None, "stable"), &p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no column named \"cell_9\""), "{e}");
        let e = load(&src(&["cell_0"], None, "id"), &p)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("must hold two") && e.contains("--stable-value"),
            "{e}"
        );
        let model = train(&d, &point(), &p).unwrap();
        let pred = predict(&model, &file, None).unwrap();
        assert_eq!(pred.columns.len(), 5);
        let out = dir.path().join("scored.csv");
        pred.write(&file, &out).unwrap();
        let back = csv::read_table(&out).unwrap();
        let probs = back.column(PROBABILITY_COLUMN).unwrap();
        assert_eq!(probs, pred.probabilities);
        // A scored file already has the column; a table without the model's columns fails.
        assert!(predict(&model, &out, None).is_err());
        let other = dir.path().join("other.csv");
        std::fs::write(&other, "x,y\n1,2\n").unwrap();
        let e = predict(&model, &other, None).unwrap_err().to_string();
        assert!(e.contains("cell_0"), "{e}");
        // A grasp dataset for a table model.
        assert!(predict(&model, &dir.path().join("g.parquet"), None).is_err());
        // NaN is refused with the line and column.
        let nan = dir.path().join("nan.csv");
        write_table(&nan, 20, Some(4));
        let e = load(
            &Source::Table {
                path: nan,
                label: "stable".into(),
                stable_value: "1".into(),
                features: vec!["cell_0".into(), "cell_1".into()],
                prefixes: vec![],
                group: None,
            },
            &p,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("cell_1"), "{e}");
    }
}
