//! Robot-level commands: `random`, `export`, `eval`.

use super::Outcome;
use anyhow::{bail, Context, Result};
use clap::Args;
use modevo::config::Config;
use modevo::eval::json::{evaluation_json, spread, Placeholders, Size};
use modevo::eval::{evaluate_with_runs, joints_label, Robot};
use modevo::export::export_robot_with_protocol;
use modevo::genome::Genome;
use modevo::mjcf;
use modevo::phenotype::develop;
use modevo::sim::Engine;
use rand::SeedableRng;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Args, Debug)]
pub(crate) struct ConfigArg {
    /// Config file for physics, controller and evaluation settings (default: the paper's).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Physics engine, overriding the config's `[physics] engine`: `mujoco` (MuJoCo 2.2),
    /// `mujoco-4` (the current MuJoCo) or `rapier`.
    #[arg(long, value_parser = super::flags::engine)]
    engine: Option<Engine>,
}

impl ConfigArg {
    pub(crate) fn load(&self) -> Result<Config> {
        let mut config = match &self.config {
            Some(p) => Config::load(p)?,
            None => Config::default(),
        };
        if let Some(e) = self.engine {
            config.physics.engine = e.name().to_owned();
        }
        Ok(config)
    }

    /// The config file's name for messages ("the default config" without one).
    pub(crate) fn label(&self) -> String {
        self.config
            .as_ref()
            .map_or("the default config".into(), |p| p.display().to_string())
    }
}

#[derive(Args, Debug)]
pub(crate) struct RandomArgs {
    /// Seed of the random genomes.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder: genome_NNN.json and robot_NNN.xml.
    #[arg(long)]
    out: PathBuf,
    /// Number of genomes, at most 100000.
    #[arg(long, default_value_t = 1)]
    count: usize,
    #[command(flatten)]
    config: ConfigArg,
}

#[derive(Args, Debug)]
pub(crate) struct ExportArgs {
    /// Genome file (JSON).
    genome: PathBuf,
    /// Output folder for robot.xml, controller.json and genome.json.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    config: ConfigArg,
}

#[derive(Args, Debug)]
pub(crate) struct EvalArgs {
    /// Genome file (JSON).
    genome: PathBuf,
    #[command(flatten)]
    config: ConfigArg,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Also write the centre-of-mass path of every run (CSV: run, joint, t, x, y, z).
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Sensitivity: evaluate K times, the nominal protocol and K − 1 replicates with
    /// seeded joint-speed perturbations (`evaluation.replicate_joint_speed`), and print the
    /// spread of dis, rem and the worst failure progress (overrides
    /// `evaluation.replicates`; dis and rem become the configured aggregate).
    #[arg(long)]
    replicates: Option<usize>,
}

pub(crate) fn load_genome(path: &Path) -> Result<Genome> {
    Ok(Genome::load(path)?)
}

pub(crate) fn random(a: RandomArgs) -> Result<Outcome> {
    let config = a.config.load()?;
    if a.count > MAX_RANDOM_COUNT {
        bail!(
            "--count must be at most {MAX_RANDOM_COUNT}, got {}",
            a.count
        );
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(a.seed);
    let dev = config.develop();
    let mut out = std::io::stdout().lock();
    for k in 0..a.count {
        let g = Genome::random(&mut rng, &config.genome);
        let body = develop(&g, &dev);
        let gp = a.out.join(format!("genome_{k:03}.json"));
        g.save(&gp)?;
        let xml = mjcf::to_mjcf(&body, &config.physics, &format!("random_{}_{k:03}", a.seed))?;
        let xp = a.out.join(format!("robot_{k:03}.xml"));
        std::fs::write(&xp, xml).with_context(|| format!("cannot write {}", xp.display()))?;
        writeln!(
            out,
            "{}: {} modules, {} joints, {} pruned (overlap), {} pruned (max modules)",
            gp.display(),
            body.modules.len(),
            body.joints.len(),
            body.pruned_overlap,
            body.pruned_max_modules
        )?;
    }
    Ok(Outcome::Ok)
}

pub(crate) fn export(a: ExportArgs) -> Result<Outcome> {
    let config = a.config.load()?;
    let g = load_genome(&a.genome)?;
    let name = a
        .genome
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "robot".into());
    let body = export_robot_with_protocol(&g, &config.develop(), &config.protocol(), &a.out, &name)
        .with_context(|| format!("cannot write into {}", a.out.display()))?;
    println!(
        "wrote {}/robot.xml, controller.json, genome.json ({} modules, {} joints)",
        a.out.display(),
        body.modules.len(),
        body.joints.len()
    );
    Ok(Outcome::Ok)
}

/// Largest `random --count`: a hundred thousand genomes and robots (two files each).
const MAX_RANDOM_COUNT: usize = 100_000;

pub(crate) fn eval(a: EvalArgs) -> Result<Outcome> {
    let mut config = a.config.load()?;
    if let Some(k) = a.replicates {
        if k == 0 || k > modevo::config::MAX_REPLICATES {
            bail!(
                "--replicates must be between 1 and {}, got {k}",
                modevo::config::MAX_REPLICATES
            );
        }
        config.evaluation.replicates = k;
    }
    let genome = load_genome(&a.genome)?;
    let body = develop(&genome, &config.develop());
    let robot = Robot { genome, body };
    let pool = super::run::pool(a.threads)?;
    let t = Instant::now();
    let (robots, p, record) = (
        std::slice::from_ref(&robot),
        config.protocol(),
        a.trajectory.is_some(),
    );
    let backend = p.engine.backend();
    if let Some(why) = p.unsupported_by(&backend) {
        bail!("{}: {why}", a.config.label());
    }
    let results = pool.install(|| evaluate_with_runs(&backend, robots, &p, record));
    let (e, trajectories) = results
        .into_iter()
        .next()
        .expect("one robot in, one result out");
    let wall = t.elapsed().as_secs_f64();
    if let Some(path) = &a.trajectory {
        // Every row is labelled by the run it belongs to (the nominal replicate's runs, in
        // the protocol's order), also for an invalid robot, whose evaluation has no
        // `failures` to name them by.
        let mut csv = String::from("run,joint,t,x,y,z\n");
        for (kind, traj) in &trajectories {
            let (run, joint) = kind.label();
            for s in traj {
                csv.push_str(&format!(
                    "{run},{joint},{},{},{},{}\n",
                    s[0], s[1], s[2], s[3]
                ));
            }
        }
        std::fs::write(path, csv).with_context(|| format!("cannot write {}", path.display()))?;
    }
    // Relative spread of dis, rem and worst progress over the replicates, if any.
    let spreads = (!e.replicates.is_empty()).then(|| {
        let col = |f: fn(&modevo::eval::Replicate) -> f64| -> Vec<f64> {
            e.replicates.iter().map(f).collect()
        };
        [
            spread(&col(|r| r.dis)),
            spread(&col(|r| r.rem)),
            spread(&col(|r| r.worst_progress)),
        ]
    });
    let mut out = std::io::stdout().lock();
    if a.json {
        let size = Size {
            modules: robot.body.modules.len(),
            joints: robot.body.joints.len(),
        };
        let v = evaluation_json(
            &e,
            &config.evaluation,
            p.engine.name(),
            size,
            wall,
            Placeholders::Kept,
        );
        writeln!(out, "{v}")?;
    } else {
        writeln!(
            out,
            "robot: {} modules, {} joints ({})",
            robot.body.modules.len(),
            robot.body.joints.len(),
            p.engine.name()
        )?;
        if !e.stable {
            writeln!(
                out,
                "UNSTABLE: {}",
                e.note.as_deref().unwrap_or("simulation blew up")
            )?;
        }
        writeln!(
            out,
            "dis = {:.4} m (intact, from ({:.4}, {:.4}) to ({:.4}, {:.4}))",
            e.dis, e.start[0], e.start[1], e.intact_final[0], e.intact_final[1]
        )?;
        writeln!(
            out,
            "rem = {:.4} m (worst failure{})",
            e.rem,
            if e.dis < config.evaluation.penalty_below {
                ", ×1.5 penalty: dis < 0.20 m"
            } else {
                ""
            }
        )?;
        if !e.failures.is_empty() {
            writeln!(out, "joint  final x    final y    rem       progress")?;
            for f in &e.failures {
                let joints = if f.joints.is_empty() {
                    f.joint.to_string()
                } else {
                    joints_label(&f.joints)
                };
                writeln!(
                    out,
                    "{:>5}  {:>9.4}  {:>9.4}  {:>8.4}  {:>8.4}",
                    joints, f.final_xy[0], f.final_xy[1], f.rem, f.progress
                )?;
            }
        }
        if !e.replicates.is_empty() {
            writeln!(
                out,
                "replicates ({}; 0 = nominal, others start with joint speeds ±{} rad/s):",
                e.replicates.len(),
                config.evaluation.replicate_joint_speed
            )?;
            writeln!(out, "    k  dis       rem       worst progress")?;
            for (k, r) in e.replicates.iter().enumerate() {
                writeln!(
                    out,
                    "{k:>5}  {:>8.4}  {:>8.4}  {:>8.4}{}",
                    r.dis,
                    r.rem,
                    r.worst_progress,
                    if r.stable { "" } else { "  (unstable)" }
                )?;
            }
            let [d, r, w] = spreads.unwrap_or_default();
            writeln!(
                out,
                "spread (max − min) / median: dis {:.1} %, rem {:.1} %, worst progress {:.1} %",
                100.0 * d,
                100.0 * r,
                100.0 * w
            )?;
            writeln!(
                out,
                "dis and rem above: the {} over the replicates",
                match config.evaluation.aggregate {
                    modevo::eval::Aggregate::Median => "median",
                    modevo::eval::Aggregate::Worst => "worst",
                }
            )?;
        }
        writeln!(out, "wall time: {wall:.2} s")?;
    }
    if !e.stable {
        return Ok(Outcome::Problem);
    }
    if e.dis.is_nan() {
        bail!("evaluation produced NaN");
    }
    Ok(Outcome::Ok)
}
