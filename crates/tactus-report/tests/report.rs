//! The HTML report and the terminal tables.
mod common;

use common::{Scratch, check_xml};
use tactus_report::ReportError;
use tactus_report::plot::{Chart, ScatterPlot, ScatterSeries, render};
use tactus_report::{Cell, REPORT_FILE, Report, Table, Value};

fn success_table() -> Table {
    let mut table =
        Table::new("Success", ["object", "method", "trials", "rate"]).with_note("Paper: Table 3.");
    table
        .push_row(vec![
            Cell::text("mug"),
            Cell::text("faithful"),
            Cell::int(200),
            Cell::compared(Value::percent(0.873, 1), Some(Value::percent(0.85, 1))),
        ])
        .unwrap();
    table
        .push_row(vec![
            Cell::text("cylinder"),
            Cell::text("improved"),
            Cell::int(50),
            Cell::compared(Value::percent(0.9, 1), None),
        ])
        .unwrap();
    table
}

fn figure(dir: &std::path::Path, name: &str) -> tactus_report::plot::Rendered {
    let chart: Chart = ScatterPlot {
        title: format!("Figure {name}"),
        x_label: "x".into(),
        y_label: "y".into(),
        series: vec![ScatterSeries::new("s", vec![0.0, 1.0], vec![1.0, 0.0])],
        identity_line: false,
    }
    .into();
    render(&chart, &dir.join(name)).unwrap()
}

/// Column (in characters) at which each `|`-free cell starts, found from the rule line.
fn column_starts(rule: &str) -> Vec<usize> {
    let chars: Vec<char> = rule.chars().collect();
    (0..chars.len())
        .filter(|&i| chars[i] == '-' && (i == 0 || chars[i - 1] == ' '))
        .collect()
}

#[test]
fn terminal_table_columns_align() {
    let text = success_table().to_terminal();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "Success");
    assert_eq!(lines.last().copied(), Some("Paper: Table 3."));
    let rule = lines[3];
    assert!(
        rule.chars().all(|c| c == '-' || c == ' '),
        "rule line: {rule:?}"
    );
    let starts = column_starts(rule);
    assert_eq!(starts.len(), 5, "object, method, trials, ours, paper");
    let ends: Vec<usize> = starts
        .iter()
        .map(|s| s + rule[*s..].find(' ').unwrap_or(rule.len() - s))
        .collect();
    let body = &lines[4..6];
    let chars = |l: &str| l.chars().collect::<Vec<char>>();
    for line in body {
        let c = chars(line);
        // Text columns start at their column; numeric ones end at it.
        assert!(c[starts[0]] != ' ' && c[starts[1]] != ' ', "{line:?}");
        for col in 2..5 {
            assert!(
                c[ends[col] - 1] != ' ',
                "right-aligned column {col} in {line:?}"
            );
        }
    }
    assert!(lines[4].contains("87.3%") && lines[4].contains("85.0%"));
    assert!(
        lines[5].ends_with('—'),
        "missing paper value: {:?}",
        lines[5]
    );
    // The sub-header names the two halves of the compared column.
    let sub = chars(lines[2]);
    assert_eq!(sub[ends[3] - 4..ends[3]].iter().collect::<String>(), "ours");
    assert_eq!(
        sub[ends[4] - 5..ends[4]].iter().collect::<String>(),
        "paper"
    );
    // Display prints the same thing.
    assert_eq!(success_table().to_string(), text);
}

#[test]
fn a_plain_table_has_one_header_line_and_handles_wide_headers() {
    let mut table = Table::new("", ["a very long header", "n"]);
    table
        .push_row(vec![Cell::text("x"), Cell::real(-0.0001, 2)])
        .unwrap();
    table
        .push_row(vec![Cell::text("yy"), Cell::mean_std(0.81, 0.04, 2)])
        .unwrap();
    let text = table.to_terminal();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4, "header, rule, two rows: {text}");
    assert!(lines[1].starts_with(&"-".repeat("a very long header".len())));
    assert!(
        lines[2].ends_with("0.00"),
        "no negative zero: {:?}",
        lines[2]
    );
    assert!(lines[3].ends_with("0.81 ± 0.04"));
    let width = |l: &str| l.chars().count();
    assert_eq!(
        width(lines[2]),
        width(lines[3]),
        "right-aligned numbers end together"
    );
}

#[test]
fn tables_refuse_bad_rows() {
    let mut table = Table::new("t", ["a", "b"]);
    let err = table.push_row(vec![Cell::text("only one")]).unwrap_err();
    assert!(matches!(err, ReportError::Table { .. }), "{err}");
    let err = table
        .push_row(vec![Cell::text("x"), Cell::real(f64::NAN, 2)])
        .unwrap_err();
    assert!(err.to_string().contains("non-finite"), "{err}");
    let err = table
        .push_row(vec![Cell::text("x"), Cell::mean_std(1.0, -0.1, 2)])
        .unwrap_err();
    assert!(matches!(err, ReportError::Table { .. }));
    let err = table
        .push_row(vec![
            Cell::text("x"),
            Cell::compared(Value::Int(1), Some(Value::percent(f64::INFINITY, 1))),
        ])
        .unwrap_err();
    assert!(matches!(err, ReportError::Table { .. }));
    assert!(table.rows().is_empty(), "refused rows are not kept");
}

#[test]
fn report_escapes_all_text() {
    let dir = Scratch::new("escape");
    let evil = "<script>alert('x')</script> & \"quoted\"";
    let mut table = Table::new(evil, [evil, "n"]).with_note(evil);
    table
        .push_row(vec![Cell::text(evil), Cell::int(1)])
        .unwrap();
    let image = figure(&dir.0, evil);
    let mut report = Report::new(evil);
    report
        .section(evil)
        .paragraph(evil)
        .table(table)
        .code(evil)
        .figure(&image, evil);
    report
        .section("second")
        .paragraph("two sections make a table of contents");
    let path = report.write(&dir.0).unwrap();
    assert_eq!(path, dir.path(REPORT_FILE));
    let html = std::fs::read_to_string(&path).unwrap();
    assert!(
        !html.to_lowercase().contains("<script"),
        "raw script tag in the report"
    );
    assert!(
        html.contains("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; &quot;quoted&quot;")
    );
    // The figure's file name has the same characters; its link is percent-encoded.
    assert!(html.contains("%3Cscript%3E"), "encoded link");
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert_eq!(check_xml(&as_xml(&html)), "html");
}

/// The report's HTML with its void elements (`<meta>`, `<img>`, `<source>`, which HTML never
/// closes) written self-closing, so the XML nesting check applies to the rest.
fn as_xml(html: &str) -> String {
    let mut out = String::new();
    let mut rest = html;
    while let Some(i) = rest.find('<') {
        out.push_str(&rest[..i]);
        let end = i + rest[i..].find('>').expect("tag end");
        let tag = &rest[i..=end];
        let void = ["<meta", "<img", "<source"]
            .iter()
            .any(|v| tag.starts_with(v));
        if void && !tag.ends_with("/>") {
            out.push_str(&tag[..tag.len() - 1]);
            out.push_str("/>");
        } else {
            out.push_str(tag);
        }
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    out
}

#[test]
fn report_links_figures_relative_to_itself_and_is_self_contained() {
    let dir = Scratch::new("links");
    let inside = figure(&dir.path("plots"), "inside");
    let outside = figure(&dir.path("elsewhere"), "outside");
    let mut report = Report::new("links");
    report
        .section("figures")
        .figure(&inside, "inside the report dir")
        .figure(&outside, "");
    let html = report.to_html(&dir.path("report")).unwrap();
    assert!(html.contains("srcset=\"../plots/inside.svg\" type=\"image/svg+xml\""));
    assert!(html.contains("<img src=\"../plots/inside.png\" alt=\"inside the report dir\""));
    assert!(html.contains("src=\"../elsewhere/outside.png\" alt=\"Figure outside\""));
    // Logical size on the <img>, so the 2x PNG displays at the SVG's size.
    let (w, h) = inside.size;
    assert!(html.contains(&format!("width=\"{w}\" height=\"{h}\"")));
    // No external resources, no scripts.
    assert!(html.contains("<style>"));
    for needle in ["http://", "https://", "<script", "<link"] {
        assert!(!html.contains(needle), "{needle} in the report");
    }
}

#[test]
fn report_refuses_missing_figures_and_writes_atomically() {
    let dir = Scratch::new("missing");
    let image = figure(&dir.0, "gone");
    std::fs::remove_file(&image.png).unwrap();
    let mut report = Report::new("missing");
    report.section("s").figure(&image, "");
    let err = report.write(&dir.path("out")).unwrap_err();
    assert!(matches!(err, ReportError::Report { .. }), "{err}");
    assert!(!dir.path("out").join(REPORT_FILE).exists());

    let mut ok = Report::new("ok");
    ok.section("s").table(success_table());
    let path = ok.write(&dir.path("out/nested")).unwrap();
    let html = std::fs::read_to_string(&path).unwrap();
    assert!(html.contains("<th colspan=\"2\" class=\"group\">rate</th>"));
    assert!(html.contains("<td class=\"num paper\">—</td>"));
    // Rewriting replaces the file and leaves no temporary files behind.
    ok.section("t").paragraph("more");
    ok.write(&dir.path("out/nested")).unwrap();
    let names: Vec<String> = std::fs::read_dir(dir.path("out/nested"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let mut names = names;
    names.sort();
    // The report and each section's results as data: no temporary files.
    assert_eq!(names, [REPORT_FILE, "s.json", "t.json"]);
    assert!(std::fs::read_to_string(&path).unwrap().contains("more"));
}

#[test]
fn the_summary_links_each_headline_to_its_section_and_data_and_the_files_are_listed() {
    use tactus_report::Headline;
    let dir = Scratch::new("summary");
    std::fs::write(dir.path("grasps.parquet"), b"x").unwrap();
    let mut report = Report::new("summary");
    report.section("World").paragraph("no headline");
    report
        .section("Paper 001: stability")
        .headline(Headline {
            figure: "Table I, mug".into(),
            paper: Some(Value::percent(0.93, 0)),
            faithful: Some(Value::percent(0.815, 1)),
            improved: None,
            peer: Some(("kNN".into(), Value::percent(0.7, 1))),
        })
        .command("tactus stability cv --data g.parquet")
        .table(success_table().with_note("rate = placed / trials"));
    let path = report.write(&dir.0).unwrap();
    let html = std::fs::read_to_string(&path).unwrap();
    let summary = &html[html.find("<section id=\"summary\">").expect("summary")..];
    let summary = &summary[..summary.find("</section>").unwrap()];
    assert!(
        summary.contains("<a href=\"#s2\">Paper 001: stability</a>"),
        "{summary}"
    );
    assert!(
        summary.contains(">93%<") && summary.contains(">81.5%<"),
        "{summary}"
    );
    assert!(summary.contains("70.0% (kNN)"), "{summary}");
    assert!(
        summary.contains("href=\"paper-001-stability.json\""),
        "{summary}"
    );
    assert_eq!(
        summary.matches("<tr>").count(),
        2,
        "one headline row and the header"
    );
    // The rerun command, the definitions folded away, wide tables in a scrolling box.
    assert!(html.contains("<code>tactus stability cv --data g.parquet</code>"));
    assert!(html.contains("<details class=\"note\"><summary>Definitions</summary><p>rate"));
    assert!(html.contains("<div class=\"table-wrap\">"));
    // Every file of the directory is linked, the results files too.
    let files = &html[html.find("<section id=\"files\">").expect("files")..];
    for f in ["grasps.parquet", "paper-001-stability.json", "world.json"] {
        assert!(files.contains(&format!("<a href=\"{f}\">")), "{f}: {files}");
    }
    // The headline is in the section's results file too.
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path("paper-001-stability.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(v["headlines"][0]["figure"], "Table I, mug");
}
