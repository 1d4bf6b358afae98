//! The holster experiment's constants (paper 000, sections IV-B and IV-C), with defaults.
use serde::{Deserialize, Serialize};
use tactus_grasp::reflex::ReflexParams;
use tactus_sim::holster::HolsterParams;

use crate::error::ExperimentError;

/// Every constant of collection, servoing and judging. Where the paper gives one, the default
/// is the paper's; the others are stated choices.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ReflexConfig {
    /// The reflex itself (p*, delta, step budget, selection alpha).
    pub reflex: ReflexParams,
    pub holster: HolsterParams,
    /// Eq. 3's x, y, z as palm-frame unit vectors: forward/backward along the fingers (palm
    /// +y), far/close along the approach (palm +z), low/high along the handle (palm +x, up
    /// when the tool stands in its holster).
    pub basis: [[f64; 3]; 3],
    /// Noise of the initial guess: sd of its offset along each basis direction (m) and of its
    /// turn about the approach axis (degrees). The paper adds noise to the holster pose without
    /// saying how much; 1.5 cm and 8 degrees (choices) make one or two 3 cm moves typical.
    pub guess_sigma: f64,
    pub guess_rotation_sigma_deg: f64,
    /// Section IV-B: placements per state and readings per placement (10 and 10).
    pub placements: usize,
    pub readings: usize,
    /// Where the training placements are (section IV-B: "10 examples of that state"). The
    /// paper's states are disjoint regions of the hand's pose, each needing its own move
    /// (section III-A), and its secure examples cover "different variations of secure grasps"
    /// (section IV-A.2); its 3 cm step is "small enough as to not overshoot a secure grasp"
    /// (section IV-A.1), so its secure region is at least a step across. Ours is measured
    /// (`tactus reflex region`): on the drill, grasps 3 cm off along any one direction still hold
    /// the pulls and 4 cm off they do not. So secure placements lie anywhere within
    /// `secure_jitter` (3 cm, one step) of the reference grasp along each direction and are kept
    /// only when their grasp holds (`secure_attempts` draws); a state's placements lie
    /// `offset_range` (4 to 6.5 cm) along its direction, beyond the secure region, and within
    /// `jitter` (1.5 cm, half a step) along the others.
    ///
    /// Displacement of a state's placement along its direction (m, uniform range).
    pub offset_range: [f64; 2],
    /// Largest offset along the other directions of a state's placement (m, uniform).
    pub jitter: f64,
    /// Largest offset of a secure training placement along each direction (m).
    pub secure_jitter: f64,
    /// Draws of a secure training placement until one whose grasp holds the lift and the pulls
    /// (the teacher's check; 1: the first draw, unchecked).
    pub secure_attempts: usize,
    /// The teacher's checks of the other states' placements (section III-A: each state a
    /// disjoint region of the hand's pose that needs its move): a placement of a state with a
    /// move must touch the tool with at least `min_fingers` fingers and its grasp must not hold
    /// the lift and the pulls, a no-contact one must touch nothing; up to `state_attempts`
    /// draws, the last kept if none passes. Off: every first draw is kept as drawn. Why on
    /// (`tactus reflex collect --judge` shows it): drawn blindly, 8 or 9 of the 10 "too far"
    /// placements (4 to 6.5 cm back) and half the "too forward" ones closed on air, the
    /// readings of "no contact" under another name, and which of them did differed from seed to
    /// seed; the model's states then differed with them.
    pub state_checks: bool,
    pub state_attempts: usize,
    pub min_fingers: usize,
    /// Beyond the paper: leave out a placement none of whose draws passed its state's check
    /// (the paper's count of 10 a state is then not met). On the drill most "too close"
    /// placements are such: an arm told to push the palm 4 to 6.5 cm into the handle stops at
    /// it (the wrist is compliant) and the grasp there holds.
    pub drop_unchecked: bool,
    /// Beyond the paper: with a force (N), the teacher's check of a "too close" placement is
    /// that the palm presses the handle, the arm's own wrist force along the approach (its
    /// impedance's stiffness times the palm's shortfall from its command) above it, whether or
    /// not the grasp holds; and a secure placement must press less. Absent: the checks above.
    pub press_force: Option<f64>,
    /// Beyond the paper: grasps pooled into each tool's reference configuration (1: the
    /// paper's one grasp at the secure pose) and the largest offset of the extra ones along
    /// each basis direction (m). See [`super::trial::reference_configuration`].
    pub reference_grasps: usize,
    pub reference_jitter: f64,
    /// How far back along the approach a no-contact placement is (m, uniform range).
    pub no_contact_range: [f64; 2],
    /// Turn of a rotational-state placement (degrees, uniform range).
    pub rotation_range_deg: [f64; 2],
    /// Share of each state's placements that train; the rest validate.
    pub train_share: f64,
    /// The arm's moves: the approach starts this far back (m), and the times (s) of the
    /// approach, the fingers' closing and opening, and one adjustment.
    pub approach_back: f64,
    pub approach_time: f64,
    pub close_time: f64,
    pub open_time: f64,
    pub move_time: f64,
    /// The lift out of the holster (m, s) and the hold after it (s).
    pub lift: f64,
    pub lift_time: f64,
    pub hold_time: f64,
    /// Manipulation test: a pull of this force (N) along each world axis both ways, `pull_hold`
    /// s each and `pull_rest` s between; the tool is taken out when it shifts more than
    /// `max_shift` (m) in the palm. 20 N: a firm one-handed tug (estimate), above the heaviest
    /// tool's weight (the drill's 15.7 N), so a grasp that passes holds the tool against a
    /// second tool's weight in any direction.
    pub pull_force: f64,
    pub pull_hold: f64,
    pub pull_rest: f64,
    pub max_shift: f64,
    /// The training tool, and Table I's tools in the paper's order.
    pub reference_tool: String,
    pub tools: Vec<String>,
    /// The tools the paper calls impractical for the hand (left out of the practical total).
    pub impractical: Vec<String>,
    /// The tools the multi-tool variant trains on.
    pub multi_tools: Vec<String>,
}

impl Default for ReflexConfig {
    fn default() -> Self {
        Self {
            reflex: ReflexParams::default(),
            holster: HolsterParams::default(),
            basis: [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]],
            guess_sigma: 0.015,
            guess_rotation_sigma_deg: 8.0,
            placements: 10,
            readings: 10,
            offset_range: [0.04, 0.065],
            jitter: 0.015,
            secure_jitter: 0.03,
            secure_attempts: 5,
            state_checks: true,
            state_attempts: 5,
            min_fingers: 1,
            drop_unchecked: false,
            press_force: None,
            reference_grasps: 1,
            reference_jitter: 0.015,
            no_contact_range: [0.07, 0.1],
            rotation_range_deg: [10.0, 25.0],
            train_share: 0.7,
            approach_back: 0.05,
            approach_time: 0.3,
            close_time: 0.5,
            open_time: 0.3,
            move_time: 0.3,
            lift: 0.12,
            lift_time: 0.6,
            hold_time: 0.5,
            pull_force: 20.0,
            pull_hold: 0.4,
            pull_rest: 0.2,
            max_shift: 0.02,
            reference_tool: "drill".into(),
            tools: [
                "drill",
                "screwdriver",
                "paint_scraper",
                "level",
                "gyro_drill",
                "selfie_stick",
                "air_can",
            ]
            .map(String::from)
            .to_vec(),
            impractical: vec!["selfie_stick".into(), "air_can".into()],
            multi_tools: vec!["drill".into(), "screwdriver".into(), "level".into()],
        }
    }
}

impl ReflexConfig {
    /// This configuration with the keys of the TOML `text` set over it (a table's keys one by
    /// one, the other keys kept), checked.
    pub fn with_keys(&self, text: &str) -> Result<Self, ExperimentError> {
        let bad = |what: String| ExperimentError::Params(format!("reflex config: {what}"));
        let keys: toml::Table = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
        let mut table = toml::Table::try_from(self).map_err(|e| bad(e.to_string()))?;
        // A key the table form cannot hold (an absent wrist law) would come back as its
        // default: refused rather than changed.
        let back: Self = table.clone().try_into().map_err(|e| bad(e.to_string()))?;
        if back != *self {
            return Err(bad(
                "this configuration has no TOML form to set keys over".into()
            ));
        }
        set_keys(&mut table, keys);
        let out: Self = table.try_into().map_err(|e| bad(e.to_string()))?;
        out.validate()?;
        Ok(out)
    }

    /// Checks every value, naming the one at fault.
    pub fn validate(&self) -> Result<(), ExperimentError> {
        self.reflex.validate()?;
        let bad = |what: &str| Err(ExperimentError::Params(format!("reflex config: {what}")));
        for (i, b) in self.basis.iter().enumerate() {
            let n = (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]).sqrt();
            if !(n - 1.0).abs().lt(&1e-6) {
                return bad(&format!("basis[{i}] is not a unit vector"));
            }
        }
        let positive = [
            ("guess_sigma", self.guess_sigma),
            ("jitter", self.jitter),
            ("secure_jitter", self.secure_jitter),
            ("reference_jitter", self.reference_jitter),
            ("approach_back", self.approach_back),
            ("approach_time", self.approach_time),
            ("close_time", self.close_time),
            ("open_time", self.open_time),
            ("move_time", self.move_time),
            ("lift", self.lift),
            ("lift_time", self.lift_time),
            ("hold_time", self.hold_time),
            ("pull_force", self.pull_force),
            ("pull_hold", self.pull_hold),
            ("pull_rest", self.pull_rest),
            ("max_shift", self.max_shift),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(&format!("{k} = {v} must be positive"));
            }
        }
        if let Some(f) = self.press_force
            && !(f.is_finite() && f > 0.0)
        {
            return bad(&format!("press_force = {f} must be positive"));
        }
        if !(self.guess_rotation_sigma_deg.is_finite() && self.guess_rotation_sigma_deg >= 0.0) {
            return bad("guess_rotation_sigma_deg must be >= 0");
        }
        for (k, r) in [
            ("offset_range", self.offset_range),
            ("no_contact_range", self.no_contact_range),
            ("rotation_range_deg", self.rotation_range_deg),
        ] {
            if !(r[0].is_finite() && r[1].is_finite() && 0.0 <= r[0] && r[0] <= r[1]) {
                return bad(&format!("{k} = {r:?} is not a range"));
            }
        }
        if self.secure_attempts == 0 || self.state_attempts == 0 || self.reference_grasps == 0 {
            return bad("secure_attempts, state_attempts and reference_grasps must be at least 1");
        }
        if self.placements < 2 || self.readings == 0 {
            return bad("placements must be at least 2 and readings at least 1");
        }
        if !(self.train_share > 0.0 && self.train_share < 1.0) {
            return bad("train_share must be in (0, 1)");
        }
        if self.tools.is_empty() {
            return bad("tools is empty");
        }
        Ok(())
    }
}

/// Sets `keys` over `table`, a nested table's keys one by one.
fn set_keys(table: &mut toml::Table, keys: toml::Table) {
    for (k, v) in keys {
        match (table.get_mut(&k), v) {
            (Some(toml::Value::Table(t)), toml::Value::Table(inner)) => set_keys(t, inner),
            (_, v) => {
                table.insert(k, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_file_is_the_defaults_and_bad_values_are_named() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/reflex.toml");
        let text = std::fs::read_to_string(path).unwrap();
        let c: ReflexConfig = toml::from_str(&text).unwrap();
        assert_eq!(c, ReflexConfig::default());
        c.validate().unwrap();
        let bad = ReflexConfig {
            pull_force: -1.0,
            ..ReflexConfig::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("pull_force")
        );
        assert!(toml::from_str::<ReflexConfig>("pull_forse = 3.0").is_err());
    }

    #[test]
    fn the_variant_files_are_valid_and_each_changes_something() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/variants");
        let mut n = 0;
        for e in std::fs::read_dir(dir).unwrap() {
            let path = e.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().to_string();
            if !name.starts_with("reflex_") {
                continue;
            }
            let c: ReflexConfig = toml::from_str(&std::fs::read_to_string(&path).unwrap())
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            c.validate().unwrap();
            assert_ne!(c, ReflexConfig::default(), "{name}");
            n += 1;
        }
        assert!(n >= 4, "{n} reflex variant files");
    }

    #[test]
    fn the_improved_file_sets_its_keys_and_nothing_else() {
        let keys = super::super::IMPROVED_CONFIG;
        let d = ReflexConfig::default();
        let expected = ReflexConfig {
            placements: 30,
            drop_unchecked: true,
            reflex: ReflexParams {
                signed_terms: true,
                ..d.reflex.clone()
            },
            ..d.clone()
        };
        // As `--config` reads it (the defaults under it) and set over the defaults.
        assert_eq!(toml::from_str::<ReflexConfig>(keys).unwrap(), expected);
        assert_eq!(d.with_keys(keys).unwrap(), expected);
        // Over another configuration, the other keys stay that configuration's.
        let mine = ReflexConfig {
            placements: 4,
            pull_force: 25.0,
            reflex: ReflexParams {
                p_star: 0.2,
                ..d.reflex.clone()
            },
            ..d.clone()
        };
        let over = mine.with_keys(keys).unwrap();
        assert_eq!((over.placements, over.pull_force), (30, 25.0));
        assert!(over.reflex.signed_terms && over.drop_unchecked);
        assert_eq!(over.reflex.p_star, 0.2);
        // Bad keys are typed errors.
        assert!(d.with_keys("placements = 1").is_err());
        assert!(d.with_keys("placement = 30").is_err());
        assert!(d.with_keys("placements = ").is_err());
        let no_wrist = ReflexConfig {
            holster: HolsterParams {
                wrist: None,
                ..d.holster.clone()
            },
            ..d.clone()
        };
        assert!(no_wrist.with_keys(keys).is_err());
    }
}
