//! Paper 003's tactile pick-and-place controller for ReFlex TakkTile hands (chapter 2).
//!
//! The controller is a pure, allocation-free state machine: [`Controller::step`] takes one
//! [`HandReading`], fills one [`HandCommand`] and returns the [`Event`]s of that sample. It does
//! no I/O and keeps no clock of its own (time is the reading's), so the same code runs in a
//! simulation's lockstep loop, in the fixed-rate [`crate::runner`], and on a replayed recording.
//!
//! Phases (section 2.4, Fig. 2.3): Close (fingers at `v_close`, each stops at contact), Load
//! (`F_des = max` of a 5 s history, windowed proportional law), Lift & Hold (`t_settle`, then
//! the law with slip detection, `F_des *= K_slip` on slip), Replace (on command; placement on a
//! slip or `|a~| > eps_a`), Unload (`F_des` ramps to 0 over `t_unload`), Open (`v_open` to rest).
//!
//! Where the thesis is silent Tactus decides, and says so here:
//! - Only fingers that made contact in Close ("engaged") are controlled afterwards; a finger
//!   that closed on nothing holds still (the law would otherwise squeeze it forever).
//! - Close ends when every finger has stopped; if none touched, the controller opens.
//! - `F_des` is set once, on entering Load (re-evaluating the history maximum while squeezing
//!   would ratchet it up); Load ends on the first sample with every engaged finger inside the
//!   window ([`config::Variant::stable_samples`] makes that a dwell).
//! - `u_i` is added to the finger's last *commanded* angle, never to its measured one.
//!   Section 2.4 says "the system commands each finger angle change by the respective u
//!   component": the change is one of the command, and the thesis's hand holds its grip
//!   through a compliant position servo, whose force comes from the gap between the commanded
//!   and the measured angle. Re-basing the command on the measured angle would close that gap
//!   every cycle and let the grip fall to nothing while the error sits inside the window
//!   (`u = 0`); accumulating on the command keeps the squeeze inside the window, as integral
//!   action would. For the same reason Close keeps the angle its velocity command has reached
//!   (`v_close` integrated over the samples) and "stops" the finger there on contact, so the
//!   contact force found in Close is still applied when Load starts.
//! - The commanded angle is clamped to the motor's range, so a stalled finger does not wind
//!   up; `F_des` is capped at the sensors' full scale.
//! - A regulated grip ([`GripLaw::Regulated`]) reads each finger's summed pressure (the
//!   largest sum of its last few samples) instead of its largest cell, starts from an
//!   absolute target, ends Load after [`Regulation::load_s`] whether or not every finger is in
//!   its band, and moves the command by a bounded integral step.
//! - A reading whose time is not newer than the last one is not a new sample: the filters do
//!   not advance and the previous command is repeated, so a loop faster than the hand's sensor
//!   rate does not integrate one observation twice.
pub mod config;
pub mod event;
mod history;
pub mod law;
pub mod monitor;
mod signals;

use tactus_core::{CommandMode, CoreError, HandCommand, HandReading, HandSpec};

pub use config::{
    ControllerConfig, FingerBinding, GripLaw, HandBinding, LoadCoupling, PlacementDetector,
    Regulation, Sensing, SlipResponse, Table21, TorqueLimit, Variant,
};
pub use event::{Cause, Command, Event, EventKind, Phase, PlacementCue};
pub use law::SlipCheck;
pub use monitor::{FaultClass, FaultSite, MonitorConfig, SafeResponse};
pub use signals::Signals;

use crate::error::GraspError;
use history::MaxHistory;
use monitor::{Detection, FingerDrive, HandState, Monitor};
use signals::Layout;

/// Paper 003's loop rate (Hz): the rate at which `K_F` was tuned.
pub const PAPER_RATE_HZ: f64 = 20.0;

/// The largest `F_des` a finger's grip law can ask for: the sensors' full scale for a grip on
/// the largest cell, the regulated grip's own ceiling for one on the summed cells.
fn full_scale(grip: &GripLaw, finger: &signals::FingerLayout) -> f64 {
    match grip {
        GripLaw::Regulated(r) => r.ceiling,
        GripLaw::Paper | GripLaw::LoadCoupled(_) | GripLaw::TorqueLimited(_) => finger.max_count,
    }
}

/// How a finger's motor is being driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Drive {
    /// Velocity `v_close` (Close).
    Closing,
    /// Position: the finger's target angle.
    Holding,
    /// Velocity `v_open` (Open).
    Opening,
}

#[derive(Debug, Clone, Copy)]
struct FingerState {
    drive: Drive,
    engaged: bool,
    target: f64,
    f_des: f64,
    f_des_at_unload: f64,
    u: f64,
    /// Load-coupled grip: the grip the probe secured (before the accelerometer's share) ...
    f_secured: f64,
    /// ... and the finger's centre of pressure (cell index) and summed pressure (counts) at the
    /// last sample, if it had one.
    cop: Option<(f64, f64)>,
    /// Regulated grip: the finger's summed pressure on its last samples (a ring, newest at
    /// `sums_at`).
    sums: [f64; Regulation::MAX_HOLD],
    sums_at: usize,
    /// The finger motor's position at the last sample (rad, the reading's), and at the one
    /// before.
    position: f64,
    last_position: f64,
    /// Torque-limited grip: the motor's position and the largest cell at contact.
    contact_position: f64,
    contact_obs: f64,
    /// `F_obs` of the finger's last samples (a ring, newest at `peaks_at`), for
    /// [`Variant::law_hold_samples`].
    peaks: [f64; Regulation::MAX_HOLD],
    peaks_at: usize,
}

impl FingerState {
    /// The largest summed pressure of the last `hold` samples.
    fn held_sum(&self, hold: usize) -> f64 {
        self.sums[..hold].iter().copied().fold(0.0, f64::max)
    }

    const REST: Self = Self {
        drive: Drive::Closing,
        engaged: false,
        target: 0.0,
        f_des: 0.0,
        f_des_at_unload: 0.0,
        u: 0.0,
        f_secured: 0.0,
        cop: None,
        sums: [0.0; Regulation::MAX_HOLD],
        sums_at: 0,
        position: 0.0,
        last_position: 0.0,
        contact_position: 0.0,
        contact_obs: 0.0,
        peaks: [0.0; Regulation::MAX_HOLD],
        peaks_at: 0,
    };
}

/// The controller of paper 003, bound to one hand.
#[derive(Debug, Clone)]
pub struct Controller {
    cfg: ControllerConfig,
    layout: Layout,
    signals: Signals,
    fingers: Vec<FingerState>,
    engaged: Vec<bool>,
    others: Vec<(usize, f64)>,
    history: MaxHistory,
    phase: Phase,
    phase_start: f64,
    started: bool,
    last_time: f64,
    settled: bool,
    stable_count: u32,
    released: bool,
    pending_replace: bool,
    pending_open: bool,
    ignored: Option<Command>,
    last_slip_response: f64,
    last_slip: SlipCheck,
    /// Load-coupled grip: secured by the probe, and samples since its last slip.
    grip_secured: bool,
    quiet: u32,
    /// Hand time of the Settled event (the probe's start).
    settled_at: f64,
    /// Torque-limited grip: the limit the fingers hold at (N m, before the opposing finger's
    /// share), the one the probe secured, and the crush guard's cap on both.
    limit: f64,
    limit_secured: f64,
    limit_cap: f64,
    gain_scale: f64,
    events: Vec<Event>,
    dropped_events: u64,
    samples: u64,
    stale: u64,
    fresh: bool,
    /// The fault monitor (when configured), the host clock it is given for the next reading,
    /// the drives it checks the motors against, ...
    monitor: Option<Monitor>,
    clock: Option<f64>,
    /// The clock of the cycle the monitor last screened, kept for [`Controller::clock`].
    cycle_clock: Option<f64>,
    /// The arm's planned acceleration of the palm for the next reading, if the arm said.
    arm: Option<[f64; 3]>,
    /// The arm's wrist force at this reading, if the arm said, and in Replace the sum and
    /// count of its approach-axis component over the placement detector's blanking (the
    /// baseline [`Variant::arm_touchdown_n`] measures a change from).
    arm_force: Option<[f64; 3]>,
    arm_force_base: (f64, u32),
    drives: Vec<FingerDrive>,
    /// ... the grip held as commanded after a fault (the law stopped), and the first fault.
    frozen: bool,
    fault: Option<(FaultClass, SafeResponse)>,
    /// Hand time of the last slip event (the monitor takes it to explain the palm's shaking).
    slip_seen_at: f64,
    /// The monitor believes the accelerometer's touch-down cue at this sample.
    accel_trusted: bool,
}

impl Controller {
    /// Builds a controller for the hand described by `spec`. The configuration is validated,
    /// the fingers are bound to the hand's motors and pads by name, and every buffer the
    /// controller will use is allocated here.
    ///
    /// The filters assume samples at `sensing.sample_rate_hz`, which must match the hand's
    /// sensor rate (within 5 %): filtering 20 Hz data as if it were 100 Hz shifts every cutoff.
    pub fn new(cfg: ControllerConfig, spec: &HandSpec) -> Result<Self, GraspError> {
        cfg.validate()?;
        let fs = cfg.sensing.sample_rate_hz;
        let hand_fs = spec.sensor_rate_hz;
        if !(hand_fs.is_finite() && hand_fs > 0.0) || ((fs - hand_fs) / hand_fs).abs() > 0.05 {
            return Err(GraspError::Config {
                name: "sensing.sample_rate_hz".into(),
                value: fs.to_string(),
                reason: format!(
                    "hand {} delivers samples at {hand_fs} Hz; the filters must be designed \
                     for the rate the samples arrive at",
                    spec.name
                ),
            });
        }
        let layout = Layout::bind(&cfg, spec)?;
        let signals = Signals::new(&cfg, &layout)?;
        let nf = layout.fingers.len();
        let history_len = (cfg.sensing.history_s * fs).round().max(1.0) as usize;
        let gain_scale = if cfg.variant.rate_normalised_gain {
            PAPER_RATE_HZ / fs
        } else {
            1.0
        };
        let others = layout.others.iter().map(|&i| (i, 0.0)).collect();
        let monitor = cfg.monitor.enabled.then(|| {
            let max_count = spec
                .tactile
                .iter()
                .map(|t| f64::from(t.scale.max_count))
                .collect();
            Monitor::new(
                cfg.monitor,
                &HandReading::for_spec(spec),
                layout.pad_motors(),
                max_count,
            )
        });
        let drives = layout
            .fingers
            .iter()
            .map(|l| FingerDrive {
                actuator: l.actuator,
                drive: Drive::Closing,
                target: 0.0,
                withdrawn: false,
            })
            .collect();
        Ok(Self {
            monitor,
            clock: None,
            cycle_clock: None,
            arm: None,
            arm_force: None,
            arm_force_base: (0.0, 0),
            drives,
            frozen: false,
            fault: None,
            slip_seen_at: f64::NEG_INFINITY,
            accel_trusted: true,
            fingers: vec![FingerState::REST; nf],
            engaged: vec![false; nf],
            others,
            history: MaxHistory::new(history_len),
            phase: Phase::Close,
            phase_start: 0.0,
            started: false,
            last_time: f64::NEG_INFINITY,
            settled: false,
            stable_count: 0,
            released: false,
            pending_replace: false,
            pending_open: false,
            ignored: None,
            last_slip_response: f64::NEG_INFINITY,
            last_slip: SlipCheck::default(),
            grip_secured: false,
            quiet: 0,
            settled_at: 0.0,
            limit: 0.0,
            limit_secured: 0.0,
            limit_cap: f64::INFINITY,
            gain_scale,
            events: Vec::with_capacity(2 * nf + 8),
            dropped_events: 0,
            samples: 0,
            stale: 0,
            fresh: false,
            cfg,
            layout,
            signals,
        })
    }

    /// Returns the controller to its state before the first sample (a new grasp), keeping its
    /// configuration and buffers.
    pub fn reset(&mut self) {
        self.fingers.fill(FingerState::REST);
        self.engaged.fill(false);
        self.signals.reset();
        self.history.clear();
        self.phase = Phase::Close;
        self.started = false;
        self.last_time = f64::NEG_INFINITY;
        self.settled = false;
        self.stable_count = 0;
        self.released = false;
        self.pending_replace = false;
        self.pending_open = false;
        self.ignored = None;
        self.last_slip_response = f64::NEG_INFINITY;
        self.last_slip = SlipCheck::default();
        self.grip_secured = false;
        self.quiet = 0;
        self.limit = 0.0;
        self.limit_secured = 0.0;
        self.limit_cap = f64::INFINITY;
        self.events.clear();
        self.fresh = false;
        if let Some(m) = self.monitor.as_mut() {
            m.reset();
        }
        self.clock = None;
        self.cycle_clock = None;
        self.arm = None;
        self.arm_force = None;
        self.arm_force_base = (0.0, 0);
        self.frozen = false;
        self.fault = None;
        self.slip_seen_at = f64::NEG_INFINITY;
        self.accel_trusted = true;
    }

    /// The host's clock (s, on the readings' time origin) at which the next reading is used:
    /// the fault monitor compares the reading's age with it. The runner passes what the hand's
    /// [`tactus_core::Hand::clock`] says; without it a late reading goes unnoticed.
    pub fn set_clock(&mut self, now: f64) {
        self.clock = now.is_finite().then_some(now);
    }

    /// The arm's planned acceleration of the palm (m/s^2, in the accelerometer's frame, without
    /// gravity) at the next reading: a robot's arm controller knows the path it commands. The
    /// fault monitor compares the accelerometer with it; without it, the monitor listens for
    /// accelerometer noise only in Close, while the arm holds still.
    pub fn set_arm_acceleration(&mut self, a: [f64; 3]) {
        self.arm = a.iter().all(|v| v.is_finite()).then_some(a);
    }

    /// The force the arm applies to the wrist at this reading (N, in the palm's frame: +z is
    /// the approach axis), as an arm in Cartesian impedance control knows it: the force its law
    /// commands from its own joint encoders. Only [`Variant::arm_touchdown_n`] reads it; a
    /// non-finite force is taken as none.
    pub fn set_arm_force(&mut self, f: [f64; 3]) {
        self.arm_force = f.iter().all(|v| v.is_finite()).then_some(f);
    }

    /// Sends a command from outside the loop. Returns whether it was accepted; a refused one
    /// is reported as [`EventKind::CommandIgnored`] at the next sample.
    pub fn command(&mut self, command: Command) -> bool {
        let accepted = match command {
            Command::Replace => {
                !self.frozen && matches!(self.phase, Phase::Close | Phase::Load | Phase::LiftHold)
            }
            Command::Open => !matches!(self.phase, Phase::Open | Phase::Done),
        };
        match (accepted, command) {
            (true, Command::Replace) => self.pending_replace = true,
            (true, Command::Open) => self.pending_open = true,
            (false, c) => self.ignored = Some(c),
        }
        accepted
    }

    /// Processes one reading and fills `command` for every motor of the hand. Returns the
    /// events of this sample. Never allocates.
    pub fn step(
        &mut self,
        reading: &HandReading,
        command: &mut HandCommand,
    ) -> Result<&[Event], GraspError> {
        self.events.clear();
        self.check(reading, command)?;
        match self.monitor.take() {
            Some(mut m) => {
                let r = self.screened_step(&mut m, reading, command);
                self.monitor = Some(m);
                r?;
            }
            None => self.step_unscreened(reading, command)?,
        }
        Ok(&self.events)
    }

    /// The fault monitor screens the reading, the controller responds to a fault it found
    /// (before acting on the sample, unless it is the first), then steps on the masked reading.
    fn screened_step(
        &mut self,
        m: &mut Monitor,
        reading: &HandReading,
        command: &mut HandCommand,
    ) -> Result<(), GraspError> {
        let fresh = !self.started || reading.time > self.last_time;
        let unloading = self.phase == Phase::Unload;
        for (d, f) in self.drives.iter_mut().zip(&self.fingers) {
            d.drive = f.drive;
            d.target = f.target;
            d.withdrawn = unloading;
        }
        let period = 1.0 / self.cfg.sensing.sample_rate_hz;
        // The arm's planned acceleration, when it said; the arm holds still while the hand
        // closes and loads, so there it is known to be none even unsaid. Once the object is
        // set down the hand lets go and the object knocks the palm as nothing the arm
        // planned (tens of m/s^2 as a can settles on the platform): accelerometer noise is
        // judged only while the hand holds the object, which is also the only time it
        // matters.
        let still = matches!(self.phase, Phase::Close | Phase::Load).then_some([0.0; 3]);
        let holding = matches!(
            self.phase,
            Phase::Close | Phase::Load | Phase::LiftHold | Phase::Replace
        );
        let arm = self.arm.take().or(still).filter(|_| holding);
        m.set_hand(match self.phase {
            Phase::Close | Phase::Load => HandState::Grasping,
            Phase::Done => HandState::Open,
            _ => HandState::Opening,
        });
        m.note_slip(self.slip_seen_at);
        let clock = self.clock.take();
        self.cycle_clock = clock;
        let found = m.screen(reading, fresh, period, clock, &self.drives, arm)?;
        self.accel_trusted = m.accel_quiet_before();
        let first = !self.started;
        if let Some(d) = found.filter(|_| !first) {
            self.on_fault(reading.time, d);
        }
        self.step_unscreened(m.clean(), command)?;
        if let Some(d) = found.filter(|_| first) {
            self.on_fault(reading.time, d);
            self.write_command(command);
        }
        if self.phase == Phase::Done {
            // At rest with the hand open every finger holds its open stop, but for the one
            // the monitor moves off it to probe a suspect stuck cell.
            let probe = m.probe();
            for (f, l) in self.fingers.iter_mut().zip(&self.layout.fingers) {
                f.drive = Drive::Holding;
                f.target = l.lower + probe.filter(|p| p.0 == l.actuator).map_or(0.0, |p| p.1);
            }
            self.write_command(command);
        }
        Ok(())
    }

    /// The safe state that fits the phase (see [`SafeResponse`]).
    fn on_fault(&mut self, t: f64, d: Detection) {
        let response = if !d.class.critical() {
            SafeResponse::Masked
        } else {
            match self.phase {
                Phase::Close | Phase::Load => SafeResponse::Open,
                Phase::LiftHold
                    if self.cfg.monitor.set_down_lost_finger
                        && matches!(d.class, FaultClass::MotorPower | FaultClass::Dead) =>
                {
                    SafeResponse::SetDown
                }
                Phase::LiftHold => SafeResponse::HoldStopArm,
                Phase::Replace => SafeResponse::SetDown,
                Phase::Unload | Phase::Open | Phase::Done => SafeResponse::Continue,
            }
        };
        self.push(
            t,
            EventKind::FaultDetected {
                class: d.class,
                site: d.site,
                phase: self.phase,
                response,
            },
        );
        self.fault.get_or_insert((d.class, response));
        let grasping = matches!(self.phase, Phase::Close | Phase::Load);
        if d.class == FaultClass::Spikes && grasping && self.cfg.monitor.recheck_contacts_on_spikes
        {
            if self.phase == Phase::Load {
                self.transition(t, Phase::Close, Cause::Fault);
            }
            self.history.clear();
            self.signals.reset_pressures();
            for (f, e) in self.fingers.iter_mut().zip(self.engaged.iter_mut()) {
                if f.engaged {
                    f.engaged = false;
                    *e = false;
                    f.drive = Drive::Closing;
                    f.target = f.position;
                }
            }
        }
        match response {
            SafeResponse::Open => self.transition(t, Phase::Open, Cause::Fault),
            SafeResponse::HoldStopArm | SafeResponse::SetDown => {
                self.frozen = true;
                for f in &mut self.fingers {
                    f.u = 0.0;
                    f.drive = Drive::Holding;
                }
            }
            SafeResponse::Continue | SafeResponse::Masked => {}
        }
    }

    fn step_unscreened(
        &mut self,
        reading: &HandReading,
        command: &mut HandCommand,
    ) -> Result<(), GraspError> {
        let t = reading.time;
        if !self.started {
            self.start(reading)?;
        } else if t <= self.last_time {
            self.stale += 1;
            self.fresh = false;
            self.write_command(command);
            return Ok(());
        }
        if self.cfg.variant.hold_lost_samples && self.last_time.is_finite() {
            let period = 1.0 / self.cfg.sensing.sample_rate_hz;
            let lost = ((t - self.last_time) / period).round() as i64 - 1;
            // At most a second of lost samples is held; a longer gap is not a stream.
            for _ in 0..lost.clamp(0, self.cfg.sensing.sample_rate_hz.ceil() as i64) {
                self.signals.hold()?;
                self.history.push(self.signals.max_lowpass());
            }
        }
        self.signals.update(&self.layout, reading)?;
        self.history.push(self.signals.max_lowpass());
        let hold = self.cfg.variant.law_hold_samples;
        if hold > 1 {
            for (f, &obs) in self.fingers.iter_mut().zip(self.signals.f_obs()) {
                f.peaks_at = (f.peaks_at + 1) % hold;
                f.peaks[f.peaks_at] = obs;
            }
        }
        if let GripLaw::Regulated(r) = self.cfg.variant.grip {
            for (f, &sum) in self.fingers.iter_mut().zip(self.signals.f_sum()) {
                f.sums_at = (f.sums_at + 1) % r.hold_samples;
                f.sums[f.sums_at] = sum;
            }
        }
        self.samples += 1;
        self.fresh = true;
        if let Some(c) = self.ignored.take() {
            self.push(
                t,
                EventKind::CommandIgnored {
                    command: c,
                    phase: self.phase,
                },
            );
        }
        for (f, l) in self.fingers.iter_mut().zip(&self.layout.fingers) {
            f.u = 0.0;
            f.last_position = f.position;
            f.position = reading.actuators.position[l.actuator];
        }
        if self.pending_open {
            self.pending_open = false;
            if !matches!(self.phase, Phase::Open | Phase::Done) {
                self.transition(t, Phase::Open, Cause::OpenCommanded);
            }
        }
        match self.phase {
            // After a fault in Lift & Hold or Replace the fingers hold their targets.
            Phase::LiftHold | Phase::Replace if self.frozen => {}
            Phase::Close => self.close(t, reading),
            Phase::Load => self.load(t),
            Phase::LiftHold => self.lift_hold(t),
            Phase::Replace => self.replace(t),
            Phase::Unload => self.unload(t),
            Phase::Open => self.open(t, reading),
            Phase::Done => {}
        }
        self.last_time = t;
        self.write_command(command);
        Ok(())
    }

    fn check(&self, reading: &HandReading, command: &HandCommand) -> Result<(), GraspError> {
        let n = self.layout.actuators;
        let dim = |what: &str, got: usize| {
            GraspError::Core(CoreError::Dimension {
                what: what.to_string(),
                expected: n,
                got,
            })
        };
        if reading.actuators.position.len() != n {
            return Err(dim(
                "motor positions in the reading",
                reading.actuators.position.len(),
            ));
        }
        if command.mode.len() != n || command.value.len() != n {
            return Err(dim(
                "motors in the command",
                command.value.len().min(command.mode.len()),
            ));
        }
        if !reading.time.is_finite() {
            return Err(CoreError::NonFinite {
                what: "reading time".into(),
                index: 0,
                value: reading.time,
            }
            .into());
        }
        for f in &self.layout.fingers {
            let p = reading.actuators.position[f.actuator];
            if !p.is_finite() {
                return Err(CoreError::NonFinite {
                    what: "motor position in the reading".into(),
                    index: f.actuator,
                    value: p,
                }
                .into());
            }
        }
        Ok(())
    }

    fn start(&mut self, reading: &HandReading) -> Result<(), GraspError> {
        self.signals.prime(&self.layout, reading)?;
        let pos = &reading.actuators.position;
        for (f, l) in self.fingers.iter_mut().zip(&self.layout.fingers) {
            f.target = pos[l.actuator];
            f.drive = Drive::Closing;
        }
        for (i, hold) in &mut self.others {
            let p = pos[*i];
            *hold = if p.is_finite() { p } else { 0.0 };
        }
        self.started = true;
        self.phase = Phase::Close;
        self.phase_start = reading.time;
        self.push(reading.time, EventKind::Started);
        Ok(())
    }

    fn push(&mut self, time: f64, kind: EventKind) {
        if matches!(kind, EventKind::Slip { .. }) {
            self.slip_seen_at = time;
        }
        if self.events.len() < self.events.capacity() {
            self.events.push(Event { time, kind });
        } else {
            self.dropped_events += 1;
        }
    }

    fn transition(&mut self, t: f64, to: Phase, cause: Cause) {
        let from = self.phase;
        self.push(t, EventKind::Transition { from, to, cause });
        self.phase = to;
        self.phase_start = t;
        self.stable_count = 0;
        self.settled = false;
        match to {
            Phase::Replace => self.arm_force_base = (0.0, 0),
            Phase::Unload => {
                for f in &mut self.fingers {
                    f.f_des_at_unload = f.f_des;
                }
            }
            Phase::Open => {
                self.frozen = false;
                for f in &mut self.fingers {
                    f.drive = Drive::Opening;
                }
            }
            _ => {}
        }
    }

    /// Paper 003, section 2.4, the control law on every engaged finger: the commanded angle
    /// (not the measured one: see the module's doc) moves by `u_i`. Returns whether every
    /// engaged finger was inside the window.
    fn apply_law(&mut self) -> bool {
        if let GripLaw::TorqueLimited(tl) = self.cfg.variant.grip {
            return self.hold_at_limit(&tl);
        }
        let t = &self.cfg.table_2_1;
        let regulated = match self.cfg.variant.grip {
            GripLaw::Regulated(r) => Some(r),
            _ => None,
        };
        let f_obs = self.signals.f_obs();
        let mut all_inside = true;
        for ((f, l), &obs) in self.fingers.iter_mut().zip(&self.layout.fingers).zip(f_obs) {
            // The regulated grip feels a finger's whole force, the paper's its largest cell.
            let hold = self.cfg.variant.law_hold_samples;
            let obs = match regulated {
                Some(r) => f.held_sum(r.hold_samples),
                None if hold > 1 => f.peaks[..hold].iter().copied().fold(obs, f64::max),
                None => obs,
            };
            if !f.engaged {
                f.u = 0.0;
                continue;
            }
            let e = f.f_des - obs;
            // A finger whose command already runs `stall_gap_rad` ahead of its still motor presses
            // with the servo's stiffness times that gap, whatever its pads read (a contact
            // past the last sensor, on a fingertip or a knuckle, is felt little or not at
            // all): it counts as settled, so Load ends; the law still drives it.
            let still = (f.position - f.last_position).abs() < self.cfg.variant.stall_still_rad;
            let stalled = self
                .cfg
                .variant
                .stall_gap_rad
                .is_some_and(|g| e > 0.0 && still && f.target - f.position >= g);
            let (inside, u) = match regulated {
                Some(r) => law::bounded_integral(e, f.f_des, r.deadband, r.gain, r.max_step),
                None => (
                    law::in_window(e, t.delta_f_minus, t.delta_f_plus),
                    law::windowed_proportional(e, t.delta_f_minus, t.delta_f_plus, t.k_f),
                ),
            };
            let inside = inside || stalled;
            all_inside &= inside;
            f.u = u * self.gain_scale;
            f.target = (f.target + f.u).clamp(l.lower, l.upper);
            f.drive = Drive::Holding;
        }
        all_inside
    }

    /// The torque-limited grip's law ([`GripLaw::TorqueLimited`]): every engaged finger's
    /// command is kept `lead_rad` ahead of its measured angle, so its servo presses at the
    /// limit. Returns whether every engaged finger moved less than `settle_rad` since the last
    /// sample. Until the probe secures the grip, the crush guard caps the limit at its value
    /// when a finger closes on past its contact angle while its pressure rises.
    fn hold_at_limit(&mut self, tl: &TorqueLimit) -> bool {
        let mut all_still = true;
        let mut gave = false;
        for ((f, l), &obs) in self
            .fingers
            .iter_mut()
            .zip(&self.layout.fingers)
            .zip(self.signals.f_obs())
        {
            if !f.engaged {
                f.u = 0.0;
                continue;
            }
            all_still &= (f.position - f.last_position).abs() < tl.settle_rad;
            gave |= tl.guard_rad.is_some_and(|g| {
                f.position - f.contact_position > g && obs > f.contact_obs + tl.guard_counts
            });
            let target = (f.position + tl.lead_rad).clamp(l.lower, l.upper);
            f.u = target - f.target;
            f.target = target;
            f.drive = Drive::Holding;
        }
        if gave && !self.grip_secured && self.limit_cap.is_infinite() {
            self.limit_cap = self.limit;
        }
        all_still
    }

    /// The torque limit the command writes to finger `i`'s motor, for a torque-limited grip
    /// (none otherwise): `close_nm` until every finger has stopped, the grip's limit (times the opposing
    /// finger's share) while it holds, falling to zero with `F_des` in Unload, and the full
    /// torque once the hand opens.
    fn finger_limit(&self, i: usize) -> Option<f64> {
        let tl = self.cfg.variant.grip.torque_limit()?;
        let f = &self.fingers[i];
        let share = match tl.opposing {
            Some(k) if k == i => self
                .engaged
                .iter()
                .filter(|&&e| e)
                .count()
                .saturating_sub(1)
                .max(1) as f64,
            _ => 1.0,
        };
        let held = self.limit.min(self.limit_cap) * share;
        Some(match (self.phase, f.drive) {
            (Phase::Open | Phase::Done, _) | (_, Drive::Opening) => f64::INFINITY,
            (Phase::Close, _) => tl.close_nm,
            (Phase::Unload, _) if f.f_des_at_unload > 0.0 => {
                held * (f.f_des / f.f_des_at_unload).clamp(0.0, 1.0)
            }
            (Phase::Unload, _) => 0.0,
            _ => held,
        })
    }

    fn close(&mut self, t: f64, reading: &HandReading) {
        let s = self.cfg.sensing;
        // The angle the velocity command has reached since the last sample (none before the
        // first): where the finger stops on contact (see the module's doc).
        let step = if self.last_time.is_finite() {
            self.cfg.table_2_1.v_close * (t - self.last_time)
        } else {
            0.0
        };
        let mut all_stopped = true;
        for i in 0..self.fingers.len() {
            if self.fingers[i].drive != Drive::Closing {
                continue;
            }
            let (actuator, lower, upper) = (
                self.layout.fingers[i].actuator,
                self.layout.fingers[i].lower,
                self.layout.fingers[i].upper,
            );
            let pos = reading.actuators.position[actuator];
            let obs = self.signals.f_obs()[i];
            // A torque-limited grip closes by position, its command kept ahead of the finger
            // (the limit sets the speed): a velocity command's target would run on ahead of a
            // slow finger, and the hand, told to open, would first close on it at full torque.
            let commanded = match self.cfg.variant.grip.torque_limit() {
                Some(tl) => (pos + tl.lead_rad).clamp(lower, upper),
                None => (self.fingers[i].target + step).clamp(lower, upper),
            };
            self.fingers[i].target = commanded;
            if obs > s.contact_threshold {
                let f = &mut self.fingers[i];
                f.engaged = true;
                f.drive = Drive::Holding;
                if let GripLaw::Regulated(r) = self.cfg.variant.grip {
                    // The lead the closing command ran on to since the touch is force the
                    // regulated grip did not ask for: start from the finger's own angle.
                    f.target = (pos + r.contact_lead).clamp(lower, upper).min(commanded);
                }
                f.contact_position = pos;
                f.contact_obs = obs;
                self.engaged[i] = true;
                self.push(
                    t,
                    EventKind::Contact {
                        finger: i,
                        f_obs: obs,
                    },
                );
            } else if pos >= upper - s.limit_tolerance {
                let f = &mut self.fingers[i];
                f.drive = Drive::Holding;
                f.target = pos.min(upper);
                self.push(t, EventKind::ClosedEmpty { finger: i });
            } else {
                all_stopped = false;
            }
        }
        if !all_stopped {
            return;
        }
        if self.engaged.iter().any(|&e| e) {
            // Paper 003, section 2.4, Load: F_max = max(F_hist), F_des = [F_max, F_max, F_max]
            // (times the variant's grip margin, 1 in the paper; a load-coupled grip starts
            // at its own, light, margin and finds the load in the probe; a regulated grip
            // starts from its own absolute target).
            let f_max = match self.cfg.variant.grip {
                GripLaw::Paper => self.history.max() * self.cfg.variant.grip_margin,
                GripLaw::LoadCoupled(l) => self.history.max() * l.initial_margin,
                GripLaw::Regulated(r) => r.initial_grip,
                GripLaw::TorqueLimited(tl) => {
                    self.limit = tl.grip_nm;
                    self.history.max()
                }
            };
            let grip = self.cfg.variant.grip;
            let opposing = match grip {
                GripLaw::Regulated(r) => r.opposing.filter(|&k| self.engaged[k]),
                _ => None,
            };
            let others = self
                .engaged
                .iter()
                .filter(|&&e| e)
                .count()
                .saturating_sub(1);
            for (i, (f, l)) in self
                .fingers
                .iter_mut()
                .zip(&self.layout.fingers)
                .enumerate()
            {
                let share = if opposing == Some(i) {
                    others.max(1) as f64
                } else {
                    1.0
                };
                f.f_des = (f_max * share).min(full_scale(&grip, l));
            }
            self.push(t, EventKind::GripTarget { f_des: f_max });
            self.transition(t, Phase::Load, Cause::FingersStopped);
        } else {
            self.transition(t, Phase::Open, Cause::NothingGrasped);
        }
    }

    fn load(&mut self, t: f64) {
        if self.apply_law() {
            self.stable_count += 1;
        } else {
            self.stable_count = 0;
        }
        let timed_out = match self.cfg.variant.grip {
            GripLaw::Regulated(r) => t - self.phase_start >= r.load_s - 1e-9,
            _ => false,
        };
        if self.stable_count >= self.cfg.variant.stable_samples || timed_out {
            self.transition(t, Phase::LiftHold, Cause::Stable);
        }
    }

    fn slip_check(&self) -> SlipCheck {
        let tb = &self.cfg.table_2_1;
        law::detect_slip(
            self.signals.f_obs(),
            self.signals.f_highpass(),
            self.signals.f_bandpass(),
            &self.engaged,
            (tb.eps_slip, self.cfg.variant.slip_floor_counts),
            tb.eps_bp,
        )
    }

    /// The factor `F_des` is multiplied by for a detected slip, or `None` when the variant
    /// holds the response back.
    fn slip_factor(&mut self, t: f64, slip: &SlipCheck) -> Option<f64> {
        let k_slip = self.cfg.table_2_1.k_slip;
        let factor = match self.cfg.variant.slip_response {
            SlipResponse::Paper => k_slip,
            SlipResponse::Adaptive {
                refractory_s,
                max_ratio,
            } => {
                if t - self.last_slip_response < refractory_s {
                    return None;
                }
                let ratio = if slip.threshold > 0.0 {
                    slip.magnitude / slip.threshold
                } else {
                    max_ratio
                };
                1.0 + (k_slip - 1.0) * ratio.clamp(1.0, max_ratio)
            }
        };
        self.last_slip_response = t;
        Some(factor)
    }

    fn lift_hold(&mut self, t: f64) {
        if t - self.phase_start < self.cfg.table_2_1.t_settle {
            return;
        }
        if !self.settled {
            self.settled = true;
            self.settled_at = t;
            self.push(t, EventKind::Settled);
        }
        if self.pending_replace {
            self.pending_replace = false;
            self.transition(t, Phase::Replace, Cause::ReplaceCommanded);
            return;
        }
        let slip = self.slip_check();
        self.last_slip = slip;
        let weber = self
            .cfg
            .variant
            .grip
            .coupling()
            .is_none_or(|l| l.weber_slip);
        if weber
            && slip.detected
            && let Some(factor) = self.slip_factor(t, &slip)
        {
            let f_des = self.raise_grip(factor, f64::INFINITY);
            if let Some(w) = self.cfg.variant.slip_wind_rad {
                self.wind_saturated(w);
            }
            self.push(
                t,
                EventKind::Slip {
                    magnitude: slip.magnitude,
                    threshold: slip.threshold,
                    f_des,
                },
            );
        }
        if let Some(l) = self.cfg.variant.grip.coupling().copied() {
            self.couple_to_load(t, &l);
        }
        self.apply_law();
    }

    /// Multiplies every finger's `F_des` by `factor`, within full scale times `ceiling`;
    /// returns the last finger's new `F_des`. A secured grip's base rises with it.
    fn raise_grip(&mut self, factor: f64, ceiling: f64) -> f64 {
        let mut f_des = 0.0;
        let grip = self.cfg.variant.grip;
        if let Some(tl) = grip.torque_limit() {
            // A torque-limited grip rises through its limit.
            self.limit = (self.limit * factor).min(tl.max_nm).min(self.limit_cap);
            self.limit_secured = (self.limit_secured * factor).min(tl.max_nm);
        }
        for (f, l) in self.fingers.iter_mut().zip(&self.layout.fingers) {
            let cap = full_scale(&grip, l) * ceiling.min(1.0);
            f.f_des = (f.f_des * factor).min(cap);
            f.f_secured = (f.f_secured * factor).min(cap);
            f_des = f.f_des;
        }
        f_des
    }

    /// Winds every engaged finger whose `F_des` is at its pad's full scale `w` rad further:
    /// the pad can ask for no more, so the grip is raised through the servo (its stiffness
    /// times `w` of torque more), which the law then holds (a saturated pad reads inside the
    /// window).
    fn wind_saturated(&mut self, w: f64) {
        let grip = self.cfg.variant.grip;
        for (f, l) in self.fingers.iter_mut().zip(&self.layout.fingers) {
            if f.engaged && f.f_des >= full_scale(&grip, l) {
                f.target = (f.target + w).clamp(l.lower, l.upper);
            }
        }
    }

    /// The largest jump of an engaged finger's centre of pressure since the last sample (cell
    /// pitches) over its first `l.cop_cells` cells, among the fingers whose pressures sum to
    /// `min_sum` counts now and did before and whose sum changed by less than
    /// `l.cop_max_load_change` of itself.
    fn cop_jump(&mut self, l: &LoadCoupling, min_sum: f64) -> f64 {
        let raw = self.signals.raw();
        let mut jump: f64 = 0.0;
        for (i, f) in self.fingers.iter_mut().enumerate() {
            let channels = self.signals.finger_channels(i);
            let front = channels.start..channels.end.min(channels.start + l.cop_cells);
            let (mut sum, mut moment) = (0.0, 0.0);
            for (k, &p) in raw[front].iter().enumerate() {
                sum += p;
                moment += k as f64 * p;
            }
            let now = (f.engaged && sum >= min_sum && sum > 0.0).then(|| (moment / sum, sum));
            if let (Some((cop, load)), Some((cop0, load0))) = (now, f.cop)
                && (load - load0).abs() < l.cop_max_load_change * load0
            {
                jump = jump.max((cop - cop0).abs());
            }
            f.cop = now;
        }
        jump
    }

    /// The load-coupled grip ([`GripLaw::LoadCoupled`]) in Lift & Hold: the probe raises
    /// `F_des` while the centre of pressure jumps, secures it (with the safety margin) once
    /// it is quiet, and afterwards scales the secured grip by the accelerometer's `|f| / g`.
    fn couple_to_load(&mut self, t: f64, l: &LoadCoupling) {
        let min_sum = l.cop_min_pressure * self.cfg.sensing.contact_threshold;
        let jump = self.cop_jump(l, min_sum);
        // A regulated grip in the probe also takes a finger left with too little pressure
        // for a slip (reported with the jump it saw).
        let (drop_share, raise_in_carry, hold) = match self.cfg.variant.grip {
            GripLaw::Regulated(r) => (r.drop_share, r.raise_in_carry, r.hold_samples),
            _ => (0.0, true, 1),
        };
        let losing = !self.grip_secured
            && self
                .fingers
                .iter()
                .any(|f| f.engaged && f.held_sum(hold) < drop_share * f.f_des);
        let slipping = jump > l.cop_slip_pitches || losing;
        if slipping && (raise_in_carry || !self.grip_secured) {
            self.quiet = 0;
            let f_des = self.raise_grip(l.raise, l.ceiling);
            self.push(
                t,
                EventKind::Slip {
                    magnitude: jump,
                    threshold: l.cop_slip_pitches,
                    f_des,
                },
            );
        } else {
            self.quiet = self.quiet.saturating_add(1);
        }
        if !self.grip_secured {
            if t - self.settled_at >= l.probe_s - 1e-9 && self.quiet >= l.quiet_samples {
                self.grip_secured = true;
                let mut f_des = 0.0;
                let grip = self.cfg.variant.grip;
                for (f, fl) in self.fingers.iter_mut().zip(&self.layout.fingers) {
                    f.f_secured = (f.f_des * l.safety).min(full_scale(&grip, fl) * l.ceiling);
                    f.f_des = f.f_secured;
                    f_des = f.f_des;
                }
                if let Some(tl) = grip.torque_limit() {
                    self.limit_secured = (self.limit * l.safety).min(tl.max_nm);
                    self.limit = self.limit_secured.min(self.limit_cap);
                }
                self.push(t, EventKind::GripSecured { f_des });
            }
            return;
        }
        // Specific force in g: 1 at rest, (g + a) / g while the arm accelerates up.
        let ratio = self.signals.accel().map_or(1.0, |a| {
            let norm = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            norm / (config::STANDARD_GRAVITY * self.cfg.sensing.accel_scale)
        });
        let ratio = ratio.clamp(1.0, l.accel_max_ratio);
        let grip = self.cfg.variant.grip;
        for (f, fl) in self.fingers.iter_mut().zip(&self.layout.fingers) {
            f.f_des = (f.f_secured * ratio).min(full_scale(&grip, fl) * l.ceiling);
        }
        if let Some(tl) = grip.torque_limit() {
            self.limit = (self.limit_secured * ratio)
                .min(tl.max_nm)
                .min(self.limit_cap);
        }
    }

    fn replace(&mut self, t: f64) {
        let slip = self.slip_check();
        self.last_slip = slip;
        let blanked = match self.cfg.variant.placement {
            PlacementDetector::Paper => false,
            PlacementDetector::Blanked { blanking_s } => t - self.phase_start < blanking_s,
        };
        // The fault monitor, when on, may hold the accelerometer's cue back: a palm that
        // shook before the jolt is a noisy sensor, not a touch-down.
        let accel = self
            .signals
            .accel_disturbance()
            .filter(|_| self.accel_trusted);
        let arm = self.arm_touchdown(blanked);
        let felt = law::detect_placement(&slip, accel, self.cfg.table_2_1.eps_a).or(arm);
        if !blanked && let Some((cue, value)) = felt {
            self.push(t, EventKind::TouchDown { cue, value });
            self.transition(t, Phase::Unload, Cause::Placed);
            return;
        }
        self.apply_law();
    }

    /// [`Variant::arm_touchdown_n`]: the arm's wrist force along the approach axis, averaged
    /// while the placement detector is blanked (or taken at the first sample of Replace
    /// without a blanking), and a touch-down once it moves more than the threshold from there.
    fn arm_touchdown(&mut self, blanked: bool) -> Option<(PlacementCue, f64)> {
        let threshold = self.cfg.variant.arm_touchdown_n?;
        let fz = self.arm_force?[2];
        let (sum, n) = self.arm_force_base;
        if blanked || n == 0 {
            self.arm_force_base = (sum + fz, n + 1);
            return None;
        }
        let change = (fz - sum / f64::from(n)).abs();
        (change > threshold).then_some((PlacementCue::ArmForce, change))
    }

    fn unload(&mut self, t: f64) {
        // Paper 003, section 2.4, Unload: F_des,t = (t_unload - t) / t_unload * F_des.
        let t_unload = self.cfg.table_2_1.t_unload;
        let elapsed = t - self.phase_start;
        let frac = if t_unload > 0.0 {
            ((t_unload - elapsed) / t_unload).clamp(0.0, 1.0)
        } else {
            0.0
        };
        for f in &mut self.fingers {
            f.f_des = f.f_des_at_unload * frac;
        }
        self.apply_law();
        self.check_release(t);
        if elapsed >= t_unload {
            self.transition(t, Phase::Open, Cause::Unloaded);
        }
    }

    fn open(&mut self, t: f64, reading: &HandReading) {
        self.check_release(t);
        let tol = self.cfg.sensing.rest_tolerance;
        let mut all_at_rest = true;
        for (f, l) in self.fingers.iter_mut().zip(&self.layout.fingers) {
            if reading.actuators.position[l.actuator] <= l.lower + tol {
                f.drive = Drive::Holding;
                f.target = l.lower;
            } else {
                f.drive = Drive::Opening;
                all_at_rest = false;
            }
        }
        if all_at_rest {
            self.transition(t, Phase::Done, Cause::AtRest);
        }
    }

    fn check_release(&mut self, t: f64) {
        if self.released || !self.engaged.iter().any(|&e| e) {
            return;
        }
        let thr = self.cfg.sensing.contact_threshold;
        let all_below = self
            .signals
            .f_obs()
            .iter()
            .zip(&self.engaged)
            .all(|(&obs, &e)| !e || obs < thr);
        if all_below {
            self.released = true;
            self.push(t, EventKind::Released);
        }
    }

    fn write_command(&self, command: &mut HandCommand) {
        let tb = &self.cfg.table_2_1;
        if self.cfg.variant.grip.torque_limit().is_some() {
            for (i, l) in self.layout.fingers.iter().enumerate() {
                command.set_limit(l.actuator, self.finger_limit(i));
            }
        }
        for (f, l) in self.fingers.iter().zip(&self.layout.fingers) {
            let limited = self.cfg.variant.grip.torque_limit().is_some();
            let (mode, value) = match f.drive {
                Drive::Closing if limited => (CommandMode::Position, f.target),
                Drive::Closing => (CommandMode::Velocity, tb.v_close),
                Drive::Opening => (CommandMode::Velocity, tb.v_open),
                Drive::Holding => (CommandMode::Position, f.target),
            };
            command.mode[l.actuator] = mode;
            command.value[l.actuator] = value;
        }
        for &(i, hold) in &self.others {
            command.mode[i] = CommandMode::Position;
            command.value[i] = hold;
        }
    }

    /// The events of the last [`Controller::step`].
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Whether the last [`Controller::step`] brought a new sample (not a repeated reading).
    pub fn fresh(&self) -> bool {
        self.fresh
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The configuration the controller runs with.
    pub fn config(&self) -> &ControllerConfig {
        &self.cfg
    }

    /// The filtered signals of the last sample.
    pub fn signals(&self) -> &Signals {
        &self.signals
    }

    /// Number of fingers.
    pub fn fingers(&self) -> usize {
        self.fingers.len()
    }

    /// `F_des,i` of finger `i` (counts).
    pub fn f_des(&self, i: usize) -> f64 {
        self.fingers[i].f_des
    }

    /// `u_i` of the last sample (rad; 0 when the law did not run).
    pub fn u(&self, i: usize) -> f64 {
        self.fingers[i].u
    }

    /// The commanded target angle of finger `i` (rad).
    pub fn target(&self, i: usize) -> f64 {
        self.fingers[i].target
    }

    /// How finger `i`'s motor is driven.
    pub fn drive(&self, i: usize) -> Drive {
        self.fingers[i].drive
    }

    /// Whether finger `i` made contact in Close and is controlled.
    pub fn engaged(&self, i: usize) -> bool {
        self.fingers[i].engaged
    }

    /// The torque limit finger `i`'s motor is told (N m; infinite: its full torque), for a
    /// torque-limited grip.
    pub fn torque_limit(&self, i: usize) -> Option<f64> {
        self.finger_limit(i)
    }

    /// Whether the crush guard has capped a torque-limited grip's limit (at the value it
    /// returns).
    pub fn limit_cap(&self) -> Option<f64> {
        self.limit_cap.is_finite().then_some(self.limit_cap)
    }

    /// Whether a load-coupled grip's probe has secured the grip (always false for the paper's
    /// grip, which has no probe).
    pub fn grip_secured(&self) -> bool {
        self.grip_secured
    }

    /// The first fault the monitor found and the controller's response to it.
    pub fn fault(&self) -> Option<(FaultClass, SafeResponse)> {
        self.fault
    }

    /// Whether the grip is held as commanded after a fault (the law stopped).
    pub fn frozen(&self) -> bool {
        self.frozen
    }

    /// The slip detector's last reading (Lift & Hold and Replace).
    pub fn last_slip(&self) -> SlipCheck {
        self.last_slip
    }

    /// The host's clock at this cycle, as [`Controller::set_clock`] last gave it: when the
    /// controller acted on its reading (its events carry the reading's time, which the
    /// sensors' latency puts earlier).
    pub fn clock(&self) -> Option<f64> {
        self.cycle_clock.or(self.clock)
    }

    /// Hand time of the last new sample (s).
    pub fn time(&self) -> f64 {
        self.last_time
    }

    /// New samples processed.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Readings that were not newer than the previous one (the loop outran the sensors).
    pub fn stale_readings(&self) -> u64 {
        self.stale
    }

    /// Events that did not fit the per-sample buffer (never expected: it holds two per finger
    /// and eight more).
    pub fn dropped_events(&self) -> u64 {
        self.dropped_events
    }
}
