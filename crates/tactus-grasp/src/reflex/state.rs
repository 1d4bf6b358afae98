//! Paper 000's symbolic states (section IV-A.2) and the adjustment policy (Eq. 3), with the
//! rotational states of the paper's future work beside them.
use serde::{Deserialize, Serialize};

/// Where the hand is relative to a secure grasp, in words (paper 000, section IV-A.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum State {
    NoContact,
    TooBackward,
    TooForward,
    TooFar,
    TooClose,
    TooLow,
    TooHigh,
    SecureGrasp,
    /// Beyond the paper: the hand is turned about its approach axis one way from the secure
    /// grasp (the fix turns it back by the rotational step).
    TurnedPositive,
    /// ... and the other way.
    TurnedNegative,
}

impl State {
    /// The paper's eight states, in Eq. 3's order.
    pub const PAPER: [State; 8] = [
        State::NoContact,
        State::TooBackward,
        State::TooForward,
        State::TooFar,
        State::TooClose,
        State::TooLow,
        State::TooHigh,
        State::SecureGrasp,
    ];

    /// The paper's states and the two rotational ones.
    pub const WITH_ROTATION: [State; 10] = [
        State::NoContact,
        State::TooBackward,
        State::TooForward,
        State::TooFar,
        State::TooClose,
        State::TooLow,
        State::TooHigh,
        State::SecureGrasp,
        State::TurnedPositive,
        State::TurnedNegative,
    ];

    /// The name in files and on the command line (`too_far`).
    pub fn name(self) -> &'static str {
        match self {
            State::NoContact => "no_contact",
            State::TooBackward => "too_backward",
            State::TooForward => "too_forward",
            State::TooFar => "too_far",
            State::TooClose => "too_close",
            State::TooLow => "too_low",
            State::TooHigh => "too_high",
            State::SecureGrasp => "secure_grasp",
            State::TurnedPositive => "turned_positive",
            State::TurnedNegative => "turned_negative",
        }
    }

    /// The state in words, as the paper names them ("too far").
    pub fn words(self) -> &'static str {
        match self {
            State::NoContact => "no contact",
            State::TooBackward => "too backward",
            State::TooForward => "too forward",
            State::TooFar => "too far",
            State::TooClose => "too close",
            State::TooLow => "too low",
            State::TooHigh => "too high",
            State::SecureGrasp => "secure",
            State::TurnedPositive => "turned too far one way",
            State::TurnedNegative => "turned too far the other way",
        }
    }

    /// The state whose correction is this one's displacement: the offset of the hand from the
    /// secure grasp that puts it in this state, along the policy's basis (the opposite of the
    /// move of Eq. 3), in units of the step; `None` for states with no move.
    pub fn displacement(self) -> Option<([f64; 3], [f64; 3])> {
        let a = self.action(1.0, 1.0);
        match a {
            Action::Stay => None,
            Action::Translate(t) => Some((t.map(|v| -v), [0.0; 3])),
            Action::Rotate(r) => Some(([0.0; 3], r.map(|v| -v))),
        }
    }

    /// Paper 000, Eq. 3 (and its rotational extension): the adjustment for this state, a
    /// translation of `delta` (m) along one of the hand's basis directions, or for the
    /// rotational states a turn of `rotation` (rad) about the third (approach-related) basis
    /// direction's companion, see [`Action`]. No move on `no_contact` and `secure_grasp`.
    pub fn action(self, delta: f64, rotation: f64) -> Action {
        match self {
            State::NoContact | State::SecureGrasp => Action::Stay,
            State::TooBackward => Action::Translate([delta, 0.0, 0.0]),
            State::TooForward => Action::Translate([-delta, 0.0, 0.0]),
            State::TooFar => Action::Translate([0.0, delta, 0.0]),
            State::TooClose => Action::Translate([0.0, -delta, 0.0]),
            State::TooLow => Action::Translate([0.0, 0.0, delta]),
            State::TooHigh => Action::Translate([0.0, 0.0, -delta]),
            State::TurnedPositive => Action::Rotate([0.0, -rotation, 0.0]),
            State::TurnedNegative => Action::Rotate([0.0, rotation, 0.0]),
        }
    }
}

impl std::fmt::Display for State {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for State {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        State::WITH_ROTATION
            .into_iter()
            .find(|v| v.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown state {s:?}; the states are {}",
                    State::WITH_ROTATION.map(State::name).join(", ")
                )
            })
    }
}

/// An adjustment of the hand's pose, in the policy's basis (Eq. 3's x, y, z).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    /// No move.
    Stay,
    /// A translation (m) along the basis directions.
    Translate([f64; 3]),
    /// A rotation vector (rad) about the basis directions.
    Rotate([f64; 3]),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq3_moves_three_centimetres_the_right_way_and_none_when_secure_or_lost() {
        let d = 0.03;
        assert_eq!(
            State::TooBackward.action(d, 0.1),
            Action::Translate([d, 0.0, 0.0])
        );
        assert_eq!(
            State::TooForward.action(d, 0.1),
            Action::Translate([-d, 0.0, 0.0])
        );
        assert_eq!(
            State::TooFar.action(d, 0.1),
            Action::Translate([0.0, d, 0.0])
        );
        assert_eq!(
            State::TooClose.action(d, 0.1),
            Action::Translate([0.0, -d, 0.0])
        );
        assert_eq!(
            State::TooLow.action(d, 0.1),
            Action::Translate([0.0, 0.0, d])
        );
        assert_eq!(
            State::TooHigh.action(d, 0.1),
            Action::Translate([0.0, 0.0, -d])
        );
        assert_eq!(State::NoContact.action(d, 0.1), Action::Stay);
        assert_eq!(State::SecureGrasp.action(d, 0.1), Action::Stay);
        // A displacement and its correction cancel.
        for s in State::WITH_ROTATION {
            if let Some((t, r)) = s.displacement() {
                match s.action(1.0, 1.0) {
                    Action::Translate(a) => (0..3).for_each(|k| assert_eq!(a[k] + t[k], 0.0)),
                    Action::Rotate(a) => (0..3).for_each(|k| assert_eq!(a[k] + r[k], 0.0)),
                    Action::Stay => unreachable!(),
                }
            }
        }
        for s in State::WITH_ROTATION {
            assert_eq!(s.name().parse::<State>().unwrap(), s);
        }
        assert!("too_wide".parse::<State>().unwrap_err().contains("too_far"));
    }
}
