//! Where a grasp trial's physics time goes: paper 001's exploration trials on the SDH, with
//! MuJoCo's own stage timers (installed through `mjcb_time`, read from `mjData.timer` after
//! each trial) and per-step counts of contacts, constraint rows and solver iterations (read in
//! an `mjcb_passive` callback, which runs once per forward pass, after collision).
//!
//! Solver settings can be overridden for a convergence check (`SOLVER=newton|cg|pgs`,
//! `ITERATIONS`, `TOLERANCE`, `LS_ITERATIONS`), and the time step (`TIMESTEP`, seconds) and
//! the friction cone (`CONE=pyramidal`), which change the physics, not only its cost, so that
//! a setting is judged by the trials' own outcome (the stable share printed at the end, and
//! `OUTCOMES=FILE` writes one verdict a line for a trial-by-trial comparison) as well as by its
//! time. MuJoCo's option flags can be
//! switched the same way: `DISABLE=island,midphase,...` and `ENABLE=sleep,...` (the names of
//! `mjtDisableBit` and `mjtEnableBit` without their prefix, in lower case), `SLEEP_TOLERANCE`.
//!
//! `cargo run --release -p tactus-sim --example step_profile -- [object] [trials]`
use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use tactus_core::TrialId;
use tactus_sim::mujoco_rs::mujoco_c::{self, mjData, mjModel, mjtNum, mjtTimer};
use tactus_sim::mujoco_rs::prelude::MjtSolver;
use tactus_sim::trial::{TrialConfig, exploration_spec, run_trial};
use tactus_sim::{Catalog, FrictionCone, HandModel, Scene, SimHand};

static EPOCH: OnceLock<Instant> = OnceLock::new();
static PASSES: AtomicU64 = AtomicU64::new(0);
static CONTACTS: AtomicU64 = AtomicU64::new(0);
static ROWS: AtomicU64 = AtomicU64::new(0);
static ITERATIONS: AtomicU64 = AtomicU64::new(0);

/// Microseconds since the first call: MuJoCo's timer clock.
extern "C" fn clock_us() -> mjtNum {
    EPOCH.get_or_init(Instant::now).elapsed().as_secs_f64() * 1e6
}

/// Counts, per forward pass, the contacts just found and the constraint rows and solver
/// iterations of the previous pass (the solver runs after this callback).
unsafe extern "C" fn count(_m: *const mjModel, d: *mut mjData) {
    // SAFETY: MuJoCo passes a valid mjData for the duration of the callback.
    let d = unsafe { &*d };
    PASSES.fetch_add(1, Ordering::Relaxed);
    CONTACTS.fetch_add(d.ncon.max(0) as u64, Ordering::Relaxed);
    ROWS.fetch_add(d.nefc.max(0) as u64, Ordering::Relaxed);
    ITERATIONS.fetch_add(d.solver_niter[0].max(0) as u64, Ordering::Relaxed);
}

fn env<T: std::str::FromStr>(name: &str) -> Option<T> {
    std::env::var(name).ok().and_then(|v| v.parse().ok())
}

/// The comma-separated names in the environment variable `name`.
fn list(name: &str) -> Vec<String> {
    std::env::var(name)
        .unwrap_or_default()
        .split(',')
        .map(|s| s.trim().to_lowercase())
        .filter(|s| !s.is_empty())
        .collect()
}

/// The bits of the flags named in the environment variable `var` (see [`list`]), each found
/// among `all` by its name in lower case without `prefix` (`mjdsbl_`, `mjenbl_`).
fn flag_bits<T: std::fmt::Debug + Copy>(
    var: &str,
    prefix: &str,
    all: &[T],
    bit: fn(T) -> u32,
) -> Result<i32, String> {
    let mut bits = 0;
    for name in list(var) {
        let flag = all
            .iter()
            .find(|b| format!("{b:?}").to_lowercase() == format!("{prefix}{name}"))
            .ok_or_else(|| format!("{var}: no flag {name:?}"))?;
        bits |= bit(*flag);
    }
    Ok(bits as i32)
}

fn disable_bits() -> Result<i32, String> {
    use mujoco_c::mjtDisableBit::{self, *};
    let all = [
        mjDSBL_CONSTRAINT,
        mjDSBL_EQUALITY,
        mjDSBL_FRICTIONLOSS,
        mjDSBL_LIMIT,
        mjDSBL_CONTACT,
        mjDSBL_SPRING,
        mjDSBL_DAMPER,
        mjDSBL_GRAVITY,
        mjDSBL_CLAMPCTRL,
        mjDSBL_WARMSTART,
        mjDSBL_FILTERPARENT,
        mjDSBL_ACTUATION,
        mjDSBL_REFSAFE,
        mjDSBL_SENSOR,
        mjDSBL_MIDPHASE,
        mjDSBL_EULERDAMP,
        mjDSBL_AUTORESET,
        mjDSBL_NATIVECCD,
        mjDSBL_ISLAND,
        mjDSBL_MULTICCD,
    ];
    flag_bits("DISABLE", "mjdsbl_", &all, |b: mjtDisableBit| b as u32)
}

fn enable_bits() -> Result<i32, String> {
    use mujoco_c::mjtEnableBit::{self, *};
    let all = [
        mjENBL_OVERRIDE,
        mjENBL_ENERGY,
        mjENBL_FWDINV,
        mjENBL_INVDISCRETE,
        mjENBL_SLEEP,
        mjENBL_DIAGEXACT,
        mjENBL_IPC,
    ];
    flag_bits("ENABLE", "mjenbl_", &all, |b: mjtEnableBit| b as u32)
}

const STAGES: [(mjtTimer, &str); 13] = [
    (
        mjtTimer::mjTIMER_POSITION,
        "position (kinematics .. collision)",
    ),
    (mjtTimer::mjTIMER_POS_KINEMATICS, "  kinematics"),
    (mjtTimer::mjTIMER_POS_INERTIA, "  inertia"),
    (mjtTimer::mjTIMER_POS_COLLISION, "  collision"),
    (mjtTimer::mjTIMER_COL_BROAD, "    broad phase"),
    (mjtTimer::mjTIMER_COL_NARROW, "    narrow phase"),
    (mjtTimer::mjTIMER_POS_MAKE, "  make constraints"),
    (mjtTimer::mjTIMER_POS_PROJECT, "  project constraints"),
    (mjtTimer::mjTIMER_VELOCITY, "velocity"),
    (mjtTimer::mjTIMER_ACTUATION, "actuation"),
    (mjtTimer::mjTIMER_CONSTRAINT, "constraint solver"),
    (mjtTimer::mjTIMER_ADVANCE, "advance (integration)"),
    (mjtTimer::mjTIMER_FORWARD, "forward, all"),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let name = args.get(1).map_or("detergent_bottle", String::as_str);
    let trials: u64 = args.get(2).map_or(Ok(50), |s| s.parse())?;
    let catalog = Catalog::default_catalog()?;
    let object = catalog.get(name)?.clone();
    let hand = HandModel::resolve("sdh")?;
    let mut config = TrialConfig::default();
    if let Some(dt) = env("TIMESTEP") {
        config.timestep = dt;
    }
    if let Some(cone) = std::env::var("CONE").ok().as_deref() {
        config.cone = match cone {
            "elliptic" => FrictionCone::Elliptic,
            "pyramidal" => FrictionCone::Pyramidal,
            other => return Err(format!("CONE={other:?}: elliptic or pyramidal").into()),
        };
    }
    let mut scene = Scene::new(hand.clone(), Some(object.clone()), config.world())?;
    {
        let model = Arc::get_mut(&mut scene.model).ok_or("the scene's model is shared")?;
        let opt = model.opt_mut();
        if let Some(s) = std::env::var("SOLVER").ok().as_deref() {
            opt.solver = match s {
                "newton" => MjtSolver::mjSOL_NEWTON,
                "cg" => MjtSolver::mjSOL_CG,
                "pgs" => MjtSolver::mjSOL_PGS,
                other => return Err(format!("SOLVER={other:?}: newton, cg or pgs").into()),
            } as i32;
        }
        if let Some(v) = env("ITERATIONS") {
            opt.iterations = v;
        }
        if let Some(v) = env("TOLERANCE") {
            opt.tolerance = v;
        }
        if let Some(v) = env("LS_ITERATIONS") {
            opt.ls_iterations = v;
        }
        if let Some(v) = env("SLEEP_TOLERANCE") {
            opt.sleep_tolerance = v;
        }
        opt.disableflags |= disable_bits()?;
        opt.enableflags |= enable_bits()?;
        eprintln!(
            "solver {} iterations {} tolerance {:e} ls_iterations {} disableflags {:#x} \
             enableflags {:#x}",
            opt.solver,
            opt.iterations,
            opt.tolerance,
            opt.ls_iterations,
            opt.disableflags,
            opt.enableflags
        );
    }
    let mut sim = SimHand::new(Arc::new(scene));
    // SAFETY: the callbacks are set once, before any physics runs, from the only thread that
    // steps; both are plain functions valid for the whole program.
    unsafe {
        mujoco_c::mjcb_time = Some(clock_us);
        mujoco_c::mjcb_passive = Some(count);
    }
    let mut totals = [0.0; mjtTimer::mjNTIMER as usize];
    let (mut steps, mut stable, mut made) = (0u64, 0u64, 0u64);
    let mut outcomes = String::new();
    let wall = Instant::now();
    for index in 0..trials {
        let id = TrialId { seed: 1, index };
        let mut rng = id.rng();
        let Ok(spec) = exploration_spec(&mut rng, id, &hand, &object, &config) else {
            continue;
        };
        let record = run_trial(&mut sim, &spec, &config, &mut rng)?;
        made += 1;
        stable += u64::from(record.outcome.is_stable());
        outcomes.push_str(&format!("{index} {:?}\n", record.outcome.verdict));
        // mj_resetData at the trial's start zeroed the timers: they hold this trial alone.
        let timer = &sim.data().ffi().timer;
        steps += timer[mjtTimer::mjTIMER_STEP as usize].number as u64;
        for (t, s) in totals.iter_mut().zip(timer) {
            *t += s.duration;
        }
    }
    let wall = wall.elapsed().as_secs_f64();
    if let Ok(path) = std::env::var("OUTCOMES") {
        std::fs::write(&path, &outcomes)?;
    }
    let step_us = totals[mjtTimer::mjTIMER_STEP as usize];
    println!(
        "{made} trials ({name}), {steps} steps: {:.1} ms a trial, {:.1} trials/s; mj_step \
         {:.1} us a step ({:.0}% of the trial's wall time); stable {stable} of {made}",
        1e3 * wall / made as f64,
        made as f64 / wall,
        step_us / steps as f64,
        100.0 * step_us * 1e-6 / wall
    );
    for (stage, label) in STAGES {
        let t = totals[stage as usize];
        println!(
            "  {label:<36} {:7.2} us a step  {:5.1}% of mj_step",
            t / steps as f64,
            100.0 * t / step_us
        );
    }
    let passes = PASSES.load(Ordering::Relaxed).max(1) as f64;
    println!(
        "per forward pass: {:.2} contacts, {:.1} constraint rows, {:.2} solver iterations",
        CONTACTS.load(Ordering::Relaxed) as f64 / passes,
        ROWS.load(Ordering::Relaxed) as f64 / passes,
        ITERATIONS.load(Ordering::Relaxed) as f64 / passes
    );
    Ok(())
}
