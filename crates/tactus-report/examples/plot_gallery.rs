//! Renders one chart of each kind, and a report linking them, into a directory:
//!
//! ```text
//! cargo run -p tactus-report --example plot_gallery -- /tmp/gallery
//! ```
//!
//! The data are illustrative shapes computed in closed form (no experiment is run), chosen to
//! look like what the experiments produce, so that the styles can be judged.
use std::path::{Path, PathBuf};

use tactus_report::ReportError;
use tactus_report::plot::{
    BarChart, BarSeries, Chart, EventMarker, Heatmap, HeatmapGrid, HeatmapPanel, LineChart,
    LineSeries, ReliabilityCurve, ReliabilityDiagram, Rendered, ScatterPlot, ScatterSeries, Spread,
    TimeSeriesChart, TimeSeriesPanel, TimeSeriesTrace, render,
};
use tactus_report::{Cell, Report, Table, Value};

fn main() {
    let dir = match std::env::args_os().nth(1) {
        Some(d) => PathBuf::from(d),
        None => {
            eprintln!("usage: plot_gallery <output directory>");
            std::process::exit(2);
        }
    };
    match gallery(&dir) {
        Ok(report) => println!("wrote {}", report.display()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}

fn gallery(dir: &Path) -> Result<PathBuf, ReportError> {
    let plots = dir.join("plots");
    let draw = |name: &str, chart: Chart| render(&chart, &plots.join(name));

    let learning = draw("learning_curves", learning_curves().into())?;
    let reliability = draw("reliability", reliability()?.into())?;
    let series = draw("filter_cutoffs", time_series().into())?;
    let bars = draw("success_rates", success_rates().into())?;
    let imprint = draw("imprint", imprint().into())?;
    let fingers = draw("imprint_fingers", fingers().into())?;
    let scatter = draw("predicted_vs_measured", scatter().into())?;

    let mut table = Table::new(
        "Grasp success per object",
        ["object", "method", "trials", "success"],
    )
    .with_note("Paper values: illustrative, not taken from a paper.");
    for (object, method, trials, ours, paper) in [
        ("mug", "faithful", 200, 0.87, Some(0.85)),
        ("mug", "improved", 200, 0.93, None),
        ("box", "faithful", 200, 0.79, Some(0.81)),
        ("box", "improved", 200, 0.88, None),
    ] {
        table.push_row(vec![
            Cell::text(object),
            Cell::text(method),
            Cell::int(trials),
            Cell::compared(Value::percent(ours, 1), paper.map(|p| Value::percent(p, 1))),
        ])?;
    }
    print!("{table}");

    let mut report = Report::new("Tactus plot gallery");
    report
        .section("About")
        .paragraph("One chart of each kind Tactus draws, on illustrative data.")
        .code(format!(
            "cargo run -p tactus-report --example plot_gallery -- {}",
            dir.display()
        ));
    let figures: [(&str, &Rendered, &str); 7] = [
        (
            "Learning curves",
            &learning,
            "Mean accuracy over folds, shaded ± one standard deviation.",
        ),
        (
            "Calibration",
            &reliability,
            "Binned predicted probability against observed success.",
        ),
        (
            "Time series",
            &series,
            "One channel pair per filter cutoff, with grasp events.",
        ),
        (
            "Success rates",
            &bars,
            "Per object and method, with 95% intervals.",
        ),
        (
            "Tactile imprint",
            &imprint,
            "One pad's pressure at the end of the lift.",
        ),
        (
            "Imprints per finger",
            &fingers,
            "All pads on one colour scale.",
        ),
        (
            "Scatter",
            &scatter,
            "Predicted against measured, with y = x.",
        ),
    ];
    for (heading, image, caption) in figures {
        report.section(heading).figure(image, caption);
    }
    report.section("Tables").table(table);
    report.write(dir)
}

fn learning_curves() -> LineChart {
    let sizes: Vec<f64> = [10.0, 20.0, 40.0, 80.0, 160.0, 320.0].to_vec();
    let curve = |ceiling: f64, rate: f64| -> (Vec<f64>, Vec<f64>) {
        let mean = sizes
            .iter()
            .map(|n| ceiling - (ceiling - 0.5) * (-n / rate).exp())
            .collect();
        let std = sizes.iter().map(|n| 0.12 / (1.0 + n / 40.0)).collect();
        (mean, std)
    };
    let (svm, svm_std) = curve(0.86, 60.0);
    let (gp, gp_std) = curve(0.91, 45.0);
    LineChart {
        title: "Stability prediction: learning curves".into(),
        x_label: "training grasps".into(),
        y_label: "accuracy".into(),
        series: vec![
            LineSeries::with_std("SVM (paper 001)", sizes.clone(), svm, svm_std),
            LineSeries::with_std("GP classifier", sizes.clone(), gp, gp_std),
            LineSeries::new("chance", vec![10.0, 320.0], vec![0.5, 0.5]),
        ],
        y_range: Some((0.4, 1.0)),
    }
}

fn reliability() -> Result<ReliabilityDiagram, ReportError> {
    // Deterministic pseudo-random probabilities and outcomes (a Weyl sequence), one model
    // over-confident, one calibrated.
    let n = 2000;
    let u = |k: usize, a: f64| (k as f64 * a).fract();
    let probs: Vec<f64> = (0..n).map(|k| u(k, 0.618_033_988_7)).collect();
    let calibrated: Vec<bool> = (0..n).map(|k| u(k, 0.414_213_562_3) < probs[k]).collect();
    let overconfident: Vec<bool> = (0..n)
        .map(|k| u(k, 0.414_213_562_3) < 0.5 + (probs[k] - 0.5) * 0.6)
        .collect();
    Ok(ReliabilityDiagram::new(
        "Calibration of P(stable)",
        vec![
            ReliabilityCurve::from_predictions("logistic", &probs, &calibrated, 10)?,
            ReliabilityCurve::from_predictions("SVM + Platt", &probs, &overconfident, 10)?,
        ],
    ))
}

fn time_series() -> TimeSeriesChart {
    let time: Vec<f64> = (0..600).map(|k| k as f64 * 0.005).collect();
    let force = |t: f64| {
        let contact = 0.6;
        let release = 2.3;
        if t < contact || t > release {
            0.0
        } else {
            4.0 * (1.0 - (-(t - contact) * 8.0).exp()) + 0.6 * (t * 37.0).sin() * (t * 11.0).cos()
        }
    };
    let raw: Vec<f64> = time.iter().map(|t| force(*t)).collect();
    // Exponential smoothing as a stand-in for a low-pass at each cutoff.
    let smooth = |values: &[f64], alpha: f64| -> Vec<f64> {
        let mut out = Vec::with_capacity(values.len());
        let mut s = 0.0;
        for v in values {
            s += alpha * (v - s);
            out.push(s);
        }
        out
    };
    let panels = [(50.0, 0.9), (10.0, 0.3), (2.0, 0.06)]
        .into_iter()
        .map(|(cutoff, alpha)| {
            let f1 = smooth(&raw, alpha);
            let f2: Vec<f64> = f1.iter().map(|v| v * 0.8).collect();
            TimeSeriesPanel {
                title: format!("cutoff {cutoff} Hz"),
                y_label: "force [N]".into(),
                traces: vec![
                    TimeSeriesTrace {
                        name: "finger 1".into(),
                        values: f1,
                    },
                    TimeSeriesTrace {
                        name: "finger 2".into(),
                        values: f2,
                    },
                ],
            }
        })
        .collect();
    TimeSeriesChart {
        title: "Normal force at three filter cutoffs".into(),
        time_label: "time [s]".into(),
        time,
        panels,
        events: vec![
            EventMarker::new(0.6, "contact"),
            EventMarker::new(0.66, "both fingers"),
            EventMarker::new(1.8, "touch-down"),
            EventMarker::new(2.3, "release"),
        ],
    }
}

fn success_rates() -> BarChart {
    let groups: Vec<String> = ["mug", "box", "sphere", "bottle", "can"]
        .map(String::from)
        .to_vec();
    let interval = |rates: &[f64]| {
        // Normal-approximation 95% interval on 100 trials, clipped to [0, 1].
        let half = |p: f64| 1.96 * (p * (1.0 - p) / 100.0).sqrt();
        Spread::Interval {
            lower: rates.iter().map(|p| (p - half(*p)).max(0.0)).collect(),
            upper: rates.iter().map(|p| (p + half(*p)).min(1.0)).collect(),
        }
    };
    let faithful = vec![0.82, 0.75, 0.64, 0.71, 0.78];
    let improved = vec![0.91, 0.86, 0.79, 0.84, 0.88];
    let open_loop = vec![0.55, 0.61, 0.32, 0.44, 0.58];
    BarChart {
        title: "Grasp success per object".into(),
        x_label: "object".into(),
        y_label: "success rate".into(),
        groups,
        series: vec![
            BarSeries::with_errors("open loop", open_loop.clone(), interval(&open_loop)),
            BarSeries::with_errors("faithful", faithful.clone(), interval(&faithful)),
            BarSeries::with_errors("improved", improved.clone(), interval(&improved)),
        ],
        y_range: Some((0.0, 1.0)),
    }
}

/// A pressure blob on a `rows x cols` pad, centred at (`r0`, `c0`) in cells.
fn blob(rows: usize, cols: usize, r0: f64, c0: f64, peak: f64, width: f64) -> Vec<f64> {
    (0..rows * cols)
        .map(|k| {
            let (r, c) = ((k / cols) as f64, (k % cols) as f64);
            let d2 = ((r - r0) / width).powi(2) + ((c - c0) / (width * 0.7)).powi(2);
            peak * (-d2).exp()
        })
        .collect()
}

fn imprint() -> Heatmap {
    Heatmap {
        title: "Imprint of a cylinder on the thumb pad".into(),
        value_label: "pressure [kPa]".into(),
        value_range: None,
        rows: 14,
        cols: 6,
        values: blob(14, 6, 6.5, 2.5, 38.0, 3.0),
    }
}

fn fingers() -> HeatmapGrid {
    HeatmapGrid {
        title: "Imprints at the end of the lift".into(),
        value_label: "pressure [kPa]".into(),
        value_range: Some((0.0, 50.0)),
        columns: None,
        panels: vec![
            HeatmapPanel::new("thumb", 14, 6, blob(14, 6, 6.5, 2.5, 38.0, 3.0)),
            HeatmapPanel::new("index", 14, 6, blob(14, 6, 3.0, 3.5, 45.0, 2.2)),
            HeatmapPanel::new("middle", 14, 6, blob(14, 6, 4.0, 2.0, 25.0, 2.5)),
            HeatmapPanel::new("palm", 10, 10, blob(10, 10, 5.0, 4.5, 12.0, 3.5)),
        ],
    }
}

fn scatter() -> ScatterPlot {
    let measured: Vec<f64> = (0..80)
        .map(|k| 0.5 + 3.0 * (k as f64 * 0.618_034).fract())
        .collect();
    let noise = |k: usize, a: f64| ((k as f64 * a).fract() - 0.5) * 0.5;
    let gp: Vec<f64> = measured
        .iter()
        .enumerate()
        .map(|(k, m)| m + noise(k, 0.7548))
        .collect();
    let linear: Vec<f64> = measured
        .iter()
        .enumerate()
        .map(|(k, m)| 0.3 + 0.8 * m + 1.6 * noise(k, 0.5698))
        .collect();
    ScatterPlot {
        title: "Predicted against measured slip force".into(),
        x_label: "measured [N]".into(),
        y_label: "predicted [N]".into(),
        series: vec![
            ScatterSeries::new("GP regression", measured.clone(), gp),
            ScatterSeries::new("linear", measured, linear),
        ],
        identity_line: true,
    }
}
