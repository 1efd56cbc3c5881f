//! `modevo bench`: the speed of modevo's stepping loop against MuJoCo's own
//! `mujoco-testspeed` (Debian's libmujoco-samples) on the same MJCF, run side by side.
//!
//! `ratio` = testspeed steps/s ÷ modevo steps/s, i.e. modevo's time per step relative to
//! MuJoCo's C loop (1.0 = as fast, 1.05 = 5% slower). `rapier_speed_ratio` = MuJoCo's
//! wall time ÷ Rapier's for evaluating the same few robots on one thread, i.e. Rapier's
//! speed relative to MuJoCo's (0.2 = five times slower); `--no-rapier` skips it.
//! `stick_cost_ratio` = the wall time of evaluating the same robots with
//! `friction_model = "stick"` ÷ with MuJoCo's default soft friction (2.0 = twice the
//! cost); `stiff_cost_ratio` the same with `contacts = "stiff"` added (the recommended
//! physics, configs/robust.toml); `--no-stick` skips both. `mujoco4_step_cost_ratio` =
//! MuJoCo 2.2's CPU time per step ÷ the current MuJoCo's (`mujoco-4`) evaluating the same
//! robots under the recommended physics on one thread (1.5 = the current one is 1.5×
//! faster), with the paper physics' ratio beside it; `mujoco4_loop` is modevo's stepping
//! loop on the current MuJoCo against the `mujoco` wheel's own C loop (`mj_step` with
//! `nstep`, called once from Python) on the same MJCF and constant controls (the wheel
//! ships no testspeed, and a Python loop would time Python); `--no-mujoco4` skips both.

use super::{flags, Outcome};
use anyhow::{bail, Context, Result};
use clap::Args;
use modevo::mujoco::{Data, Model};
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::Instant;

/// The benchmark model shipped with modevo.
pub(crate) const DEFAULT_MODEL: &str = "benches/models/snake5.xml";
/// The robot and config of `bench --terrains` by default.
const DEFAULT_TERRAIN_GENOME: &str = "tests/golden/walker_genome.json";
const DEFAULT_TERRAIN_CONFIG: &str = "configs/quick.toml";

/// Largest `--steps`: 500× the default. The controls of every step are drawn before the
/// timing starts (`--steps 2147483648` asked for 64 GiB at once).
const MAX_STEPS: u64 = 10_000_000;
/// Largest `--repeats`.
const MAX_REPEATS: u32 = 1_000;
/// Most pre-drawn control values (steps × actuators): 10⁸ numbers, 800 MB.
const MAX_CONTROLS: u64 = 100_000_000;

#[derive(Args, Debug)]
pub(crate) struct BenchArgs {
    /// MJCF model to step (default: the 5-module snake of benches/models/).
    #[arg(long)]
    model: Option<PathBuf>,
    /// Steps per measurement, at most 10⁷ (and 10⁸ steps × actuators).
    #[arg(long, default_value_t = 20_000)]
    steps: u64,
    /// Measurements per side, at most 1000; the best of each side is compared.
    #[arg(long, default_value_t = 3)]
    repeats: u32,
    /// Uniform control noise amplitude (testspeed's `ctrlnoise`), ≥ 0.
    #[arg(long, default_value_t = 0.01)]
    ctrl_noise: f64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Skip the evaluation benchmarks (overhead ratio, parallel speed-up).
    #[arg(long)]
    stepping_only: bool,
    /// Also time one generation of the paper's config (80 robots, every failure run) and
    /// project a 400-generation run (takes minutes).
    #[arg(long)]
    run: bool,
    /// Skip the Rapier comparison (`rapier_speed_ratio`).
    #[arg(long)]
    no_rapier: bool,
    /// Skip the physics-model comparison (`stick_cost_ratio`, `stiff_cost_ratio`).
    #[arg(long)]
    no_stick: bool,
    /// Skip the comparison of the two MuJoCo versions (`mujoco4_step_cost_ratio`).
    #[arg(long)]
    no_mujoco4: bool,
    /// Instead of the benchmarks above: the CPU time per generation of these configs on
    /// the same seed and population, interleaved generation by generation, and each one's
    /// ratio to the last (e.g. `--configs configs/robust.toml configs/paper.toml`).
    #[arg(long, num_args = 2.., value_name = "CONFIG")]
    configs: Vec<PathBuf>,
    /// With `--configs`: the population of every config.
    #[arg(long, default_value_t = 24)]
    population: usize,
    /// With `--configs`: generations after generation 0 timed.
    #[arg(long, default_value_t = 3)]
    generations: usize,
    /// With `--configs`: the master seed of every config.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Instead of the benchmarks above: the wall time per physics step of one robot on
    /// flat ground, a 10° slope, the rugged field at 0.05 m and 0.02 m resolution and the
    /// staircase, in both MuJoCos and Rapier (`--no-rapier`: the MuJoCos only), interleaved,
    /// and each one's ratio to flat ground in the same engine.
    #[arg(long, conflicts_with = "configs")]
    terrains: bool,
    /// With `--terrains`: the robot (default: the 7-module walker of tests/golden/).
    #[arg(long, requires = "terrains")]
    genome: Option<PathBuf>,
    /// With `--terrains`: the config whose physics, controller and settle time are used,
    /// its `[environment]` replaced by each terrain (default: configs/quick.toml).
    #[arg(long, requires = "terrains")]
    config: Option<PathBuf>,
    /// With `--terrains`: simulated seconds of each timed run (at most 600), after an
    /// untimed passive settle.
    #[arg(long, default_value_t = 2.0)]
    seconds: f64,
}

#[derive(Serialize)]
struct Report {
    model: String,
    steps: u64,
    modevo_steps_per_s: f64,
    testspeed_steps_per_s: f64,
    ratio: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    eval: Option<modevo::bench::EvalBench>,
    /// The same on the current MuJoCo (`mujoco-4`).
    #[serde(skip_serializing_if = "Option::is_none")]
    eval_mujoco4: Option<modevo::bench::EvalBench>,
    #[serde(skip_serializing_if = "Option::is_none")]
    paper_generation: Option<modevo::bench::GenerationBench>,
    /// Rapier's evaluation speed ÷ MuJoCo's on the same robots (0.2: five times slower).
    #[serde(skip_serializing_if = "Option::is_none")]
    rapier_speed_ratio: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rapier: Option<modevo::bench::RapierBench>,
    /// Evaluation time with sticking friction ÷ with soft friction, same robots (2.0: twice).
    #[serde(skip_serializing_if = "Option::is_none")]
    stick_cost_ratio: Option<f64>,
    /// Evaluation time with sticking friction and stiff contacts ÷ with soft friction.
    #[serde(skip_serializing_if = "Option::is_none")]
    stiff_cost_ratio: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    stick: Option<modevo::bench::StickBench>,
    /// MuJoCo 2.2's CPU time per step ÷ the current MuJoCo's (`mujoco-4`) on the same
    /// robots under the recommended physics (1.5: the current one is 1.5× faster).
    #[serde(skip_serializing_if = "Option::is_none")]
    mujoco4_step_cost_ratio: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mujoco_versions: Option<modevo::bench::MujocoVersionsBench>,
    /// modevo's stepping loop on the current MuJoCo against the wheel's `mj_step`.
    #[serde(skip_serializing_if = "Option::is_none")]
    mujoco4_loop: Option<Mujoco4Loop>,
}

/// modevo's stepping loop on the current MuJoCo against the `mujoco` wheel's C loop, on the
/// same MJCF and the same constant controls (best of the repeats each).
#[derive(Serialize)]
struct Mujoco4Loop {
    /// The wheel's version, as it reports it (the pinned one).
    version: String,
    modevo_steps_per_s: f64,
    wheel_steps_per_s: f64,
    /// wheel steps/s ÷ modevo steps/s: modevo's time per step relative to the wheel's.
    ratio: f64,
}

/// The wheel's own loop: `mujoco.mj_step(m, d, nstep=steps)` after setting the controls,
/// timed inside Python around that one call.
const WHEEL_LOOP: &str = r#"
import sys, time
import mujoco
m = mujoco.MjModel.from_xml_path(sys.argv[1])
d = mujoco.MjData(m)
steps = int(sys.argv[2])
if m.nu:
    d.ctrl[:] = [float(x) for x in sys.argv[3].split(",")]
t = time.perf_counter()
mujoco.mj_step(m, d, nstep=steps)
print(mujoco.__version__, steps / (time.perf_counter() - t))
"#;

/// Steps per second of the wheel's `mj_step` loop (`python3`, as `make` installs it).
fn wheel_loop(model: &Path, steps: u64, ctrl: &[f64]) -> Result<(String, f64)> {
    let list: Vec<String> = ctrl.iter().map(|c| format!("{c:?}")).collect();
    let out = Command::new("python3")
        .arg("-c")
        .arg(WHEEL_LOOP)
        .arg(model)
        .arg(steps.to_string())
        .arg(list.join(","))
        .output()
        .context("cannot run python3 for the current MuJoCo's own loop (--no-mujoco4 skips it)")?;
    let text = String::from_utf8_lossy(&out.stdout);
    let parsed = text
        .split_once(' ')
        .and_then(|(v, r)| r.trim().parse::<f64>().ok().map(|r| (v.to_owned(), r)));
    match parsed {
        Some(p) if out.status.success() => Ok(p),
        _ => bail!(
            "python3 with the `mujoco` wheel could not step {} ({}): {} (--no-mujoco4 skips it; `make` installs the wheel)",
            model.display(),
            out.status,
            String::from_utf8_lossy(&out.stderr).lines().last().unwrap_or("")
        ),
    }
}

/// `Mujoco4Loop` on `path`: both loops with the same constant controls, drawn once.
fn mujoco4_loop(path: &Path, steps: u64, repeats: u32, noise: f64) -> Result<Mujoco4Loop> {
    let model = Arc::new(modevo::mujoco4::Model::from_xml_file(path)?);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let one: Vec<f64> = (0..model.nu())
        .map(|_| noise * rng.random_range(-1.0..=1.0))
        .collect();
    let ctrl: Vec<f64> = one
        .iter()
        .copied()
        .cycle()
        .take(one.len() * steps as usize)
        .collect();
    let mut data = modevo::mujoco4::Data::new(model)?;
    let (mut best_m, mut best_w, mut version) = (0.0f64, 0.0f64, String::new());
    for _ in 0..repeats {
        best_m = best_m.max(stepping_loop4(&mut data, &ctrl, steps)?);
        let (v, w) = wheel_loop(path, steps, &one)?;
        best_w = best_w.max(w);
        version = v;
    }
    Ok(Mujoco4Loop {
        version,
        modevo_steps_per_s: best_m.round(),
        wheel_steps_per_s: best_w.round(),
        ratio: best_w / best_m,
    })
}

/// `fn $name(data, ctrl, steps)`: steps `data` `steps` times with the pre-drawn control
/// sequence `ctrl` (nu per step) and returns steps per second. This is the loop shape of
/// the evaluation: set controls, step. One per MuJoCo binding (the same API).
macro_rules! stepping_loop {
    ($name:ident, $data:ty) => {
        fn $name(data: &mut $data, ctrl: &[f64], steps: u64) -> Result<f64> {
            let nu = data.model().nu();
            data.reset();
            let start = Instant::now();
            for s in 0..steps as usize {
                if nu > 0 {
                    data.ctrl_mut().copy_from_slice(&ctrl[s * nu..(s + 1) * nu]);
                }
                data.step()?;
            }
            Ok(steps as f64 / start.elapsed().as_secs_f64())
        }
    };
}
stepping_loop!(stepping_loop, Data);
stepping_loop!(stepping_loop4, modevo::mujoco4::Data);

#[cfg(feature = "rapier")]
fn rapier_bench(repeats: u32) -> Result<Option<modevo::bench::RapierBench>> {
    modevo::bench::rapier_bench(repeats).map(Some)
}

#[cfg(not(feature = "rapier"))]
fn rapier_bench(_repeats: u32) -> Result<Option<modevo::bench::RapierBench>> {
    Ok(None)
}

fn testspeed(model: &Path, steps: u64, noise: f64) -> Result<f64> {
    // In a folder of its own: on an error MuJoCo's default handler (testspeed installs no
    // other) writes MUJOCO_LOG.TXT into the working folder, which is the user's.
    let cwd = std::env::temp_dir().join(format!("modevo-testspeed-{}", std::process::id()));
    std::fs::create_dir_all(&cwd).with_context(|| format!("cannot create {}", cwd.display()))?;
    let model = std::path::absolute(model).unwrap_or_else(|_| model.to_owned());
    let out = Command::new("mujoco-testspeed")
        .arg(&model)
        .arg(steps.to_string())
        .arg("1")
        .arg(noise.to_string())
        .current_dir(&cwd)
        .stdin(std::process::Stdio::null())
        .output();
    let log = std::fs::read_to_string(cwd.join("MUJOCO_LOG.TXT")).unwrap_or_default();
    let _ = std::fs::remove_dir_all(&cwd);
    let out = out.context(
        "cannot run mujoco-testspeed: install Debian's libmujoco-samples (scripts/install-deps.sh)",
    )?;
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .find_map(|l| {
            l.trim()
                .strip_prefix("Steps per second")
                .map(|r| r.trim_start_matches([' ', ':']))
        })
        .and_then(|v| v.trim().parse::<f64>().ok())
        .with_context(|| {
            // One line of why: MuJoCo's log, else testspeed's last words.
            let last = |t: &str| {
                t.lines()
                    .map(str::trim)
                    .rfind(|l| !l.is_empty())
                    .unwrap_or("")
                    .to_owned()
            };
            let why = match last(&log) {
                l if !l.is_empty() => l,
                _ => last(&text),
            };
            format!(
                "mujoco-testspeed printed no 'Steps per second' line for {} ({}): {why}",
                model.display(),
                out.status
            )
        })
}

pub(crate) fn run(a: BenchArgs) -> Result<Outcome> {
    // Every float flag, whichever benchmark uses it, before anything runs.
    flags::non_negative("--ctrl-noise", a.ctrl_noise, "")?;
    flags::positive("--seconds", a.seconds, "seconds")?;
    flags::at_most(
        "--seconds",
        a.seconds,
        modevo::config::MAX_SIMULATED_SECONDS,
        "s",
        " of simulated time (evaluation.duration's bound)",
    )?;
    if !a.configs.is_empty() {
        return configs(&a);
    }
    if a.terrains {
        return terrains(&a);
    }
    if a.steps == 0 || a.repeats == 0 {
        bail!("--steps and --repeats must be at least 1");
    }
    let path = a
        .model
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_MODEL));
    if a.steps > MAX_STEPS || a.repeats > MAX_REPEATS {
        bail!(
            "--steps must be at most {MAX_STEPS} and --repeats at most {MAX_REPEATS}, got {} and {}",
            a.steps,
            a.repeats
        );
    }
    let model = Arc::new(Model::from_xml_file(&path)?);
    if a.steps.saturating_mul(model.nu() as u64) > MAX_CONTROLS {
        bail!(
            "--steps {} × {} actuators of {} is more than {MAX_CONTROLS} pre-drawn controls (800 MB)",
            a.steps,
            model.nu(),
            path.display()
        );
    }
    let mut data = Data::new(model.clone())?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    let ctrl: Vec<f64> = (0..a.steps as usize * model.nu())
        .map(|_| a.ctrl_noise * rng.random_range(-1.0..=1.0))
        .collect();
    let (mut best_m, mut best_t) = (0.0f64, 0.0f64);
    for _ in 0..a.repeats {
        best_m = best_m.max(stepping_loop(&mut data, &ctrl, a.steps)?);
        best_t = best_t.max(testspeed(&path, a.steps, a.ctrl_noise)?);
    }
    let rapier = if a.no_rapier {
        None
    } else {
        rapier_bench(a.repeats)?
    };
    let stick = if a.no_stick {
        None
    } else {
        Some(modevo::bench::stick_bench(a.repeats)?)
    };
    let versions = if a.no_mujoco4 {
        None
    } else {
        Some(modevo::bench::mujoco_versions_bench(a.repeats)?)
    };
    let mujoco4_loop = if a.no_mujoco4 {
        None
    } else {
        Some(mujoco4_loop(&path, a.steps, a.repeats, a.ctrl_noise)?)
    };
    let r = Report {
        mujoco4_loop,
        mujoco4_step_cost_ratio: versions.as_ref().map(|b| b.recommended_step_cost_ratio),
        mujoco_versions: versions,
        stick_cost_ratio: stick.as_ref().map(|b| b.stick_s / b.soft_s),
        stiff_cost_ratio: stick.as_ref().map(|b| b.stick_stiff_s / b.soft_s),
        stick,
        rapier_speed_ratio: rapier.as_ref().map(|b| b.mujoco_s / b.rapier_s),
        rapier,
        model: path.display().to_string(),
        steps: a.steps,
        modevo_steps_per_s: best_m.round(),
        testspeed_steps_per_s: best_t.round(),
        ratio: best_t / best_m,
        eval: if a.stepping_only {
            None
        } else {
            Some(modevo::bench::eval_bench(
                a.repeats,
                modevo::sim::Engine::Mujoco,
            )?)
        },
        eval_mujoco4: if a.stepping_only || a.no_mujoco4 {
            None
        } else {
            Some(modevo::bench::eval_bench(
                a.repeats,
                modevo::sim::Engine::Mujoco4,
            )?)
        },
        paper_generation: if a.run {
            Some(modevo::bench::generation_bench()?)
        } else {
            None
        },
    };
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "model {} ({} steps, best of {})",
            r.model, r.steps, a.repeats
        );
        println!("modevo loop      : {:>10.0} steps/s", r.modevo_steps_per_s);
        println!(
            "mujoco-testspeed : {:>10.0} steps/s",
            r.testspeed_steps_per_s
        );
        println!("ratio (modevo time per step / testspeed's): {:.3}", r.ratio);
        if let Some(l) = &r.mujoco4_loop {
            println!(
                "current MuJoCo {}: modevo loop {:.0} steps/s, the wheel's mj_step {:.0} steps/s (constant controls): ratio {:.3}",
                l.version, l.modevo_steps_per_s, l.wheel_steps_per_s, l.ratio
            );
        }
        for e in r.eval.iter().chain(&r.eval_mujoco4) {
            println!(
                "{}: evaluation of a {}-module robot ({} runs): {:.3} s; bare stepping of the same torques {:.3} s; eval_overhead_ratio {:.3}",
                e.engine, e.modules, e.runs, e.eval_s, e.replay_s, e.eval_overhead_ratio
            );
            println!(
                "{} robots: {:.2} s on 1 thread, {:.2} s on 2 threads: parallel_speedup {:.2}",
                e.robots, e.one_thread_s, e.two_threads_s, e.parallel_speedup
            );
        }
        if let (Some(b), Some(ratio)) = (&r.rapier, r.rapier_speed_ratio) {
            println!(
                "{} robots ({:?} modules) in MuJoCo {:.2} s, in Rapier {:.2} s: rapier_speed_ratio {:.3}",
                b.robots, b.modules, b.mujoco_s, b.rapier_s, ratio
            );
        }
        if let Some(b) = &r.mujoco_versions {
            println!(
                "{} robots ({:?} modules), one thread: MuJoCo 2.2 / current MuJoCo time per step {:.3} (paper physics: {:.3} s / {:.3} s), {:.3} (recommended physics: {:.3} s / {:.3} s): mujoco4_step_cost_ratio {:.3}",
                b.robots,
                b.modules,
                b.paper_step_cost_ratio,
                b.paper_mujoco_s,
                b.paper_mujoco4_s,
                b.recommended_step_cost_ratio,
                b.recommended_mujoco_s,
                b.recommended_mujoco4_s,
                b.recommended_step_cost_ratio
            );
        }
        if let (Some(b), Some(ratio)) = (&r.stick, r.stick_cost_ratio) {
            println!(
                "{} robots ({:?} modules) with soft friction {:.2} s, with sticking friction {:.2} s: stick_cost_ratio {:.3}",
                b.robots, b.modules, b.soft_s, b.stick_s, ratio
            );
            println!(
                "  and with stiff contacts too {:.2} s: stiff_cost_ratio {:.3}",
                b.stick_stiff_s,
                b.stick_stiff_s / b.soft_s
            );
        }
        if let Some(g) = &r.paper_generation {
            println!(
                "paper generation (80 robots, {} simulated, {} threads): {:.1} s; 400 generations ≈ {:.1} h per run",
                g.robots, g.threads, g.generation_s, g.projected_run_h
            );
        }
    }
    Ok(Outcome::Ok)
}

/// `modevo bench --configs A B …`.
fn configs(a: &BenchArgs) -> Result<Outcome> {
    if a.population < 2 || a.generations == 0 {
        bail!("--population must be at least 2 and --generations at least 1");
    }
    let b = modevo::bench::config_bench(&a.configs, a.population, a.generations, a.seed)?;
    if a.json {
        println!("{}", serde_json::to_string(&b)?);
        return Ok(Outcome::Ok);
    }
    println!(
        "population {}, seed {}, generations 1–{} after generation 0, {} threads; CPU time (user + system)",
        b.population, b.seed, b.generations, b.threads
    );
    for (c, ratio) in b.configs.iter().zip(&b.cost_ratios) {
        let cpu: Vec<String> = c.cpu_s.iter().map(|s| format!("{s:.1}")).collect();
        println!(
            "{}: generation 0 {:.1} s; then {} s (runs {:?}); mean {:.1} s per generation: config_cost_ratio {:.2}",
            c.config,
            c.generation0_cpu_s,
            cpu.join(", "),
            c.runs,
            c.mean_cpu_s,
            ratio
        );
    }
    Ok(Outcome::Ok)
}

/// `modevo bench --terrains`.
fn terrains(a: &BenchArgs) -> Result<Outcome> {
    if a.repeats == 0 || a.repeats > MAX_REPEATS {
        bail!("--repeats must be in 1…{MAX_REPEATS}, got {}", a.repeats);
    }
    let genome = a
        .genome
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_TERRAIN_GENOME));
    let config = a
        .config
        .clone()
        .unwrap_or_else(|| PathBuf::from(DEFAULT_TERRAIN_CONFIG));
    let b = modevo::bench::terrain_bench(&genome, &config, a.seconds, a.repeats, !a.no_rapier)?;
    if a.json {
        println!("{}", serde_json::to_string(&b)?);
        return Ok(Outcome::Ok);
    }
    println!(
        "{} ({} modules, {} joints) with {}: {} s driven after the settle, best of {}, one thread; CPU time of the stepping thread",
        b.genome, b.modules, b.joints, b.config, b.seconds, b.repeats
    );
    println!(
        "{:<12} {:<7} {:>7} {:>9} {:>13}  all (µs/step; wall)",
        "terrain", "engine", "steps", "µs/step", "terrain_cost"
    );
    for c in &b.costs {
        let all: Vec<String> = c.us_per_step.iter().map(|u| format!("{u:.1}")).collect();
        let wall: Vec<String> = c
            .wall_us_per_step
            .iter()
            .map(|u| format!("{u:.1}"))
            .collect();
        println!(
            "{:<12} {:<7} {:>7} {:>9.1} {:>13.2}  {}; {}{}",
            c.terrain,
            c.engine,
            c.steps,
            c.best_us_per_step,
            c.ratio_to_flat,
            all.join(", "),
            wall.join(", "),
            if c.stable { "" } else { " (unstable)" }
        );
    }
    Ok(Outcome::Ok)
}
