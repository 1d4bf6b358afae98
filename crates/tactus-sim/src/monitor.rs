//! Ground truth of an object carried by a hand, sampled at every physics step: where it is in
//! the hand, whether it was picked, lost or crushed, when it first touched the surface it is
//! set down on and how hard. It is for judging a trial, never for acting: a controller sees
//! only the hand's sensors.
//!
//! The protocol that drives the hand tells the monitor what it is doing (the stage `S` of its
//! script, when the carry starts and ends, when the lift is over); the monitor keeps, for each
//! judgement, the stage it happened in.
//!
//! Once the carry has begun and the object has left every support (lifted
//! [`MonitorLimits::clearance`] off the table), its next contact with the table or the target
//! surface is its landing ([`Landing`]), judged a deliberate set-down or a drop (a held object
//! that only brushes a support and is carried on has not landed): a hand that sets an object down still holds it as it meets the support (two or more
//! parts of the hand touch it) and moves it slowly (at most [`MonitorLimits::set_down_speed`];
//! a fall of 1 cm already reaches 0.44 m/s), and the object then stays there, upright and at
//! rest. An object that meets the support with nothing holding it, or fast, or that ends
//! tipped over or elsewhere, was dropped. So a safe state that sets the object down on the
//! table can be told from losing it; the older judgement ([`HeldObjectMonitor::lost`]) counts
//! any table contact after the pick as a loss, as the pick-and-place protocol wants it.
use crate::error::SimError;
use crate::scene::SurfaceId;
use crate::sim_hand::SimHand;
use tactus_core::Pose;

/// The thresholds of the judgements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorLimits {
    /// Lost: the object moved this far in the hand (m), or touched the table again after it
    /// was picked.
    pub drop_distance: f64,
    /// The peak impact is the largest object-surface force this long after the first contact
    /// with the target surface (s).
    pub impact_window: f64,
    /// Physics steps in each finger's moving average of its force on the object (the crush
    /// judgement; see [`CrushAverage`]).
    pub crush_steps: usize,
    /// A landing is a set-down only if the object met the support at most this fast (m/s) ...
    pub set_down_speed: f64,
    /// ... while at least this many parts of the hand (fingers, the palm) touched it.
    pub set_down_contacts: usize,
    /// ... and the object ends on that support with its axis within this of vertical (rad)
    /// and moving at most `set_down_speed / 2` (a can resting on the platform still rocks at a
    /// few cm/s after the trial's final settling). Only an object lifted this far (m) off the
    /// table and touching no support has left them: a can that slides in the fingers as the
    /// lift begins rises off the table and back onto it.
    pub upright_rad: f64,
    pub clearance: f64,
}

/// The support an object landed on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Support {
    Table,
    Target,
}

/// The object's first contact with a support after it left them all (see the module's doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landing<S> {
    pub support: Support,
    /// Height of the object's origin then (m): carried `clearance` above it again, a held
    /// object has only brushed the support (contacts flicker on and off as it settles).
    pub z: f64,
    /// Simulation time (s) and the protocol's stage then.
    pub time: f64,
    pub stage: S,
    /// Parts of the hand touching the object at that step, and its speed (m/s).
    pub hand_parts: usize,
    pub speed: f64,
    /// Whether the hand still held it then (see [`MonitorLimits`]); a set-down also needs the
    /// object to end there upright and at rest ([`HeldObjectMonitor::finish`]).
    pub held: bool,
    /// Judged at the end: a deliberate set-down, not a drop.
    pub set_down: bool,
}

/// Each finger's force on the object averaged over the last `steps` physics steps (a ring of
/// per-step forces and running sums, allocated once), and the peak of those averages.
///
/// A single physics step of a rigid contact can spike far above the force the wall carries
/// (solver transients when a link touches or slides); a fragile object yields to a sustained
/// load, so crushing is judged on the average.
#[derive(Debug, Clone)]
pub struct CrushAverage {
    steps: usize,
    ring: Vec<f64>,
    sums: Vec<f64>,
    next: usize,
    peak: f64,
    peak_part: usize,
}

impl CrushAverage {
    /// An average of `fingers` forces over `steps` steps (at least one).
    pub fn new(fingers: usize, steps: usize) -> Self {
        let steps = steps.max(1);
        Self {
            steps,
            ring: vec![0.0; fingers * steps],
            sums: vec![0.0; fingers],
            next: 0,
            peak: 0.0,
            peak_part: 0,
        }
    }

    /// Adds one step's forces (one per finger). Until the window has filled, the average is
    /// over the window's length (the missing steps count as zero force: before the first
    /// sample there was no contact).
    pub fn push(&mut self, forces: &[f64]) {
        let n = self.steps;
        for (i, (&f, sum)) in forces.iter().zip(&mut self.sums).enumerate() {
            let slot = &mut self.ring[i * n + self.next];
            *sum += f - *slot;
            *slot = f;
            if *sum / n as f64 > self.peak {
                self.peak = *sum / n as f64;
                self.peak_part = i;
            }
        }
        self.next = (self.next + 1) % n;
    }

    /// The largest finger average so far (N).
    pub fn peak(&self) -> f64 {
        self.peak
    }

    /// The part (index into the pushed forces) that pressed [`CrushAverage::peak`].
    pub fn peak_part(&self) -> usize {
        self.peak_part
    }
}

/// The monitor of one trial. `S` is the protocol's stage label.
#[derive(Debug, Clone)]
pub struct HeldObjectMonitor<S> {
    limits: MonitorLimits,
    target: SurfaceId,
    start_z: f64,
    reference: Option<Pose>,
    lift_end: Option<f64>,
    picked: bool,
    in_hand_motion: f64,
    carry_motion: f64,
    carrying: bool,
    lost: bool,
    stage: S,
    lost_during: Option<S>,
    peak_stage: S,
    first_contact: Option<f64>,
    peak_impact: f64,
    peak_finger: f64,
    fingers: Vec<f64>,
    crush: CrushAverage,
    /// The carry has begun and the object has left every support since.
    airborne: bool,
    landing: Option<Landing<S>>,
    /// The object moved `drop_distance` in the hand before any landing, in this stage.
    left_hand: Option<S>,
}

impl<S: Copy> HeldObjectMonitor<S> {
    /// A monitor of `sim`'s object as it rests now, to be set down on `target`, starting in
    /// stage `stage`.
    pub fn new(
        sim: &SimHand,
        target: SurfaceId,
        limits: MonitorLimits,
        stage: S,
    ) -> Result<Self, SimError> {
        // One part per finger and one for the rest of the hand (see `SimHand::forces_on_object`).
        let fingers = sim.scene().hand.pads.len() + 1;
        Ok(Self {
            limits,
            target,
            start_z: sim.object_pose()?.position().z,
            reference: None,
            lift_end: None,
            picked: false,
            in_hand_motion: 0.0,
            carry_motion: 0.0,
            carrying: false,
            lost: false,
            stage,
            lost_during: None,
            peak_stage: stage,
            first_contact: None,
            peak_impact: 0.0,
            peak_finger: 0.0,
            fingers: vec![0.0; fingers],
            crush: CrushAverage::new(fingers, limits.crush_steps),
            airborne: false,
            landing: None,
            left_hand: None,
        })
    }

    /// The protocol's stage from now on.
    pub fn set_stage(&mut self, stage: S) {
        self.stage = stage;
    }

    /// Takes the object's place in the hand now as the reference every later in-hand motion is
    /// measured from, and starts the carry.
    pub fn start_carry(&mut self, sim: &SimHand) {
        self.reference = sim
            .object_pose()
            .ok()
            .map(|o| o.relative_to(&sim.palm_pose()));
        self.carrying = true;
    }

    /// Ends the carry (the in-hand motion during the carry is kept).
    pub fn end_carry(&mut self) {
        self.carrying = false;
    }

    /// Judges the lift once, at time `t`: picked when the object is `picked_height` above where
    /// it started and no longer touches the table.
    pub fn judge_lift(&mut self, sim: &SimHand, picked_height: f64) {
        if self.lift_end.is_some() {
            return;
        }
        self.lift_end = Some(sim.time());
        let z = sim.object_pose().map(|p| p.position().z).unwrap_or(0.0);
        self.picked =
            z - self.start_z >= picked_height && sim.object_surface_force(SurfaceId::Table) <= 0.0;
    }

    /// Whether the lift has been judged.
    pub fn lift_judged(&self) -> bool {
        self.lift_end.is_some()
    }

    /// Samples the world after a physics step; `released` once the hand has let go (in-hand
    /// motion is no longer watched).
    pub fn sample(&mut self, sim: &SimHand, released: bool) -> Result<(), SimError> {
        let t = sim.time();
        let object = sim.object_pose()?;
        sim.forces_on_object(&mut self.fingers);
        self.crush.push(&self.fingers);
        if self.crush.peak() > self.peak_finger {
            self.peak_stage = self.stage;
        }
        self.peak_finger = self.crush.peak();
        let on_target = sim.object_surface_force(self.target);
        if self.first_contact.is_none() && on_target > 0.0 {
            self.first_contact = Some(t);
        }
        if let Some(tc) = self.first_contact
            && t - tc <= self.limits.impact_window
        {
            self.peak_impact = self.peak_impact.max(on_target);
        }
        let on_table = sim.object_surface_force(SurfaceId::Table);
        // A held object that touches a support and is carried off it again was not set down
        // there; one that met a support with nothing holding it was dropped, whatever follows.
        let z = object.position().z;
        let clear = z - self.start_z >= self.limits.clearance;
        let touching = on_table > 0.0 || on_target > 0.0;
        if !touching
            && self
                .landing
                .is_some_and(|l| l.held && z - l.z >= self.limits.clearance)
        {
            self.landing = None;
        }
        if self.reference.is_some() && self.landing.is_none() {
            let support = if on_target > 0.0 && self.target != SurfaceId::Table {
                Some(Support::Target)
            } else if on_table > 0.0 {
                Some(Support::Table)
            } else {
                None
            };
            match support {
                None if clear => self.airborne = true,
                None => {}
                Some(support) if self.airborne => {
                    let hand_parts = self.fingers.iter().filter(|&&f| f > 0.0).count();
                    let speed = sim.object_velocity()?.norm();
                    let held = hand_parts >= self.limits.set_down_contacts
                        && speed <= self.limits.set_down_speed;
                    self.landing = Some(Landing {
                        support,
                        z,
                        time: t,
                        stage: self.stage,
                        hand_parts,
                        speed,
                        held,
                        set_down: false,
                    });
                }
                Some(_) => {}
            }
        }
        if let Some(reference) = self.reference {
            let here = object.relative_to(&sim.palm_pose());
            let moved = here.translation_distance(&reference);
            if !released
                && self.landing.is_none()
                && self.left_hand.is_none()
                && moved > self.limits.drop_distance
            {
                self.left_hand = Some(self.stage);
            }
            if !released && self.first_contact.is_none() {
                self.in_hand_motion = self.in_hand_motion.max(moved);
                if self.carrying {
                    self.carry_motion = self.carry_motion.max(moved);
                }
                if moved > self.limits.drop_distance || (self.picked && on_table > 0.0) {
                    self.lost = true;
                    self.lost_during.get_or_insert(self.stage);
                }
            }
        }
        Ok(())
    }

    /// Judges the landing at the end of the trial: a set-down if the hand held the object as
    /// it met the support and it rests there now, upright.
    pub fn finish(&mut self, sim: &SimHand) -> Result<(), SimError> {
        let Some(landing) = self.landing.as_mut() else {
            return Ok(());
        };
        let surface = match landing.support {
            Support::Table => SurfaceId::Table,
            Support::Target => self.target,
        };
        let axis = sim.object_pose()?.transform_vector(&nalgebra::Vector3::z());
        let upright = axis.z >= self.limits.upright_rad.cos();
        let at_rest = sim.object_velocity()?.norm() <= 0.5 * self.limits.set_down_speed;
        landing.set_down =
            landing.held && upright && at_rest && sim.object_surface_force(surface) > 0.0;
        Ok(())
    }

    /// The object's first landing after the carry began, judged by [`Self::finish`].
    pub fn landing(&self) -> Option<Landing<S>> {
        self.landing
    }

    /// Where the object fell, if it did: it moved `drop_distance` in the hand before any
    /// landing (the stage it did), or landed other than by a set-down (the landing's stage).
    /// Unlike [`Self::lost`], a deliberate set-down on the table is no fall.
    pub fn fell(&self) -> Option<S> {
        self.left_hand
            .or(self.landing.filter(|l| !l.set_down).map(|l| l.stage))
    }

    /// Picked at the end of the lift.
    pub fn picked(&self) -> bool {
        self.picked
    }

    /// The object left the hand (moved `drop_distance` in it, or touched the table again after
    /// being picked) before it reached the target surface.
    pub fn lost(&self) -> bool {
        self.lost
    }

    /// The stage in which it was first lost.
    pub fn lost_during(&self) -> Option<S> {
        self.lost_during
    }

    /// Largest in-hand displacement during the carry (m).
    pub fn carry_motion(&self) -> f64 {
        self.carry_motion
    }

    /// Largest in-hand displacement from the reference until the set-down (m).
    pub fn in_hand_motion(&self) -> f64 {
        self.in_hand_motion
    }

    /// Time of the object's first contact with the target surface (s).
    pub fn first_contact(&self) -> Option<f64> {
        self.first_contact
    }

    /// Peak object-target force within the impact window (N); zero before any contact.
    pub fn peak_impact(&self) -> f64 {
        self.peak_impact
    }

    /// Peak of the fingers' averaged forces on the object (N), and the stage it was met in.
    pub fn peak_finger(&self) -> (f64, S) {
        (self.peak_finger, self.peak_stage)
    }

    /// The part of the hand that pressed the peak: the finger of tactile array `k` as
    /// `Some(k)`, the palm and knuckles as `None`.
    pub fn peak_part(&self) -> Option<usize> {
        let part = self.crush.peak_part();
        (part + 1 < self.fingers.len()).then_some(part)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crush_force_is_a_moving_average_so_one_step_spikes_do_not_count() {
        let mut c = CrushAverage::new(2, 5);
        // A one-step spike of 10 N on finger 0 averages to 2 N over five steps.
        c.push(&[10.0, 1.0]);
        for _ in 0..4 {
            c.push(&[0.0, 1.0]);
        }
        assert!((c.peak() - 2.0).abs() < 1e-12, "{}", c.peak());
        // A sustained 4 N load reaches 4 N once it fills the window, and no more.
        for _ in 0..12 {
            c.push(&[4.0, 0.0]);
        }
        assert!((c.peak() - 4.0).abs() < 1e-12, "{}", c.peak());
        assert_eq!(c.peak_part(), 0);
        // The part that pressed the peak follows it.
        for _ in 0..5 {
            c.push(&[0.0, 6.0]);
        }
        assert_eq!((c.peak(), c.peak_part()), (6.0, 1));
        // One step is the per-step peak.
        let mut one = CrushAverage::new(1, 1);
        one.push(&[7.0]);
        one.push(&[1.0]);
        assert_eq!(one.peak(), 7.0);
    }
}
