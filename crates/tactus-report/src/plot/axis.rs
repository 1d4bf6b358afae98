//! Axis ranges and tick marks, computed by us rather than by plotters.
//!
//! Owning the ticks gives three things: labels formatted with exactly as many decimals as the
//! tick step needs (no `0.30000000000000004`), categorical axes (bar groups) drawn with the same
//! code as numeric ones, and no degenerate range ever reaching plotters (a constant series would
//! otherwise give it an empty range).
use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

/// One axis: its visible range and labelled ticks inside it.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Axis {
    pub(crate) lo: f64,
    pub(crate) hi: f64,
    ticks: Vec<f64>,
    labels: Vec<String>,
}

/// Fraction of the data span added on each side so that markers do not sit on the frame.
pub(crate) const PAD: f64 = 0.05;

/// How an axis is fitted to data when the caller fixes no range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Fit {
    /// The data span plus [`PAD`] on each side (x-y plots).
    Padded,
    /// Extended outwards to round ticks (colour bars).
    Rounded,
    /// Zero kept as an edge unless the data cross it, padded on the data's side (bars grow
    /// from zero).
    FromZero,
}

impl Axis {
    /// A numeric axis over exactly `[lo, hi]`, with about `target` ticks at round numbers.
    /// Returns `None` if the range is empty, upside down or not finite.
    pub(crate) fn numeric(lo: f64, hi: f64, target: usize) -> Option<Axis> {
        if !(lo.is_finite() && hi.is_finite() && hi > lo && (hi - lo).is_finite()) {
            return None;
        }
        let (ticks, step) = nice_ticks(lo, hi, target.max(2), false);
        let labels = format_ticks(&ticks, step);
        Some(Axis {
            lo,
            hi,
            ticks,
            labels,
        })
    }

    /// A numeric axis over `[lo, hi]` whose ticks are whole numbers (counts).
    pub(crate) fn integer(lo: f64, hi: f64, target: usize) -> Option<Axis> {
        let mut axis = Axis::numeric(lo, hi, target)?;
        let (ticks, step) = nice_ticks(lo, hi, target.max(2), true);
        axis.labels = format_ticks(&ticks, step);
        axis.ticks = ticks;
        Some(axis)
    }

    /// The axis that `fit` gives for data between `min` and `max`.
    pub(crate) fn fitted(min: f64, max: f64, fit: Fit) -> Option<Axis> {
        match fit {
            Fit::Padded => Axis::covering(min, max, PAD, 5),
            Fit::Rounded => Axis::rounded(min, max, 5),
            Fit::FromZero => {
                let (lo, hi) = (min.min(0.0), max.max(0.0));
                let span = hi - lo;
                let lo = if lo < 0.0 { lo - PAD * span } else { 0.0 };
                let hi = if hi > 0.0 { hi + PAD * span } else { 0.0 };
                if hi > lo {
                    Axis::numeric(lo, hi, 5)
                } else {
                    Axis::numeric(0.0, 1.0, 5)
                }
            }
        }
    }

    /// A numeric axis covering data between `min` and `max`, widened by `pad` of the span on
    /// each side; a zero span (a constant series) is widened around the value instead.
    pub(crate) fn covering(min: f64, max: f64, pad: f64, target: usize) -> Option<Axis> {
        let (lo, hi) = widen(min, max, pad)?;
        Axis::numeric(lo, hi, target)
    }

    /// A scale over data between `min` and `max`, extended outwards to round ticks (colour
    /// bars). A constant field spans from zero to its value, so an untouched tactile array
    /// (all zeros) shows as the bottom of the scale rather than its middle.
    pub(crate) fn rounded(min: f64, max: f64, target: usize) -> Option<Axis> {
        if !(min.is_finite() && max.is_finite() && max >= min) {
            return None;
        }
        let (min, max) = if max > min {
            (min, max)
        } else if min > 0.0 {
            (0.0, min)
        } else if min < 0.0 {
            (min, 0.0)
        } else {
            (0.0, 1.0)
        };
        let (_, step) = nice_ticks(min, max, target.max(2), false);
        let lo = (min / step).floor() * step;
        let hi = (max / step).ceil() * step;
        Axis::numeric(lo, hi, target)
    }

    /// A categorical axis: category `i` sits at `x = i`, the range runs from -0.5 to n - 0.5.
    pub(crate) fn categorical(names: &[String]) -> Option<Axis> {
        if names.is_empty() {
            return None;
        }
        Some(Axis {
            lo: -0.5,
            hi: names.len() as f64 - 0.5,
            ticks: (0..names.len()).map(|i| i as f64).collect(),
            labels: names.to_vec(),
        })
    }

    pub(crate) fn ticks(&self) -> &[f64] {
        &self.ticks
    }

    pub(crate) fn labels(&self) -> &[String] {
        &self.labels
    }

    /// The label of the tick at `value` (plotters hands tick values back to the formatter).
    pub(crate) fn label_at(&self, value: f64) -> String {
        let tolerance = (self.hi - self.lo) * 1e-9;
        self.ticks
            .iter()
            .position(|t| (t - value).abs() <= tolerance)
            .map(|i| self.labels[i].clone())
            .unwrap_or_default()
    }

    /// The plotters coordinate for this axis, with our ticks and no minor grid lines.
    pub(crate) fn coord(&self) -> AxisCoord {
        AxisCoord {
            lo: self.lo,
            hi: self.hi,
            ticks: self.ticks.clone(),
        }
    }

    /// Whether `value` lies inside the visible range (with rounding slack).
    pub(crate) fn contains(&self, value: f64) -> bool {
        let slack = (self.hi - self.lo) * 1e-9;
        value >= self.lo - slack && value <= self.hi + slack
    }
}

/// A linear plotters coordinate whose grid lines and ticks are exactly our ticks. (Plotters'
/// own key-point wrapper loses the value formatting that mesh labels need.)
#[derive(Clone, Debug)]
pub(crate) struct AxisCoord {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ranged for AxisCoord {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let f = (value - self.lo) / (self.hi - self.lo);
        // `as` saturates, so even a wild value maps to a (far off-screen) pixel, not a panic.
        (f64::from(limit.0) + f * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

/// The smallest and largest of `values`, or `None` if there are none. Callers have already
/// rejected non-finite values.
pub(crate) fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values.into_iter().fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}

/// Widens `[min, max]` by `pad` of its span on each side; a (near) zero span is widened to
/// ten per cent of the value's magnitude, or to [-1, 1] around zero.
fn widen(min: f64, max: f64, pad: f64) -> Option<(f64, f64)> {
    if !(min.is_finite() && max.is_finite() && max >= min) {
        return None;
    }
    let span = max - min;
    let magnitude = min.abs().max(max.abs());
    let (lo, hi) = if span <= magnitude * 1e-12 || span == 0.0 {
        let half = if magnitude > 0.0 {
            magnitude * 0.1
        } else {
            1.0
        };
        (min - half, max + half)
    } else {
        (min - span * pad, max + span * pad)
    };
    (lo.is_finite() && hi.is_finite() && (hi - lo).is_finite()).then_some((lo, hi))
}

/// Ticks at multiples of a round step (1, 2, 2.5 or 5 times a power of ten) inside `[lo, hi]`.
/// With `integer`, steps are whole numbers of the form 1, 2 or 5 times a power of ten.
fn nice_ticks(lo: f64, hi: f64, target: usize, integer: bool) -> (Vec<f64>, f64) {
    let raw = (hi - lo) / target as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    let multiples: &[f64] = if integer {
        &[1.0, 2.0, 5.0, 10.0]
    } else {
        &[1.0, 2.0, 2.5, 5.0, 10.0]
    };
    // The round step nearest the raw one (in ratio), so the tick count stays near `target`.
    let step = multiples
        .iter()
        .map(|m| m * magnitude)
        .min_by(|a, b| (a / raw).ln().abs().total_cmp(&(b / raw).ln().abs()))
        .unwrap_or(magnitude);
    let step = if integer { step.max(1.0) } else { step };
    let first = (lo / step).ceil();
    let slack = step * 1e-9;
    let ticks = (0..=4 * target)
        .map(|k| (first + k as f64) * step)
        .take_while(|t| *t <= hi + slack)
        // Snap values like 0.30000000000000004 and -0.0 to the decimal they stand for.
        .map(|t| if t.abs() < slack { 0.0 } else { t })
        .collect();
    (ticks, step)
}

/// Labels with as many decimals as the step needs, or scientific notation for very large or
/// very small magnitudes.
fn format_ticks(ticks: &[f64], step: f64) -> Vec<String> {
    let largest = ticks.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    if largest >= 1e6 || step < 1e-4 {
        return ticks.iter().map(|t| format_scientific(*t, step)).collect();
    }
    let decimals = decimals_for(step);
    ticks.iter().map(|t| format!("{t:.decimals$}")).collect()
}

/// Decimals needed to tell ticks `step` apart: 0.25 needs two, 0.5 one, 20 none.
fn decimals_for(step: f64) -> usize {
    (0..=12)
        .find(|d| {
            let scaled = step * 10f64.powi(*d as i32);
            (scaled - scaled.round()).abs() < 1e-6 * scaled.max(1.0)
        })
        .unwrap_or(12)
}

fn format_scientific(value: f64, step: f64) -> String {
    if value == 0.0 {
        return "0".to_string();
    }
    // Mantissa decimals enough to resolve the step at this value's magnitude.
    let exponent = value.abs().log10().floor();
    let digits = decimals_for(step / 10f64.powf(exponent));
    format!("{value:.digits$e}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let axis = Axis::numeric(-0.03, 1.07, 5).unwrap();
        assert_eq!(axis.labels(), ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        assert!(axis.ticks().iter().all(|t| axis.contains(*t)));
    }

    #[test]
    fn quarter_steps_get_two_decimals() {
        let axis = Axis::numeric(0.0, 1.0, 4).unwrap();
        assert_eq!(axis.labels(), ["0.00", "0.25", "0.50", "0.75", "1.00"]);
    }

    #[test]
    fn constant_series_gets_a_range() {
        let axis = Axis::covering(5.0, 5.0, PAD, 5).unwrap();
        assert!(axis.lo < 5.0 && axis.hi > 5.0);
        let zero = Axis::covering(0.0, 0.0, PAD, 5).unwrap();
        assert_eq!((zero.lo, zero.hi), (-1.0, 1.0));
    }

    #[test]
    fn degenerate_ranges_are_refused() {
        assert!(Axis::numeric(1.0, 1.0, 5).is_none());
        assert!(Axis::numeric(2.0, 1.0, 5).is_none());
        assert!(Axis::numeric(f64::NAN, 1.0, 5).is_none());
        assert!(Axis::covering(-f64::MAX, f64::MAX, PAD, 5).is_none());
    }

    #[test]
    fn huge_and_tiny_values_use_scientific_notation() {
        let big = Axis::numeric(0.0, 4e7, 4).unwrap();
        assert_eq!(big.labels()[1], "1e7");
        let tiny = Axis::numeric(0.0, 4e-6, 4).unwrap();
        assert_eq!(tiny.labels()[1], "1e-6");
    }

    #[test]
    fn colour_scales_round_outwards() {
        let axis = Axis::rounded(0.013, 37.9, 4).unwrap();
        assert_eq!((axis.lo, axis.hi), (0.0, 40.0));
        let untouched = Axis::rounded(0.0, 0.0, 4).unwrap();
        assert_eq!((untouched.lo, untouched.hi), (0.0, 1.0));
        let constant = Axis::rounded(3.0, 3.0, 4).unwrap();
        assert_eq!((constant.lo, constant.hi), (0.0, 3.0));
    }

    #[test]
    fn count_axes_have_whole_ticks() {
        let axis = Axis::integer(0.0, 10.5, 4).unwrap();
        assert_eq!(axis.labels(), ["0", "2", "4", "6", "8", "10"]);
        let many = Axis::integer(0.0, 2300.0, 3).unwrap();
        assert_eq!(many.labels(), ["0", "1000", "2000"]);
        let small = Axis::integer(0.0, 1.1, 5).unwrap();
        assert_eq!(small.labels(), ["0", "1"]);
    }

    #[test]
    fn label_lookup_matches_ticks() {
        let axis = Axis::categorical(&["mug".to_string(), "box".to_string()]).unwrap();
        assert_eq!(axis.label_at(1.0), "box");
        assert_eq!(axis.label_at(0.5), "");
    }
}
