//! Paper 004, section VI and VII-B: the posture mapping from the glove's nine features (Eq. 1)
//! to a robot hand's joints by a two-layer sigmoid network, trained on a few paired poses.
//!
//! In the paper the demonstrator holds a pose and drags the simulated robot hand into the pose
//! that corresponds to it; here the demonstrator's correspondence is a stated rule of the human
//! joint angles (the teacher of [`teacher`]), which the network must learn from the sensors'
//! positions alone. Its error on held-out poses, in degrees, is what the mapping achieves.
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};
use tactus_grasp::demonstration::Grasp;
use tactus_learn::mlp::{Mlp, MlpModel, MlpParams};
use tactus_learn::rows::RowMatrix;

use super::config::LfdConfig;
use super::generate::{person, posture_at};
use super::human::Posture;
use crate::error::ExperimentError;

/// The robot hands and the correspondence schemes of section VII-B.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// Barrett hand, each sensed finger drives one Barrett finger's closure (thumb: the fixed
    /// finger F3, index: F1, little: F2); the spread is held at 0 (Figs. 7 and 8).
    Barrett,
    /// Barrett hand, the paper's alternative (Figs. 11 and 12): thumb and index together close
    /// all three fingers, the little finger drives the spread.
    BarrettSpread,
    /// A Robonaut-like hand: 12 hand joints and 2 wrist joints; the little finger drives the
    /// middle, ring and little fingers (Figs. 9 and 10).
    Robonaut,
}

impl Scheme {
    pub const ALL: [Scheme; 3] = [Scheme::Barrett, Scheme::BarrettSpread, Scheme::Robonaut];

    pub fn name(self) -> &'static str {
        match self {
            Scheme::Barrett => "barrett",
            Scheme::BarrettSpread => "barrett_spread",
            Scheme::Robonaut => "robonaut",
        }
    }

    /// The robot joints, in output order.
    pub fn joints(self) -> Vec<&'static str> {
        match self {
            Scheme::Barrett | Scheme::BarrettSpread => vec!["f1", "f2", "f3", "spread"],
            Scheme::Robonaut => vec![
                "thumb_roll",
                "thumb_pitch",
                "thumb_tip",
                "index_yaw",
                "index_pitch",
                "index_tip",
                "middle_yaw",
                "middle_pitch",
                "middle_tip",
                "ring",
                "little",
                "palm",
                "wrist_pitch",
                "wrist_yaw",
            ],
        }
    }
}

/// Settings of the mapping experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MappingConfig {
    /// Paired poses that train ("usually only a few is sufficient") and held-out poses.
    pub train_samples: usize,
    pub test_samples: usize,
    /// Section VI: 4 hidden units for the Barrett hand, 9 for the Robonaut hand.
    pub barrett_hidden: usize,
    pub robonaut_hidden: usize,
    /// Back-propagation settings (its `hidden` is replaced by the hand's).
    pub mlp: MlpParams,
    /// Sd of each joint of a sampled pose around its grasp's path, degrees.
    pub pose_sd_deg: f64,
}

impl Default for MappingConfig {
    fn default() -> Self {
        Self {
            train_samples: 20,
            test_samples: 200,
            barrett_hidden: 4,
            robonaut_hidden: 9,
            mlp: MlpParams::default(),
            pose_sd_deg: 8.0,
        }
    }
}

impl MappingConfig {
    pub fn validate(&self) -> Result<(), ExperimentError> {
        if self.train_samples < 2 || self.test_samples == 0 {
            return Err(ExperimentError::Params(
                "lfd mapping: train_samples >= 2 and test_samples >= 1".into(),
            ));
        }
        Mlp::new(self.mlp).map_err(tactus_grasp::GraspError::from)?;
        Ok(())
    }
}

/// A finger's flexion as a share of its range (0 straight, 1 fully flexed).
fn flexion(a: &[f64; 4], max: [f64; 3]) -> f64 {
    ((a[1] / max[0] + a[2] / max[1] + a[3] / max[2]) / 3.0).clamp(0.0, 1.0)
}

/// The demonstrator's correspondence: robot joint angles (degrees) for a human posture.
/// Barrett closure spans 0-140 degrees and the spread 0-180 (Barrett BH8-282 specifications);
/// the Robonaut-like joints follow the human joints they stand for.
pub fn teacher(scheme: Scheme, p: &Posture) -> Vec<f64> {
    let finger = [90.0, 110.0, 80.0];
    let thumb = flexion(
        &[0.0, p.thumb[1], p.thumb[2], p.thumb[3]],
        [70.0, 60.0, 80.0],
    );
    let (index, little) = (flexion(&p.index, finger), flexion(&p.little, finger));
    match scheme {
        Scheme::Barrett => vec![140.0 * index, 140.0 * little, 140.0 * thumb, 0.0],
        Scheme::BarrettSpread => {
            let c = 140.0 * (thumb + index) / 2.0;
            vec![c, c, c, 180.0 * little]
        }
        Scheme::Robonaut => {
            let (t, i, l) = (p.thumb, p.index, p.little);
            vec![
                t[1],
                t[2],
                t[3],
                i[0],
                i[1],
                0.5 * (i[2] + i[3]),
                0.5 * l[0],
                l[1],
                0.5 * (l[2] + l[3]),
                l[1] + 0.5 * l[2],
                l[1] + 0.5 * l[2],
                t[0],
                20.0 * (index + little) / 2.0,
                0.5 * t[0],
            ]
        }
    }
}

/// One hand's held-out mapping error.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HandMapping {
    pub scheme: Scheme,
    pub joints: Vec<String>,
    pub hidden: usize,
    pub train_samples: usize,
    pub test_samples: usize,
    /// Root-mean-square error of each joint on the held-out poses, degrees, and over all.
    pub rms_deg: Vec<f64>,
    pub rms_all_deg: f64,
    /// The same for predicting every held-out pose as the training poses' mean (a baseline).
    pub mean_baseline_rms_deg: f64,
    pub training_mse: f64,
    pub epochs: usize,
}

/// Paired samples: a random grasp, a random point along its path, a random person, joint noise;
/// the nine noisy features and the teacher's joints.
fn samples(
    cfg: &LfdConfig,
    seed: u64,
    scheme: Scheme,
    stream: u64,
    n: usize,
) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let mut rng = tactus_core::seed::stream(seed, (3 << 32) | stream);
    let m = &cfg.motion;
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let g = Grasp::ALL[rng.random_range(0..4)];
        let who = person(cfg, seed, rng.random_range(0..m.persons));
        let shape = cfg.grasps.get(g);
        let u: f64 = rng.random();
        let sd = cfg.mapping.pose_sd_deg;
        let p = posture_at(&m.rest, &shape.open, &shape.closed, 0.0, 0.5, u)
            .map(|a, _, _| a + sd * rng.sample::<f64, _>(StandardNormal));
        let p = cfg.anatomy.clamp(&p);
        let s = cfg.anatomy.sensors(who.hand_length, &p);
        let noise = cfg.tracker.position_sd * std::f64::consts::SQRT_2;
        x.push(
            s.iter()
                .flatten()
                .map(|v| v + noise * rng.sample::<f64, _>(StandardNormal))
                .collect(),
        );
        y.push(teacher(scheme, &p));
    }
    (x, y)
}

fn rms(errors: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for e in errors {
        s += e * e;
        n += 1;
    }
    (s / n.max(1) as f64).sqrt()
}

/// Trains one hand's network on a few paired poses and measures it on held-out ones.
pub fn run(cfg: &LfdConfig, seed: u64, scheme: Scheme) -> Result<HandMapping, ExperimentError> {
    run_with_net(cfg, seed, scheme).map(|(m, _)| m)
}

/// [`run`], and the trained network (its outputs in degrees, in [`Scheme::joints`] order).
pub fn run_with_net(
    cfg: &LfdConfig,
    seed: u64,
    scheme: Scheme,
) -> Result<(HandMapping, MlpModel), ExperimentError> {
    let mc = &cfg.mapping;
    let hidden = match scheme {
        Scheme::Robonaut => mc.robonaut_hidden,
        _ => mc.barrett_hidden,
    };
    let s = scheme as u64;
    let (xt, yt) = samples(cfg, seed, scheme, 2 * s, mc.train_samples);
    let (xv, yv) = samples(cfg, seed, scheme, 2 * s + 1, mc.test_samples);
    let to_learn =
        |e: tactus_learn::LearnError| ExperimentError::from(tactus_grasp::GraspError::from(e));
    let net = Mlp::new(MlpParams { hidden, ..mc.mlp })
        .and_then(|m| m.fit(&RowMatrix::from_rows(&xt)?, &RowMatrix::from_rows(&yt)?))
        .map_err(to_learn)?;
    let joints = scheme.joints();
    let mut pred = Vec::with_capacity(xv.len());
    for x in &xv {
        pred.push(net.predict(x).map_err(to_learn)?);
    }
    let per_joint: Vec<f64> = (0..joints.len())
        .map(|j| rms(pred.iter().zip(&yv).map(|(p, y)| p[j] - y[j])))
        .collect();
    let all = rms(pred
        .iter()
        .zip(&yv)
        .flat_map(|(p, y)| p.iter().zip(y).map(|(a, b)| a - b)));
    let mean: Vec<f64> = (0..joints.len())
        .map(|j| yt.iter().map(|y| y[j]).sum::<f64>() / yt.len() as f64)
        .collect();
    let baseline = rms(yv
        .iter()
        .flat_map(|y| y.iter().zip(&mean).map(|(a, b)| a - b)));
    let mapping = HandMapping {
        scheme,
        joints: joints.into_iter().map(String::from).collect(),
        hidden,
        train_samples: mc.train_samples,
        test_samples: mc.test_samples,
        rms_deg: per_joint,
        rms_all_deg: all,
        mean_baseline_rms_deg: baseline,
        training_mse: net.training_mse,
        epochs: net.epochs,
    };
    Ok((mapping, net))
}

/// Root-mean-square difference of two sets of postures (degrees), over every joint.
pub fn rms_between(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    rms(a
        .iter()
        .zip(b)
        .flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| x - y)))
}
