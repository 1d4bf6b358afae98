//! A scripted ReFlex-like hand for the controller's tests: a test double, not a simulation.
//!
//! Three fingers and a preshape motor; each finger's motor integrates velocity commands and
//! moves towards position commands at its speed limit. An object surface sits at a contact
//! angle per finger: past it, the pressure grows linearly with the penetration, spread over the
//! 14 TakkTile 2 sensors by a fixed profile. Scripted disturbances: a slip burst (a pressure
//! oscillation at the Nyquist frequency of the sampling rate) and a touch-down (a one-sample
//! acceleration spike).
//!
//! [`ScriptedHand::compliant`] makes the fingers' servos compliant instead: a finger stops at its
//! object surface, its motor's set point runs on (a position command, or a velocity command
//! integrated from where the finger was), and the pressure grows with the gap between the set
//! point and the surface, as a compliant position servo pushes on a rigid object.
#![allow(dead_code)]

use std::time::Instant;

use tactus_core::{
    ActuatorSpec, CommandMode, CoreError, Hand, HandCommand, HandReading, HandSpec, Imu, JointSpec,
    SensorScale, TactileLayout,
};

pub const SENSORS: usize = 14;
pub const NEWTONS_PER_COUNT: f64 = 0.01;
/// Counts per radian of penetration at the profile's peak.
pub const STIFFNESS: f64 = 400.0;
const PROFILE: [f64; SENSORS] = [
    0.1, 0.3, 0.7, 1.0, 0.6, 0.2, 0.05, 0.0, 0.0, 0.1, 0.2, 0.1, 0.0, 0.0,
];

pub fn reflex_spec(sensor_rate_hz: f64, has_imu: bool) -> HandSpec {
    let motor = |name: &str| ActuatorSpec {
        name: name.into(),
        lower: 0.0,
        upper: std::f64::consts::PI,
        max_velocity: 3.0,
        max_effort: 1.0,
    };
    HandSpec {
        name: "scripted_reflex2".into(),
        joints: (1..=3)
            .map(|i| JointSpec {
                name: format!("finger{i}_proximal"),
                lower: 0.0,
                upper: std::f64::consts::PI,
            })
            .collect(),
        actuators: vec![
            motor("finger1_motor"),
            motor("finger2_motor"),
            motor("finger3_motor"),
            ActuatorSpec {
                upper: 1.6,
                ..motor("preshape_motor")
            },
        ],
        tactile: (1..=3)
            .map(|i| TactileLayout {
                name: format!("finger{i}"),
                width: 1,
                length: SENSORS,
                pitch: [0.008, 0.008],
                scale: SensorScale {
                    newtons_per_count: NEWTONS_PER_COUNT,
                    max_count: 255,
                },
            })
            .collect(),
        has_imu,
        sensor_rate_hz,
    }
}

/// When the scripted disturbances happen (hand time, s).
#[derive(Debug, Clone, Copy)]
pub struct Script {
    /// Contact angle of each finger's object surface (rad); beyond pi there is no object.
    pub contact: [f64; 3],
    /// Start and length of the slip burst, and its amplitude (counts).
    pub slip: Option<(f64, f64, f64)>,
    /// Time and size (m/s^2) of the touch-down spike.
    pub touch_down: Option<(f64, f64)>,
    /// An object sliding along the fingers: start, length (s) and speed (sensor pitches a
    /// sample) at which the pressure profile moves along every finger's cells; it stays where
    /// the slide left it.
    pub slide: Option<(f64, f64, f64)>,
    /// A contact that opens for two samples of every three while the finger still presses
    /// (the reading drops to nothing): start and length (s).
    pub dropout: Option<(f64, f64)>,
}

impl Default for Script {
    fn default() -> Self {
        Self {
            contact: [1.0, 1.1, 0.9],
            slip: Some((2.0, 0.5, 60.0)),
            touch_down: Some((3.5, 3.0)),
            slide: None,
            dropout: None,
        }
    }
}

pub struct ScriptedHand {
    pub spec: HandSpec,
    pub script: Script,
    pub q: [f64; 4],
    mode: [CommandMode; 4],
    value: [f64; 4],
    pub time: f64,
    dt: f64,
    wall: Option<(Instant, f64)>,
    scratch: HandCommand,
    pub commands: u64,
    /// Servo set point of each motor in compliant mode (`None`: rigid fingers).
    pub servo: Option<[f64; 4]>,
}

impl ScriptedHand {
    pub fn new(sensor_rate_hz: f64, script: Script) -> Self {
        let spec = reflex_spec(sensor_rate_hz, true);
        Self {
            scratch: HandCommand::for_spec(&spec),
            spec,
            script,
            q: [0.2, 0.2, 0.2, 0.5],
            mode: [CommandMode::Position; 4],
            value: [0.2, 0.2, 0.2, 0.5],
            time: 0.0,
            dt: 1.0 / sensor_rate_hz,
            wall: None,
            commands: 0,
            servo: None,
        }
    }

    /// Compliant servos (see the module's doc).
    pub fn compliant(mut self) -> Self {
        self.servo = Some(self.q);
        self
    }

    /// The angle the pressure of finger `i` grows with past its surface.
    fn pushing_angle(&self, i: usize) -> f64 {
        self.servo.map_or(self.q[i], |s| s[i])
    }

    /// The hand keeps its own time from the wall clock (for realtime runs), sampled at its
    /// sensor period.
    pub fn on_wall_clock(mut self) -> Self {
        self.wall = Some((Instant::now(), 0.0));
        self
    }

    /// Moves the motors on by `dt` seconds under the last command.
    pub fn advance(&mut self, dt: f64) {
        if let Some(servo) = self.servo.as_mut() {
            for (k, s) in servo.iter_mut().enumerate() {
                let a = &self.spec.actuators[k];
                *s = match self.mode[k] {
                    CommandMode::Velocity => *s + self.value[k] * dt,
                    CommandMode::Position => self.value[k],
                    CommandMode::Torque => *s,
                }
                .clamp(a.lower, a.upper);
                let surface = self.script.contact.get(k).copied().unwrap_or(f64::INFINITY);
                self.q[k] = s.min(surface);
            }
            self.time += dt;
            return;
        }
        for k in 0..4 {
            let a = &self.spec.actuators[k];
            self.q[k] = match self.mode[k] {
                CommandMode::Velocity => self.q[k] + self.value[k] * dt,
                CommandMode::Position => {
                    let step = (self.value[k] - self.q[k])
                        .clamp(-a.max_velocity * dt, a.max_velocity * dt);
                    self.q[k] + step
                }
                CommandMode::Torque => self.q[k],
            }
            .clamp(a.lower, a.upper);
        }
        self.time += dt;
    }

    /// Peak pressure of finger `i` (counts) at the current state, before the sensor rounds it.
    pub fn peak_counts(&self, i: usize) -> f64 {
        if let Some((start, len)) = self.script.dropout
            && self.time >= start
            && self.time < start + len
            && ((self.time - start) / self.dt).round() as i64 % 3 != 0
        {
            return 0.0;
        }
        let base = STIFFNESS * (self.pushing_angle(i) - self.script.contact[i]).max(0.0);
        let burst = match self.script.slip {
            Some((start, len, amp))
                if base > 0.0 && self.time >= start && self.time < start + len =>
            {
                // Alternating sign each sample: the Nyquist frequency of the sensor rate.
                let k = ((self.time - start) / self.dt).round() as i64;
                if k % 2 == 0 { amp } else { -amp }
            }
            _ => 0.0,
        };
        (base + burst).max(0.0)
    }

    /// How far the slide has moved the pressure profile (sensor pitches).
    fn slide_offset(&self) -> f64 {
        match self.script.slide {
            Some((start, len, speed)) if self.time >= start => {
                (self.time.min(start + len) - start) / self.dt * speed
            }
            _ => 0.0,
        }
    }

    /// The pressure profile at cell `j`, moved `offset` pitches distally (linear between
    /// cells, zero past the ends).
    fn profile(j: usize, offset: f64) -> f64 {
        let x = j as f64 - offset;
        if x < 0.0 {
            return 0.0;
        }
        let (k, frac) = (x.floor() as usize, x.fract());
        let at = |k: usize| PROFILE.get(k).copied().unwrap_or(0.0);
        at(k) * (1.0 - frac) + at(k + 1) * frac
    }

    fn accel(&self) -> [f64; 3] {
        let mut a = [0.0, 0.0, 9.81];
        if let Some((t, size)) = self.script.touch_down
            && (self.time - t).abs() < self.dt / 2.0
        {
            a[2] += size;
        }
        a
    }
}

impl Hand for ScriptedHand {
    fn spec(&self) -> &HandSpec {
        &self.spec
    }

    fn read(&mut self, reading: &mut HandReading) -> Result<(), CoreError> {
        if let Some((origin, last)) = self.wall {
            // Sample at the sensor period on the wall clock.
            let now = origin.elapsed().as_secs_f64();
            let k = (now / self.dt).floor();
            let t = k * self.dt;
            if t > last {
                self.advance(t - self.time);
                self.time = t;
                self.wall = Some((origin, t));
            }
        }
        reading.time = self.time;
        reading.tactile.time = self.time;
        for i in 0..3 {
            let peak = self.peak_counts(i);
            let offset = self.slide_offset();
            for (j, c) in reading.tactile.arrays[i].cells_mut().iter_mut().enumerate() {
                // The hand reports raw counts, rounded and saturating.
                *c = (peak * Self::profile(j, offset)).round().clamp(0.0, 255.0);
            }
            reading.joints.position[i] = self.q[i];
        }
        reading.actuators.position.copy_from_slice(&self.q);
        reading.imu = Some(Imu {
            linear_acceleration: self.accel(),
        });
        Ok(())
    }

    fn command(&mut self, command: &HandCommand) -> Result<(), CoreError> {
        if command.mode.len() != 4 || command.value.len() != 4 {
            return Err(CoreError::Dimension {
                what: "command".into(),
                expected: 4,
                got: command.value.len(),
            });
        }
        // Validated in a preallocated copy, so commanding allocates nothing.
        self.scratch.mode.copy_from_slice(&command.mode);
        self.scratch.value.copy_from_slice(&command.value);
        self.scratch.validate_and_clamp(&self.spec)?;
        if let Some(servo) = self.servo.as_mut() {
            for (k, s) in servo.iter_mut().enumerate() {
                // A velocity command starts from where the finger is.
                if self.scratch.mode[k] == CommandMode::Velocity
                    && self.mode[k] != CommandMode::Velocity
                {
                    *s = self.q[k];
                }
            }
        }
        self.mode.copy_from_slice(&self.scratch.mode);
        self.value.copy_from_slice(&self.scratch.value);
        self.commands += 1;
        Ok(())
    }
}
