//! Heat maps of tactile arrays (imprints as in paper 001 Fig. 5/7), alone or as small
//! multiples sharing one colour scale, so that pressures compare across panels.
//!
//! Cells are drawn as squares of one size across every panel (a taxel is a taxel, whatever the
//! array's shape), row 0 at the top as in an image, coloured with viridis (perceptually
//! uniform and colour-blind safe).
use plotters::coord::Shift;
use plotters::drawing::DrawingArea;
use plotters::element::{PathElement, Rectangle};
use plotters::prelude::DrawingBackend;
use plotters::style::text_anchor::{HPos, VPos};
use plotters::style::{Color, RGBColor};
use serde::{Deserialize, Serialize};

use super::axis::{Axis, Fit};
use super::check::Check;
use super::frame::{DrawResult, frame};
use super::theme::{AXIS, Role, Theme, anchored, vertical};
use super::{Figure, Sizes};
use crate::error::ReportError;

/// One tactile array as a figure of its own.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Heatmap {
    pub title: String,
    /// What the colours mean, beside the colour bar ("pressure [kPa]").
    pub value_label: String,
    /// Fixed colour range (e.g. the sensor's full scale); `None` spans the data.
    pub value_range: Option<(f64, f64)>,
    pub rows: usize,
    pub cols: usize,
    /// Row-major, `rows * cols` values, row 0 drawn at the top.
    pub values: Vec<f64>,
}

/// Several tactile arrays side by side (fingers of a hand, frames of a grasp) on one colour
/// scale.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeatmapGrid {
    pub title: String,
    pub value_label: String,
    /// Fixed colour range shared by all panels; `None` spans all panels' data.
    pub value_range: Option<(f64, f64)>,
    /// Panels per row; `None` picks a near-square layout.
    pub columns: Option<usize>,
    pub panels: Vec<HeatmapPanel>,
}

/// One array inside a [`HeatmapGrid`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeatmapPanel {
    /// Shown above the array ("thumb", "t = 0.4 s"); may be empty.
    pub title: String,
    pub rows: usize,
    pub cols: usize,
    /// Row-major, `rows * cols` values, row 0 drawn at the top.
    pub values: Vec<f64>,
}

impl HeatmapPanel {
    pub fn new(title: impl Into<String>, rows: usize, cols: usize, values: Vec<f64>) -> Self {
        HeatmapPanel {
            title: title.into(),
            rows,
            cols,
            values,
        }
    }
}

pub(crate) struct Plan {
    scale: Axis,
    columns: usize,
    /// Side of one cell in logical pixels at the default size.
    cell: f64,
}

/// The single-array figure and the grid share one layout; these are the parts they differ in.
struct Layout<'a> {
    title: &'a str,
    value_label: &'a str,
    value_range: Option<(f64, f64)>,
    columns: Option<usize>,
    panels: Vec<(&'a str, usize, usize, &'a [f64])>,
}

impl Heatmap {
    fn layout(&self) -> Layout<'_> {
        Layout {
            title: &self.title,
            value_label: &self.value_label,
            value_range: self.value_range,
            columns: Some(1),
            panels: vec![("", self.rows, self.cols, &self.values)],
        }
    }
}

impl HeatmapGrid {
    fn layout(&self) -> Layout<'_> {
        Layout {
            title: &self.title,
            value_label: &self.value_label,
            value_range: self.value_range,
            columns: self.columns,
            panels: self
                .panels
                .iter()
                .map(|p| (p.title.as_str(), p.rows, p.cols, p.values.as_slice()))
                .collect(),
        }
    }
}

/// Arrays larger than this on a side would make cells too small to see at any size.
const MAX_CELLS: usize = 512;
const COLORBAR_WIDTH: f64 = 130.0;
const PANEL_PAD: f64 = 18.0;
const PANEL_TITLE: f64 = 26.0;
/// Width of one character of a panel title (logical pixels, the theme's label font).
const PANEL_TITLE_CHAR: f64 = 10.0;

impl Layout<'_> {
    fn plan(&self) -> Result<Plan, ReportError> {
        let check = Check::new(self.title);
        check.non_empty("panels", self.panels.len())?;
        let mut all = Vec::new();
        for (i, (title, rows, cols, values)) in self.panels.iter().enumerate() {
            let what = format!("panel {i} ({title:?})");
            if *rows == 0 || *cols == 0 {
                return Err(check.empty(format!("{what}: {rows}x{cols} array")));
            }
            if *rows > MAX_CELLS || *cols > MAX_CELLS {
                return Err(check.invalid(format!(
                    "{what}: {rows}x{cols} array exceeds {MAX_CELLS} cells a side"
                )));
            }
            check.values(&format!("{what} values"), values, rows * cols)?;
            all.extend_from_slice(values);
        }
        let scale = check.axis("value range", &all, self.value_range, Fit::Rounded)?;
        let n = self.panels.len();
        let largest = self
            .panels
            .iter()
            .map(|(_, r, c, _)| (*r).max(*c))
            .max()
            .unwrap_or(1) as f64;
        let target = if n == 1 { 380.0 } else { 220.0 };
        let cell = (target / largest).clamp(4.0, 48.0);
        let columns = match self.columns {
            Some(0) => return Err(check.invalid("columns must be at least 1")),
            Some(c) => c.min(n),
            // The layout whose figure is closest to 16:9, a screen's shape: the pads of a hand
            // (tall) end up in one row, many frames wrap into a few rows.
            None => (1..=n)
                .min_by(|a, b| {
                    let off = |c: usize| {
                        let (w, h) = self.figure_size(c, cell);
                        ((w / h) / (16.0 / 9.0)).ln().abs()
                    };
                    off(*a).total_cmp(&off(*b))
                })
                .unwrap_or(1),
        };
        Ok(Plan {
            scale,
            columns,
            cell,
        })
    }

    /// Figure size in logical pixels for `columns` panels a row and cells of side `cell`.
    fn figure_size(&self, columns: usize, cell: f64) -> (f64, f64) {
        let grid_rows = self.panels.len().div_ceil(columns);
        let widest = self.panels.iter().map(|p| p.2).max().unwrap_or(1) as f64;
        let tallest = self.panels.iter().map(|p| p.1).max().unwrap_or(1) as f64;
        let titled = self.panels.iter().any(|p| !p.0.is_empty());
        let title_h = if titled { PANEL_TITLE } else { 0.0 };
        // A panel is at least as wide as its title, so narrow arrays (a ReFlex finger is one
        // sensor wide) do not write their titles over each other.
        let title_w = self
            .panels
            .iter()
            .map(|p| p.0.chars().count())
            .max()
            .unwrap_or(0) as f64
            * PANEL_TITLE_CHAR;
        let panel_w = (widest * cell).max(title_w) + PANEL_PAD;
        let panel_h = tallest * cell + PANEL_PAD + title_h;
        let width = (columns as f64 * panel_w + COLORBAR_WIDTH + 40.0).max(360.0);
        let height = (grid_rows as f64 * panel_h + 70.0).max(240.0);
        (width, height)
    }

    fn sizes(&self, plan: &Plan) -> Sizes {
        let (width, height) = self.figure_size(plan.columns, plan.cell);
        Sizes {
            default: (width.ceil() as u32, height.ceil() as u32),
            min: (240, 180),
        }
    }

    fn draw<DB: DrawingBackend>(
        &self,
        plan: &Plan,
        root: &DrawingArea<DB, Shift>,
        th: &Theme,
    ) -> DrawResult<(), DB> {
        let body = frame(root, th, self.title, &[])?;
        let (body_w, body_h) = body.dim_in_pixel();
        let bar_w = f64::from(th.px(COLORBAR_WIDTH));
        let grid_rows = self.panels.len().div_ceil(plan.columns);
        let slot_w = (f64::from(body_w) - bar_w) / plan.columns as f64;
        let slot_h = f64::from(body_h) / grid_rows as f64;
        let titled = self.panels.iter().any(|p| !p.0.is_empty());
        let title_h = if titled {
            f64::from(th.px(PANEL_TITLE))
        } else {
            0.0
        };
        let pad = f64::from(th.px(PANEL_PAD));
        // One cell size for every panel: the largest that fits every panel in its slot.
        let cell = self
            .panels
            .iter()
            .map(|(_, rows, cols, _)| {
                ((slot_w - pad) / *cols as f64).min((slot_h - pad - title_h) / *rows as f64)
            })
            .fold(f64::INFINITY, f64::min)
            .max(1.0);
        // Slots only as wide as the widest panel needs, and the maps with the colour bar
        // centred as one block: a wide title must not push the bar away from the maps.
        let widest = self.panels.iter().map(|p| p.2).max().unwrap_or(1) as f64;
        let slot_w = slot_w.min(widest * cell + pad);
        let content_w = slot_w * plan.columns as f64;
        let offset = ((f64::from(body_w) - bar_w - content_w) / 2.0).max(0.0);
        let (maps, bar) = body.split_horizontally((offset + content_w).round() as i32);
        draw_colorbar(&bar, th, &plan.scale, self.value_label)?;
        let gap = if cell >= f64::from(th.px(10.0)) {
            th.px(1.0)
        } else {
            0
        };
        let title_style = anchored(th.text(Role::Panel), HPos::Center, VPos::Top);
        for (k, (title, rows, cols, values)) in self.panels.iter().enumerate() {
            let (gr, gc) = (k / plan.columns, k % plan.columns);
            let w = cell * *cols as f64;
            let h = cell * *rows as f64;
            let x0 = offset + gc as f64 * slot_w + (slot_w - w) / 2.0;
            let y0 = gr as f64 * slot_h + (slot_h - h - title_h) / 2.0 + title_h;
            if !title.is_empty() {
                let cx = (x0 + w / 2.0).round() as i32;
                maps.draw_text(title, &title_style, (cx, (y0 - title_h).round() as i32))?;
            }
            for r in 0..*rows {
                for c in 0..*cols {
                    let color = colour_of(&plan.scale, values[r * cols + c]);
                    let a = (x0 + c as f64 * cell, y0 + r as f64 * cell);
                    let b = (a.0 + cell, a.1 + cell);
                    maps.draw(&Rectangle::new(
                        [
                            (a.0.round() as i32, a.1.round() as i32),
                            (b.0.round() as i32 - gap, b.1.round() as i32 - gap),
                        ],
                        color.filled(),
                    ))?;
                }
            }
        }
        Ok(())
    }
}

/// Viridis (van der Walt and Smith, matplotlib; public domain) at nine evenly spaced points;
/// linear interpolation between them stays within a few levels of the full 256-entry map.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (0x44, 0x01, 0x54),
    (0x47, 0x2D, 0x7B),
    (0x3B, 0x52, 0x8B),
    (0x2C, 0x72, 0x8E),
    (0x21, 0x90, 0x8C),
    (0x27, 0xAD, 0x81),
    (0x5D, 0xC8, 0x63),
    (0xAA, 0xDC, 0x32),
    (0xFD, 0xE7, 0x25),
];

/// The viridis colour of `value` on `scale` (clamped, so rounding at the ends is harmless).
fn colour_of(scale: &Axis, value: f64) -> RGBColor {
    let t = ((value - scale.lo) / (scale.hi - scale.lo)).clamp(0.0, 1.0);
    let pos = t * (VIRIDIS.len() - 1) as f64;
    let k = (pos.floor() as usize).min(VIRIDIS.len() - 2);
    let f = pos - k as f64;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    let mix = |x: u8, y: u8| (f64::from(x) + (f64::from(y) - f64::from(x)) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A vertical colour bar with the scale's ticks to its right and the value label beyond.
fn draw_colorbar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    th: &Theme,
    scale: &Axis,
    label: &str,
) -> DrawResult<(), DB> {
    let (_, h) = area.dim_in_pixel();
    let x0 = th.px(16.0);
    let x1 = x0 + th.px(18.0);
    let top = th.px(24.0);
    let bottom = h as i32 - th.px(24.0);
    if bottom <= top {
        return Ok(());
    }
    let steps = 64;
    let span = f64::from(bottom - top);
    for k in 0..steps {
        // Step k covers the k-th slice from the bottom (low values) upwards.
        let y_hi = bottom - (span * (k + 1) as f64 / steps as f64).round() as i32;
        let y_lo = bottom - (span * k as f64 / steps as f64).round() as i32;
        let v = scale.lo + (scale.hi - scale.lo) * (k as f64 + 0.5) / steps as f64;
        area.draw(&Rectangle::new(
            [(x0, y_hi), (x1, y_lo)],
            colour_of(scale, v).filled(),
        ))?;
    }
    area.draw(&Rectangle::new(
        [(x0, top), (x1, bottom)],
        AXIS.stroke_width(th.upx(1.0)),
    ))?;
    let tick_style = anchored(th.text(Role::Tick), HPos::Left, VPos::Center);
    let mut widest = 0;
    for (t, text) in scale.ticks().iter().zip(scale.labels()) {
        let y = bottom - (span * (t - scale.lo) / (scale.hi - scale.lo)).round() as i32;
        area.draw(&PathElement::new(
            vec![(x1, y), (x1 + th.px(4.0), y)],
            AXIS.stroke_width(th.upx(1.0)),
        ))?;
        area.draw_text(text, &tick_style, (x1 + th.px(7.0), y))?;
        widest = widest.max(area.estimate_text_size(text, &tick_style)?.0 as i32);
    }
    if !label.is_empty() {
        let style = vertical(anchored(th.text(Role::Axis), HPos::Center, VPos::Top));
        let x = x1 + th.px(14.0) + widest;
        area.draw_text(label, &style, (x, (top + bottom) / 2))?;
    }
    Ok(())
}

macro_rules! heatmap_figure {
    ($ty:ty) => {
        impl Figure for $ty {
            type Plan = Plan;

            fn plan(&self) -> Result<Plan, ReportError> {
                self.layout().plan()
            }

            fn sizes(&self, plan: &Plan) -> Sizes {
                self.layout().sizes(plan)
            }

            fn draw<DB: DrawingBackend>(
                &self,
                plan: &Plan,
                root: &DrawingArea<DB, Shift>,
                th: &Theme,
            ) -> DrawResult<(), DB> {
                self.layout().draw(plan, root, th)
            }
        }
    };
}

heatmap_figure!(Heatmap);
heatmap_figure!(HeatmapGrid);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn narrow_panels_are_as_wide_as_their_titles() {
        let grid = |title: &str| HeatmapGrid {
            title: "counts".into(),
            value_label: "counts".into(),
            value_range: None,
            columns: Some(3),
            panels: (1..=3)
                .map(|f| HeatmapPanel::new(format!("{title}{f}"), 14, 1, vec![1.0; 14]))
                .collect(),
        };
        let width = |g: &HeatmapGrid| {
            let layout = g.layout();
            let plan = layout.plan().unwrap();
            layout.figure_size(plan.columns, plan.cell).0
        };
        // Three one-sensor-wide fingers: each panel holds its 7-character title.
        let titled = width(&grid("finger"));
        assert!(
            titled >= 3.0 * (7.0 * PANEL_TITLE_CHAR + PANEL_PAD) + COLORBAR_WIDTH,
            "{titled}"
        );
        assert!(titled > width(&grid("")));
    }
}
