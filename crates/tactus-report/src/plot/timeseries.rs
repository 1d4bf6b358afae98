//! Stacked time-series panels on one time axis, with labelled event markers.
//!
//! Made for the analogues of paper 003 Fig. 3.1/3.2: the same sensor channels filtered at
//! several cutoffs, one panel per cutoff, with the moments that matter (contact, release,
//! touch-down) drawn as vertical lines through every panel.
use plotters::coord::Shift;
use plotters::drawing::DrawingArea;
use plotters::element::PathElement;
use plotters::prelude::{DrawingBackend, LineSeries as PlottersLine};
use plotters::style::Color;
use plotters::style::text_anchor::{HPos, VPos};
use serde::{Deserialize, Serialize};

use super::axis::{Axis, Fit, PAD};
use super::check::Check;
use super::frame::{
    DrawResult, PanelText, Swatch, dashes, frame, left_label_width, panel_title, series_legend,
    xy_panel,
};
use super::theme::{MUTED, Role, Theme, anchored, series_color};
use super::{Figure, Sizes};
use crate::error::ReportError;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeSeriesChart {
    pub title: String,
    /// Label of the shared time axis ("time [s]").
    pub time_label: String,
    /// Sample times shared by every trace, non-decreasing.
    pub time: Vec<f64>,
    /// Panels from top to bottom.
    pub panels: Vec<TimeSeriesPanel>,
    /// Events drawn through every panel and labelled above the top one.
    pub events: Vec<EventMarker>,
}

/// One panel: its own y axis and traces.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeSeriesPanel {
    /// Shown above the panel ("cutoff 5 Hz"); may be empty.
    pub title: String,
    pub y_label: String,
    pub traces: Vec<TimeSeriesTrace>,
}

/// One channel. Traces with the same name in different panels share a colour (and one legend
/// entry), so a channel is easy to follow down the stack.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TimeSeriesTrace {
    pub name: String,
    /// One value per sample time.
    pub values: Vec<f64>,
}

/// A moment to mark, inside the time range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EventMarker {
    pub time: f64,
    pub label: String,
}

impl EventMarker {
    pub fn new(time: f64, label: impl Into<String>) -> Self {
        EventMarker {
            time,
            label: label.into(),
        }
    }
}

pub(crate) struct Plan {
    time: Axis,
    y: Vec<Axis>,
    /// Distinct trace names in order of first appearance; a trace's colour is its index here.
    channels: Vec<String>,
}

impl Plan {
    fn color_of(&self, name: &str) -> plotters::style::RGBColor {
        series_color(self.channels.iter().position(|c| c == name).unwrap_or(0))
    }
}

const PANEL_HEIGHT: u32 = 190;

impl Figure for TimeSeriesChart {
    type Plan = Plan;

    fn plan(&self) -> Result<Plan, ReportError> {
        let check = Check::new(&self.title);
        check.non_empty("time", self.time.len())?;
        check.finite("time", &self.time)?;
        if let Some(i) = self.time.windows(2).position(|w| w[1] < w[0]) {
            return Err(check.invalid(format!("time decreases at index {}", i + 1)));
        }
        check.non_empty("panels", self.panels.len())?;
        let mut channels: Vec<String> = Vec::new();
        let mut y = Vec::with_capacity(self.panels.len());
        for (p, panel) in self.panels.iter().enumerate() {
            let what = format!("panel {p} ({:?})", panel.title);
            check.non_empty(&format!("{what} traces"), panel.traces.len())?;
            for trace in &panel.traces {
                let name = format!("{what} trace {:?}", trace.name);
                check.values(&name, &trace.values, self.time.len())?;
                if !channels.contains(&trace.name) {
                    channels.push(trace.name.clone());
                }
            }
            let values: Vec<f64> = panel
                .traces
                .iter()
                .flat_map(|t| t.values.iter().copied())
                .collect();
            y.push(check.axis(&format!("{what} y range"), &values, None, Fit::Padded)?);
        }
        check.series_count("distinct trace names", channels.len())?;
        let (t0, t1) = (self.time[0], self.time[self.time.len() - 1]);
        // The time axis spans the recording exactly; only a single instant needs widening.
        let time = if t1 > t0 {
            Axis::numeric(t0, t1, 8)
        } else {
            Axis::covering(t0, t1, PAD, 8)
        }
        .ok_or_else(|| check.invalid("the time span is too large to draw"))?;
        for (i, e) in self.events.iter().enumerate() {
            check.finite(&format!("events[{i}] ({:?}) time", e.label), &[e.time])?;
            if !time.contains(e.time) {
                return Err(check.invalid(format!(
                    "event {:?} at {} lies outside the recorded time [{t0}, {t1}]",
                    e.label, e.time
                )));
            }
        }
        Ok(Plan { time, y, channels })
    }

    fn sizes(&self, _: &Plan) -> Sizes {
        let n = self.panels.len() as u32;
        Sizes {
            default: (900, 150 + PANEL_HEIGHT * n),
            min: (400, 160 + 90 * n),
        }
    }

    fn draw<DB: DrawingBackend>(
        &self,
        plan: &Plan,
        root: &DrawingArea<DB, Shift>,
        th: &Theme,
    ) -> DrawResult<(), DB> {
        // Channel `i` is drawn in the palette's colour `i` (`Plan::color_of`).
        let legend = series_legend(plan.channels.iter().map(String::as_str), |_| {
            Swatch::Line(None)
        });
        let body = frame(root, th, &self.title, &legend)?;
        let left = left_label_width(&body, th, &plan.y.iter().collect::<Vec<_>>(), true)?;

        // Event labels go in a strip above the top panel, stacked in rows where they would
        // collide. The time-to-pixel map is known before the panels are built: the plot area
        // starts `left` pixels into the body and ends at its right edge.
        let (x_range, _) = body.get_pixel_range();
        let plot_x0 = x_range.start + left as i32;
        let to_px = |t: f64| {
            let f = (t - plan.time.lo) / (plan.time.hi - plan.time.lo);
            plot_x0 + (f * f64::from(x_range.end - plot_x0)).round() as i32
        };
        let label_style = anchored(th.text(Role::Note), HPos::Left, VPos::Top);
        let gap = th.px(8.0);
        let mut row_ends: Vec<i32> = Vec::new();
        let mut placed = Vec::with_capacity(self.events.len());
        let mut order: Vec<usize> = (0..self.events.len()).collect();
        order.sort_by(|a, b| self.events[*a].time.total_cmp(&self.events[*b].time));
        for &i in &order {
            let event = &self.events[i];
            let x = to_px(event.time) + th.px(3.0);
            let w = body.estimate_text_size(&event.label, &label_style)?.0 as i32;
            let row = match row_ends.iter().position(|end| *end + gap <= x) {
                Some(r) => r,
                None => {
                    row_ends.push(i32::MIN);
                    row_ends.len() - 1
                }
            };
            row_ends[row] = x + w;
            placed.push((i, x, row));
        }
        let row_h = th.px(18.0);
        let strip_h = if self.events.is_empty() {
            0
        } else {
            row_h * row_ends.len() as i32 + th.px(4.0)
        };
        let (strip, panels_area) = body.split_vertically(strip_h);
        let (strip_x, strip_y) = strip.get_pixel_range();
        for (i, x, row) in placed {
            // `strip` coordinates are relative to the strip's corner.
            let y = row as i32 * row_h;
            strip.draw_text(&self.events[i].label, &label_style, (x - strip_x.start, y))?;
            let line_x = to_px(self.events[i].time) - strip_x.start;
            let line_top = y + row_h / 2;
            strip.draw(&PathElement::new(
                vec![(line_x, line_top), (line_x, strip_y.end - strip_y.start)],
                MUTED.stroke_width(th.upx(1.0)),
            ))?;
        }

        // The bottom panel carries the time labels, so it gets their height on top of an
        // equal share.
        let (_, total_h) = panels_area.dim_in_pixel();
        let n = self.panels.len() as i32;
        let bottom_extra = th.px(44.0);
        let share = (total_h as i32 - bottom_extra) / n;
        let mut rest = panels_area;
        for (p, panel) in self.panels.iter().enumerate() {
            let last = p + 1 == self.panels.len();
            let area = if last {
                rest.clone()
            } else {
                let (this, below) = rest.split_vertically(share);
                rest = below;
                this
            };
            let area = panel_title(&area, th, &panel.title, left as i32)?;
            let text = PanelText {
                x_tick_labels: last,
                ..PanelText::labelled(&self.time_label, &panel.y_label)
            };
            let y_axis = &plan.y[p];
            let mut chart = xy_panel(&area, th, &plan.time, y_axis, &text, left)?;
            let event_style = MUTED.stroke_width(th.upx(1.0));
            for e in &self.events {
                chart.draw_series(
                    dashes((e.time, y_axis.lo), (e.time, y_axis.hi), 12)
                        .map(|d| PathElement::new(d, event_style)),
                )?;
            }
            let columns = chart.plotting_area().dim_in_pixel().0 as usize;
            for trace in &panel.traces {
                let color = plan.color_of(&trace.name);
                let points = decimate(&self.time, &trace.values, &plan.time, columns);
                chart.draw_series(PlottersLine::new(points, color.stroke_width(th.upx(1.5))))?;
            }
        }
        Ok(())
    }
}

/// The samples worth drawing when there are many more than pixel columns: per column the
/// first, lowest, highest and last sample, in time order. The line looks the same as the full
/// trace at this width (spikes included), while the SVG stays small: a 10 kHz recording of a
/// minute would otherwise put 600 000 points into every trace.
fn decimate(time: &[f64], values: &[f64], axis: &Axis, columns: usize) -> Vec<(f64, f64)> {
    let columns = columns.max(1);
    if time.len() <= 4 * columns {
        return time.iter().copied().zip(values.iter().copied()).collect();
    }
    let column_of = |t: f64| {
        let f = (t - axis.lo) / (axis.hi - axis.lo);
        ((f * columns as f64) as usize).min(columns - 1)
    };
    let mut out = Vec::with_capacity(4 * columns);
    let mut start = 0;
    while start < time.len() {
        let column = column_of(time[start]);
        let mut end = start + 1;
        while end < time.len() && column_of(time[end]) == column {
            end += 1;
        }
        let segment = &values[start..end];
        let arg = |better: fn(f64, f64) -> bool| {
            (0..segment.len()).fold(0, |best, i| {
                if better(segment[i], segment[best]) {
                    i
                } else {
                    best
                }
            })
        };
        let mut picks = [0, arg(|a, b| a < b), arg(|a, b| a > b), segment.len() - 1];
        picks.sort_unstable();
        for (k, i) in picks.iter().enumerate() {
            if k == 0 || *i != picks[k - 1] {
                out.push((time[start + i], segment[*i]));
            }
        }
        start = end;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_keeps_extremes_and_order() {
        let time: Vec<f64> = (0..10_000).map(|k| k as f64).collect();
        let mut values = vec![0.0; 10_000];
        values[5_003] = 7.0; // a one-sample spike
        values[8_001] = -3.0;
        let axis = Axis::numeric(0.0, 9_999.0, 5).unwrap();
        let points = decimate(&time, &values, &axis, 100);
        assert!(points.len() <= 400, "{} points", points.len());
        assert!(points.contains(&(5_003.0, 7.0)) && points.contains(&(8_001.0, -3.0)));
        assert!(
            points.windows(2).all(|w| w[0].0 < w[1].0),
            "time order kept"
        );
        assert_eq!(points.first(), Some(&(0.0, 0.0)));
        assert_eq!(points.last(), Some(&(9_999.0, 0.0)));
        // Few samples pass through untouched.
        assert_eq!(decimate(&time[..50], &values[..50], &axis, 100).len(), 50);
    }
}
