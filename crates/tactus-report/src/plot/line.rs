//! Line charts with optional shaded bands: learning curves (mean +/- std over folds, paper
//! 001 Fig. 6), convergence traces, anything indexed by a numeric x.
use plotters::coord::Shift;
use plotters::drawing::DrawingArea;
use plotters::element::Polygon;
use plotters::prelude::{DrawingBackend, LineSeries as PlottersLine};
use plotters::style::Color;
use serde::{Deserialize, Serialize};

use super::axis::Fit;
use super::check::Check;
use super::frame::{
    Axes, BAND_ALPHA, DrawResult, Marker, PanelText, Swatch, draw_markers, series_legend,
    single_panel,
};
use super::theme::{Theme, series_color};
use super::{Figure, Sizes, Spread};
use crate::error::ReportError;

/// Several series against a shared numeric x axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// At most eight (the palette's size), drawn in order, later ones on top.
    pub series: Vec<LineSeries>,
    /// Fixed y range (e.g. `(0.0, 1.0)` for accuracies); `None` fits the data and bands. Data
    /// outside a fixed range is an error rather than silently cut off.
    pub y_range: Option<(f64, f64)>,
}

/// One line: points joined in the given order (sort by x first for a function of x).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LineSeries {
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// A shaded band around the line, one entry per point.
    pub spread: Option<Spread>,
    /// Whether each point gets a marker as well.
    pub markers: bool,
}

/// Series with at most this many points get markers by default: on a short learning curve the
/// measured points matter, on a long trace markers would merge into a smear.
const MARKER_LIMIT: usize = 25;

impl LineSeries {
    /// A plain line.
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        let markers = x.len() <= MARKER_LIMIT;
        LineSeries {
            name: name.into(),
            x,
            y,
            spread: None,
            markers,
        }
    }

    /// A mean line with a band of one standard deviation either side.
    pub fn with_std(name: impl Into<String>, x: Vec<f64>, mean: Vec<f64>, std: Vec<f64>) -> Self {
        LineSeries {
            spread: Some(Spread::Symmetric(std)),
            ..LineSeries::new(name, x, mean)
        }
    }
}

impl Figure for LineChart {
    type Plan = Axes;

    fn plan(&self) -> Result<Axes, ReportError> {
        let check = Check::new(&self.title);
        check.series_count("series", self.series.len())?;
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for s in &self.series {
            let what = format!("series {:?}", s.name);
            check.points(&what, &s.x, &s.y)?;
            if let Some(spread) = &s.spread {
                spread.check(&check, &what, &s.y)?;
                ys.extend(spread.all_bounds(&s.y));
            }
            xs.extend_from_slice(&s.x);
            ys.extend_from_slice(&s.y);
        }
        Ok(Axes {
            x: check.axis("x range", &xs, None, Fit::Padded)?,
            y: check.axis("y range", &ys, self.y_range, Fit::Padded)?,
        })
    }

    fn sizes(&self, _: &Axes) -> Sizes {
        Sizes {
            default: (800, 500),
            min: (320, 240),
        }
    }

    fn draw<DB: DrawingBackend>(
        &self,
        plan: &Axes,
        root: &DrawingArea<DB, Shift>,
        th: &Theme,
    ) -> DrawResult<(), DB> {
        let legend = series_legend(self.series.iter().map(|s| s.name.as_str()), |i| {
            match (&self.series[i].spread, self.series[i].markers) {
                (Some(_), _) => Swatch::Band,
                (None, true) => Swatch::Line(Some(Marker::for_series(i))),
                (None, false) => Swatch::Line(None),
            }
        });
        let text = PanelText::labelled(&self.x_label, &self.y_label);
        single_panel(root, th, &self.title, &legend, plan, &text, |chart| {
            // Bands first, so that every line stays visible on top of every band.
            for (i, s) in self.series.iter().enumerate() {
                if let Some(spread) = &s.spread {
                    let n = s.y.len();
                    let upper = (0..n).map(|k| (s.x[k], spread.bounds(&s.y, k).1));
                    let lower = (0..n).rev().map(|k| (s.x[k], spread.bounds(&s.y, k).0));
                    let outline: Vec<(f64, f64)> = upper.chain(lower).collect();
                    let fill = series_color(i).mix(BAND_ALPHA).filled();
                    chart.draw_series(std::iter::once(Polygon::new(outline, fill)))?;
                }
            }
            for (i, s) in self.series.iter().enumerate() {
                let color = series_color(i);
                let points = || s.x.iter().copied().zip(s.y.iter().copied());
                chart.draw_series(PlottersLine::new(
                    points(),
                    color.stroke_width(th.line_width()),
                ))?;
                if s.markers {
                    let marker = Marker::for_series(i);
                    draw_markers(root, th, chart, points(), marker, color.filled())?;
                }
            }
            Ok(())
        })
    }
}
