//! Reliability diagrams: is a predicted probability of success what it claims to be?
//!
//! The upper panel plots, per probability bin, the mean prediction against the observed
//! frequency of success, with the diagonal of perfect calibration; the lower panel shows how
//! many predictions fell in each bin, without which a wild point on a nearly empty bin would
//! look as important as one on a full bin.
use plotters::coord::Shift;
use plotters::drawing::DrawingArea;
use plotters::element::{PathElement, Rectangle};
use plotters::prelude::{DrawingBackend, LineSeries as PlottersLine};
use plotters::style::Color;
use serde::{Deserialize, Serialize};

use super::axis::Axis;
use super::check::Check;
use super::frame::{
    DrawResult, LegendEntry, Marker, PanelText, Swatch, dashes, draw_markers, frame,
    left_label_width, series_legend, xy_panel,
};
use super::theme::{MUTED, Theme, series_color};
use super::{Figure, Sizes};
use crate::error::ReportError;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReliabilityDiagram {
    pub title: String,
    /// What is being predicted, for the x axis ("predicted P(stable grasp)").
    pub x_label: String,
    /// One curve per model, at most eight.
    pub curves: Vec<ReliabilityCurve>,
}

impl ReliabilityDiagram {
    /// A diagram with the generic axis label "predicted probability".
    pub fn new(title: impl Into<String>, curves: Vec<ReliabilityCurve>) -> Self {
        ReliabilityDiagram {
            title: title.into(),
            x_label: "predicted probability".to_string(),
            curves,
        }
    }
}

/// The calibration of one model: its predictions binned by predicted probability.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReliabilityCurve {
    pub name: String,
    /// Bins in increasing order, not overlapping, inside [0, 1].
    pub bins: Vec<ReliabilityBin>,
}

/// One probability bin.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReliabilityBin {
    pub lower: f64,
    pub upper: f64,
    /// Number of predictions in the bin; an empty bin has no point on the curve.
    pub count: u64,
    /// Mean predicted probability of the bin's predictions (ignored when `count` is 0).
    pub mean_predicted: f64,
    /// Fraction of the bin's predictions whose outcome was a success (ignored when `count`
    /// is 0).
    pub observed: f64,
}

impl ReliabilityCurve {
    /// Bins `probabilities` (of success) with their `outcomes` into `bins` equal-width bins
    /// over [0, 1]; a probability of exactly 1 goes into the last bin.
    pub fn from_predictions(
        name: impl Into<String>,
        probabilities: &[f64],
        outcomes: &[bool],
        bins: usize,
    ) -> Result<Self, ReportError> {
        let name = name.into();
        let check = Check::new(&name);
        check.non_empty("probabilities", probabilities.len())?;
        check.values("probabilities", probabilities, probabilities.len())?;
        check.same_len("outcomes", probabilities.len(), outcomes.len())?;
        if bins == 0 {
            return Err(check.invalid("the number of bins must be at least 1"));
        }
        if let Some(i) = probabilities.iter().position(|p| !(0.0..=1.0).contains(p)) {
            return Err(check.invalid(format!(
                "probabilities[{i}] = {} is outside [0, 1]",
                probabilities[i]
            )));
        }
        let mut count = vec![0u64; bins];
        let mut sum_p = vec![0.0; bins];
        let mut successes = vec![0u64; bins];
        for (p, outcome) in probabilities.iter().zip(outcomes) {
            let b = ((p * bins as f64) as usize).min(bins - 1);
            count[b] += 1;
            sum_p[b] += p;
            successes[b] += u64::from(*outcome);
        }
        let bins = (0..bins)
            .map(|b| {
                let n = count[b].max(1) as f64;
                ReliabilityBin {
                    lower: b as f64 / bins as f64,
                    upper: (b + 1) as f64 / bins as f64,
                    count: count[b],
                    mean_predicted: if count[b] > 0 { sum_p[b] / n } else { 0.0 },
                    observed: successes[b] as f64 / n,
                }
            })
            .collect();
        Ok(ReliabilityCurve { name, bins })
    }

    /// Expected calibration error: the count-weighted mean of |observed - predicted| over the
    /// bins (Naeini et al. 2015). 0 for a perfectly calibrated model.
    pub fn expected_calibration_error(&self) -> f64 {
        let total: u64 = self.bins.iter().map(|b| b.count).sum();
        if total == 0 {
            return 0.0;
        }
        self.bins
            .iter()
            .map(|b| b.count as f64 * (b.observed - b.mean_predicted).abs())
            .sum::<f64>()
            / total as f64
    }

    fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.bins
            .iter()
            .filter(|b| b.count > 0)
            .map(|b| (b.mean_predicted, b.observed))
    }

    fn check(&self, check: &Check<'_>) -> Result<(), ReportError> {
        let what = format!("curve {:?} bins", self.name);
        check.non_empty(&what, self.bins.len())?;
        let mut previous_upper = 0.0;
        for (i, b) in self.bins.iter().enumerate() {
            let fields = [b.lower, b.upper, b.mean_predicted, b.observed];
            check.finite(&format!("{what}[{i}] fields"), &fields)?;
            let slack = 1e-9;
            let well_placed =
                b.lower >= previous_upper - slack && b.lower < b.upper && b.upper <= 1.0 + slack;
            if !well_placed {
                return Err(check.invalid(format!(
                    "{what}[{i}] [{}, {}] must be inside [0, 1], increasing, not overlapping",
                    b.lower, b.upper
                )));
            }
            previous_upper = b.upper;
            let inside = b.mean_predicted >= b.lower - slack && b.mean_predicted <= b.upper + slack;
            if b.count > 0 && !(inside && (0.0..=1.0).contains(&b.observed)) {
                return Err(check.invalid(format!(
                    "{what}[{i}]: mean prediction {} must lie in its bin and observed frequency {} in [0, 1]",
                    b.mean_predicted, b.observed
                )));
            }
        }
        if self.bins.iter().all(|b| b.count == 0) {
            return Err(check.empty(format!("{what} (every bin has count 0)")));
        }
        Ok(())
    }
}

pub(crate) struct Plan {
    probability: Axis,
    counts: Axis,
}

impl Figure for ReliabilityDiagram {
    type Plan = Plan;

    fn plan(&self) -> Result<Plan, ReportError> {
        let check = Check::new(&self.title);
        check.series_count("curves", self.curves.len())?;
        for curve in &self.curves {
            curve.check(&check)?;
        }
        let max_count = self
            .curves
            .iter()
            .flat_map(|c| c.bins.iter().map(|b| b.count))
            .max()
            .unwrap_or(1);
        let probability =
            Axis::numeric(-0.03, 1.03, 5).ok_or_else(|| check.invalid("probability axis"))?;
        let counts = Axis::integer(0.0, max_count as f64 * 1.1, 3)
            .ok_or_else(|| check.invalid("count axis"))?;
        Ok(Plan {
            probability,
            counts,
        })
    }

    fn sizes(&self, _: &Plan) -> Sizes {
        Sizes {
            default: (620, 720),
            min: (320, 420),
        }
    }

    fn draw<DB: DrawingBackend>(
        &self,
        plan: &Plan,
        root: &DrawingArea<DB, Shift>,
        th: &Theme,
    ) -> DrawResult<(), DB> {
        let mut legend = series_legend(self.curves.iter().map(|c| c.name.as_str()), |i| {
            Swatch::Line(Some(Marker::for_series(i)))
        });
        legend.push(LegendEntry::reference("perfectly calibrated"));
        let body = frame(root, th, &self.title, &legend)?;
        let (_, height) = body.dim_in_pixel();
        let (upper, lower) = body.split_vertically((f64::from(height) * 0.7) as i32);
        let p = &plan.probability;
        let left = left_label_width(&body, th, &[p, &plan.counts], true)?;

        let calibration = PanelText {
            x_desc: None,
            y_desc: Some("observed frequency"),
            x_tick_labels: false,
            x_grid: true,
        };
        let mut chart = xy_panel(&upper, th, p, p, &calibration, left)?;
        let diagonal = MUTED.stroke_width(th.upx(1.5));
        chart.draw_series(
            dashes((0.0, 0.0), (1.0, 1.0), 25).map(|d| PathElement::new(d, diagonal)),
        )?;
        for (i, curve) in self.curves.iter().enumerate() {
            let color = series_color(i);
            chart.draw_series(PlottersLine::new(
                curve.points(),
                color.stroke_width(th.line_width()),
            ))?;
            let marker = Marker::for_series(i);
            draw_markers(root, th, &chart, curve.points(), marker, color.filled())?;
        }

        let histogram = PanelText::labelled(&self.x_label, "count");
        let mut counts = xy_panel(&lower, th, p, &plan.counts, &histogram, left)?;
        let n = self.curves.len() as f64;
        for (i, curve) in self.curves.iter().enumerate() {
            let fill = series_color(i).mix(0.85).filled();
            counts.draw_series(curve.bins.iter().filter(|b| b.count > 0).map(|b| {
                // Curves share each bin side by side, with a small gap between bins.
                let width = (b.upper - b.lower) * 0.9 / n;
                let x0 = b.lower + (b.upper - b.lower) * 0.05 + width * i as f64;
                Rectangle::new([(x0, 0.0), (x0 + width, b.count as f64)], fill)
            }))?;
        }
        Ok(())
    }
}
