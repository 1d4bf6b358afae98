//! The ReFlex TakkTile hands of paper 003 (RightHand Robotics): three underactuated fingers,
//! one tendon motor each, and a preshape motor that spreads fingers 1 and 2 symmetrically;
//! finger 3 is the thumb. The physics is in `assets/hands/reflex_hand.xml` (shared by
//! `reflex1.xml` and `reflex2.xml`, whose header comments give the sources); this is how
//! Tactus drives and reads it.
use std::f64::consts::FRAC_PI_2;

use nalgebra::Vector3;
use tactus_core::SensorScale;

use super::{Axis, Closing, GraspMode, HandModel, Link, MotorModel, PadModel, PadSegment};

/// Which ReFlex: the first TakkTile hand (9 sensors a finger, no accelerometer) or the TakkTile 2
/// (14 sensors a finger, a palm accelerometer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Takktile {
    One,
    Two,
}

/// The TakkTile sensors' counts.
///
/// Each TakkTile sensor is an MPL115A2 MEMS barometer (10-bit pressure over 50-115 kPa, 63.5 Pa a
/// count, Freescale datasheet) cast in rubber, which turns a contact force on the rubber into a
/// pressure at the die. The ReFlex driver (RightHand Robotics `reflex-ros-pkg`, `reflex_driver2`)
/// reports each sensor as its raw value minus its unloaded offset, and paper 003 (section 2.4)
/// uses these as "values from 0 to 255"; the driver's default contact threshold is 20 counts.
/// Tenzer, Jentoft and Howe ("The Feel of MEMS Barometers", IEEE RAM 2014) describe the TakkTile
/// as resolving about 0.01 N and linear over a few newtons. No datasheet gives counts per newton
/// for the ReFlex's fingers, so Tactus takes 0.02 N a count: a sensor saturates at 255 counts =
/// 5.1 N, and the contact threshold is 0.4 N. Paper 003 (section 2.2) warns that simulated
/// pressures depend on exactly this calibration; every controller constant in counts inherits it.
pub const TAKKTILE_SCALE: SensorScale = SensorScale {
    newtons_per_count: 0.02,
    max_count: 255,
};

/// Sensors along a finger, proximal then distal (the TakkTile visualiser of `reflex-ros-pkg`:
/// 5 on the proximal link and 4 on the distal, 8 mm apart).
const PROXIMAL_SENSORS: usize = 5;
const PITCH: f64 = 0.008;
/// Width of a finger's pad (m): one sensor across.
const PAD_WIDTH: f64 = 0.014;

fn finger_pad(i: usize, version: Takktile) -> PadModel {
    const NAMES: [[&str; 5]; 3] = [
        [
            "finger1",
            "finger1_proximal_pad",
            "finger1_distal_pad",
            "finger1_side_a_pad",
            "finger1_side_b_pad",
        ],
        [
            "finger2",
            "finger2_proximal_pad",
            "finger2_distal_pad",
            "finger2_side_a_pad",
            "finger2_side_b_pad",
        ],
        [
            "finger3",
            "finger3_proximal_pad",
            "finger3_distal_pad",
            "finger3_side_a_pad",
            "finger3_side_b_pad",
        ],
    ];
    /// The rounded side edges of each finger's proximal and distal pads (see the MJCF's
    /// "Tactile pads"): the same rubber over the same sensors, so their force is the pad's.
    static EDGES: [[[&str; 2]; 2]; 3] = [
        [
            ["finger1_proximal_edge_a", "finger1_proximal_edge_b"],
            ["finger1_distal_edge_a", "finger1_distal_edge_b"],
        ],
        [
            ["finger2_proximal_edge_a", "finger2_proximal_edge_b"],
            ["finger2_distal_edge_a", "finger2_distal_edge_b"],
        ],
        [
            ["finger3_proximal_edge_a", "finger3_proximal_edge_b"],
            ["finger3_distal_edge_a", "finger3_distal_edge_b"],
        ],
    ];
    let [name, proximal, distal, side_a, side_b] = NAMES[i];
    let [proximal_edges, distal_edges] = &EDGES[i];
    let segment = |geom, length, pitch, edges: &'static [&'static str]| PadSegment {
        geom,
        width: 1,
        length,
        pitch: [PAD_WIDTH, pitch],
        edges,
    };
    let segments = match version {
        Takktile::One => vec![
            segment(proximal, PROXIMAL_SENSORS, PITCH, proximal_edges),
            segment(distal, 4, PITCH, distal_edges),
        ],
        // The TakkTile 2: five normal-facing sensors on the distal link too, then two on each
        // side of the distal link (paper 003: the side sensors come after the normal-facing
        // ones). The exact layout is not in the sources Tactus could read; this one has the
        // documented count and order.
        Takktile::Two => vec![
            segment(proximal, PROXIMAL_SENSORS, PITCH, proximal_edges),
            segment(distal, 5, 0.007, distal_edges),
            segment(side_a, 2, PITCH, &[]),
            segment(side_b, 2, PITCH, &[]),
        ],
    };
    let length = segments.iter().map(|s| s.length).sum();
    PadModel {
        name,
        width: 1,
        length,
        pitch: [PAD_WIDTH, PITCH],
        scale: TAKKTILE_SCALE,
        segments,
    }
}

impl HandModel {
    /// A ReFlex TakkTile hand (paper 003): `reflex1` or `reflex2`.
    ///
    /// Motors `finger1_motor`..`finger3_motor` turn the tendon spools (0 = tendon released,
    /// rising as it is wound in; while the finger is free the spool angle equals the proximal
    /// angle), `preshape_motor` spreads fingers 1 and 2 (0 = parallel, opposite the thumb;
    /// pi/2 = facing each other). Sensed joints are the three proximal encoders, 0 (open) to
    /// pi (closed). Each finger is one tactile array of width 1: its sensors proximal to distal.
    pub fn reflex(version: Takktile) -> Self {
        let (name, file, accelerometer) = match version {
            Takktile::One => ("reflex1", "reflex1.xml", None),
            Takktile::Two => ("reflex2", "reflex2.xml", Some("palm_accelerometer")),
        };
        let motor = |name, joint| MotorModel {
            name,
            joint,
            // The ReFlex ROS interfaces cap finger speed at 3.5 rad/s.
            max_velocity: 3.5,
        };
        let close = Some(Closing {
            link: Link::Proximal,
            share: 1.0,
        });
        HandModel {
            name,
            file,
            palm_body: "reflex_palm",
            wrist_joint: "reflex_wrist",
            wrist_target: "wrist_target",
            joints: vec!["finger1_proximal", "finger2_proximal", "finger3_proximal"],
            motors: vec![
                motor("finger1_motor", "finger1_spool"),
                motor("finger2_motor", "finger2_spool"),
                motor("finger3_motor", "finger3_spool"),
                motor("preshape_motor", "finger1_preshape"),
            ],
            pads: (0..3).map(|i| finger_pad(i, version)).collect(),
            accelerometer,
            // Paper 003, section 3.1: the hand's messages arrive at 20 Hz at most.
            sensor_rate_hz: 20.0,
            // The Dynamixel MX-28 position servo, in joint-equivalent units (see the MJCF; its
            // torque is capped at the MX-28's 2.5 N m stall torque there). Its stiffness is not
            // published for the ReFlex; 0.5 N m/rad is a compliant servo, set by what Table 2.1's
            // gain implies: the thesis tuned K_F = 0.0036 rad a count on the real hand, so its
            // loop gain (K_F times counts per radian of command) was below about 2, which at
            // 0.02 N a count and a 60 mm lever is about 0.5 N m/rad. With a stiffer servo
            // (4 N m/rad was tried) one cycle's correction at that K_F swings a sensor from zero
            // to saturation and back. Critically damped with the spool's armature and the
            // finger's inertia.
            servo_kp: 0.5,
            servo_kd: 0.03,
            // Pinch: fingers 1 and 2 turned to face each other, the thumb held open.
            two: GraspMode {
                squeeze: Axis::X,
                preshape: vec![0.0, 0.0, 0.0, FRAC_PI_2],
                closing: vec![close, close, None, None],
                centre: Vector3::new(0.0, -0.0354, 0.06),
            },
            // Power grasp: the thumb against fingers 1 and 2, which stay parallel.
            three: GraspMode {
                squeeze: Axis::Y,
                preshape: vec![0.0; 4],
                closing: vec![close, close, close, None],
                centre: Vector3::new(0.0, 0.0, 0.06),
            },
        }
    }
}
