//! Tables of results: typed cells, formatted once, shown in the terminal and in the report.
use std::fmt::{self, Write as _};

use serde::Serialize;

use super::escape;
use crate::error::ReportError;

/// A number as a table shows it.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Value {
    Int(i64),
    /// Fixed-point with `decimals` decimals.
    Real {
        value: f64,
        decimals: u8,
    },
    /// A fraction shown as a percentage: 0.873 with 1 decimal is "87.3%".
    Percent {
        fraction: f64,
        decimals: u8,
    },
    /// "0.81 ± 0.04".
    MeanStd {
        mean: f64,
        std: f64,
        decimals: u8,
    },
    /// No value (not reported, not applicable), shown as "—".
    Missing,
}

impl Value {
    pub fn real(value: f64, decimals: u8) -> Self {
        Value::Real { value, decimals }
    }

    pub fn percent(fraction: f64, decimals: u8) -> Self {
        Value::Percent { fraction, decimals }
    }

    pub fn mean_std(mean: f64, std: f64, decimals: u8) -> Self {
        Value::MeanStd {
            mean,
            std,
            decimals,
        }
    }

    /// Why the value cannot be shown, if it cannot (NaN is never silently printed).
    fn problem(&self) -> Option<String> {
        let finite = |v: f64| v.is_finite();
        let decimals = match self {
            Value::Real { decimals, .. }
            | Value::Percent { decimals, .. }
            | Value::MeanStd { decimals, .. } => *decimals,
            Value::Int(_) | Value::Missing => 0,
        };
        if decimals > MAX_DECIMALS {
            return Some(format!("{decimals} decimals (at most {MAX_DECIMALS})"));
        }
        match self {
            Value::Real { value: v, .. } | Value::Percent { fraction: v, .. } if !finite(*v) => {
                Some(format!(
                    "non-finite value {v}; use Value::Missing for no value"
                ))
            }
            Value::MeanStd { mean, std, .. } if !(finite(*mean) && finite(*std) && *std >= 0.0) => {
                Some(format!(
                    "mean {mean} ± std {std} must be finite with std >= 0"
                ))
            }
            _ => None,
        }
    }

    /// The value as tables show it ("87.3%", "0.81 ± 0.04"); one that cannot be shown (NaN)
    /// shows as missing.
    pub fn render(&self) -> String {
        if self.problem().is_some() {
            MISSING.to_string()
        } else {
            self.format()
        }
    }

    fn format(&self) -> String {
        match self {
            Value::Int(i) => i.to_string(),
            Value::Real { value, decimals } => fixed(*value, *decimals),
            Value::Percent { fraction, decimals } => {
                format!("{}%", fixed(fraction * 100.0, *decimals))
            }
            Value::MeanStd {
                mean,
                std,
                decimals,
            } => format!("{} ± {}", fixed(*mean, *decimals), fixed(*std, *decimals)),
            Value::Missing => MISSING.to_string(),
        }
    }
}

const MAX_DECIMALS: u8 = 12;
const MISSING: &str = "—";

/// Fixed-point formatting that never shows "-0.00".
fn fixed(value: f64, decimals: u8) -> String {
    let d = usize::from(decimals);
    let s = format!("{value:.d$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// One table cell.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cell {
    Text(String),
    Value(Value),
    /// Our result beside the paper's. A column holding any such cell is shown as two
    /// sub-columns, "ours" and "paper".
    Compared {
        ours: Value,
        paper: Option<Value>,
    },
}

impl Cell {
    pub fn text(text: impl Into<String>) -> Self {
        Cell::Text(text.into())
    }

    pub fn int(value: i64) -> Self {
        Cell::Value(Value::Int(value))
    }

    pub fn real(value: f64, decimals: u8) -> Self {
        Cell::Value(Value::real(value, decimals))
    }

    pub fn percent(fraction: f64, decimals: u8) -> Self {
        Cell::Value(Value::percent(fraction, decimals))
    }

    pub fn mean_std(mean: f64, std: f64, decimals: u8) -> Self {
        Cell::Value(Value::mean_std(mean, std, decimals))
    }

    pub fn missing() -> Self {
        Cell::Value(Value::Missing)
    }

    pub fn compared(ours: Value, paper: Option<Value>) -> Self {
        Cell::Compared { ours, paper }
    }

    fn problem(&self) -> Option<String> {
        match self {
            Cell::Text(_) => None,
            Cell::Value(v) => v.problem(),
            Cell::Compared { ours, paper } => ours
                .problem()
                .or_else(|| paper.as_ref().and_then(Value::problem)),
        }
    }

    fn is_numeric(&self) -> bool {
        !matches!(self, Cell::Text(_))
    }

    /// The strings shown in the "ours" and "paper" positions.
    fn parts(&self) -> (String, String) {
        match self {
            Cell::Text(t) => (t.clone(), String::new()),
            Cell::Value(v) => (v.format(), String::new()),
            Cell::Compared { ours, paper } => (
                ours.format(),
                paper
                    .as_ref()
                    .map_or_else(|| MISSING.to_string(), Value::format),
            ),
        }
    }
}

impl From<&str> for Cell {
    fn from(text: &str) -> Self {
        Cell::text(text)
    }
}

impl From<String> for Cell {
    fn from(text: String) -> Self {
        Cell::Text(text)
    }
}

impl From<Value> for Cell {
    fn from(value: Value) -> Self {
        Cell::Value(value)
    }
}

/// A table: a header and rows of exactly as many cells. Rows are added through
/// [`Table::push_row`], which refuses a row of the wrong width or a non-finite number, so a
/// table that exists can always be shown.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table {
    title: String,
    header: Vec<String>,
    rows: Vec<Vec<Cell>>,
    note: Option<String>,
}

/// Layout of one header column, shared by the terminal and HTML renderers.
struct ColumnShape {
    numeric: bool,
    compared: bool,
}

impl Table {
    pub fn new<S: Into<String>>(
        title: impl Into<String>,
        header: impl IntoIterator<Item = S>,
    ) -> Self {
        Table {
            title: title.into(),
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
            note: None,
        }
    }

    /// A line printed under the table, typically where the paper's numbers come from.
    pub fn with_note(mut self, note: impl Into<String>) -> Self {
        self.note = Some(note.into());
        self
    }

    pub fn push_row(&mut self, cells: Vec<Cell>) -> Result<(), ReportError> {
        let fail = |reason: String| ReportError::Table {
            table: self.title.clone(),
            reason,
        };
        if cells.len() != self.header.len() {
            return Err(fail(format!(
                "row {} has {} cells, the header has {}",
                self.rows.len(),
                cells.len(),
                self.header.len()
            )));
        }
        if let Some((c, problem)) = cells
            .iter()
            .enumerate()
            .find_map(|(c, cell)| cell.problem().map(|p| (c, p)))
        {
            return Err(fail(format!(
                "row {} column {:?}: {problem}",
                self.rows.len(),
                self.header[c]
            )));
        }
        self.rows.push(cells);
        Ok(())
    }

    pub fn title(&self) -> &str {
        &self.title
    }

    pub fn header(&self) -> &[String] {
        &self.header
    }

    pub fn rows(&self) -> &[Vec<Cell>] {
        &self.rows
    }

    fn shapes(&self) -> Vec<ColumnShape> {
        (0..self.header.len())
            .map(|c| ColumnShape {
                numeric: !self.rows.is_empty() && self.rows.iter().all(|r| r[c].is_numeric()),
                compared: self
                    .rows
                    .iter()
                    .any(|r| matches!(r[c], Cell::Compared { .. })),
            })
            .collect()
    }

    /// The table as aligned plain text for a terminal: numbers right-aligned, text left, a
    /// two-line header when some column compares ours with the paper.
    pub fn to_terminal(&self) -> String {
        const SEP: &str = "  ";
        let shapes = self.shapes();
        // Display columns: one per header column, two ("ours", "paper") for compared ones.
        struct Display {
            numeric: bool,
            sub: &'static str,
            cells: Vec<String>,
            width: usize,
        }
        let mut groups: Vec<Vec<Display>> = Vec::with_capacity(shapes.len());
        for (c, shape) in shapes.iter().enumerate() {
            let parts: Vec<(String, String)> = self.rows.iter().map(|r| r[c].parts()).collect();
            let mut group = vec![Display {
                numeric: shape.numeric,
                sub: if shape.compared { "ours" } else { "" },
                cells: parts.iter().map(|p| p.0.clone()).collect(),
                width: 0,
            }];
            if shape.compared {
                group.push(Display {
                    numeric: shape.numeric,
                    sub: "paper",
                    cells: parts.into_iter().map(|p| p.1).collect(),
                    width: 0,
                });
            }
            for d in &mut group {
                d.width = d
                    .cells
                    .iter()
                    .map(|s| width(s))
                    .chain([width(d.sub)])
                    .max()
                    .unwrap_or(0);
            }
            // A header wider than its sub-columns widens the last of them.
            let span: usize =
                group.iter().map(|d| d.width).sum::<usize>() + SEP.len() * (group.len() - 1);
            if let Some(last) = group.last_mut() {
                last.width += width(&self.header[c]).saturating_sub(span);
            }
            groups.push(group);
        }
        let pad = |text: &str, w: usize, right: bool| {
            let fill = " ".repeat(w.saturating_sub(width(text)));
            if right {
                format!("{fill}{text}")
            } else {
                format!("{text}{fill}")
            }
        };
        let mut lines: Vec<String> = Vec::new();
        if !self.title.is_empty() {
            lines.push(self.title.clone());
        }
        let header = groups
            .iter()
            .zip(&self.header)
            .map(|(g, name)| {
                let span = g.iter().map(|d| d.width).sum::<usize>() + SEP.len() * (g.len() - 1);
                pad(name, span, g[0].numeric && g.len() == 1)
            })
            .collect::<Vec<_>>()
            .join(SEP);
        lines.push(header);
        let flat: Vec<&Display> = groups.iter().flatten().collect();
        if shapes.iter().any(|s| s.compared) {
            lines.push(
                flat.iter()
                    .map(|d| pad(d.sub, d.width, d.numeric))
                    .collect::<Vec<_>>()
                    .join(SEP),
            );
        }
        lines.push(
            flat.iter()
                .map(|d| "-".repeat(d.width))
                .collect::<Vec<_>>()
                .join(SEP),
        );
        for r in 0..self.rows.len() {
            lines.push(
                flat.iter()
                    .map(|d| pad(&d.cells[r], d.width, d.numeric))
                    .collect::<Vec<_>>()
                    .join(SEP),
            );
        }
        if let Some(note) = &self.note {
            lines.push(note.clone());
        }
        let mut out = String::new();
        for line in lines {
            out.push_str(line.trim_end());
            out.push('\n');
        }
        out
    }

    pub(super) fn write_html(&self, out: &mut String) {
        let shapes = self.shapes();
        let any_compared = shapes.iter().any(|s| s.compared);
        // Wide tables scroll inside their own box instead of running off the page.
        out.push_str("<div class=\"table-wrap\">\n<table>\n");
        if !self.title.is_empty() {
            let _ = writeln!(out, "<caption>{}</caption>", escape(&self.title));
        }
        out.push_str("<thead>\n<tr>");
        for (name, shape) in self.header.iter().zip(&shapes) {
            let class = if shape.numeric { " class=\"num\"" } else { "" };
            match (shape.compared, any_compared) {
                (true, _) => {
                    let _ = write!(
                        out,
                        "<th colspan=\"2\" class=\"group\">{}</th>",
                        escape(name)
                    );
                }
                (false, true) => {
                    let _ = write!(out, "<th rowspan=\"2\"{class}>{}</th>", escape(name));
                }
                (false, false) => {
                    let _ = write!(out, "<th{class}>{}</th>", escape(name));
                }
            }
        }
        out.push_str("</tr>\n");
        if any_compared {
            out.push_str("<tr>");
            for _ in shapes.iter().filter(|s| s.compared) {
                out.push_str("<th class=\"num\">ours</th><th class=\"num paper\">paper</th>");
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</thead>\n<tbody>\n");
        for row in &self.rows {
            out.push_str("<tr>");
            for (cell, shape) in row.iter().zip(&shapes) {
                let (ours, paper) = cell.parts();
                let class = if cell.is_numeric() {
                    " class=\"num\""
                } else {
                    ""
                };
                let _ = write!(out, "<td{class}>{}</td>", escape(&ours));
                if shape.compared {
                    let _ = write!(out, "<td class=\"num paper\">{}</td>", escape(&paper));
                }
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</tbody>\n</table>\n</div>\n");
        if let Some(note) = &self.note {
            // The definitions stay one click away: the table itself is what a reader scans.
            let _ = writeln!(
                out,
                "<details class=\"note\"><summary>Definitions</summary><p>{}</p></details>",
                escape(note)
            );
        }
    }
}

impl fmt::Display for Table {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.to_terminal())
    }
}

/// Width of text in terminal columns, counting characters (the symbols tables use, "±" and
/// "—", are one column wide).
fn width(text: &str) -> usize {
    text.chars().count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_zero_is_printed_as_zero() {
        assert_eq!(fixed(-0.0001, 2), "0.00");
        assert_eq!(fixed(-0.5, 1), "-0.5");
        assert_eq!(Value::percent(0.8734, 1).format(), "87.3%");
    }
}
