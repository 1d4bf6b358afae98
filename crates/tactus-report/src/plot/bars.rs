//! Grouped bar charts with error bars: success rates per object (group) and method (series).
use plotters::coord::Shift;
use plotters::drawing::DrawingArea;
use plotters::element::{PathElement, Rectangle};
use plotters::prelude::DrawingBackend;
use plotters::style::Color;
use serde::{Deserialize, Serialize};

use super::axis::{Axis, Fit};
use super::check::Check;
use super::frame::{Axes, DrawResult, PanelText, Swatch, series_legend, single_panel};
use super::theme::{TEXT, Theme, series_color};
use super::{Figure, Sizes, Spread};
use crate::error::ReportError;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BarChart {
    pub title: String,
    /// Label under the group names ("object"); may be empty.
    pub x_label: String,
    pub y_label: String,
    /// Group names along the x axis, one bar per series in each.
    pub groups: Vec<String>,
    /// At most eight series, each with one value per group.
    pub series: Vec<BarSeries>,
    /// Fixed y range, which must contain 0 (bars start there) and every bar and error bar.
    pub y_range: Option<(f64, f64)>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BarSeries {
    pub name: String,
    /// One value per group.
    pub values: Vec<f64>,
    /// Error bars, one per group.
    pub errors: Option<Spread>,
}

impl BarSeries {
    pub fn new(name: impl Into<String>, values: Vec<f64>) -> Self {
        BarSeries {
            name: name.into(),
            values,
            errors: None,
        }
    }

    pub fn with_errors(name: impl Into<String>, values: Vec<f64>, errors: Spread) -> Self {
        BarSeries {
            errors: Some(errors),
            ..BarSeries::new(name, values)
        }
    }
}

/// Fraction of a group's slot taken by its bars; the rest separates groups.
const GROUP_WIDTH: f64 = 0.8;

impl Figure for BarChart {
    type Plan = Axes;

    fn plan(&self) -> Result<Axes, ReportError> {
        let check = Check::new(&self.title);
        check.non_empty("groups", self.groups.len())?;
        check.series_count("series", self.series.len())?;
        let mut ys = vec![0.0];
        for s in &self.series {
            let what = format!("series {:?}", s.name);
            check.values(&format!("{what} values"), &s.values, self.groups.len())?;
            if let Some(errors) = &s.errors {
                errors.check(&check, &what, &s.values)?;
                ys.extend(errors.all_bounds(&s.values));
            }
            ys.extend_from_slice(&s.values);
        }
        // Zero is among the values, so a fixed range must contain it: bars start there.
        let y = check.axis("y range", &ys, self.y_range, Fit::FromZero)?;
        let x = Axis::categorical(&self.groups).ok_or_else(|| check.empty("groups"))?;
        Ok(Axes { x, y })
    }

    fn sizes(&self, _: &Axes) -> Sizes {
        // Room per group for its bars and its name (about 8.5 px a character at tick size).
        let longest = self
            .groups
            .iter()
            .map(|g| g.chars().count())
            .max()
            .unwrap_or(0);
        let per_group = (self.series.len() as f64 * 34.0 + 24.0).max(longest as f64 * 8.5 + 16.0);
        let width = (120.0 + per_group * self.groups.len() as f64).clamp(560.0, 2400.0);
        Sizes {
            default: (width as u32, 480),
            min: (300, 260),
        }
    }

    fn draw<DB: DrawingBackend>(
        &self,
        plan: &Axes,
        root: &DrawingArea<DB, Shift>,
        th: &Theme,
    ) -> DrawResult<(), DB> {
        let legend = series_legend(self.series.iter().map(|s| s.name.as_str()), |_| Swatch::Bar);
        let text = PanelText {
            x_desc: Some(self.x_label.as_str()).filter(|l| !l.is_empty()),
            x_grid: false,
            ..PanelText::labelled(&self.x_label, &self.y_label)
        };
        single_panel(root, th, &self.title, &legend, plan, &text, |chart| {
            let n = self.series.len() as f64;
            let slot = GROUP_WIDTH / n;
            for (i, s) in self.series.iter().enumerate() {
                let fill = series_color(i).filled();
                let x0 = |g: usize| g as f64 - GROUP_WIDTH / 2.0 + slot * i as f64;
                chart.draw_series(s.values.iter().enumerate().map(|(g, v)| {
                    let (a, b) = (x0(g) + slot * 0.06, x0(g) + slot * 0.94);
                    Rectangle::new([(a, 0.0), (b, *v)], fill)
                }))?;
                if let Some(errors) = &s.errors {
                    let style = TEXT.stroke_width(th.upx(1.5));
                    // A stem and two whiskers a third of the bar wide.
                    let whisker = slot / 6.0;
                    chart.draw_series((0..s.values.len()).flat_map(|g| {
                        let (lo, hi) = errors.bounds(&s.values, g);
                        let c = x0(g) + slot / 2.0;
                        [
                            vec![(c, lo), (c, hi)],
                            vec![(c - whisker, lo), (c + whisker, lo)],
                            vec![(c - whisker, hi), (c + whisker, hi)],
                        ]
                        .map(|points| PathElement::new(points, style))
                    }))?;
                }
            }
            Ok(())
        })
    }
}
