//! How the arm holds the hand's wrist.
//!
//! By default the palm is welded to the mocap target (`wrist_servo` in each hand's MJCF): an
//! arm in stiff position control, whose MuJoCo weld barely yields even when the hand is pressed
//! against a rigid obstacle (a hand bottoming out on an object that stands on a surface meets
//! kilonewtons within millimetres). [`WristImpedance`] replaces the weld with the law of an arm
//! in Cartesian impedance control, a spring and damper between the target and the palm, as the
//! KUKA LBR4+ of paper 003 runs it: the hand then yields to contacts and disturbances as much as
//! the arm's stiffness says, and no more.
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// A Cartesian impedance between the wrist target and the palm (the palm body's centre of mass
/// and its orientation). Damping is given as a ratio; the damping coefficients follow from the
/// hand's mass and its palm's largest principal inertia (`D = 2 zeta sqrt(K m)`).
///
/// The defaults are the KUKA LBR4+'s stiffest Cartesian impedance (KUKA Fast Research Interface:
/// translational stiffness up to 5000 N/m, rotational up to 300 N m/rad, damping ratio 0.1-1.0;
/// 0.7 taken), the arm of paper 003 (section 2.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WristImpedance {
    /// N/m.
    pub stiffness: f64,
    /// N m/rad.
    pub rotational_stiffness: f64,
    /// Of critical damping, for translation and rotation.
    pub damping_ratio: f64,
}

impl Default for WristImpedance {
    fn default() -> Self {
        Self {
            stiffness: 5000.0,
            rotational_stiffness: 300.0,
            damping_ratio: 0.7,
        }
    }
}

impl WristImpedance {
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: &str, v: f64, reason: &str| SimError::Config {
            what: format!("wrist impedance {what}"),
            reason: format!("{v}: {reason}"),
        };
        for (what, v) in [
            ("stiffness", self.stiffness),
            ("rotational_stiffness", self.rotational_stiffness),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(what, v, "must be a positive number"));
            }
        }
        if !(self.damping_ratio.is_finite() && self.damping_ratio >= 0.0) {
            return Err(bad(
                "damping_ratio",
                self.damping_ratio,
                "must be zero or more",
            ));
        }
        Ok(())
    }
}

/// The impedance with its damping coefficients for one hand.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WristLaw {
    k: f64,
    d: f64,
    k_rot: f64,
    d_rot: f64,
    /// The palm's centre of mass in the palm frame.
    com: Vector3<f64>,
}

/// The palm's state the law needs, in the world frame.
pub(crate) struct PalmState {
    pub com: Vector3<f64>,
    pub orientation: UnitQuaternion<f64>,
    /// Velocity of the palm frame's origin and angular velocity, both in the world frame.
    pub origin_velocity: Vector3<f64>,
    pub angular_velocity: Vector3<f64>,
    /// The palm frame's origin.
    pub origin: Vector3<f64>,
}

impl WristLaw {
    /// `mass`: of everything the wrist carries (the palm's subtree); `inertia`: the palm's
    /// largest principal moment (kg m^2); `com`: its centre of mass in the palm frame.
    pub fn new(w: &WristImpedance, mass: f64, inertia: f64, com: Vector3<f64>) -> Self {
        let zeta = w.damping_ratio;
        Self {
            k: w.stiffness,
            d: 2.0 * zeta * (w.stiffness * mass).sqrt(),
            k_rot: w.rotational_stiffness,
            d_rot: 2.0 * zeta * (w.rotational_stiffness * inertia).sqrt(),
            com,
        }
    }

    /// Force and torque (world frame, at the palm's centre of mass) pulling the palm towards
    /// the target pose (`target_position` of the palm frame's origin, `target_orientation`),
    /// damped against the palm's own motion (the target is taken at rest: the law's damping is
    /// to the world, as a Cartesian impedance controller's is).
    pub fn wrench(
        &self,
        target_position: Vector3<f64>,
        target_orientation: UnitQuaternion<f64>,
        palm: &PalmState,
    ) -> ([f64; 3], [f64; 3]) {
        let com_target = target_position + target_orientation * self.com;
        let r = palm.com - palm.origin;
        let com_velocity = palm.origin_velocity + palm.angular_velocity.cross(&r);
        let f = (com_target - palm.com) * self.k - com_velocity * self.d;
        let error = (target_orientation * palm.orientation.inverse()).scaled_axis();
        let t = error * self.k_rot - palm.angular_velocity * self.d_rot;
        ([f.x, f.y, f.z], [t.x, t.y, t.z])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at_rest(com: Vector3<f64>, q: UnitQuaternion<f64>) -> PalmState {
        PalmState {
            com,
            orientation: q,
            origin_velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            origin: com,
        }
    }

    #[test]
    fn the_law_is_a_spring_and_a_damper() {
        let w = WristImpedance::default();
        let law = WristLaw::new(&w, 1.0, 0.002, Vector3::zeros());
        // 2 mm below the target: 10 N up, no torque.
        let (f, t) = law.wrench(
            Vector3::new(0.0, 0.0, 0.5),
            UnitQuaternion::identity(),
            &at_rest(Vector3::new(0.0, 0.0, 0.498), UnitQuaternion::identity()),
        );
        assert!((f[2] - 10.0).abs() < 1e-9 && f[0].abs() < 1e-12, "{f:?}");
        assert!(t.iter().all(|v| v.abs() < 1e-12));
        // Turned 0.1 rad about x from the target: 30 N m back.
        let (_, t) = law.wrench(
            Vector3::zeros(),
            UnitQuaternion::identity(),
            &at_rest(
                Vector3::zeros(),
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.1),
            ),
        );
        assert!((t[0] + 30.0).abs() < 1e-9, "{t:?}");
        // Moving up at 1 m/s on target: damped at 2 * 0.7 * sqrt(5000) N s/m.
        let mut moving = at_rest(Vector3::zeros(), UnitQuaternion::identity());
        moving.origin_velocity = Vector3::z();
        let (f, _) = law.wrench(Vector3::zeros(), UnitQuaternion::identity(), &moving);
        assert!((f[2] + 1.4 * 5000f64.sqrt()).abs() < 1e-9, "{f:?}");
    }

    #[test]
    fn bad_impedances_are_refused() {
        for w in [
            WristImpedance {
                stiffness: 0.0,
                ..WristImpedance::default()
            },
            WristImpedance {
                rotational_stiffness: f64::NAN,
                ..WristImpedance::default()
            },
            WristImpedance {
                damping_ratio: -0.1,
                ..WristImpedance::default()
            },
        ] {
            assert!(w.validate().is_err(), "{w:?}");
        }
        WristImpedance::default().validate().unwrap();
    }
}
