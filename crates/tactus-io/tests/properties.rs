//! Tactus's readers on random input: CSV tables, model files, datasets and recordings never
//! panic, whatever the bytes; a NaN or an infinity is refused with a typed error that says
//! where it is.
use std::path::Path;

use proptest::prelude::*;
use tactus_io::IoError;
use tactus_io::csv::{parse, to_string};
use tactus_io::model::{parse_json, save_json};

/// Tokens that are not finite numbers, as a user's file may hold them.
const NOT_FINITE: [&str; 9] = [
    "NaN", "nan", "inf", "-inf", "+inf", "Infinity", "1e999", "", "1,5",
];

fn table(header: &[String], rows: &[Vec<String>]) -> String {
    to_string(header, rows.iter()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Any bytes: a table or an error, and a table is rectangular.
    #[test]
    fn csv_parse_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        if let Ok(t) = parse(Path::new("random.csv"), &bytes[..]) {
            prop_assert_eq!(t.rows().len(), t.fields().len());
            for (r, f) in t.rows().iter().zip(t.fields()) {
                prop_assert_eq!(r.len(), t.columns().len());
                prop_assert_eq!(f.len(), t.columns().len());
            }
        }
    }

    /// Finite values read back exactly; one cell that is not a finite number is refused in its
    /// column only, by a `BadValue` naming the file, its line and the column.
    #[test]
    fn csv_refuses_non_finite_cells_where_they_are(
        values in prop::collection::vec(prop::collection::vec(-1e12f64..1e12, 3), 1..12),
        at in any::<prop::sample::Index>(),
        column in 0usize..3,
        token in prop::sample::select(NOT_FINITE.to_vec()),
    ) {
        let header: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let mut rows: Vec<Vec<String>> = values
            .iter()
            .map(|r| r.iter().map(f64::to_string).collect())
            .collect();
        let row = at.index(rows.len());
        let clean = parse(Path::new("t.csv"), table(&header, &rows).as_bytes()).unwrap();
        prop_assert_eq!(clean.column(&header[column]).unwrap(), values.iter().map(|r| r[column]).collect::<Vec<_>>());
        rows[row][column] = token.to_string();
        let t = parse(Path::new("t.csv"), table(&header, &rows).as_bytes()).unwrap();
        match t.numeric_index(&header[column]) {
            Err(IoError::BadValue { path, line, column: c, value, .. }) => {
                prop_assert_eq!(path, Path::new("t.csv"));
                prop_assert_eq!(line, row as u64 + 2);
                prop_assert_eq!(&c, &header[column]);
                prop_assert_eq!(value, token);
            }
            other => prop_assert!(false, "{token:?} at {row}: {other:?}"),
        }
        for other in (0..3).filter(|&j| j != column) {
            prop_assert!(t.numeric_index(&header[other]).is_ok());
        }
    }

    /// Any text as a model file: a model or a typed error naming the file, never a panic.
    #[test]
    fn model_parse_never_panics(text in ".{0,300}") {
        let r = parse_json::<Vec<f64>>(Path::new("m.json"), &text, "k", 1);
        if let Err(e) = r {
            prop_assert!(e.to_string().contains("m.json"), "{e}");
        }
    }

    /// An envelope of another kind or version is refused with the error of its kind; a payload
    /// holding a NaN or an infinity (written as JSON's null, or as a number beyond f64) is a
    /// format error, not a model.
    #[test]
    fn model_files_refuse_other_kinds_versions_and_non_finite_values(
        kind in "[a-z]{1,8}",
        version in 0u32..5,
        mut weights in prop::collection::vec(-1e6f64..1e6, 1..10),
        at in any::<prop::sample::Index>(),
        bad in prop::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.json");
        save_json(&path, &kind, version, &weights).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        prop_assert_eq!(parse_json::<Vec<f64>>(&path, &text, &kind, version).unwrap(), weights.clone());
        let other = parse_json::<Vec<f64>>(&path, &text, "other-kind", version);
        prop_assert!(matches!(other, Err(IoError::Content { .. })), "{other:?}");
        let newer = parse_json::<Vec<f64>>(&path, &text, &kind, version + 1);
        prop_assert!(matches!(newer, Err(IoError::Version { .. })), "{newer:?}");
        let i = at.index(weights.len());
        weights[i] = bad;
        save_json(&path, &kind, version, &weights).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let e = parse_json::<Vec<f64>>(&path, &text, &kind, version);
        prop_assert!(matches!(e, Err(IoError::Format { .. })), "{e:?}");
        let huge = text.replacen("null", "1e999", 1);
        let e = parse_json::<Vec<f64>>(&path, &huge, &kind, version);
        prop_assert!(matches!(e, Err(IoError::Format { .. })), "{e:?}");
    }
}

mod common;

/// `bytes` with the byte at each of `flips` (positions modulo the length) replaced.
fn mutate(mut bytes: Vec<u8>, flips: &[(usize, u8)], keep: usize) -> Vec<u8> {
    let n = bytes.len();
    for &(at, b) in flips {
        bytes[at % n] = b;
    }
    bytes.truncate(keep.max(1));
    bytes
}

/// A valid dataset's bytes, and a valid recording's.
fn valid_files(dir: &Path) -> (Vec<u8>, Vec<u8>) {
    let data = dir.join("valid.parquet");
    let records: Vec<_> = (0..4).map(|i| common::record("mug", i)).collect();
    tactus_io::dataset::write(&data, &common::meta("explore"), &records).unwrap();
    let rec = dir.join("valid.mcap");
    let mut w = tactus_io::mcap::McapWriter::create(&rec, "test-run", 1).unwrap();
    let ch = w.add_json_channel("/a", "A", "{}").unwrap();
    for i in 0..50 {
        w.write(ch, f64::from(i), &[f64::from(i); 4]).unwrap();
    }
    w.finish().unwrap();
    (std::fs::read(data).unwrap(), std::fs::read(rec).unwrap())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// A dataset or a recording with random bytes changed and cut at a random length: read,
    /// or refused with an error naming the file; never a panic.
    #[test]
    fn corrupt_datasets_and_recordings_never_panic(
        flips in prop::collection::vec((any::<usize>(), any::<u8>()), 0..6),
        keep in any::<usize>(),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let (data, rec) = valid_files(dir.path());
        let path = dir.path().join("corrupt.parquet");
        let n = data.len();
        std::fs::write(&path, mutate(data, &flips, keep % (n + 1))).unwrap();
        if let Err(e) = tactus_io::dataset::read(&path) {
            prop_assert!(e.to_string().contains("corrupt.parquet"), "{e}");
        }
        let path = dir.path().join("corrupt.mcap");
        let n = rec.len();
        std::fs::write(&path, mutate(rec, &flips, keep % (n + 1))).unwrap();
        match tactus_io::mcap::McapReader::open(&path, "test-run", 1) {
            Ok(r) => {
                let _ = r.read::<Vec<f64>>("/a");
            }
            Err(e) => prop_assert!(e.to_string().contains("corrupt.mcap"), "{e}"),
        }
    }
}
