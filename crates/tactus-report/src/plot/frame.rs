//! Pieces every chart is built from: the title, the legend strip, an x-y panel with our axes,
//! and markers. Charts compose these, so a change of style lands everywhere at once.
use plotters::chart::{ChartBuilder, ChartContext};
use plotters::coord::Shift;
use plotters::coord::cartesian::Cartesian2d;
use plotters::drawing::{DrawingArea, DrawingAreaErrorKind};
use plotters::element::{Circle, PathElement, Polygon, Rectangle};
use plotters::prelude::DrawingBackend;
use plotters::style::text_anchor::{HPos, VPos};
use plotters::style::{Color, RGBColor, ShapeStyle, TRANSPARENT};

use super::axis::{Axis, AxisCoord};
use super::theme::{AXIS, BACKGROUND, GRID, MUTED, Role, Theme, anchored, series_color};

/// The error of any drawing call on backend `DB`.
pub(crate) type DrawErr<DB> = DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>;
pub(crate) type DrawResult<T, DB> = Result<T, DrawErr<DB>>;

/// The coordinate system of an x-y panel.
pub(crate) type XyCoord = Cartesian2d<AxisCoord, AxisCoord>;
pub(crate) type Xy<'a, DB> = ChartContext<'a, DB, XyCoord>;

/// Shape of a point marker. Series get different shapes as well as colours, so that they stay
/// apart in greyscale print too.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Marker {
    Circle,
    Square,
    Triangle,
    Diamond,
}

impl Marker {
    pub(crate) fn for_series(index: usize) -> Marker {
        [
            Marker::Circle,
            Marker::Square,
            Marker::Triangle,
            Marker::Diamond,
        ][index % 4]
    }
}

/// How a legend entry's swatch is drawn.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Swatch {
    /// A line, with a marker on it if given.
    Line(Option<Marker>),
    /// A line over a shaded band.
    Band,
    /// A lone marker.
    Point(Marker),
    /// A filled box.
    Bar,
    /// A dashed line (reference lines).
    Dashed,
}

pub(crate) struct LegendEntry {
    pub(crate) name: String,
    pub(crate) color: RGBColor,
    pub(crate) swatch: Swatch,
}

impl LegendEntry {
    /// The entry of a reference line (y = x, perfect calibration), drawn dashed and muted so
    /// that it reads as a guide rather than as data.
    pub(crate) fn reference(name: &str) -> LegendEntry {
        LegendEntry {
            name: name.to_string(),
            color: MUTED,
            swatch: Swatch::Dashed,
        }
    }
}

/// One legend entry a series, series `i` in the palette's colour `i` (the colour its drawing
/// uses) with the swatch `swatch(i)`.
pub(crate) fn series_legend<'a>(
    names: impl IntoIterator<Item = &'a str>,
    swatch: impl Fn(usize) -> Swatch,
) -> Vec<LegendEntry> {
    names
        .into_iter()
        .enumerate()
        .map(|(i, name)| LegendEntry {
            name: name.to_string(),
            color: series_color(i),
            swatch: swatch(i),
        })
        .collect()
}

/// Opacity of shaded bands (mean +/- std), light enough that overlapping bands stay readable.
pub(crate) const BAND_ALPHA: f64 = 0.2;

/// Fills the figure, draws the title and the legend strip under it, and returns the area left
/// for the chart body (with an outer margin).
pub(crate) fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    th: &Theme,
    title: &str,
    legend: &[LegendEntry],
) -> DrawResult<DrawingArea<DB, Shift>, DB> {
    root.fill(&BACKGROUND)?;
    let (width, _) = root.dim_in_pixel();
    let mut top = th.px(10.0);
    if !title.is_empty() {
        let style = anchored(th.text(Role::Title), HPos::Center, VPos::Top);
        root.draw_text(title, &style, (width as i32 / 2, top))?;
        top += root.estimate_text_size(title, &style)?.1 as i32 + th.px(8.0);
    }
    if !legend.is_empty() {
        top = draw_legend(root, th, legend, top)? + th.px(4.0);
    }
    let (_, body) = root.split_vertically(top);
    Ok(body.margin(th.px(4.0), th.px(12.0), th.px(8.0), th.px(20.0)))
}

/// Lays the legend entries out in centred rows starting at `top`; returns the y below them.
fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    th: &Theme,
    legend: &[LegendEntry],
    top: i32,
) -> DrawResult<i32, DB> {
    let (width, _) = root.dim_in_pixel();
    let style = th.text(Role::Legend);
    let swatch_w = th.px(26.0);
    let gap = th.px(6.0);
    let spacing = th.px(20.0);
    let available = width as i32 - 2 * th.px(16.0);
    let row_h = th.px(22.0);
    // Widths first, then greedy rows: an entry moves to the next row when it would overflow.
    let widths = legend
        .iter()
        .map(|e| Ok(swatch_w + gap + root.estimate_text_size(&e.name, &style)?.0 as i32))
        .collect::<DrawResult<Vec<i32>, DB>>()?;
    let mut rows: Vec<(usize, usize, i32)> = Vec::new(); // (first, end, width)
    for (i, w) in widths.iter().enumerate() {
        match rows.last_mut() {
            Some((_, end, row_w)) if *row_w + spacing + w <= available => {
                *end = i + 1;
                *row_w += spacing + w;
            }
            _ => rows.push((i, i + 1, *w)),
        }
    }
    let text_style = anchored(style, HPos::Left, VPos::Center);
    for (r, (first, end, row_w)) in rows.iter().enumerate() {
        let cy = top + r as i32 * row_h + row_h / 2;
        let mut x = (width as i32 - row_w) / 2;
        for (entry, w) in legend[*first..*end].iter().zip(&widths[*first..*end]) {
            draw_swatch(root, th, entry, (x, cy), swatch_w)?;
            root.draw_text(&entry.name, &text_style, (x + swatch_w + gap, cy))?;
            x += w + spacing;
        }
    }
    Ok(top + rows.len() as i32 * row_h)
}

fn draw_swatch<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    th: &Theme,
    entry: &LegendEntry,
    (x, cy): (i32, i32),
    w: i32,
) -> DrawResult<(), DB> {
    let line = entry.color.stroke_width(th.line_width());
    let half = th.px(6.0);
    match entry.swatch {
        Swatch::Line(marker) => {
            root.draw(&PathElement::new(vec![(x, cy), (x + w, cy)], line))?;
            if let Some(m) = marker {
                draw_marker(root, th, (x + w / 2, cy), m, entry.color.filled())?;
            }
        }
        Swatch::Band => {
            let fill = entry.color.mix(BAND_ALPHA).filled();
            root.draw(&Rectangle::new([(x, cy - half), (x + w, cy + half)], fill))?;
            root.draw(&PathElement::new(vec![(x, cy), (x + w, cy)], line))?;
        }
        Swatch::Point(m) => draw_marker(root, th, (x + w / 2, cy), m, entry.color.filled())?,
        Swatch::Bar => {
            let fill = entry.color.filled();
            root.draw(&Rectangle::new(
                [(x + w / 4, cy - half), (x + 3 * w / 4, cy + half)],
                fill,
            ))?
        }
        Swatch::Dashed => {
            let dash = w / 5;
            for k in [0, 2, 4] {
                let x0 = x + k * dash;
                root.draw(&PathElement::new(vec![(x0, cy), (x0 + dash, cy)], line))?;
            }
        }
    }
    Ok(())
}

/// Draws `marker` at each of `points`, data coordinates of `chart`. Markers go on `root` in
/// backend pixels, so that they keep their size and shape whatever the axes' scales.
pub(crate) fn draw_markers<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    th: &Theme,
    chart: &Xy<'_, DB>,
    points: impl IntoIterator<Item = (f64, f64)>,
    marker: Marker,
    style: ShapeStyle,
) -> DrawResult<(), DB> {
    for point in points {
        draw_marker(root, th, chart.backend_coord(&point), marker, style)?;
    }
    Ok(())
}

/// Draws a marker centred on backend pixel `at` (absolute: `root` is the whole figure).
pub(crate) fn draw_marker<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    th: &Theme,
    (x, y): (i32, i32),
    marker: Marker,
    style: ShapeStyle,
) -> DrawResult<(), DB> {
    let r = th.px(4.0);
    match marker {
        Marker::Circle => root.draw(&Circle::new((x, y), r, style)),
        Marker::Square => root.draw(&Rectangle::new([(x - r, y - r), (x + r, y + r)], style)),
        Marker::Triangle => {
            let s = th.px(5.0);
            root.draw(&Polygon::new(
                vec![(x, y - s), (x + s, y + s * 3 / 4), (x - s, y + s * 3 / 4)],
                style,
            ))
        }
        Marker::Diamond => {
            let s = th.px(5.0);
            root.draw(&Polygon::new(
                vec![(x, y - s), (x + s, y), (x, y + s), (x - s, y)],
                style,
            ))
        }
    }
}

/// What to write around an x-y panel.
pub(crate) struct PanelText<'s> {
    pub(crate) x_desc: Option<&'s str>,
    pub(crate) y_desc: Option<&'s str>,
    /// Whether the x ticks are labelled (stacked panels label only the bottom one).
    pub(crate) x_tick_labels: bool,
    /// Whether vertical grid lines are drawn (not for categorical x axes).
    pub(crate) x_grid: bool,
}

impl<'s> PanelText<'s> {
    /// Both axes described, the x ticks labelled and the full grid: the text of a chart's only
    /// panel, or of the bottom one of a stack.
    pub(crate) fn labelled(x_desc: &'s str, y_desc: &'s str) -> Self {
        PanelText {
            x_desc: Some(x_desc),
            y_desc: Some(y_desc),
            x_tick_labels: true,
            x_grid: true,
        }
    }
}

/// The x and y axes of a one-panel chart: the plan of line, scatter and bar charts.
pub(crate) struct Axes {
    pub(crate) x: Axis,
    pub(crate) y: Axis,
}

/// Width of the left label area that fits the tick labels of all `axes` and, if `desc`, a
/// rotated description; stacked panels share one width so their plot areas line up.
pub(crate) fn left_label_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    th: &Theme,
    axes: &[&Axis],
    desc: bool,
) -> DrawResult<u32, DB> {
    let style = th.text(Role::Tick);
    let mut widest = 0;
    for axis in axes {
        for label in axis.labels() {
            widest = widest.max(area.estimate_text_size(label, &style)?.0);
        }
    }
    let desc_w = if desc {
        area.estimate_text_size("Ay", &th.text(Role::Axis))?.1 + th.upx(10.0)
    } else {
        0
    };
    Ok(widest + desc_w + th.upx(14.0))
}

/// Height of the bottom label area for the given text.
fn bottom_label_height<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    th: &Theme,
    text: &PanelText<'_>,
) -> DrawResult<u32, DB> {
    if !text.x_tick_labels {
        return Ok(th.upx(6.0));
    }
    let ticks = area.estimate_text_size("0.9", &th.text(Role::Tick))?.1 + th.upx(12.0);
    let desc = match text.x_desc {
        Some(_) => area.estimate_text_size("Ay", &th.text(Role::Axis))?.1 + th.upx(10.0),
        None => 0,
    };
    Ok(ticks + desc)
}

/// Builds an x-y panel on `area` with our axes, grid and labels, ready for series.
pub(crate) fn xy_panel<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    th: &Theme,
    x: &Axis,
    y: &Axis,
    text: &PanelText<'_>,
    left: u32,
) -> DrawResult<Xy<'a, DB>, DB> {
    let bottom = bottom_label_height(area, th, text)?;
    let mut chart = ChartBuilder::on(area)
        .margin_top(th.px(6.0))
        .x_label_area_size(bottom)
        .y_label_area_size(left)
        .build_cartesian_2d(x.coord(), y.coord())?;
    let x_fmt = |v: &f64| {
        if text.x_tick_labels {
            x.label_at(*v)
        } else {
            String::new()
        }
    };
    let y_fmt = |v: &f64| y.label_at(*v);
    let mut mesh = chart.configure_mesh();
    mesh.x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .bold_line_style(GRID.stroke_width(th.upx(1.0)))
        .light_line_style(TRANSPARENT)
        .axis_style(AXIS.stroke_width(th.upx(1.0)))
        .label_style(th.text(Role::Tick))
        .axis_desc_style(th.text(Role::Axis))
        .set_all_tick_mark_size(th.upx(4.0));
    if !text.x_grid {
        mesh.disable_x_mesh();
    }
    if let Some(d) = text.x_desc.filter(|_| text.x_tick_labels) {
        mesh.x_desc(d);
    }
    if let Some(d) = text.y_desc {
        mesh.y_desc(d);
    }
    mesh.draw()?;
    Ok(chart)
}

/// A one-panel chart: the title and legend ([`frame`]), then one x-y panel over the whole body
/// with room for its y tick labels, handed to `draw` for the data.
pub(crate) fn single_panel<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    th: &Theme,
    title: &str,
    legend: &[LegendEntry],
    axes: &Axes,
    text: &PanelText<'_>,
    draw: impl FnOnce(&mut Xy<'_, DB>) -> DrawResult<(), DB>,
) -> DrawResult<(), DB> {
    let body = frame(root, th, title, legend)?;
    let left = left_label_width(&body, th, &[&axes.y], true)?;
    let mut chart = xy_panel(&body, th, &axes.x, &axes.y, text, left)?;
    draw(&mut chart)
}

/// Draws a panel's own title (stacked panels, small multiples) and returns the area below it.
pub(crate) fn panel_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    th: &Theme,
    title: &str,
    left: i32,
) -> DrawResult<DrawingArea<DB, Shift>, DB> {
    if title.is_empty() {
        return Ok(area.clone());
    }
    let style = th.text_colored(Role::Panel, MUTED);
    let top = th.px(10.0);
    area.draw_text(title, &style, (left, top))?;
    let h = top + area.estimate_text_size(title, &style)?.1 as i32 + th.px(4.0);
    Ok(area.split_vertically(h).1)
}

/// Dashes along the segment from `a` to `b` in data coordinates: `count` dashes separated by
/// gaps of the same length. Separate segments look identical in SVG and PNG, which backend
/// dash patterns do not.
pub(crate) fn dashes(
    a: (f64, f64),
    b: (f64, f64),
    count: usize,
) -> impl Iterator<Item = Vec<(f64, f64)>> {
    let pieces = (2 * count).max(1) - 1;
    let at = move |k: usize| {
        let t = k as f64 / pieces as f64;
        (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
    };
    (0..count).map(move |d| vec![at(2 * d), at(2 * d + 1)])
}
