//! `tactus control`: paper 003's tactile pick-and-place controller on a simulated ReFlex hand:
//! one recorded trial, the faithful-against-improved table, replays of recordings through the
//! filters, and the two recordings of section 3.2.
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use tactus_experiments::control::recordings::{self, Experiment};
use tactus_experiments::control::shard::{TableRun, TableShard};
use tactus_experiments::control::{self, CLASSES, ControllerKind, PickPlaceConfig, TrialSetup};
use tactus_grasp::controller::ControllerConfig;
use tactus_grasp::recording::Recording;
use tactus_grasp::replay::{ReplayRequest, replay as replay_recording};
use tactus_report::control::{
    replay_figures, stages_table, summary_table, summary_title, write_csvs, write_csvs_streamed,
};
use tactus_report::{Report, Run, Table};
use tactus_sim::Catalog;
use tactus_sim::collect::Shard;

use crate::config;
use crate::progress::Bars;

/// Which controller a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerArg {
    /// Paper 003 as written (Table 2.1).
    Faithful,
    /// Tactus's improved variant (tactus_experiments::control::improved).
    Improved,
}

impl ControllerArg {
    fn kind(self) -> ControllerKind {
        match self {
            ControllerArg::Faithful => ControllerKind::Faithful,
            ControllerArg::Improved => ControllerKind::Improved,
        }
    }
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one pick-and-place trial and print what it did; optionally record it to MCAP.
    ///
    /// The trial is trial INDEX of OBJECT in `control table` with the same SEED, so any trial
    /// of the table can be rerun, recorded and replayed alone.
    Run {
        /// Hand: reflex1 (TakkTile), reflex2 (TakkTile 2) or the path of a description file;
        /// default: the scenario configuration's (reflex2 in configs/pick_place.toml).
        #[arg(long)]
        hand: Option<String>,
        /// Catalog object.
        #[arg(long, default_value = "water_bottle")]
        object: String,
        #[arg(long, value_enum, default_value_t = ControllerArg::Faithful)]
        controller: ControllerArg,
        /// Controller configuration (TOML, the layout of configs/controller.toml); replaces the
        /// chosen controller's.
        #[arg(long)]
        controller_config: Option<PathBuf>,
        /// Scenario configuration (TOML); defaults to configs/pick_place.toml's values.
        #[arg(long)]
        config: Option<PathBuf>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[arg(long, default_value_t = 0)]
        index: u64,
        /// Record every control cycle (pressures, acceleration, phase, commands, events) here.
        #[arg(long)]
        record: Option<PathBuf>,
        /// Write the trial's ground truth at every physics step here as CSV (instead of
        /// recording it): the script's stage, each finger's and the palm's normal force on the
        /// object (N, every contact of the part), each motor's torque limit and reported
        /// load (N m), and the force the arm's impedance applies to the wrist (N, world frame).
        #[arg(long, conflicts_with = "record")]
        trace: Option<PathBuf>,
        /// Inject a fault as `control faults` does: the first fault of this file (the layout of
        /// configs/faults.toml), beginning at its first phase's `after`. The same SEED, OBJECT
        /// and INDEX rerun that trial of the fault table alone (recorded or traced).
        #[arg(long)]
        fault: Option<PathBuf>,
    },
    /// The pick-and-place table: randomised trials per object class, faithful against improved
    /// controller, written as CSV and printed.
    Table(TableArgs),
    /// Join the shards of a table (`tactus control table --shard K/N`, run on N machines) into
    /// the table one machine would have made: the same pick_place_summary.csv,
    /// pick_place_trials.csv and tables, byte for byte. Refuses, naming the file, shards of
    /// another table, a repeated or missing shard, or a trial found twice.
    Merge {
        /// The shard files (DIR/pick_place_shard_K_of_N.json of each machine), in any order.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Directory for the joined table's files.
        #[arg(long, default_value = "out/control")]
        out: PathBuf,
    },
    /// The fault table: every fault class of configs/faults.toml (a sensor stuck at maximum, a
    /// dead finger, a motor losing power, lost, stale, spiking, NaN and late samples, a drifting
    /// sensor, a stuck or noisy accelerometer) injected while the hand closes, lifts and holds,
    /// and places, on each object, with the improved controller and its fault monitor; and as
    /// many fault-free trials, whose reports are false alarms.
    ///
    /// Writes DIR/faults.csv and DIR/faults.json (per fault and phase: detected share, median
    /// detection delay in sensor cycles, dropped, crushed, safe-state share) and prints the
    /// tables.
    Faults {
        /// Trials per object, fault and phase (and fault-free trials per object).
        #[arg(long, default_value_t = 5)]
        trials: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The faults and objects (TOML, the layout of configs/faults.toml).
        #[arg(long)]
        faults: Option<PathBuf>,
        /// Scenario configuration (TOML).
        #[arg(long)]
        config: Option<PathBuf>,
        /// Controller configuration replacing the improved controller's (its [monitor] table
        /// sets the rules).
        #[arg(long)]
        controller_config: Option<PathBuf>,
        #[arg(long, default_value = "out/faults")]
        out: PathBuf,
    },
    /// Rerun the filters on a recording and plot them (paper 003 Fig. 3.1 and 3.2 analogues),
    /// with contact, release and touch-down events marked. Writes <out>_lowpass.{svg,png}
    /// and <out>_highpass.{svg,png}.
    Replay {
        /// A recording of `control run --record` or `control experiments`.
        recording: PathBuf,
        /// Low-pass cutoffs for the pressures (Hz), comma-separated.
        #[arg(long, value_delimiter = ',')]
        lowpass: Vec<f64>,
        /// High-pass cutoffs for the palm acceleration (Hz), comma-separated.
        #[arg(long, value_delimiter = ',')]
        highpass: Vec<f64>,
        /// Rate the filters are designed for (Hz); the recording's when absent. Every cutoff
        /// must be below half of it.
        #[arg(long)]
        rate: Option<f64>,
        /// Whose pressures (1-based finger number).
        #[arg(long, default_value_t = 1)]
        finger: usize,
        /// Stem of the plot files (default: the recording's path without its extension).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Record experiments A and B of paper 003 section 3.2 in simulation (repeated grasps of a
    /// water bottle; the hand set down on the table) and draw their replays.
    Experiments {
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Directory for control_a.mcap, control_b.mcap and their plots.
        #[arg(long, default_value = "out/control")]
        out: PathBuf,
    },
}

pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Run {
            hand,
            object,
            controller,
            controller_config,
            config,
            seed,
            index,
            record,
            trace,
            fault,
        } => run_one(
            hand.as_deref(),
            &object,
            controller,
            controller_config.as_deref(),
            config.as_deref(),
            seed,
            index,
            record.as_deref(),
            trace.as_deref(),
            fault.as_deref(),
        ),
        Command::Table(args) => table(&args),
        Command::Merge { shards, out } => merge(&shards, &out),
        Command::Replay {
            recording,
            lowpass,
            highpass,
            rate,
            finger,
            out,
        } => replay(&recording, lowpass, highpass, rate, finger, out),
        Command::Experiments { seed, out } => experiments(seed, &out),
        Command::Faults {
            trials,
            seed,
            faults,
            config,
            controller_config,
            out,
        } => fault_table(
            trials,
            seed,
            faults.as_deref(),
            config.as_deref(),
            controller_config.as_deref(),
            &out,
        ),
    }
}

fn fault_table(
    trials: usize,
    seed: u64,
    faults_path: Option<&Path>,
    config_path: Option<&Path>,
    controller_path: Option<&Path>,
    out: &Path,
) -> Result<()> {
    if trials == 0 {
        bail!("--trials must be at least 1");
    }
    let cfg = scenario(config_path)?;
    let faults = match faults_path {
        Some(p) => faults_file(p)?,
        None => control::faults::FaultsConfig::default(),
    };
    let controller = match controller_path {
        Some(p) => controller_file(p, cfg.sensor_rate_hz)?,
        None => ControllerKind::Improved.config(cfg.sensor_rate_hz),
    };
    let catalog = Catalog::default_catalog()?;
    let started = std::time::Instant::now();
    let r = control::faults::run(
        &catalog,
        &cfg,
        &faults,
        &controller,
        trials,
        seed,
        &Bars::default(),
    )?;
    let [csv, json] = tactus_report::faults::write(out, &r)?;
    print_table(&tactus_report::faults::faults_table(
        &tactus_report::faults::title(&r),
        &r.rows,
    )?);
    print_table(&tactus_report::faults::false_alarm_table(
        "False alarms on fault-free trials",
        &r.false_alarms,
    )?);
    println!(
        "{} trials in {:.0} s; wrote {} and {}",
        r.results.len(),
        started.elapsed().as_secs_f64(),
        csv.display(),
        json.display()
    );
    Ok(())
}

/// A fault table's configuration file (the layout of configs/faults.toml).
fn faults_file(path: &Path) -> Result<control::faults::FaultsConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(control::faults::FaultsConfig::from_toml(
        &text,
        &path.display().to_string(),
    )?)
}

/// A controller configuration file, for a hand sampled at `rate_hz`.
fn controller_file(path: &Path, rate_hz: f64) -> Result<ControllerConfig> {
    let mut c: ControllerConfig = config::load(Some(path))?;
    c.sensing.sample_rate_hz = rate_hz;
    c.validate().with_context(|| config::invalid(Some(path)))?;
    Ok(c)
}

/// The scenario configuration; its hand must resolve (a name or a description file), or the
/// error names the configuration file (the hand is otherwise resolved far from it).
fn scenario(path: Option<&Path>) -> Result<PickPlaceConfig> {
    let cfg: PickPlaceConfig = config::load_checked(path, PickPlaceConfig::validate)?;
    tactus_sim::HandModel::resolve(&cfg.hand).with_context(|| config::invalid(path))?;
    Ok(cfg)
}

#[allow(clippy::too_many_arguments)]
fn run_one(
    hand: Option<&str>,
    object: &str,
    controller: ControllerArg,
    controller_config: Option<&Path>,
    config_path: Option<&Path>,
    seed: u64,
    index: u64,
    record: Option<&Path>,
    trace: Option<&Path>,
    fault: Option<&Path>,
) -> Result<()> {
    let mut cfg = scenario(config_path)?;
    let injection = match fault {
        Some(p) => faults_file(p)?.first_injection(),
        None => None,
    };
    if let Some(hand) = hand {
        cfg.hand = hand.into();
    }
    let catalog = Catalog::default_catalog()?;
    let world = control::world(&catalog, &cfg, object)?;
    let c = match controller_config {
        Some(p) => controller_file(p, cfg.sensor_rate_hz)?,
        None => controller.kind().config(cfg.sensor_rate_hz),
    };
    let label = controller.kind().name();
    let setup = TrialSetup::draw(
        &cfg,
        &world.object,
        tactus_core::seed::sub_seed(seed, object),
        index,
    );
    if let Some(p) = record.or(trace)
        && let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty())
    {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let m = match trace {
        Some(p) => {
            let motors = world.scene.spec.actuators.len();
            let parts = world.scene.spec.tactile.len() + 1;
            let mut csv = String::from("time,stage");
            for k in 0..parts {
                if k + 1 < parts {
                    csv.push_str(&format!(",force_{}", world.scene.spec.tactile[k].name));
                } else {
                    csv.push_str(",force_palm");
                }
            }
            for a in &world.scene.spec.actuators {
                csv.push_str(&format!(",limit_{0},load_{0}", a.name));
            }
            csv.push_str(",wrist_force_x,wrist_force_y,wrist_force_z");
            csv.push_str(",object_x,object_y,object_z,object_tilt_deg,palm_x,palm_y,palm_z");
            csv.push('\n');
            let mut forces = vec![0.0; parts];
            let mut tracer = |stage: control::ScriptStage, sim: &tactus_sim::SimHand| {
                use std::fmt::Write;
                sim.forces_on_object(&mut forces);
                let _ = write!(csv, "{:.3},{}", sim.time(), stage.name());
                for f in &forces {
                    let _ = write!(csv, ",{f:.4}");
                }
                for i in 0..motors {
                    let _ = write!(csv, ",{:.5},{:.5}", sim.torque_limit(i), sim.motor_load(i));
                }
                let w = sim.wrist_force().unwrap_or_default();
                let _ = write!(csv, ",{:.4},{:.4},{:.4}", w.x, w.y, w.z);
                // Ground truth, for reading a trace; the controller never sees it.
                if let Ok(o) = sim.object_pose() {
                    let [x, y, z] = o.position_array();
                    let [_, qx, qy, _] = o.quaternion_wxyz();
                    // The object's up axis against the world's: z of its rotated z axis.
                    let up_z = 1.0 - 2.0 * (qx * qx + qy * qy);
                    let tilt = up_z.clamp(-1.0, 1.0).acos().to_degrees();
                    let _ = write!(csv, ",{x:.5},{y:.5},{z:.5},{tilt:.2}");
                } else {
                    csv.push_str(",,,,");
                }
                let [x, y, z] = sim.palm_pose().position_array();
                let _ = write!(csv, ",{x:.5},{y:.5},{z:.5}");
                csv.push('\n');
            };
            let m =
                control::run_trial_traced(&world, &cfg, &c, label, &setup, injection, &mut tracer)?;
            tactus_io::atomic::write(p, csv.as_bytes())
                .with_context(|| format!("cannot write {}", p.display()))?;
            println!("wrote the trace to {}", p.display());
            m
        }
        None => {
            control::trial::run_faulty_trial(&world, &cfg, &c, label, &setup, record, injection)?
        }
    };
    println!("{}", serde_json::to_string_pretty(&m)?);
    println!(
        "{object} with the {label} controller: {}",
        if m.success() { "success" } else { "failure" }
    );
    if let Some(p) = record {
        let rec = Recording::open(p)?;
        println!(
            "recorded {} cycles and {} events to {}",
            rec.cycles.len(),
            rec.events.len(),
            p.display()
        );
        for e in &rec.events {
            println!("  {:8.3} s  {:?}", e.time, e.kind);
        }
    }
    Ok(())
}

/// `NAME=FILE` of `--variant`, split; the name must be new and non-empty.
fn variant_arg<'a>(
    arg: &'a str,
    taken: &[(String, ControllerConfig)],
) -> Result<(&'a str, &'a Path)> {
    let Some((name, file)) = arg.split_once('=') else {
        bail!(
            "--variant {arg:?}: expected NAME=FILE, e.g. load_coupled=configs/variants/load_coupled.toml"
        );
    };
    let name = name.trim();
    if name.is_empty() || file.is_empty() {
        bail!("--variant {arg:?}: both NAME and FILE must be given");
    }
    if taken.iter().any(|(n, _)| n == name) {
        bail!("--variant {arg:?}: a controller named {name:?} is already in the table");
    }
    Ok((name, Path::new(file)))
}

#[allow(clippy::too_many_arguments)]
/// `tactus control table`'s arguments.
#[derive(Debug, Args)]
pub struct TableArgs {
    /// Trials per object and controller.
    #[arg(long, default_value_t = 50)]
    trials: usize,
    /// Objects, comma-separated (default: the four classes of the table).
    #[arg(long, value_delimiter = ',')]
    objects: Vec<String>,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Scenario configuration (TOML).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Controller configuration (TOML, the layout of configs/controller.toml) that replaces
    /// the improved controller's, to measure a variant of your own against the faithful one.
    #[arg(long)]
    improved_config: Option<PathBuf>,
    /// More controllers on the same trials, each NAME=FILE (a controller configuration in
    /// the layout of configs/controller.toml, e.g. configs/variants/load_coupled.toml);
    /// repeatable. Each gets its rows in every table, labelled NAME.
    #[arg(long = "variant", value_name = "NAME=FILE")]
    variants: Vec<String>,
    /// Run only shard K of N (e.g. `--shard 2/8`, on the eighth of N machines): the trials
    /// whose index modulo N is K-1, of every object and controller. Writes
    /// DIR/pick_place_shard_K_of_N.json; `tactus control merge` joins the N files into the
    /// table.
    #[arg(long, value_name = "K/N")]
    shard: Option<Shard>,
    /// Directory for pick_place_summary.csv, pick_place_trials.csv and the tables as JSON
    /// (pick-and-place.json: the run, every table cell as a typed number).
    #[arg(long, default_value = "out/control")]
    out: PathBuf,
}

fn table(a: &TableArgs) -> Result<()> {
    if a.trials == 0 {
        bail!("--trials must be at least 1");
    }
    let cfg = scenario(a.config.as_deref())?;
    let catalog = Catalog::default_catalog()?;
    let objects: Vec<&str> = if a.objects.is_empty() {
        CLASSES.to_vec()
    } else {
        a.objects.iter().map(String::as_str).collect()
    };
    let mut controllers = control::both_controllers(cfg.sensor_rate_hz);
    if let Some(p) = &a.improved_config {
        controllers[1].1 = controller_file(p, cfg.sensor_rate_hz)?;
    }
    for v in &a.variants {
        let (name, file) = variant_arg(v, &controllers)?;
        let c = controller_file(file, cfg.sensor_rate_hz)?;
        controllers.push((name.to_string(), c));
    }
    let started = std::time::Instant::now();
    let results = control::Batch {
        catalog: &catalog,
        cfg: &cfg,
        objects: &objects,
        controllers: &controllers,
        trials: a.trials,
        seed: a.seed,
        shard: a.shard,
    }
    .run(&Bars::default())?;
    let run = TableRun {
        cfg,
        objects: objects.iter().map(|o| o.to_string()).collect(),
        controllers,
        trials: a.trials,
        seed: a.seed,
    };
    if let Some(shard) = a.shard {
        std::fs::create_dir_all(&a.out).with_context(|| a.out.display().to_string())?;
        let path = a.out.join(format!(
            "pick_place_shard_{}_of_{}.json",
            shard.index, shard.count
        ));
        let n = results.len();
        TableShard::new(shard, run, results).write(&path)?;
        println!(
            "shard {shard}: {n} trials in {:.0} s; wrote {} (join the {} shards with `tactus \
             control merge`)",
            started.elapsed().as_secs_f64(),
            path.display(),
            shard.count
        );
        return Ok(());
    }
    write_table(&run, &results, &a.out, started)
}

/// Joins shard files into the table and writes it as `table` does. Shards as `control table
/// --shard` writes them are joined as they are read, a few trials at a time; others (or
/// shards that do not make one table) are read whole, which says what is wrong with them.
fn merge(paths: &[PathBuf], out: &Path) -> Result<()> {
    let started = std::time::Instant::now();
    if let Some(mut stream) = control::shard::MergedTrials::open(paths) {
        let trials = std::iter::from_fn(|| stream.next_trial().transpose());
        if let Ok((tallies, files)) = write_csvs_streamed(out, trials)? {
            return show_table(stream.run(), &tallies, files, out, started);
        }
    }
    let shards = paths
        .iter()
        .map(|p| Ok((p.clone(), TableShard::read(p)?)))
        .collect::<Result<Vec<_>>>()?;
    let (run, results) = control::shard::merge(&shards)?;
    write_table(&run, &results, out, started)
}

/// Writes the table of `results` (the trials of `run`, in its order) into `out` and prints it.
fn write_table(
    run: &TableRun,
    results: &[control::TrialMetrics],
    out: &Path,
    started: std::time::Instant,
) -> Result<()> {
    let tallies = control::Tallies::of(results);
    let files = write_csvs(out, &tallies.summaries(), results)?;
    show_table(run, &tallies, files, out, started)
}

/// Prints the table of the trials counted in `tallies` and writes its JSON into `out`, beside
/// the CSV `files` (summary and trials).
fn show_table(
    run: &TableRun,
    tallies: &control::Tallies,
    [summary, per_trial]: [PathBuf; 2],
    out: &Path,
    started: std::time::Instant,
) -> Result<()> {
    let cfg = &run.cfg;
    let mut report = Report::new("tactus control table").with_run(Run::this_process(run.seed));
    let section = report.section("Pick and place");
    section.table(summary_table(
        &summary_title(&cfg.hand, cfg.sensor_rate_hz, run.trials, run.seed),
        &tallies.summaries(),
    )?);
    section.table(stages_table("Where the trials went wrong", tallies)?);
    for t in report.sections()[0].tables() {
        print_table(t);
    }
    let json = report.write_json(out)?;
    println!(
        "{} trials in {:.0} s; wrote {}, {} and {}",
        tallies.trials(),
        started.elapsed().as_secs_f64(),
        summary.display(),
        per_trial.display(),
        json[0].display()
    );
    Ok(())
}

fn print_table(t: &Table) {
    println!("{}", t.to_terminal());
}

fn replay(
    path: &Path,
    lowpass: Vec<f64>,
    highpass: Vec<f64>,
    rate: Option<f64>,
    finger: usize,
    out: Option<PathBuf>,
) -> Result<()> {
    if lowpass.is_empty() && highpass.is_empty() {
        bail!("give --lowpass and/or --highpass cutoffs (Hz), e.g. --lowpass 1,5,9");
    }
    if finger == 0 {
        bail!("--finger counts from 1");
    }
    let rec = Recording::open(path)?;
    if !rec.complete {
        eprintln!(
            "note: {} was not finished (its recorder was killed): replaying the {} cycles written \
             before, at most {} KiB of messages at the end are lost",
            path.display(),
            rec.cycles.len(),
            tactus_io::mcap::CHUNK_BYTES / 1024
        );
    }
    let request = ReplayRequest {
        lowpass_hz: lowpass,
        highpass_hz: highpass,
        rate_hz: rate,
        finger: finger - 1,
    };
    let stem = out.unwrap_or_else(|| path.with_extension(""));
    let figures = replay_figures(&replay_recording(&rec, &request)?, &request, &stem)?;
    for (f, caption) in &figures {
        println!("{}", caption.trim());
        println!("  wrote {} and {}", f.svg.display(), f.png.display());
    }
    Ok(())
}

fn experiments(seed: u64, out: &Path) -> Result<()> {
    let catalog = Catalog::default_catalog()?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    for which in [Experiment::A, Experiment::B] {
        let path = out.join(format!("{}.mcap", which.stem()));
        let r = recordings::record(&catalog, which, &path, seed)?;
        println!(
            "experiment {which:?}: {:.1} s of hand time, {} cycles, to {}",
            r.duration,
            r.summary.cycles,
            path.display()
        );
        let rec = Recording::open(&path)?;
        let request = which.request();
        let replayed = replay_recording(&rec, &request)?;
        let figures = replay_figures(&replayed, &request, &out.join(which.stem()))?;
        for (f, _) in &figures {
            println!("  wrote {} and {}", f.svg.display(), f.png.display());
        }
    }
    Ok(())
}
