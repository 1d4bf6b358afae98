//! `tactus reflex`: paper 000's grasp reflex on the simulated Ability hand: collect section
//! IV-B's labelled readings, train and explain the model, servo one holster trial (recorded to
//! MCAP on request), and run Table I.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Subcommand;
use tactus_experiments::reflex::{
    self, ReflexConfig, Variant, Worlds,
    trial::{self as rtrial},
};
use tactus_grasp::reflex::{LabelledReading, ReflexModel, ReflexParams, State};
use tactus_io::mcap::McapWriter;
use tactus_sim::{Catalog, HandModel};

use crate::config;

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Collect section IV-B's training data for one tool: its reference secure configuration,
    /// then for each state `placements` placements of the hand in that state and `readings`
    /// noisy readings at each (configuration keys; the paper's 10 and 10), written as JSON.
    Collect {
        /// Tool (a catalog object with a [holster] section).
        #[arg(long, default_value = "drill")]
        tool: String,
        /// Also collect the two rotational states (beyond the paper).
        #[arg(long)]
        rotation: bool,
        /// Also lift and pull every placement's grasp (after its readings) and print, per
        /// state, where the hands ended up, how many fingers touched and how many held: the
        /// ground truth of the labels.
        #[arg(long)]
        judge: bool,
        #[arg(long, default_value = "ability")]
        hand: String,
        /// Experiment configuration (TOML, keys of ReflexConfig); defaults to the paper's.
        #[arg(long)]
        config: Option<PathBuf>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        out: PathBuf,
    },
    /// Train the reflex model on collected readings: forward selection of the candidate terms
    /// (joint distances and their pairwise products) by likelihood-ratio test at p < 0.01, then
    /// the validation accuracy on held-out placements.
    Train {
        /// Files written by `collect` (several: a model trained on several tools).
        #[arg(long, value_delimiter = ',', required = true)]
        data: Vec<PathBuf>,
        /// Offer the fingertip pressures as candidate terms (beyond the paper).
        #[arg(long)]
        pressure: bool,
        /// Offer the signed joint offsets q - q* as candidate terms (beyond the paper).
        #[arg(long)]
        signed: bool,
        #[arg(long)]
        config: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Print a model as statsmodels prints a summary: terms, coefficients, standard errors, z,
    /// p, the likelihood-ratio test, the accuracy, and the decision rule in words.
    Explain {
        /// A model written by `train` or `experiment`.
        model: PathBuf,
    },
    /// One holster trial: the guess from the holster with noise, the reflex's decisions in
    /// words and its moves, the lift and the pull test. Trial INDEX of TOOL with SEED is the
    /// same trial as in `experiment`.
    Servo {
        #[arg(long)]
        model: PathBuf,
        #[arg(long, default_value = "screwdriver")]
        tool: String,
        #[arg(long, default_value = "ability")]
        hand: String,
        #[arg(long)]
        config: Option<PathBuf>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long, default_value_t = 0)]
        index: usize,
        /// Record the run (joints, state probabilities, actions per decision) to MCAP.
        #[arg(long)]
        record: Option<PathBuf>,
    },
    /// Where a grasp holds without the reflex: one grasp of each tool at each offset along
    /// each of Eq. 3's directions alone (and each turn about the approach alone), lifted and
    /// pulled as in Table I; prints which hold and writes the probes as JSON. Eq. 3's 3 cm step
    /// presumes a secure region at least a step wide.
    Region {
        /// Tools (default: Table I's).
        #[arg(long, value_delimiter = ',')]
        tools: Vec<String>,
        /// Offsets (m) probed along each direction (comma-separated; `--steps=-0.03,0.03`).
        #[arg(
            long,
            allow_hyphen_values = true,
            default_value = "-0.03,-0.02,-0.015,-0.01,-0.005,0,0.005,0.01,0.015,0.02,0.03"
        )]
        steps: Numbers,
        /// Turns (degrees) probed about the approach axis.
        #[arg(long, allow_hyphen_values = true, default_value = "-20,-10,-5,5,10,20")]
        turns: Numbers,
        #[arg(long, default_value = "ability")]
        hand: String,
        #[arg(long)]
        config: Option<PathBuf>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long)]
        out: PathBuf,
    },
    /// Table I: train on the drill, then TRIALS trials per tool (the paper: 6) from noisy
    /// holster poses, in-hand and manipulation success per tool with Wilson intervals, the
    /// total and the practical total, beside the paper's; and each variant beyond the paper on
    /// the same trials. Writes DIR/reflex.json, DIR/reflex_trials.json and the models.
    Experiment {
        #[arg(long, default_value_t = 6)]
        trials: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Draw the training placements, their readings and the tools' references from this
        /// seed instead of SEED (the trials stay SEED's): one seed's model on another's trials.
        #[arg(long)]
        train_seed: Option<u64>,
        #[arg(long)]
        out: PathBuf,
        /// Variants to run besides the faithful model: rotational, multi_tool, pressure,
        /// signed, guarded, learned_reference, combined, improved (comma-separated; default
        /// all).
        #[arg(long, value_delimiter = ',')]
        variants: Vec<String>,
        #[arg(long, default_value = "ability")]
        hand: String,
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

/// A comma-separated list of numbers, negative ones included (`-0.03,0,0.03`): one argument,
/// so a leading minus is not taken for an option.
#[derive(Debug, Clone)]
pub struct Numbers(Vec<f64>);

impl std::str::FromStr for Numbers {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        s.split(',')
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("{v:?} is not a finite number"))
            })
            .collect::<Result<_, _>>()
            .map(Numbers)
    }
}

/// A collection file: the tool's reference and its labelled readings.
#[derive(serde::Serialize, serde::Deserialize)]
struct Collection {
    tool: String,
    hand: String,
    states: Vec<State>,
    joint_names: Vec<String>,
    array_names: Vec<String>,
    reference: Vec<f64>,
    readings: Vec<LabelledReading>,
    /// Ground truth of each placement (analysis only; training ignores it).
    #[serde(default)]
    placements: Vec<reflex::PlacementTruth>,
}

const COLLECTION_KIND: &str = "grasp-reflex-readings";

fn load_cfg(path: Option<&Path>) -> Result<ReflexConfig> {
    config::load_checked(path, ReflexConfig::validate)
}

fn world_for(hand: &str, tool: &str, cfg: &ReflexConfig) -> Result<(HandModel, Worlds)> {
    let hand = HandModel::resolve(hand)?;
    let catalog = Catalog::default_catalog()?;
    let mut one = cfg.clone();
    one.tools = vec![tool.to_string()];
    one.multi_tools.clear();
    one.reference_tool = tool.to_string();
    let worlds = Worlds::new(&hand, &catalog, &one)?;
    Ok((hand, worlds))
}

pub fn run(c: Command) -> Result<()> {
    match c {
        Command::Collect {
            tool,
            rotation,
            judge,
            hand,
            config,
            seed,
            out,
        } => {
            let cfg = load_cfg(config.as_deref())?;
            let (hand, worlds) = world_for(&hand, &tool, &cfg)?;
            let w = worlds.get(&tool)?;
            let reference = rtrial::reference_configuration(w, &cfg, seed)?;
            let states: Vec<State> = if rotation {
                State::WITH_ROTATION.to_vec()
            } else {
                State::PAPER.to_vec()
            };
            let c = reflex::collect_tool(&worlds, &cfg, &tool, &states, &reference, seed, judge)?;
            print_placements(&cfg, &c.placements);
            let readings = c.readings;
            let spec = &w.scene.spec;
            let coll = Collection {
                tool: tool.clone(),
                hand: hand.name.clone(),
                states,
                joint_names: spec.joints.iter().map(|j| j.name.clone()).collect(),
                array_names: spec.tactile.iter().map(|t| t.name.clone()).collect(),
                reference,
                readings,
                placements: c.placements,
            };
            tactus_io::model::save_json(&out, COLLECTION_KIND, 1, &coll)?;
            println!(
                "{}: {} readings of {} states; reference q* = {:?} -> {}",
                tool,
                coll.readings.len(),
                coll.states.len(),
                coll.reference
                    .iter()
                    .map(|v| (v * 1e4).round() / 1e4)
                    .collect::<Vec<_>>(),
                out.display()
            );
            Ok(())
        }
        Command::Train {
            data,
            pressure,
            signed,
            config,
            out,
        } => {
            let cfg = load_cfg(config.as_deref())?;
            let mut all = Vec::new();
            let mut meta: Option<(Vec<State>, Vec<String>, Vec<String>)> = None;
            for p in &data {
                let c: Collection = tactus_io::model::load_json(p, COLLECTION_KIND, 1)?;
                match &meta {
                    None => {
                        meta = Some((
                            c.states.clone(),
                            c.joint_names.clone(),
                            c.array_names.clone(),
                        ))
                    }
                    Some((s, j, a)) => {
                        if *s != c.states || *j != c.joint_names || *a != c.array_names {
                            bail!(
                                "{}: its states or joints differ from {}'s",
                                p.display(),
                                data[0].display()
                            );
                        }
                    }
                }
                all.extend(c.readings);
            }
            let Some((states, joints, arrays)) = meta else {
                bail!("no data files");
            };
            let params = ReflexParams {
                pressure_terms: pressure,
                signed_terms: signed,
                ..cfg.reflex.clone()
            };
            let m = ReflexModel::train(&all, &states, joints, arrays, params, cfg.train_share)?;
            m.save(&out)?;
            print!("{}", m.explain());
            println!("-> {}", out.display());
            Ok(())
        }
        Command::Explain { model } => {
            let m = ReflexModel::load(&model)?;
            print!("{}", m.explain());
            Ok(())
        }
        Command::Servo {
            model,
            tool,
            hand,
            config,
            seed,
            index,
            record,
        } => {
            let cfg = load_cfg(config.as_deref())?;
            let m = ReflexModel::load(&model)?;
            let (_, worlds) = world_for(&hand, &tool, &cfg)?;
            let w = worlds.get(&tool)?;
            let reference = rtrial::reference_configuration(w, &cfg, seed)?;
            let r = rtrial::servo_trial(w, &cfg, &m, &reference, None, seed, index)?;
            println!(
                "{tool}, trial {index} (seed {seed}): guess off by {:+.1} / {:+.1} / {:+.1} mm, turned {:+.1} deg",
                r.guess_offset[0] * 1e3,
                r.guess_offset[1] * 1e3,
                r.guess_offset[2] * 1e3,
                r.guess_turn_deg
            );
            let secure_k = m.states.iter().position(|s| *s == State::SecureGrasp);
            for (k, s) in r.steps.iter().enumerate() {
                let p = secure_k.map_or(0.0, |i| s.probabilities[i]);
                println!(
                    "  {k}: \"{}\" (P = {:.2}), P(secure) = {p:.2} -> {:?}",
                    s.state.words(),
                    s.probabilities[m.states.iter().position(|x| *x == s.state).unwrap_or(0)],
                    s.action
                );
            }
            println!(
                "  {:?} after {} moves (final offset {:+.1} / {:+.1} / {:+.1} mm); in hand: {}, manipulation: {} (fingers backdriven up to {:.3} rad)",
                r.outcome,
                r.moves,
                r.final_offset[0] * 1e3,
                r.final_offset[1] * 1e3,
                r.final_offset[2] * 1e3,
                r.in_hand,
                r.manipulation,
                r.max_backdrive
            );
            if let Some(path) = record {
                record_run(&path, &m, &r)?;
                println!("recorded to {}", path.display());
            }
            Ok(())
        }
        Command::Region {
            tools,
            steps,
            turns,
            hand,
            config,
            seed,
            out,
        } => {
            let mut cfg = load_cfg(config.as_deref())?;
            if !tools.is_empty() {
                cfg.tools = tools;
            }
            cfg.multi_tools.clear();
            let hand = HandModel::resolve(&hand)?;
            let catalog = Catalog::default_catalog()?;
            let worlds = Worlds::new(&hand, &catalog, &cfg)?;
            let (steps, turns) = (steps.0, turns.0);
            let points = reflex::region(&worlds, &cfg, &cfg.tools, &steps, &turns, seed)?;
            tactus_io::atomic::write(&out, serde_json::to_string_pretty(&points)?.as_bytes())?;
            print_region(&cfg.tools, &steps, &turns, &points);
            println!("-> {}", out.display());
            Ok(())
        }
        Command::Experiment {
            trials,
            seed,
            train_seed,
            out,
            variants,
            hand,
            config,
        } => {
            let cfg = load_cfg(config.as_deref())?;
            let vs: Vec<Variant> = if variants.is_empty() {
                Variant::ALL.to_vec()
            } else {
                variants
                    .iter()
                    .map(|v| v.parse::<Variant>().map_err(anyhow::Error::msg))
                    .collect::<Result<_>>()?
            };
            let hand = HandModel::resolve(&hand)?;
            let catalog = Catalog::default_catalog()?;
            let run = reflex::run_seeded(&hand, &catalog, &cfg, &vs, trials, seed, train_seed)?;
            reflex::write(&run, &out).with_context(|| format!("writing {}", out.display()))?;
            print_table(&run.result);
            println!("-> {}", out.join("reflex.json").display());
            Ok(())
        }
    }
}

/// Per state: placements, the mean offset commanded and reached along the state's direction
/// (cm; for secure ones the largest component), how many touched the tool with a finger, the
/// mean fingers touching, the arm's mean wrist push along the approach (N), the draws and, of
/// those judged, how many held the pulls.
fn print_placements(cfg: &ReflexConfig, ps: &[reflex::PlacementTruth]) {
    let mut states: Vec<State> = ps.iter().map(|p| p.state).collect();
    states.dedup();
    println!(
        "  {:<14} {:>3} {:>9} {:>9} {:>8} {:>8} {:>7} {:>6} {:>6}",
        "state", "n", "cmd cm", "got cm", "touched", "fingers", "push N", "draws", "held"
    );
    for s in states {
        let of: Vec<&reflex::PlacementTruth> = ps.iter().filter(|p| p.state == s).collect();
        let n = of.len() as f64;
        let along = |v: &[f64; 3]| match s.displacement() {
            Some((d, _)) if d.iter().any(|x| *x != 0.0) => {
                (0..3).map(|k| v[k] * d[k].signum()).sum::<f64>()
            }
            _ => v.iter().fold(0.0_f64, |m, x| m.max(x.abs())),
        };
        let mean =
            |f: &dyn Fn(&reflex::PlacementTruth) -> f64| of.iter().map(|p| f(p)).sum::<f64>() / n;
        let judged: Vec<bool> = of.iter().filter_map(|p| p.held).collect();
        println!(
            "  {:<14} {:>3} {:>9.1} {:>9.1} {:>8} {:>8.1} {:>7.0} {:>6.1} {:>6}",
            s.name(),
            of.len(),
            100.0 * mean(&|p| along(&p.commanded)),
            100.0 * mean(&|p| along(&p.actual)),
            of.iter()
                .filter(|p| p.fingers_touching >= cfg.min_fingers.max(1))
                .count(),
            mean(&|p| p.fingers_touching as f64),
            mean(&|p| p.wrist_push.unwrap_or(f64::NAN)),
            mean(&|p| p.draws as f64),
            if judged.is_empty() {
                "-".to_string()
            } else {
                format!("{}/{}", judged.iter().filter(|h| **h).count(), judged.len())
            },
        );
    }
}

fn print_table(r: &reflex::ReflexResult) {
    println!(
        "Table I, {} trials per tool, seed {}{}, pull {} N (paper: 6 trials):",
        r.trials_per_tool,
        r.seed,
        r.train_seed
            .map_or(String::new(), |t| format!(" (model trained on seed {t})")),
        r.pull_force
    );
    let mut names: Vec<&String> = r.variants.keys().collect();
    names.sort_by_key(|n| (n.as_str() != "faithful", n.as_str()));
    for v in names {
        let t = &r.variants[v];
        println!(
            "\n[{v}] trained on {}; terms: {}; state accuracy {:.1}% (paper {:.0}%)",
            t.training_tools.join(", "),
            t.terms.join(", "),
            100.0 * t.state_accuracy,
            100.0 * r.paper_state_accuracy
        );
        println!(
            "  {:<14} {:>22} {:>22} {:>12}",
            "tool", "in hand [95% CI]", "manipulation [95% CI]", "paper ih/mp"
        );
        let order: Vec<&str> = reflex::PAPER_TABLE.iter().map(|(n, _, _)| *n).collect();
        let mut tools: Vec<(&String, &reflex::ToolResult)> = t.tools.iter().collect();
        tools.sort_by_key(|(n, _)| order.iter().position(|o| o == n).unwrap_or(usize::MAX));
        for (n, x) in tools {
            let paper = x.paper.as_ref().map_or("-".to_string(), |p| {
                format!("{:.2}/{:.2}", p.in_hand, p.manipulation)
            });
            println!(
                "  {:<14} {:>5.2} [{:.2}, {:.2}]      {:>5.2} [{:.2}, {:.2}]      {:>12}",
                n,
                x.in_hand,
                x.in_hand_ci[0],
                x.in_hand_ci[1],
                x.manipulation,
                x.manipulation_ci[0],
                x.manipulation_ci[1],
                paper
            );
        }
        println!(
            "  {:<14} {:>5.2}                    {:>5.2}                    {:>5.2}/{:.2}",
            "TOTAL",
            t.total.in_hand,
            t.total.manipulation,
            r.paper_total.in_hand,
            r.paper_total.manipulation
        );
        println!(
            "  {:<14} {:>5.2}                    {:>5.2}                    {:>5.2}/{:.2}",
            "PRACTICAL",
            t.practical_total.in_hand,
            t.practical_total.manipulation,
            r.paper_practical_total.in_hand,
            r.paper_practical_total.manipulation
        );
    }
    println!("\npaper's surviving terms: {}", r.paper_terms.join(", "));
}

/// The region probes as rows of marks: `M` held the pulls, `h` came out in the hand only, `.`
/// neither, `!` physics failure.
fn print_region(tools: &[String], steps: &[f64], turns: &[f64], points: &[reflex::RegionPoint]) {
    let mark = |p: &reflex::RegionPoint| {
        let j = &p.judged;
        if j.unstable {
            '!'
        } else if j.manipulation {
            'M'
        } else if j.in_hand {
            'h'
        } else {
            '.'
        }
    };
    println!(
        "Grasps without the reflex (M held the pulls, h in hand only, . neither) at offsets {} cm; turns {} deg",
        steps
            .iter()
            .map(|s| format!("{:+.1}", s * 100.0))
            .collect::<Vec<_>>()
            .join(" "),
        turns
            .iter()
            .map(|t| format!("{t:+.0}"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    for t in tools {
        let of: Vec<&reflex::RegionPoint> = points.iter().filter(|p| &p.tool == t).collect();
        let line = |k: usize| -> String {
            steps
                .iter()
                .map(|s| {
                    of.iter()
                        .find(|p| {
                            p.turn_deg == 0.0
                                && p.offset[k] == *s
                                && (0..3).all(|i| i == k || p.offset[i] == 0.0)
                        })
                        .map_or('?', |p| mark(p))
                })
                .collect()
        };
        let turned: String = turns
            .iter()
            .map(|a| {
                of.iter()
                    .find(|p| p.turn_deg == *a)
                    .map_or('?', |p| mark(p))
            })
            .collect();
        println!(
            "  {t:<14} forward {}  close {}  high {}  turned {}",
            line(0),
            line(1),
            line(2),
            turned
        );
    }
}

/// Writes a servo run to MCAP: one message per decision on `/reflex/joints`,
/// `/reflex/probabilities` and `/reflex/action`.
fn record_run(path: &Path, m: &ReflexModel, r: &reflex::TrialRecord) -> Result<()> {
    let mut w = McapWriter::create(path, "tactus-reflex-run", 1)?;
    let obj = r#"{"type": "object"}"#;
    let j = w.add_json_channel("/reflex/joints", "ReflexJoints", obj)?;
    let p = w.add_json_channel("/reflex/probabilities", "ReflexProbabilities", obj)?;
    let a = w.add_json_channel("/reflex/action", "ReflexAction", obj)?;
    let names: Vec<&str> = m.states.iter().map(|s| s.name()).collect();
    for s in &r.steps {
        w.write(
            j,
            s.time,
            &serde_json::json!({ "position": s.joints, "pressure": s.pressures }),
        )?;
        let probs: BTreeMap<&str, f64> = names
            .iter()
            .copied()
            .zip(s.probabilities.iter().copied())
            .collect();
        w.write(p, s.time, &serde_json::json!({ "probabilities": probs, "state": s.state.name(), "secure": s.secure }))?;
        w.write(a, s.time, &serde_json::json!({ "action": s.action }))?;
    }
    w.finish()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_lists_take_negative_values_and_name_a_bad_one() {
        let n: Numbers = "-0.03,0, 0.05".parse().unwrap();
        assert_eq!(n.0, vec![-0.03, 0.0, 0.05]);
        let e = "-0.03,x".parse::<Numbers>().unwrap_err();
        assert!(e.contains("\"x\""), "{e}");
        assert!("1,inf".parse::<Numbers>().is_err());
    }
}
