//! Demonstrations from the kinematic hand ([`super::human`]): people of different hand sizes
//! and habits reach for the four objects while the glove's sensors report as a Nest of Birds
//! does (rate, noise, dropouts). Every draw comes from a seeded stream chosen by (seed, what
//! the draw is for), so a demonstration can be made alone and does not depend on threads.
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use tactus_grasp::demonstration::Grasp;
use tactus_grasp::demonstration::features::rotation;
use tactus_grasp::demonstration::tracker::{Demonstration, Frame, ReferencePose};

use super::config::LfdConfig;
use super::human::Posture;

/// Which set a demonstration belongs to (their draws come from disjoint streams).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Set {
    Train = 0,
    Test = 1,
}

const PERSON_STREAMS: u64 = 2;

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample(StandardNormal)
}

/// A demonstrator: hand size and habits, the same in all their trials.
#[derive(Debug, Clone, PartialEq)]
pub struct Person {
    pub hand_length: f64,
    pub duration: f64,
    pub preshape_start: f64,
    pub peak_aperture: f64,
    /// Their own offsets of each grasp's postures (degrees), in [`Grasp::ALL`] order.
    pub offsets: [Posture; 4],
}

fn jitter(rng: &mut ChaCha8Rng, sd: f64) -> Posture {
    let z = Posture::from_digits([[0.0; 4]; 3]);
    z.map(|_, _, _| sd * normal(rng))
}

/// Person `k` of a run seeded by `seed`.
pub fn person(cfg: &LfdConfig, seed: u64, k: usize) -> Person {
    let mut rng = tactus_core::seed::stream(seed, (PERSON_STREAMS << 32) | k as u64);
    let m = &cfg.motion;
    let mut draw = |mean_sd: [f64; 3]| mean_sd[0] + mean_sd[1] * normal(&mut rng);
    let hand = cfg.anatomy.hand_length;
    let hand_length = draw([hand[0], hand[1], 0.0]).max(0.12);
    let duration = draw(m.duration).max(0.3);
    let preshape_start = draw(m.preshape_start).clamp(0.0, 0.4);
    let peak_aperture = draw(m.peak_aperture).clamp(preshape_start + 0.15, 0.9);
    let offsets = [0; 4].map(|_| jitter(&mut rng, m.person_posture_sd_deg));
    Person {
        hand_length,
        duration,
        preshape_start,
        peak_aperture,
        offsets,
    }
}

/// The minimum-jerk profile `10 u^3 - 15 u^4 + 6 u^5` on `[0, 1]` (Flash and Hogan 1985), the
/// smooth shape of a human reach and of its grip's opening and closing.
pub fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// The hand's posture at fraction `u` of a reach: rest until the preshape starts, opening to
/// `open` by the widest grip, closing to `closed` at completion.
pub fn posture_at(
    rest: &Posture,
    open: &Posture,
    closed: &Posture,
    start: f64,
    peak: f64,
    u: f64,
) -> Posture {
    if u < start {
        *rest
    } else if u < peak {
        rest.lerp(open, min_jerk((u - start) / (peak - start)))
    } else {
        open.lerp(closed, min_jerk((u - peak) / (1.0 - peak)))
    }
}

fn add(a: &Posture, b: &Posture) -> Posture {
    let d = b.digits();
    a.map(|v, i, k| v + d[i][k])
}

/// What shapes demonstration `i` of `grasp` in `set` before the tracker samples it: the
/// person's hand, the reach's timing, its postures at the widest grip and at completion, and
/// the stream the rest of its draws come from.
pub struct Plan {
    pub hand_length: f64,
    pub duration: f64,
    pub start: f64,
    pub peak: f64,
    pub open: Posture,
    /// The posture at the grasp's completion: what the demonstrator's hand ends in.
    pub closed: Posture,
    rng: ChaCha8Rng,
}

/// The plan of demonstration `i` of `grasp` in `set` (the draws [`demonstration`] makes first).
pub fn plan(cfg: &LfdConfig, seed: u64, set: Set, grasp: Grasp, i: usize) -> Plan {
    let m = &cfg.motion;
    let who = person(cfg, seed, i % m.persons);
    let index = ((set as u64) << 32) | ((grasp.index() as u64) << 16) | i as u64;
    let mut rng = tactus_core::seed::stream(seed, index);
    let mut z = || normal(&mut rng);
    let duration = (who.duration + m.duration[2] * z()).max(0.3);
    let start = (who.preshape_start + m.preshape_start[2] * z()).clamp(0.0, 0.4);
    let peak = (who.peak_aperture + m.peak_aperture[2] * z()).clamp(start + 0.1, 0.92);
    let shape = cfg.grasps.get(grasp);
    let own = &who.offsets[grasp.index()];
    let mut rng = tactus_core::seed::stream(seed, index | (1 << 40));
    let open = add(
        &add(&shape.open, own),
        &jitter(&mut rng, m.trial_posture_sd_deg),
    );
    let closed = add(
        &add(&shape.closed, own),
        &jitter(&mut rng, m.trial_posture_sd_deg),
    );
    Plan {
        hand_length: who.hand_length,
        duration,
        start,
        peak,
        open,
        closed,
        rng,
    }
}

/// Demonstration `i` of `grasp` in `set`.
pub fn demonstration(
    cfg: &LfdConfig,
    seed: u64,
    set: Set,
    grasp: Grasp,
    i: usize,
) -> Demonstration {
    let m = &cfg.motion;
    let Plan {
        hand_length,
        duration,
        start,
        peak,
        open,
        closed,
        mut rng,
    } = plan(cfg, seed, set, grasp, i);
    let shape = cfg.grasps.get(grasp);
    let mut z = || normal(&mut rng);
    let object = m.object.map(|v| v + m.object_sd * z());
    let wrist = shape
        .wrist_deg
        .map(|v| (v + m.wrist_sd_deg * z()).to_radians());
    let t = &cfg.tracker;
    let n = (duration * t.rate_hz).floor() as usize;
    let mut frames = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let time = k as f64 / t.rate_hz;
        let u = time / duration;
        let s = min_jerk(u);
        let position: [f64; 3] = [0, 1, 2].map(|a| m.start[a] + s * (object[a] - m.start[a]));
        let angles = wrist.map(|w| s * w);
        let rot = rotation(angles);
        let p = posture_at(&m.rest, &open, &closed, start, peak, u);
        let local = cfg.anatomy.sensors(hand_length, &p);
        let mut z = || normal(&mut rng);
        let noisy = |v: [f64; 3], z: &mut dyn FnMut() -> f64| v.map(|x| x + t.position_sd * z());
        let fingers = local.map(|l| {
            let w = rot * nalgebra::Vector3::from(l);
            noisy([0, 1, 2].map(|a| position[a] + w[a]), &mut z)
        });
        let reference = ReferencePose {
            position: noisy(position, &mut z),
            angles: angles.map(|a| a + t.angle_sd_deg.to_radians() * z()),
        };
        let mut kept = || rng.random::<f64>() >= t.dropout;
        let reference = kept().then_some(reference);
        let fingers = fingers.map(|f| kept().then_some(f));
        frames.push(Frame {
            time,
            reference,
            fingers,
        });
    }
    Demonstration {
        trial: format!(
            "{}_{}_{i}",
            if set == Set::Train { "train" } else { "test" },
            grasp.object()
        ),
        grasp: Some(grasp),
        frames,
    }
}

/// `per_grasp` demonstrations of every grasp in `set`, grasp by grasp in [`Grasp::ALL`] order.
pub fn demonstrations(
    cfg: &LfdConfig,
    seed: u64,
    set: Set,
    per_grasp: usize,
) -> Vec<Demonstration> {
    Grasp::ALL
        .iter()
        .flat_map(|&g| (0..per_grasp).map(move |i| (g, i)))
        .map(|(g, i)| demonstration(cfg, seed, set, g, i))
        .collect()
}
