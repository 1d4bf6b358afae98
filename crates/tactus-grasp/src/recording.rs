//! Recording controller runs to MCAP, one message per cycle, and reading them back.
//!
//! A run's file (kind `tactus-controller-run`, written with [`tactus_io::mcap`]) has three
//! JSON-schema channels that Foxglove opens and plots by message path:
//! - `/tactus/controller/run`: one [`RunInfo`] (the hand, the configuration, the loop rate);
//! - `/tactus/controller/cycle`: one [`CycleRecord`] per cycle (raw and filtered pressures per
//!   finger, `F_obs`, `F_des`, `u`, acceleration, phase, the command);
//! - `/tactus/controller/event`: every [`Event`] (phase transitions with their cause, contacts,
//!   slips, touch-down, release).
//!
//! The control thread never writes the file: [`McapRecorder`] copies each cycle into one of a
//! fixed set of preallocated slots and hands it to a writer thread, which serialises it and hands
//! the slot back. When the writer falls behind and no slot is free, the cycle is counted as
//! dropped, so a realtime loop is never held up by the disk; a lockstep loop can ask to wait
//! instead ([`McapRecorder::wait_when_full`]).
use std::path::Path;
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::Duration;

use serde::{Deserialize, Serialize};
use serde_json::{Value, json};
use tactus_core::{CommandMode, HandCommand, HandReading, HandSpec};
use tactus_io::mcap::{McapReader, McapWriter};

use crate::controller::{Controller, ControllerConfig, Event, Phase};
use crate::error::GraspError;
use crate::runner::CycleObserver;

/// Kind of a controller-run recording.
pub const FORMAT: &str = "tactus-controller-run";
/// Layout version of [`RunInfo`], [`CycleRecord`] and [`Event`] on disk.
pub const SCHEMA_VERSION: u32 = 1;
pub const RUN_TOPIC: &str = "/tactus/controller/run";
pub const CYCLE_TOPIC: &str = "/tactus/controller/cycle";
pub const EVENT_TOPIC: &str = "/tactus/controller/event";

/// What a recording is of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunInfo {
    pub tactus_version: String,
    pub hand: HandSpec,
    pub controller: ControllerConfig,
    /// Cycles per second of the loop that recorded (Hz).
    pub loop_rate_hz: f64,
}

impl RunInfo {
    pub fn new(hand: &HandSpec, controller: &ControllerConfig, loop_rate_hz: f64) -> Self {
        Self {
            tactus_version: env!("CARGO_PKG_VERSION").to_string(),
            hand: hand.clone(),
            controller: controller.clone(),
            loop_rate_hz,
        }
    }
}

/// One cycle of the loop. Pressures are sensor counts, one inner list per finger (the cells of
/// its pads in binding order); accelerations m/s^2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CycleRecord {
    /// Hand time of the reading (s).
    pub time: f64,
    /// Whether the reading was a new sample (false: the loop outran the sensors).
    pub fresh: bool,
    pub phase: Phase,
    pub pressure_raw: Vec<Vec<f64>>,
    pub pressure_lowpass: Vec<Vec<f64>>,
    pub pressure_highpass: Vec<Vec<f64>>,
    pub pressure_bandpass: Vec<Vec<f64>>,
    pub f_obs: Vec<f64>,
    pub f_obs_highpass: Vec<f64>,
    pub f_obs_bandpass: Vec<f64>,
    pub f_des: Vec<f64>,
    pub u: Vec<f64>,
    pub target: Vec<f64>,
    /// Palm acceleration as read (m/s^2), when the hand has an accelerometer.
    pub accel: Option<[f64; 3]>,
    /// High-passed acceleration `a~` (m/s^2 times `sensing.accel_scale`).
    pub accel_highpass: Option<[f64; 3]>,
    pub slip_magnitude: f64,
    pub slip_threshold: f64,
    pub slip_bandpass: f64,
    pub command_mode: Vec<CommandMode>,
    pub command_value: Vec<f64>,
}

impl CycleRecord {
    /// A record shaped for `controller` on a hand with `motors` motors.
    pub fn shaped(controller: &Controller, motors: usize) -> Self {
        let s = controller.signals();
        let per_finger: Vec<Vec<f64>> = (0..s.fingers())
            .map(|i| vec![0.0; s.finger_channels(i).len()])
            .collect();
        let nf = s.fingers();
        Self {
            time: 0.0,
            fresh: false,
            phase: Phase::Close,
            pressure_raw: per_finger.clone(),
            pressure_lowpass: per_finger.clone(),
            pressure_highpass: per_finger.clone(),
            pressure_bandpass: per_finger,
            f_obs: vec![0.0; nf],
            f_obs_highpass: vec![0.0; nf],
            f_obs_bandpass: vec![0.0; nf],
            f_des: vec![0.0; nf],
            u: vec![0.0; nf],
            target: vec![0.0; nf],
            accel: None,
            accel_highpass: None,
            slip_magnitude: 0.0,
            slip_threshold: 0.0,
            slip_bandpass: 0.0,
            command_mode: vec![CommandMode::Position; motors],
            command_value: vec![0.0; motors],
        }
    }

    /// Copies the cycle into this record, which must have been shaped for the same controller
    /// and hand ([`CycleRecord::shaped`]); allocates nothing then. Entries that do not fit a
    /// wrongly shaped record are left out rather than panicking.
    pub fn fill(&mut self, controller: &Controller, reading: &HandReading, command: &HandCommand) {
        let s = controller.signals();
        self.time = reading.time;
        self.fresh = controller.fresh();
        self.phase = controller.phase();
        let rows = [
            (&mut self.pressure_raw, s.raw()),
            (&mut self.pressure_lowpass, s.lowpass()),
            (&mut self.pressure_highpass, s.highpass()),
            (&mut self.pressure_bandpass, s.bandpass()),
        ];
        for (dst, src) in rows {
            for (i, row) in dst.iter_mut().enumerate().take(s.fingers()) {
                for (d, v) in row.iter_mut().zip(&src[s.finger_channels(i)]) {
                    *d = *v;
                }
            }
        }
        for (d, v) in self.f_obs.iter_mut().zip(s.f_obs()) {
            *d = *v;
        }
        for (d, v) in self.f_obs_highpass.iter_mut().zip(s.f_highpass()) {
            *d = *v;
        }
        for (d, v) in self.f_obs_bandpass.iter_mut().zip(s.f_bandpass()) {
            *d = *v;
        }
        for i in 0..self.f_des.len().min(controller.fingers()) {
            self.f_des[i] = controller.f_des(i);
            self.u[i] = controller.u(i);
            self.target[i] = controller.target(i);
        }
        self.accel = reading.imu.map(|imu| imu.linear_acceleration);
        self.accel_highpass = s.accel_highpass();
        let slip = controller.last_slip();
        self.slip_magnitude = slip.magnitude;
        self.slip_threshold = slip.threshold;
        self.slip_bandpass = slip.bandpass;
        for (d, m) in self.command_mode.iter_mut().zip(&command.mode) {
            *d = *m;
        }
        for (d, v) in self.command_value.iter_mut().zip(&command.value) {
            *d = *v;
        }
    }
}

const PHASES: [&str; 7] = [
    "close",
    "load",
    "lift_hold",
    "replace",
    "unload",
    "open",
    "done",
];

fn number_array() -> Value {
    json!({"type": "array", "items": {"type": "number"}})
}

fn per_finger(description: &str) -> Value {
    json!({"type": "array", "description": description, "items": number_array()})
}

fn vec3_or_null(description: &str) -> Value {
    json!({
        "type": ["array", "null"], "description": description,
        "items": {"type": "number"}, "minItems": 3, "maxItems": 3
    })
}

/// JSON Schema of [`CycleRecord`].
pub fn cycle_schema() -> Value {
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "tactus.controller.Cycle",
        "description": "One cycle of paper 003's tactile controller; pressures in sensor counts",
        "type": "object",
        "properties": {
            "time": {"type": "number", "description": "hand time of the reading (s)"},
            "fresh": {"type": "boolean", "description": "the reading was a new sample"},
            "phase": {"type": "string", "enum": PHASES},
            "pressure_raw": per_finger("raw counts per finger, proximal to distal"),
            "pressure_lowpass": per_finger("low-passed counts (F)"),
            "pressure_highpass": per_finger("high-passed counts (F~)"),
            "pressure_bandpass": per_finger("band-passed counts (F_BP)"),
            "f_obs": number_array(),
            "f_obs_highpass": number_array(),
            "f_obs_bandpass": number_array(),
            "f_des": number_array(),
            "u": number_array(),
            "target": number_array(),
            "accel": vec3_or_null("palm acceleration (m/s^2)"),
            "accel_highpass": vec3_or_null("high-passed acceleration a~"),
            "slip_magnitude": {"type": "number"},
            "slip_threshold": {"type": "number"},
            "slip_bandpass": {"type": "number"},
            "command_mode": {
                "type": "array",
                "items": {"type": "string", "enum": ["Position", "Velocity", "Torque"]}
            },
            "command_value": number_array()
        },
        "required": [
            "time", "fresh", "phase", "pressure_raw", "pressure_lowpass", "pressure_highpass",
            "pressure_bandpass", "f_obs", "f_obs_highpass", "f_obs_bandpass", "f_des", "u",
            "target", "accel", "accel_highpass", "slip_magnitude", "slip_threshold",
            "slip_bandpass", "command_mode", "command_value"
        ]
    })
}

/// JSON Schema of [`Event`] (a flat object: `time`, `kind`, and the fields of that kind).
pub fn event_schema() -> Value {
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "tactus.controller.Event",
        "type": "object",
        "properties": {
            "time": {"type": "number"},
            "kind": {"type": "string", "enum": [
                "started", "transition", "contact", "closed_empty", "grip_target", "settled",
                "slip", "touch_down", "released", "command_ignored"
            ]},
            "from": {"type": "string", "enum": PHASES},
            "to": {"type": "string", "enum": PHASES},
            "phase": {"type": "string", "enum": PHASES},
            "cause": {"type": "string", "enum": [
                "fingers_stopped", "nothing_grasped", "stable", "replace_commanded", "placed",
                "unloaded", "at_rest", "open_commanded"
            ]},
            "finger": {"type": "integer", "minimum": 0},
            "f_obs": {"type": "number"},
            "f_des": {"type": "number"},
            "magnitude": {"type": "number"},
            "threshold": {"type": "number"},
            "cue": {"type": "string", "enum": ["slip", "acceleration"]},
            "value": {"type": "number"},
            "command": {"type": "string", "enum": ["replace", "open"]}
        },
        "required": ["time", "kind"]
    })
}

/// JSON Schema of [`RunInfo`] (the hand and configuration are kept as objects).
pub fn run_schema() -> Value {
    json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "tactus.controller.Run",
        "type": "object",
        "properties": {
            "tactus_version": {"type": "string"},
            "hand": {"type": "object", "description": "the hand's spec"},
            "controller": {"type": "object", "description": "the controller's configuration"},
            "loop_rate_hz": {"type": "number"}
        },
        "required": ["tactus_version", "hand", "controller", "loop_rate_hz"]
    })
}

/// How often the writer thread looks for recorded cycles.
const WRITER_POLL: Duration = Duration::from_millis(2);

struct Slot {
    cycle: CycleRecord,
    events: Vec<Event>,
}

/// What a finished recording holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordingSummary {
    pub cycles: u64,
    pub events: u64,
    /// Cycles the writer could not keep up with.
    pub dropped: u64,
}

/// Records every cycle of a run to an MCAP file from a writer thread (see the module doc).
pub struct McapRecorder {
    free: Receiver<Box<Slot>>,
    full: Option<SyncSender<Box<Slot>>>,
    spare: Option<Box<Slot>>,
    thread: Option<JoinHandle<Result<(u64, u64), GraspError>>>,
    dropped: u64,
    wait: bool,
}

fn writer_loop(
    mut w: McapWriter,
    full: Receiver<Box<Slot>>,
    free: SyncSender<Box<Slot>>,
    info: RunInfo,
) -> Result<(u64, u64), GraspError> {
    let run = w.add_json_channel(
        RUN_TOPIC,
        "tactus.controller.Run",
        &run_schema().to_string(),
    )?;
    let cycle = w.add_json_channel(
        CYCLE_TOPIC,
        "tactus.controller.Cycle",
        &cycle_schema().to_string(),
    )?;
    let event = w.add_json_channel(
        EVENT_TOPIC,
        "tactus.controller.Event",
        &event_schema().to_string(),
    )?;
    let mut first = true;
    let (mut cycles, mut events) = (0u64, 0u64);
    loop {
        // Poll rather than block: a blocked receiver must be woken by the sender, a system
        // call on the control thread at every cycle; polling keeps the loop's hand-off to a
        // few atomic operations.
        let slot = match full.try_recv() {
            Ok(slot) => slot,
            Err(TryRecvError::Empty) => {
                std::thread::sleep(WRITER_POLL);
                continue;
            }
            Err(TryRecvError::Disconnected) => break,
        };
        if first {
            w.write(run, slot.cycle.time.max(0.0), &info)?;
            first = false;
        }
        w.write(cycle, slot.cycle.time, &slot.cycle)?;
        cycles += 1;
        for e in &slot.events {
            w.write(event, e.time, e)?;
            events += 1;
        }
        // The control side may be gone already; then the slot is simply freed.
        let _ = free.send(slot);
    }
    if first {
        w.write(run, 0.0, &info)?;
    }
    w.finish()?;
    Ok((cycles, events))
}

impl McapRecorder {
    /// Starts recording to `path` the cycles of `controller` on the hand of `spec`, with
    /// `slots` cycles of buffer between the loop and the disk (a few hundred absorb a slow
    /// disk at 1 kHz).
    pub fn create(
        path: &Path,
        controller: &Controller,
        spec: &HandSpec,
        loop_rate_hz: f64,
        slots: usize,
    ) -> Result<Self, GraspError> {
        let slots = slots.max(2);
        let writer = McapWriter::create(path, FORMAT, SCHEMA_VERSION)?;
        let info = RunInfo::new(spec, controller.config(), loop_rate_hz);
        let (full_tx, full_rx) = sync_channel::<Box<Slot>>(slots);
        let (free_tx, free_rx) = sync_channel::<Box<Slot>>(slots);
        let events_per_cycle = 2 * controller.fingers() + 8;
        for _ in 0..slots {
            let slot = Box::new(Slot {
                cycle: CycleRecord::shaped(controller, spec.actuators.len()),
                events: Vec::with_capacity(events_per_cycle),
            });
            free_tx
                .send(slot)
                .map_err(|_| GraspError::Runner("recorder slots".into()))?;
        }
        let thread = std::thread::Builder::new()
            .name("tactus-recorder".into())
            .spawn(move || writer_loop(writer, full_rx, free_tx, info))
            .map_err(|e| GraspError::Runner(format!("cannot start the recorder thread: {e}")))?;
        Ok(Self {
            free: free_rx,
            full: Some(full_tx),
            spare: None,
            thread: Some(thread),
            dropped: 0,
            wait: false,
        })
    }

    /// When every slot is full, wait for the writer instead of dropping the cycle. For loops
    /// with no deadline (a simulation in lockstep), where every cycle should be on disk; a
    /// realtime loop must not wait.
    pub fn wait_when_full(mut self, wait: bool) -> Self {
        self.wait = wait;
        self
    }

    /// Cycles dropped so far because no slot was free.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Waits for the writer to drain and closes the file.
    pub fn finish(mut self) -> Result<RecordingSummary, GraspError> {
        self.full = None;
        let thread = self
            .thread
            .take()
            .ok_or_else(|| GraspError::Runner("the recorder is already finished".into()))?;
        let (cycles, events) = thread
            .join()
            .map_err(|_| GraspError::Runner("the recorder thread panicked".into()))??;
        Ok(RecordingSummary {
            cycles,
            events,
            dropped: self.dropped,
        })
    }
}

impl Drop for McapRecorder {
    fn drop(&mut self) {
        self.full = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl CycleObserver for McapRecorder {
    fn observe(
        &mut self,
        controller: &Controller,
        reading: &HandReading,
        command: &HandCommand,
        events: &[Event],
    ) {
        let slot = match self.spare.take() {
            Some(s) => Some(s),
            None if self.wait => self.free.recv().ok(),
            None => self.free.try_recv().ok(),
        };
        let Some(mut slot) = slot else {
            self.dropped += 1;
            return;
        };
        slot.cycle.fill(controller, reading, command);
        slot.events.clear();
        let room = slot.events.capacity();
        slot.events
            .extend_from_slice(&events[..events.len().min(room)]);
        match self.full.as_ref().map(|tx| tx.try_send(slot)) {
            Some(Ok(())) => {}
            Some(Err(TrySendError::Full(s) | TrySendError::Disconnected(s))) => {
                self.dropped += 1;
                self.spare = Some(s);
            }
            None => self.dropped += 1,
        }
    }
}

/// A recorded run, read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    pub info: RunInfo,
    pub cycles: Vec<CycleRecord>,
    pub events: Vec<Event>,
    /// Whether the recorder finished the file. A recording whose process was killed keeps
    /// every chunk written before the kill and loses at most the last one
    /// ([`tactus_io::mcap::CHUNK_BYTES`] of messages); it reads with `complete` false.
    pub complete: bool,
}

impl Recording {
    /// Reads a recording written by [`McapRecorder`].
    pub fn open(path: &Path) -> Result<Self, GraspError> {
        let r = McapReader::open(path, FORMAT, SCHEMA_VERSION)?;
        let info = r
            .read::<RunInfo>(RUN_TOPIC)?
            .into_iter()
            .next()
            .map(|(_, i)| i)
            .ok_or_else(|| {
                GraspError::Io(tactus_io::IoError::Content {
                    path: path.into(),
                    what: format!("no message on {RUN_TOPIC}"),
                })
            })?;
        let cycles = r
            .read::<CycleRecord>(CYCLE_TOPIC)?
            .into_iter()
            .map(|(_, c)| c)
            .collect();
        let events = r
            .read::<Event>(EVENT_TOPIC)?
            .into_iter()
            .map(|(_, e)| e)
            .collect();
        Ok(Self {
            info,
            cycles,
            events,
            complete: r.is_complete(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::{Cause, EventKind, PlacementCue};

    /// Checks `value` against the subset of JSON Schema the schemas above use.
    fn conforms(schema: &Value, value: &Value, path: &str) -> Result<(), String> {
        if let Some(types) = schema.get("type") {
            let names: Vec<&str> = match types {
                Value::String(s) => vec![s.as_str()],
                Value::Array(a) => a.iter().filter_map(Value::as_str).collect(),
                _ => vec![],
            };
            let ok = names.iter().any(|t| match *t {
                "object" => value.is_object(),
                "array" => value.is_array(),
                "number" => value.is_number(),
                "integer" => value.is_u64() || value.is_i64(),
                "string" => value.is_string(),
                "boolean" => value.is_boolean(),
                "null" => value.is_null(),
                _ => false,
            });
            if !ok {
                return Err(format!("{path}: {value} is not {names:?}"));
            }
        }
        if let Some(Value::Array(allowed)) = schema.get("enum")
            && !allowed.contains(value)
        {
            return Err(format!("{path}: {value} not in {allowed:?}"));
        }
        if let (Some(Value::Object(props)), Value::Object(obj)) = (schema.get("properties"), value)
        {
            for (k, v) in obj {
                let sub = props
                    .get(k)
                    .ok_or_else(|| format!("{path}: {k} is not in the schema"))?;
                conforms(sub, v, &format!("{path}.{k}"))?;
            }
            if let Some(Value::Array(req)) = schema.get("required") {
                for r in req.iter().filter_map(Value::as_str) {
                    if !obj.contains_key(r) {
                        return Err(format!("{path}: required {r} missing"));
                    }
                }
            }
        }
        if let (Some(items), Value::Array(arr)) = (schema.get("items"), value) {
            for (i, v) in arr.iter().enumerate() {
                conforms(items, v, &format!("{path}[{i}]"))?;
            }
        }
        Ok(())
    }

    #[test]
    fn every_event_kind_conforms_to_the_event_schema() {
        let kinds = [
            EventKind::Started,
            EventKind::Transition {
                from: Phase::Close,
                to: Phase::Load,
                cause: Cause::FingersStopped,
            },
            EventKind::Contact {
                finger: 2,
                f_obs: 21.0,
            },
            EventKind::ClosedEmpty { finger: 1 },
            EventKind::GripTarget { f_des: 30.0 },
            EventKind::Settled,
            EventKind::Slip {
                magnitude: 3.0,
                threshold: 2.0,
                f_des: 40.0,
            },
            EventKind::TouchDown {
                cue: PlacementCue::Acceleration,
                value: 0.5,
            },
            EventKind::Released,
            EventKind::CommandIgnored {
                command: crate::controller::Command::Replace,
                phase: Phase::Open,
            },
        ];
        let schema = event_schema();
        for kind in kinds {
            let e = Event { time: 1.5, kind };
            let v = serde_json::to_value(e).unwrap();
            conforms(&schema, &v, "event").unwrap();
            let back: Event = serde_json::from_value(v).unwrap();
            assert_eq!(back, e);
        }
        // The schema's kind list is exactly the enum's.
        let listed = schema["properties"]["kind"]["enum"]
            .as_array()
            .unwrap()
            .len();
        assert_eq!(listed, 10);
    }

    #[test]
    fn a_cycle_record_conforms_to_the_cycle_schema() {
        let rec = CycleRecord {
            time: 0.25,
            fresh: true,
            phase: Phase::LiftHold,
            pressure_raw: vec![vec![1.0, 2.0], vec![3.0]],
            pressure_lowpass: vec![vec![1.0, 2.0], vec![3.0]],
            pressure_highpass: vec![vec![0.0, 0.1], vec![-0.2]],
            pressure_bandpass: vec![vec![0.0, 0.1], vec![-0.2]],
            f_obs: vec![2.0, 3.0],
            f_obs_highpass: vec![0.1, 0.2],
            f_obs_bandpass: vec![0.1, 0.2],
            f_des: vec![30.0, 30.0],
            u: vec![0.0, 0.1],
            target: vec![1.0, 1.1],
            accel: Some([0.0, 0.0, 9.81]),
            accel_highpass: None,
            slip_magnitude: 0.2,
            slip_threshold: 3.6,
            slip_bandpass: 0.2,
            command_mode: vec![CommandMode::Position, CommandMode::Velocity],
            command_value: vec![1.0, 1.2],
        };
        let v = serde_json::to_value(&rec).unwrap();
        conforms(&cycle_schema(), &v, "cycle").unwrap();
        let props = cycle_schema()["properties"].as_object().unwrap().len();
        assert_eq!(props, v.as_object().unwrap().len());
    }
}
