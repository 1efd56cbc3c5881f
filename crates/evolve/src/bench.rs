//! Benchmarks of evaluation (`modevo bench`, docs/performance.md): the protocol's overhead
//! over bare physics, the thread speed-up, the cost of a paper-config generation, of the
//! physics models, of each engine and terrain, and of whole configs per generation. Each
//! returns what it measured as a serialisable value; the CLI prints it.

use crate::config::Config;
use crate::eval::{drive, evaluate, settle, settle_world, start_run, Protocol, Robot};
use anyhow::{Context, Result};
use modevo_model::control::Controller;
use modevo_model::genome::{Genome, GenomeParams};
use modevo_model::phenotype::{develop, DevelopConfig};
use modevo_sim::{Backend, Engine, World};
use rand::SeedableRng;
use serde::Serialize;
use std::time::Instant;

#[derive(Clone, Debug, Serialize)]
pub struct EvalBench {
    /// The engine measured ("mujoco", "mujoco-4", ...).
    pub engine: &'static str,
    pub modules: usize,
    pub runs: usize,
    pub eval_s: f64,
    pub replay_s: f64,
    /// Wall time of evaluating the robot ÷ wall time of the same engine stepping the same
    /// torques with no controller, sensors or bookkeeping (1 thread both).
    pub eval_overhead_ratio: f64,
    pub robots: usize,
    pub one_thread_s: f64,
    pub two_threads_s: f64,
    pub parallel_speedup: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct GenerationBench {
    pub robots: usize,
    pub threads: usize,
    pub generation_s: f64,
    pub projected_run_h: f64,
}

/// Deterministic random robots of the default genome space with at least one joint.
fn robots(count: usize, modules: Option<usize>) -> Vec<Robot> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let params = GenomeParams::default();
    let dev = DevelopConfig::default();
    let mut out = Vec::new();
    while out.len() < count {
        let genome = Genome::random(&mut rng, &params);
        let body = develop(&genome, &dev);
        let n = body.modules.len();
        if n >= 2 && modules.is_none_or(|m| n == m) {
            out.push(Robot { genome, body });
        }
    }
    out
}

fn pool(threads: usize) -> Result<rayon::ThreadPool> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start worker threads")
}

/// Wall time of `f`, best of `repeats`.
fn best_of(repeats: u32, mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let t = Instant::now();
        f()?;
        best = best.min(t.elapsed().as_secs_f64());
    }
    Ok(best)
}

/// The protocol's cost over bare physics in `engine`: one 10-module robot evaluated under
/// the paper's protocol, against the same engine stepping the same torques with nothing
/// else (the settle, then every run's recorded torques from the settled snapshot); and 16
/// robots evaluated on one thread and on two.
pub fn eval_bench(repeats: u32, engine: Engine) -> Result<EvalBench> {
    let p = Protocol {
        engine,
        ..Protocol::default()
    };
    let backend = p.engine.backend();
    let robot = robots(1, Some(10)).remove(0);
    let one = pool(1)?;
    let eval_s = best_of(repeats, || {
        one.install(|| evaluate(&backend, std::slice::from_ref(&robot), &p));
        Ok(())
    })?;
    // Record what the evaluation does: the settle, then each run's torques per step.
    let settled = settle(&backend, &robot.body, &p).map_err(anyhow::Error::msg)?;
    let kinds: Vec<Option<crate::eval::Failure>> = std::iter::once(None)
        .chain(p.failures(robot.body.joints.len()).into_iter().map(Some))
        .collect();
    let mut recorded: Vec<Vec<f64>> = Vec::new();
    for failure in &kinds {
        let mut run = start_run(&backend, &settled, &robot.body, &p, failure.as_ref(), &[])
            .map_err(anyhow::Error::msg)?;
        let mut ctrl = Controller::new(&robot.genome, &run.body, p.limits(), &p.control);
        let mut seq = Vec::new();
        drive(
            &mut run.world,
            &mut ctrl,
            &run.damage,
            p.eval.duration,
            p.control.rate,
            |_, t| seq.extend_from_slice(t),
        )?;
        recorded.push(seq);
    }
    let runs = recorded.len();
    let joints = robot.body.joints.len();
    let replay_s = best_of(repeats, || {
        let mut w = backend.build_on(&robot.body, &p.physics, &p.ground)?;
        settle_world(&mut w, &p).map_err(anyhow::Error::msg)?;
        let s = w.snapshot()?;
        for seq in &recorded {
            let mut r = modevo_sim::EngineWorld::fork(&s)?;
            for c in seq.chunks_exact(joints) {
                r.set_torques(c);
                r.step()?;
            }
        }
        Ok(())
    })?;
    let batch = robots(16, None);
    let one_thread_s = best_of(repeats, || {
        one.install(|| evaluate(&backend, &batch, &p));
        Ok(())
    })?;
    let two = pool(2)?;
    let two_threads_s = best_of(repeats, || {
        two.install(|| evaluate(&backend, &batch, &p));
        Ok(())
    })?;
    Ok(EvalBench {
        modules: robot.body.modules.len(),
        engine: engine.name(),
        runs,
        eval_s,
        replay_s,
        eval_overhead_ratio: eval_s / replay_s,
        robots: batch.len(),
        one_thread_s,
        two_threads_s,
        parallel_speedup: one_thread_s / two_threads_s,
    })
}

pub fn generation_bench() -> Result<GenerationBench> {
    let c = Config::default();
    let backend = c.protocol().engine.backend();
    let batch = robots(c.experiment.population, None);
    let threads = rayon::current_num_threads();
    let t = Instant::now();
    evaluate(&backend, &batch, &c.protocol());
    let generation_s = t.elapsed().as_secs_f64();
    Ok(GenerationBench {
        robots: batch.len(),
        threads,
        generation_s,
        projected_run_h: generation_s * (c.experiment.generations + 1) as f64 / 3600.0,
    })
}

/// The cost of friction that sticks (`friction_model = "stick"`) against MuJoCo's default
/// soft friction, evaluating the same robots on one thread.
#[derive(Clone, Debug, Serialize)]
pub struct StickBench {
    pub robots: usize,
    pub modules: Vec<usize>,
    /// Protocol used for both models (shortened like Rapier's comparison).
    pub settle_time: f64,
    pub duration: f64,
    pub soft_s: f64,
    pub stick_s: f64,
    /// Sticking friction and stiff contacts (`contacts = "stiff"`): the recommended physics.
    pub stick_stiff_s: f64,
}

/// Evaluates a few robots under both friction models, and under sticking friction with
/// stiff contacts, on one thread, interleaved (soft, stick, stick + stiff, soft, …),
/// best of `repeats` each.
pub fn stick_bench(repeats: u32) -> Result<StickBench> {
    use modevo_model::physics::FrictionModel;
    let mut soft = Protocol::default();
    soft.eval.settle_time = 0.5;
    soft.eval.duration = 2.0;
    let mut stick = soft.clone();
    stick.physics.friction_model = FrictionModel::Stick;
    let mut stiff = stick.clone();
    stiff.physics.contacts = modevo_model::physics::ContactModel::Stiff;
    let batch = robots(4, None);
    let one = pool(1)?;
    let backend = soft.engine.backend();
    let (mut soft_s, mut stick_s, mut stick_stiff_s) =
        (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for _ in 0..repeats.max(1) {
        for (p, best) in [
            (&soft, &mut soft_s),
            (&stick, &mut stick_s),
            (&stiff, &mut stick_stiff_s),
        ] {
            *best = best.min(best_of(1, || {
                one.install(|| evaluate(&backend, &batch, p));
                Ok(())
            })?);
        }
    }
    Ok(StickBench {
        robots: batch.len(),
        modules: batch.iter().map(|r| r.body.modules.len()).collect(),
        settle_time: soft.eval.settle_time,
        duration: soft.eval.duration,
        soft_s,
        stick_s,
        stick_stiff_s,
    })
}

/// MuJoCo 2.2 against the current MuJoCo (`mujoco-4`) on the same robots, under the
/// paper's physics and the recommended physics (configs/robust.toml's: sticking friction,
/// stiff contacts).
#[derive(Clone, Debug, Serialize)]
pub struct MujocoVersionsBench {
    pub robots: usize,
    pub modules: Vec<usize>,
    /// Protocol of every measurement (shortened: the ratio does not depend on it).
    pub settle_time: f64,
    pub duration: f64,
    /// Physics steps of one evaluation of the batch (the same in both engines: the step
    /// counts are the protocol's).
    pub steps: u64,
    /// One-thread CPU time of evaluating the batch (s), best of the repeats.
    pub paper_mujoco_s: f64,
    pub paper_mujoco4_s: f64,
    pub recommended_mujoco_s: f64,
    pub recommended_mujoco4_s: f64,
    /// MuJoCo 2.2's time per step ÷ the current MuJoCo's (1.5: the current one is 1.5×
    /// faster), under each physics.
    pub paper_step_cost_ratio: f64,
    pub recommended_step_cost_ratio: f64,
}

/// Evaluates the same robots in both MuJoCos under both physics on one thread,
/// interleaved (every combination once, then again, `repeats` times), the best CPU time
/// of each.
pub fn mujoco_versions_bench(repeats: u32) -> Result<MujocoVersionsBench> {
    use modevo_model::physics::{ContactModel, FrictionModel};
    let mut paper = Protocol::default();
    paper.eval.settle_time = 0.5;
    paper.eval.duration = 2.0;
    let mut recommended = paper.clone();
    recommended.physics.friction_model = FrictionModel::Stick;
    recommended.physics.contacts = ContactModel::Stiff;
    let batch = robots(4, None);
    let (m22, m4) = (Engine::Mujoco.backend(), Engine::Mujoco4.backend());
    let cells = [
        (&paper, &m22),
        (&paper, &m4),
        (&recommended, &m22),
        (&recommended, &m4),
    ];
    let one = pool(1)?;
    let mut best = [f64::INFINITY; 4];
    for _ in 0..repeats.max(1) {
        for (k, (p, backend)) in cells.iter().enumerate() {
            // On the pool's one thread, whose CPU time is what the evaluation costs.
            let cpu = one.install(|| -> Result<f64> {
                let t = thread_cpu_seconds()?;
                evaluate(*backend, &batch, p);
                Ok(thread_cpu_seconds()? - t)
            })?;
            best[k] = best[k].min(cpu);
        }
    }
    let dt = paper.physics.timestep;
    let (settle, run) = (
        (paper.eval.settle_time / dt).round() as u64,
        (paper.eval.duration / dt).round() as u64,
    );
    let steps = batch
        .iter()
        .map(|r| settle + (1 + paper.failures(r.body.joints.len()).len() as u64) * run)
        .sum();
    let round = |x: f64| (x * 1e4).round() / 1e4;
    Ok(MujocoVersionsBench {
        robots: batch.len(),
        modules: batch.iter().map(|r| r.body.modules.len()).collect(),
        settle_time: paper.eval.settle_time,
        duration: paper.eval.duration,
        steps,
        paper_mujoco_s: round(best[0]),
        paper_mujoco4_s: round(best[1]),
        recommended_mujoco_s: round(best[2]),
        recommended_mujoco4_s: round(best[3]),
        paper_step_cost_ratio: round(best[0] / best[1]),
        recommended_step_cost_ratio: round(best[2] / best[3]),
    })
}

/// Rapier's evaluation speed relative to MuJoCo's on the same robots.
#[derive(Serialize)]
#[cfg_attr(not(feature = "rapier"), allow(dead_code))]
pub struct RapierBench {
    pub robots: usize,
    pub modules: Vec<usize>,
    /// Protocol used for both engines (shortened: the ratio does not depend on it).
    pub settle_time: f64,
    pub duration: f64,
    pub mujoco_s: f64,
    pub rapier_s: f64,
}

/// Evaluates a few robots in both engines on one thread, best of `repeats` each.
#[cfg(feature = "rapier")]
pub fn rapier_bench(repeats: u32) -> Result<RapierBench> {
    let mut p = Protocol::default();
    p.eval.settle_time = 0.5;
    p.eval.duration = 1.0;
    let batch = robots(4, None);
    let one = pool(1)?;
    let (mujoco, rapier) = (Engine::Mujoco.backend(), Engine::Rapier.backend());
    let mujoco_s = best_of(repeats, || {
        one.install(|| evaluate(&mujoco, &batch, &p));
        Ok(())
    })?;
    let rapier_s = best_of(repeats, || {
        one.install(|| evaluate(&rapier, &batch, &p));
        Ok(())
    })?;
    Ok(RapierBench {
        robots: batch.len(),
        modules: batch.iter().map(|r| r.body.modules.len()).collect(),
        settle_time: p.eval.settle_time,
        duration: p.eval.duration,
        mujoco_s,
        rapier_s,
    })
}

/// One config's cost in [`config_bench`].
#[derive(Clone, Debug, Serialize)]
pub struct ConfigCost {
    pub config: String,
    /// Process CPU time (user + system, all threads) of generation 0 (never raced).
    pub generation0_cpu_s: f64,
    /// Process CPU time of each later generation.
    pub cpu_s: Vec<f64>,
    /// Intact and failure runs simulated in each later generation.
    pub runs: Vec<u64>,
    /// Mean of `cpu_s`.
    pub mean_cpu_s: f64,
}

/// What [`config_bench`] measured.
#[derive(Clone, Debug, Serialize)]
pub struct ConfigBench {
    pub population: usize,
    pub generations: usize,
    pub seed: u64,
    pub threads: usize,
    pub configs: Vec<ConfigCost>,
    /// Mean CPU time per generation of each config ÷ that of the last one (the baseline).
    pub cost_ratios: Vec<f64>,
}

/// The process's CPU time so far (user + system, every thread), from /proc/self/stat: its
/// clock ticks are USER_HZ, 100 per second on Linux.
fn cpu_seconds() -> Result<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat")
        .context("cannot read /proc/self/stat (the CPU time of a generation needs Linux)")?;
    // Fields after the command name, which is in parentheses and may hold spaces.
    let rest = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| -> Result<f64> {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .context("unexpected /proc/self/stat")
    };
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name.
    Ok((tick(11)? + tick(12)?) / 100.0)
}

/// The CPU time per generation of several configs on the same seed and population: each
/// an experiment's run 0 in a temporary folder, advanced one generation at a time and
/// interleaved (config 1's generation g, config 2's, …, then g + 1), so that a machine's
/// load drifts over all of them alike. Ratios are to the last config.
pub fn config_bench(
    paths: &[std::path::PathBuf],
    population: usize,
    generations: usize,
    seed: u64,
) -> Result<ConfigBench> {
    use crate::experiment::Run;
    use std::sync::atomic::AtomicBool;
    let tmp = TempFolder::new()?;
    let mut runs = Vec::new();
    let mut costs = Vec::new();
    for (k, path) in paths.iter().enumerate() {
        let mut c = Config::load(path)?;
        c.experiment.population = population;
        c.experiment.seed = seed;
        c.experiment.generations = 0;
        let t = cpu_seconds()?;
        let run = Run::create(&c, 0, &tmp.0.join(format!("config_{k}")))?;
        costs.push(ConfigCost {
            config: path.display().to_string(),
            generation0_cpu_s: cpu_seconds()? - t,
            cpu_s: vec![],
            runs: vec![],
            mean_cpu_s: 0.0,
        });
        runs.push(run);
    }
    let stop = AtomicBool::new(false);
    for g in 1..=generations {
        for (run, cost) in runs.iter_mut().zip(&mut costs) {
            run.set_generations(g)?;
            let t = cpu_seconds()?;
            let mut simulated = 0;
            run.advance(&stop, |s| simulated = s.runs_simulated.unwrap_or(0))?;
            cost.cpu_s.push(cpu_seconds()? - t);
            cost.runs.push(simulated);
        }
    }
    for c in &mut costs {
        c.mean_cpu_s = c.cpu_s.iter().sum::<f64>() / c.cpu_s.len().max(1) as f64;
        c.mean_cpu_s = (c.mean_cpu_s * 1e3).round() / 1e3;
    }
    let base = costs.last().map_or(f64::NAN, |c| c.mean_cpu_s);
    Ok(ConfigBench {
        population,
        generations,
        seed,
        threads: rayon::current_num_threads(),
        cost_ratios: costs.iter().map(|c| c.mean_cpu_s / base).collect(),
        configs: costs,
    })
}

/// A folder under the system's temporary folder, removed when dropped.
struct TempFolder(std::path::PathBuf);

impl TempFolder {
    fn new() -> Result<TempFolder> {
        let dir = std::env::temp_dir().join(format!("modevo-bench-{}", std::process::id()));
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("cannot create {}", dir.display()))?;
        Ok(TempFolder(dir))
    }
}

impl Drop for TempFolder {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// One (terrain, engine) cell of [`terrain_bench`].
#[derive(Clone, Debug, Serialize)]
pub struct TerrainCost {
    /// Short name of the terrain ("flat", "slope", "rugged_0.05", …).
    pub terrain: String,
    /// The `[environment]` section it stands for, as TOML on one line.
    pub environment: String,
    pub engine: &'static str,
    /// Physics steps of one measurement (fewer than asked if the robot blew up).
    pub steps: u64,
    /// CPU time of the stepping thread per step of each measurement (µs), in the order
    /// taken (the thread's run time from /proc/thread-self/schedstat: on a loaded machine
    /// wall time also counts the time other processes had the core).
    pub us_per_step: Vec<f64>,
    /// The fastest of them (µs).
    pub best_us_per_step: f64,
    /// Wall time per step of the same measurements (µs).
    pub wall_us_per_step: Vec<f64>,
    /// `best_us_per_step` ÷ the same engine's on flat ground.
    pub ratio_to_flat: f64,
    /// False if a measurement's run became unstable.
    pub stable: bool,
}

/// What [`terrain_bench`] measured.
#[derive(Clone, Debug, Serialize)]
pub struct TerrainBench {
    pub genome: String,
    pub config: String,
    pub modules: usize,
    pub joints: usize,
    /// Simulated seconds of each measurement (after an untimed passive settle).
    pub seconds: f64,
    pub repeats: u32,
    pub costs: Vec<TerrainCost>,
}

/// The terrains `bench --terrains` compares, flat first: a 10° slope, the default rugged
/// field at its default resolution (0.05 m) and at 0.02 m, and the default staircase.
pub fn bench_terrains() -> Vec<(&'static str, modevo_model::terrain::Terrain)> {
    use modevo_model::terrain::Terrain;
    let rugged = |resolution: f64| {
        let Ok(Terrain::Rugged {
            amplitude,
            wavelength,
            size,
            seed,
            ..
        }) = toml::from_str::<Terrain>("terrain = \"rugged\"")
        else {
            unreachable!("the rugged defaults parse")
        };
        Terrain::Rugged {
            amplitude,
            wavelength,
            size,
            resolution,
            seed,
        }
    };
    let steps = toml::from_str::<Terrain>("terrain = \"steps\"").expect("the step defaults parse");
    vec![
        ("flat", Terrain::Flat),
        (
            "slope_10",
            Terrain::Slope {
                angle: 10.0,
                direction: 0.0,
            },
        ),
        ("rugged_0.05", rugged(0.05)),
        ("rugged_0.02", rugged(0.02)),
        ("steps", steps),
    ]
}

/// One timed run: the robot built on `p.ground`, settled passively (untimed), then driven
/// intact by its controllers for `seconds`; (thread CPU seconds, wall seconds, steps,
/// stable).
fn timed_run<B: Backend>(
    backend: &B,
    robot: &Robot,
    p: &Protocol,
    seconds: f64,
) -> Result<(f64, f64, u64, bool)> {
    let mut world = backend.build_on(&robot.body, &p.physics, &p.ground)?;
    let _ = settle_world(&mut world, p);
    let mut ctrl = Controller::new(&robot.genome, &robot.body, p.limits(), &p.control);
    let damage = crate::eval::Damage::none(robot.body.joints.len());
    let mut steps = 0u64;
    let cpu = thread_cpu_seconds()?;
    let t = Instant::now();
    let stable = drive(
        &mut world,
        &mut ctrl,
        &damage,
        seconds,
        p.control.rate,
        |_, _| steps += 1,
    )?;
    let wall = t.elapsed().as_secs_f64();
    Ok((thread_cpu_seconds()? - cpu, wall, steps, stable))
}

/// The calling thread's CPU time so far (s), from /proc/thread-self/schedstat (its first
/// field: nanoseconds on the CPU). Read by the running thread itself, the kernel updates it
/// at scheduler ticks (4 ms here), so a measurement needs many ticks: 1 s of simulated
/// time or more.
fn thread_cpu_seconds() -> Result<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat")
        .context("cannot read /proc/thread-self/schedstat (the CPU time per step needs Linux)")?;
    s.split_whitespace()
        .next()
        .and_then(|v| v.parse::<u64>().ok())
        .map(|ns| ns as f64 * 1e-9)
        .context("unexpected /proc/thread-self/schedstat")
}

/// The wall time per physics step of one robot on each of [`bench_terrains`], in both
/// MuJoCos and (with `rapier`) Rapier, on the calling thread, interleaved (every terrain and
/// engine once, then again `repeats` times) so that a machine's load drifts over all of
/// them alike; the best measurement of each, and its ratio to the same engine on flat
/// ground. The physics, controller and protocol times are the config's, its
/// `[environment]` replaced.
pub fn terrain_bench(
    genome: &std::path::Path,
    config: &std::path::Path,
    seconds: f64,
    repeats: u32,
    rapier: bool,
) -> Result<TerrainBench> {
    let c = Config::load(config)?;
    let g = match Genome::load_file(genome)? {
        modevo_model::genome::GenomeFile::One(g) => g,
        modevo_model::genome::GenomeFile::List(l) => l
            .into_iter()
            .next()
            .with_context(|| format!("{} holds no genome", genome.display()))?,
    };
    let robot = Robot::develop(&g, &c.develop());
    let mut cells = Vec::new();
    for (name, t) in bench_terrains() {
        let mut ci = c.clone();
        ci.environment = t;
        let env = ci
            .environment
            .ground()
            .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        let mut p = ci.protocol();
        p.ground = std::sync::Arc::new(env);
        let environment = toml::to_string(&ci.environment)
            .unwrap_or_default()
            .lines()
            .collect::<Vec<_>>()
            .join(", ");
        let engines = Engine::ALL
            .iter()
            .filter(|&&e| rapier || e.name() != "rapier");
        for &engine in engines {
            cells.push((
                TerrainCost {
                    terrain: name.to_owned(),
                    environment: environment.clone(),
                    engine: engine.name(),
                    steps: 0,
                    us_per_step: vec![],
                    best_us_per_step: f64::INFINITY,
                    wall_us_per_step: vec![],
                    ratio_to_flat: f64::NAN,
                    stable: true,
                },
                p.clone(),
            ));
        }
    }
    for _ in 0..repeats.max(1) {
        for (cost, p) in &mut cells {
            let engine: Engine = cost.engine.parse()?;
            let (cpu, wall, steps, stable) = timed_run(&engine.backend(), &robot, p, seconds)?;
            let per = |s: f64| s * 1e6 / steps.max(1) as f64;
            let us = per(cpu);
            cost.steps = steps;
            cost.stable &= stable;
            cost.us_per_step.push((us * 100.0).round() / 100.0);
            cost.wall_us_per_step
                .push((per(wall) * 100.0).round() / 100.0);
            cost.best_us_per_step = cost.best_us_per_step.min(us);
        }
    }
    let mut costs: Vec<TerrainCost> = cells.into_iter().map(|(c, _)| c).collect();
    let flat: Vec<(&'static str, f64)> = costs
        .iter()
        .filter(|c| c.terrain == "flat")
        .map(|c| (c.engine, c.best_us_per_step))
        .collect();
    for c in &mut costs {
        let base = flat
            .iter()
            .find(|(e, _)| *e == c.engine)
            .map_or(f64::NAN, |f| f.1);
        c.ratio_to_flat = (c.best_us_per_step / base * 1000.0).round() / 1000.0;
        c.best_us_per_step = (c.best_us_per_step * 100.0).round() / 100.0;
    }
    Ok(TerrainBench {
        genome: genome.display().to_string(),
        config: config.display().to_string(),
        modules: robot.body.modules.len(),
        joints: robot.body.joints.len(),
        seconds,
        repeats: repeats.max(1),
        costs,
    })
}
