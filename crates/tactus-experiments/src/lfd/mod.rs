//! Paper 004 end to end: demonstrations of the four grasps ([`generate`], or real recordings
//! read by `tactus_grasp::demonstration::tracker`), the grasp HMMs trained on 20 a grasp, the
//! online recogniser run over 10 more a grasp (Table I at the grasp's completion, Table II at
//! half of it), the likelihoods over one grasp (Fig. 6), the posture mapping to the Barrett and
//! Robonaut-like hands ([`mapping`]), and beyond the paper the coarse hierarchy and the
//! posture recogniser on the same demonstrations.
pub mod config;
pub mod generate;
pub mod human;
pub mod mapping;
pub mod pictures;
pub mod simulate;

use std::path::Path;

use serde::{Deserialize, Serialize};
use tactus_grasp::demonstration::Grasp;
use tactus_grasp::demonstration::continuous::ContinuousModels;
use tactus_grasp::demonstration::features::{
    HandFeatures, Observation, feature_series, flat, observations,
};
use tactus_grasp::demonstration::posture::PostureModel;
use tactus_grasp::demonstration::recognise::{GraspModels, Step, decision_at};
use tactus_grasp::demonstration::tracker::Demonstration;

pub use config::LfdConfig;
pub use generate::Set;
pub use mapping::{BarrettCorrespondence, HandMapping, Scheme};
pub use simulate::SimulationResult;

use crate::error::ExperimentError;

/// Paper 004, Table I (grasp recognition at completion) and Table II (at half completion):
/// `[classified][grasped]`, in the order car, pen, cup, glass.
pub const PAPER_TABLE_I: [[usize; 4]; 4] =
    [[7, 0, 0, 1], [3, 10, 0, 0], [0, 0, 10, 0], [0, 0, 0, 9]];
pub const PAPER_TABLE_II: [[usize; 4]; 4] =
    [[5, 2, 0, 1], [4, 7, 7, 0], [0, 1, 3, 0], [1, 0, 0, 9]];
/// Section VII-A's rates: 90% at completion, 60% at half completion.
pub const PAPER_COMPLETE_ACCURACY: f64 = 0.90;
pub const PAPER_HALF_ACCURACY: f64 = 0.60;

/// A confusion matrix, `counts[classified][truth]` as the paper's tables; a demonstration with
/// no decision yet (no observation by then) is counted in `undecided[truth]` and as wrong.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Confusion {
    pub classes: Vec<String>,
    pub counts: Vec<Vec<usize>>,
    pub undecided: Vec<usize>,
    pub accuracy: f64,
}

impl Confusion {
    /// From (truth, decision) pairs over `classes`.
    pub fn from_pairs(classes: Vec<String>, pairs: &[(usize, Option<usize>)]) -> Self {
        let k = classes.len();
        let mut counts = vec![vec![0; k]; k];
        let mut undecided = vec![0; k];
        let mut right = 0;
        for &(t, d) in pairs {
            match d {
                Some(d) => {
                    counts[d][t] += 1;
                    right += usize::from(d == t);
                }
                None => undecided[t] += 1,
            }
        }
        Self {
            classes,
            counts,
            undecided,
            accuracy: right as f64 / pairs.len().max(1) as f64,
        }
    }
}

/// A recogniser's figures on the test demonstrations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recognition {
    /// Table I's and Table II's matrices.
    pub complete: Confusion,
    pub half: Confusion,
    /// The same decisions judged in the coarse hierarchy (large and small diameter one class).
    pub coarse_complete_accuracy: f64,
    pub coarse_half_accuracy: f64,
}

impl Recognition {
    fn from_decisions(truth: &[Grasp], decisions: &[(Option<usize>, Option<usize>)]) -> Self {
        let names = Grasp::ALL.map(|g| g.object().to_string()).to_vec();
        let pairs = |half: bool| -> Vec<(usize, Option<usize>)> {
            truth
                .iter()
                .zip(decisions)
                .map(|(g, d)| (g.index(), if half { d.1 } else { d.0 }))
                .collect()
        };
        let coarse = |half: bool| {
            let p = pairs(half);
            let right = p
                .iter()
                .filter(|(t, d)| {
                    d.is_some_and(|d| Grasp::ALL[d].coarse() == Grasp::ALL[*t].coarse())
                })
                .count();
            right as f64 / p.len().max(1) as f64
        };
        Self {
            complete: Confusion::from_pairs(names.clone(), &pairs(false)),
            half: Confusion::from_pairs(names, &pairs(true)),
            coarse_complete_accuracy: coarse(false),
            coarse_half_accuracy: coarse(true),
        }
    }
}

/// Beyond the paper: the posture recogniser while the HMMs have seen fewer than
/// `switch_observations` observations, the faithful HMMs from then on (the HMMs need the
/// closing movement, the posture recogniser only where the fingers are; Tables I and II).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CombinedResult {
    pub switch_observations: usize,
    pub recognition: Recognition,
}

/// The combined recogniser's decision at time `t`: the HMMs' once they have `switch`
/// observations by then, the posture recogniser's before.
pub fn combined_decision(
    obs: &[Observation],
    run: &HmmRun,
    posture: Option<usize>,
    t: f64,
    switch: usize,
) -> Option<usize> {
    let seen = obs.iter().take_while(|o| o.time <= t + 1e-9).count();
    if seen >= switch {
        decision_at(obs, &run.steps, t)
    } else {
        posture
    }
}

/// The coarse hierarchy's figures (beyond the paper, its section VIII's future work).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CoarseResult {
    /// The faithful recogniser's decisions, judged in three classes.
    pub faithful_complete: f64,
    pub faithful_half: f64,
    /// Three HMMs trained on the merged classes (the diameter grasps' sequences pooled).
    pub merged: Confusion,
    pub merged_half: Confusion,
    /// The posture recogniser's decisions, judged in three classes.
    pub posture_complete: f64,
    pub posture_half: f64,
}

/// Paper 004's Fig. 6: the smoothed likelihoods `log W(P_j)` after each observation of one
/// demonstration, and Eq. 3's `seqL`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LikelihoodTrace {
    pub trial: String,
    pub grasp: Grasp,
    pub classes: Vec<String>,
    pub times: Vec<f64>,
    /// `[step][class]`.
    pub log_smoothed: Vec<Vec<f64>>,
    pub seq_len: Vec<usize>,
    pub completion_time: f64,
}

/// How many observations Eq. 2 emits and how long Eq. 3's sequences are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObservationStats {
    pub mean_per_demonstration: f64,
    pub min_per_demonstration: usize,
    pub max_per_demonstration: usize,
    /// Mean `seqL` at completion over the test demonstrations.
    pub mean_seq_len_at_completion: f64,
    /// Mean completion time, s.
    pub mean_completion_time: f64,
}

/// The experiment's result, written as `lfd.json`: the faithful recogniser's figures at the
/// top, the improvements and the mapping beside them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LfdResult {
    pub seed: u64,
    pub train_per_grasp: usize,
    pub test_per_grasp: usize,
    pub complete_accuracy: f64,
    pub half_accuracy: f64,
    pub complete_confusion: Confusion,
    pub half_confusion: Confusion,
    pub paper_complete_accuracy: f64,
    pub paper_half_accuracy: f64,
    pub paper_table_i: Vec<Vec<usize>>,
    pub paper_table_ii: Vec<Vec<usize>>,
    /// Beyond the paper: the posture recogniser on the same demonstrations.
    pub improved: Recognition,
    /// Beyond the paper: the posture recogniser early, the HMMs late.
    pub combined: CombinedResult,
    /// Beyond the paper: continuous-emission (Gaussian) HMMs on Eq. 1's nine values, one a
    /// grasp, deciding by the likelihood of the observed prefix.
    pub continuous: Recognition,
    pub coarse: CoarseResult,
    pub observations: ObservationStats,
    pub fig6: LikelihoodTrace,
    /// Section VII-B: held-out joint error of each hand's mapping.
    pub mapping: Vec<HandMapping>,
    /// Sections VII-B and VIII in MuJoCo: the power grasps' mapped and teacher postures driven
    /// on the simulated hands ([`simulate`]). Absent for recorded demonstrations, whose true
    /// postures (the teacher's input) are unknown.
    pub simulation: Option<SimulationResult>,
}

/// The grasp of a demonstration, or an error naming it (training needs labels).
fn label(d: &Demonstration) -> Result<Grasp, ExperimentError> {
    d.grasp.ok_or_else(|| {
        ExperimentError::Params(format!("demonstration {:?} has no grasp label", d.trial))
    })
}

/// Observations of every demonstration (Eq. 1 and Eq. 2).
pub fn all_observations(
    cfg: &LfdConfig,
    demos: &[Demonstration],
) -> Result<Vec<Vec<Observation>>, ExperimentError> {
    demos
        .iter()
        .map(|d| Ok(observations(d, cfg.discretise)?))
        .collect()
}

/// Section V: one HMM a class, `class_of` giving each demonstration's class among `classes`.
pub fn train_models(
    cfg: &LfdConfig,
    demos: &[Demonstration],
    obs: &[Vec<Observation>],
    classes: Vec<String>,
    class_of: impl Fn(Grasp) -> usize,
) -> Result<GraspModels, ExperimentError> {
    let mut seqs = vec![Vec::new(); classes.len()];
    for (d, o) in demos.iter().zip(obs) {
        seqs[class_of(label(d)?)].push(flat(o));
    }
    Ok(GraspModels::train(cfg.recogniser, classes, &seqs)?)
}

/// The four grasps' models (section V).
pub fn train(cfg: &LfdConfig, demos: &[Demonstration]) -> Result<GraspModels, ExperimentError> {
    let obs = all_observations(cfg, demos)?;
    train_models(cfg, demos, &obs, object_names(), Grasp::index)
}

fn object_names() -> Vec<String> {
    Grasp::ALL.map(|g| g.object().to_string()).to_vec()
}

/// The online recogniser's run over one demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct HmmRun {
    /// Its decision at completion and at half completion (`None`: no observation yet).
    pub complete: Option<usize>,
    pub half: Option<usize>,
    /// Every step.
    pub steps: Vec<Step>,
}

/// Runs the online recogniser over one demonstration's observations.
pub fn hmm_decisions(
    models: &GraspModels,
    demo: &Demonstration,
    obs: &[Observation],
) -> Result<HmmRun, ExperimentError> {
    let steps = models.recognise(obs)?;
    let done = demo.completion_time();
    Ok(HmmRun {
        complete: decision_at(obs, &steps, done),
        half: decision_at(obs, &steps, done / 2.0),
        steps,
    })
}

/// Eq. 1 series of a demonstration with times from its first frame.
fn series(d: &Demonstration) -> Vec<(f64, HandFeatures)> {
    let t0 = d.frames.first().map_or(0.0, |f| f.time);
    feature_series(d)
        .into_iter()
        .map(|(t, p)| (t - t0, p))
        .collect()
}

/// The Eq. 1 series of the demonstrations, grouped by grasp (in [`Grasp::ALL`] order).
fn series_by_grasp(
    demos: &[Demonstration],
) -> Result<Vec<Vec<Vec<HandFeatures>>>, ExperimentError> {
    let mut by_class = vec![Vec::new(); Grasp::ALL.len()];
    for d in demos {
        by_class[label(d)?.index()].push(series(d).into_iter().map(|(_, p)| p).collect());
    }
    Ok(by_class)
}

/// The posture recogniser (beyond the paper) trained on the training demonstrations.
pub fn train_posture(
    cfg: &LfdConfig,
    demos: &[Demonstration],
) -> Result<PostureModel, ExperimentError> {
    Ok(PostureModel::train(cfg.posture, &series_by_grasp(demos)?)?)
}

/// The posture recogniser's decisions at completion and at half completion.
pub fn posture_decisions(
    model: &PostureModel,
    demo: &Demonstration,
) -> Result<(Option<usize>, Option<usize>), ExperimentError> {
    frame_decisions(demo, |f| Ok(model.decisions(f)?))
}

/// The continuous recogniser (beyond the paper) trained on the training demonstrations.
pub fn train_continuous(
    cfg: &LfdConfig,
    demos: &[Demonstration],
) -> Result<ContinuousModels, ExperimentError> {
    Ok(ContinuousModels::train(
        cfg.continuous,
        &series_by_grasp(demos)?,
    )?)
}

/// The continuous recogniser's decisions at completion and at half completion.
pub fn continuous_decisions(
    models: &ContinuousModels,
    demo: &Demonstration,
) -> Result<(Option<usize>, Option<usize>), ExperimentError> {
    frame_decisions(demo, |f| Ok(models.decisions(f)?))
}

/// The decisions at completion and at half completion of a recogniser that decides after
/// every frame of the Eq. 1 series (`decide` gives one decision a frame).
fn frame_decisions(
    demo: &Demonstration,
    decide: impl Fn(&[HandFeatures]) -> Result<Vec<usize>, ExperimentError>,
) -> Result<(Option<usize>, Option<usize>), ExperimentError> {
    let s = series(demo);
    let feats: Vec<HandFeatures> = s.iter().map(|(_, p)| *p).collect();
    let dec = decide(&feats)?;
    let done = demo.completion_time();
    let at = |t: f64| {
        s.iter()
            .zip(&dec)
            .take_while(|((time, _), _)| *time <= t + 1e-9)
            .last()
            .map(|(_, d)| *d)
    };
    Ok((at(done), at(done / 2.0)))
}

/// The whole experiment on demonstrations made with `seed`.
pub fn run(cfg: &LfdConfig, seed: u64) -> Result<LfdResult, ExperimentError> {
    run_watched(cfg, seed, &mut |_| {})
}

/// [`run`], showing `watch` every posture of the simulation as it ends (for pictures).
pub fn run_watched(
    cfg: &LfdConfig,
    seed: u64,
    watch: &mut dyn FnMut(simulate::PostureRun),
) -> Result<LfdResult, ExperimentError> {
    cfg.validate()?;
    let train_demos = generate::demonstrations(cfg, seed, Set::Train, cfg.train_per_grasp);
    let test_demos = generate::demonstrations(cfg, seed, Set::Test, cfg.test_per_grasp);
    let (mut r, t) = evaluate_with_nets(cfg, seed, &train_demos, &test_demos)?;
    r.simulation = Some(simulate::run_watched(
        cfg,
        seed,
        &t.nets,
        t.calibration,
        watch,
    )?);
    Ok(r)
}

/// The experiment on given demonstrations (generated or read from recordings), without the
/// simulation (which needs the demonstrations' true postures).
pub fn evaluate(
    cfg: &LfdConfig,
    seed: u64,
    train_demos: &[Demonstration],
    test_demos: &[Demonstration],
) -> Result<LfdResult, ExperimentError> {
    evaluate_with_nets(cfg, seed, train_demos, test_demos).map(|(r, _)| r)
}

/// [`evaluate`], and each scheme's trained mapping network.
fn evaluate_with_nets(
    cfg: &LfdConfig,
    seed: u64,
    train_demos: &[Demonstration],
    test_demos: &[Demonstration],
) -> Result<(LfdResult, mapping::Trained), ExperimentError> {
    let train_obs = all_observations(cfg, train_demos)?;
    let test_obs = all_observations(cfg, test_demos)?;
    let models = train_models(cfg, train_demos, &train_obs, object_names(), Grasp::index)?;
    let truth: Vec<Grasp> = test_demos.iter().map(label).collect::<Result<_, _>>()?;
    let mut faithful = Vec::new();
    let mut seq_lens = Vec::new();
    let mut fig6 = None;
    let mut runs = Vec::with_capacity(test_demos.len());
    for (d, o) in test_demos.iter().zip(&test_obs) {
        let run = hmm_decisions(&models, d, o)?;
        faithful.push((run.complete, run.half));
        let steps = &run.steps;
        if let Some(s) = steps.last() {
            seq_lens.push(s.seq_len as f64);
        }
        if fig6.is_none() && d.grasp == Some(Grasp::LargeDiameter) {
            fig6 = Some(LikelihoodTrace {
                trial: d.trial.clone(),
                grasp: Grasp::LargeDiameter,
                classes: object_names(),
                times: o.iter().map(|x| x.time).collect(),
                log_smoothed: steps.iter().map(|s| s.log_smoothed.clone()).collect(),
                seq_len: steps.iter().map(|s| s.seq_len).collect(),
                completion_time: d.completion_time(),
            });
        }
        runs.push(run);
    }
    let faithful = Recognition::from_decisions(&truth, &faithful);
    let posture = train_posture(cfg, train_demos)?;
    let improved: Vec<_> = test_demos
        .iter()
        .map(|d| posture_decisions(&posture, d))
        .collect::<Result<_, _>>()?;
    let switch = cfg.combined_switch_observations;
    let combined: Vec<_> = test_demos
        .iter()
        .zip(&test_obs)
        .zip(runs.iter().zip(&improved))
        .map(|((d, o), (run, p))| {
            let done = d.completion_time();
            (
                combined_decision(o, run, p.0, done, switch),
                combined_decision(o, run, p.1, done / 2.0, switch),
            )
        })
        .collect();
    let combined = CombinedResult {
        switch_observations: switch,
        recognition: Recognition::from_decisions(&truth, &combined),
    };
    let improved = Recognition::from_decisions(&truth, &improved);
    let continuous = train_continuous(cfg, train_demos)?;
    let continuous: Vec<_> = test_demos
        .iter()
        .map(|d| continuous_decisions(&continuous, d))
        .collect::<Result<_, _>>()?;
    let continuous = Recognition::from_decisions(&truth, &continuous);
    let coarse_names: Vec<String> = Grasp::COARSE_NAMES.map(String::from).to_vec();
    let merged = train_models(
        cfg,
        train_demos,
        &train_obs,
        coarse_names.clone(),
        Grasp::coarse,
    )?;
    let mut merged_pairs = (Vec::new(), Vec::new());
    for ((d, o), g) in test_demos.iter().zip(&test_obs).zip(&truth) {
        let run = hmm_decisions(&merged, d, o)?;
        merged_pairs.0.push((g.coarse(), run.complete));
        merged_pairs.1.push((g.coarse(), run.half));
    }
    let counts: Vec<usize> = test_obs.iter().map(Vec::len).collect();
    let n = counts.len().max(1) as f64;
    let observations = ObservationStats {
        mean_per_demonstration: counts.iter().sum::<usize>() as f64 / n,
        min_per_demonstration: counts.iter().copied().min().unwrap_or(0),
        max_per_demonstration: counts.iter().copied().max().unwrap_or(0),
        mean_seq_len_at_completion: seq_lens.iter().sum::<f64>() / seq_lens.len().max(1) as f64,
        mean_completion_time: test_demos
            .iter()
            .map(Demonstration::completion_time)
            .sum::<f64>()
            / n,
    };
    let trained = mapping::run_all(cfg, seed)?;
    let mapping = trained.mapping.clone();
    let fig6 = fig6.ok_or_else(|| {
        ExperimentError::Params(
            "no test demonstration of the large diameter grasp (car) for Fig. 6".into(),
        )
    })?;
    let table = |t: [[usize; 4]; 4]| t.iter().map(|r| r.to_vec()).collect();
    let result = LfdResult {
        seed,
        train_per_grasp: cfg.train_per_grasp,
        test_per_grasp: cfg.test_per_grasp,
        complete_accuracy: faithful.complete.accuracy,
        half_accuracy: faithful.half.accuracy,
        coarse: CoarseResult {
            faithful_complete: faithful.coarse_complete_accuracy,
            faithful_half: faithful.coarse_half_accuracy,
            merged: Confusion::from_pairs(coarse_names.clone(), &merged_pairs.0),
            merged_half: Confusion::from_pairs(coarse_names, &merged_pairs.1),
            posture_complete: improved.coarse_complete_accuracy,
            posture_half: improved.coarse_half_accuracy,
        },
        complete_confusion: faithful.complete,
        half_confusion: faithful.half,
        paper_complete_accuracy: PAPER_COMPLETE_ACCURACY,
        paper_half_accuracy: PAPER_HALF_ACCURACY,
        paper_table_i: table(PAPER_TABLE_I),
        paper_table_ii: table(PAPER_TABLE_II),
        improved,
        combined,
        continuous,
        observations,
        fig6,
        mapping,
        simulation: None,
    };
    Ok((result, trained))
}

/// Writes `lfd.json` into `dir`.
pub fn write(result: &LfdResult, dir: &Path) -> Result<(), ExperimentError> {
    std::fs::create_dir_all(dir).map_err(|e| ExperimentError::io(dir, e))?;
    let text = serde_json::to_string_pretty(result)
        .map_err(|e| ExperimentError::Params(format!("lfd result as JSON: {e}")))?;
    tactus_io::atomic::write(&dir.join("lfd.json"), text.as_bytes())?;
    Ok(())
}

/// Paper 004's part of the demo: the experiment with the default configuration, written as
/// `lfd.json` into the demo's directory, and pictures of the mapped postures drawn there
/// ([`pictures::run_pictured`]).
pub fn demo(
    ctx: &crate::demo::DemoContext,
) -> Result<
    (
        LfdResult,
        crate::pictures::Pictures<crate::pictures::Series>,
    ),
    ExperimentError,
> {
    ctx.progress
        .start("paper 004: grasps from human demonstration", 1);
    let r = pictures::run_pictured(&LfdConfig::default(), ctx.seed, &ctx.out);
    ctx.progress.finish();
    let (r, pictures) = r?;
    write(&r, &ctx.out)?;
    Ok((r, pictures))
}

#[cfg(test)]
mod tests;
