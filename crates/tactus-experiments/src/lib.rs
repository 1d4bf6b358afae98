//! Each paper's protocol end to end on the simulation, and the presentation of the results:
//! tables for the terminal and the report ([`report::Table`]), charts as SVG and PNG
//! ([`plot::render`]), and the self-contained HTML report that gathers them
//! ([`report::Report`]).

mod atomic;
pub mod collection;
pub mod control;
pub mod demo;
pub mod error;
pub mod plot;
pub mod progress;
pub mod reflex;
pub mod report;
pub mod stability;
pub mod world;

pub use error::ExperimentError;
