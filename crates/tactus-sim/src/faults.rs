//! Sensor and actuator faults between a [`Hand`] and its user: [`Faulty`] wraps any hand (the
//! simulated one or a real one's driver) and corrupts what it reports or what it is told, as
//! a plan ([`FaultPlan`], TOML) says, seeded.
//!
//! The fault classes are the ones a ReFlex TakkTile hand shows (paper 003, chapter 3: a finger
//! reporting full pressure with nothing on it, a finger losing power and under-reporting) and
//! the ones any sampled sensor bus shows: samples that do not arrive, frames repeated with a
//! new time stamp, spikes, NaN, late delivery, a drifting offset, an accelerometer stuck or
//! noisy. Each fault acts from its `start` (hand time, s) for its `duration`.
//!
//! A controller sees only the wrapped readings; the plan is for judging how it copes.
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};
use tactus_core::{CommandMode, CoreError, Hand, HandCommand, HandReading, HandSpec};

use crate::error::SimError;

/// What goes wrong.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FaultKind {
    /// Cells of pad `pad` (one `cell`, or all) read the sensor's full scale: a TakkTile whose
    /// barometer lost its seal reports maximum pressure with nothing touching it.
    StuckMax { pad: usize, cell: Option<usize> },
    /// Cells of pad `pad` (one `cell`, or all) read zero: a dead sensor or a finger whose
    /// sensor bus is down.
    Dead { pad: usize, cell: Option<usize> },
    /// Motor `actuator` loses power: every command to it becomes zero torque, so the finger
    /// goes limp and its grip falls away.
    MotorPowerLoss { actuator: usize },
    /// A sample does not arrive, with `probability` per reading: the reading keeps the last
    /// delivered one, its time stamp included.
    Dropped { probability: f64 },
    /// The tactile frame repeats the one of the fault's start while the time stamp advances
    /// (a driver re-sending a stale buffer).
    Stale,
    /// With `probability` per reading, one random cell of a random pad jumps by `counts`
    /// (electrical noise on the bus), clamped to the sensor's range.
    Spikes { probability: f64, counts: f64 },
    /// The cells of pad `pad` read NaN (a corrupted packet decoded as floats).
    Nan { pad: usize },
    /// Readings arrive `seconds` late: the user gets the reading of that long ago, with its
    /// own time stamp.
    Delay { seconds: f64 },
    /// Every cell of pad `pad` drifts by `counts_per_s` from the fault's start (temperature
    /// drift of a barometer), within the sensor's range.
    Drift { pad: usize, counts_per_s: f64 },
    /// The accelerometer repeats its reading of the fault's start.
    AccelStuck,
    /// The accelerometer gains white noise of `sd` m/s^2 on each axis.
    AccelNoise { sd: f64 },
}

/// One fault: what, from when, for how long. (Unknown keys are refused by the kind, which
/// receives every key but `start` and `duration`.)
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Fault {
    #[serde(flatten)]
    pub kind: FaultKind,
    /// Hand time the fault begins (s).
    pub start: f64,
    /// How long it lasts (s); absent: to the end of the run.
    #[serde(default = "forever")]
    pub duration: f64,
}

fn forever() -> f64 {
    f64::INFINITY
}

impl Fault {
    /// Whether the fault acts at hand time `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t - self.start < self.duration
    }
}

/// The faults of one run and the seed of their random draws. In TOML:
///
/// ```toml
/// seed = 7
/// [[faults]]
/// kind = "stuck_max"
/// pad = 0
/// start = 2.0
/// duration = 1.0
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultPlan {
    #[serde(default)]
    pub seed: u64,
    #[serde(default)]
    pub faults: Vec<Fault>,
}

fn config(what: String, reason: impl Into<String>) -> SimError {
    SimError::Config {
        what,
        reason: reason.into(),
    }
}

impl FaultPlan {
    /// Reads a plan from a TOML file; errors name the file and the key.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::File {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        toml::from_str(&text).map_err(|e| SimError::File {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
    }

    /// Checks every fault against the hand it will be applied to: indices within its pads,
    /// cells and motors, times and rates finite, probabilities in [0, 1].
    pub fn check(&self, spec: &HandSpec) -> Result<(), SimError> {
        for (i, f) in self.faults.iter().enumerate() {
            let key = |field: &str| format!("faults[{i}].{field}");
            if !f.start.is_finite() || f.start < 0.0 {
                return Err(config(
                    key("start"),
                    "must be a finite time of at least 0 s",
                ));
            }
            if f.duration.is_nan() || f.duration <= 0.0 {
                return Err(config(key("duration"), "must be a positive time"));
            }
            let pad = |pad: usize| {
                spec.tactile.get(pad).ok_or_else(|| {
                    config(
                        key("pad"),
                        format!("hand {} has {} pads", spec.name, spec.tactile.len()),
                    )
                })
            };
            let probability = |p: f64| {
                if (0.0..=1.0).contains(&p) {
                    Ok(())
                } else {
                    Err(config(key("probability"), "must be in [0, 1]"))
                }
            };
            let finite = |name: &str, v: f64| {
                if v.is_finite() && v >= 0.0 {
                    Ok(())
                } else {
                    Err(config(key(name), "must be finite and not negative"))
                }
            };
            match f.kind {
                FaultKind::StuckMax { pad: p, cell } | FaultKind::Dead { pad: p, cell } => {
                    let layout = pad(p)?;
                    if let Some(c) = cell
                        && c >= layout.cells()
                    {
                        return Err(config(
                            key("cell"),
                            format!("pad {} has {} cells", layout.name, layout.cells()),
                        ));
                    }
                }
                FaultKind::Nan { pad: p } => {
                    pad(p)?;
                }
                FaultKind::Drift {
                    pad: p,
                    counts_per_s,
                } => {
                    pad(p)?;
                    if !counts_per_s.is_finite() {
                        return Err(config(key("counts_per_s"), "must be finite"));
                    }
                }
                FaultKind::MotorPowerLoss { actuator } => {
                    if actuator >= spec.actuators.len() {
                        return Err(config(
                            key("actuator"),
                            format!("hand {} has {} motors", spec.name, spec.actuators.len()),
                        ));
                    }
                }
                FaultKind::Dropped { probability: p } => probability(p)?,
                FaultKind::Spikes {
                    probability: p,
                    counts,
                } => {
                    probability(p)?;
                    finite("counts", counts)?;
                }
                FaultKind::Delay { seconds } => finite("seconds", seconds)?,
                FaultKind::AccelNoise { sd } => finite("sd", sd)?,
                FaultKind::Stale | FaultKind::AccelStuck => {}
            }
            let needs_imu = matches!(f.kind, FaultKind::AccelStuck | FaultKind::AccelNoise { .. });
            if needs_imu && !spec.has_imu {
                return Err(config(
                    key("kind"),
                    format!("hand {} has no accelerometer", spec.name),
                ));
            }
        }
        Ok(())
    }
}

/// A hand whose readings and commands pass through a [`FaultPlan`]. Every buffer is allocated
/// when it is built: reading and commanding allocate nothing.
#[derive(Debug)]
pub struct Faulty<H> {
    inner: H,
    plan: FaultPlan,
    rng: ChaCha8Rng,
    /// The last reading delivered (a dropped sample repeats it).
    delivered: HandReading,
    delivered_any: bool,
    /// Tactile frames and accelerometer readings frozen at a fault's start, one per fault.
    frozen: Vec<Option<HandReading>>,
    /// Past readings for [`FaultKind::Delay`], oldest first, as a ring.
    past: Vec<HandReading>,
    past_len: usize,
    past_next: usize,
    command: HandCommand,
}

impl<H: Hand> Faulty<H> {
    /// Wraps `inner`; the plan is checked against its spec.
    pub fn new(inner: H, plan: FaultPlan) -> Result<Self, SimError> {
        plan.check(inner.spec())?;
        let spec = inner.spec();
        let blank = HandReading::for_spec(spec);
        // Enough past readings for the longest delay at the hand's rate, and two more.
        let longest = plan
            .faults
            .iter()
            .filter_map(|f| match f.kind {
                FaultKind::Delay { seconds } => Some(seconds),
                _ => None,
            })
            .fold(0.0, f64::max);
        let rate = if spec.sensor_rate_hz.is_finite() && spec.sensor_rate_hz > 0.0 {
            spec.sensor_rate_hz
        } else {
            1000.0
        };
        let ring = ((longest * rate).ceil() as usize).min(1 << 20) + 2;
        Ok(Self {
            rng: ChaCha8Rng::seed_from_u64(plan.seed),
            frozen: vec![None; plan.faults.len()],
            past: vec![blank.clone(); if longest > 0.0 { ring } else { 0 }],
            past_len: 0,
            past_next: 0,
            delivered: blank,
            delivered_any: false,
            command: HandCommand::for_spec(spec),
            inner,
            plan,
        })
    }

    /// The hand inside.
    pub fn inner(&self) -> &H {
        &self.inner
    }

    /// The hand inside, mutably (a simulation's script steps it).
    pub fn inner_mut(&mut self) -> &mut H {
        &mut self.inner
    }

    /// The plan.
    pub fn plan(&self) -> &FaultPlan {
        &self.plan
    }

    /// Starts fault `k` of the plan at hand time `start` (an experiment that injects a fault
    /// when its script reaches a stage); `false` when the plan has no fault `k`.
    pub fn start_fault(&mut self, k: usize, start: f64) -> bool {
        match self.plan.faults.get_mut(k) {
            Some(f) if start.is_finite() => {
                f.start = start.max(0.0);
                true
            }
            _ => false,
        }
    }

    /// Keeps `reading` in the ring of past readings and replaces it with the newest one at
    /// least `seconds` old (the oldest kept while the ring is filling).
    fn delay(&mut self, reading: &mut HandReading, seconds: f64) {
        if self.past.is_empty() {
            return;
        }
        let n = self.past.len();
        self.past[self.past_next].clone_from(reading);
        self.past_next = (self.past_next + 1) % n;
        self.past_len = (self.past_len + 1).min(n);
        let now = reading.time;
        let oldest = (self.past_next + n - self.past_len) % n;
        let mut pick = oldest;
        for k in 0..self.past_len {
            let i = (oldest + k) % n;
            if now - self.past[i].time >= seconds - 1e-12 {
                pick = i;
            }
        }
        reading.clone_from(&self.past[pick]);
    }

    fn corrupt(&mut self, reading: &mut HandReading) {
        let t = reading.time;
        for k in 0..self.plan.faults.len() {
            let f = self.plan.faults[k];
            if !f.active(t) {
                self.frozen[k] = None;
                continue;
            }
            let scale = |pad: usize| f64::from(self.inner.spec().tactile[pad].scale.max_count);
            match f.kind {
                FaultKind::StuckMax { pad, cell } | FaultKind::Dead { pad, cell } => {
                    let value = if matches!(f.kind, FaultKind::StuckMax { .. }) {
                        scale(pad)
                    } else {
                        0.0
                    };
                    let cells = reading.tactile.arrays[pad].cells_mut();
                    match cell {
                        Some(c) => cells[c] = value,
                        None => cells.fill(value),
                    }
                }
                FaultKind::Nan { pad } => reading.tactile.arrays[pad].cells_mut().fill(f64::NAN),
                FaultKind::Drift { pad, counts_per_s } => {
                    let top = scale(pad);
                    let offset = counts_per_s * (t - f.start);
                    for c in reading.tactile.arrays[pad].cells_mut() {
                        *c = (*c + offset).clamp(0.0, top);
                    }
                }
                FaultKind::Spikes {
                    probability,
                    counts,
                } => {
                    if self.rng.random::<f64>() < probability {
                        let pads = reading.tactile.arrays.len();
                        if pads > 0 {
                            let pad = self.rng.random_range(0..pads);
                            let top = scale(pad);
                            let cells = reading.tactile.arrays[pad].cells_mut();
                            if !cells.is_empty() {
                                let c = self.rng.random_range(0..cells.len());
                                cells[c] = (cells[c] + counts).clamp(0.0, top);
                            }
                        }
                    }
                }
                FaultKind::Stale | FaultKind::AccelStuck => {
                    let frozen = self.frozen[k].get_or_insert_with(|| reading.clone());
                    if matches!(f.kind, FaultKind::Stale) {
                        for (dst, src) in reading
                            .tactile
                            .arrays
                            .iter_mut()
                            .zip(&frozen.tactile.arrays)
                        {
                            dst.cells_mut().copy_from_slice(src.cells());
                        }
                    } else {
                        reading.imu = frozen.imu;
                    }
                }
                FaultKind::AccelNoise { sd } => {
                    if let Some(imu) = reading.imu.as_mut() {
                        for a in &mut imu.linear_acceleration {
                            *a += sd * self.rng.sample::<f64, _>(StandardNormal);
                        }
                    }
                }
                FaultKind::Delay { .. }
                | FaultKind::Dropped { .. }
                | FaultKind::MotorPowerLoss { .. } => {}
            }
        }
    }
}

impl<H: Hand> Hand for Faulty<H> {
    fn spec(&self) -> &HandSpec {
        self.inner.spec()
    }

    fn read(&mut self, reading: &mut HandReading) -> Result<(), CoreError> {
        self.inner.read(reading)?;
        let t = reading.time;
        let delay = self
            .plan
            .faults
            .iter()
            .filter(|f| f.active(t))
            .filter_map(|f| match f.kind {
                FaultKind::Delay { seconds } => Some(seconds),
                _ => None,
            })
            .fold(0.0, f64::max);
        if !self.past.is_empty() {
            self.delay(reading, delay);
        }
        let dropped = self
            .plan
            .faults
            .iter()
            .filter(|f| f.active(t))
            .filter_map(|f| match f.kind {
                FaultKind::Dropped { probability } => Some(probability),
                _ => None,
            })
            .fold(0.0, f64::max);
        if dropped > 0.0 && self.delivered_any && self.rng.random::<f64>() < dropped {
            reading.clone_from(&self.delivered);
            return Ok(());
        }
        self.corrupt(reading);
        self.delivered.clone_from(reading);
        self.delivered_any = true;
        Ok(())
    }

    fn command(&mut self, command: &HandCommand) -> Result<(), CoreError> {
        let t = self.delivered.time;
        self.command.clone_from(command);
        for f in &self.plan.faults {
            if let FaultKind::MotorPowerLoss { actuator } = f.kind
                && f.active(t)
                && actuator < self.command.mode.len()
            {
                self.command.mode[actuator] = CommandMode::Torque;
                self.command.value[actuator] = 0.0;
            }
        }
        self.inner.command(&self.command)
    }

    fn clock(&self) -> Option<f64> {
        self.inner.clock()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tactus_core::{ActuatorSpec, Imu, SensorScale, TactileLayout};

    /// A hand that reads 10 counts on every cell, an acceleration of (0, 0, 9.81) and a time
    /// that advances 50 ms a reading; it keeps the last command.
    struct Steady {
        spec: HandSpec,
        time: f64,
        last: Option<HandCommand>,
    }

    impl Steady {
        fn new() -> Self {
            Self {
                spec: HandSpec {
                    name: "steady".into(),
                    joints: vec![],
                    actuators: vec![ActuatorSpec {
                        name: "m".into(),
                        lower: 0.0,
                        upper: 3.0,
                        max_velocity: 1.0,
                        max_effort: 1.0,
                    }],
                    tactile: vec![TactileLayout {
                        name: "pad".into(),
                        width: 1,
                        length: 4,
                        pitch: [0.008, 0.008],
                        scale: SensorScale {
                            newtons_per_count: 0.02,
                            max_count: 255,
                        },
                    }],
                    has_imu: true,
                    sensor_rate_hz: 20.0,
                },
                time: 0.0,
                last: None,
            }
        }
    }

    impl Hand for Steady {
        fn spec(&self) -> &HandSpec {
            &self.spec
        }
        fn read(&mut self, r: &mut HandReading) -> Result<(), CoreError> {
            self.time += 0.05;
            r.time = self.time;
            r.tactile.arrays[0].cells_mut().fill(10.0 + self.time);
            r.imu = Some(Imu {
                linear_acceleration: [0.0, 0.0, 9.81 + self.time],
            });
            Ok(())
        }
        fn command(&mut self, c: &HandCommand) -> Result<(), CoreError> {
            self.last = Some(c.clone());
            Ok(())
        }
    }

    fn plan(kind: FaultKind, start: f64, duration: f64) -> FaultPlan {
        FaultPlan {
            seed: 3,
            faults: vec![Fault {
                kind,
                start,
                duration,
            }],
        }
    }

    /// Readings of `n` samples through `plan`: (time, cells, accel z).
    fn readings(plan: FaultPlan, n: usize) -> Vec<(f64, Vec<f64>, f64)> {
        let mut h = Faulty::new(Steady::new(), plan).unwrap();
        let mut r = HandReading::for_spec(h.spec());
        (0..n)
            .map(|_| {
                h.read(&mut r).unwrap();
                (
                    r.time,
                    r.tactile.arrays[0].cells().to_vec(),
                    r.imu.unwrap().linear_acceleration[2],
                )
            })
            .collect()
    }

    #[test]
    fn a_stuck_or_dead_sensor_reads_full_scale_or_zero_while_the_fault_lasts() {
        let stuck = readings(
            plan(
                FaultKind::StuckMax {
                    pad: 0,
                    cell: Some(2),
                },
                0.1,
                0.1,
            ),
            5,
        );
        // Samples at 0.05, 0.10, 0.15, 0.20, 0.25: the fault covers 0.10 and 0.15.
        let c2: Vec<f64> = stuck.iter().map(|(_, c, _)| c[2]).collect();
        assert_eq!(c2[1..3], [255.0, 255.0]);
        assert!(c2[0] < 20.0 && c2[3] < 20.0 && c2[4] < 20.0, "{c2:?}");
        assert!(stuck.iter().all(|(_, c, _)| c[0] < 20.0));
        let dead = readings(plan(FaultKind::Dead { pad: 0, cell: None }, 0.0, 1.0), 2);
        assert!(dead.iter().all(|(_, c, _)| c.iter().all(|&v| v == 0.0)));
        let nan = readings(plan(FaultKind::Nan { pad: 0 }, 0.0, 1.0), 1);
        assert!(nan[0].1.iter().all(|v| v.is_nan()));
    }

    #[test]
    fn stale_frames_repeat_with_a_new_time_and_dropped_samples_keep_the_old_one() {
        let stale = readings(plan(FaultKind::Stale, 0.1, 1.0), 5);
        assert!(stale.windows(2).all(|w| w[1].0 > w[0].0));
        assert_eq!(stale[1].1, stale[4].1);
        assert_ne!(stale[0].1, stale[1].1);
        // Every sample after the first dropped: the first one, time and all, repeats.
        let dropped = readings(plan(FaultKind::Dropped { probability: 1.0 }, 0.0, 1.0), 4);
        assert!(dropped.iter().all(|r| r == &dropped[0]));
        // Half of them, seeded: the same draws every run.
        let half = readings(plan(FaultKind::Dropped { probability: 0.5 }, 0.0, 10.0), 40);
        let repeats = half.windows(2).filter(|w| w[1].0 == w[0].0).count();
        assert!((10..=30).contains(&repeats), "{repeats}");
        assert_eq!(
            half,
            readings(plan(FaultKind::Dropped { probability: 0.5 }, 0.0, 10.0), 40)
        );
    }

    #[test]
    fn delayed_readings_are_the_ones_of_that_long_ago() {
        let late = readings(plan(FaultKind::Delay { seconds: 0.1 }, 0.0, 10.0), 6);
        let times: Vec<f64> = late.iter().map(|r| (r.0 * 100.0).round() / 100.0).collect();
        // While the ring fills, the oldest reading; then the one 0.1 s old.
        assert_eq!(times, [0.05, 0.05, 0.05, 0.1, 0.15, 0.2]);
    }

    #[test]
    fn drift_spikes_and_accelerometer_faults_change_what_they_say() {
        let drift = readings(
            plan(
                FaultKind::Drift {
                    pad: 0,
                    counts_per_s: 100.0,
                },
                0.0,
                10.0,
            ),
            3,
        );
        // 10 + t counts plus 100 t of drift.
        for (t, c, _) in &drift {
            assert!((c[0] - (10.0 + t + 100.0 * t)).abs() < 1e-9, "{t} {c:?}");
        }
        let spikes = readings(
            plan(
                FaultKind::Spikes {
                    probability: 1.0,
                    counts: 100.0,
                },
                0.0,
                10.0,
            ),
            10,
        );
        for (t, c, _) in &spikes {
            assert_eq!(c.iter().filter(|&&v| v > 100.0).count(), 1, "{t} {c:?}");
        }
        let stuck = readings(plan(FaultKind::AccelStuck, 0.1, 10.0), 4);
        assert_eq!(stuck[1].2, stuck[3].2);
        assert_ne!(stuck[0].2, stuck[1].2);
        let noisy = readings(plan(FaultKind::AccelNoise { sd: 1.0 }, 0.0, 10.0), 50);
        let dev: f64 = noisy
            .iter()
            .map(|(t, _, a)| (a - 9.81 - t).powi(2))
            .sum::<f64>()
            / 50.0;
        assert!((0.5..2.0).contains(&dev), "{dev}");
    }

    #[test]
    fn a_motor_that_loses_power_is_told_nothing_but_zero_torque() {
        let mut h = Faulty::new(
            Steady::new(),
            plan(FaultKind::MotorPowerLoss { actuator: 0 }, 0.1, 1.0),
        )
        .unwrap();
        let mut r = HandReading::for_spec(h.spec());
        let mut c = HandCommand::for_spec(h.spec());
        c.value[0] = 1.5;
        h.read(&mut r).unwrap();
        h.command(&c).unwrap();
        let last = h.inner().last.clone().unwrap();
        assert_eq!((last.mode[0], last.value[0]), (CommandMode::Position, 1.5));
        h.read(&mut r).unwrap();
        h.command(&c).unwrap();
        let last = h.inner().last.clone().unwrap();
        assert_eq!((last.mode[0], last.value[0]), (CommandMode::Torque, 0.0));
    }

    #[test]
    fn plans_come_from_toml_and_bad_ones_name_the_key() {
        let text = "seed = 7\n[[faults]]\nkind = \"stuck_max\"\npad = 0\nstart = 2.0\n\
                    duration = 1.0\n[[faults]]\nkind = \"delay\"\nseconds = 0.1\nstart = 0.0\n";
        let p: FaultPlan = toml::from_str(text).unwrap();
        assert_eq!(p.seed, 7);
        assert_eq!(p.faults[0].kind, FaultKind::StuckMax { pad: 0, cell: None });
        assert_eq!(p.faults[1].duration, f64::INFINITY);
        let spec = Steady::new().spec;
        p.check(&spec).unwrap();
        for (bad, key) in [
            (FaultKind::StuckMax { pad: 1, cell: None }, "faults[0].pad"),
            (
                FaultKind::Dead {
                    pad: 0,
                    cell: Some(4),
                },
                "faults[0].cell",
            ),
            (
                FaultKind::MotorPowerLoss { actuator: 1 },
                "faults[0].actuator",
            ),
            (
                FaultKind::Dropped { probability: 1.5 },
                "faults[0].probability",
            ),
            (FaultKind::Delay { seconds: f64::NAN }, "faults[0].seconds"),
        ] {
            let e = plan(bad, 0.0, 1.0).check(&spec).unwrap_err().to_string();
            assert!(e.contains(key), "{bad:?}: {e}");
        }
        let e = plan(FaultKind::Stale, -1.0, 1.0)
            .check(&spec)
            .unwrap_err()
            .to_string();
        assert!(e.contains("faults[0].start"), "{e}");
        assert!(
            toml::from_str::<FaultPlan>("[[faults]]\nkind = \"melted\"\nstart = 0.0\n").is_err()
        );
        let typo = "[[faults]]\nkind = \"nan\"\npad = 0\npda = 0\nstart = 0.0\n";
        assert!(toml::from_str::<FaultPlan>(typo).is_err());
        assert!(toml::from_str::<FaultPlan>("sede = 1\n").is_err());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("faults.toml");
        std::fs::write(&path, "[[faults]]\nkind = \"stale\"\nstart = \"soon\"\n").unwrap();
        let e = FaultPlan::load(&path).unwrap_err().to_string();
        assert!(e.contains("faults.toml"), "{e}");
    }
}
