//! The controller's sensing front-end: which cells and motor belong to which finger, the
//! conversion of cells to sensor counts, the filter banks, and the per-finger maxima.
//!
//! Paper 003, section 2.4: `F` is the 3 x s matrix of pressures `f_ij` (finger i, sensor j,
//! proximal to distal, the TakkTile 2's side sensors after the normal-facing ones), low-passed
//! against noise; `F_obs,i = max_j f_ij`. Here a finger's row is the cells of all its pads in
//! binding order, so a hand with several pads per finger (or 9 or 14 sensors) fits the same code.
use std::ops::Range;

use tactus_core::{HandReading, HandSpec, SensorScale};

use super::config::ControllerConfig;
use crate::error::GraspError;
use crate::filters::{Butterworth, FilterBank};

/// Where a finger's motor and cells are.
#[derive(Debug, Clone)]
pub(crate) struct FingerLayout {
    /// Index of the finger's motor in the hand's actuators.
    pub actuator: usize,
    /// The finger's channels in the flat channel vector.
    pub channels: Range<usize>,
    /// Motor range (rad): open limit and closed limit.
    pub lower: f64,
    pub upper: f64,
    /// Largest count the finger's sensors report (the desired force is capped there).
    pub max_count: f64,
}

/// One bound pad: where its cells go in the channel vector and how they convert to counts.
#[derive(Debug, Clone)]
struct PadSource {
    pad: usize,
    start: usize,
    cells: usize,
    scale: SensorScale,
}

/// The binding of a [`ControllerConfig`]'s fingers to a [`HandSpec`].
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub fingers: Vec<FingerLayout>,
    pads: Vec<PadSource>,
    pub channels: usize,
    /// Motors that no finger uses, held where they were at start.
    pub others: Vec<usize>,
    pub actuators: usize,
    pub pads_in_spec: usize,
    pub has_imu: bool,
}

impl Layout {
    /// The motor of the finger each of the hand's pads belongs to (`None`: no finger reads it).
    pub fn pad_motors(&self) -> Vec<Option<usize>> {
        let mut out = vec![None; self.pads_in_spec];
        for p in &self.pads {
            if let Some(f) = self.fingers.iter().find(|f| f.channels.contains(&p.start)) {
                out[p.pad] = Some(f.actuator);
            }
        }
        out
    }

    pub fn bind(cfg: &ControllerConfig, spec: &HandSpec) -> Result<Self, GraspError> {
        let unknown = |what: &str, name: &str, known: Vec<&str>| GraspError::Config {
            name: format!("hand.fingers {what}"),
            value: name.to_string(),
            reason: format!("hand {} has no such {what}; it has {known:?}", spec.name),
        };
        let mut fingers = Vec::with_capacity(cfg.hand.fingers.len());
        let mut pads = Vec::new();
        let mut channels = 0;
        for f in &cfg.hand.fingers {
            let actuator = spec
                .actuators
                .iter()
                .position(|a| a.name == f.actuator)
                .ok_or_else(|| {
                    unknown(
                        "actuator",
                        &f.actuator,
                        spec.actuators.iter().map(|a| a.name.as_str()).collect(),
                    )
                })?;
            if fingers
                .iter()
                .any(|g: &FingerLayout| g.actuator == actuator)
            {
                return Err(GraspError::Config {
                    name: "hand.fingers actuator".into(),
                    value: f.actuator.clone(),
                    reason: "two fingers are bound to the same motor".into(),
                });
            }
            let start = channels;
            let mut max_count = 0.0f64;
            for name in &f.pads {
                let pad = spec
                    .tactile
                    .iter()
                    .position(|l| &l.name == name)
                    .ok_or_else(|| {
                        unknown(
                            "pad",
                            name,
                            spec.tactile.iter().map(|l| l.name.as_str()).collect(),
                        )
                    })?;
                if pads.iter().any(|p: &PadSource| p.pad == pad) {
                    return Err(GraspError::Config {
                        name: "hand.fingers pads".into(),
                        value: name.clone(),
                        reason: "a pad is bound twice".into(),
                    });
                }
                let layout = &spec.tactile[pad];
                let scale = layout.scale;
                if !(scale.newtons_per_count.is_finite() && scale.newtons_per_count > 0.0) {
                    return Err(GraspError::Config {
                        name: format!("pad {name} newtons_per_count"),
                        value: scale.newtons_per_count.to_string(),
                        reason: "a sensor scale must be a positive number of newtons".into(),
                    });
                }
                max_count = max_count.max(f64::from(scale.max_count));
                pads.push(PadSource {
                    pad,
                    start: channels,
                    cells: layout.cells(),
                    scale,
                });
                channels += layout.cells();
            }
            if channels == start {
                return Err(GraspError::Config {
                    name: "hand.fingers pads".into(),
                    value: format!("{:?}", f.pads),
                    reason: "the finger's pads have no cells".into(),
                });
            }
            let a = &spec.actuators[actuator];
            fingers.push(FingerLayout {
                actuator,
                channels: start..channels,
                lower: a.lower,
                upper: a.upper,
                max_count,
            });
        }
        let others = (0..spec.actuators.len())
            .filter(|i| !fingers.iter().any(|f| f.actuator == *i))
            .collect();
        Ok(Self {
            fingers,
            pads,
            channels,
            others,
            actuators: spec.actuators.len(),
            pads_in_spec: spec.tactile.len(),
            has_imu: spec.has_imu,
        })
    }
}

/// The filtered signals of the current sample, in sensor counts.
#[derive(Debug, Clone)]
pub struct Signals {
    raw: Vec<f64>,
    lowpass: Vec<f64>,
    highpass: Vec<f64>,
    bandpass: Vec<f64>,
    lp: FilterBank,
    hp: FilterBank,
    bp: FilterBank,
    finger_channels: Vec<Range<usize>>,
    f_obs: Vec<f64>,
    f_sum: Vec<f64>,
    f_highpass: Vec<f64>,
    f_bandpass: Vec<f64>,
    accel: Option<[f64; 3]>,
    accel_highpass: [f64; 3],
    accel_bank: FilterBank,
    accel_scale: f64,
}

fn max_of(values: &[f64]) -> f64 {
    values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

fn max_abs_of(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |m: f64, v| m.max(v.abs()))
}

impl Signals {
    pub(crate) fn new(cfg: &ControllerConfig, layout: &Layout) -> Result<Self, GraspError> {
        let s = &cfg.sensing;
        let fs = s.sample_rate_hz;
        let n = layout.channels;
        let nf = layout.fingers.len();
        Ok(Self {
            raw: vec![0.0; n],
            lowpass: vec![0.0; n],
            highpass: vec![0.0; n],
            bandpass: vec![0.0; n],
            lp: FilterBank::new(Butterworth::new(s.lowpass(), fs)?, n),
            hp: FilterBank::new(Butterworth::new(s.highpass(), fs)?, n),
            bp: FilterBank::new(Butterworth::new(s.bandpass(), fs)?, n),
            finger_channels: layout.fingers.iter().map(|f| f.channels.clone()).collect(),
            f_obs: vec![0.0; nf],
            f_sum: vec![0.0; nf],
            f_highpass: vec![0.0; nf],
            f_bandpass: vec![0.0; nf],
            accel: None,
            accel_highpass: [0.0; 3],
            accel_bank: FilterBank::new(Butterworth::new(s.accel_highpass(), fs)?, 3),
            accel_scale: s.accel_scale,
        })
    }

    /// Copies the reading's cells (the sensors' raw counts, as the hand reports them) into `raw`,
    /// held to the sensor's range, and its acceleration into `accel`.
    fn convert(&mut self, layout: &Layout, reading: &HandReading) -> Result<(), GraspError> {
        let arrays = &reading.tactile.arrays;
        if arrays.len() != layout.pads_in_spec {
            return Err(tactus_core::CoreError::Dimension {
                what: "tactile pads in the reading".into(),
                expected: layout.pads_in_spec,
                got: arrays.len(),
            }
            .into());
        }
        for p in &layout.pads {
            let cells = arrays[p.pad].cells();
            if cells.len() != p.cells {
                return Err(tactus_core::CoreError::Dimension {
                    what: format!("cells of tactile pad {}", p.pad),
                    expected: p.cells,
                    got: cells.len(),
                }
                .into());
            }
            let top = f64::from(p.scale.max_count);
            for (k, (dst, &c)) in self.raw[p.start..p.start + p.cells]
                .iter_mut()
                .zip(cells)
                .enumerate()
            {
                if !c.is_finite() {
                    return Err(tactus_core::CoreError::NonFinite {
                        what: format!("count of tactile pad {}", p.pad),
                        index: k,
                        value: c,
                    }
                    .into());
                }
                *dst = c.clamp(0.0, top);
            }
        }
        self.accel = match (layout.has_imu, reading.imu) {
            (true, Some(imu)) => {
                let a = imu.linear_acceleration;
                if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                    return Err(tactus_core::CoreError::NonFinite {
                        what: "palm acceleration".into(),
                        index: i,
                        value: a[i],
                    }
                    .into());
                }
                Some(a.map(|v| v * self.accel_scale))
            }
            _ => None,
        };
        Ok(())
    }

    /// Starts every filter at rest on the first sample, so pressures already on the pads and
    /// gravity on the accelerometer do not ring through the high- and band-pass filters.
    pub(crate) fn prime(
        &mut self,
        layout: &Layout,
        reading: &HandReading,
    ) -> Result<(), GraspError> {
        self.convert(layout, reading)?;
        self.lp.prime(&self.raw)?;
        self.hp.prime(&self.raw)?;
        self.bp.prime(&self.raw)?;
        if let Some(a) = self.accel {
            self.accel_bank.prime(&a)?;
        }
        Ok(())
    }

    /// Steps every filter on the sample taken last. Called again without a new sample, it is a
    /// zero-order hold for a sample the hand did not deliver, so that the filters, designed
    /// for a fixed rate, keep their time.
    pub(crate) fn hold(&mut self) -> Result<(), GraspError> {
        self.lp.step(&self.raw, &mut self.lowpass)?;
        self.hp.step(&self.raw, &mut self.highpass)?;
        self.bp.step(&self.raw, &mut self.bandpass)?;
        self.per_finger();
        if let Some(a) = self.accel {
            self.accel_bank.step(&a, &mut self.accel_highpass)?;
        }
        Ok(())
    }

    fn per_finger(&mut self) {
        for (i, r) in self.finger_channels.iter().enumerate() {
            self.f_obs[i] = max_of(&self.lowpass[r.clone()]);
            self.f_sum[i] = self.lowpass[r.clone()].iter().sum();
            self.f_highpass[i] = max_abs_of(&self.highpass[r.clone()]);
            self.f_bandpass[i] = max_abs_of(&self.bandpass[r.clone()]);
        }
    }

    /// Takes in one new sample.
    pub(crate) fn update(
        &mut self,
        layout: &Layout,
        reading: &HandReading,
    ) -> Result<(), GraspError> {
        self.convert(layout, reading)?;
        self.hold()
    }

    pub(crate) fn reset(&mut self) {
        self.reset_pressures();
        self.accel_bank.reset();
        self.accel = None;
        self.accel_highpass = [0.0; 3];
    }

    /// Restarts the pressure filters (the next update starts them afresh), the accelerometer's
    /// kept: what they hold came from a stream found corrupt.
    pub(crate) fn reset_pressures(&mut self) {
        self.lp.reset();
        self.hp.reset();
        self.bp.reset();
    }

    /// Every cell as a raw sensor count, fingers in order, each finger's pads in binding order.
    pub fn raw(&self) -> &[f64] {
        &self.raw
    }

    /// Low-passed counts (`F`), same order as [`Signals::raw`].
    pub fn lowpass(&self) -> &[f64] {
        &self.lowpass
    }

    /// High-passed counts (`F~`).
    pub fn highpass(&self) -> &[f64] {
        &self.highpass
    }

    /// Band-passed counts (`F_BP`).
    pub fn bandpass(&self) -> &[f64] {
        &self.bandpass
    }

    /// The channels of finger `i` in the per-cell slices.
    pub fn finger_channels(&self, i: usize) -> Range<usize> {
        self.finger_channels[i].clone()
    }

    /// Number of fingers.
    pub fn fingers(&self) -> usize {
        self.finger_channels.len()
    }

    /// `F_obs`: per-finger maximum of the low-passed counts.
    pub fn f_obs(&self) -> &[f64] {
        &self.f_obs
    }

    /// Per-finger sum of the low-passed counts: the force a finger presses with, in counts
    /// (the regulated grip's signal, [`super::GripLaw::Regulated`]).
    pub fn f_sum(&self) -> &[f64] {
        &self.f_sum
    }

    /// Per-finger maximum magnitude of the high-passed counts (`F~_obs`).
    pub fn f_highpass(&self) -> &[f64] {
        &self.f_highpass
    }

    /// Per-finger maximum magnitude of the band-passed counts (`F_obs,BP`).
    pub fn f_bandpass(&self) -> &[f64] {
        &self.f_bandpass
    }

    /// Palm acceleration of the current sample (m/s^2 times `accel_scale`), if the hand has one.
    pub fn accel(&self) -> Option<[f64; 3]> {
        self.accel
    }

    /// High-passed acceleration `a~`, if the hand has an accelerometer.
    pub fn accel_highpass(&self) -> Option<[f64; 3]> {
        self.accel.map(|_| self.accel_highpass)
    }

    /// `|a~|`, if the hand has an accelerometer.
    pub fn accel_disturbance(&self) -> Option<f64> {
        self.accel_highpass()
            .map(|a| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt())
    }

    /// Largest low-passed count over every finger (one sample of the Load history).
    pub(crate) fn max_lowpass(&self) -> f64 {
        max_of(&self.f_obs)
    }
}
