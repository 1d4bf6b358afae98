//! Configuration files (TOML). Every experiment's defaults are the papers' constants, in
//! `configs/`; a file given on the command line replaces them, and an unknown key or a bad
//! value is an error naming the file.
use std::path::Path;

use anyhow::{Context, Result};
use serde::de::DeserializeOwned;

/// Reads a TOML configuration, or the type's defaults when no file is given.
pub fn load<T: DeserializeOwned + Default>(path: Option<&Path>) -> Result<T> {
    let Some(path) = path else {
        return Ok(T::default());
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read configuration {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("invalid configuration {}", path.display()))
}

/// [`load`], then `check` (the type's validation), whose error names the file too.
pub fn load_checked<T, E>(path: Option<&Path>, check: impl FnOnce(&T) -> Result<(), E>) -> Result<T>
where
    T: DeserializeOwned + Default,
    E: std::error::Error + Send + Sync + 'static,
{
    let value: T = load(path)?;
    check(&value).with_context(|| invalid(path))?;
    Ok(value)
}

/// What a configuration error is about: the file, or the built-in defaults.
pub fn invalid(path: Option<&Path>) -> String {
    match path {
        Some(p) => format!("invalid configuration {}", p.display()),
        None => "invalid built-in configuration".to_string(),
    }
}
