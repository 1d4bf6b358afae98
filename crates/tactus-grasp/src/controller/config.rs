//! The controller's parameters: paper 003's Table 2.1 as the defaults, every value configurable
//! and serde-able so it comes from `configs/controller.toml`.
//!
//! Units. Table 2.1 is in the ReFlex TakkTile's raw sensor units (pressures 0-255, so
//! `K_F = 0.0036` is radians per count and `dF-`, `dF+`, `eps_BP` are counts). A tactile cell
//! holds the sensor's raw count, as the hand reports it (quantised and saturating as the hardware
//! is); the controller works in counts throughout, so Table 2.1's numbers are used exactly as
//! printed. On a hand
//! whose sensor counts mean something else the constants must be retuned.
//! Accelerations are in m/s^2 times [`Sensing::accel_scale`], by default in g (the thesis does
//! not give the unit of `eps_a`; see that field).
use serde::{Deserialize, Serialize};

use crate::error::GraspError;
use crate::filters::{Band, check_band};

/// Standard gravity (m/s^2), the unit Tactus reads `eps_a` in (see [`Sensing::accel_scale`]).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Paper 003, Table 2.1, in the table's order. Pressures in sensor counts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Table21 {
    /// `dF-`: lower edge of the tolerance window on `F_des - F_obs` (counts).
    pub delta_f_minus: f64,
    /// `dF+`: upper edge of the tolerance window (counts).
    pub delta_f_plus: f64,
    /// `K_F`: proportional gain, finger angle change per count of error (rad / count).
    pub k_f: f64,
    /// `K_slip`: factor `F_des` is multiplied by when a slip is detected.
    pub k_slip: f64,
    /// `eps_slip`: Weber fraction; slip when `|F~_obs| > eps_slip |F_obs|`.
    pub eps_slip: f64,
    /// `eps_BP`: band-pass limit; slip only while `|F_obs,BP| < eps_BP` (counts).
    pub eps_bp: f64,
    /// `eps_a`: placement when `|a~| > eps_a` (see [`Sensing::accel_scale`] for the unit).
    pub eps_a: f64,
    /// `t_settle`: rest at the start of Lift & Hold before control resumes (s).
    pub t_settle: f64,
    /// `t_unload`: duration of the Unload ramp of `F_des` to zero (s).
    pub t_unload: f64,
    /// `v_close`: finger closing velocity in Close (rad/s).
    pub v_close: f64,
    /// `v_open`: finger velocity in Open (rad/s, negative opens).
    pub v_open: f64,
}

impl Default for Table21 {
    fn default() -> Self {
        Self {
            delta_f_minus: -5.0,
            delta_f_plus: 40.0,
            k_f: 0.0036,
            k_slip: 1.08,
            eps_slip: 1.0,
            eps_bp: 0.25,
            eps_a: 0.008,
            t_settle: 0.1,
            t_unload: 0.2,
            v_close: 1.2,
            v_open: -1.5,
        }
    }
}

/// Sensing and signal processing: the values the thesis uses but Table 2.1 does not list.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sensing {
    /// Rate at which new sensor samples arrive and the filters are designed for (Hz). Paper
    /// 003, section 3.1: the ReFlex hands deliver 20 Hz and the loop runs at 20 Hz.
    pub sample_rate_hz: f64,
    /// Low-pass cutoff of every pressure sensor (Hz). Paper 003, experiment A: 5 Hz "appears to
    /// be the best of our choices for noise filtering".
    pub pressure_lowpass_hz: f64,
    /// High-pass cutoff for the slip signal `F~` (Hz). Not given in the thesis; 5 Hz keeps the
    /// upper half of the band that 20 Hz sampling can represent. Note: at 20 Hz this high-pass
    /// and the 5 Hz low-pass are complementary (they add up to the input), so for pressures that
    /// are never negative `|F~_obs| <= |F_obs|`: Table 2.1's `eps_slip = 1` is then never
    /// exceeded, and the detector fires only at higher rates or with a lower `eps_slip`.
    pub pressure_highpass_hz: f64,
    /// Band-pass edges for the mid-range signal `F_BP` (Hz). Not given in the thesis; 1-5 Hz
    /// is the band of the controller's own grip-force changes, below the slip band.
    pub pressure_bandpass_hz: [f64; 2],
    /// High-pass cutoff for the acceleration disturbance `a~` (Hz). Paper 003, experiment B
    /// recommends 10-15 Hz, which is above the 10 Hz Nyquist limit of 20 Hz sampling; 5 Hz,
    /// the lowest cutoff of experiment B, is the default that works at 20 Hz.
    pub accel_highpass_hz: f64,
    /// Factor from m/s^2 to the unit of `eps_a`. The thesis gives `eps_a = 0.008` without a
    /// unit. Tactus reads it in g (the default, 1/9.80665: `eps_a` = 0.078 m/s^2), because in
    /// m/s^2 the threshold lies below the TakkTile 2's own accelerometer noise (BNO055: 150
    /// ug/sqrt(Hz), 0.0116 m/s^2 a sample and axis at its 62.5 Hz bandwidth; the high-passed
    /// norm over three axes is about 0.02 m/s^2), so every Replace would end at its first
    /// sample, before any touch-down; the thesis's detector evidently did not. Measured on the
    /// pick-and-place table (seed 1, 50 pringles cans, the improved controller, whose detector
    /// waits out the first 0.15 s of Replace): read in m/s^2 it let go early in 92% of trials
    /// and placed none successfully, read in g 8% and 84%. (The faithful detector, which does not
    /// wait, fires on the arm's own start of descent in either unit: 0.25 m/s^2 = 0.025 g.)
    /// 1.0 takes `eps_a` in m/s^2. (The thesis read the accelerometer through
    /// the packet slot of the BNO055's quaternion; if that slot scaled raw values as it scales
    /// a quaternion, 2^14 counts a unit and 100 counts per m/s^2, this factor would be
    /// 1/163.84 and `eps_a` about 1.3 m/s^2.)
    pub accel_scale: f64,
    /// Contact threshold of Close, on the low-passed per-finger maximum (counts). The thesis
    /// stops a finger when any sensor "has passed some nontrivial threshold set in the code
    /// base"; 20 counts is the ReFlex TakkTile 2 driver's default contact threshold.
    pub contact_threshold: f64,
    /// Length of the history whose maximum sets `F_des` on entering Load (s). Paper 003,
    /// section 2.4: "a five-second history".
    pub history_s: f64,
    /// A finger whose motor is within this of its closed limit has closed without contact (rad).
    pub limit_tolerance: f64,
    /// A finger whose motor is within this of its open limit is at rest (rad).
    pub rest_tolerance: f64,
}

impl Default for Sensing {
    fn default() -> Self {
        Self {
            sample_rate_hz: 20.0,
            pressure_lowpass_hz: 5.0,
            pressure_highpass_hz: 5.0,
            pressure_bandpass_hz: [1.0, 5.0],
            accel_highpass_hz: 5.0,
            accel_scale: 1.0 / STANDARD_GRAVITY,
            contact_threshold: 20.0,
            history_s: 5.0,
            limit_tolerance: 0.05,
            rest_tolerance: 0.05,
        }
    }
}

impl Sensing {
    /// The pressure low-pass band.
    pub fn lowpass(&self) -> Band {
        Band::LowPass {
            cutoff_hz: self.pressure_lowpass_hz,
        }
    }

    /// The pressure high-pass band (slip).
    pub fn highpass(&self) -> Band {
        Band::HighPass {
            cutoff_hz: self.pressure_highpass_hz,
        }
    }

    /// The pressure band-pass band (mid-range disturbances).
    pub fn bandpass(&self) -> Band {
        Band::BandPass {
            low_hz: self.pressure_bandpass_hz[0],
            high_hz: self.pressure_bandpass_hz[1],
        }
    }

    /// The acceleration high-pass band (placement).
    pub fn accel_highpass(&self) -> Band {
        Band::HighPass {
            cutoff_hz: self.accel_highpass_hz,
        }
    }
}

/// Which motor drives a finger and which pads are on it, by the names in the hand's
/// [`tactus_core::HandSpec`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FingerBinding {
    /// Name of the finger's motor (a [`tactus_core::ActuatorSpec::name`]).
    pub actuator: String,
    /// Names of the finger's pads (each a [`tactus_core::TactileLayout::name`]); the finger's
    /// row of `F` is the cells of all of them, in this order.
    pub pads: Vec<String>,
}

/// The fingers the controller drives, in the order of the rows of `F` (paper 003: finger 1 and
/// 2 side by side, finger 3 the thumb). Motors that are not a finger's (the ReFlex preshape)
/// are held where they were when the controller started.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HandBinding {
    pub fingers: Vec<FingerBinding>,
}

impl Default for HandBinding {
    /// The ReFlex hand's three fingers: motor `fingerN_motor`, pad `fingerN`.
    fn default() -> Self {
        Self {
            fingers: (1..=3)
                .map(|i| FingerBinding {
                    actuator: format!("finger{i}_motor"),
                    pads: vec![format!("finger{i}")],
                })
                .collect(),
        }
    }
}

/// How `F_des` responds to a detected slip in Lift & Hold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SlipResponse {
    /// Paper 003, section 2.4: `F_des *= K_slip` on every cycle a slip is detected.
    Paper,
    /// Tactus: the factor grows with how far the slip signal exceeds its threshold,
    /// `1 + (K_slip - 1) min(r, max_ratio)` with `r = |F~_obs| / (eps_slip |F_obs|)`, and after a
    /// response no further one for `refractory_s`, so the compensation does not compound with
    /// the loop rate (at 1 kHz the paper's rule multiplies `F_des` fifty times as often as at
    /// 20 Hz for the same slip).
    Adaptive { refractory_s: f64, max_ratio: f64 },
}

/// How placement is detected in Replace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PlacementDetector {
    /// Paper 003, section 2.4: a slip, or `|a~| > eps_a`.
    Paper,
    /// Tactus: the same cues, ignored for `blanking_s` after Replace begins, while the arm
    /// starts moving the object down (its start-up acceleration is not a touch-down).
    Blanked { blanking_s: f64 },
}

/// How the grip force is chosen once the fingers have closed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum GripLaw {
    /// Paper 003, section 2.4: `F_des` is the largest pressure of the history (times
    /// [`Variant::grip_margin`]) and only a slip raises it.
    Paper,
    /// Tactus: a grip that scales with the load felt, as people's does (Johansson and
    /// Westling 1984, Exp. Brain Res. 56: the grip rises with the load until slip stops, plus
    /// a safety margin, and follows the load's changes in parallel). See [`LoadCoupling`].
    LoadCoupled(LoadCoupling),
    /// Tactus: the load-coupled grip regulated on each finger's summed pressure, a target well
    /// below saturation, with a bounded step. See [`Regulation`].
    Regulated(Regulation),
    /// Tactus: the grip is the finger servos' torque limit (the MX-28's Torque Limit register),
    /// low while closing, raised in the probe lift while the object slips. See [`TorqueLimit`].
    TorqueLimited(TorqueLimit),
}

impl GripLaw {
    /// The load coupling of a grip that probes the load, if it does (the arm then lifts in
    /// stages and waits for [`crate::controller::EventKind::GripSecured`]).
    pub fn coupling(&self) -> Option<&LoadCoupling> {
        match self {
            GripLaw::Paper => None,
            GripLaw::LoadCoupled(l) => Some(l),
            GripLaw::Regulated(r) => Some(&r.coupling),
            GripLaw::TorqueLimited(t) => Some(&t.coupling),
        }
    }

    /// The torque limit of a grip held by one.
    pub fn torque_limit(&self) -> Option<&TorqueLimit> {
        match self {
            GripLaw::TorqueLimited(t) => Some(t),
            _ => None,
        }
    }
}

/// The constants of [`GripLaw::TorqueLimited`].
///
/// A position servo pressing on an object presses with its stiffness times the lead of its
/// command, up to its torque limit; a Dynamixel's Torque Limit register caps the output (the
/// PWM duty) whatever the lead (ROBOTIS e-manual, MX-28, control table address 34). The grip
/// then is the limit, not a pressure the pads must read: each engaged finger's command is kept
/// `lead_rad` ahead of its measured angle (more than the limit over the servo's stiffness), so
/// the servo presses at its limit, and the limit is what the controller sets. It closes at
/// `close_nm`, which also bounds the closing speed (the duty left after the motor's back-EMF),
/// holds at `grip_nm` from contact, and in the probe lift multiplies the limit by the
/// coupling's `raise` on every slip the coupling's cues see (and by the Weber slip's factor if
/// `weber_slip`), up to `max_nm`; secured, it is the probe's limit times `safety`, scaled with
/// the accelerometer's specific force in the carry. In Unload the limit falls to zero with
/// `F_des`, and the open hand gets its full torque back. The crush guard caps the limit where
/// a finger felt the object give: a finger that closed `guard_rad` past its angle at contact
/// while its largest cell rose `guard_counts` above its contact reading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TorqueLimit {
    /// Each finger motor's limit while it closes (N m, joint units).
    pub close_nm: f64,
    /// The limit from contact until the probe (N m) ...
    pub grip_nm: f64,
    /// ... times the other engaged fingers' number for this finger (a row of `F`), which
    /// presses against all of them (the ReFlex's thumb, 2).
    pub opposing: Option<usize>,
    /// The largest limit the probe and the carry may set (N m; a hand clamps to its stall
    /// torque).
    pub max_nm: f64,
    /// How far an engaged finger's command is kept ahead of its measured angle (rad).
    pub lead_rad: f64,
    /// Load ends once every engaged finger moved less than this since the last sample (rad),
    /// for [`Variant::stable_samples`] samples.
    pub settle_rad: f64,
    /// The crush guard: how far a finger may close past its angle at contact (rad) ...
    pub guard_rad: Option<f64>,
    /// ... while its largest cell rises this far above its contact reading (counts).
    pub guard_counts: f64,
    /// Probe, slip cue, raise factor, safety margin and carry scaling as
    /// [`GripLaw::LoadCoupled`]'s, applied to the limit (its `initial_margin` and `ceiling`
    /// are not used).
    pub coupling: LoadCoupling,
}

impl Default for TorqueLimit {
    /// Estimates for the ReFlex's MX-28 (30.8 N m/rad, 0.88 N m s/rad and 3.55 N m in joint
    /// units; `assets/hands/reflex2.toml`) and its finger's return spring (0.03 N m/rad from
    /// -0.3 rad, about 0.05 N m half closed; `reflex_hand.xml`): closing at 0.6 N m the finger
    /// turns at most (0.6 - 0.05) / 0.88 = 0.63 rad/s, so it reaches a cup's wall (some 2 rad
    /// from open) within the arm's 4 s, and pressed at most 2.6 N a finger on it (seed 2, the
    /// cup's trial 0, `tactus control run --trace`); at 0.3 N m it never reached it in 4 s, at
    /// 1.0 N m it pressed 5 N. 0.12 N m holds a 60 g cup (0.6 N; 0.07 N m over the spring
    /// presses 0.7-1.4 N a finger, twice that on the thumb, friction 0.6). The command's lead,
    /// 0.15 rad, asks for 4.6 N m, past the stall torque, so the servo always presses at its
    /// limit. The coupling is [`LoadCoupling`]'s default (its centre-of-pressure cue alone).
    fn default() -> Self {
        Self {
            close_nm: 0.6,
            grip_nm: 0.12,
            opposing: Some(2),
            max_nm: 3.55,
            lead_rad: 0.15,
            settle_rad: 0.005,
            guard_rad: None,
            guard_counts: 20.0,
            coupling: LoadCoupling::default(),
        }
    }
}

/// The constants of [`GripLaw::Regulated`].
///
/// A finger's summed pressure over all its cells is the force it presses with (the pad's
/// rubber shares a contact's load among the cells under it, and the TakkTile's counts are
/// linear in pressure): unlike the largest cell it neither saturates on a firm grip nor
/// falls short on a contact at a pad's end that only one sensor feels in part. The law is an
/// integral one on the commanded angle (the position servo's stiffness turns the angle the
/// command runs ahead of the finger into force), `u = clamp(gain e, -max_step, max_step)` with
/// `e = F_des - sum`, left alone inside `deadband` of the target. Starting from `initial_grip`
/// (absolute, not a multiple of whatever the close happened to press), it is raised in the
/// probe and follows the load in the carry exactly as [`LoadCoupling`] says (its
/// `initial_margin` is not used; its `ceiling` is read as a share of [`Regulation::ceiling`]).
///
/// The gain and the step come from the hand, not from an object: the MX-28 at its factory P
/// gain is 30.8 N m/rad at the joint (`assets/hands/reflex2.toml`), and a contact on the
/// proximal pad sits about 50 mm from the joint (estimate: the pad runs 10-62 mm from it,
/// `assets/hands/reflex_hand.xml`), so one radian of lead presses about 616 N, 30 800 counts
/// at the TakkTile's 0.02 N a count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Regulation {
    /// `F_des` on entering Load (counts summed over a finger's cells): 60 counts, 1.2 N at
    /// 0.02 N a count, holds the 60 g cup against gravity with friction 0.6 on either side
    /// (0.5 N needed) and stays under its 3 N crush limit (estimate; the probe raises it for
    /// heavier objects).
    pub initial_grip: f64,
    /// Radians of command per count of summed error: 0.8 / 30 800 counts a radian (see the
    /// type's doc), a loop gain of 0.8 on the stiff servo, so the grip converges in a few
    /// cycles without overshoot; the pads' and flexures' compliance only lowers it.
    pub gain: f64,
    /// Largest command step per cycle (rad): 0.003 rad at 616 N a radian is 1.8 N more (or
    /// less) at the pad per 50 ms cycle, within the cup's crush limit.
    pub max_step: f64,
    /// The law leaves a finger alone while its error is within this share of `F_des` (the
    /// sensors' noise, one count a cell, sums to a few counts over a finger).
    pub deadband: f64,
    /// The largest `F_des` (counts summed over a finger): 1500 counts, 30 N, about the stall
    /// torque's 3.55 N m through a contact at 120 mm, the distal pad's far end (estimate), so
    /// the target stays one the servo can reach.
    pub ceiling: f64,
    /// On contact in Close the finger's command is set back to its measured angle plus this
    /// lead (rad) instead of the angle the closing command has run on to: that lead, times the
    /// servo's stiffness, is the force the close leaves on the object (0.002 rad: 1.2 N).
    pub contact_lead: f64,
    /// The finger (its row in [`HandBinding`]) that opposes all the others, if one does: its
    /// target is `F_des` times the number of other engaged fingers, as equilibrium wants (in
    /// the ReFlex's power grasp the thumb, finger 3, presses against fingers 1 and 2 side by
    /// side, so it carries what both do; equal targets would push the object to and fro).
    pub opposing: Option<usize>,
    /// Load ends after this long even if a finger is still outside its band (s): the
    /// simulated pads flicker by tens of counts a sample as a contact crosses between
    /// sensors, so every finger inside a narrow band on consecutive samples may never come;
    /// the probe that follows finds the grip the load needs anyway (estimate: eight cycles).
    /// The transition is reported with [`crate::controller::Cause::Stable`] either way.
    pub load_s: f64,
    /// In the probe, a finger whose summed pressure falls below this share of its target is
    /// losing the object (a bottle sliding out of a light grip leaves the side fingers with
    /// nothing before its centre of pressure ever moves): that raises the grip as a slip
    /// does. 0 switches the cue off.
    pub drop_share: f64,
    /// Whether slips after the grip is secured still raise it. Off by default: at 20 Hz the
    /// simulated pads' flicker moves the centre of pressure as a slide does, and each raise is
    /// kept, so a light object's grip ratchets up to a crushing one over a carry; the carry
    /// follows the load through the accelerometer instead.
    pub raise_in_carry: bool,
    /// The law reads a finger's summed pressure as the largest of its last this many samples
    /// (at most [`Regulation::MAX_HOLD`]): the simulated pads flicker, a finger pressing
    /// steadily reading 150 counts on one sample and 5 on the next as its contact crosses
    /// between sensors, so one sample's sum says little; the largest of a few is the force
    /// the finger pressed with (measured in `control run --record` traces, seed 2). A finger
    /// losing the object reads low on all of them.
    pub hold_samples: usize,
    /// Probe, slip cue, safety margin and carry as [`GripLaw::LoadCoupled`].
    pub coupling: LoadCoupling,
}

impl Regulation {
    /// The most samples [`Regulation::hold_samples`] may hold.
    pub const MAX_HOLD: usize = 8;
}

impl Default for Regulation {
    fn default() -> Self {
        Self {
            initial_grip: 60.0,
            gain: 2.6e-5,
            max_step: 0.003,
            deadband: 0.15,
            ceiling: 1500.0,
            contact_lead: 0.002,
            opposing: Some(2),
            load_s: 0.4,
            drop_share: 0.5,
            raise_in_carry: false,
            hold_samples: 3,
            coupling: LoadCoupling::default(),
        }
    }
}

/// The constants of [`GripLaw::LoadCoupled`].
///
/// The hand cannot feel the load directly (the TakkTile measures pressure, not shear), so it
/// finds the grip the load needs in a probe: the arm lifts the object a little, slowly, and
/// pauses ([`crate::controller::EventKind::GripSecured`] tells it to carry on). While the object
/// slides, the centre of pressure along each finger's sensors jumps (a sliding can moved 2-7
/// sensor pitches a sample at 20 Hz in the simulation, a held one less than 0.1); each sample
/// with such a jump raises `F_des` by `raise`. Once `quiet_samples` pass without one, the
/// grip is the one that holds the weight: `F_des` is multiplied by `safety` for what the carry
/// adds, and during the carry it follows the load through the palm accelerometer's specific
/// force, `|f| / g`, which is 1 at rest and `(g + a) / g` when the arm accelerates up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoadCoupling {
    /// `F_des` on entering Load is this many times the history's largest pressure (the contact
    /// pressure): the probe starts light, so a fragile object is not squeezed before its
    /// weight is known.
    pub initial_margin: f64,
    /// The probe lasts at least this long after `t_settle` (s): the arm's probe lift and pause.
    pub probe_s: f64,
    /// A finger slips when its centre of pressure moves this many sensor pitches in one sample.
    pub cop_slip_pitches: f64,
    /// A finger's centre of pressure is only followed while its pressures sum to this many
    /// times the contact threshold (below that a few counts of noise move it).
    pub cop_min_pressure: f64,
    /// The centre of pressure is taken over a finger's first this many cells (its front
    /// sensors, proximal to distal; the TakkTile 2's side sensors come after its ten front
    /// ones and would pull it sideways whenever they touch).
    pub cop_cells: usize,
    /// A jump counts as a slip only while the finger's summed pressure changed by less than
    /// this share since the last sample: a squeeze that rises or falls moves the centre of
    /// pressure too (the patch grows over the next sensors), a slide carries the same load
    /// along.
    pub cop_max_load_change: f64,
    /// Whether the paper's Weber-fraction slip rule keeps raising `F_des` too. Off by default:
    /// at 20 Hz it fires on the grip's own changes during the probe.
    pub weber_slip: bool,
    /// Factor on `F_des` for every sample of the probe with a slip.
    pub raise: f64,
    /// The grip is secured after this many samples without a slip.
    pub quiet_samples: u32,
    /// Factor on the grip that stopped the slip, for the carry: Johansson and Westling's
    /// subjects held a safety margin of 10-40 % above the slip grip; the arm's moves add up to
    /// the accelerometer's share, so a margin at the top of that range (estimate).
    pub safety: f64,
    /// The carry's `F_des` is the secured one times `|f| / g` (low-passed, at least 1), up to
    /// this ratio; 1 switches the accelerometer's share off.
    pub accel_max_ratio: f64,
    /// `F_des` never exceeds this share of the sensors' full scale, so the law keeps a
    /// measurable target (a target above saturation would close the fingers until the servo
    /// stalls).
    pub ceiling: f64,
}

impl Default for LoadCoupling {
    fn default() -> Self {
        Self {
            initial_margin: 1.0,
            probe_s: 0.6,
            cop_slip_pitches: 0.5,
            cop_min_pressure: 2.0,
            cop_cells: 10,
            cop_max_load_change: 0.2,
            weber_slip: false,
            raise: 1.25,
            quiet_samples: 4,
            safety: 1.4,
            accel_max_ratio: 2.5,
            ceiling: 1.0,
        }
    }
}

/// Tactus's improvements beside the faithful controller; the defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Variant {
    pub slip_response: SlipResponse,
    pub placement: PlacementDetector,
    /// Paper (false): `u` is the angle change per control cycle, so the loop gain grows with
    /// the rate. True: `u` is scaled by `20 Hz / sample_rate_hz`, so the closed loop moves the
    /// fingers as fast per second at 1 kHz as the paper's loop at 20 Hz.
    pub rate_normalised_gain: bool,
    /// Consecutive samples with every engaged finger inside the window before Load counts as
    /// stable (paper: 1).
    pub stable_samples: u32,
    /// Factor on `F_max` when Load sets `F_des` (paper: 1). The paper grips with the largest
    /// pressure seen while closing, which the Close phase's contact threshold keeps near the
    /// first touch: a heavy object then slips out as the arm lifts before slip compensation
    /// can raise the grip. A margin above 1 grips harder from the start (capped at full scale).
    pub grip_margin: f64,
    /// How the grip follows the load (paper: it does not; see [`GripLaw`]).
    pub grip: GripLaw,
    /// Paper (false): every new sample steps the filters once, whatever time passed since the
    /// last. True: a sample that arrives `k` periods after the last one (the frames between
    /// were lost, or came too late for their cycle) first steps the filters `k - 1` times on
    /// the last sample, so their cutoffs stay where they were designed; without it one lost
    /// frame looks to the high-passes like a jump, and the placement detector fires in the
    /// air.
    pub hold_lost_samples: bool,
    /// Paper (none): Load settles when every engaged finger's largest cell is inside the
    /// window. Some(g): a finger whose commanded angle runs `g` rad ahead of its motor (the
    /// servo then presses with its stiffness times `g`: 30.8 N m/rad on the ReFlex's MX-28)
    /// also counts as settled, so a squeeze its pads do not feel (a fingertip or knuckle
    /// contact) no longer keeps Load from ever settling; the law still drives the finger.
    pub stall_gap_rad: Option<f64>,
    /// A finger counts as stalled ([`Variant::stall_gap_rad`]) only if its motor also moved
    /// less than this (rad) since the last sample: a finger closing freely lags its command
    /// too (the servo's speed limit), and a contact read off a corrupt sample (a spike) must
    /// not let Load end with the fingers still in the air. 0.005 rad a sample is 0.1 rad/s at
    /// 20 Hz, a twelfth of `v_close`.
    pub stall_still_rad: f64,
    /// Paper (0): slip when the high-passed disturbance exceeds `eps_slip |F_obs|`. More: it
    /// must also exceed this many counts (`tactus_grasp::controller::law::detect_slip`'s
    /// floor), above the TakkTile's quantisation noise, whose high-passed norm over three
    /// fingers reaches 2 counts on a still grip.
    pub slip_floor_counts: f64,
    /// Paper (none): a slip raises `F_des` by `K_slip`, up to the pad's full scale, and no
    /// further. Some(w): a slip that finds a finger's `F_des` already at full scale winds that
    /// finger `w` rad further, so the grip can grow past what its largest cell can measure
    /// (0.02 rad is 0.6 N m more on the ReFlex's MX-28).
    pub slip_wind_rad: Option<f64>,
    /// Paper (1): the law reads each finger's `F_obs` of this sample. k > 1: the largest of
    /// its last k samples (at most [`Regulation::MAX_HOLD`]), so a reading that drops out for a
    /// sample while the finger still presses (the simulated pads' contacts open and close step
    /// to step) does not wind the finger on by `K_F` times the whole target.
    pub law_hold_samples: usize,
    /// Paper (none): placement is felt by the hand alone. Some(f): in Replace, once the
    /// placement detector's blanking has passed, a change of the arm's own wrist force by more
    /// than `f` newtons along the palm's approach axis (against its mean over the blanking) is a
    /// touch-down too ([`super::PlacementCue::ArmForce`]). The arm knows that force: it is what
    /// its Cartesian impedance commands from its own joint encoders
    /// ([`super::Controller::set_arm_force`]). An object whose base meets the platform hands
    /// its weight over and is then pushed up the pads: a firm grip's saturated cells and a
    /// smooth slide show neither a slip nor a jolt, while the arm feels both.
    pub arm_touchdown_n: Option<f64>,
}

impl Default for Variant {
    fn default() -> Self {
        Self {
            slip_response: SlipResponse::Paper,
            placement: PlacementDetector::Paper,
            rate_normalised_gain: false,
            stable_samples: 1,
            grip_margin: 1.0,
            grip: GripLaw::Paper,
            hold_lost_samples: false,
            stall_gap_rad: None,
            stall_still_rad: 0.005,
            slip_floor_counts: 0.0,
            slip_wind_rad: None,
            law_hold_samples: 1,
            arm_touchdown_n: None,
        }
    }
}

impl Variant {
    /// Tactus's improved controller, with first settings (to be tuned on the simulation).
    pub fn tactus() -> Self {
        Self {
            slip_response: SlipResponse::Adaptive {
                refractory_s: 0.05,
                max_ratio: 3.0,
            },
            placement: PlacementDetector::Blanked { blanking_s: 0.15 },
            rate_normalised_gain: true,
            stable_samples: 2,
            grip_margin: 1.0,
            grip: GripLaw::Paper,
            hold_lost_samples: true,
            stall_gap_rad: None,
            stall_still_rad: 0.005,
            slip_floor_counts: 0.0,
            slip_wind_rad: None,
            law_hold_samples: 1,
            arm_touchdown_n: None,
        }
    }
}

/// Everything the tactile pick-and-place controller of paper 003 needs.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControllerConfig {
    /// Paper 003, Table 2.1.
    pub table_2_1: Table21,
    pub sensing: Sensing,
    pub hand: HandBinding,
    pub variant: Variant,
    /// The fault monitor (off in paper 003's controller).
    pub monitor: super::monitor::MonitorConfig,
}

fn bad(name: &str, value: impl std::fmt::Display, reason: &str) -> GraspError {
    GraspError::Config {
        name: name.to_string(),
        value: value.to_string(),
        reason: reason.to_string(),
    }
}

fn finite(name: &str, v: f64) -> Result<f64, GraspError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(bad(name, v, "must be a finite number"))
    }
}

fn positive(name: &str, v: f64) -> Result<(), GraspError> {
    if finite(name, v)? > 0.0 {
        Ok(())
    } else {
        Err(bad(name, v, "must be greater than 0"))
    }
}

/// A share of a target: finite, in [0, 1).
fn share_of_target(name: &str, v: f64) -> Result<(), GraspError> {
    if v.is_finite() && (0.0..1.0).contains(&v) {
        Ok(())
    } else {
        Err(bad(name, v, "must be a share of the target in [0, 1)"))
    }
}

/// A count of samples a reading is held over: 1 to [`Regulation::MAX_HOLD`].
fn held_samples(name: &str, k: usize) -> Result<(), GraspError> {
    if (1..=Regulation::MAX_HOLD).contains(&k) {
        Ok(())
    } else {
        Err(bad(
            name,
            k,
            &format!("must be 1 to {} samples", Regulation::MAX_HOLD),
        ))
    }
}

fn non_negative(name: &str, v: f64) -> Result<(), GraspError> {
    if finite(name, v)? >= 0.0 {
        Ok(())
    } else {
        Err(bad(name, v, "must not be negative"))
    }
}

impl ControllerConfig {
    /// Parses a configuration from TOML text (the layout of `configs/controller.toml`); absent
    /// values take their defaults, unknown keys are errors. The result is validated.
    pub fn from_toml(text: &str) -> Result<Self, GraspError> {
        let cfg: Self = toml::from_str(text).map_err(|e| GraspError::Config {
            name: "controller configuration".into(),
            value: "(TOML)".into(),
            reason: e.to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Paper 003's defaults with Tactus's improvements switched on.
    pub fn tactus() -> Self {
        Self {
            variant: Variant::tactus(),
            ..Self::default()
        }
    }

    /// Checks every value; the controller is built only from a configuration that passes.
    pub fn validate(&self) -> Result<(), GraspError> {
        self.monitor.validate()?;
        let t = &self.table_2_1;
        finite("table_2_1.delta_f_minus", t.delta_f_minus)?;
        finite("table_2_1.delta_f_plus", t.delta_f_plus)?;
        if t.delta_f_minus >= t.delta_f_plus {
            return Err(bad(
                "table_2_1.delta_f_minus",
                t.delta_f_minus,
                "the window's lower edge must be below delta_f_plus",
            ));
        }
        positive("table_2_1.k_f", t.k_f)?;
        if finite("table_2_1.k_slip", t.k_slip)? < 1.0 {
            return Err(bad(
                "table_2_1.k_slip",
                t.k_slip,
                "must be at least 1 (a slip raises the desired force)",
            ));
        }
        non_negative("table_2_1.eps_slip", t.eps_slip)?;
        non_negative("table_2_1.eps_bp", t.eps_bp)?;
        non_negative("table_2_1.eps_a", t.eps_a)?;
        non_negative("table_2_1.t_settle", t.t_settle)?;
        non_negative("table_2_1.t_unload", t.t_unload)?;
        positive("table_2_1.v_close", t.v_close)?;
        if finite("table_2_1.v_open", t.v_open)? >= 0.0 {
            return Err(bad(
                "table_2_1.v_open",
                t.v_open,
                "must be negative (fingers open towards angle 0)",
            ));
        }

        let s = &self.sensing;
        positive("sensing.sample_rate_hz", s.sample_rate_hz)?;
        for (key, band, value) in [
            (
                "sensing.pressure_lowpass_hz",
                s.lowpass(),
                s.pressure_lowpass_hz.to_string(),
            ),
            (
                "sensing.pressure_highpass_hz",
                s.highpass(),
                s.pressure_highpass_hz.to_string(),
            ),
            (
                "sensing.pressure_bandpass_hz",
                s.bandpass(),
                format!("{:?}", s.pressure_bandpass_hz),
            ),
            (
                "sensing.accel_highpass_hz",
                s.accel_highpass(),
                s.accel_highpass_hz.to_string(),
            ),
        ] {
            // The filter's own error says why; the key says where.
            check_band(band, s.sample_rate_hz).map_err(|e| bad(key, value, &e.to_string()))?;
        }
        positive("sensing.accel_scale", s.accel_scale)?;
        positive("sensing.contact_threshold", s.contact_threshold)?;
        positive("sensing.history_s", s.history_s)?;
        non_negative("sensing.limit_tolerance", s.limit_tolerance)?;
        non_negative("sensing.rest_tolerance", s.rest_tolerance)?;
        if s.history_s * s.sample_rate_hz > 10_000_000.0 {
            return Err(bad(
                "sensing.history_s",
                s.history_s,
                "holds more than ten million samples at this rate",
            ));
        }

        if self.hand.fingers.is_empty() {
            return Err(bad(
                "hand.fingers",
                "[]",
                "the controller needs at least one finger",
            ));
        }
        for (i, f) in self.hand.fingers.iter().enumerate() {
            if f.pads.is_empty() {
                return Err(bad(
                    &format!("hand.fingers[{i}].pads"),
                    "[]",
                    "a finger needs at least one pad to feel with",
                ));
            }
        }

        let v = &self.variant;
        if let SlipResponse::Adaptive {
            refractory_s,
            max_ratio,
        } = v.slip_response
        {
            non_negative("variant.slip_response.refractory_s", refractory_s)?;
            if finite("variant.slip_response.max_ratio", max_ratio)? < 1.0 {
                return Err(bad(
                    "variant.slip_response.max_ratio",
                    max_ratio,
                    "must be at least 1",
                ));
            }
        }
        if let PlacementDetector::Blanked { blanking_s } = v.placement {
            non_negative("variant.placement.blanking_s", blanking_s)?;
        }
        if !(v.grip_margin.is_finite() && v.grip_margin >= 1.0) {
            return Err(bad(
                "variant.grip_margin",
                v.grip_margin,
                "must be a finite factor of at least 1",
            ));
        }
        if let Some(f) = v.arm_touchdown_n {
            positive("variant.arm_touchdown_n", f)?;
        }
        if let Some(g) = v.stall_gap_rad {
            positive("variant.stall_gap_rad", g)?;
        }
        positive("variant.stall_still_rad", v.stall_still_rad)?;
        non_negative("variant.slip_floor_counts", v.slip_floor_counts)?;
        if let Some(w) = v.slip_wind_rad {
            positive("variant.slip_wind_rad", w)?;
        }
        held_samples("variant.law_hold_samples", v.law_hold_samples)?;
        if let GripLaw::Regulated(r) = v.grip {
            if let Some(k) = r.opposing
                && k >= self.hand.fingers.len()
            {
                return Err(bad(
                    "variant.grip.opposing",
                    k,
                    "names no finger of hand.fingers (rows count from 0)",
                ));
            }
            positive("variant.grip.initial_grip", r.initial_grip)?;
            non_negative("variant.grip.load_s", r.load_s)?;
            held_samples("variant.grip.hold_samples", r.hold_samples)?;
            share_of_target("variant.grip.drop_share", r.drop_share)?;
            positive("variant.grip.gain", r.gain)?;
            positive("variant.grip.max_step", r.max_step)?;
            non_negative("variant.grip.contact_lead", r.contact_lead)?;
            share_of_target("variant.grip.deadband", r.deadband)?;
            if !(r.ceiling.is_finite() && r.ceiling >= r.initial_grip) {
                return Err(bad(
                    "variant.grip.ceiling",
                    r.ceiling,
                    "must be a finite number of counts of at least initial_grip",
                ));
            }
        }
        if let GripLaw::TorqueLimited(t) = v.grip {
            if let Some(k) = t.opposing
                && k >= self.hand.fingers.len()
            {
                return Err(bad(
                    "variant.grip.opposing",
                    k,
                    "names no finger of hand.fingers (rows count from 0)",
                ));
            }
            positive("variant.grip.close_nm", t.close_nm)?;
            positive("variant.grip.grip_nm", t.grip_nm)?;
            if !(t.max_nm.is_finite() && t.max_nm >= t.grip_nm) {
                return Err(bad(
                    "variant.grip.max_nm",
                    t.max_nm,
                    "must be a finite torque of at least grip_nm",
                ));
            }
            positive("variant.grip.lead_rad", t.lead_rad)?;
            positive("variant.grip.settle_rad", t.settle_rad)?;
            if let Some(g) = t.guard_rad {
                positive("variant.grip.guard_rad", g)?;
            }
            non_negative("variant.grip.guard_counts", t.guard_counts)?;
        }
        if let Some(l) = v.grip.coupling().copied() {
            let key = |name: &str| match v.grip {
                GripLaw::Regulated(_) | GripLaw::TorqueLimited(_) => {
                    format!("variant.grip.coupling.{name}")
                }
                _ => format!("variant.grip.{name}"),
            };
            for (name, value) in [
                ("initial_margin", l.initial_margin),
                ("raise", l.raise),
                ("safety", l.safety),
                ("accel_max_ratio", l.accel_max_ratio),
            ] {
                if !(value.is_finite() && value >= 1.0) {
                    return Err(bad(
                        &key(name),
                        value,
                        "must be a finite factor of at least 1",
                    ));
                }
            }
            non_negative(&key("probe_s"), l.probe_s)?;
            positive(&key("cop_slip_pitches"), l.cop_slip_pitches)?;
            non_negative(&key("cop_min_pressure"), l.cop_min_pressure)?;
            non_negative(&key("cop_max_load_change"), l.cop_max_load_change)?;
            if l.cop_cells < 2 {
                return Err(bad(
                    &key("cop_cells"),
                    l.cop_cells,
                    "a centre of pressure needs at least two cells",
                ));
            }
            if !(l.ceiling.is_finite() && l.ceiling > 0.0 && l.ceiling <= 1.0) {
                return Err(bad(
                    &key("ceiling"),
                    l.ceiling,
                    "must be a share of full scale in (0, 1]",
                ));
            }
            if l.quiet_samples == 0 {
                return Err(bad(
                    &key("quiet_samples"),
                    0,
                    "at least one quiet sample must secure the grip",
                ));
            }
        }
        if v.stable_samples == 0 {
            return Err(bad(
                "variant.stable_samples",
                0,
                "at least one sample must be inside the window",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_2_1_in_order() {
        let t = Table21::default();
        let values = [
            t.delta_f_minus,
            t.delta_f_plus,
            t.k_f,
            t.k_slip,
            t.eps_slip,
            t.eps_bp,
            t.eps_a,
            t.t_settle,
            t.t_unload,
            t.v_close,
            t.v_open,
        ];
        assert_eq!(
            values,
            [
                -5.0, 40.0, 0.0036, 1.08, 1.0, 0.25, 0.008, 0.1, 0.2, 1.2, -1.5
            ]
        );
        ControllerConfig::default().validate().unwrap();
        ControllerConfig::tactus().validate().unwrap();
    }

    #[test]
    fn shipped_config_file_is_the_defaults() {
        let text = include_str!("../../../../configs/controller.toml");
        let cfg = ControllerConfig::from_toml(text).unwrap();
        assert_eq!(cfg, ControllerConfig::default());
    }

    #[test]
    fn toml_overrides_and_rejects_unknown_keys() {
        let cfg = ControllerConfig::from_toml(
            "[table_2_1]\nk_f = 0.01\n[sensing]\nsample_rate_hz = 1000.0\n\
             [variant]\nslip_response = { kind = \"adaptive\", refractory_s = 0.05, max_ratio = 2.0 }\n",
        )
        .unwrap();
        assert_eq!(cfg.table_2_1.k_f, 0.01);
        assert_eq!(cfg.table_2_1.k_slip, 1.08);
        assert_eq!(cfg.sensing.sample_rate_hz, 1000.0);
        assert!(matches!(
            cfg.variant.slip_response,
            SlipResponse::Adaptive { .. }
        ));
        let e = ControllerConfig::from_toml("[table_2_1]\nk_ff = 1.0\n").unwrap_err();
        assert!(e.to_string().contains("k_ff"), "{e}");
    }

    #[test]
    fn invalid_values_are_refused_with_their_name() {
        let mut c = ControllerConfig::default();
        c.table_2_1.delta_f_minus = 50.0;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("delta_f_minus")
        );
        let mut c = ControllerConfig::default();
        c.table_2_1.v_open = 1.5;
        assert!(c.validate().unwrap_err().to_string().contains("v_open"));
        let mut c = ControllerConfig::default();
        c.table_2_1.k_f = f64::NAN;
        assert!(c.validate().unwrap_err().to_string().contains("k_f"));
        let mut c = ControllerConfig::default();
        c.hand.fingers.clear();
        assert!(c.validate().is_err());
        let mut c = ControllerConfig::default();
        c.variant.grip_margin = 0.5;
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("grip_margin")
        );
    }

    #[test]
    fn the_stall_settle_variant_file_is_the_improved_controller_with_its_two_keys() {
        let text = include_str!("../../../../configs/variants/stall_settle.toml");
        let cfg = ControllerConfig::from_toml(text).unwrap();
        let improved = include_str!("../../../../configs/controller_improved.toml");
        let mut expected = ControllerConfig::from_toml(improved).unwrap();
        expected.variant.stall_gap_rad = Some(0.06);
        expected.variant.slip_wind_rad = Some(0.01);
        assert_eq!(cfg, expected);
        for (key, value) in [
            ("stall_gap_rad", 0.0),
            ("slip_wind_rad", f64::NAN),
            ("arm_touchdown_n", -1.0),
            ("stall_still_rad", 0.0),
            ("slip_floor_counts", -1.0),
        ] {
            let mut c = expected.clone();
            match key {
                "stall_gap_rad" => c.variant.stall_gap_rad = Some(value),
                "slip_wind_rad" => c.variant.slip_wind_rad = Some(value),
                "stall_still_rad" => c.variant.stall_still_rad = value,
                "slip_floor_counts" => c.variant.slip_floor_counts = value,
                _ => c.variant.arm_touchdown_n = Some(value),
            }
            let e = c.validate().unwrap_err().to_string();
            assert!(e.contains(&format!("variant.{key}")), "{e}");
        }
    }

    #[test]
    fn the_regulated_variant_file_is_the_regulation_defaults() {
        let text = include_str!("../../../../configs/variants/regulated.toml");
        let cfg = ControllerConfig::from_toml(text).unwrap();
        assert_eq!(cfg.variant.grip, GripLaw::Regulated(Regulation::default()));
        assert!(cfg.variant.grip.coupling().is_some());
        assert!(GripLaw::Paper.coupling().is_none());
    }

    #[test]
    fn the_light_regulated_variant_file_is_the_regulated_one_with_its_four_keys() {
        let light = include_str!("../../../../configs/variants/regulated_light.toml");
        let light = ControllerConfig::from_toml(light).unwrap();
        let regulated = include_str!("../../../../configs/variants/regulated.toml");
        let mut expected = ControllerConfig::from_toml(regulated).unwrap();
        expected.table_2_1.v_close = 0.6;
        let GripLaw::Regulated(r) = &mut expected.variant.grip else {
            panic!("regulated.toml is not a regulated grip")
        };
        r.initial_grip = 30.0;
        r.coupling.safety = 1.0;
        r.coupling.accel_max_ratio = 1.0;
        assert_eq!(light, expected);
    }

    #[test]
    fn the_firm_regulated_variant_file_is_the_regulated_one_with_its_seven_keys() {
        let firm = include_str!("../../../../configs/variants/regulated_firm.toml");
        let firm = ControllerConfig::from_toml(firm).unwrap();
        let regulated = include_str!("../../../../configs/variants/regulated.toml");
        let mut expected = ControllerConfig::from_toml(regulated).unwrap();
        expected.variant.slip_floor_counts = 5.0;
        let GripLaw::Regulated(r) = &mut expected.variant.grip else {
            panic!("regulated.toml is not a regulated grip")
        };
        r.initial_grip = 400.0;
        r.gain = 2.6e-4;
        r.max_step = 0.01;
        r.load_s = 1.6;
        r.ceiling = 550.0;
        expected.monitor.recheck_contacts_on_spikes = true;
        assert_eq!(firm, expected);
    }

    #[test]
    fn the_torque_limited_variant_file_is_the_torque_limit_defaults() {
        let text = include_str!("../../../../configs/variants/torque_limited.toml");
        let cfg = ControllerConfig::from_toml(text).unwrap();
        assert_eq!(
            cfg.variant.grip,
            GripLaw::TorqueLimited(TorqueLimit::default())
        );
        assert!(cfg.variant.grip.coupling().is_some());
        assert!(GripLaw::Paper.torque_limit().is_none());
        let with = |f: &dyn Fn(&mut TorqueLimit)| {
            let mut t = TorqueLimit::default();
            f(&mut t);
            let mut c = ControllerConfig::default();
            c.variant.grip = GripLaw::TorqueLimited(t);
            c.validate().map_err(|e| e.to_string())
        };
        with(&|_| {}).unwrap();
        for (key, e) in [
            ("close_nm", with(&|t| t.close_nm = 0.0)),
            ("grip_nm", with(&|t| t.grip_nm = f64::NAN)),
            ("max_nm", with(&|t| t.max_nm = t.grip_nm / 2.0)),
            ("lead_rad", with(&|t| t.lead_rad = -0.1)),
            ("settle_rad", with(&|t| t.settle_rad = 0.0)),
            ("guard_rad", with(&|t| t.guard_rad = Some(0.0))),
            ("opposing", with(&|t| t.opposing = Some(3))),
            ("coupling.raise", with(&|t| t.coupling.raise = 0.9)),
        ] {
            let e = e.unwrap_err();
            assert!(e.contains(&format!("variant.grip.{key}")), "{key}: {e}");
        }
    }

    #[test]
    fn invalid_regulation_values_are_refused_with_their_key() {
        let with = |f: &dyn Fn(&mut Regulation)| {
            let mut r = Regulation::default();
            f(&mut r);
            let mut c = ControllerConfig::default();
            c.variant.grip = GripLaw::Regulated(r);
            c.validate().map_err(|e| e.to_string())
        };
        with(&|_| {}).unwrap();
        let e = with(&|r| r.hold_samples = Regulation::MAX_HOLD + 1).unwrap_err();
        assert!(e.contains("variant.grip.hold_samples"), "{e}");
        let e = with(&|r| r.opposing = Some(3)).unwrap_err();
        assert!(e.contains("variant.grip.opposing"), "{e}");
        let e = with(&|r| r.ceiling = r.initial_grip / 2.0).unwrap_err();
        assert!(e.contains("variant.grip.ceiling"), "{e}");
        let e = with(&|r| r.coupling.raise = 0.5).unwrap_err();
        assert!(e.contains("variant.grip.coupling.raise"), "{e}");
        let e = with(&|r| r.gain = f64::NAN).unwrap_err();
        assert!(e.contains("variant.grip.gain"), "{e}");
    }

    #[test]
    fn the_theses_acceleration_cutoffs_are_refused_at_20_hz() {
        // Paper 003, experiment B: 10-15 Hz high-pass "shows promise" at 20 Hz sampling.
        let mut c = ControllerConfig::default();
        c.sensing.accel_highpass_hz = 15.0;
        let e = c.validate().unwrap_err().to_string();
        assert!(e.contains("sensing.accel_highpass_hz"), "{e}");
        assert!(e.contains("Nyquist"), "{e}");
        c.sensing.sample_rate_hz = 100.0;
        c.validate().unwrap();
    }
}
