//! The windowed proportional control law and the detectors of slip and placement, as pure
//! functions of the filtered signals.
use super::event::PlacementCue;

/// Whether an error `F_des,i - F_obs,i` lies inside the open tolerance window
/// `(dF-, dF+)`, where the law leaves the finger alone.
#[inline]
pub fn in_window(error: f64, delta_f_minus: f64, delta_f_plus: f64) -> bool {
    delta_f_minus < error && error < delta_f_plus
}

/// Paper 003, section 2.4: `p_i(F_des,i - F_obs,i) = 0` inside `(dF-, dF+)`, else
/// `K_F (F_des,i - F_obs,i)`, the finger angle change (rad) commanded for one cycle. A positive
/// error (too little pressure) closes the finger.
#[inline]
pub fn windowed_proportional(error: f64, delta_f_minus: f64, delta_f_plus: f64, k_f: f64) -> f64 {
    if in_window(error, delta_f_minus, delta_f_plus) {
        0.0
    } else {
        k_f * error
    }
}

/// The regulated grip's law ([`super::GripLaw::Regulated`]) for one finger: whether the error
/// `e = F_des - F` lies within `deadband` of the target `f_des` (there the finger is left
/// alone), and the command change `clamp(gain e, -max_step, max_step)` (rad) outside it. The
/// change is added to the commanded angle, so the law integrates; the bound keeps one cycle's
/// change of force at the pad small whatever the error (a lost contact, a fresh target).
#[inline]
pub fn bounded_integral(
    error: f64,
    f_des: f64,
    deadband: f64,
    gain: f64,
    max_step: f64,
) -> (bool, f64) {
    if error.abs() <= deadband * f_des.abs() {
        (true, 0.0)
    } else {
        (false, (gain * error).clamp(-max_step, max_step))
    }
}

/// Euclidean norm of `values` over the fingers flagged in `mask`.
#[inline]
fn masked_norm(values: &[f64], mask: &[bool]) -> f64 {
    values
        .iter()
        .zip(mask)
        .filter(|(_, m)| **m)
        .map(|(v, _)| v * v)
        .sum::<f64>()
        .sqrt()
}

/// The slip detector's reading at one sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SlipCheck {
    /// Whether a slip is detected.
    pub detected: bool,
    /// `|F~_obs|`: norm of the per-finger high-frequency disturbance (counts).
    pub magnitude: f64,
    /// `eps_slip |F_obs|`, or the floor when that is higher: the threshold it must exceed
    /// (counts).
    pub threshold: f64,
    /// `|F_obs,BP|`: norm of the per-finger mid-range disturbance (counts).
    pub bandpass: f64,
}

/// Paper 003, section 2.4 (Lift & Hold): slip when the high-passed disturbance exceeds
/// `|F_obs| eps_slip` (Weber's law: a stronger grip needs a larger disturbance to be noticed)
/// while the band-passed disturbance stays below `eps_BP` (so the controller's own grip-force
/// increases, which are mid-range, are not taken for slip).
///
/// `f_obs` is the per-finger maximum of the low-passed pressures; `f_highpass` and
/// `f_bandpass` the per-finger maxima of the magnitudes of the high- and band-passed pressures
/// (a slip shows as a drop as well as a rise, so the sign of a disturbance is not kept). Only
/// the fingers flagged in `engaged` (those in contact with the object) count.
///
/// `floor` (counts; 0 in the paper) is an absolute threshold under the Weber one: Weber's law
/// fails near the threshold of feeling, and a grip the pads hardly read (a contact on the
/// fingertips, past the last cell) puts `eps_slip |F_obs|` below the sensors' own noise, so
/// that every sample's quantisation "slips".
pub fn detect_slip(
    f_obs: &[f64],
    f_highpass: &[f64],
    f_bandpass: &[f64],
    engaged: &[bool],
    (eps_slip, floor): (f64, f64),
    eps_bp: f64,
) -> SlipCheck {
    let magnitude = masked_norm(f_highpass, engaged);
    let threshold = (eps_slip * masked_norm(f_obs, engaged)).max(floor);
    let bandpass = masked_norm(f_bandpass, engaged);
    SlipCheck {
        detected: magnitude > threshold && bandpass < eps_bp,
        magnitude,
        threshold,
        bandpass,
    }
}

/// Paper 003, section 2.4 (Replace): "a placement is considered when the controller detects
/// a slip or when `|a~| > eps_a`". `accel_disturbance` is `|a~|`, absent on a hand without a
/// palm accelerometer (the first TakkTile), where only slip can tell.
pub fn detect_placement(
    slip: &SlipCheck,
    accel_disturbance: Option<f64>,
    eps_a: f64,
) -> Option<(PlacementCue, f64)> {
    if let Some(a) = accel_disturbance
        && a > eps_a
    {
        return Some((PlacementCue::Acceleration, a));
    }
    if slip.detected {
        return Some((PlacementCue::Slip, slip.magnitude));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn law_is_zero_inside_the_open_window_and_proportional_outside() {
        let (lo, hi, k) = (-5.0, 40.0, 0.0036);
        assert_eq!(windowed_proportional(0.0, lo, hi, k), 0.0);
        assert_eq!(windowed_proportional(39.9, lo, hi, k), 0.0);
        assert_eq!(windowed_proportional(-4.9, lo, hi, k), 0.0);
        // The window is open: its edges are outside.
        assert!((windowed_proportional(40.0, lo, hi, k) - 0.144).abs() < 1e-15);
        assert!((windowed_proportional(-5.0, lo, hi, k) + 0.018).abs() < 1e-15);
        assert!((windowed_proportional(100.0, lo, hi, k) - 0.36).abs() < 1e-15);
        assert!(windowed_proportional(-20.0, lo, hi, k) < 0.0);
    }

    #[test]
    fn bounded_integral_rests_in_its_band_and_never_steps_beyond_its_bound() {
        let (gain, step) = (1e-4, 0.003);
        // Within 15 % of a 100-count target: left alone.
        assert_eq!(bounded_integral(14.0, 100.0, 0.15, gain, step), (true, 0.0));
        assert_eq!(
            bounded_integral(-15.0, 100.0, 0.15, gain, step),
            (true, 0.0)
        );
        // Outside it: proportional to the error, with its sign.
        let (inside, u) = bounded_integral(20.0, 100.0, 0.15, gain, step);
        assert!(!inside);
        assert!((u - 0.002).abs() < 1e-15);
        let (_, u) = bounded_integral(-20.0, 100.0, 0.15, gain, step);
        assert!((u + 0.002).abs() < 1e-15);
        // A large error (no contact yet, or a crushing squeeze) moves at most one step.
        assert_eq!(bounded_integral(1000.0, 100.0, 0.15, gain, step).1, step);
        assert_eq!(bounded_integral(-1000.0, 100.0, 0.15, gain, step).1, -step);
    }

    #[test]
    fn bounded_integral_settles_a_stiff_finger_on_its_target() {
        // A synthetic finger: the summed pressure is the command's lead over the contact
        // angle times 30 800 counts a radian (the MX-28 through a 50 mm lever), zero while
        // the command is short of the contact.
        let counts_per_rad = 30_800.0;
        let contact = 0.8;
        let sum = |command: f64| ((command - contact) * counts_per_rad).max(0.0);
        let (f_des, gain, step) = (60.0, 0.4 / counts_per_rad, 0.003);
        let mut command = contact - 0.01;
        let mut largest: f64 = 0.0;
        for _ in 0..40 {
            let (_, u) = bounded_integral(f_des - sum(command), f_des, 0.15, gain, step);
            command += u;
            largest = largest.max(sum(command));
        }
        let f = sum(command);
        assert!((f - f_des).abs() <= 0.15 * f_des, "settled at {f}");
        // The approach never overshoots by more than one bounded step's force.
        assert!(largest <= f_des + step * counts_per_rad, "peak {largest}");
        // The improved controller's K_F (0.001 rad a count) without the bound overshoots the
        // target 25-fold on the first step that reaches the contact.
        let mut command = contact - 0.01;
        let mut largest: f64 = 0.0;
        for _ in 0..40 {
            let (_, u) = bounded_integral(f_des - sum(command), f_des, 0.15, 0.001, 1.0);
            command += u;
            largest = largest.max(sum(command));
        }
        assert!(largest > 20.0 * f_des, "peak {largest}");
    }

    #[test]
    fn slip_needs_a_weber_sized_disturbance_and_a_quiet_mid_band() {
        let engaged = [true, true, false];
        let f_obs = [30.0, 40.0, 200.0]; // |F_obs| over engaged = 50
        let quiet = [0.0, 0.0, 0.0];
        let small = [0.1, 0.1, 100.0];
        let big = [40.0, 40.0, 0.0]; // norm 56.6 > 50
        assert!(!detect_slip(&f_obs, &small, &quiet, &engaged, (1.0, 0.0), 0.25).detected);
        let s = detect_slip(&f_obs, &big, &quiet, &engaged, (1.0, 0.0), 0.25);
        assert!(s.detected);
        assert!((s.threshold - 50.0).abs() < 1e-12);
        // A grip-force change shows in the band-pass and vetoes the slip.
        let busy = [0.3, 0.0, 0.0];
        assert!(!detect_slip(&f_obs, &big, &busy, &engaged, (1.0, 0.0), 0.25).detected);
        // A lower Weber fraction detects smaller slips.
        assert!(detect_slip(&f_obs, &[5.0, 5.0, 0.0], &quiet, &engaged, (0.1, 0.0), 0.25).detected);
    }

    #[test]
    fn a_floor_keeps_quantisation_noise_on_a_grip_the_pads_hardly_read_from_slipping() {
        // A firm grip on the fingertips: the largest cells read a few counts, and their
        // half-count quantisation high-passes to a norm of about 2 counts.
        let engaged = [true, true, true];
        let f_obs = [3.0, 2.5, 4.0];
        let noise = [1.0, 1.0, 1.5];
        let quiet = [0.0; 3];
        let weber = detect_slip(&f_obs, &noise, &quiet, &engaged, (0.3, 0.0), 1e9);
        assert!(weber.detected, "{weber:?}");
        let floored = detect_slip(&f_obs, &noise, &quiet, &engaged, (0.3, 5.0), 1e9);
        assert!(!floored.detected);
        assert_eq!(floored.threshold, 5.0);
        // A real slip's burst passes the floor, and on a firm grip of full-scale cells the
        // Weber threshold is the higher one and the floor changes nothing.
        let burst = [6.0, 5.0, 4.0];
        assert!(detect_slip(&f_obs, &burst, &quiet, &engaged, (0.3, 5.0), 1e9).detected);
        let full = [255.0; 3];
        let a = detect_slip(&full, &burst, &quiet, &engaged, (0.3, 5.0), 1e9);
        let b = detect_slip(&full, &burst, &quiet, &engaged, (0.3, 0.0), 1e9);
        assert_eq!(a, b);
    }

    #[test]
    fn placement_by_acceleration_or_slip() {
        let none = SlipCheck::default();
        let slip = SlipCheck {
            detected: true,
            magnitude: 3.0,
            ..Default::default()
        };
        assert_eq!(detect_placement(&none, Some(0.001), 0.008), None);
        assert_eq!(
            detect_placement(&none, Some(0.5), 0.008),
            Some((PlacementCue::Acceleration, 0.5))
        );
        assert_eq!(
            detect_placement(&slip, None, 0.008),
            Some((PlacementCue::Slip, 3.0))
        );
        assert_eq!(detect_placement(&none, None, 0.008), None);
    }
}
