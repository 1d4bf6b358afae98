//! The look shared by every chart: the embedded font, text sizes, line widths, the palette.
//!
//! Every length is given in logical pixels (the SVG's units) and multiplied by the theme's
//! scale, so the PNG, drawn at a higher resolution, looks exactly like the SVG, only sharper.
use std::sync::OnceLock;

use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{Color, FontFamily, FontStyle, FontTransform, RGBColor, TextStyle};

/// DejaVu Sans, embedded so that PNG text renders without fontconfig or freetype on the machine
/// (plotters' `ab_glyph` path rasterises glyphs itself). Licence: `assets/fonts/LICENSE-DejaVu.txt`.
static FONT_BYTES: &[u8] = include_bytes!("../../../../assets/fonts/DejaVuSans.ttf");

/// The family name written into SVG `font-family` attributes and used to look the embedded
/// font up when rasterising. An SVG viewer without DejaVu Sans falls back along the list;
/// the fallbacks are no wider than DejaVu Sans, so text never overflows the space laid out for it.
pub(crate) const FONT_FAMILY: &str = "DejaVu Sans, Bitstream Vera Sans, Arial, sans-serif";

/// Registers the embedded font with plotters, once per process. Returns false if the font
/// bytes were rejected (they are embedded at build time, so this means a corrupt checkout).
pub(crate) fn ensure_font() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        // Under our own family name for everything we draw, and under plotters' default family
        // so that any text plotters draws with its default style still finds a font.
        let ours = plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES);
        let default = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_BYTES);
        ours.is_ok() && default.is_ok()
    })
}

/// Okabe and Ito's palette ("Color Universal Design", 2002), distinguishable under the common
/// colour-vision deficiencies. Ordered so that the first colours are those that read well as
/// thin lines on white; yellow comes last.
pub(crate) const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
    RGBColor(240, 228, 66),  // yellow
];

/// The colour of the `index`-th series. Callers check `index < PALETTE.len()` beforehand
/// (more series than colours is a typed error); the modulo only keeps this total.
pub(crate) fn series_color(index: usize) -> RGBColor {
    PALETTE[index % PALETTE.len()]
}

pub(crate) const TEXT: RGBColor = RGBColor(34, 34, 34);
pub(crate) const MUTED: RGBColor = RGBColor(110, 110, 110);
pub(crate) const GRID: RGBColor = RGBColor(225, 225, 225);
pub(crate) const AXIS: RGBColor = RGBColor(90, 90, 90);
pub(crate) const BACKGROUND: RGBColor = RGBColor(255, 255, 255);

/// What a piece of text is, which fixes its size.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Role {
    Title,
    Panel,
    Axis,
    Tick,
    Legend,
    Note,
}

impl Role {
    /// Font size in logical pixels (plotters' size: the height of a line of text).
    fn size(self) -> f64 {
        match self {
            Role::Title => 24.0,
            Role::Panel => 18.0,
            Role::Axis => 18.0,
            Role::Tick => 16.0,
            Role::Legend => 17.0,
            Role::Note => 15.0,
        }
    }
}

/// A generous estimate of the width of `text` in logical pixels, for choosing figure sizes
/// before any backend exists to measure it (DejaVu Sans averages about 0.55 em a character;
/// 0.6 leaves a margin).
pub(crate) fn approx_text_width(text: &str, role: Role) -> f64 {
    text.chars().count() as f64 * role.size() * 0.6
}

/// Scaling of every length for one rendering pass.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Theme {
    scale: f64,
}

impl Theme {
    pub(crate) fn new(scale: f64) -> Self {
        Theme { scale }
    }

    /// A length in backend pixels, for coordinates.
    pub(crate) fn px(&self, logical: f64) -> i32 {
        (logical * self.scale).round() as i32
    }

    /// A length in backend pixels, for sizes and widths (at least one pixel).
    pub(crate) fn upx(&self, logical: f64) -> u32 {
        ((logical * self.scale).round() as u32).max(1)
    }

    /// Text of a role, in the default text colour, anchored at its top left.
    pub(crate) fn text(&self, role: Role) -> TextStyle<'static> {
        self.text_colored(role, TEXT)
    }

    pub(crate) fn text_colored(&self, role: Role, color: RGBColor) -> TextStyle<'static> {
        let mut style = TextStyle::from((FontFamily::Name(FONT_FAMILY), role.size() * self.scale))
            .pos(Pos::new(HPos::Left, VPos::Top));
        style.color = color.to_backend_color();
        style
    }

    /// Line width of data series.
    pub(crate) fn line_width(&self) -> u32 {
        self.upx(2.0)
    }
}

/// Anchors a text style at a given position of its box.
pub(crate) fn anchored(style: TextStyle<'static>, h: HPos, v: VPos) -> TextStyle<'static> {
    style.pos(Pos::new(h, v))
}

/// Turns a text style by 270 degrees (reading bottom to top), for y-axis descriptions.
pub(crate) fn vertical(style: TextStyle<'static>) -> TextStyle<'static> {
    style.transform(FontTransform::Rotate270)
}
