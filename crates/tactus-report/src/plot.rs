//! Charts of experiment results, each written as an SVG and a PNG.
//!
//! A chart is a plain description ([`LineChart`], [`ReliabilityDiagram`], [`TimeSeriesChart`],
//! [`BarChart`], [`Heatmap`], [`HeatmapGrid`], [`ScatterPlot`]) turned into a [`Chart`] and
//! given to [`render`], which checks the data (NaN, empty series, mismatched lengths are typed
//! errors, never panics), then writes `<stem>.svg` and `<stem>.png`.
//!
//! - SVG keeps text as text; its bytes depend only on the description, so figures can be
//!   diffed and cached.
//! - PNG is rasterised with the embedded DejaVu Sans font (no system font library needed), at
//!   twice the SVG's pixel size by default so it stays sharp on high-density screens.
//! - Colours come from the Okabe-Ito palette (colour-blind safe), heat maps use viridis, and
//!   series differ in marker shape as well as colour.
//!
//! ```no_run
//! use std::path::Path;
//! use tactus_report::plot::{render, LineChart, LineSeries};
//!
//! let chart = LineChart {
//!     title: "Learning curve".into(),
//!     x_label: "training grasps".into(),
//!     y_label: "accuracy".into(),
//!     series: vec![LineSeries::with_std("SVM", vec![10.0, 20.0, 40.0], vec![0.6, 0.7, 0.8], vec![0.05, 0.04, 0.02])],
//!     y_range: Some((0.0, 1.0)),
//! };
//! let rendered = render(&chart.into(), Path::new("out/learning_curve"))?;
//! println!("wrote {}", rendered.svg.display());
//! # Ok::<(), tactus_report::ReportError>(())
//! ```
mod axis;
mod bars;
mod check;
mod frame;
mod heatmap;
mod line;
mod reliability;
mod scatter;
mod theme;
mod timeseries;

use std::ffi::OsString;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use plotters::backend::{BitMapBackend, SVGBackend};
use plotters::coord::Shift;
use plotters::drawing::{DrawingArea, IntoDrawingArea};
use plotters::prelude::DrawingBackend;
use serde::{Deserialize, Serialize};

pub use bars::{BarChart, BarSeries};
pub use heatmap::{Heatmap, HeatmapGrid, HeatmapPanel};
pub use line::{LineChart, LineSeries};
pub use reliability::{ReliabilityBin, ReliabilityCurve, ReliabilityDiagram};
pub use scatter::{ScatterPlot, ScatterSeries};
pub use timeseries::{EventMarker, TimeSeriesChart, TimeSeriesPanel, TimeSeriesTrace};

use crate::error::ReportError;
use check::Check;
use frame::DrawResult;
use theme::Theme;

/// Uncertainty around a series of values: the shaded band of a line, the error bar of a bar.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Spread {
    /// Value +/- half-width, one half-width per value (one standard deviation, a standard
    /// error). Half-widths must be non-negative.
    Symmetric(Vec<f64>),
    /// Explicit lower and upper bounds per value (a percentile band, a Wilson interval); each
    /// value must lie between its bounds.
    Interval { lower: Vec<f64>, upper: Vec<f64> },
}

impl Spread {
    /// Checks the spread against the `values` it surrounds.
    fn check(&self, check: &Check<'_>, what: &str, values: &[f64]) -> Result<(), ReportError> {
        match self {
            Spread::Symmetric(half) => {
                check.values(&format!("{what} spread"), half, values.len())?;
                if let Some(i) = half.iter().position(|h| *h < 0.0) {
                    return Err(check.invalid(format!("{what} spread[{i}] is negative")));
                }
            }
            Spread::Interval { lower, upper } => {
                check.values(&format!("{what} lower bound"), lower, values.len())?;
                check.values(&format!("{what} upper bound"), upper, values.len())?;
                let outside =
                    (0..values.len()).find(|&i| !(lower[i] <= values[i] && values[i] <= upper[i]));
                if let Some(i) = outside {
                    return Err(check.invalid(format!(
                        "{what}[{i}] = {} lies outside its interval [{}, {}]",
                        values[i], lower[i], upper[i]
                    )));
                }
            }
        }
        Ok(())
    }

    /// The lower and upper bound around `values[i]`.
    fn bounds(&self, values: &[f64], i: usize) -> (f64, f64) {
        match self {
            Spread::Symmetric(half) => (values[i] - half[i], values[i] + half[i]),
            Spread::Interval { lower, upper } => (lower[i], upper[i]),
        }
    }

    /// Every bound, for axis ranges.
    fn all_bounds(&self, values: &[f64]) -> Vec<f64> {
        (0..values.len())
            .flat_map(|i| {
                let (lo, hi) = self.bounds(values, i);
                [lo, hi]
            })
            .collect()
    }
}

/// Any chart [`render`] can draw.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Chart {
    Line(LineChart),
    Reliability(ReliabilityDiagram),
    TimeSeries(TimeSeriesChart),
    Bars(BarChart),
    Heatmap(Heatmap),
    HeatmapGrid(HeatmapGrid),
    Scatter(ScatterPlot),
}

macro_rules! chart_from {
    ($($ty:ident => $variant:ident),* $(,)?) => {
        $(impl From<$ty> for Chart {
            fn from(chart: $ty) -> Self {
                Chart::$variant(chart)
            }
        })*
    };
}

chart_from!(
    LineChart => Line,
    ReliabilityDiagram => Reliability,
    TimeSeriesChart => TimeSeries,
    BarChart => Bars,
    Heatmap => Heatmap,
    HeatmapGrid => HeatmapGrid,
    ScatterPlot => Scatter,
);

impl Chart {
    /// The chart's title (also the alt text of its image in a report).
    pub fn title(&self) -> &str {
        match self {
            Chart::Line(c) => &c.title,
            Chart::Reliability(c) => &c.title,
            Chart::TimeSeries(c) => &c.title,
            Chart::Bars(c) => &c.title,
            Chart::Heatmap(c) => &c.title,
            Chart::HeatmapGrid(c) => &c.title,
            Chart::Scatter(c) => &c.title,
        }
    }
}

/// Overrides of [`render`]'s defaults.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RenderOptions {
    /// Figure size in logical pixels (the SVG's size); `None` picks one from the content.
    pub size: Option<(u32, u32)>,
    /// PNG pixels per logical pixel, 1 to 4.
    pub png_scale: u32,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            size: None,
            png_scale: 2,
        }
    }
}

/// Largest PNG in pixels (width times height), about 120 MB of RGB while drawing.
const MAX_PNG_PIXELS: u64 = 40_000_000;

/// The files one chart was written to.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rendered {
    /// The chart's title, for captions and alt text.
    pub title: String,
    pub svg: PathBuf,
    pub png: PathBuf,
    /// Size of the SVG, in logical pixels.
    pub size: (u32, u32),
    /// Size of the PNG, in pixels.
    pub png_size: (u32, u32),
}

/// Renders `chart` to `<stem>.svg` and `<stem>.png` with default options (size from the
/// content, PNG at twice the SVG's resolution). Missing parent directories are created.
pub fn render(chart: &Chart, stem: &Path) -> Result<Rendered, ReportError> {
    render_with(chart, stem, &RenderOptions::default())
}

/// [`render`] with explicit options.
pub fn render_with(
    chart: &Chart,
    stem: &Path,
    options: &RenderOptions,
) -> Result<Rendered, ReportError> {
    let title = chart.title();
    match chart {
        Chart::Line(c) => render_figure(c, title, stem, options),
        Chart::Reliability(c) => render_figure(c, title, stem, options),
        Chart::TimeSeries(c) => render_figure(c, title, stem, options),
        Chart::Bars(c) => render_figure(c, title, stem, options),
        Chart::Heatmap(c) => render_figure(c, title, stem, options),
        Chart::HeatmapGrid(c) => render_figure(c, title, stem, options),
        Chart::Scatter(c) => render_figure(c, title, stem, options),
    }
}

/// What each chart kind provides to the shared rendering path.
///
/// `plan` does every check and every fallible computation (axes, layout); `draw` only draws,
/// once for the SVG and once for the PNG, so both show the same thing.
trait Figure {
    type Plan;

    /// Validates the description and prepares what drawing needs.
    fn plan(&self) -> Result<Self::Plan, ReportError>;

    /// Default size in logical pixels, and the smallest size the layout can hold.
    fn sizes(&self, plan: &Self::Plan) -> Sizes;

    fn draw<DB: DrawingBackend>(
        &self,
        plan: &Self::Plan,
        root: &DrawingArea<DB, Shift>,
        th: &Theme,
    ) -> DrawResult<(), DB>;
}

struct Sizes {
    default: (u32, u32),
    min: (u32, u32),
}

/// Renders `figure`, whose title is `title` ([`Chart::title`]).
fn render_figure<F: Figure>(
    figure: &F,
    title: &str,
    stem: &Path,
    options: &RenderOptions,
) -> Result<Rendered, ReportError> {
    let check = Check::new(title);
    let plan = figure.plan()?;
    let sizes = figure.sizes(&plan);
    // The default is at least wide enough for the title.
    let title_w = theme::approx_text_width(title, theme::Role::Title) + 40.0;
    let default = (sizes.default.0.max(title_w.ceil() as u32), sizes.default.1);
    let size = options.size.unwrap_or(default);
    check.size(size, sizes.min)?;
    let scale = options.png_scale;
    if !(1..=4).contains(&scale) {
        return Err(check.invalid(format!("png_scale {scale} must be 1 to 4")));
    }
    let png_size = (size.0 * scale, size.1 * scale);
    if u64::from(png_size.0) * u64::from(png_size.1) > MAX_PNG_PIXELS {
        return Err(check.invalid(format!(
            "PNG of {}x{} pixels exceeds {MAX_PNG_PIXELS} pixels; lower png_scale or the size",
            png_size.0, png_size.1
        )));
    }
    if !theme::ensure_font() {
        return Err(check.invalid("the embedded font could not be loaded"));
    }
    let svg_path = with_suffix(stem, ".svg")?;
    let png_path = with_suffix(stem, ".png")?;
    if let Some(dir) = svg_path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    }

    let mut svg = String::new();
    guarded(&svg_path, || {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        figure.draw(&plan, &root, &Theme::new(1.0))?;
        root.present()
    })?;
    tactus_io::atomic::write(&svg_path, svg.as_bytes())?;

    // The bitmap encoder picks the format from the extension, so the temporary file ends in
    // `.png` too; it is renamed over the target once complete.
    let tmp_png = tactus_io::atomic::temp_sibling(&png_path, ".png")?;
    let drawn = guarded(&png_path, || {
        let root = BitMapBackend::new(&tmp_png, png_size).into_drawing_area();
        figure.draw(&plan, &root, &Theme::new(f64::from(scale)))?;
        root.present()
    });
    if let Err(e) = drawn {
        let _ = std::fs::remove_file(&tmp_png);
        return Err(e);
    }
    tactus_io::atomic::commit(&tmp_png, &png_path)?;

    Ok(Rendered {
        title: title.to_string(),
        svg: svg_path,
        png: png_path,
        size,
        png_size,
    })
}

/// Runs a drawing pass, turning backend errors, and any panic inside plotters, into
/// [`ReportError::Plot`]. Planning already rules out the inputs plotters is known to
/// panic on; catching the unwind is the backstop that keeps "never a panic" true for the ones
/// nobody has found yet.
fn guarded<E: std::fmt::Display>(
    path: &Path,
    pass: impl FnOnce() -> Result<(), E>,
) -> Result<(), ReportError> {
    let fail = |reason: String| ReportError::Plot {
        path: path.to_path_buf(),
        reason,
    };
    match catch_unwind(AssertUnwindSafe(pass)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) => Err(fail(e.to_string())),
        Err(panic) => {
            let msg = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Err(fail(format!("plotting backend panicked: {msg}")))
        }
    }
}

/// `stem` with `suffix` appended (not substituted: a stem like `fig.6` keeps its dot).
fn with_suffix(stem: &Path, suffix: &str) -> Result<PathBuf, ReportError> {
    if stem.file_name().is_none() {
        return Err(ReportError::io(
            stem,
            std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "an output stem needs a file name",
            ),
        ));
    }
    let mut name = OsString::from(stem.as_os_str());
    name.push(suffix);
    Ok(PathBuf::from(name))
}

#[cfg(test)]
mod tests {
    use super::theme::{Role, ensure_font};
    use super::*;

    /// Dark pixels after drawing `text` in the title style on a white 300x60 bitmap.
    fn ink(text: &str) -> usize {
        assert!(ensure_font());
        let (w, h) = (300u32, 60u32);
        let mut buf = vec![0u8; (w * h * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            root.fill(&theme::BACKGROUND).unwrap();
            root.draw_text(text, &Theme::new(1.0).text(Role::Title), (10, 10))
                .unwrap();
            root.present().unwrap();
        }
        buf.chunks(3).filter(|p| p.iter().all(|c| *c < 128)).count()
    }

    #[test]
    fn png_text_is_rasterised_with_the_embedded_font() {
        assert_eq!(ink(""), 0);
        let one = ink("T");
        let word = ink("Tactus 0.9");
        assert!(one > 10, "a glyph leaves ink ({one} dark pixels)");
        assert!(word > 4 * one, "more glyphs, more ink ({word} vs {one})");
    }
}
