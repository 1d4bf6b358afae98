//! Tactus's files. Every format has a schema version, and a bad file is an error that names the
//! file and what is wrong with it.

pub mod atomic;
pub mod csv;
pub mod dataset;
pub mod error;
pub mod export;
pub mod mcap;
pub mod model;
pub mod summary;
pub mod trial_set;

pub use error::IoError;
