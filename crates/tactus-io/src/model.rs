//! Models as versioned JSON.
//!
//! Every model file is an envelope `{ "format": "tactus-model", "kind", "schema_version",
//! "tactus_version", "model": { ... } }`. The kind says which model type the payload is (a file
//! of one kind never loads as another); the schema version is the payload's layout, bumped when
//! it changes, so an old Tactus refuses a newer file with a clear message instead of misreading
//! it.
use std::fs;
use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::error::IoError;

const FORMAT: &str = "tactus-model";
const FORMAT_NAME: &str = "Tactus model (JSON)";

#[derive(Serialize)]
struct EnvelopeOut<'a, T> {
    format: &'static str,
    kind: &'a str,
    schema_version: u32,
    tactus_version: &'static str,
    model: &'a T,
}

#[derive(serde::Deserialize)]
struct EnvelopeIn {
    format: String,
    kind: String,
    schema_version: u32,
    #[allow(dead_code)]
    tactus_version: String,
    model: serde_json::Value,
}

/// Writes `model` to `path` as a `kind` model of layout `schema_version`. The file is written
/// to a temporary name and renamed, so an interrupted save never leaves a truncated model.
pub fn save_json<T: Serialize>(
    path: &Path,
    kind: &str,
    schema_version: u32,
    model: &T,
) -> Result<(), IoError> {
    let env = EnvelopeOut {
        format: FORMAT,
        kind,
        schema_version,
        tactus_version: env!("CARGO_PKG_VERSION"),
        model,
    };
    let text = serde_json::to_string_pretty(&env).map_err(|e| IoError::Content {
        path: path.into(),
        what: format!("cannot serialise the {kind} model: {e}"),
    })?;
    crate::atomic::write(path, text.as_bytes())
}

/// Reads a `kind` model of layout `schema_version` from `path`.
pub fn load_json<T: DeserializeOwned>(
    path: &Path,
    kind: &str,
    schema_version: u32,
) -> Result<T, IoError> {
    let text = fs::read_to_string(path).map_err(|e| IoError::io(path, e))?;
    parse_json(path, &text, kind, schema_version)
}

/// [`load_json`] on the file's `text`; `path` names it in errors.
pub fn parse_json<T: DeserializeOwned>(
    path: &Path,
    text: &str,
    kind: &str,
    schema_version: u32,
) -> Result<T, IoError> {
    let env: EnvelopeIn = serde_json::from_str(text).map_err(|e| IoError::Format {
        path: path.into(),
        format: FORMAT_NAME,
        reason: e.to_string(),
    })?;
    if env.format != FORMAT {
        return Err(IoError::Format {
            path: path.into(),
            format: FORMAT_NAME,
            reason: format!("format is {:?}, expected {FORMAT:?}", env.format),
        });
    }
    if env.kind != kind {
        return Err(IoError::Content {
            path: path.into(),
            what: format!("holds a {:?} model, expected a {kind:?} model", env.kind),
        });
    }
    if env.schema_version != schema_version {
        return Err(IoError::Version {
            path: path.into(),
            format: FORMAT_NAME,
            found: env.schema_version.to_string(),
            supported: schema_version.to_string(),
        });
    }
    serde_json::from_value(env.model).map_err(|e| IoError::Format {
        path: path.into(),
        format: FORMAT_NAME,
        reason: format!("{kind} model payload: {e}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, serde::Deserialize, PartialEq, Debug)]
    struct M {
        w: Vec<f64>,
    }

    fn tmp(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("tactus-io-model-{}-{name}", std::process::id()))
    }

    #[test]
    fn round_trip_and_refusals() {
        let p = tmp("a.json");
        let m = M { w: vec![1.0, -2.5] };
        save_json(&p, "test", 2, &m).unwrap();
        assert_eq!(load_json::<M>(&p, "test", 2).unwrap(), m);
        assert!(matches!(
            load_json::<M>(&p, "other", 2),
            Err(IoError::Content { .. })
        ));
        assert!(matches!(
            load_json::<M>(&p, "test", 3),
            Err(IoError::Version { .. })
        ));
        fs::write(&p, "{ not json").unwrap();
        assert!(matches!(
            load_json::<M>(&p, "test", 2),
            Err(IoError::Format { .. })
        ));
        let _ = fs::remove_file(&p);
    }
}
