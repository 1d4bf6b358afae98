//! The hand description file: its TOML schema and every check that can be made without the
//! MJCF (the MJCF's side is checked when a scene compiles, [`crate::Scene`]).
//!
//! The format is documented for users in `assets/hands/README.md`; the shipped hands
//! (`sdh.toml`, `reflex1.toml`, `reflex2.toml`) are worked examples. Unknown keys are refused, so
//! a misspelt key is an error that names it rather than a default silently used.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use serde::Deserialize;
use tactus_core::SensorScale;

use super::{
    Accelerometer, Axis, Closing, Coupling, Damping, Dynamixel, Encoder, GraspMode, HandModel,
    Link, MotorModel, PadModel, PadSegment, Servo, TactileSensor, TorqueRegister,
};
use crate::error::SimError;
use crate::tactile::{Readout, TactileParams};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HandFile {
    name: String,
    mjcf: PathBuf,
    summary: String,
    wrist: WristFile,
    limits: LimitsFile,
    servos: BTreeMap<String, ServoFile>,
    joints: Vec<JointFile>,
    encoders: Option<EncoderFile>,
    motors: Vec<MotorFile>,
    #[serde(default)]
    couplings: Vec<CouplingFile>,
    sensors: BTreeMap<String, SensorFile>,
    pad_model: PadModelFile,
    imu: Option<ImuFile>,
    tactile: Vec<ArrayFile>,
    modes: ModesFile,
}

/// `[pad_model]`: the rays' start behind the pad face, then the readout: `readout = "layer"`
/// alone, or `reach` and `patch_radius` for the elastic foundation (the default readout).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PadModelFile {
    probe_depth: f64,
    readout: Option<String>,
    reach: Option<f64>,
    patch_radius: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WristFile {
    palm: String,
    free_joint: String,
    target: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct LimitsFile {
    max_contact_force: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ServoFile {
    kp: Option<f64>,
    kd: Option<f64>,
    dynamixel: Option<DynamixelFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DynamixelFile {
    p_gain: f64,
    slope_unit_deg: f64,
    stall_torque: f64,
    no_load_speed_rpm: f64,
    gear_ratio: f64,
    torque_limit_units: Option<u16>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointFile {
    name: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EncoderFile {
    resolution: f64,
    noise: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MotorFile {
    name: String,
    joint: String,
    servo: String,
    max_velocity: f64,
    torque_limit: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CouplingFile {
    equality: Option<String>,
    tendon: Option<String>,
    what: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorFile {
    device: String,
    bits: u8,
    /// Force at the largest count; or give `newtons_per_count`.
    full_scale_newtons: Option<f64>,
    newtons_per_count: Option<f64>,
    noise_counts: f64,
    #[serde(default)]
    threshold_counts: u16,
    rate_hz: f64,
    latency_s: f64,
    #[serde(default)]
    jitter_s: f64,
    #[serde(default)]
    drop_probability: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ImuFile {
    accelerometer: String,
    noise: f64,
    #[serde(default)]
    bandwidth_hz: Option<f64>,
    #[serde(default)]
    resolution: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArrayFile {
    name: String,
    sensor: String,
    cells: [usize; 2],
    pitch: [f64; 2],
    segments: Vec<SegmentFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentFile {
    geom: String,
    cells: Option<[usize; 2]>,
    pitch: Option<[f64; 2]>,
    #[serde(default)]
    edges: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModesFile {
    two: Option<ModeFile>,
    three: Option<ModeFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModeFile {
    squeeze: AxisFile,
    centre: [f64; 3],
    preshape: BTreeMap<String, f64>,
    #[serde(default)]
    closing: BTreeMap<String, ClosingFile>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
enum AxisFile {
    X,
    Y,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "lowercase")]
enum LinkFile {
    Proximal,
    Distal,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ClosingFile {
    link: LinkFile,
    share: f64,
}

/// Checks on one file, each error naming the file and the key.
struct Checker<'a> {
    path: &'a Path,
}

impl Checker<'_> {
    fn err(&self, key: impl Into<String>, reason: impl Into<String>) -> SimError {
        SimError::HandFile {
            path: self.path.to_path_buf(),
            key: key.into(),
            reason: reason.into(),
        }
    }

    fn positive(&self, key: &str, v: f64) -> Result<f64, SimError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("{v} is not a positive, finite number")))
        }
    }

    fn non_negative(&self, key: &str, v: f64) -> Result<f64, SimError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(key, format!("{v} is not a finite number >= 0")))
        }
    }

    fn finite(&self, key: &str, v: &[f64]) -> Result<(), SimError> {
        match v.iter().find(|x| !x.is_finite()) {
            Some(x) => Err(self.err(key, format!("{x} is not finite"))),
            None => Ok(()),
        }
    }

    fn name(&self, key: &str, v: &str) -> Result<String, SimError> {
        if v.trim().is_empty() {
            Err(self.err(key, "is empty"))
        } else if v.contains('\0') {
            Err(self.err(key, format!("{v:?} holds a NUL character")))
        } else {
            Ok(v.to_string())
        }
    }

    /// Refuses a second use of a name within one list.
    fn unique<'n>(
        &self,
        key: &str,
        names: impl IntoIterator<Item = &'n str>,
    ) -> Result<(), SimError> {
        let mut seen = std::collections::BTreeSet::new();
        for (i, n) in names.into_iter().enumerate() {
            if !seen.insert(n) {
                return Err(self.err(format!("{key}[{i}]"), format!("{n:?} is listed twice")));
            }
        }
        Ok(())
    }
}

/// Reads and checks a hand description file.
pub fn load(path: &Path) -> Result<HandModel, SimError> {
    let text = std::fs::read_to_string(path).map_err(|e| SimError::File {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    parse(&text, path)
}

/// Parses and checks a description from TOML text; `path` names it in errors and anchors the
/// MJCF's relative path.
pub fn parse(text: &str, path: &Path) -> Result<HandModel, SimError> {
    let c = Checker { path };
    let f: HandFile = toml::from_str(text).map_err(|e| {
        let key = e.span().map_or(String::new(), |s| {
            let line = text[..s.start.min(text.len())].lines().count().max(1);
            format!("line {line}")
        });
        c.err(key, e.message().to_string())
    })?;
    let name = c.name("name", &f.name)?;
    if !name
        .chars()
        .all(|ch| ch.is_ascii_alphanumeric() || ch == '_' || ch == '-')
    {
        return Err(c.err(
            "name",
            format!("{name:?} may hold only letters, digits, _ and -"),
        ));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let mjcf = dir.join(&f.mjcf);
    if !mjcf.is_file() {
        return Err(c.err("mjcf", format!("{} is not a file", mjcf.display())));
    }
    let max_contact_force = c.positive("limits.max_contact_force", f.limits.max_contact_force)?;
    let mut servos = BTreeMap::new();
    for (k, s) in &f.servos {
        servos.insert(k.as_str(), servo(&c, k, s)?);
    }
    if f.joints.is_empty() {
        return Err(c.err("joints", "a hand needs at least one sensed joint"));
    }
    let joints = f
        .joints
        .iter()
        .enumerate()
        .map(|(i, j)| c.name(&format!("joints[{i}].name"), &j.name))
        .collect::<Result<Vec<_>, _>>()?;
    c.unique("joints", joints.iter().map(String::as_str))?;
    let encoder = match &f.encoders {
        Some(e) => Some(Encoder {
            resolution: c.non_negative("encoders.resolution", e.resolution)?,
            noise: c.non_negative("encoders.noise", e.noise)?,
        }),
        None => None,
    };
    if f.motors.is_empty() {
        return Err(c.err("motors", "a hand needs at least one motor"));
    }
    let mut motors = Vec::with_capacity(f.motors.len());
    for (i, m) in f.motors.iter().enumerate() {
        let key = |k: &str| format!("motors[{i}].{k}");
        let (servo, limit_register) = *servos.get(m.servo.as_str()).ok_or_else(|| {
            c.err(
                key("servo"),
                format!(
                    "no [servos.{}]; the file has: {}",
                    m.servo,
                    f.servos.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            )
        })?;
        motors.push(MotorModel {
            name: c.name(&key("name"), &m.name)?,
            joint: c.name(&key("joint"), &m.joint)?,
            servo,
            max_velocity: c.positive(&key("max_velocity"), m.max_velocity)?,
            torque_limit: c.positive(&key("torque_limit"), m.torque_limit)?,
            limit_register,
        });
    }
    c.unique("motors", motors.iter().map(|m| m.name.as_str()))?;
    let couplings = f
        .couplings
        .iter()
        .enumerate()
        .map(|(i, k)| match (&k.equality, &k.tendon) {
            (Some(e), None) => Ok(Coupling::Equality {
                name: c.name(&format!("couplings[{i}].equality"), e)?,
                what: k.what.clone(),
            }),
            (None, Some(t)) => Ok(Coupling::Tendon {
                name: c.name(&format!("couplings[{i}].tendon"), t)?,
                what: k.what.clone(),
            }),
            _ => Err(c.err(
                format!("couplings[{i}]"),
                "give exactly one of `equality` and `tendon`",
            )),
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut sensors = BTreeMap::new();
    for (k, s) in &f.sensors {
        sensors.insert(k.as_str(), sensor(&c, k, s)?);
    }
    let pad_params = pad_model(&c, &f.pad_model)?;
    let accelerometer = match &f.imu {
        Some(imu) => Some(Accelerometer {
            sensor: c.name("imu.accelerometer", &imu.accelerometer)?,
            noise: c.non_negative("imu.noise", imu.noise)?,
            bandwidth_hz: match imu.bandwidth_hz {
                Some(b) => Some(c.positive("imu.bandwidth_hz", b)?),
                None => None,
            },
            resolution: c.non_negative("imu.resolution", imu.resolution)?,
        }),
        None => None,
    };
    if f.tactile.is_empty() {
        return Err(c.err("tactile", "a hand needs at least one tactile array"));
    }
    let pads = f
        .tactile
        .iter()
        .enumerate()
        .map(|(i, a)| array(&c, i, a, &sensors))
        .collect::<Result<Vec<_>, _>>()?;
    c.unique("tactile", pads.iter().map(|p| p.name.as_str()))?;
    let sensor_rate_hz = pads[0].sensor.rate_hz;
    if let Some((i, p)) = pads
        .iter()
        .enumerate()
        .find(|(_, p)| p.sensor.rate_hz != sensor_rate_hz)
    {
        return Err(c.err(
            format!("tactile[{i}].sensor"),
            format!(
                "sensor {} delivers at {} Hz, the first array's at {sensor_rate_hz} Hz: the \
                 hand's driver delivers one frame of every array at one rate",
                p.sensor.key, p.sensor.rate_hz
            ),
        ));
    }
    let names: Vec<&str> = motors.iter().map(|m| m.name.as_str()).collect();
    let mode = |key: &str, m: &Option<ModeFile>| {
        m.as_ref()
            .map(|m| grasp_mode(&c, key, m, &names))
            .transpose()
    };
    let two = mode("modes.two", &f.modes.two)?;
    let three = mode("modes.three", &f.modes.three)?;
    if two.is_none() && three.is_none() {
        return Err(c.err("modes", "give [modes.two], [modes.three] or both"));
    }
    Ok(HandModel {
        name,
        summary: f.summary,
        description: path.to_path_buf(),
        mjcf,
        palm_body: c.name("wrist.palm", &f.wrist.palm)?,
        wrist_joint: c.name("wrist.free_joint", &f.wrist.free_joint)?,
        wrist_target: c.name("wrist.target", &f.wrist.target)?,
        joints,
        encoder,
        motors,
        couplings,
        pads,
        accelerometer,
        sensor_rate_hz,
        max_contact_force,
        pad_params,
        two,
        three,
    })
}

fn sensor(c: &Checker<'_>, k: &str, s: &SensorFile) -> Result<TactileSensor, SimError> {
    let key = |n: &str| format!("sensors.{k}.{n}");
    if !(1..=16).contains(&s.bits) {
        return Err(c.err(key("bits"), format!("{} is not in 1..=16", s.bits)));
    }
    let max_count = u16::MAX >> (16 - s.bits);
    let newtons_per_count = match (s.full_scale_newtons, s.newtons_per_count) {
        (Some(fs), None) => c.positive(&key("full_scale_newtons"), fs)? / f64::from(max_count),
        (None, Some(n)) => c.positive(&key("newtons_per_count"), n)?,
        _ => {
            return Err(c.err(
                key("full_scale_newtons"),
                "give exactly one of `full_scale_newtons` and `newtons_per_count`",
            ));
        }
    };
    if s.threshold_counts > max_count {
        return Err(c.err(
            key("threshold_counts"),
            format!(
                "{} is above the sensor's largest count {max_count}",
                s.threshold_counts
            ),
        ));
    }
    Ok(TactileSensor {
        key: k.to_string(),
        device: s.device.clone(),
        scale: SensorScale {
            newtons_per_count,
            max_count,
        },
        noise_counts: c.non_negative(&key("noise_counts"), s.noise_counts)?,
        threshold_counts: s.threshold_counts,
        rate_hz: c.positive(&key("rate_hz"), s.rate_hz)?,
        latency_s: c.non_negative(&key("latency_s"), s.latency_s)?,
        jitter_s: c.non_negative(&key("jitter_s"), s.jitter_s)?,
        drop_probability: {
            let p = c.non_negative(&key("drop_probability"), s.drop_probability)?;
            if p >= 1.0 {
                return Err(c.err(
                    key("drop_probability"),
                    format!("{p}: a sensor that drops every frame delivers nothing"),
                ));
            }
            p
        },
    })
}

fn array(
    c: &Checker<'_>,
    i: usize,
    a: &ArrayFile,
    sensors: &BTreeMap<&str, TactileSensor>,
) -> Result<PadModel, SimError> {
    let key = |n: &str| format!("tactile[{i}].{n}");
    let sensor = sensors.get(a.sensor.as_str()).cloned().ok_or_else(|| {
        c.err(
            key("sensor"),
            format!(
                "no [sensors.{}]; the file has: {}",
                a.sensor,
                sensors.keys().copied().collect::<Vec<_>>().join(", ")
            ),
        )
    })?;
    let [width, length] = a.cells;
    if width == 0 || length == 0 {
        return Err(c.err(key("cells"), format!("{:?} has no cells", a.cells)));
    }
    for (k, p) in a.pitch.iter().enumerate() {
        c.positive(&format!("{}[{k}]", key("pitch")), *p)?;
    }
    if a.segments.is_empty() {
        return Err(c.err(key("segments"), "an array needs at least one pad geom"));
    }
    let single = a.segments.len() == 1;
    let mut segments = Vec::with_capacity(a.segments.len());
    for (s, seg) in a.segments.iter().enumerate() {
        let skey = |n: &str| format!("tactile[{i}].segments[{s}].{n}");
        let cells = match (seg.cells, single) {
            (Some(cells), _) => cells,
            (None, true) => a.cells,
            (None, false) => {
                return Err(c.err(
                    skey("cells"),
                    "an array of several geoms gives each geom's cells",
                ));
            }
        };
        if cells[0] == 0 || cells[1] == 0 {
            return Err(c.err(skey("cells"), format!("{cells:?} has no cells")));
        }
        let pitch = seg.pitch.unwrap_or(a.pitch);
        for (k, p) in pitch.iter().enumerate() {
            c.positive(&format!("{}[{k}]", skey("pitch")), *p)?;
        }
        let edges = seg
            .edges
            .iter()
            .enumerate()
            .map(|(e, n)| c.name(&format!("{}[{e}]", skey("edges")), n))
            .collect::<Result<Vec<_>, _>>()?;
        segments.push(PadSegment {
            geom: c.name(&skey("geom"), &seg.geom)?,
            width: cells[0],
            length: cells[1],
            pitch,
            edges,
        });
    }
    let sum: usize = segments.iter().map(|s| s.width * s.length).sum();
    if sum != width * length {
        return Err(c.err(
            key("segments"),
            format!(
                "the geoms carry {sum} cells, the array's cells = {:?} are {}",
                a.cells,
                width * length
            ),
        ));
    }
    Ok(PadModel {
        name: c.name(&key("name"), &a.name)?,
        width,
        length,
        pitch: a.pitch,
        sensor,
        segments,
    })
}

fn grasp_mode(
    c: &Checker<'_>,
    key: &str,
    m: &ModeFile,
    motors: &[&str],
) -> Result<GraspMode, SimError> {
    c.finite(&format!("{key}.centre"), &m.centre)?;
    let unknown = |what: &str, name: &str| {
        c.err(
            format!("{key}.{what}.{name}"),
            format!("no motor {name:?}; the motors are: {}", motors.join(", ")),
        )
    };
    if let Some(n) = m.preshape.keys().find(|n| !motors.contains(&n.as_str())) {
        return Err(unknown("preshape", n));
    }
    if let Some(n) = m.closing.keys().find(|n| !motors.contains(&n.as_str())) {
        return Err(unknown("closing", n));
    }
    let mut preshape = Vec::with_capacity(motors.len());
    let mut closing = Vec::with_capacity(motors.len());
    for name in motors {
        let q = *m.preshape.get(*name).ok_or_else(|| {
            c.err(
                format!("{key}.preshape"),
                format!("gives no target for motor {name:?}: every motor needs one"),
            )
        })?;
        c.finite(&format!("{key}.preshape.{name}"), &[q])?;
        preshape.push(q);
        closing.push(match m.closing.get(*name) {
            Some(cl) => Some(Closing {
                link: match cl.link {
                    LinkFile::Proximal => Link::Proximal,
                    LinkFile::Distal => Link::Distal,
                },
                share: c.positive(&format!("{key}.closing.{name}.share"), cl.share)?,
            }),
            None => None,
        });
    }
    if closing.iter().all(Option::is_none) {
        return Err(c.err(format!("{key}.closing"), "no motor closes the hand"));
    }
    Ok(GraspMode {
        squeeze: match m.squeeze {
            AxisFile::X => Axis::X,
            AxisFile::Y => Axis::Y,
        },
        preshape,
        closing,
        centre: Vector3::from(m.centre),
    })
}

/// A servo given either as joint-unit gains (`kp`, `kd`) or as a Dynamixel in its e-manual's
/// terms (`dynamixel`), not both.
/// With the servo, its torque-limit register when the file gives one.
fn servo(c: &Checker, k: &str, s: &ServoFile) -> Result<(Servo, Option<TorqueRegister>), SimError> {
    let key = |f: &str| format!("servos.{k}.{f}");
    match (s.kp, s.kd, &s.dynamixel) {
        (Some(kp), Some(kd), None) => Ok((
            Servo {
                kp: c.positive(&key("kp"), kp)?,
                kd: c.non_negative(&key("kd"), kd)?,
                damping: Damping::InLoop,
            },
            None,
        )),
        (None, None, Some(d)) => {
            let d = Dynamixel {
                p_gain: c.positive(&key("dynamixel.p_gain"), d.p_gain)?,
                slope_unit_deg: c.positive(&key("dynamixel.slope_unit_deg"), d.slope_unit_deg)?,
                stall_torque: c.positive(&key("dynamixel.stall_torque"), d.stall_torque)?,
                no_load_speed_rpm: c
                    .positive(&key("dynamixel.no_load_speed_rpm"), d.no_load_speed_rpm)?,
                gear_ratio: c.positive(&key("dynamixel.gear_ratio"), d.gear_ratio)?,
                torque_limit_units: match d.torque_limit_units {
                    Some(0) => {
                        return Err(c.err(
                            key("dynamixel.torque_limit_units"),
                            "a torque-limit register needs at least one unit",
                        ));
                    }
                    u => u,
                },
            };
            Ok((d.servo(), d.torque_register()))
        }
        _ => Err(c.err(
            format!("servos.{k}"),
            "give either kp and kd (joint-unit gains) or dynamixel = { ... }, not both nor part",
        )),
    }
}

fn pad_model(c: &Checker, p: &PadModelFile) -> Result<TactileParams, SimError> {
    let probe_depth = c.positive("pad_model.probe_depth", p.probe_depth)?;
    let readout = match (p.readout.as_deref(), p.reach, p.patch_radius) {
        (None | Some("foundation"), Some(reach), Some(patch_radius)) => Readout::Foundation {
            reach: c.non_negative("pad_model.reach", reach)?,
            patch_radius: c.positive("pad_model.patch_radius", patch_radius)?,
        },
        (Some("layer"), None, None) => Readout::Layer,
        (None | Some("foundation"), ..) => {
            return Err(c.err(
                "pad_model",
                "the foundation readout needs both `reach` and `patch_radius`",
            ));
        }
        (Some("layer"), ..) => {
            return Err(c.err(
                "pad_model",
                "the layer readout takes no `reach` or `patch_radius` (its depth is the pad \
                 geom's thickness)",
            ));
        }
        (Some(other), ..) => {
            return Err(c.err(
                "pad_model.readout",
                format!("unknown readout {other:?}: \"foundation\" or \"layer\""),
            ));
        }
    };
    Ok(TactileParams {
        probe_depth,
        readout,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hands::BuiltinHand;

    fn sdh_text() -> (String, PathBuf) {
        let path = BuiltinHand::Sdh.path();
        (std::fs::read_to_string(&path).unwrap(), path)
    }

    fn error_of(text: &str) -> String {
        let (_, path) = sdh_text();
        parse(text, &path).unwrap_err().to_string()
    }

    #[test]
    fn the_shipped_files_read_as_their_hands() {
        let sdh = BuiltinHand::Sdh.load().unwrap();
        assert_eq!(sdh.pads.len(), 6);
        assert_eq!(sdh.pads.iter().map(PadModel::cells).sum::<usize>(), 486);
        assert_eq!(sdh.pads[0].sensor.scale.max_count, 4095);
        assert_eq!(sdh.pads[0].sensor.scale.newtons_per_count, 2.9 / 4095.0);
        assert_eq!(sdh.motors[2].torque_limit, 1.4);
        assert_eq!(sdh.sensor_rate_hz, 30.0);
        let r1 = BuiltinHand::Reflex1.load().unwrap();
        let r2 = BuiltinHand::Reflex2.load().unwrap();
        assert_eq!(r1.pads[0].cells(), 9);
        assert_eq!(r2.pads[0].cells(), 14);
        assert_eq!(r2.pads[0].sensor.scale.newtons_per_count, 0.02);
        assert_eq!(r2.pads[0].sensor.scale.max_count, 255);
        assert!(r1.accelerometer.is_none());
        assert_eq!(
            r2.accelerometer.as_ref().unwrap().sensor,
            "palm_accelerometer"
        );
        assert!(
            matches!(r2.pad_params.readout, Readout::Foundation { reach, .. } if reach == 0.003)
        );
    }

    #[test]
    fn the_reflex_servo_is_the_mx28_of_its_e_manual_in_joint_units() {
        let r2 = BuiltinHand::Reflex2.load().unwrap();
        let s = r2.motors[0].servo;
        // 2.5 N m over 1024 / 32 slope units of 0.293 degrees (9.38 degrees), times 1.42^2.
        assert!((s.kp - 30.81).abs() < 0.01, "{s:?}");
        // 2.5 N m over 55 rev/min (5.76 rad/s), times 1.42^2.
        assert!((s.kd - 0.8752).abs() < 0.001, "{s:?}");
        assert_eq!(s.damping, Damping::BackEmf);
        assert_eq!(r2.motors[0].torque_limit, 3.55);
        // A saturated servo: full torque at rest, less while it turns, none at no-load speed.
        let no_load = 55.0 * 1.42f64.recip() * std::f64::consts::TAU / 60.0;
        assert_eq!(s.torque(1.0, 0.0, 0.0, -3.55, 3.55), 3.55);
        let half = s.torque(1.0, 0.0, no_load / 2.0, -3.55, 3.55);
        assert!((half - 3.55 / 2.0).abs() < 0.01, "{half}");
        assert!(s.torque(1.0, 0.0, no_load, -3.55, 3.55).abs() < 0.01);
        // A controller's damping is inside the clamp: a saturated servo ignores its speed.
        let sdh = BuiltinHand::Sdh.load().unwrap().motors[0].servo;
        assert_eq!(sdh.damping, Damping::InLoop);
        assert_eq!(sdh.torque(1.0, 0.0, 0.5, -1.4, 1.4), 1.4);
    }

    #[test]
    fn a_servo_is_either_gains_or_a_dynamixel() {
        let (text, _) = sdh_text();
        let both = text.replacen(
            "kd = 1.0",
            "kd = 1.0\ndynamixel = { p_gain = 32.0, slope_unit_deg = 0.293, stall_torque = 2.5, no_load_speed_rpm = 55.0, gear_ratio = 1.0 }",
            1,
        );
        let e = error_of(&both);
        assert!(e.contains("servos.sdh") && e.contains("not both"), "{e}");
        let part = text.replacen("kd = 1.0", "", 1);
        assert!(error_of(&part).contains("servos.sdh"));
        let gain = text.replacen(
            "kp = 20.0",
            "dynamixel = { p_gain = 0.0, slope_unit_deg = 0.293, stall_torque = 2.5, no_load_speed_rpm = 55.0, gear_ratio = 1.0 }",
            1,
        )
        .replacen("kd = 1.0", "", 1);
        let e = error_of(&gain);
        assert!(e.contains("servos.sdh.dynamixel.p_gain"), "{e}");
    }

    #[test]
    fn a_pad_model_is_a_foundation_with_its_reach_or_a_layer_alone() {
        let (text, path) = sdh_text();
        let layer = text
            .replacen("reach = 0.001", "readout = \"layer\"", 1)
            .replacen("patch_radius = ", "# patch_radius = ", 1);
        let hand = parse(&layer, &path).unwrap();
        assert_eq!(hand.pad_params.readout, Readout::Layer);
        assert_eq!(hand.pad_params.probe_depth, 0.005);
        let both = text.replacen("reach = 0.001", "reach = 0.001\nreadout = \"layer\"", 1);
        let e = error_of(&both);
        assert!(e.contains("pad_model") && e.contains("no `reach`"), "{e}");
        let half = text.replacen("reach = 0.001", "", 1);
        let e = error_of(&half);
        assert!(e.contains("pad_model") && e.contains("needs both"), "{e}");
        let unknown = text.replacen("reach = 0.001", "reach = 0.001\nreadout = \"winkler\"", 1);
        let e = error_of(&unknown);
        assert!(
            e.contains("pad_model.readout") && e.contains("winkler"),
            "{e}"
        );
    }

    #[test]
    fn an_unknown_key_is_refused_with_its_name_and_line() {
        let (text, _) = sdh_text();
        let bad = text.replace("max_contact_force", "max_contact_forse");
        let e = error_of(&bad);
        assert!(e.contains("max_contact_forse") && e.contains("line"), "{e}");
    }

    #[test]
    fn a_nan_names_its_key() {
        let (text, _) = sdh_text();
        let bad = text.replacen("kp = 20.0", "kp = nan", 1);
        let e = error_of(&bad);
        assert!(e.contains("servos.sdh.kp") && e.contains("NaN"), "{e}");
    }

    #[test]
    fn the_driver_timing_is_read_and_checked() {
        let r2 = BuiltinHand::Reflex2.load().unwrap();
        let s = &r2.pads[0].sensor;
        assert_eq!(
            (s.latency_s, s.jitter_s, s.drop_probability),
            (0.01, 0.005, 0.01)
        );
        // Absent: no jitter, nothing lost.
        let sdh = BuiltinHand::Sdh.load().unwrap();
        assert_eq!(
            (
                sdh.pads[0].sensor.jitter_s,
                sdh.pads[0].sensor.drop_probability
            ),
            (0.0, 0.0)
        );
        let (text, _) = sdh_text();
        let with = |line: &str| {
            text.replacen(
                "latency_s = 0.033",
                &format!("latency_s = 0.033\n{line}"),
                1,
            )
        };
        let e = error_of(&with("drop_probability = 1.0"));
        assert!(e.contains("drop_probability"), "{e}");
        let e = error_of(&with("jitter_s = -0.001"));
        assert!(e.contains("jitter_s"), "{e}");
    }

    #[test]
    fn cell_counts_that_do_not_add_up_are_refused() {
        let (text, _) = sdh_text();
        let bad = text.replacen("cells = [6, 14]", "cells = [6, 15]", 1);
        // A single geom takes the array's cells: give it its own to make them disagree.
        let bad = bad.replacen(
            "segments = [{ geom = \"finger1_proximal_pad\" }]",
            "segments = [{ geom = \"finger1_proximal_pad\", cells = [6, 14] }]",
            1,
        );
        let e = error_of(&bad);
        assert!(
            e.contains("tactile[0].segments") && e.contains("84") && e.contains("90"),
            "{e}"
        );
    }

    #[test]
    fn a_mode_must_give_every_motor_a_preshape_and_know_its_motors() {
        let (text, _) = sdh_text();
        let bad = text.replacen("axis0 = 0.0, ", "", 1);
        let e = error_of(&bad);
        assert!(
            e.contains("modes.three.preshape") && e.contains("axis0"),
            "{e}"
        );
        let bad = text.replacen("axis0 = 0.0, ", "axis9 = 0.0, ", 1);
        let e = error_of(&bad);
        assert!(e.contains("modes.three.preshape.axis9"), "{e}");
    }

    #[test]
    fn references_to_missing_servos_sensors_and_files_are_named() {
        let (text, _) = sdh_text();
        let e = error_of(&text.replacen("servo = \"sdh\"", "servo = \"sdx\"", 1));
        assert!(e.contains("motors[0].servo") && e.contains("sdx"), "{e}");
        let e = error_of(&text.replacen("sensor = \"dsa9205\"", "sensor = \"dsa\"", 1));
        assert!(e.contains("tactile[0].sensor"), "{e}");
        let e = error_of(&text.replacen("mjcf = \"sdh.xml\"", "mjcf = \"nowhere.xml\"", 1));
        assert!(e.contains("mjcf") && e.contains("nowhere.xml"), "{e}");
        let e = error_of(&text.replacen("name = \"axis0\"", "name = \"finger1_distal\"", 1));
        assert!(e.contains("listed twice"), "{e}");
    }
}
