//! Paper 000 end to end: the reflex trained on the drill (section IV-B), then Table I on the
//! drill and six novel tools (section IV-C), each from its one reference secure grasp, and the
//! variants beyond the paper (rotational states, training on several tools, pressure terms) on
//! the same trials.
pub mod config;
pub mod pictures;
pub mod trial;

use std::collections::BTreeMap;
use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use tactus_grasp::reflex::{GuardParams, ReflexModel, ReflexParams, State};
use tactus_sim::holster::HolsterWorld;
use tactus_sim::mjcf::WorldOptions;
use tactus_sim::{Catalog, HandModel};

pub use config::ReflexConfig;
pub use trial::{Collected, Outcome, PlacementTruth, Step, TrialRecord};

use crate::error::ExperimentError;

/// Paper 000, Table I: (tool, in-hand, manipulation), and its totals.
pub const PAPER_TABLE: [(&str, f64, f64); 7] = [
    ("drill", 1.00, 1.00),
    ("screwdriver", 1.00, 0.83),
    ("paint_scraper", 1.00, 0.67),
    ("level", 0.83, 0.67),
    ("gyro_drill", 1.00, 0.50),
    ("selfie_stick", 1.00, 0.33),
    ("air_can", 1.00, 0.17),
];
pub const PAPER_TOTAL: (f64, f64) = (0.98, 0.60);
pub const PAPER_PRACTICAL: (f64, f64) = (0.97, 0.73);
/// Section IV-B's surviving terms and validation accuracy.
pub const PAPER_TERMS: [&str; 2] = ["d_index*d_pinky", "d_middle*d_pinky"];
pub const PAPER_ACCURACY: f64 = 0.89;

/// The reflex variants measured on the same trials.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// The paper's model: the drill, eight states, joint distances and their products.
    Faithful,
    /// Beyond the paper: two rotational states (turns about the approach axis).
    Rotational,
    /// Beyond the paper: trained on several tools, each with its own reference.
    MultiTool,
    /// Beyond the paper: the fingertip pressures as candidate terms.
    Pressure,
    /// Beyond the paper: the signed joint offsets as candidate terms.
    Signed,
    /// Beyond the paper: the faithful model, moved by the guarded policy
    /// ([`tactus_grasp::reflex::Guard`]: no pose tried twice, a leash around the first guess,
    /// and a move on no contact).
    Guarded,
    /// Beyond the paper (its future work): the faithful model, each tool's reference learned
    /// from experience: after every trial whose grasp held the pulls, `q*_k` becomes the mean of
    /// the one-shot reference and the joint readings the reflex called secure in those trials.
    LearnedReference,
    /// Beyond the paper: signed offsets and pressures as candidate terms, the guarded policy
    /// and the learned references together.
    Combined,
    /// Beyond the paper, the recommended reflex: the faithful policy and references, trained
    /// with the keys of [`IMPROVED_CONFIG`] set over the run's configuration (the signed
    /// offsets as candidate terms, 30 placements a state, the placements no draw of which
    /// passed the teacher's check left out).
    Improved,
}

/// The improved variant's training keys (`configs/variants/reflex_improved.toml`), set over
/// the run's configuration by [`Variant::training_config`]; the same file given to `--config`
/// runs the faithful variant as the improved one.
pub const IMPROVED_CONFIG: &str = include_str!("../../../../configs/variants/reflex_improved.toml");

impl Variant {
    pub const ALL: [Variant; 9] = [
        Variant::Faithful,
        Variant::Rotational,
        Variant::MultiTool,
        Variant::Pressure,
        Variant::Signed,
        Variant::Guarded,
        Variant::LearnedReference,
        Variant::Combined,
        Variant::Improved,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Variant::Faithful => "faithful",
            Variant::Rotational => "rotational",
            Variant::MultiTool => "multi_tool",
            Variant::Pressure => "pressure",
            Variant::Signed => "signed",
            Variant::Guarded => "guarded",
            Variant::LearnedReference => "learned_reference",
            Variant::Combined => "combined",
            Variant::Improved => "improved",
        }
    }

    /// The configuration the variant collects and trains with: the run's, with the improved
    /// variant's keys set over it (the trials always run with the run's).
    pub fn training_config(self, cfg: &ReflexConfig) -> Result<ReflexConfig, ExperimentError> {
        match self {
            Variant::Improved => cfg.with_keys(IMPROVED_CONFIG),
            _ => Ok(cfg.clone()),
        }
    }

    /// The model's parameters: the configuration's, with the candidate terms the variant adds.
    pub fn params(self, cfg: &ReflexConfig) -> ReflexParams {
        let p = &cfg.reflex;
        ReflexParams {
            pressure_terms: p.pressure_terms
                || matches!(self, Variant::Pressure | Variant::Combined),
            signed_terms: p.signed_terms || matches!(self, Variant::Signed | Variant::Combined),
            ..p.clone()
        }
    }

    /// The servo's policy: the guard for the variants that use it, Eq. 3 otherwise.
    pub fn guard(self) -> Option<GuardParams> {
        matches!(self, Variant::Guarded | Variant::Combined).then(GuardParams::default)
    }

    /// Whether each tool's reference is learned from the trials that held.
    pub fn learns_reference(self) -> bool {
        matches!(self, Variant::LearnedReference | Variant::Combined)
    }

    fn states(self) -> &'static [State] {
        match self {
            Variant::Rotational => &State::WITH_ROTATION,
            _ => &State::PAPER,
        }
    }
}

impl std::str::FromStr for Variant {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Variant::ALL
            .into_iter()
            .find(|v| v.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown variant {s:?}; the variants are {}",
                    Variant::ALL.map(Variant::name).join(", ")
                )
            })
    }
}

/// Success shares of one tool, or of a set of tools.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rates {
    pub in_hand: f64,
    pub manipulation: f64,
}

/// One tool's row of Table I.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ToolResult {
    pub in_hand: f64,
    pub manipulation: f64,
    pub trials: usize,
    /// 95% Wilson intervals.
    pub in_hand_ci: [f64; 2],
    pub manipulation_ci: [f64; 2],
    /// Trials the reflex called secure within its step budget, and the mean adjustments.
    pub secure_within_budget: f64,
    pub mean_moves: f64,
    /// Trials stopped by a physics divergence (counted as failures).
    pub unstable: usize,
    pub practical: bool,
    /// Paper 000's figures for this tool (6 trials).
    pub paper: Option<Rates>,
}

/// Table I for one variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariantResult {
    pub tools: BTreeMap<String, ToolResult>,
    pub total: Rates,
    pub practical_total: Rates,
    /// Validation accuracy of the states (section IV-B).
    pub state_accuracy: f64,
    /// Terms that survived selection.
    pub terms: Vec<String>,
    pub llr_pvalue: f64,
    pub training_tools: Vec<String>,
}

/// The experiment's result, written as `reflex.json`: the faithful model's Table I at the top
/// level, the variants beside it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReflexResult {
    /// The seed of the trials (their guesses and sensor noise).
    pub seed: u64,
    /// The seed of the training placements, their readings and the tools' reference grasps
    /// (the robot's knowledge); the same as `seed` unless asked otherwise, so that one seed's
    /// model can be run on another seed's trials.
    #[serde(default)]
    pub train_seed: Option<u64>,
    pub trials_per_tool: usize,
    pub pull_force: f64,
    pub tools: BTreeMap<String, ToolResult>,
    pub total: Rates,
    pub practical_total: Rates,
    pub state_accuracy: f64,
    pub terms: Vec<String>,
    pub paper_terms: Vec<String>,
    pub paper_state_accuracy: f64,
    pub paper_total: Rates,
    pub paper_practical_total: Rates,
    pub variants: BTreeMap<String, VariantResult>,
}

/// 95% Wilson score interval of `k` successes in `n`.
pub fn wilson(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = 1.959_963_984_540_054_f64;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / d;
    [(c - h).max(0.0), (c + h).min(1.0)]
}

/// The worlds of the experiment's tools, built once.
pub struct Worlds {
    pub worlds: BTreeMap<String, HolsterWorld>,
}

impl Worlds {
    /// The holster world of each tool named in `cfg` (its tools and training tools).
    pub fn new(
        hand: &HandModel,
        catalog: &Catalog,
        cfg: &ReflexConfig,
    ) -> Result<Self, ExperimentError> {
        let mut names: Vec<String> = cfg.tools.clone();
        for t in cfg
            .multi_tools
            .iter()
            .chain(std::iter::once(&cfg.reference_tool))
        {
            if !names.contains(t) {
                names.push(t.clone());
            }
        }
        let worlds = names
            .par_iter()
            .map(|n| {
                let tool = catalog.get(n)?.clone();
                Ok((
                    n.clone(),
                    HolsterWorld::new(hand.clone(), tool, WorldOptions::default(), &cfg.holster)?,
                ))
            })
            .collect::<Result<BTreeMap<_, _>, ExperimentError>>()?;
        Ok(Self { worlds })
    }

    pub fn get(&self, name: &str) -> Result<&HolsterWorld, ExperimentError> {
        self.worlds
            .get(name)
            .ok_or_else(|| ExperimentError::Params(format!("no world for tool {name}")))
    }
}

/// Every tool's reference secure configuration (one example each).
pub fn references(
    worlds: &Worlds,
    cfg: &ReflexConfig,
    seed: u64,
) -> Result<BTreeMap<String, Vec<f64>>, ExperimentError> {
    worlds
        .worlds
        .par_iter()
        .map(|(n, w)| Ok((n.clone(), trial::reference_configuration(w, cfg, seed)?)))
        .collect()
}

/// Section IV-B's data for `tool` with `states`, collected in parallel by state; with
/// `judge_all` every placement's grasp is also lifted and pulled ([`trial::collect`]).
pub fn collect_tool(
    worlds: &Worlds,
    cfg: &ReflexConfig,
    tool: &str,
    states: &[State],
    reference: &[f64],
    seed: u64,
    judge_all: bool,
) -> Result<Collected, ExperimentError> {
    let w = worlds.get(tool)?;
    // One state at a time on its own thread; the streams are the same as a serial run's since
    // each placement draws from its own (state, placement) stream.
    let per_state: Vec<Collected> = states
        .par_iter()
        .enumerate()
        .map(|(si, _)| trial::collect(w, cfg, states, reference, seed, Some(si), judge_all))
        .collect::<Result<_, ExperimentError>>()?;
    let mut all = Collected::default();
    for c in per_state {
        all.readings.extend(c.readings);
        all.placements.extend(c.placements);
    }
    Ok(all)
}

/// What a variant's training data depends on: its tools, its states and its training
/// configuration less the model's parameters (which decide the fit, not the data). Variants
/// with equal keys train on the same collection.
#[derive(Debug, Clone, PartialEq)]
pub struct CollectionKey {
    pub tools: Vec<String>,
    pub states: Vec<State>,
    pub cfg: ReflexConfig,
}

impl Variant {
    /// The key of the data this variant trains on under the training configuration `cfg`
    /// ([`Variant::training_config`]).
    pub fn collection_key(self, cfg: &ReflexConfig) -> CollectionKey {
        let tools = match self {
            Variant::MultiTool => cfg.multi_tools.clone(),
            _ => vec![cfg.reference_tool.clone()],
        };
        CollectionKey {
            tools,
            states: self.states().to_vec(),
            cfg: ReflexConfig {
                reflex: ReflexParams::default(),
                ..cfg.clone()
            },
        }
    }
}

/// Section IV-B's data of every tool of `key`, one after the other.
pub fn collect_key(
    worlds: &Worlds,
    key: &CollectionKey,
    refs: &BTreeMap<String, Vec<f64>>,
    seed: u64,
) -> Result<Collected, ExperimentError> {
    let mut all = Collected::default();
    for t in &key.tools {
        let r = refs
            .get(t)
            .ok_or_else(|| ExperimentError::Params(format!("no reference for {t}")))?;
        let c = collect_tool(worlds, &key.cfg, t, &key.states, r, seed, false)?;
        all.readings.extend(c.readings);
        all.placements.extend(c.placements);
    }
    Ok(all)
}

/// Trains a variant's model; returns it with the ground truth of its training placements.
pub fn train_variant(
    variant: Variant,
    worlds: &Worlds,
    cfg: &ReflexConfig,
    refs: &BTreeMap<String, Vec<f64>>,
    seed: u64,
) -> Result<(ReflexModel, Vec<PlacementTruth>), ExperimentError> {
    let cfg = variant.training_config(cfg)?;
    let data = collect_key(worlds, &variant.collection_key(&cfg), refs, seed)?;
    let model = fit_variant(variant, worlds, &cfg, &data)?;
    Ok((model, data.placements))
}

/// Fits a variant's model to its data, collected under its training configuration `cfg`.
pub fn fit_variant(
    variant: Variant,
    worlds: &Worlds,
    cfg: &ReflexConfig,
    data: &Collected,
) -> Result<ReflexModel, ExperimentError> {
    let states = variant.states();
    // With `drop_unchecked` a state can lose every placement (on the drill "too close": the
    // palm stops at the handle and every grasp there holds); the model then has no such state,
    // which is what the physics says.
    let kept: Vec<State> = states
        .iter()
        .copied()
        .filter(|s| data.readings.iter().any(|r| r.state == *s))
        .collect();
    let states = if cfg.drop_unchecked {
        &kept[..]
    } else {
        states
    };
    let key = variant.collection_key(cfg);
    let w = worlds.get(key.tools.first().map_or("", String::as_str))?;
    let spec = &w.scene.spec;
    Ok(ReflexModel::train(
        &data.readings,
        states,
        spec.joints.iter().map(|j| j.name.clone()).collect(),
        spec.tactile.iter().map(|t| t.name.clone()).collect(),
        variant.params(cfg),
        cfg.train_share,
    )?)
}

/// Runs `trials` servo trials per tool under `model`, moved as `variant` says. With a learned
/// reference a tool's trials run in order (each learns from those before it), the tools in
/// parallel; otherwise every trial in parallel.
pub fn run_trials(
    worlds: &Worlds,
    cfg: &ReflexConfig,
    model: &ReflexModel,
    refs: &BTreeMap<String, Vec<f64>>,
    variant: Variant,
    trials: usize,
    seed: u64,
) -> Result<Vec<TrialRecord>, ExperimentError> {
    let reference = |t: &str| {
        refs.get(t)
            .ok_or_else(|| ExperimentError::Params(format!("no reference for {t}")))
    };
    let guard = variant.guard();
    if variant.learns_reference() {
        let per_tool: Vec<Vec<TrialRecord>> = cfg
            .tools
            .par_iter()
            .map(|t| {
                let mut learned = LearnedReference::new(reference(t)?);
                let mut out = Vec::with_capacity(trials);
                for i in 0..trials {
                    let r = trial::servo_trial(
                        worlds.get(t)?,
                        cfg,
                        model,
                        learned.current(),
                        guard,
                        seed,
                        i,
                    )?;
                    if r.manipulation
                        && let Some(s) = r.steps.last()
                    {
                        learned.add(&s.joints);
                    }
                    out.push(r);
                }
                Ok(out)
            })
            .collect::<Result<_, ExperimentError>>()?;
        return Ok(per_tool.into_iter().flatten().collect());
    }
    let jobs: Vec<(String, usize)> = cfg
        .tools
        .iter()
        .flat_map(|t| (0..trials).map(move |i| (t.clone(), i)))
        .collect();
    jobs.par_iter()
        .map(|(t, i)| {
            trial::servo_trial(worlds.get(t)?, cfg, model, reference(t)?, guard, seed, *i)
        })
        .collect()
}

/// A tool's reference configuration learned from experience (paper 000's future work): the
/// mean of the one-shot reference and every secure reading of a grasp that held the pulls.
#[derive(Debug, Clone)]
pub struct LearnedReference {
    sum: Vec<f64>,
    n: usize,
    mean: Vec<f64>,
}

impl LearnedReference {
    pub fn new(one_shot: &[f64]) -> Self {
        Self {
            sum: one_shot.to_vec(),
            n: 1,
            mean: one_shot.to_vec(),
        }
    }

    /// Adds the joint readings of a grasp that held.
    pub fn add(&mut self, joints: &[f64]) {
        for (s, q) in self.sum.iter_mut().zip(joints) {
            *s += q;
        }
        self.n += 1;
        let n = self.n as f64;
        for (m, s) in self.mean.iter_mut().zip(&self.sum) {
            *m = s / n;
        }
    }

    pub fn current(&self) -> &[f64] {
        &self.mean
    }
}

/// One probe of [`region`]: a grasp at a known offset from a tool's secure grasp, judged.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegionPoint {
    pub tool: String,
    /// Offset along the basis (m) and turn about the approach (degrees).
    pub offset: [f64; 3],
    pub turn_deg: f64,
    pub judged: trial::Judged,
}

/// Where a grasp holds: for each tool, one grasp (no reflex) at each of `steps` offsets along
/// each basis direction alone and at each of `turns_deg` turns alone, lifted and pulled. Eq. 3's
/// 3 cm step presumes a secure region at least a step wide (section IV-A.1); this measures ours.
pub fn region(
    worlds: &Worlds,
    cfg: &ReflexConfig,
    tools: &[String],
    steps: &[f64],
    turns_deg: &[f64],
    seed: u64,
) -> Result<Vec<RegionPoint>, ExperimentError> {
    let mut probes: Vec<(String, [f64; 3], f64)> = Vec::new();
    for t in tools {
        for k in 0..3 {
            for &o in steps {
                let mut off = [0.0; 3];
                off[k] = o;
                probes.push((t.clone(), off, 0.0));
            }
        }
        for &a in turns_deg {
            probes.push((t.clone(), [0.0; 3], a));
        }
    }
    probes
        .par_iter()
        .enumerate()
        .map(|(i, (t, off, turn))| {
            let judged =
                trial::grasp_test(worlds.get(t)?, cfg, *off, turn.to_radians(), seed, i as u64)?;
            Ok(RegionPoint {
                tool: t.clone(),
                offset: *off,
                turn_deg: *turn,
                judged,
            })
        })
        .collect()
}

/// Table I from trial records.
pub fn summarise(
    cfg: &ReflexConfig,
    model: &ReflexModel,
    records: &[TrialRecord],
) -> VariantResult {
    let mut tools = BTreeMap::new();
    let share = |k: usize, n: usize| if n == 0 { 0.0 } else { k as f64 / n as f64 };
    let (mut all, mut prac) = ([0usize; 3], [0usize; 3]);
    for t in &cfg.tools {
        let rs: Vec<&TrialRecord> = records.iter().filter(|r| &r.tool == t).collect();
        let n = rs.len();
        let ih = rs.iter().filter(|r| r.in_hand).count();
        let mp = rs.iter().filter(|r| r.manipulation).count();
        let sec = rs.iter().filter(|r| r.outcome == Outcome::Secure).count();
        let practical = !cfg.impractical.contains(t);
        for (acc, on) in [(&mut all, true), (&mut prac, practical)] {
            if on {
                acc[0] += n;
                acc[1] += ih;
                acc[2] += mp;
            }
        }
        let paper = PAPER_TABLE
            .iter()
            .find(|(name, _, _)| name == t)
            .map(|&(_, a, b)| Rates {
                in_hand: a,
                manipulation: b,
            });
        tools.insert(
            t.clone(),
            ToolResult {
                in_hand: share(ih, n),
                manipulation: share(mp, n),
                trials: n,
                in_hand_ci: wilson(ih, n),
                manipulation_ci: wilson(mp, n),
                secure_within_budget: share(sec, n),
                mean_moves: if n == 0 {
                    0.0
                } else {
                    rs.iter().map(|r| r.moves as f64).sum::<f64>() / n as f64
                },
                unstable: rs.iter().filter(|r| r.unstable).count(),
                practical,
                paper,
            },
        );
    }
    VariantResult {
        tools,
        total: Rates {
            in_hand: share(all[1], all[0]),
            manipulation: share(all[2], all[0]),
        },
        practical_total: Rates {
            in_hand: share(prac[1], prac[0]),
            manipulation: share(prac[2], prac[0]),
        },
        state_accuracy: model.validation_accuracy,
        terms: model.terms.iter().map(|t| t.name.clone()).collect(),
        llr_pvalue: model.llr_pvalue,
        training_tools: model
            .training_tools
            .iter()
            .map(|(t, _)| t.clone())
            .collect(),
    }
}

/// Everything the experiment produced.
pub struct ReflexRun {
    pub result: ReflexResult,
    pub models: BTreeMap<Variant, ReflexModel>,
    pub records: BTreeMap<Variant, Vec<TrialRecord>>,
    /// Ground truth of each variant's training placements.
    pub placements: BTreeMap<Variant, Vec<PlacementTruth>>,
}

/// The experiment: references, training of each variant, `trials` trials per tool for each on
/// the same seeded trials, Table I.
pub fn run(
    hand: &HandModel,
    catalog: &Catalog,
    cfg: &ReflexConfig,
    variants: &[Variant],
    trials: usize,
    seed: u64,
) -> Result<ReflexRun, ExperimentError> {
    run_seeded(hand, catalog, cfg, variants, trials, seed, None)
}

/// [`run`] with the training (placements, their readings, the references) drawn from
/// `train_seed` when given, and the trials from `seed`: one seed's model on another seed's
/// trials, to tell a model's share of a result from its trials'.
pub fn run_seeded(
    hand: &HandModel,
    catalog: &Catalog,
    cfg: &ReflexConfig,
    variants: &[Variant],
    trials: usize,
    seed: u64,
    train_seed: Option<u64>,
) -> Result<ReflexRun, ExperimentError> {
    cfg.validate()?;
    if trials == 0 {
        return Err(ExperimentError::Params("trials must be at least 1".into()));
    }
    let worlds = Worlds::new(hand, catalog, cfg)?;
    let tseed = train_seed.unwrap_or(seed);
    let refs = references(&worlds, cfg, tseed)?;
    let mut variants: Vec<Variant> = variants.to_vec();
    if !variants.contains(&Variant::Faithful) {
        variants.insert(0, Variant::Faithful);
    }
    let mut models = BTreeMap::new();
    let mut records = BTreeMap::new();
    let mut placements = BTreeMap::new();
    let mut results = BTreeMap::new();
    // The variants that train on the same data share one collection.
    let mut collections: Vec<(CollectionKey, Collected)> = Vec::new();
    for v in variants {
        let tcfg = v.training_config(cfg)?;
        let key = v.collection_key(&tcfg);
        let i = match collections.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                let c = collect_key(&worlds, &key, &refs, tseed)?;
                collections.push((key, c));
                collections.len() - 1
            }
        };
        let data = &collections[i].1;
        let m = fit_variant(v, &worlds, &tcfg, data)?;
        let truth = data.placements.clone();
        let rs = run_trials(&worlds, cfg, &m, &refs, v, trials, seed)?;
        results.insert(v.name().to_string(), summarise(cfg, &m, &rs));
        models.insert(v, m);
        records.insert(v, rs);
        placements.insert(v, truth);
    }
    let f = results
        .get(Variant::Faithful.name())
        .cloned()
        .ok_or_else(|| ExperimentError::Params("the faithful variant did not run".into()))?;
    let result = ReflexResult {
        seed,
        train_seed,
        trials_per_tool: trials,
        pull_force: cfg.pull_force,
        tools: f.tools,
        total: f.total,
        practical_total: f.practical_total,
        state_accuracy: f.state_accuracy,
        terms: f.terms,
        paper_terms: PAPER_TERMS.map(String::from).to_vec(),
        paper_state_accuracy: PAPER_ACCURACY,
        paper_total: Rates {
            in_hand: PAPER_TOTAL.0,
            manipulation: PAPER_TOTAL.1,
        },
        paper_practical_total: Rates {
            in_hand: PAPER_PRACTICAL.0,
            manipulation: PAPER_PRACTICAL.1,
        },
        variants: results,
    };
    Ok(ReflexRun {
        result,
        models,
        records,
        placements,
    })
}

/// Writes `dir/reflex.json` (the result), `dir/reflex_trials.json` (every trial of every
/// variant), `dir/reflex_placements.json` (the ground truth of every variant's training
/// placements) and each variant's model as `dir/reflex_model_<variant>.json`.
pub fn write(run: &ReflexRun, dir: &Path) -> Result<(), ExperimentError> {
    std::fs::create_dir_all(dir).map_err(|e| ExperimentError::io(dir, e))?;
    let put = |name: &str, text: String| {
        Ok::<(), ExperimentError>(tactus_io::atomic::write(&dir.join(name), text.as_bytes())?)
    };
    let json = |v: &dyn erased::Json| v.to_json();
    put("reflex.json", json(&run.result))?;
    let trials: BTreeMap<&str, &Vec<TrialRecord>> =
        run.records.iter().map(|(v, r)| (v.name(), r)).collect();
    put("reflex_trials.json", json(&trials))?;
    let placements: BTreeMap<&str, &Vec<PlacementTruth>> =
        run.placements.iter().map(|(v, p)| (v.name(), p)).collect();
    put("reflex_placements.json", json(&placements))?;
    for (v, m) in &run.models {
        m.save(&dir.join(format!("reflex_model_{}.json", v.name())))?;
    }
    Ok(())
}

mod erased {
    /// Pretty JSON of any serialisable value.
    pub trait Json {
        fn to_json(&self) -> String;
    }
    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> String {
            serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
        }
    }
}

/// Trials per tool and the variants of the demo and of the full run: Table I's own 6 trials
/// with the faithful model and the improved one (the recommended configuration beyond the
/// paper), or 50 with every variant (the 50-trial table, with its confidence intervals).
pub fn demo_budget(budget: crate::demo::Budget) -> (usize, Vec<Variant>) {
    match budget {
        crate::demo::Budget::Reduced => (6, vec![Variant::Faithful, Variant::Improved]),
        crate::demo::Budget::Full => (50, Variant::ALL.to_vec()),
    }
}

/// Paper 000's part of the demo: Table I on the Ability hand (the built-in `ability`) with the
/// default configuration, written as `reflex.json`, `reflex_trials.json` and the models into
/// the demo's directory.
pub fn demo(ctx: &crate::demo::DemoContext) -> Result<ReflexRun, ExperimentError> {
    let hand = HandModel::resolve("ability")?;
    let (trials, variants) = demo_budget(ctx.budget);
    ctx.progress.start("paper 000: the grasp reflex", 1);
    let run = run(
        &hand,
        ctx.catalog,
        &ReflexConfig::default(),
        &variants,
        trials,
        ctx.seed,
    );
    ctx.progress.finish();
    let run = run?;
    write(&run, &ctx.out)?;
    Ok(run)
}

/// The demo's pictures: of the faithful model's trials, the first of the first tool (in the
/// configuration's order) that the reflex moved in and called secure, drawn step by step
/// ([`pictures::step_pictures`]) into the demo's directory.
pub fn demo_pictures(
    ctx: &crate::demo::DemoContext,
    run: &ReflexRun,
) -> Result<crate::pictures::Pictures<crate::pictures::Series>, ExperimentError> {
    let cfg = ReflexConfig::default();
    let (Some(model), Some(records)) = (
        run.models.get(&Variant::Faithful),
        run.records.get(&Variant::Faithful),
    ) else {
        return Ok(crate::pictures::Pictures::Drawn(Vec::new()));
    };
    let of = |tool: &str| -> Vec<TrialRecord> {
        records.iter().filter(|r| r.tool == tool).cloned().collect()
    };
    let chosen = cfg
        .tools
        .iter()
        .filter_map(|t| pictures::choose(&of(t)).cloned())
        .find(|r| r.moves > 0 && r.outcome == trial::Outcome::Secure)
        .or_else(|| {
            cfg.tools
                .first()
                .and_then(|t| pictures::choose(&of(t)).cloned())
        });
    let Some(chosen) = chosen else {
        return Ok(crate::pictures::Pictures::Drawn(Vec::new()));
    };
    let hand = HandModel::resolve("ability")?;
    let tool = ctx.catalog.get(&chosen.tool)?.clone();
    let world = HolsterWorld::new(hand, tool, WorldOptions::default(), &cfg.holster)?;
    pictures::step_pictures(&world, &cfg, model, ctx.seed, &chosen, &ctx.out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_learned_reference_is_the_mean_of_the_one_shot_and_the_held_grasps() {
        let mut l = LearnedReference::new(&[1.0, 2.0]);
        assert_eq!(l.current(), &[1.0, 2.0]);
        l.add(&[2.0, 2.0]);
        l.add(&[3.0, 5.0]);
        assert_eq!(l.current(), &[2.0, 3.0]);
    }

    #[test]
    fn the_variants_name_their_policy_and_reference() {
        for v in Variant::ALL {
            assert_eq!(v.name().parse::<Variant>().unwrap(), v);
        }
        assert!(Variant::Faithful.guard().is_none() && !Variant::Faithful.learns_reference());
        assert!(Variant::Guarded.guard().is_some() && !Variant::Guarded.learns_reference());
        assert!(Variant::LearnedReference.learns_reference());
        assert!(Variant::Combined.guard().is_some() && Variant::Combined.learns_reference());
    }
}
