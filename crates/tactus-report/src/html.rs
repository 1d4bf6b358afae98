//! Results for reading: one [`Table`] type printed in the terminal and embedded in the HTML
//! [`Report`], so the CLI and the report always show the same numbers.
//!
//! The report is a single self-contained `report.html` (inline CSS, no scripts, no external
//! resources) linking the figures written by [`crate::plot::render`] next to it: each figure is
//! shown as its SVG, with the PNG as a fallback for viewers without SVG support.
//!
//! ```no_run
//! use tactus_report::{Cell, Report, Table, Value};
//!
//! let mut table = Table::new("Grasp success", ["object", "method", "success"]);
//! table.push_row(vec![
//!     Cell::text("mug"),
//!     Cell::text("faithful"),
//!     Cell::compared(Value::percent(0.873, 1), Some(Value::percent(0.85, 1))),
//! ])?;
//! print!("{table}");
//! let mut report = Report::new("Paper 001 reproduction");
//! report.section("Stability").paragraph("Success per object.").table(table);
//! report.write(std::path::Path::new("out"))?;
//! # Ok::<(), tactus_report::ReportError>(())
//! ```
use std::fmt::Write as _;
use std::path::{Component, Path, PathBuf};

use serde::Serialize;

use crate::error::ReportError;
use crate::plot::Rendered;
use crate::table::{Table, Value};

/// One block of a section, in order of appearance.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
enum Block {
    Paragraph(String),
    Table(Table),
    Figure {
        image: Rendered,
        caption: String,
    },
    Code(String),
    /// The command that reruns the section's experiment on its own.
    Command(String),
    /// A picture (PNG) rendered from the simulation, beside a chart (a tactile frame).
    Picture {
        png: PathBuf,
        caption: String,
        beside: Option<Rendered>,
    },
}

/// One headline figure of a section, for the report's summary at the top: what the paper
/// reports, what Tactus's faithful and improved methods give, and the best peer baseline.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Headline {
    /// What the figure is ("Table I, detergent bottle, pose and touch").
    pub figure: String,
    pub paper: Option<Value>,
    pub faithful: Option<Value>,
    pub improved: Option<Value>,
    /// The best baseline measured beside it, and its name.
    pub peer: Option<(String, Value)>,
}

/// A titled part of the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Section {
    heading: String,
    blocks: Vec<Block>,
    headlines: Vec<Headline>,
}

impl Section {
    /// A paragraph of plain text (escaped; blank lines start new paragraphs).
    pub fn paragraph(&mut self, text: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Paragraph(text.into()));
        self
    }

    pub fn table(&mut self, table: Table) -> &mut Self {
        self.blocks.push(Block::Table(table));
        self
    }

    /// A figure written by [`crate::plot::render`]; its files must lie under the report's
    /// directory by the time the report is written.
    pub fn figure(&mut self, image: &Rendered, caption: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Figure {
            image: image.clone(),
            caption: caption.into(),
        });
        self
    }

    /// A headline figure for the summary at the top of the report.
    pub fn headline(&mut self, headline: Headline) -> &mut Self {
        self.headlines.push(headline);
        self
    }

    /// A picture of the simulation (a PNG under the report's directory), with `beside` (a
    /// chart: the tactile frame of the same moment) to its right.
    pub fn picture(
        &mut self,
        png: &Path,
        beside: Option<&Rendered>,
        caption: impl Into<String>,
    ) -> &mut Self {
        self.blocks.push(Block::Picture {
            png: png.to_path_buf(),
            caption: caption.into(),
            beside: beside.cloned(),
        });
        self
    }

    /// The command that reruns this section's experiment alone (shown under the heading).
    pub fn command(&mut self, command: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Command(command.into()));
        self
    }

    /// The section's heading.
    pub fn heading(&self) -> &str {
        &self.heading
    }

    /// The section's tables, in order (what the terminal shows of it).
    pub fn tables(&self) -> impl Iterator<Item = &Table> {
        self.blocks.iter().filter_map(|b| match b {
            Block::Table(t) => Some(t),
            _ => None,
        })
    }

    /// Preformatted text: a command to reproduce the run, a configuration.
    pub fn code(&mut self, text: impl Into<String>) -> &mut Self {
        self.blocks.push(Block::Code(text.into()));
        self
    }
}

/// The run a report's numbers come from, written into every results file so a script can tell
/// how to rerun them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Run {
    /// The command line, as run.
    pub command: String,
    pub seed: u64,
    pub tactus_version: String,
}

impl Run {
    /// The run of this process: its command line and `seed`.
    pub fn this_process(seed: u64) -> Self {
        Run {
            command: std::env::args().collect::<Vec<_>>().join(" "),
            seed,
            tactus_version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

/// An HTML report: a title and sections, written to `<dir>/report.html`, and each section's
/// results as data beside it (`<dir>/<section>.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Report {
    title: String,
    run: Option<Run>,
    sections: Vec<Section>,
}

/// One section's results file: the run, the section heading and every table, figure and note
/// of the section, with numbers as numbers (a table cell is `{"int": 3}`, `{"percent":
/// {"fraction": 0.873, "decimals": 1}}` and so on: see [`Value`]).
#[derive(Serialize)]
struct SectionFile<'a> {
    report: &'a str,
    run: Option<&'a Run>,
    #[serde(flatten)]
    section: &'a Section,
}

/// File name of the report inside its directory.
pub const REPORT_FILE: &str = "report.html";

impl Report {
    pub fn new(title: impl Into<String>) -> Self {
        Report {
            title: title.into(),
            run: None,
            sections: Vec::new(),
        }
    }

    /// Records the run the report's numbers come from (written into every results file).
    pub fn with_run(mut self, run: Run) -> Self {
        self.run = Some(run);
        self
    }

    /// File name of a section's results: its heading in lower case, words joined by `-`.
    pub fn results_file(heading: &str) -> String {
        let mut name = String::new();
        for word in heading
            .split(|c: char| !c.is_ascii_alphanumeric())
            .filter(|w| !w.is_empty())
        {
            if !name.is_empty() {
                name.push('-');
            }
            name.push_str(&word.to_ascii_lowercase());
        }
        format!("{name}.json")
    }

    /// Appends a section and returns it for filling.
    pub fn section(&mut self, heading: impl Into<String>) -> &mut Section {
        self.sections.push(Section {
            heading: heading.into(),
            blocks: Vec::new(),
            headlines: Vec::new(),
        });
        let last = self.sections.len() - 1;
        &mut self.sections[last]
    }

    /// The sections, in order.
    pub fn sections(&self) -> &[Section] {
        &self.sections
    }

    /// The report's HTML, with figure links relative to `dir` (where it will be written).
    pub fn to_html(&self, dir: &Path) -> Result<String, ReportError> {
        let base = absolute(dir).map_err(|e| ReportError::io(dir, e))?;
        let mut out = String::new();
        out.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        out.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
        let _ = writeln!(out, "<title>{}</title>", escape(&self.title));
        let _ = writeln!(out, "<style>{STYLE}</style>\n</head>\n<body>\n<main>");
        let _ = writeln!(out, "<h1>{}</h1>", escape(&self.title));
        if self.sections.len() > 1 {
            out.push_str("<nav><ol>\n");
            for (i, s) in self.sections.iter().enumerate() {
                let _ = writeln!(
                    out,
                    "<li><a href=\"#s{}\">{}</a></li>",
                    i + 1,
                    escape(&s.heading)
                );
            }
            out.push_str("</ol></nav>\n");
        }
        self.write_summary(&mut out)?;
        for (i, section) in self.sections.iter().enumerate() {
            let _ = writeln!(
                out,
                "<section id=\"s{}\">\n<h2>{}</h2>",
                i + 1,
                escape(&section.heading)
            );
            for block in &section.blocks {
                self.write_block(&mut out, block, &base)?;
            }
            out.push_str("</section>\n");
        }
        self.write_files(&mut out, &base)?;
        let _ = writeln!(
            out,
            "<footer>Generated by Tactus {}.</footer>\n</main>\n</body>\n</html>",
            escape(env!("CARGO_PKG_VERSION"))
        );
        Ok(out)
    }

    fn write_block(&self, out: &mut String, block: &Block, base: &Path) -> Result<(), ReportError> {
        match block {
            Block::Paragraph(text) => {
                for para in text.split("\n\n").map(str::trim).filter(|p| !p.is_empty()) {
                    let _ = writeln!(out, "<p>{}</p>", escape(para));
                }
            }
            Block::Table(table) => table.write_html(out),
            Block::Code(text) => {
                let _ = writeln!(out, "<pre><code>{}</code></pre>", escape(text));
            }
            Block::Picture {
                png,
                caption,
                beside,
            } => {
                let src = self.link(base, png)?;
                out.push_str("<figure class=\"picture\">\n<div class=\"pair\">");
                let _ = write!(
                    out,
                    "<img src=\"{src}\" alt=\"{}\" class=\"render\">",
                    escape(caption)
                );
                if let Some(chart) = beside {
                    let svg = self.link(base, &chart.svg)?;
                    let png = self.link(base, &chart.png)?;
                    let (w, h) = chart.size;
                    let _ = write!(
                        out,
                        "<picture><source srcset=\"{svg}\" type=\"image/svg+xml\"><img src=\"{png}\" \
                         alt=\"{}\" width=\"{w}\" height=\"{h}\"></picture>",
                        escape(&chart.title)
                    );
                }
                let _ = writeln!(
                    out,
                    "</div>\n<figcaption>{}</figcaption>\n</figure>",
                    escape(caption)
                );
            }
            Block::Command(text) => {
                let _ = writeln!(
                    out,
                    "<p class=\"rerun\">Rerun this section alone: <code>{}</code></p>",
                    escape(text)
                );
            }
            Block::Figure { image, caption } => {
                let svg = self.link(base, &image.svg)?;
                let png = self.link(base, &image.png)?;
                let alt = if caption.is_empty() {
                    &image.title
                } else {
                    caption
                };
                let (w, h) = image.size;
                let _ = writeln!(
                    out,
                    "<figure>\n<picture><source srcset=\"{svg}\" type=\"image/svg+xml\">\
                     <img src=\"{png}\" alt=\"{}\" width=\"{w}\" height=\"{h}\"></picture>",
                    escape(alt)
                );
                out.push_str("<figcaption>");
                if !caption.is_empty() {
                    let _ = write!(out, "{} ", escape(caption));
                }
                let _ = writeln!(
                    out,
                    "<span class=\"files\"><a href=\"{svg}\">SVG</a> · <a href=\"{png}\">PNG</a></span></figcaption>\n</figure>"
                );
            }
        }
        Ok(())
    }

    /// The summary at the top: every section's headline figures, each linked to its section
    /// and to the section's results file.
    fn write_summary(&self, out: &mut String) -> Result<(), ReportError> {
        let rows: Vec<(usize, &Section, &Headline)> = self
            .sections
            .iter()
            .enumerate()
            .flat_map(|(i, s)| s.headlines.iter().map(move |h| (i, s, h)))
            .collect();
        if rows.is_empty() {
            return Ok(());
        }
        let value = |v: &Option<Value>| v.as_ref().map_or_else(|| "—".to_string(), Value::render);
        out.push_str(
            "<section id=\"summary\">\n<h2>At a glance</h2>\n<div class=\"table-wrap\">\n\
             <table class=\"summary\">\n<thead><tr><th>section</th><th>figure</th>\
             <th class=\"num\">paper</th><th class=\"num\">Tactus, faithful</th>\
             <th class=\"num\">Tactus, improved</th><th>best baseline</th><th>data</th></tr>\
             </thead>\n<tbody>\n",
        );
        for (i, section, h) in rows {
            let file = Self::results_file(&section.heading);
            let peer = h.peer.as_ref().map_or_else(
                || "—".to_string(),
                |(name, v)| format!("{} ({})", v.render(), name),
            );
            let _ = writeln!(
                out,
                "<tr><td><a href=\"#s{}\">{}</a></td><td>{}</td><td class=\"num paper\">{}</td>\
                 <td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td>\
                 <td><a href=\"{}\">JSON</a></td></tr>",
                i + 1,
                escape(&section.heading),
                escape(&h.figure),
                escape(&value(&h.paper)),
                escape(&value(&h.faithful)),
                escape(&value(&h.improved)),
                escape(&peer),
                percent_encode(&file),
            );
        }
        out.push_str("</tbody>\n</table>\n</div>\n</section>\n");
        Ok(())
    }

    /// Links to every file of the report's directory (datasets, recordings, tables, figures,
    /// the results files), so a reader finds what the numbers came from.
    fn write_files(&self, out: &mut String, base: &Path) -> Result<(), ReportError> {
        let Ok(entries) = std::fs::read_dir(base) else {
            return Ok(());
        };
        let mut files: Vec<String> = entries
            .filter_map(|e| e.ok())
            .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
            .filter_map(|e| e.file_name().into_string().ok())
            .filter(|n| !n.starts_with('.') && n != REPORT_FILE)
            .collect();
        for section in &self.sections {
            let f = Self::results_file(&section.heading);
            if !files.contains(&f) {
                files.push(f);
            }
        }
        files.sort();
        out.push_str("<section id=\"files\">\n<h2>Files</h2>\n<ul class=\"files\">\n");
        for f in &files {
            let _ = writeln!(
                out,
                "<li><a href=\"{}\">{}</a></li>",
                percent_encode(f),
                escape(f)
            );
        }
        out.push_str("</ul>\n</section>\n");
        Ok(())
    }

    /// A URL for `target` relative to the report directory `base`, percent-encoded.
    fn link(&self, base: &Path, target: &Path) -> Result<String, ReportError> {
        let fail = |reason: String| ReportError::Report {
            title: self.title.clone(),
            reason,
        };
        let target_abs = absolute(target).map_err(|e| ReportError::io(target, e))?;
        let relative = relative_path(base, &target_abs).ok_or_else(|| {
            fail(format!(
                "{} cannot be linked from {} by a relative path",
                target.display(),
                base.display()
            ))
        })?;
        let mut url = String::new();
        for (i, part) in relative.iter().enumerate() {
            if i > 0 {
                url.push('/');
            }
            let part = part
                .to_str()
                .ok_or_else(|| fail(format!("{} is not valid UTF-8", target.display())))?;
            url.push_str(&percent_encode(part));
        }
        Ok(url)
    }

    /// Writes `<dir>/report.html` atomically (creating `dir` if needed) after checking that
    /// every figure it links exists; returns the report's path.
    pub fn write(&self, dir: &Path) -> Result<PathBuf, ReportError> {
        for block in self.sections.iter().flat_map(|s| &s.blocks) {
            let files: Vec<&PathBuf> = match block {
                Block::Figure { image, .. } => vec![&image.svg, &image.png],
                Block::Picture { png, beside, .. } => {
                    let mut f = vec![png];
                    if let Some(b) = beside {
                        f.extend([&b.svg, &b.png]);
                    }
                    f
                }
                _ => Vec::new(),
            };
            if let Some(file) = files.into_iter().find(|f| !f.is_file()) {
                return Err(ReportError::Report {
                    title: self.title.clone(),
                    reason: format!("figure file {} does not exist", file.display()),
                });
            }
        }
        let html = self.to_html(dir)?;
        self.write_json(dir)?;
        let path = dir.join(REPORT_FILE);
        tactus_io::atomic::write(&path, html.as_bytes())?;
        Ok(path)
    }

    /// Writes each section's results file, `<dir>/<section>.json` (see
    /// [`Report::results_file`]), creating `dir` if needed; returns their paths. [`Report::write`]
    /// does this beside the HTML; a command that prints its tables writes only these.
    pub fn write_json(&self, dir: &Path) -> Result<Vec<PathBuf>, ReportError> {
        std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
        let mut written = Vec::new();
        for section in &self.sections {
            let file = SectionFile {
                report: &self.title,
                run: self.run.as_ref(),
                section,
            };
            let json = serde_json::to_vec_pretty(&file).map_err(|e| ReportError::Report {
                title: self.title.clone(),
                reason: format!("section {:?} as JSON: {e}", section.heading),
            })?;
            let path = dir.join(Self::results_file(&section.heading));
            tactus_io::atomic::write(&path, &json)?;
            written.push(path);
        }
        Ok(written)
    }
}

/// Escapes text for HTML element content and quoted attribute values alike.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// Percent-encodes one path segment, keeping only RFC 3986 unreserved characters; this also
/// keeps `srcset` (which splits on commas and spaces) unambiguous.
fn percent_encode(segment: &str) -> String {
    let mut out = String::with_capacity(segment.len());
    for b in segment.bytes() {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~') {
            out.push(char::from(b));
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

/// `path` made absolute against the working directory and normalised lexically (`.` dropped,
/// `..` applied), without touching the file system, so it works for files not yet written.
fn absolute(path: &Path) -> std::io::Result<PathBuf> {
    let joined = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()?.join(path)
    };
    let mut out = PathBuf::new();
    for part in joined.components() {
        match part {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    Ok(out)
}

/// The path from directory `base` to `target`, both absolute and normalised; `None` if they
/// have different roots (another drive on Windows).
fn relative_path(base: &Path, target: &Path) -> Option<PathBuf> {
    let b: Vec<Component> = base.components().collect();
    let t: Vec<Component> = target.components().collect();
    if b.first() != t.first() {
        return None;
    }
    let common = b.iter().zip(&t).take_while(|(x, y)| x == y).count();
    let mut out = PathBuf::new();
    for _ in common..b.len() {
        out.push("..");
    }
    for part in &t[common..] {
        out.push(part);
    }
    Some(out)
}

/// The report's whole style sheet: readable measure, tabular numbers, paper columns muted so
/// that ours stand out, figures scaled to the page.
const STYLE: &str = "
:root { color-scheme: light; }
body { margin: 0; background: #fafafa; color: #222;
  font: 16px/1.5 'DejaVu Sans', 'Segoe UI', Helvetica, Arial, sans-serif; }
main { max-width: 1360px; margin: 0 auto; padding: 24px 24px 48px; background: #fff; box-sizing: border-box; }
h1 { font-size: 1.8em; margin: 0.4em 0 0.6em; }
h2 { font-size: 1.35em; margin: 1.6em 0 0.6em; padding-bottom: 0.2em; border-bottom: 1px solid #ddd; }
nav ol { margin: 0 0 1em; padding-left: 1.4em; }
a { color: #0072b2; }
table { border-collapse: collapse; margin: 0; font-variant-numeric: tabular-nums; font-size: 0.92em; }
.table-wrap { max-width: 100%; overflow-x: auto; margin: 1em 0; }
caption { caption-side: top; text-align: left; font-weight: bold; padding-bottom: 0.4em; }
th, td { padding: 0.3em 0.6em; border-bottom: 1px solid #e4e4e4; text-align: left; vertical-align: bottom; }
th { white-space: normal; min-width: 3.5em; }
thead th { border-bottom: 2px solid #999; }
th.group { text-align: center; border-bottom: 1px solid #bbb; }
tbody tr:nth-child(even) { background: #f6f6f6; }
.num { text-align: right; }
td.num { white-space: nowrap; }
.paper { color: #666; }
details.note { color: #555; font-size: 0.9em; margin: -0.4em 0 1em; }
details.note summary { cursor: pointer; color: #0072b2; }
p.rerun { font-size: 0.9em; color: #444; }
ul.files { columns: 3; font-size: 0.9em; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; height: auto; display: block; }
figure.picture .pair { display: flex; flex-wrap: wrap; gap: 16px; align-items: flex-start; }
figure.picture .pair img, figure.picture .pair picture { flex: 0 1 auto; max-width: 100%; }
img.render { border: 1px solid #ddd; }
figcaption { color: #444; font-size: 0.92em; margin-top: 0.4em; }
figcaption .files { color: #888; white-space: nowrap; }
pre { background: #f3f3f3; padding: 0.8em 1em; overflow-x: auto; font-size: 0.9em; }
footer { margin-top: 3em; color: #888; font-size: 0.85em; }
";

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::{Cell, Value};

    #[test]
    fn relative_paths_climb_and_descend() {
        let rel = relative_path(Path::new("/a/b/out"), Path::new("/a/b/out/plots/x.svg")).unwrap();
        assert_eq!(rel, PathBuf::from("plots/x.svg"));
        let up = relative_path(Path::new("/a/b/out"), Path::new("/a/figs/x.svg")).unwrap();
        assert_eq!(up, PathBuf::from("../../figs/x.svg"));
    }

    #[test]
    fn absolute_normalises_dots() {
        let p = absolute(Path::new("/a/./b/../c")).unwrap();
        assert_eq!(p, PathBuf::from("/a/c"));
    }

    #[test]
    fn every_section_writes_its_numbers_as_json_beside_the_report() {
        let dir = tempfile::tempdir().unwrap();
        let mut t = Table::new("Table I", ["object", "both"]);
        t.push_row(vec![
            Cell::text("mug"),
            Cell::compared(Value::percent(0.815, 1), Some(Value::percent(0.93, 0))),
        ])
        .unwrap();
        let mut report = Report::new("demo").with_run(Run {
            command: "tactus demo --seed 1".into(),
            seed: 1,
            tactus_version: "0.1.0".into(),
        });
        report.section("Paper 001: stability").table(t);
        report.section("Paper 003, pick & place").paragraph("none");
        report.write(dir.path()).unwrap();
        let file = dir.path().join("paper-001-stability.json");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        assert_eq!(v["run"]["seed"], 1);
        assert_eq!(v["run"]["command"], "tactus demo --seed 1");
        assert_eq!(v["heading"], "Paper 001: stability");
        let text = v.to_string();
        assert!(text.contains("0.815") && text.contains("0.93"), "{text}");
        assert!(dir.path().join("paper-003-pick-place.json").is_file());
    }

    #[test]
    fn urls_are_percent_encoded() {
        assert_eq!(percent_encode("fig 6,a.svg"), "fig%206%2Ca.svg");
    }
}
