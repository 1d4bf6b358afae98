//! Scatter plots: predicted against measured, one feature against another.
use plotters::coord::Shift;
use plotters::drawing::DrawingArea;
use plotters::prelude::{DrawingBackend, PathElement};
use plotters::style::Color;
use serde::{Deserialize, Serialize};

use super::axis::{Axis, Fit};
use super::check::Check;
use super::frame::{
    DrawResult, LegendEntry, Marker, PanelText, Swatch, dashes, draw_marker, frame,
    left_label_width, xy_panel,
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

pub(crate) struct Plan {
    x: Axis,
    y: Axis,
}

impl Figure for ScatterPlot {
    type Plan = Plan;

    fn title(&self) -> &str {
        &self.title
    }

    fn plan(&self) -> Result<Plan, ReportError> {
        let check = Check::new(&self.title);
        check.series_count("series", self.series.len())?;
        let mut xs = Vec::new();
        let mut ys = Vec::new();
        for s in &self.series {
            let what = format!("series {:?}", s.name);
            check.non_empty(&format!("{what} x"), s.x.len())?;
            check.values(&format!("{what} x"), &s.x, s.x.len())?;
            check.values(&format!("{what} y"), &s.y, s.x.len())?;
            xs.extend_from_slice(&s.x);
            ys.extend_from_slice(&s.y);
        }
        if self.identity_line {
            // One range for both axes, so that y = x runs corner to corner at 45 degrees.
            let both: Vec<f64> = xs.iter().chain(&ys).copied().collect();
            let axis = check.axis("data range", &both, None, Fit::Padded)?;
            return Ok(Plan {
                x: axis.clone(),
                y: axis,
            });
        }
        Ok(Plan {
            x: check.axis("x range", &xs, None, Fit::Padded)?,
            y: check.axis("y range", &ys, None, Fit::Padded)?,
        })
    }

    fn sizes(&self, _: &Plan) -> Sizes {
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
        plan: &Plan,
        root: &DrawingArea<DB, Shift>,
        th: &Theme,
    ) -> DrawResult<(), DB> {
        let mut legend: Vec<LegendEntry> = self
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| LegendEntry {
                name: s.name.clone(),
                color: series_color(i),
                swatch: Swatch::Point(Marker::for_series(i)),
            })
            .collect();
        if self.identity_line {
            legend.push(LegendEntry {
                name: "y = x".to_string(),
                color: MUTED,
                swatch: Swatch::Dashed,
            });
        }
        let body = frame(root, th, &self.title, &legend)?;
        let left = left_label_width(&body, th, &[&plan.y], true)?;
        let text = PanelText {
            x_desc: Some(&self.x_label),
            y_desc: Some(&self.y_label),
            x_tick_labels: true,
            x_grid: true,
        };
        let mut chart = xy_panel(&body, th, &plan.x, &plan.y, &text, left)?;
        if self.identity_line {
            let (lo, hi) = (plan.x.lo, plan.x.hi);
            let style = MUTED.stroke_width(th.upx(1.5));
            chart
                .draw_series(dashes((lo, lo), (hi, hi), 30).map(|d| PathElement::new(d, style)))?;
        }
        for (i, s) in self.series.iter().enumerate() {
            // Slightly translucent, so that piles of overlapping points read as denser.
            let style = series_color(i).mix(0.8).filled();
            for (x, y) in s.x.iter().zip(&s.y) {
                let at = chart.backend_coord(&(*x, *y));
                draw_marker(root, th, at, Marker::for_series(i), style)?;
            }
        }
        Ok(())
    }
}
