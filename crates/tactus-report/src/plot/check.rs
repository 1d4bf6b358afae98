//! Validation of chart descriptions, so that bad data is a typed error before anything is drawn.
use super::axis::{Axis, Fit};
use super::theme::PALETTE;
use crate::error::ReportError;

/// Checks on the data of one chart, naming the chart in every error.
pub(crate) struct Check<'a> {
    chart: &'a str,
}

type Result<T> = std::result::Result<T, ReportError>;

impl<'a> Check<'a> {
    pub(crate) fn new(chart: &'a str) -> Self {
        Check { chart }
    }

    pub(crate) fn invalid(&self, reason: impl Into<String>) -> ReportError {
        ReportError::InvalidChart {
            chart: self.chart.to_string(),
            reason: reason.into(),
        }
    }

    pub(crate) fn empty(&self, what: impl Into<String>) -> ReportError {
        ReportError::EmptyData {
            chart: self.chart.to_string(),
            what: what.into(),
        }
    }

    pub(crate) fn non_empty(&self, what: &str, len: usize) -> Result<()> {
        if len == 0 {
            return Err(self.empty(what));
        }
        Ok(())
    }

    pub(crate) fn finite(&self, what: &str, values: &[f64]) -> Result<()> {
        match values.iter().position(|v| !v.is_finite()) {
            Some(index) => Err(ReportError::NonFinite {
                chart: self.chart.to_string(),
                what: what.to_string(),
                index,
            }),
            None => Ok(()),
        }
    }

    pub(crate) fn same_len(&self, what: &str, expected: usize, found: usize) -> Result<()> {
        if expected != found {
            return Err(ReportError::LengthMismatch {
                chart: self.chart.to_string(),
                what: what.to_string(),
                expected,
                found,
            });
        }
        Ok(())
    }

    /// Of the expected length and finite, in that order of reporting.
    pub(crate) fn values(&self, what: &str, values: &[f64], expected: usize) -> Result<()> {
        self.same_len(what, expected, values.len())?;
        self.finite(what, values)
    }

    /// Points of an x-y series: at least one, `y` as long as `x`, every coordinate finite.
    pub(crate) fn points(&self, what: &str, x: &[f64], y: &[f64]) -> Result<()> {
        self.non_empty(&format!("{what} x"), x.len())?;
        self.values(&format!("{what} x"), x, x.len())?;
        self.values(&format!("{what} y"), y, x.len())
    }

    /// At most as many series as the palette has colours: beyond that, colours would repeat
    /// and two series would look the same.
    pub(crate) fn series_count(&self, what: &str, count: usize) -> Result<()> {
        self.non_empty(what, count)?;
        if count > PALETTE.len() {
            return Err(self.invalid(format!(
                "{count} {what}, but at most {} can be told apart by colour",
                PALETTE.len()
            )));
        }
        Ok(())
    }

    /// A caller-fixed range must be finite and increasing.
    pub(crate) fn range(&self, what: &str, range: (f64, f64)) -> Result<()> {
        let (lo, hi) = range;
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(self.invalid(format!(
                "{what} ({lo}, {hi}) must be finite with low < high"
            )));
        }
        Ok(())
    }

    /// The axis for the data (`fixed` if given, else fitted to the data), with every value
    /// inside it: a fixed range that cuts data off would hide it silently.
    pub(crate) fn axis(
        &self,
        what: &str,
        values: &[f64],
        fixed: Option<(f64, f64)>,
        fit: Fit,
    ) -> Result<Axis> {
        let axis = match fixed {
            Some(range) => {
                self.range(what, range)?;
                Axis::numeric(range.0, range.1, 5)
            }
            None => {
                let (lo, hi) = super::axis::extent(values.iter().copied())
                    .ok_or_else(|| self.invalid(format!("no data for {what}")))?;
                Axis::fitted(lo, hi, fit)
            }
        }
        .ok_or_else(|| self.invalid(format!("the span of {what} is too large to draw")))?;
        if let Some(v) = values.iter().find(|v| !axis.contains(**v)) {
            return Err(self.invalid(format!(
                "value {v} lies outside the fixed {what} ({}, {})",
                axis.lo, axis.hi
            )));
        }
        Ok(axis)
    }

    /// Figure dimensions the layout can hold.
    pub(crate) fn size(&self, size: (u32, u32), min: (u32, u32)) -> Result<()> {
        if size.0 < min.0 || size.1 < min.1 || size.0 > MAX_SIDE || size.1 > MAX_SIDE {
            return Err(self.invalid(format!(
                "figure size {}x{} must be between {}x{} and {MAX_SIDE}x{MAX_SIDE}",
                size.0, size.1, min.0, min.1
            )));
        }
        Ok(())
    }
}

/// Largest figure side in logical pixels, to catch sizes computed from garbage (the PNG's
/// memory is bounded separately, by its pixel count).
pub(crate) const MAX_SIDE: u32 = 6000;
