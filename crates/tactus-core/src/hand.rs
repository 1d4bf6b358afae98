//! What any hand, simulated or real, offers a controller.
//!
//! Skills (the stability predictor, the reflex, the tactile controller) talk to a hand only
//! through [`Hand`], so the code that runs against MuJoCo is the code that drives a real hand.
//! A hand declares its shape once in a [`HandSpec`]; readings and commands are preallocated from
//! it and then filled in place, so a control loop at 1 kHz never allocates.
use serde::{Deserialize, Serialize};

use crate::error::CoreError;
use crate::tactile::{TactileFrame, TactileLayout};

/// A sensed joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointSpec {
    /// Joint name, e.g. `finger1_proximal`.
    pub name: String,
    /// Lower limit (rad).
    pub lower: f64,
    /// Upper limit (rad).
    pub upper: f64,
}

/// A commandable motor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActuatorSpec {
    /// Actuator name, e.g. `finger1_motor`.
    pub name: String,
    /// Position range (rad) a position command may ask for.
    pub lower: f64,
    /// Upper end of the position range (rad).
    pub upper: f64,
    /// Largest speed a velocity command may ask for (rad/s).
    pub max_velocity: f64,
    /// Largest torque the motor delivers (N m).
    pub max_effort: f64,
}

/// Everything a controller needs to know about a hand before it runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandSpec {
    /// Hand model name, e.g. `sdh` or `reflex2`.
    pub name: String,
    /// Sensed joints, in reading order.
    pub joints: Vec<JointSpec>,
    /// Motors, in command order.
    pub actuators: Vec<ActuatorSpec>,
    /// Tactile pads, in reading order.
    pub tactile: Vec<TactileLayout>,
    /// Whether readings carry a palm accelerometer.
    pub has_imu: bool,
    /// Rate at which the hand delivers new sensor data (Hz).
    pub sensor_rate_hz: f64,
}

/// Positions (rad), velocities (rad/s) and efforts (N m) of a set of joints or motors.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

impl JointState {
    /// A zero state of `n` joints.
    pub fn zeros(n: usize) -> Self {
        Self {
            position: vec![0.0; n],
            velocity: vec![0.0; n],
            effort: vec![0.0; n],
        }
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether the state has no joints.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }
}

/// A palm accelerometer reading: linear acceleration (m/s^2) in the hand frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Imu {
    pub linear_acceleration: [f64; 3],
}

/// One reading of all of a hand's sensors, timestamped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandReading {
    /// Seconds since the hand started (the hand's clock, simulated or real).
    pub time: f64,
    /// Sensed joints, in the order of [`HandSpec::joints`].
    pub joints: JointState,
    /// Motor states, in the order of [`HandSpec::actuators`].
    pub actuators: JointState,
    /// Tactile pads, in the order of [`HandSpec::tactile`].
    pub tactile: TactileFrame,
    /// Palm accelerometer, when the hand has one.
    pub imu: Option<Imu>,
}

impl HandReading {
    /// A zero reading shaped for `spec`, to be filled by [`Hand::read`].
    pub fn for_spec(spec: &HandSpec) -> Self {
        Self {
            time: 0.0,
            joints: JointState::zeros(spec.joints.len()),
            actuators: JointState::zeros(spec.actuators.len()),
            tactile: TactileFrame::zeros(&spec.tactile),
            imu: spec.has_imu.then(Imu::default),
        }
    }
}

fn copy_slice(what: &str, dst: &mut [f64], src: &[f64]) -> Result<(), CoreError> {
    if dst.len() != src.len() {
        return Err(CoreError::Dimension {
            what: what.into(),
            expected: dst.len(),
            got: src.len(),
        });
    }
    dst.copy_from_slice(src);
    Ok(())
}

impl JointState {
    /// Copies `src` into this same-sized state without allocating.
    pub fn copy_from(&mut self, what: &str, src: &JointState) -> Result<(), CoreError> {
        copy_slice(what, &mut self.position, &src.position)?;
        copy_slice(what, &mut self.velocity, &src.velocity)?;
        copy_slice(what, &mut self.effort, &src.effort)
    }
}

impl HandReading {
    /// Copies `src` into this reading of the same shape without allocating (a hand's held
    /// sample, a reading handed between threads). A shape mismatch is an error and leaves this
    /// reading partly overwritten.
    pub fn copy_from(&mut self, src: &HandReading) -> Result<(), CoreError> {
        self.time = src.time;
        self.joints.copy_from("joints", &src.joints)?;
        self.actuators.copy_from("motors", &src.actuators)?;
        self.tactile.time = src.tactile.time;
        if self.tactile.arrays.len() != src.tactile.arrays.len() {
            return Err(CoreError::Dimension {
                what: "tactile pads".into(),
                expected: self.tactile.arrays.len(),
                got: src.tactile.arrays.len(),
            });
        }
        for (d, s) in self.tactile.arrays.iter_mut().zip(&src.tactile.arrays) {
            copy_slice("tactile cells", d.cells_mut(), s.cells())?;
        }
        self.imu = src.imu;
        Ok(())
    }
}

/// How a motor is driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CommandMode {
    /// Target position (rad).
    Position,
    /// Target velocity (rad/s).
    Velocity,
    /// Torque (N m).
    Torque,
}

/// One command to every motor: a mode and a value each, and optionally a torque limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandCommand {
    pub mode: Vec<CommandMode>,
    pub value: Vec<f64>,
    /// Per motor, a torque limit to write (N m, in the motor's joint units), as a servo's
    /// torque-limit register takes one (a Dynamixel's Torque Limit, Protocol 1 control table
    /// address 34: a share of the stall torque that caps the output whatever the position
    /// error; ROBOTIS e-manual). `None` writes nothing: the limit the motor last took stays, and
    /// a hand starts at its motors' full torque. The hand quantises a limit to its register's
    /// units and clamps it to `[0, max_effort]`. Empty: no limit is written to any motor.
    #[serde(default, skip_serializing_if = "writes_no_limit")]
    pub torque_limit: Vec<Option<f64>>,
}

fn writes_no_limit(limits: &[Option<f64>]) -> bool {
    limits.iter().all(Option::is_none)
}

impl HandCommand {
    /// A command holding every motor of `spec` at position 0.
    pub fn for_spec(spec: &HandSpec) -> Self {
        let n = spec.actuators.len();
        Self {
            mode: vec![CommandMode::Position; n],
            value: vec![0.0; n],
            torque_limit: vec![None; n],
        }
    }

    /// The torque limit the command writes to motor `i` (N m), if it writes one.
    pub fn limit(&self, i: usize) -> Option<f64> {
        self.torque_limit.get(i).copied().flatten()
    }

    /// Writes torque limit `limit` (N m) to motor `i` with this command, or nothing with
    /// `None`. The first limit written sizes the limits to the command's motors.
    pub fn set_limit(&mut self, i: usize, limit: Option<f64>) {
        if self.torque_limit.len() != self.mode.len() {
            if limit.is_none() && self.torque_limit.is_empty() {
                return;
            }
            self.torque_limit.resize(self.mode.len(), None);
        }
        self.torque_limit[i] = limit;
    }

    /// Sets motor `i`.
    pub fn set(&mut self, i: usize, mode: CommandMode, value: f64) {
        self.mode[i] = mode;
        self.value[i] = value;
    }

    /// Copies `src` into this command of the same length without allocating.
    pub fn copy_from(&mut self, src: &HandCommand) -> Result<(), CoreError> {
        if self.mode.len() != src.mode.len() {
            return Err(CoreError::Dimension {
                what: "command modes".into(),
                expected: self.mode.len(),
                got: src.mode.len(),
            });
        }
        self.mode.copy_from_slice(&src.mode);
        copy_slice("command values", &mut self.value, &src.value)?;
        // Allocates only the first time a source carries limits.
        self.torque_limit.clear();
        self.torque_limit.extend_from_slice(&src.torque_limit);
        Ok(())
    }

    /// Checks the command against `spec` and clamps every value into its motor's limits, in
    /// place. Wrong length or a non-finite value is an error (a hand never acts on it);
    /// out-of-range values are clamped, as hand drivers do.
    pub fn validate_and_clamp(&mut self, spec: &HandSpec) -> Result<(), CoreError> {
        let n = spec.actuators.len();
        if self.mode.len() != n || self.value.len() != n {
            return Err(CoreError::Dimension {
                what: format!("command to hand {}", spec.name),
                expected: n,
                got: self.value.len().min(self.mode.len()),
            });
        }
        if !self.torque_limit.is_empty() && self.torque_limit.len() != n {
            return Err(CoreError::Dimension {
                what: format!("torque limits to hand {}", spec.name),
                expected: n,
                got: self.torque_limit.len(),
            });
        }
        for (i, (l, a)) in self
            .torque_limit
            .iter_mut()
            .zip(&spec.actuators)
            .enumerate()
        {
            if let Some(l) = l {
                if l.is_nan() {
                    return Err(CoreError::NonFinite {
                        what: format!("torque limit to {} of hand {}", a.name, spec.name),
                        index: i,
                        value: *l,
                    });
                }
                *l = l.clamp(0.0, a.max_effort);
            }
        }
        for (i, ((v, m), a)) in self
            .value
            .iter_mut()
            .zip(&self.mode)
            .zip(&spec.actuators)
            .enumerate()
        {
            if !v.is_finite() {
                return Err(CoreError::NonFinite {
                    what: format!("command to {} of hand {}", a.name, spec.name),
                    index: i,
                    value: *v,
                });
            }
            *v = match m {
                CommandMode::Position => v.clamp(a.lower, a.upper),
                CommandMode::Velocity => v.clamp(-a.max_velocity, a.max_velocity),
                CommandMode::Torque => v.clamp(-a.max_effort, a.max_effort),
            };
        }
        Ok(())
    }
}

/// A hand a skill can drive.
///
/// Implementations fill buffers in place: [`Hand::read`] writes into a [`HandReading`] made by
/// [`HandReading::for_spec`], so a control loop allocates nothing per cycle.
pub trait Hand {
    /// The hand's joints, motors, pads and rates.
    fn spec(&self) -> &HandSpec;

    /// Writes the newest reading of every sensor into `reading`.
    fn read(&mut self, reading: &mut HandReading) -> Result<(), CoreError>;

    /// Sends a command to the motors. The hand validates it against its spec: wrong length and
    /// non-finite values are errors, out-of-range values are clamped.
    fn command(&mut self, command: &HandCommand) -> Result<(), CoreError>;

    /// The host's clock (s, on the origin of [`HandReading::time`]) at which the newest
    /// reading is being used, when the hand knows it: a real driver stamps arrivals on the
    /// host's monotonic clock, a simulation knows its own time. A reading older than its
    /// latency can be noticed only against it. `None`: the hand keeps no such clock.
    fn clock(&self) -> Option<f64> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> HandSpec {
        HandSpec {
            name: "test".into(),
            joints: vec![],
            actuators: vec![ActuatorSpec {
                name: "m".into(),
                lower: 0.0,
                upper: 1.0,
                max_velocity: 2.0,
                max_effort: 0.5,
            }],
            tactile: vec![],
            has_imu: true,
            sensor_rate_hz: 20.0,
        }
    }

    #[test]
    fn commands_are_clamped_and_checked() {
        let s = spec();
        let mut c = HandCommand::for_spec(&s);
        c.set(0, CommandMode::Velocity, -5.0);
        c.validate_and_clamp(&s).unwrap();
        assert_eq!(c.value[0], -2.0);
        c.set(0, CommandMode::Position, f64::NAN);
        assert!(matches!(
            c.validate_and_clamp(&s),
            Err(CoreError::NonFinite { .. })
        ));
        let mut short = HandCommand {
            mode: vec![],
            value: vec![],
            torque_limit: vec![],
        };
        assert!(matches!(
            short.validate_and_clamp(&s),
            Err(CoreError::Dimension { .. })
        ));
    }

    #[test]
    fn torque_limits_are_clamped_checked_and_copied() {
        let s = spec();
        let mut c = HandCommand::for_spec(&s);
        assert_eq!(c.limit(0), None, "a plain command writes no limit");
        let mut literal = HandCommand {
            mode: c.mode.clone(),
            value: c.value.clone(),
            torque_limit: vec![],
        };
        literal.set_limit(0, None);
        assert!(literal.torque_limit.is_empty());
        literal.set_limit(0, Some(0.1));
        assert_eq!(literal.limit(0), Some(0.1));
        c.set_limit(0, Some(9.0));
        c.validate_and_clamp(&s).unwrap();
        assert_eq!(c.limit(0), Some(0.5), "clamped to the stall torque");
        c.set_limit(0, Some(-1.0));
        c.validate_and_clamp(&s).unwrap();
        assert_eq!(c.limit(0), Some(0.0));
        c.set_limit(0, Some(f64::NAN));
        assert!(matches!(
            c.validate_and_clamp(&s),
            Err(CoreError::NonFinite { .. })
        ));
        c.set_limit(0, Some(0.25));
        let mut d = HandCommand::for_spec(&s);
        d.copy_from(&c).unwrap();
        assert_eq!(d.limit(0), Some(0.25));
        d.copy_from(&HandCommand::for_spec(&s)).unwrap();
        assert_eq!(
            d.limit(0),
            None,
            "a copy of a command without limits writes none"
        );
        let mut wrong = HandCommand::for_spec(&s);
        wrong.torque_limit = vec![None, None];
        assert!(matches!(
            wrong.validate_and_clamp(&s),
            Err(CoreError::Dimension { .. })
        ));
        // A command without limits serialises as it did before they existed.
        let json = serde_json::to_string(&HandCommand::for_spec(&s)).unwrap();
        assert!(!json.contains("torque_limit"), "{json}");
    }

    #[test]
    fn copies_keep_shape_and_refuse_mismatches() {
        let s = spec();
        let mut a = HandReading::for_spec(&s);
        a.time = 2.5;
        a.actuators.position[0] = 0.7;
        a.imu = Some(Imu {
            linear_acceleration: [0.0, 1.0, 9.8],
        });
        let mut b = HandReading::for_spec(&s);
        b.copy_from(&a).unwrap();
        assert_eq!(a, b);
        let mut other = s.clone();
        other.actuators.push(other.actuators[0].clone());
        let mut wrong = HandReading::for_spec(&other);
        assert!(wrong.copy_from(&a).is_err());
        let mut c = HandCommand::for_spec(&s);
        let mut d = HandCommand::for_spec(&s);
        d.set(0, CommandMode::Velocity, 1.0);
        c.copy_from(&d).unwrap();
        assert_eq!(c, d);
        assert!(HandCommand::for_spec(&other).copy_from(&d).is_err());
    }

    #[test]
    fn reading_is_shaped_by_spec() {
        let r = HandReading::for_spec(&spec());
        assert_eq!(r.actuators.len(), 1);
        assert!(r.imu.is_some());
    }
}
