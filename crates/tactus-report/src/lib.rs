//! Presentation of Tactus's results, in one place: the experiments return plain result
//! structs, and this crate turns them into
//! - tables ([`Table`]), the same for the terminal, CSV and the HTML report;
//! - charts as SVG and PNG ([`plot::render`]);
//! - the self-contained HTML report ([`Report`]) and, beside it, each section's numbers as
//!   JSON (`<out>/<section>.json`), so a script reads results without parsing text.
//!
//! [`world`], [`stability`], [`control`], [`reflex`] and [`lfd`] present each part of the demo; each has a
//! `section` function that adds that part's section to a report.
pub mod control;
pub mod correction;
pub mod error;
pub mod faults;
mod html;
pub mod lfd;
pub mod pictures;
pub mod plot;
pub mod reflex;
pub mod stability;
mod table;
pub mod world;

pub use error::ReportError;
pub use html::{Headline, REPORT_FILE, Report, Run, Section, escape};
pub use table::{Cell, Table, Value};
