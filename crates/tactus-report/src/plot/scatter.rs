//! Scatter plots: predicted against measured, one feature against another.
use plotters::coord::Shift;
use plotters::drawing::DrawingArea;
use plotters::prelude::{DrawingBackend, PathElement};
use plotters::style::Color;
use serde::{Deserialize, Serialize};

use super::axis::Fit;
use super::check::Check;
use super::frame::{
    Axes, DrawResult, LegendEntry, Marker, PanelText, Swatch, dashes, draw_markers, series_legend,
    single_panel,
};
use super::theme::{MUTED, Theme, series_color};
use super::{Figure, Sizes};
use crate::error::ReportError;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScatterPlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// At most eight; each gets its own colour and marker shape.
    pub series: Vec<ScatterSeries>,
    /// Draw the line y = x (for predicted-against-measured plots).
    pub identity_line: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScatterSeries {
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

impl ScatterSeries {
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        ScatterSeries {
            name: name.into(),
            x,
            y,
        }
    }
}

impl Figure for ScatterPlot {
    type Plan = Axes;

    fn plan(&self) -> Result<Axes, ReportError> {
        let check = Check::new(&self.title);
        check.series_count("series", self.series.len())?;
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for s in &self.series {
            check.points(&format!("series {:?}", s.name), &s.x, &s.y)?;
            xs.extend_from_slice(&s.x);
            ys.extend_from_slice(&s.y);
        }
        if self.identity_line {
            // One range for both axes, so that y = x runs corner to corner at 45 degrees.
            let both: Vec<f64> = xs.iter().chain(&ys).copied().collect();
            let axis = check.axis("data range", &both, None, Fit::Padded)?;
            return Ok(Axes {
                x: axis.clone(),
                y: axis,
            });
        }
        Ok(Axes {
            x: check.axis("x range", &xs, None, Fit::Padded)?,
            y: check.axis("y range", &ys, None, Fit::Padded)?,
        })
    }

    fn sizes(&self, _: &Axes) -> Sizes {
        if self.identity_line {
            Sizes {
                default: (620, 640),
                min: (300, 300),
            }
        } else {
            Sizes {
                default: (720, 540),
                min: (300, 240),
            }
        }
    }

    fn draw<DB: DrawingBackend>(
        &self,
        plan: &Axes,
        root: &DrawingArea<DB, Shift>,
        th: &Theme,
    ) -> DrawResult<(), DB> {
        let mut legend = series_legend(self.series.iter().map(|s| s.name.as_str()), |i| {
            Swatch::Point(Marker::for_series(i))
        });
        if self.identity_line {
            legend.push(LegendEntry::reference("y = x"));
        }
        let text = PanelText::labelled(&self.x_label, &self.y_label);
        single_panel(root, th, &self.title, &legend, plan, &text, |chart| {
            if self.identity_line {
                let (lo, hi) = (plan.x.lo, plan.x.hi);
                let style = MUTED.stroke_width(th.upx(1.5));
                chart.draw_series(
                    dashes((lo, lo), (hi, hi), 30).map(|d| PathElement::new(d, style)),
                )?;
            }
            for (i, s) in self.series.iter().enumerate() {
                // Slightly translucent, so that piles of overlapping points read as denser.
                let style = series_color(i).mix(0.8).filled();
                let points = s.x.iter().copied().zip(s.y.iter().copied());
                draw_markers(root, th, chart, points, Marker::for_series(i), style)?;
            }
            Ok(())
        })
    }
}
