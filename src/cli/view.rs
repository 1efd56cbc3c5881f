//! `modevo view`: one robot's runs, intact and under each failure of its config, recorded
//! from modevo's evaluation and played back in 3D in a self-contained HTML page
//! (docs/report.md, "modevo view").

use super::Outcome;
use anyhow::{bail, Context, Result};
use clap::Args;
use modevo::eval::Robot;
use modevo::genome::Genome;
use modevo::report::view::{self, escape, Page, PageRobot};
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub(crate) struct ViewArgs {
    /// Genome file (JSON), or a folder holding genome.json (written by `modevo export`, a
    /// run's robots/front_NN/, a report's robots/fastest/).
    robot: PathBuf,
    /// Config for development, physics, controller and evaluation (default: the
    /// config.toml beside the genome or in its run folder, else the paper's).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Physics engine the runs are recorded in, overriding the config's `[physics] engine`:
    /// `mujoco` (MuJoCo 2.2), `mujoco-4` (the current MuJoCo) or `rapier`.
    #[arg(long, value_parser = super::flags::engine)]
    engine: Option<modevo::sim::Engine>,
    /// The HTML page to write.
    #[arg(long, default_value = "robot.html")]
    out: PathBuf,
    /// Samples per second of simulated time (1 to 100; poses are sampled every
    /// round(control rate / HZ) control periods).
    #[arg(long, default_value_t = view::PLAYBACK_HZ)]
    hz: f64,
}

/// The genome file `input` names: itself, or `genome.json` inside a folder.
fn genome_path(input: &Path) -> Result<PathBuf> {
    if !input.exists() {
        bail!("{} does not exist", input.display());
    }
    if input.is_dir() {
        let g = input.join("genome.json");
        if !g.is_file() {
            bail!(
                "{} is not a robot folder: it holds no genome.json (give a genome file or a folder `modevo export` wrote)",
                input.display()
            );
        }
        return Ok(g);
    }
    Ok(input.to_owned())
}

pub(crate) fn run(a: ViewArgs) -> Result<Outcome> {
    if !(a.hz.is_finite() && (1.0..=100.0).contains(&a.hz)) {
        bail!("--hz must be between 1 and 100, got {}", a.hz);
    }
    let path = genome_path(&a.robot)?;
    let genome = Genome::load(&path)?;
    let (mut config, from) = super::report::config_near(a.config.as_deref(), &path)?;
    if let Some(e) = a.engine {
        config.physics.engine = e.name().to_owned();
    }
    let robot = Robot::develop(&genome, &config.develop());
    if robot.body.joints.is_empty() {
        bail!(
            "{}: the robot has no joint (one module): there is no run to play",
            path.display()
        );
    }
    let playback = view::record(&robot, &config.protocol(), a.hz)
        .with_context(|| format!("{}", path.display()))?;
    let intact = &playback.runs[0];
    let worst = playback.runs[1..]
        .iter()
        .filter_map(|r| r.progress)
        .reduce(f64::min)
        .unwrap_or(intact.dis)
        .min(intact.dis);
    let rem = playback.runs[1..]
        .iter()
        .filter_map(|r| r.rem)
        .reduce(f64::max)
        .unwrap_or(f64::NAN);
    let name = path
        .parent()
        .filter(|_| path.file_name().is_some_and(|n| n == "genome.json"))
        .and_then(|d| d.file_name())
        .or(path.file_stem())
        .map_or("robot".into(), |s| s.to_string_lossy().into_owned());
    let (modules, runs, stable) = (
        robot.body.modules.len(),
        playback.runs.len(),
        playback.runs.iter().all(|r| r.stable),
    );
    let body_html = format!(
        "<section><h2>Robot</h2><p>{} ({} modules, {} joints), config: {}. dis {:.4} m; worst distance to the target over the failures {:.4} m (before any penalty); worst progress {:.4} m.</p></section>\n",
        escape(&path.display().to_string()),
        modules,
        robot.body.joints.len(),
        escape(&from),
        intact.dis,
        rem,
        worst
    );
    let page = Page {
        title: format!("modevo view: {name}"),
        subtitle: format!(
            "{runs} runs (intact and each failure of the config) recorded from modevo's evaluation ({}) at {:.0} Hz",
            config.engine(),
            playback.hz
        ),
        body_html,
        front: vec![],
        robots: vec![PageRobot {
            name: name.clone(),
            run: None,
            index: None,
            dis: intact.dis,
            rem,
            worst_progress: worst,
            playback,
        }],
    };
    let html = view::page_html(&page);
    std::fs::write(&a.out, &html).with_context(|| format!("cannot write {}", a.out.display()))?;
    println!("config: {from}");
    println!(
        "wrote {} ({} runs of a {modules}-module robot, {:.1} MB)",
        a.out.display(),
        runs,
        html.len() as f64 / 1e6
    );
    Ok(if stable {
        Outcome::Ok
    } else {
        Outcome::Problem
    })
}
