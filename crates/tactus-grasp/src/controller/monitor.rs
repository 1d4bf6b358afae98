//! The fault monitor: rules over what the hand reports that tell a failing sensor or motor
//! from a grasp, before its readings reach the control law.
//!
//! Paper 003 (chapter 3) reports the faults of its real ReFlex hand: a finger reporting maximum
//! pressure with nothing touching it, and a finger losing power. The thesis's controller has no
//! monitor (it is off in the faithful configuration); Tactus's improved controller runs one.
//! Every rule uses only what the hand reports, and each is argued from the sensor model:
//!
//! | class | rule | cycles to detect |
//! |---|---|---|
//! | stuck at maximum | one cell at full scale for `stuck_samples` in a row while its finger's motor, closing or holding (not unloading, while a deformed object springs back), carries less than `stuck_effort_nm`, the cells within `stuck_quiet_cells` of it below `stuck_quiet_counts` (a crushed cup's rim wedged against a pad saturates two sensors side by side, a stuck sensor one): full scale on one cell needs a finger torque of full-scale force times the shortest lever (so a cell that sticks while the finger squeezes is found only once the finger's load falls). Reported at once while the hand closes and loads; from the lift on, a crushed object wedged in the hand can press a pad to full scale with its motor unloaded, so the suspect waits for the hand to rest open and is then probed: its finger moves `stuck_probe_rad` off the open stop, where only a real contact loads the motor beyond `stuck_probe_effort_nm` or changes the cell or its neighbours | `stuck_samples` (closing); `stuck_samples` + `stuck_probe_samples` once the hand rests open |
//! | dead sensor | every cell of a pad reads exactly zero: a live TakkTile's noise (1 count sd) leaves a 14-cell pad all zero in one sample in 200; sooner if the pad pressed an object (`dead_drop_counts`) just before its zeros began | `dead_samples` (`dead_loaded_samples` under load) |
//! | motor power | a finger held in position `power_gap_rad` from its target, or driven in velocity and not moving, while its motor reports under `power_effort_nm` of load | `power_samples` |
//! | dropped samples | over the last `drop_window` samples, more than `drop_fraction` of the expected ones did not arrive | `drop_window` at most |
//! | stale frames | the tactile frame repeats exactly, some cell not zero, while the time stamp advances | `stale_samples` |
//! | spikes | a cell rises more than `spike_counts` in one sample, no other cell of its pad rising or falling with it, and falls back alone the next, `spike_events` times within `spike_window_s`, on at least `spike_cells` different cells (a contact on the edge of one sensor's reach flickers that one) | `spike_events` spikes |
//! | NaN | any cell not finite | 1 |
//! | delay | the newest reading is older than `max_age_s` on the host clock | `delay_samples` |
//! | drift | every cell of a pad at least `drift_floor_counts`: a contact presses a few of a pad's cells, a barometer's offset drift lifts them all | `drift_samples` |
//! | accelerometer stuck | the acceleration repeats exactly (each axis) | `accel_stuck_samples` |
//! | accelerometer noise | while the hand holds the object (Close to Replace) and the arm's planned acceleration of the palm is known (`Controller::set_arm_acceleration`; without it, assumed none in Close and Load, where the arm holds still), over the last `accel_noise_window` samples of the reading less that plan both: the median of the largest second difference of the three axes exceeds `accel_noise_m_s2` (white noise of sd s has it near 3 s; a finger's impact on the object is one large difference, which the median ignores), and on some axis what a second-order linear predictor fitted to the window cannot predict has a robust sd (1.4826 times the median absolute residual) above `accel_residual_m_s2` (the palm's vibrations are predicted: a sinusoid at any frequency obeys `x_t = 2 cos(w) x_{t-1} - x_{t-2}`; white noise of sd s leaves about s); not while a slip the controller detected within `accel_slip_s` explains the shaking (an object slipping out of the grasp) | `accel_noise_window` |
//!
//! The monitor also vouches for the accelerometer's touch-down cue while placing
//! (`Monitor::accel_quiet_before`): the cue is taken only after `touchdown_quiet_samples`
//! quiet samples, so a noisy accelerometer is not taken for the touch-down before its own rule
//! has had the samples to find it.
//!
//! A real arm's controller knows the acceleration it commands the palm to (the second
//! derivative of the path it plans), so the accelerometer-noise rule judges what the plan
//! leaves of the reading; what remains in a fault-free grasp is the palm's shaking on the arm's
//! impedance and the object moving in the hand (up to a median second difference of 11.3
//! m/s^2 with a 3.7 m/s^2 predictor residual while a bottle slips out during the lift, seeds 2
//! and 3, 25 trials an object). Once the object is set down (Unload on), the object knocks the
//! palm as nothing the arm planned (tens of m/s^2 as a can settles on the platform) and the
//! rule is not applied; a fault then would be answered by carrying on anyway.
//!
//! The thresholds of spikes, stuck cells and accelerometer noise are set on the simulation's
//! fault-free trials (seeds 2 and 3, 50 trials an object): its pads flicker by more than 150
//! counts from one sample to the next during a grasp (a contact crossing the 8 mm between
//! sensors with a 3 mm reach, or meeting a pad's end sensor on and off), a contact at a finger's
//! base saturates the first sensor for a few samples while the stiff MX-28 holds the finger at
//! its target with little load (so a stuck cell needs `stuck_samples` = 4), and its palm,
//! driven by the arm's impedance, shakes with second differences of several m/s^2 during the
//! lift, the carry and the lowering, and up to 5 m/s^2 as the fingers close, so only large
//! faults of these classes are told from the grasp, and accelerometer noise only against what
//! the arm plans.
//! A non-finite cell keeps its last value, so the law never acts on NaN. Spikes can be masked
//! too (`mask_spikes`: a rise of more than `spike_counts` in one sample is held back one sample,
//! and a real contact confirms it at the next), but that is off by default: on the simulated
//! ReFlex, a slipping contact makes a sensor flicker by hundreds of counts from one sample to
//! the next, which is the slip cue the controller raises its grip on, and holding those rises
//! back cut the improved controller's placed crisps cans from 4 of 8 to 1 of 8 (seed 1). Once
//! the spike rule has reported, though, rises are held back (`mask_reported_spikes`): spikes
//! while closing then dropped 1 of 11 objects later instead of 3 (seed 1 fault table).
use serde::{Deserialize, Serialize};
use tactus_core::{CoreError, HandReading};

use super::Drive;

/// What failed, as the monitor names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultClass {
    StuckMax,
    Dead,
    MotorPower,
    Dropped,
    Stale,
    Spikes,
    Nan,
    Delay,
    Drift,
    AccelStuck,
    AccelNoise,
}

impl FaultClass {
    pub const ALL: [FaultClass; 11] = [
        FaultClass::StuckMax,
        FaultClass::Dead,
        FaultClass::MotorPower,
        FaultClass::Dropped,
        FaultClass::Stale,
        FaultClass::Spikes,
        FaultClass::Nan,
        FaultClass::Delay,
        FaultClass::Drift,
        FaultClass::AccelStuck,
        FaultClass::AccelNoise,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FaultClass::StuckMax => "stuck_max",
            FaultClass::Dead => "dead",
            FaultClass::MotorPower => "motor_power",
            FaultClass::Dropped => "dropped",
            FaultClass::Stale => "stale",
            FaultClass::Spikes => "spikes",
            FaultClass::Nan => "nan",
            FaultClass::Delay => "delay",
            FaultClass::Drift => "drift",
            FaultClass::AccelStuck => "accel_stuck",
            FaultClass::AccelNoise => "accel_noise",
        }
    }

    /// Whether the controller must leave normal operation. Lost samples and spikes are masked
    /// (the filters hold a lost sample, a spike is held back) and the grasp goes on; every other
    /// class leaves a sensor or motor the law cannot trust.
    pub fn critical(self) -> bool {
        !matches!(self, FaultClass::Dropped | FaultClass::Spikes)
    }
}

/// Where the monitor saw the fault.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "at", rename_all = "snake_case")]
pub enum FaultSite {
    /// Tactile pad `pad` of the hand (its index in the hand's spec), one `cell` or the pad.
    Pad { pad: usize, cell: Option<usize> },
    /// Motor `actuator` of the hand.
    Motor { actuator: usize },
    /// The stream of readings as a whole.
    Stream,
    /// The palm accelerometer.
    Accelerometer,
}

/// What the controller does about a detected fault, by the phase it came in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SafeResponse {
    /// Close or Load: nothing is lifted yet; open and report.
    Open,
    /// Lift & Hold: keep the grip as commanded (the law stops, the fingers hold their targets)
    /// and ask the arm to stop.
    HoldStopArm,
    /// Replace: keep the grip and ask the arm to set the object down where it planned to, then
    /// open on its command. Lift & Hold after a finger is lost (a dead pad, a motor without
    /// power, with `set_down_lost_finger`): the same, the arm stopping and then setting the
    /// object back down where it picked it.
    SetDown,
    /// Unload, Open, Done: the hand is letting go already; it goes on.
    Continue,
    /// A masked fault (lost samples, spikes): reported, and the grasp goes on.
    Masked,
}

/// The monitor's rules and thresholds (see the module's table). Off by default: paper 003's
/// controller has no monitor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MonitorConfig {
    pub enabled: bool,
    pub stuck_samples: u32,
    /// The cells within `stuck_quiet_cells` places of a stuck one on its pad (0: none) must
    /// read below `stuck_quiet_counts` (the driver's 20-count contact threshold): nothing
    /// else touches the pad there.
    pub stuck_quiet_cells: u32,
    pub stuck_quiet_counts: f64,
    /// 5.1 N (the ReFlex TakkTile's 255 counts) at 19 mm, the first proximal sensor's lever,
    /// takes 0.097 N m; half of it.
    pub stuck_effort_nm: f64,
    /// Once the hand has opened (Done), a cell the stuck rule suspects is confirmed by a probe:
    /// its finger closes `stuck_probe_rad` off its open stop and holds there for
    /// `stuck_probe_samples`. At the stop, the stop carries whatever presses the pad (a crushed
    /// cup wedged in the opened hand); off it, the motor must: a real contact at full scale
    /// then loads it beyond `stuck_probe_effort_nm` (below the 0.097 N m of full scale at the
    /// shortest lever), or moves under the finger and changes the cell or its neighbours; a
    /// stuck cell stays at full scale with its neighbours quiet and the motor unloaded. The
    /// motor's load is read from `stuck_probe_settle` samples into the probe on (the finger's
    /// own swing loads it before).
    pub stuck_probe_rad: f64,
    pub stuck_probe_samples: u32,
    pub stuck_probe_settle: u32,
    pub stuck_probe_effort_nm: f64,
    pub dead_samples: u32,
    /// A pad whose largest cell read at least this (the driver's 20-count contact threshold)
    /// just before every cell read zero for `dead_loaded_samples` is dead.
    pub dead_drop_counts: f64,
    pub dead_loaded_samples: u32,
    pub power_samples: u32,
    pub power_gap_rad: f64,
    /// The MX-28 reports its load in 0.1 % steps of its 2.5 N m stall torque (ROBOTIS
    /// e-manual): two steps.
    pub power_effort_nm: f64,
    pub drop_window: u32,
    pub drop_fraction: f64,
    pub stale_samples: u32,
    pub spike_counts: f64,
    pub spike_events: u32,
    /// The spikes of a window must come from at least this many cells: interference on the
    /// bus hits cells at random, while a contact resting on the edge of one sensor's reach
    /// makes that one sensor flicker between zero and full scale, sample after sample.
    pub spike_cells: u32,
    /// A rise counts as a spike only on a cell that had not changed by a quarter of
    /// `spike_counts` for this many samples before it: a sensor at a pad's end that a contact
    /// meets on and off flickers again and again, a bus error strikes a quiet cell.
    pub spike_quiet_samples: u32,
    /// Hold a rise beyond `spike_counts` back one sample (see the module's doc).
    pub mask_spikes: bool,
    /// Hold them back once the spike rule has fired, even with `mask_spikes` off: a grasp
    /// without spikes keeps its slip cue, a corrupt stream stops feeding the law full-scale
    /// readings that would make it open the finger.
    pub mask_reported_spikes: bool,
    /// Spikes reported while the hand closes: the contacts found so far are looked for again.
    /// A spike reads as a contact (a cell at full scale is far above the contact threshold),
    /// and a finger stopped on one waits in the air; every engaged finger goes back to
    /// closing from where its motor is, so a finger really on the object finds it again on
    /// the next masked sample and one stopped on a spike closes on; the pressure filters and
    /// Load's history, which the spikes reached, start again, and a Load already begun goes
    /// back to Close. Off by default (the improved controller's windowed law drives a finger
    /// left in the air onto the object within a few samples anyway: spikes while closing
    /// dropped 2 of 11 objects without it, 3 of 11 with it); the firm regulated grip's bounded
    /// step does not (21 of 21 without it, 4 of 21 with it; `tactus control faults --trials 10
    /// --seed 1`).
    pub recheck_contacts_on_spikes: bool,
    pub spike_window_s: f64,
    /// The ReFlex's delivery is estimated at 10 ms with a 5 ms jitter (hand file): a reading
    /// older than two 20 Hz periods is late.
    pub max_age_s: f64,
    pub delay_samples: u32,
    pub drift_floor_counts: f64,
    pub drift_samples: u32,
    /// A BNO055 resolves 0.01 m/s^2 (datasheet); its 0.0116 m/s^2 noise repeats a quantised
    /// three-axis reading about one sample in 20, so eight in a row is a stuck sensor.
    pub accel_stuck_samples: u32,
    /// The second-difference part of the accelerometer-noise rule (m/s^2), on the reading
    /// less the arm's plan. Fault-free trials reach 5.8 m/s^2 while closing (a paper cup whose
    /// thumb chatters at 10 Hz, seed 3 trial 0) and 11.3 while an object slips out of the
    /// grasp in the lift (seeds 2 and 3, 25 trials an object: at 11 one false alarm, at 12
    /// none); windows of white noise of sd 6 m/s^2 (the fault table's) exceed 12.5 in 99 of
    /// 100 and have a median of 19.
    pub accel_noise_m_s2: f64,
    /// The predictor part of the accelerometer-noise rule (m/s^2). Fault-free trials reach
    /// 1.7 m/s^2 while closing (the fingers striking a crisps can, seed 1 trial 42) and 3.7
    /// together with a second difference above 11 (the slipping bottle); windows of white
    /// noise of sd 6 m/s^2 exceed 4.3 in 99 of 100, median 7.2. The palm shaking while an
    /// object slips out passes the predictor part alone (up to 18 m/s^2 after a can settles,
    /// where the rule is not applied); both parts together are passed by no fault-free
    /// window.
    pub accel_residual_m_s2: f64,
    /// Samples of the accelerometer-noise window (at least 5, at most 32).
    pub accel_noise_window: u32,
    /// A slip the controller itself detected (`EventKind::Slip`) within this long (s) explains
    /// what the accelerometer reads beyond the arm's plan: an object slipping out of the grasp
    /// shakes the palm (a water bottle going in the lift, seed 1 trials 6 and 15, reached the
    /// rule's thresholds), and the noise rule is not applied then.
    pub accel_slip_s: f64,
    /// The accelerometer's touch-down cue is taken only if the palm was quiet before it: each
    /// of the `touchdown_quiet_samples` second differences (of the reading less the arm's
    /// plan, largest axis) before the cue below `accel_noise_m_s2`. A touch-down is one jolt
    /// after a smooth descent; a noisy accelerometer shakes every sample (sd 6 m/s^2 gives
    /// second differences above 12 on the largest axis in 4 samples of 5), and would otherwise
    /// be taken for the touch-down as soon as the placement's blanking ends, before the noise
    /// rule's window fills (two noisy samples before the cue let it through one time in 25).
    /// 0: never vetoed.
    pub touchdown_quiet_samples: u32,
    /// Lift & Hold: a finger lost (a dead pad, a motor without power) leaves a grip that may
    /// not hold for long, so the arm is asked to set the object back down where it picked it
    /// ([`SafeResponse::SetDown`]) rather than to stop and hold it.
    pub set_down_lost_finger: bool,
}

impl Default for MonitorConfig {
    fn default() -> Self {
        Self {
            enabled: false,
            stuck_samples: 4,
            stuck_quiet_cells: 1,
            stuck_quiet_counts: 20.0,
            stuck_effort_nm: 0.05,
            stuck_probe_rad: 0.15,
            stuck_probe_samples: 8,
            stuck_probe_settle: 3,
            stuck_probe_effort_nm: 0.08,
            dead_samples: 6,
            dead_drop_counts: 20.0,
            dead_loaded_samples: 3,
            power_samples: 3,
            power_gap_rad: 0.05,
            power_effort_nm: 0.005,
            drop_window: 20,
            drop_fraction: 0.25,
            stale_samples: 3,
            spike_counts: 200.0,
            spike_events: 6,
            spike_cells: 3,
            spike_quiet_samples: 4,
            mask_spikes: false,
            mask_reported_spikes: true,
            recheck_contacts_on_spikes: false,
            spike_window_s: 1.0,
            max_age_s: 0.1,
            delay_samples: 2,
            drift_floor_counts: 10.0,
            drift_samples: 3,
            accel_stuck_samples: 8,
            accel_noise_m_s2: 12.0,
            accel_residual_m_s2: 4.0,
            accel_noise_window: 16,
            accel_slip_s: 1.0,
            touchdown_quiet_samples: 3,
            set_down_lost_finger: true,
        }
    }
}

/// The longest accelerometer window the monitor keeps.
pub const MAX_ACCEL_WINDOW: u32 = 32;

impl MonitorConfig {
    pub(crate) fn validate(&self) -> Result<(), crate::error::GraspError> {
        let bad = |name: &str, value: String, reason: &str| crate::error::GraspError::Config {
            name: format!("monitor.{name}"),
            value,
            reason: reason.into(),
        };
        let counts = [
            ("stuck_samples", self.stuck_samples),
            ("dead_samples", self.dead_samples),
            ("dead_loaded_samples", self.dead_loaded_samples),
            ("power_samples", self.power_samples),
            ("drop_window", self.drop_window),
            ("stale_samples", self.stale_samples),
            ("spike_events", self.spike_events),
            ("spike_cells", self.spike_cells),
            ("spike_quiet_samples", self.spike_quiet_samples),
            ("delay_samples", self.delay_samples),
            ("drift_samples", self.drift_samples),
            ("accel_stuck_samples", self.accel_stuck_samples),
            ("accel_noise_window", self.accel_noise_window),
            ("stuck_probe_samples", self.stuck_probe_samples),
        ];
        for (name, v) in counts {
            if v == 0 {
                return Err(bad(name, v.to_string(), "must be at least 1"));
            }
        }
        if self.stuck_probe_settle >= self.stuck_probe_samples {
            return Err(bad(
                "stuck_probe_settle",
                self.stuck_probe_settle.to_string(),
                "must be below stuck_probe_samples",
            ));
        }
        if self.touchdown_quiet_samples + 2 > self.accel_noise_window {
            return Err(bad(
                "touchdown_quiet_samples",
                self.touchdown_quiet_samples.to_string(),
                "must be at most accel_noise_window - 2",
            ));
        }
        if !(5..=MAX_ACCEL_WINDOW).contains(&self.accel_noise_window) || self.drop_window > 1000 {
            return Err(bad(
                "accel_noise_window",
                self.accel_noise_window.to_string(),
                "must be 5 to 32 (and drop_window at most 1000)",
            ));
        }
        let reals = [
            ("stuck_effort_nm", self.stuck_effort_nm),
            ("stuck_quiet_counts", self.stuck_quiet_counts),
            ("power_gap_rad", self.power_gap_rad),
            ("power_effort_nm", self.power_effort_nm),
            ("spike_counts", self.spike_counts),
            ("spike_window_s", self.spike_window_s),
            ("max_age_s", self.max_age_s),
            ("drift_floor_counts", self.drift_floor_counts),
            ("dead_drop_counts", self.dead_drop_counts),
            ("accel_noise_m_s2", self.accel_noise_m_s2),
            ("accel_residual_m_s2", self.accel_residual_m_s2),
            ("stuck_probe_rad", self.stuck_probe_rad),
            ("stuck_probe_effort_nm", self.stuck_probe_effort_nm),
        ];
        for (name, v) in reals {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(name, v.to_string(), "must be a finite number above 0"));
            }
        }
        if !(self.accel_slip_s.is_finite() && self.accel_slip_s >= 0.0) {
            return Err(bad(
                "accel_slip_s",
                self.accel_slip_s.to_string(),
                "must be a finite time of at least 0 s",
            ));
        }
        if !(self.drop_fraction > 0.0 && self.drop_fraction < 1.0) {
            return Err(bad(
                "drop_fraction",
                self.drop_fraction.to_string(),
                "must be in (0, 1)",
            ));
        }
        Ok(())
    }
}

/// A fault the monitor found in this sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Detection {
    pub class: FaultClass,
    pub site: FaultSite,
}

/// A finger as the monitor needs it: its motor and pad, and how the controller drives it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FingerDrive {
    pub actuator: usize,
    pub drive: Drive,
    pub target: f64,
    /// Unloading: its target backs off while a deformed object springs back against the pad,
    /// so the motor's effort says nothing of the pad. (A finger at rest at its open stop is
    /// not withdrawn: the stop would take what presses the pad too, but a cell stuck while the
    /// finger squeezed is found only there, once the hand has opened.)
    pub withdrawn: bool,
}

#[derive(Debug, Clone, Default)]
struct PadCounters {
    /// The cell last seen at full scale and for how many samples in a row.
    stuck_cell: Option<usize>,
    stuck: u32,
    dead: u32,
    /// The pad pressed an object at the sample before its zeros began.
    loaded_before_zero: bool,
    drift: u32,
    /// A probe found a contact on this pad's suspect cell: no new probe until the cell leaves
    /// full scale.
    cleared: bool,
}

/// A probe of a suspect stuck cell in the opened hand (see `MonitorConfig::stuck_probe_rad`).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Probe {
    pad: usize,
    cell: usize,
    actuator: usize,
    samples: u32,
}

/// Where the hand is in its grasp, as the monitor needs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) enum HandState {
    /// Closing on an object and loading it: a finger presses only as hard as its motor
    /// drives it, and a suspect stuck cell is reported.
    #[default]
    Grasping,
    /// Holding, setting down, unloading or opening: a crushed object wedged in the hand
    /// presses a pad as hard as it springs back, whatever the motor carries, so a suspect
    /// stuck cell waits for the hand to come to rest open (a cell stuck under a squeezing
    /// finger is found only then anyway).
    Opening,
    /// Open and at rest: a suspect stuck cell is probed.
    Open,
}

/// The monitor's state; every buffer is allocated when it is built.
#[derive(Debug, Clone)]
pub(crate) struct Monitor {
    cfg: MonitorConfig,
    /// Motor of the finger each pad belongs to.
    pad_motor: Vec<Option<usize>>,
    max_count: Vec<f64>,
    /// The reading handed to the controller (masked), and the last fresh raw one.
    clean: HandReading,
    prev: HandReading,
    have_prev: bool,
    /// Cells held back last sample (their raw value then).
    held: Vec<Vec<Option<f64>>>,
    /// Samples since each cell last changed by a quarter of `spike_counts` (saturating).
    steady: Vec<Vec<u32>>,
    pads: Vec<PadCounters>,
    power: Vec<u32>,
    lost: Vec<u32>,
    lost_next: usize,
    lost_filled: usize,
    stale: u32,
    /// The spikes of the window: time, pad and cell.
    spikes: Vec<(f64, usize, usize)>,
    delay: u32,
    accel_same: u32,
    accel_past: [[f64; 3]; 2],
    accel_seen: u32,
    /// The last largest second differences and the last readings, rings of
    /// `accel_noise_window`.
    accel_d2: [f64; MAX_ACCEL_WINDOW as usize],
    accel_ring: [[f64; 3]; MAX_ACCEL_WINDOW as usize],
    accel_next: usize,
    /// Samples in a row with the arm's planned acceleration known, and the last two
    /// readings less it.
    accel_known: u32,
    resid_past: [[f64; 3]; 2],
    reported: [bool; 11],
    hand: HandState,
    probe: Option<Probe>,
    /// Hand time of the controller's last detected slip.
    last_slip: f64,
}

/// The robust sd (1.4826 times the median absolute residual) of what the least-squares
/// second-order linear predictor with a constant, `x_t = p x_{t-1} + q x_{t-2} + c`, fitted to
/// the `n` samples `x` (oldest first, `5 <= n <= 32`), leaves unexplained over its `n - 2`
/// equations. A constant, a ramp or a single sinusoid with any offset leaves nothing; white
/// noise of sd s about s; one impact moves the fit, but not the median.
fn predictor_residual(x: impl Iterator<Item = f64> + Clone, n: usize) -> f64 {
    // The window's mean first, so that gravity's 9.8 m/s^2 does not swamp the sums.
    let mean = x.clone().sum::<f64>() / n as f64;
    let lagged = || {
        x.clone()
            .map(move |v| v - mean)
            .scan((0.0, 0.0), |(x2, x1), y| {
                let row = (*x1, *x2, y);
                (*x2, *x1) = (*x1, y);
                Some(row)
            })
            .skip(2)
    };
    let mut sums = [0.0; 8]; // x1, x2, y, x1x1, x2x2, x1x2, x1y, x2y
    for (x1, x2, y) in lagged() {
        for (s, t) in sums
            .iter_mut()
            .zip([x1, x2, y, x1 * x1, x2 * x2, x1 * x2, x1 * y, x2 * y])
        {
            *s += t;
        }
    }
    let m = n.saturating_sub(2) as f64;
    let [a1, a2, ay, a11, a22, a12, a1y, a2y] = sums;
    // Centred over the equations: the constant's share removed.
    let (s11, s22, s12) = (a11 - a1 * a1 / m, a22 - a2 * a2 / m, a12 - a1 * a2 / m);
    let (s1y, s2y) = (a1y - a1 * ay / m, a2y - a2 * ay / m);
    let det = s11 * s22 - s12 * s12;
    let (p, q) = if det > 1e-12 * (s11 * s22).max(f64::MIN_POSITIVE) {
        ((s22 * s1y - s12 * s2y) / det, (s11 * s2y - s12 * s1y) / det)
    } else if s11 > 0.0 {
        // The two lags are collinear (a ramp): one of them predicts.
        (s1y / s11, 0.0)
    } else {
        (0.0, 0.0)
    };
    let c = (ay - p * a1 - q * a2) / m;
    let mut abs = [0.0; MAX_ACCEL_WINDOW as usize];
    let mut k = 0;
    for ((x1, x2, y), e) in lagged().zip(abs.iter_mut()) {
        *e = (y - p * x1 - q * x2 - c).abs();
        k += 1;
    }
    if k == 0 {
        return 0.0;
    }
    1.4826 * *abs[..k].select_nth_unstable_by(k / 2, f64::total_cmp).1
}

/// Whether `spikes` name at least `n` different cells (a quadratic scan of a window of at
/// most 64, so no allocation).
fn distinct_cells(spikes: &[(f64, usize, usize)], n: usize) -> bool {
    let mut seen = 0;
    for (i, &(_, pad, cell)) in spikes.iter().enumerate() {
        if !spikes[..i].iter().any(|&(_, p, c)| p == pad && c == cell) {
            seen += 1;
            if seen >= n {
                return true;
            }
        }
    }
    false
}

fn class_index(c: FaultClass) -> usize {
    FaultClass::ALL.iter().position(|&k| k == c).unwrap_or(0)
}

impl Monitor {
    /// `pad_motor[k]`: the motor of the finger pad `k` belongs to; `max_count[k]`: its full
    /// scale.
    pub fn new(
        cfg: MonitorConfig,
        blank: &HandReading,
        pad_motor: Vec<Option<usize>>,
        max_count: Vec<f64>,
    ) -> Self {
        let held = blank
            .tactile
            .arrays
            .iter()
            .map(|a| vec![None; a.cells().len()])
            .collect();
        let steady = blank
            .tactile
            .arrays
            .iter()
            .map(|a| vec![0; a.cells().len()])
            .collect();
        let pads = vec![PadCounters::default(); blank.tactile.arrays.len()];
        Self {
            cfg,
            pad_motor,
            max_count,
            clean: blank.clone(),
            prev: blank.clone(),
            have_prev: false,
            held,
            steady,
            pads,
            power: vec![0; blank.actuators.position.len()],
            lost: vec![0; cfg.drop_window as usize],
            lost_next: 0,
            lost_filled: 0,
            stale: 0,
            spikes: Vec::with_capacity(64),
            delay: 0,
            accel_same: 0,
            accel_past: [[0.0; 3]; 2],
            accel_seen: 0,
            accel_d2: [0.0; MAX_ACCEL_WINDOW as usize],
            accel_ring: [[0.0; 3]; MAX_ACCEL_WINDOW as usize],
            accel_next: 0,
            accel_known: 0,
            resid_past: [[0.0; 3]; 2],
            reported: [false; 11],
            hand: HandState::Grasping,
            probe: None,
            last_slip: f64::NEG_INFINITY,
        }
    }

    pub fn reset(&mut self) {
        self.have_prev = false;
        for h in &mut self.held {
            h.fill(None);
        }
        for q in &mut self.steady {
            q.fill(0);
        }
        self.pads.fill(PadCounters::default());
        self.power.fill(0);
        self.lost.fill(0);
        self.lost_next = 0;
        self.lost_filled = 0;
        self.stale = 0;
        self.spikes.clear();
        self.delay = 0;
        self.accel_same = 0;
        self.accel_seen = 0;
        self.accel_next = 0;
        self.accel_known = 0;
        self.reported = [false; 11];
        self.hand = HandState::Grasping;
        self.probe = None;
        self.last_slip = f64::NEG_INFINITY;
    }

    /// Where the hand is in its grasp, for the next reading.
    pub fn set_hand(&mut self, hand: HandState) {
        self.hand = hand;
        if hand != HandState::Open {
            self.probe = None;
        }
    }

    /// The controller detected a slip at hand time `t`.
    pub fn note_slip(&mut self, t: f64) {
        self.last_slip = t;
    }

    /// The motor to move off its open stop, and where to (rad from the stop), while a suspect
    /// stuck cell is probed.
    pub fn probe(&self) -> Option<(usize, f64)> {
        self.probe.map(|p| (p.actuator, self.cfg.stuck_probe_rad))
    }

    /// Whether the palm was quiet before this reading (see
    /// `MonitorConfig::touchdown_quiet_samples`): the accelerometer's touch-down cue is
    /// believed. Without the arm's plan for those samples there is nothing to judge by, and
    /// the cue is believed.
    pub fn accel_quiet_before(&self) -> bool {
        let k = self.cfg.touchdown_quiet_samples as usize;
        let w = self.cfg.accel_noise_window as usize;
        if k == 0 || (self.accel_known as usize) < k + 3 {
            return true;
        }
        // The sample before this reading's is at `accel_next - 2`.
        (0..k)
            .map(|i| self.accel_d2[(self.accel_next + 2 * w - 2 - i) % w])
            .all(|d2| d2 < self.cfg.accel_noise_m_s2)
    }

    /// The reading the controller acts on: the last screened one, masked.
    pub fn clean(&self) -> &HandReading {
        &self.clean
    }

    /// Screens `reading`: fills [`Monitor::clean`] and returns the first fault, not yet
    /// reported, that a rule found in it. `fresh`: a new sample (its time is newer than the
    /// last one's); `period`: the sensors' sample period; `clock`: the host's time, if known.
    pub fn screen(
        &mut self,
        reading: &HandReading,
        fresh: bool,
        period: f64,
        clock: Option<f64>,
        fingers: &[FingerDrive],
        arm: Option<[f64; 3]>,
    ) -> Result<Option<Detection>, CoreError> {
        self.clean.copy_from(reading)?;
        if !fresh {
            // The controller repeats its last command for a reading that is not new.
            return Ok(None);
        }
        let mut found: Option<Detection> = None;
        let mut note = |class: FaultClass, site: FaultSite, reported: &mut [bool; 11]| {
            let k = class_index(class);
            if found.is_none() && !reported[k] {
                reported[k] = true;
                found = Some(Detection { class, site });
            }
        };
        let cfg = self.cfg;
        let t = reading.time;
        // Lost samples since the last fresh one.
        if self.have_prev && period > 0.0 {
            let lost = (((t - self.prev.time) / period).round() - 1.0).clamp(0.0, 1000.0) as u32;
            let n = self.lost.len();
            self.lost[self.lost_next] = lost;
            self.lost_next = (self.lost_next + 1) % n;
            self.lost_filled = (self.lost_filled + 1).min(n);
            if self.lost_filled == n {
                let missing: u32 = self.lost.iter().sum();
                let share = f64::from(missing) / f64::from(missing + n as u32);
                if share > cfg.drop_fraction {
                    note(FaultClass::Dropped, FaultSite::Stream, &mut self.reported);
                }
            }
        }
        if let Some(now) = clock {
            if now - t > cfg.max_age_s {
                self.delay += 1;
            } else {
                self.delay = 0;
            }
            if self.delay >= cfg.delay_samples {
                note(FaultClass::Delay, FaultSite::Stream, &mut self.reported);
            }
        }
        // Tactile rules, pad by pad; masking writes into `clean`. Once spikes are reported
        // they are masked whatever `mask_spikes` says (`mask_reported_spikes`): the stream is
        // known to be corrupt, and a spike the law took for pressure would open the finger.
        let mask = cfg.mask_spikes
            || (cfg.mask_reported_spikes && self.reported[class_index(FaultClass::Spikes)]);
        let mut identical = self.have_prev;
        let mut any_nonzero = false;
        let mut spiked = false;
        for (k, array) in reading.tactile.arrays.iter().enumerate() {
            let cells = array.cells();
            let top = self.max_count.get(k).copied().unwrap_or(f64::INFINITY);
            let prev = self.prev.tactile.arrays[k].cells();
            let effort = self.pad_motor[k]
                .and_then(|m| reading.actuators.effort.get(m))
                .map(|e| e.abs());
            let (mut at_top, mut all_zero, mut floor, mut nan) = (None, true, f64::INFINITY, None);
            for (j, &c) in cells.iter().enumerate() {
                if !c.is_finite() {
                    nan.get_or_insert(j);
                    continue;
                }
                if c >= top {
                    at_top.get_or_insert(j);
                }
                all_zero &= c == 0.0;
                any_nonzero |= c != 0.0;
                floor = floor.min(c);
                if self.have_prev && c.to_bits() != prev[j].to_bits() {
                    identical = false;
                }
            }
            let pc = &mut self.pads[k];
            if let Some(j) = nan {
                note(
                    FaultClass::Nan,
                    FaultSite::Pad {
                        pad: k,
                        cell: Some(j),
                    },
                    &mut self.reported,
                );
            }
            // The motor's load tells only while it pushes the pad against the object: a
            // finger driven open or unloading carries little load whatever presses its pad.
            let opening = self.pad_motor[k].is_some_and(|m| {
                fingers
                    .iter()
                    .any(|f| f.actuator == m && (f.drive == Drive::Opening || f.withdrawn))
            });
            let weak = !opening && effort.is_some_and(|e| e < cfg.stuck_effort_nm);
            // (A lone saturated cell is no sign: with 8 mm between sensors and a 3 mm reach, a
            // grasp saturates single cells all the time.)
            // Nothing else may touch the pad: a stuck sensor reads full scale with the rest of
            // its pad at rest, while an object pressed into a pad (a crushed cup wedged in the
            // opened hand) loads the sensors around the one it saturates too.
            let reach = cfg.stuck_quiet_cells as usize;
            let others_quiet = at_top.is_some_and(|j| {
                cells
                    .iter()
                    .enumerate()
                    .filter(|&(i, _)| i != j && i.abs_diff(j) <= reach)
                    .all(|(_, &c)| c < cfg.stuck_quiet_counts)
            });
            let suspect = at_top.filter(|_| weak && others_quiet);
            pc.stuck = match suspect {
                Some(j) if pc.stuck_cell == Some(j) => pc.stuck + 1,
                Some(_) => 1,
                None => 0,
            };
            pc.stuck_cell = suspect;
            let stuck_site = FaultSite::Pad {
                pad: k,
                cell: at_top,
            };
            match self.probe {
                // The probe under way on this pad: a contact shows as the cell leaving full
                // scale, its neighbours loaded, or (once the finger has swung out) the motor
                // carrying the load.
                Some(mut p) if p.pad == k => {
                    p.samples += 1;
                    let cell = cells.get(p.cell).copied().unwrap_or(0.0);
                    let neighbours = cells.iter().enumerate().any(|(i, &c)| {
                        i != p.cell && i.abs_diff(p.cell) <= reach && c >= cfg.stuck_quiet_counts
                    });
                    let loaded = p.samples > cfg.stuck_probe_settle
                        && effort.is_some_and(|e| e >= cfg.stuck_probe_effort_nm);
                    if cell < top || neighbours || loaded {
                        self.probe = None;
                        pc.cleared = true;
                    } else if p.samples >= cfg.stuck_probe_samples {
                        self.probe = None;
                        note(FaultClass::StuckMax, stuck_site, &mut self.reported);
                    } else {
                        self.probe = Some(p);
                    }
                }
                _ if pc.stuck >= cfg.stuck_samples => match self.hand {
                    HandState::Grasping => {
                        note(FaultClass::StuckMax, stuck_site, &mut self.reported);
                    }
                    // Resting at its stop, a finger cannot tell a stuck cell from an object
                    // wedged against it: it waits for the hand to rest, then probes.
                    HandState::Opening => {}
                    HandState::Open => {
                        let free = self.probe.is_none()
                            && !pc.cleared
                            && !self.reported[class_index(FaultClass::StuckMax)];
                        if let (true, Some(cell), Some(actuator)) =
                            (free, at_top, self.pad_motor[k])
                        {
                            self.probe = Some(Probe {
                                pad: k,
                                cell,
                                actuator,
                                samples: 0,
                            });
                        }
                    }
                },
                _ => {}
            }
            if at_top.is_none() {
                pc.cleared = false;
            }
            pc.dead = if all_zero && nan.is_none() && !cells.is_empty() {
                pc.dead + 1
            } else {
                0
            };
            // A pad that pressed an object just before it read exactly nothing lost its
            // sensors: a contact that ends fades over samples, and the noise stays. (Not at
            // the first zero sample: the simulated pads flicker between one loaded cell and
            // none.)
            if pc.dead == 1 {
                pc.loaded_before_zero = self.have_prev
                    && prev.iter().fold(0.0_f64, |m, &c| m.max(c)) >= cfg.dead_drop_counts;
            }
            if pc.dead >= cfg.dead_samples
                || (pc.dead >= cfg.dead_loaded_samples && pc.loaded_before_zero)
            {
                note(
                    FaultClass::Dead,
                    FaultSite::Pad { pad: k, cell: None },
                    &mut self.reported,
                );
            }
            pc.drift = if floor.is_finite() && floor >= cfg.drift_floor_counts && at_top.is_none() {
                pc.drift + 1
            } else {
                0
            };
            if pc.drift >= cfg.drift_samples {
                note(
                    FaultClass::Drift,
                    FaultSite::Pad { pad: k, cell: None },
                    &mut self.reported,
                );
            }
            // Masking: NaN keeps the last value; a rise beyond `spike_counts` waits a sample.
            // A rise or fall is a spike's only if no other cell of the pad changed with it: a
            // contact spreads over the rubber, so a pressing one raises its neighbours too, one
            // sliding from sensor to sensor lowers the one it leaves, and one rolling on the
            // pad moves cells at both its ends; a bus error touches one cell.
            let moving = cells
                .iter()
                .zip(prev)
                .filter(|&(&a, &b)| (a - b).abs() > 0.25 * cfg.spike_counts)
                .count();
            let isolated = moving <= 1;
            let clean = self.clean.tactile.arrays[k].cells_mut();
            let last_clean = self.prev.tactile.arrays[k].cells();
            for (j, c) in clean.iter_mut().enumerate() {
                let raw = *c;
                let held = self.held[k][j].take();
                if !raw.is_finite() {
                    *c = if self.have_prev { last_clean[j] } else { 0.0 };
                    continue;
                }
                if !self.have_prev {
                    continue;
                }
                if let Some(rise) = held {
                    // Held back last sample: an isolated rise that falls back alone is a spike.
                    if isolated && !rise.is_nan() && rise - raw > cfg.spike_counts {
                        if self.spikes.len() == self.spikes.capacity() {
                            self.spikes.remove(0);
                        }
                        self.spikes.push((t, k, j));
                        spiked = true;
                    }
                    continue;
                }
                if raw - last_clean[j] > cfg.spike_counts {
                    let quiet = self.steady[k][j] >= cfg.spike_quiet_samples;
                    self.held[k][j] = Some(if isolated && quiet { raw } else { f64::NAN });
                    if mask {
                        *c = last_clean[j];
                    }
                }
            }
            for ((q, &a), &b) in self.steady[k].iter_mut().zip(cells).zip(prev) {
                *q = if self.have_prev && (a - b).abs() > 0.25 * cfg.spike_counts {
                    0
                } else {
                    q.saturating_add(1)
                };
            }
        }
        if spiked {
            self.spikes.retain(|&(s, _, _)| t - s <= cfg.spike_window_s);
            if self.spikes.len() >= cfg.spike_events as usize
                && distinct_cells(&self.spikes, cfg.spike_cells as usize)
            {
                note(FaultClass::Spikes, FaultSite::Stream, &mut self.reported);
            }
        }
        self.stale = if identical && any_nonzero {
            self.stale + 1
        } else {
            0
        };
        if self.stale >= cfg.stale_samples {
            note(FaultClass::Stale, FaultSite::Stream, &mut self.reported);
        }
        // Motors.
        for f in fingers {
            let Some(&effort) = reading.actuators.effort.get(f.actuator) else {
                continue;
            };
            let pos = reading.actuators.position[f.actuator];
            let vel = reading.actuators.velocity[f.actuator];
            let demanded = match f.drive {
                Drive::Holding => (f.target - pos).abs() > cfg.power_gap_rad,
                Drive::Closing | Drive::Opening => vel.abs() < 0.02,
            };
            let n = &mut self.power[f.actuator];
            *n = if demanded && effort.abs() < cfg.power_effort_nm {
                *n + 1
            } else {
                0
            };
            if *n >= cfg.power_samples {
                note(
                    FaultClass::MotorPower,
                    FaultSite::Motor {
                        actuator: f.actuator,
                    },
                    &mut self.reported,
                );
            }
        }
        // Accelerometer.
        if let Some(imu) = reading.imu {
            let a = imu.linear_acceleration;
            if self.accel_seen > 0 {
                let same = a
                    .iter()
                    .zip(&self.accel_past[0])
                    .all(|(x, y)| x.to_bits() == y.to_bits());
                self.accel_same = if same { self.accel_same + 1 } else { 0 };
                if self.accel_same >= cfg.accel_stuck_samples {
                    note(
                        FaultClass::AccelStuck,
                        FaultSite::Accelerometer,
                        &mut self.reported,
                    );
                }
            }
            // The noise rule reads what the arm's planned motion leaves of the reading.
            let w = cfg.accel_noise_window as usize;
            match arm {
                Some(planned) => {
                    let r: [f64; 3] = std::array::from_fn(|i| a[i] - planned[i]);
                    let [p1, p2] = self.resid_past;
                    self.accel_d2[self.accel_next % w] = if self.accel_known >= 2 {
                        (0..3)
                            .map(|i| (r[i] - 2.0 * p1[i] + p2[i]).abs())
                            .fold(0.0, f64::max)
                    } else {
                        0.0
                    };
                    self.accel_ring[self.accel_next % w] = r;
                    self.accel_next += 1;
                    self.accel_known = self.accel_known.saturating_add(1);
                    self.resid_past = [r, p1];
                }
                None => self.accel_known = 0,
            }
            if arm.is_some() && self.accel_known as usize >= w + 2 {
                let mut d2 = self.accel_d2;
                let median = *d2[..w].select_nth_unstable_by(w / 2, f64::total_cmp).1;
                let start = self.accel_next % w;
                let unexplained = || {
                    (0..3)
                        .map(|axis| {
                            predictor_residual(
                                (0..w).map(|i| self.accel_ring[(start + i) % w][axis]),
                                w,
                            )
                        })
                        .fold(0.0, f64::max)
                };
                let slipping = t - self.last_slip <= cfg.accel_slip_s;
                if !slipping
                    && median > cfg.accel_noise_m_s2
                    && unexplained() > cfg.accel_residual_m_s2
                {
                    note(
                        FaultClass::AccelNoise,
                        FaultSite::Accelerometer,
                        &mut self.reported,
                    );
                }
            }
            self.accel_past[1] = self.accel_past[0];
            self.accel_past[0] = a;
            self.accel_seen = self.accel_seen.saturating_add(1);
        }
        // The raw reading is the reference of the next comparisons, except that masked cells
        // keep their clean value (a held-back spike is compared with where it came from).
        self.prev.copy_from(reading)?;
        for (p, c) in self
            .prev
            .tactile
            .arrays
            .iter_mut()
            .zip(&self.clean.tactile.arrays)
        {
            for (pv, &cv) in p.cells_mut().iter_mut().zip(c.cells()) {
                if !pv.is_finite() {
                    *pv = cv;
                }
            }
        }
        self.have_prev = true;
        Ok(found)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tactus_core::{ActuatorSpec, HandSpec, Imu, SensorScale, TactileLayout};

    const CELLS: usize = 14;
    const RATE: f64 = 20.0;
    /// The arm holding still.
    const STILL: Option<[f64; 3]> = Some([0.0; 3]);

    fn spec() -> HandSpec {
        HandSpec {
            name: "three_pads".into(),
            joints: vec![],
            actuators: (0..3)
                .map(|i| ActuatorSpec {
                    name: format!("m{i}"),
                    lower: 0.0,
                    upper: 3.0,
                    max_velocity: 1.0,
                    max_effort: 2.5,
                })
                .collect(),
            tactile: (0..3)
                .map(|i| TactileLayout {
                    name: format!("finger{}", i + 1),
                    width: 1,
                    length: CELLS,
                    pitch: [0.008, 0.008],
                    scale: SensorScale {
                        newtons_per_count: 0.02,
                        max_count: 255,
                    },
                })
                .collect(),
            has_imu: true,
            sensor_rate_hz: RATE,
        }
    }

    /// A grasp as the ReFlex reports it: each finger pressing two cells of its pad, every
    /// cell with a count of noise (rounded, not below zero), motors held 0.2 rad past contact
    /// with the load that takes, the accelerometer at rest with its 0.0116 m/s^2 noise in
    /// 0.01 m/s^2 steps. Deterministic (a fixed-seed generator).
    struct Stream {
        rng: u64,
        k: u64,
        reading: HandReading,
    }

    /// A uniform draw in (0, 1) from a 64-bit LCG (Knuth's MMIX constants).
    fn uniform(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    impl Stream {
        fn new(seed: u64) -> Self {
            Self {
                rng: seed,
                k: 0,
                reading: HandReading::for_spec(&spec()),
            }
        }

        fn next(&mut self) -> &mut HandReading {
            let normal = |rng: &mut u64| {
                // Box-Muller; enough for a test stream.
                let (u, v) = (uniform(rng), uniform(rng));
                (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
            };
            let t = self.k as f64 / RATE;
            self.k += 1;
            let r = &mut self.reading;
            r.time = t;
            for (i, a) in r.tactile.arrays.iter_mut().enumerate() {
                for (j, c) in a.cells_mut().iter_mut().enumerate() {
                    let load = if j == 3 + i || j == 4 + i { 120.0 } else { 0.0 };
                    *c = (load + normal(&mut self.rng)).round().clamp(0.0, 255.0);
                }
                r.actuators.position[i] = 1.0;
                r.actuators.velocity[i] = 0.0;
                r.actuators.effort[i] = 0.1 + 0.002 * normal(&mut self.rng);
            }
            let a = [0.0, 0.0, 9.81].map(|g: f64| {
                let v = g + 0.0116 * normal(&mut self.rng);
                (v / 0.01).round() * 0.01
            });
            r.imu = Some(Imu {
                linear_acceleration: a,
            });
            r
        }
    }

    fn holding() -> Vec<FingerDrive> {
        (0..3)
            .map(|i| FingerDrive {
                actuator: i,
                drive: Drive::Holding,
                target: 1.2,
                withdrawn: false,
            })
            .collect()
    }

    fn monitor_with(mask_spikes: bool) -> Monitor {
        let cfg = MonitorConfig {
            enabled: true,
            mask_spikes,
            ..MonitorConfig::default()
        };
        Monitor::new(
            cfg,
            &HandReading::for_spec(&spec()),
            vec![Some(0), Some(1), Some(2)],
            vec![255.0; 3],
        )
    }

    fn monitor() -> Monitor {
        monitor_with(false)
    }

    fn masking_monitor() -> Monitor {
        monitor_with(true)
    }

    /// How a test corrupts the `k`-th reading since its fault began.
    type Corrupt = Box<dyn FnMut(u64, &mut HandReading)>;

    /// Runs `samples` of the stream through a monitor, corrupting each reading from sample
    /// `from` on; returns the first detection and the sample it came in.
    fn run(
        samples: u64,
        from: u64,
        clock_lag: f64,
        corrupt: &mut dyn FnMut(u64, &mut HandReading),
    ) -> Option<(u64, Detection)> {
        let mut m = monitor();
        let mut s = Stream::new(7);
        let fingers = holding();
        let mut last = f64::NEG_INFINITY;
        for k in 0..samples {
            let r = s.next();
            let now = r.time + 0.01;
            if k >= from {
                corrupt(k - from, r);
            }
            let fresh = r.time > last;
            last = last.max(r.time);
            let lag = if k >= from { clock_lag } else { 0.0 };
            let found = m
                .screen(r, fresh, 1.0 / RATE, Some(now + lag), &fingers, STILL)
                .unwrap();
            if let Some(d) = found {
                return Some((k, d));
            }
        }
        None
    }

    /// A crushed object springing back against the pad of a finger that unloads: the cell
    /// saturates while the motor carries nothing, and that is no stuck sensor.
    #[test]
    fn a_pad_pressed_against_an_unloading_finger_is_no_stuck_cell() {
        let first = |withdrawn: bool| {
            let mut m = monitor();
            let mut s = Stream::new(7);
            let fingers: Vec<FingerDrive> = holding()
                .into_iter()
                .map(|f| FingerDrive { withdrawn, ..f })
                .collect();
            (0..50).find_map(|_| {
                let r = s.next();
                r.tactile.arrays[0].cells_mut()[0] = 255.0;
                r.actuators.effort[0] = 0.01;
                m.screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                    .unwrap()
            })
        };
        assert_eq!(first(true), None);
        assert_eq!(first(false).map(|d| d.class), Some(FaultClass::StuckMax));
    }

    /// An object pressed into a pad whose finger carries no load (a crushed cup wedged in the
    /// opened hand) saturates a sensor and loads the one beside it; a stuck sensor saturates
    /// alone.
    #[test]
    fn a_saturated_cell_beside_a_loaded_one_is_no_stuck_cell() {
        let first = |neighbour: f64| {
            let mut m = monitor();
            let mut s = Stream::new(8);
            let fingers = holding();
            (0..50).find_map(|_| {
                let r = s.next();
                let cells = r.tactile.arrays[0].cells_mut();
                cells[8] = 255.0;
                cells[9] = neighbour;
                r.actuators.effort[0] = 0.01;
                m.screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                    .unwrap()
                    .map(|d| d.class)
            })
        };
        assert_eq!(first(90.0), None);
        assert_eq!(first(1.0), Some(FaultClass::StuckMax));
    }

    /// In the opened hand a suspect cell is probed: its finger is moved off the open stop,
    /// and a stuck cell (the motor unloaded, the cell at full scale, its neighbours quiet)
    /// is reported once the probe ends; an object wedged against the pad loads the motor off
    /// the stop and is not. While the hand is still opening, neither is reported.
    #[test]
    fn a_suspect_cell_in_the_opened_hand_is_probed_before_it_is_reported() {
        let run = |wedged: bool, hand: HandState| {
            let mut m = monitor();
            let mut s = Stream::new(12);
            let fingers = holding();
            let mut probed = 0;
            let found = (0..60).find_map(|_| {
                m.set_hand(hand);
                let moved = m.probe().is_some_and(|(actuator, rad)| {
                    assert_eq!((actuator, rad), (0, 0.15));
                    true
                });
                probed += u32::from(moved);
                let r = s.next();
                r.tactile.arrays[0].cells_mut()[8] = 255.0;
                // At the stop the stop carries the load; off it, only a wedged object loads
                // the motor.
                r.actuators.effort[0] = if moved && wedged { 0.3 } else { 0.01 };
                m.screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                    .unwrap()
                    .map(|d| d.class)
            });
            (found, probed)
        };
        let (found, probed) = run(false, HandState::Open);
        assert_eq!(found, Some(FaultClass::StuckMax));
        assert_eq!(probed, 8, "reported once the probe has run");
        let (found, probed) = run(true, HandState::Open);
        assert_eq!(found, None, "a wedged object loads the probing finger");
        assert!(probed > 0 && probed < 8, "{probed}");
        assert_eq!(run(false, HandState::Opening), (None, 0));
        assert_eq!(
            run(false, HandState::Grasping).0,
            Some(FaultClass::StuckMax)
        );
    }

    /// A slip the controller detected explains the palm's shaking: the accelerometer-noise
    /// rule waits `accel_slip_s` after it, and finds the noise once the slips stop.
    #[test]
    fn a_detected_slip_explains_the_shaking_palm() {
        let mut m = monitor();
        let mut s = Stream::new(31);
        let mut state = 9u64;
        let fingers = holding();
        let found = (0..200u64).find_map(|k| {
            let r = s.next();
            if k < 60 {
                m.note_slip(r.time);
            }
            let imu = r.imu.as_mut().unwrap();
            for a in &mut imu.linear_acceleration {
                let (u, v) = (uniform(&mut state), uniform(&mut state));
                *a += 6.0 * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
            }
            m.screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                .unwrap()
                .map(|d| (k, d.class))
        });
        let (k, class) = found.expect("found once the slips stop");
        assert_eq!(class, FaultClass::AccelNoise);
        // The last slip at sample 59; the rule applies again 1 s (20 samples) later.
        assert!((59 + 20..59 + 30).contains(&k), "{k}");
    }

    /// The accelerometer's touch-down cue is believed after a quiet descent, not while the
    /// accelerometer shakes from sample to sample.
    #[test]
    fn a_touch_down_jolt_is_believed_only_after_a_quiet_palm() {
        let quiet_before = |noise_sd: f64| {
            let mut m = monitor();
            let mut s = Stream::new(41);
            let mut state = 3u64;
            let fingers = holding();
            (0..40u64)
                .map(|k| {
                    let r = s.next();
                    let imu = r.imu.as_mut().unwrap();
                    for a in &mut imu.linear_acceleration {
                        let (u, v) = (uniform(&mut state), uniform(&mut state));
                        let z = (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
                        *a += if k >= 20 { noise_sd * z } else { 0.0 };
                    }
                    // A touch-down's jolt at the last sample.
                    if k == 39 {
                        imu.linear_acceleration[2] += 15.0;
                    }
                    m.screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                        .unwrap();
                    m.accel_quiet_before()
                })
                .last()
                .unwrap_or(false)
        };
        assert!(quiet_before(0.0), "a jolt after a quiet descent");
        assert!(!quiet_before(6.0), "a jolt in a noisy stream");
    }

    #[test]
    fn the_predictor_explains_vibration_and_leaves_noise() {
        let n = 16;
        for w in [0.3, 1.7, 3.1] {
            let sine = (0..n).map(|i| 9.8 + 1.5 * (w * i as f64 + 0.4).sin());
            assert!(predictor_residual(sine, n) < 1e-6, "{w}");
        }
        let mut state = 11u64;
        // Gaussian, sd 6 (Box-Muller).
        let noise: Vec<f64> = (0..4000)
            .map(|_| {
                let (u, v) = (uniform(&mut state).max(1e-12), uniform(&mut state));
                6.0 * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
            })
            .collect();
        let mean = noise
            .chunks(n)
            .map(|c| predictor_residual(c.iter().copied(), n))
            .sum::<f64>()
            / (4000 / n) as f64;
        assert!((mean - 6.0).abs() < 1.0, "{mean}");
    }

    /// The palm shaking at the sample rate's half while a light object's fingers chatter
    /// (seen on a paper cup), and the jolts of fingers striking an object (seen on a crisps
    /// can), are not a noisy sensor.
    #[test]
    fn a_vibrating_palm_is_no_noisy_accelerometer() {
        let mut m = monitor();
        let mut s = Stream::new(9);
        let fingers = holding();
        for k in 0..200u64 {
            let r = s.next();
            let imu = r.imu.as_mut().unwrap();
            imu.linear_acceleration[0] += if k % 2 == 0 { 3.0 } else { -3.0 };
            if k % 16 == 0 {
                imu.linear_acceleration[2] += 8.0;
            }
            let d = m
                .screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                .unwrap();
            assert_eq!(d, None, "sample {k}");
        }
    }

    /// The arm's motion, as it plans it, explains what the accelerometer feels: a jerky carry
    /// (the planned acceleration jumping by 8 m/s^2 every few samples) is no noisy sensor when
    /// the plan is known, and would be without it; noise of sd 6 m/s^2 on top of the carry is
    /// found all the same; without a plan, a moving arm's accelerometer is not judged.
    #[test]
    fn the_planned_motion_of_the_arm_is_no_accelerometer_noise() {
        let first = |plan_known: bool, still: bool, noise_sd: f64| {
            let mut m = monitor();
            let mut s = Stream::new(21);
            let mut state = 5u64;
            let fingers = holding();
            (0..300u64).find_map(|k| {
                let planned = [
                    if (k / 3) % 2 == 0 { 8.0 } else { -8.0 },
                    if (k / 5) % 2 == 0 { 4.0 } else { -4.0 },
                    4.0 * (0.9 * k as f64).sin(),
                ];
                let r = s.next();
                let imu = r.imu.as_mut().unwrap();
                for (a, p) in imu.linear_acceleration.iter_mut().zip(planned) {
                    let (u, v) = (uniform(&mut state), uniform(&mut state));
                    let z = (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
                    *a += p + noise_sd * z;
                }
                let arm = if still {
                    STILL
                } else {
                    plan_known.then_some(planned)
                };
                m.screen(r, true, 1.0 / RATE, None, &fingers, arm)
                    .unwrap()
                    .map(|d| d.class)
            })
        };
        assert_eq!(first(true, false, 0.0), None, "the plan explains the carry");
        assert_eq!(
            first(false, true, 0.0),
            Some(FaultClass::AccelNoise),
            "taken for a still arm, the carry looks like noise"
        );
        assert_eq!(first(true, false, 6.0), Some(FaultClass::AccelNoise));
        assert_eq!(first(false, false, 6.0), None, "no plan, no judgement");
    }

    #[test]
    fn a_healthy_noisy_grasp_raises_no_fault() {
        assert_eq!(run(2000, u64::MAX, 0.0, &mut |_, _| {}), None);
    }

    /// Each fault is named, at the place it is, within the cycles the module's table states.
    #[test]
    fn every_fault_class_is_detected_within_its_stated_cycles() {
        let cfg = MonitorConfig::default();
        let from = 40;
        let mut frozen: Option<HandReading> = None;
        let mut accel: Option<[f64; 3]> = None;
        let mut state = 0u64;
        let cases: Vec<(FaultClass, u32, f64, Corrupt)> = vec![
            (
                FaultClass::StuckMax,
                cfg.stuck_samples,
                0.0,
                Box::new(|_, r| {
                    r.tactile.arrays[0].cells_mut()[12] = 255.0;
                    r.actuators.effort[0] = 0.01;
                }),
            ),
            (
                // The pad pressed the object: found sooner.
                FaultClass::Dead,
                cfg.dead_loaded_samples,
                0.0,
                Box::new(|_, r| r.tactile.arrays[1].cells_mut().fill(0.0)),
            ),
            (
                FaultClass::MotorPower,
                cfg.power_samples,
                0.0,
                Box::new(|_, r| r.actuators.effort[2] = 0.0),
            ),
            (
                FaultClass::Nan,
                1,
                0.0,
                Box::new(|_, r| r.tactile.arrays[2].cells_mut()[5] = f64::NAN),
            ),
            (
                FaultClass::Delay,
                cfg.delay_samples,
                0.3,
                Box::new(|_, _| {}),
            ),
            (
                FaultClass::Drift,
                30,
                0.0,
                Box::new(|k, r| {
                    for c in r.tactile.arrays[0].cells_mut() {
                        *c = (*c + 2.0 * k as f64).min(255.0);
                    }
                }),
            ),
            (
                FaultClass::Stale,
                cfg.stale_samples,
                0.0,
                Box::new(move |_, r| {
                    let f = frozen.get_or_insert_with(|| r.clone());
                    for (a, b) in r.tactile.arrays.iter_mut().zip(&f.tactile.arrays) {
                        a.cells_mut().copy_from_slice(b.cells());
                    }
                }),
            ),
            (
                FaultClass::AccelStuck,
                cfg.accel_stuck_samples,
                0.0,
                Box::new(move |_, r| {
                    let a = accel.get_or_insert(r.imu.unwrap().linear_acceleration);
                    r.imu.as_mut().unwrap().linear_acceleration = *a;
                }),
            ),
            (
                FaultClass::AccelNoise,
                cfg.accel_noise_window,
                0.0,
                Box::new(move |_, r| {
                    // +-8 m/s^2 on every axis, pseudo-randomly (white, sd 8).
                    let s = if uniform(&mut state) < 0.5 { 8.0 } else { -8.0 };
                    let imu = r.imu.as_mut().unwrap();
                    for a in &mut imu.linear_acceleration {
                        *a += s;
                    }
                }),
            ),
        ];
        for (class, cycles, lag, mut corrupt) in cases {
            let (k, d) = run(from + 200, from, lag, &mut *corrupt)
                .unwrap_or_else(|| panic!("{class:?} was not detected"));
            assert_eq!(d.class, class, "{d:?}");
            assert!(k >= from, "{class:?} detected before it began");
            assert!(
                k - from < u64::from(cycles) + 1,
                "{class:?} took {} cycles, more than {cycles}",
                k - from + 1
            );
        }
    }

    #[test]
    fn lost_samples_and_spikes_are_masked_and_reported_as_such() {
        // Every other sample lost: the time stamps jump two periods.
        let mut m = monitor();
        let mut s = Stream::new(3);
        let fingers = holding();
        let mut found = None;
        for k in 0..200u64 {
            let r = s.next();
            if k > 40 && k % 2 == 1 {
                continue;
            }
            if let Some(d) = m
                .screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                .unwrap()
            {
                found = Some((k, d));
                break;
            }
        }
        let (k, d) = found.expect("lost samples detected");
        assert_eq!(d.class, FaultClass::Dropped);
        assert!(k < 40 + 2 * 20, "{k}");
        assert!(!d.class.critical());

        // A spike to full scale on one of three quiet cells every other sample: reported once
        // there are enough of them, and (masking on) held back, never passed to the controller.
        let cells = [12, 3, 7];
        let mut m = masking_monitor();
        let mut s = Stream::new(4);
        let mut reported = None;
        for k in 0..100u64 {
            let r = s.next();
            let spiking = k >= 20 && k % 2 == 0;
            if spiking {
                r.tactile.arrays[1].cells_mut()[cells[(k / 2 % 3) as usize]] = 255.0;
            }
            let d = m
                .screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                .unwrap();
            assert!(
                cells
                    .iter()
                    .all(|&c| m.clean().tactile.arrays[1].cells()[c] < 50.0),
                "a spike reached the controller at sample {k}"
            );
            if let Some(d) = d {
                reported = Some((k, d));
                break;
            }
        }
        let (k, d) = reported.expect("spikes reported");
        assert_eq!(d.class, FaultClass::Spikes);
        assert!(k <= 20 + 2 * u64::from(MonitorConfig::default().spike_events) + 1);
    }

    /// With masking off, spikes reach the controller until the rule reports them, and never
    /// after.
    #[test]
    fn reported_spikes_are_masked_from_then_on() {
        let cells = [12, 3, 7];
        let mut m = monitor();
        let mut s = Stream::new(4);
        let fingers = holding();
        let (mut passed_before, mut reported_at) = (false, None);
        for k in 0..200u64 {
            let r = s.next();
            if k >= 20 && k % 2 == 0 {
                r.tactile.arrays[1].cells_mut()[cells[(k / 2 % 3) as usize]] = 255.0;
            }
            let d = m
                .screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                .unwrap();
            let through = cells
                .iter()
                .any(|&c| m.clean().tactile.arrays[1].cells()[c] > 50.0);
            match reported_at {
                None => passed_before |= through,
                Some(_) => assert!(!through, "a spike reached the controller at sample {k}"),
            }
            if d.is_some_and(|d| d.class == FaultClass::Spikes) {
                reported_at = Some(k);
            }
        }
        assert!(passed_before && reported_at.is_some());
    }

    /// A contact on the edge of the pad's end sensor makes that sensor flicker between zero
    /// and full scale: as many rise-and-falls as spikes, but all on one cell; one rolling
    /// from sensor to sensor moves two at once; three such sensors flicker again and again.
    #[test]
    fn one_cell_flickering_is_no_spike_fault() {
        let mut m = monitor();
        let mut s = Stream::new(4);
        let fingers = holding();
        for k in 0..200u64 {
            let r = s.next();
            if k >= 20 && k % 2 == 0 {
                r.tactile.arrays[0].cells_mut()[0] = 255.0;
            }
            let d = m
                .screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                .unwrap();
            assert_eq!(d, None, "sample {k}");
        }
        // A contact rolling over six sensors in turn: each rises as the last one falls.
        let mut m = monitor();
        for k in 0..200u64 {
            let r = s.next();
            if k >= 20 {
                r.tactile.arrays[1].cells_mut()[[0, 3, 6, 9, 11, 13][(k % 6) as usize]] = 255.0;
            }
            let d = m
                .screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                .unwrap();
            assert_eq!(d, None, "rolling, sample {k}");
        }
        // An object at every finger's base: each pad's first sensor flickers, in turn.
        let mut m = monitor();
        for k in 0..200u64 {
            let r = s.next();
            for pad in 0..3 {
                if k >= 20 && (k + pad) % 3 == 0 {
                    r.tactile.arrays[pad as usize].cells_mut()[0] = 255.0;
                }
            }
            let d = m
                .screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                .unwrap();
            assert_eq!(d, None, "three bases, sample {k}");
        }
    }

    #[test]
    fn a_real_rise_is_held_back_one_sample_only_and_nan_never_passes() {
        let mut m = masking_monitor();
        let mut s = Stream::new(5);
        let fingers = holding();
        for k in 0..30u64 {
            let r = s.next();
            if k >= 10 {
                r.tactile.arrays[0].cells_mut()[0] = 230.0;
            }
            if k == 15 {
                r.tactile.arrays[0].cells_mut()[1] = f64::NAN;
            }
            m.screen(r, true, 1.0 / RATE, None, &fingers, STILL)
                .unwrap();
            let clean = m.clean().tactile.arrays[0].cells();
            assert!(clean.iter().all(|c| c.is_finite()));
            if k == 10 {
                assert!(clean[0] < 10.0, "held back at its first sample");
            }
            if k >= 11 {
                assert_eq!(clean[0], 230.0, "passed from its second sample");
            }
        }
    }

    #[test]
    fn bad_thresholds_are_refused_by_name() {
        for cfg in [
            MonitorConfig {
                dead_samples: 0,
                ..MonitorConfig::default()
            },
            MonitorConfig {
                drop_fraction: 1.5,
                ..MonitorConfig::default()
            },
            MonitorConfig {
                accel_noise_window: 99,
                ..MonitorConfig::default()
            },
            MonitorConfig {
                max_age_s: f64::NAN,
                ..MonitorConfig::default()
            },
        ] {
            let e = cfg.validate().unwrap_err().to_string();
            assert!(e.contains("monitor."), "{e}");
        }
    }
}
