//! Rendering every chart kind to files, and refusing bad input with typed errors.
mod common;

use common::{Scratch, check_xml, png_size};
use tactus_report::ReportError;
use tactus_report::plot::{
    BarChart, BarSeries, Chart, EventMarker, Heatmap, HeatmapGrid, HeatmapPanel, LineChart,
    LineSeries, ReliabilityBin, ReliabilityCurve, ReliabilityDiagram, RenderOptions, ScatterPlot,
    ScatterSeries, Spread, TimeSeriesChart, TimeSeriesPanel, TimeSeriesTrace, render, render_with,
};

fn line() -> LineChart {
    LineChart {
        title: "Learning curves".into(),
        x_label: "training grasps".into(),
        y_label: "accuracy".into(),
        series: vec![
            LineSeries::with_std(
                "SVM",
                vec![10.0, 20.0, 40.0, 80.0],
                vec![0.6, 0.7, 0.78, 0.82],
                vec![0.08, 0.05, 0.03, 0.02],
            ),
            LineSeries::new("chance", vec![10.0, 80.0], vec![0.5, 0.5]),
        ],
        y_range: Some((0.0, 1.0)),
    }
}

fn reliability() -> ReliabilityDiagram {
    let probs: Vec<f64> = (0..200).map(|k| (k as f64 * 0.618_034).fract()).collect();
    let outcomes: Vec<bool> = (0..200)
        .map(|k| (k as f64 * 0.414_214).fract() < probs[k])
        .collect();
    let curve = ReliabilityCurve::from_predictions("logistic", &probs, &outcomes, 10).unwrap();
    ReliabilityDiagram::new("Calibration", vec![curve])
}

fn time_series() -> TimeSeriesChart {
    let time: Vec<f64> = (0..100).map(|k| k as f64 * 0.01).collect();
    let wave: Vec<f64> = time.iter().map(|t| (t * 6.0).sin()).collect();
    let panel = |title: &str| TimeSeriesPanel {
        title: title.into(),
        y_label: "force [N]".into(),
        traces: vec![
            TimeSeriesTrace {
                name: "finger 1".into(),
                values: wave.clone(),
            },
            TimeSeriesTrace {
                name: "finger 2".into(),
                values: wave.iter().map(|v| v * 0.5).collect(),
            },
        ],
    };
    TimeSeriesChart {
        title: "Filtered forces".into(),
        time_label: "time [s]".into(),
        time: time.clone(),
        panels: vec![panel("cutoff 10 Hz"), panel("cutoff 2 Hz")],
        events: vec![
            EventMarker::new(0.2, "contact"),
            EventMarker::new(0.21, "touch-down"),
            EventMarker::new(0.9, "release"),
        ],
    }
}

fn bars() -> BarChart {
    BarChart {
        title: "Success per object".into(),
        x_label: "object".into(),
        y_label: "success rate".into(),
        groups: vec!["mug".into(), "box".into()],
        series: vec![
            BarSeries::with_errors(
                "faithful",
                vec![0.8, 0.7],
                Spread::Symmetric(vec![0.05, 0.06]),
            ),
            BarSeries::with_errors(
                "improved",
                vec![0.9, 0.85],
                Spread::Interval {
                    lower: vec![0.84, 0.78],
                    upper: vec![0.95, 0.9],
                },
            ),
        ],
        y_range: Some((0.0, 1.0)),
    }
}

fn heatmap() -> Heatmap {
    Heatmap {
        title: "Imprint".into(),
        value_label: "pressure [kPa]".into(),
        value_range: None,
        rows: 4,
        cols: 3,
        values: (0..12).map(f64::from).collect(),
    }
}

fn grid() -> HeatmapGrid {
    HeatmapGrid {
        title: "Fingers".into(),
        value_label: "pressure".into(),
        value_range: Some((0.0, 20.0)),
        columns: None,
        panels: vec![
            HeatmapPanel::new("thumb", 4, 3, (0..12).map(f64::from).collect()),
            HeatmapPanel::new("palm", 5, 5, (0..25).map(|v| f64::from(v) * 0.5).collect()),
        ],
    }
}

fn scatter() -> ScatterPlot {
    ScatterPlot {
        title: "Predicted vs measured".into(),
        x_label: "measured".into(),
        y_label: "predicted".into(),
        series: vec![ScatterSeries::new(
            "GP",
            vec![1.0, 2.0, 3.0, 4.0],
            vec![1.1, 1.9, 3.2, 3.8],
        )],
        identity_line: true,
    }
}

fn all_charts() -> Vec<(&'static str, Chart)> {
    vec![
        ("line", line().into()),
        ("reliability", reliability().into()),
        ("time_series", time_series().into()),
        ("bars", bars().into()),
        ("heatmap", heatmap().into()),
        ("grid", grid().into()),
        ("scatter", scatter().into()),
    ]
}

#[test]
fn every_chart_kind_renders_valid_svg_and_png() {
    let dir = Scratch::new("kinds");
    for (name, chart) in all_charts() {
        let rendered = render(&chart, &dir.path(&format!("nested/{name}")))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let svg = std::fs::read_to_string(&rendered.svg).unwrap();
        assert!(svg.starts_with("<svg"), "{name}: SVG starts with <svg");
        assert_eq!(check_xml(&svg), "svg", "{name}");
        assert!(
            svg.contains(chart.title()),
            "{name}: SVG holds its title as text"
        );
        let (w, h) = rendered.size;
        assert!(
            svg.contains(&format!("width=\"{w}\" height=\"{h}\"")),
            "{name}: SVG size"
        );
        assert_eq!(png_size(&rendered.png), rendered.png_size, "{name}");
        assert_eq!(
            rendered.png_size,
            (2 * w, 2 * h),
            "{name}: default PNG scale is 2"
        );
        assert_eq!(rendered.title, chart.title());
    }
}

#[test]
fn svg_output_is_deterministic() {
    let dir = Scratch::new("determinism");
    for (name, chart) in all_charts() {
        let a = render(&chart, &dir.path(&format!("{name}_a"))).unwrap();
        let b = render(&chart, &dir.path(&format!("{name}_b"))).unwrap();
        let read = |p: &std::path::Path| std::fs::read(p).unwrap();
        assert_eq!(read(&a.svg), read(&b.svg), "{name}: SVG bytes");
        assert_eq!(read(&a.png), read(&b.png), "{name}: PNG bytes");
    }
}

#[test]
fn titles_with_markup_are_escaped_in_svg() {
    let dir = Scratch::new("svg-escape");
    let mut chart = line();
    chart.title = "a < b & \"c\"".into();
    let rendered = render(&chart.into(), &dir.path("escaped")).unwrap();
    let svg = std::fs::read_to_string(&rendered.svg).unwrap();
    check_xml(&svg);
    assert!(svg.contains("a &lt; b &amp;"));
}

#[test]
fn options_set_size_and_scale_and_dotted_stems_keep_their_dots() {
    let dir = Scratch::new("options");
    let options = RenderOptions {
        size: Some((500, 400)),
        png_scale: 1,
    };
    let rendered = render_with(&scatter().into(), &dir.path("fig.6"), &options).unwrap();
    assert_eq!(rendered.svg, dir.path("fig.6.svg"));
    assert_eq!(png_size(&rendered.png), (500, 400));
    for bad in [
        RenderOptions {
            size: Some((10, 10)),
            png_scale: 1,
        },
        RenderOptions {
            size: Some((100_000, 400)),
            png_scale: 1,
        },
        RenderOptions {
            size: None,
            png_scale: 0,
        },
        RenderOptions {
            size: None,
            png_scale: 9,
        },
    ] {
        let err = render_with(&scatter().into(), &dir.path("bad"), &bad).unwrap_err();
        assert!(
            matches!(err, ReportError::InvalidChart { .. }),
            "{bad:?}: {err}"
        );
    }
    assert!(
        !dir.path("bad.svg").exists(),
        "nothing is written for a refused chart"
    );
}

#[test]
fn constant_and_single_point_series_render() {
    let dir = Scratch::new("degenerate-ok");
    let constant = LineChart {
        series: vec![LineSeries::new(
            "flat",
            vec![0.0, 1.0, 2.0],
            vec![3.0, 3.0, 3.0],
        )],
        y_range: None,
        ..line()
    };
    render(&constant.into(), &dir.path("constant")).unwrap();
    let point = ScatterPlot {
        series: vec![ScatterSeries::new("one", vec![0.0], vec![0.0])],
        ..scatter()
    };
    render(&point.into(), &dir.path("point")).unwrap();
    let untouched = Heatmap {
        values: vec![0.0; 12],
        ..heatmap()
    };
    render(&untouched.into(), &dir.path("untouched")).unwrap();
    let instant = TimeSeriesChart {
        time: vec![1.0],
        panels: vec![TimeSeriesPanel {
            title: String::new(),
            y_label: "x".into(),
            traces: vec![TimeSeriesTrace {
                name: "x".into(),
                values: vec![2.0],
            }],
        }],
        events: vec![],
        ..time_series()
    };
    render(&instant.into(), &dir.path("instant")).unwrap();
    let zeros = BarChart {
        series: vec![BarSeries::new("none", vec![0.0, 0.0])],
        y_range: None,
        ..bars()
    };
    render(&zeros.into(), &dir.path("zeros")).unwrap();
}

fn refused(chart: impl Into<Chart>) -> ReportError {
    let dir = Scratch::new("refused");
    let chart = chart.into();
    let err = render(&chart, &dir.path("x")).expect_err("chart should be refused");
    assert!(!dir.path("x.svg").exists() && !dir.path("x.png").exists());
    err
}

#[test]
fn nan_in_a_series_is_a_typed_error() {
    let mut chart = line();
    chart.series[0].y[2] = f64::NAN;
    match refused(chart) {
        ReportError::NonFinite { what, index, .. } => {
            assert!(what.contains("SVM") && what.contains('y'), "{what}");
            assert_eq!(index, 2);
        }
        other => panic!("unexpected {other}"),
    }
    let mut chart = scatter();
    chart.series[0].x[0] = f64::INFINITY;
    assert!(matches!(refused(chart), ReportError::NonFinite { .. }));
    let mut chart = time_series();
    chart.panels[1].traces[0].values[5] = f64::NAN;
    assert!(matches!(refused(chart), ReportError::NonFinite { .. }));
    let mut chart = heatmap();
    chart.values[3] = f64::NEG_INFINITY;
    assert!(matches!(refused(chart), ReportError::NonFinite { .. }));
    let mut chart = bars();
    chart.series[0].values[1] = f64::NAN;
    assert!(matches!(refused(chart), ReportError::NonFinite { .. }));
}

#[test]
fn empty_data_is_a_typed_error() {
    let chart = LineChart {
        series: vec![],
        ..line()
    };
    assert!(matches!(refused(chart), ReportError::EmptyData { .. }));
    let chart = LineChart {
        series: vec![LineSeries::new("empty", vec![], vec![])],
        ..line()
    };
    assert!(matches!(refused(chart), ReportError::EmptyData { .. }));
    let chart = BarChart {
        groups: vec![],
        ..bars()
    };
    assert!(matches!(refused(chart), ReportError::EmptyData { .. }));
    let chart = Heatmap {
        rows: 0,
        values: vec![],
        ..heatmap()
    };
    assert!(matches!(refused(chart), ReportError::EmptyData { .. }));
    let chart = TimeSeriesChart {
        panels: vec![],
        ..time_series()
    };
    assert!(matches!(refused(chart), ReportError::EmptyData { .. }));
    let empty_bins = ReliabilityCurve {
        name: "none".into(),
        bins: vec![ReliabilityBin {
            lower: 0.0,
            upper: 1.0,
            count: 0,
            mean_predicted: 0.0,
            observed: 0.0,
        }],
    };
    let chart = ReliabilityDiagram::new("empty", vec![empty_bins]);
    assert!(matches!(refused(chart), ReportError::EmptyData { .. }));
}

#[test]
fn mismatched_lengths_are_a_typed_error() {
    let mut chart = line();
    chart.series[0].y.pop();
    let err = refused(chart);
    assert!(
        matches!(
            err,
            ReportError::LengthMismatch {
                expected: 4,
                found: 3,
                ..
            }
        ),
        "{err}"
    );
    let mut chart = line();
    chart.series[0].spread = Some(Spread::Symmetric(vec![0.1]));
    assert!(matches!(refused(chart), ReportError::LengthMismatch { .. }));
    let mut chart = bars();
    chart.series[1].values.push(0.5);
    assert!(matches!(refused(chart), ReportError::LengthMismatch { .. }));
    let mut chart = heatmap();
    chart.values.push(1.0);
    assert!(matches!(refused(chart), ReportError::LengthMismatch { .. }));
    let mut chart = time_series();
    chart.panels[0].traces[1].values.truncate(10);
    assert!(matches!(refused(chart), ReportError::LengthMismatch { .. }));
    let err = ReliabilityCurve::from_predictions("m", &[0.2, 0.4], &[true], 5).unwrap_err();
    assert!(matches!(err, ReportError::LengthMismatch { .. }));
}

#[test]
fn inconsistent_descriptions_are_refused() {
    // A fixed range that would cut data off.
    let mut chart = line();
    chart.y_range = Some((0.0, 0.7));
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
    // An upside-down range.
    let mut chart = line();
    chart.y_range = Some((1.0, 0.0));
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
    // More series than colours.
    let mut chart = scatter();
    chart.series = (0..9)
        .map(|i| ScatterSeries::new(format!("s{i}"), vec![1.0], vec![1.0]))
        .collect();
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
    // A negative half-width and a value outside its interval.
    let mut chart = bars();
    chart.series[0].errors = Some(Spread::Symmetric(vec![0.1, -0.1]));
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
    let mut chart = bars();
    chart.series[1].errors = Some(Spread::Interval {
        lower: vec![0.95, 0.8],
        upper: vec![0.99, 0.9],
    });
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
    // Bars need zero inside a fixed range.
    let mut chart = bars();
    chart.y_range = Some((0.5, 1.0));
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
    // An event outside the recording, time running backwards.
    let mut chart = time_series();
    chart.events.push(EventMarker::new(5.0, "late"));
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
    let mut chart = time_series();
    chart.time.swap(3, 4);
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
    // Probabilities outside [0, 1], bins out of order.
    let err = ReliabilityCurve::from_predictions("m", &[0.2, 1.4], &[true, false], 5).unwrap_err();
    assert!(matches!(err, ReportError::InvalidChart { .. }));
    let mut chart = reliability();
    chart.curves[0].bins.swap(0, 1);
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
    // Heat-map values outside a fixed colour range; zero columns.
    let mut chart = grid();
    chart.value_range = Some((0.0, 5.0));
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
    let mut chart = grid();
    chart.columns = Some(0);
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
}

#[test]
fn extreme_magnitudes_are_errors_or_drawings_never_panics() {
    // A span that overflows f64 cannot be drawn.
    let chart = ScatterPlot {
        series: vec![ScatterSeries::new(
            "wide",
            vec![-f64::MAX, f64::MAX],
            vec![0.0, 1.0],
        )],
        identity_line: false,
        ..scatter()
    };
    assert!(matches!(refused(chart), ReportError::InvalidChart { .. }));
    // Huge and tiny but representable spans are drawn.
    let dir = Scratch::new("extreme");
    for (k, (lo, hi)) in [(1e300, 2e300), (1e-300, 2e-300), (1e9, 1e9 + 1e-6)]
        .into_iter()
        .enumerate()
    {
        let chart = LineChart {
            series: vec![LineSeries::new("s", vec![0.0, 1.0], vec![lo, hi])],
            y_range: None,
            ..line()
        };
        render(&chart.into(), &dir.path(&format!("extreme{k}")))
            .unwrap_or_else(|e| panic!("({lo}, {hi}): {e}"));
    }
}

#[test]
fn reliability_bins_and_calibration_error() {
    let probs = [0.05, 0.15, 0.95, 0.95, 1.0];
    let outcomes = [false, true, true, true, false];
    let curve = ReliabilityCurve::from_predictions("m", &probs, &outcomes, 10).unwrap();
    assert_eq!(curve.bins.len(), 10);
    assert_eq!(curve.bins[0].count, 1);
    assert_eq!(curve.bins[1].count, 1);
    // 1.0 lands in the last bin with the two 0.95s.
    let last = curve.bins[9];
    assert_eq!(last.count, 3);
    assert!((last.mean_predicted - (0.95 + 0.95 + 1.0) / 3.0).abs() < 1e-12);
    assert!((last.observed - 2.0 / 3.0).abs() < 1e-12);
    // ECE = (1 * 0.05 + 1 * 0.85 + 3 * |2/3 - 0.9667|) / 5
    let expected = (0.05 + 0.85 + 3.0 * ((0.95 + 0.95 + 1.0) / 3.0 - 2.0 / 3.0)) / 5.0;
    assert!((curve.expected_calibration_error() - expected).abs() < 1e-12);
}

#[test]
fn charts_round_trip_through_json() {
    for (name, chart) in all_charts() {
        let json = serde_json::to_string(&chart).unwrap();
        let back: Chart = serde_json::from_str(&json).unwrap();
        assert_eq!(back, chart, "{name}");
    }
}
