//! `modevo report` (figures and tables over run folders) and `modevo replay` (one robot's
//! centre-of-mass paths); the work is done by `modevo::report` (docs/report.md).

use super::Outcome;
use anyhow::Result;
use clap::Args;
use modevo::config::Config;
use modevo::genome::Genome;
use modevo::report::{replay, write_report_with, ReportOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub(crate) struct ReportArgs {
    /// Run folders (holding run.json) or experiment folders (holding run_*/ folders).
    #[arg(required = true, value_name = "RUN_DIR")]
    dirs: Vec<PathBuf>,
    /// Report folder (default: RUN_DIR/report for one folder, ./report for several).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Also profile the fastest and the most resilient robot under every damage mode
    /// (docs/damage.md): `robots/<name>/damage.json`; takes minutes.
    #[arg(long)]
    damage: bool,
    /// Front robots given luck checks (held-out perturbations in MuJoCo, one Rapier run;
    /// `luck.csv` and the summary's "Luck checks"), the fastest first; 0 skips them.
    #[arg(long, value_name = "N", default_value_t = 8)]
    luck_checks: usize,
}

#[derive(Args, Debug)]
pub(crate) struct ReplayArgs {
    /// Genome file (JSON), or a folder holding genome.json (e.g. RUN/robots/front_00).
    genome: PathBuf,
    /// Show only the damaged runs involving joint J (default: every run of the config's
    /// failure set; the paper's is each single joint, passive).
    #[arg(long, value_name = "J")]
    fail: Option<usize>,
    /// Output folder for trajectories.csv, replay.json and paths.png/.svg.
    #[arg(long, default_value = "replay")]
    out: PathBuf,
    /// Config for development, physics, controller and evaluation (default: the
    /// config.toml beside the genome or in its run folder, else the paper's).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Worker threads (0 = one per core; at most 16 per core, at least 64).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

pub(crate) fn report(a: ReportArgs) -> Result<Outcome> {
    let out = match (&a.out, a.dirs.as_slice()) {
        (Some(o), _) => o.clone(),
        (None, [one]) => one.join("report"),
        (None, _) => PathBuf::from("report"),
    };
    let options = ReportOptions {
        damage: a.damage,
        luck_checks: a.luck_checks,
    };
    let r = write_report_with(&a.dirs, &out, &options)?;
    let mut o = std::io::stdout().lock();
    writeln!(o, "report of {} run(s) in {}:", r.runs.len(), out.display())?;
    for f in &r.files {
        let shown = f.strip_prefix(&out).unwrap_or(f);
        writeln!(o, "  {}", shown.display())?;
    }
    writeln!(o, "{}", modevo::report::summary::paper_reading(&r.pooled))?;
    if !r.luck.is_empty() {
        let flagged = r.luck.iter().filter(|c| !c.flags.is_empty()).count();
        writeln!(
            o,
            "luck checks: {flagged} of {} front robots flagged (summary.md, \"Luck checks\")",
            r.luck.len()
        )?;
    }
    Ok(Outcome::Ok)
}

/// The config to replay with: `--config`, else a `config.toml` beside the genome (as
/// `modevo report` leaves it) or two folders up (a run's `robots/front_NN/`).
fn replay_config(a: &ReplayArgs, genome_path: &Path) -> Result<(Config, String)> {
    config_near(a.config.as_deref(), genome_path)
}

/// `config` if given, else a `config.toml` beside the genome or two folders up, else the
/// paper's defaults; with where it came from.
pub(crate) fn config_near(config: Option<&Path>, genome_path: &Path) -> Result<(Config, String)> {
    if let Some(p) = config {
        return Ok((Config::load(p)?, p.display().to_string()));
    }
    let dir = genome_path.parent().unwrap_or(Path::new("."));
    let candidates = [
        dir.join("config.toml"),
        dir.join("..").join("..").join("config.toml"),
    ];
    for c in candidates {
        if c.is_file() {
            let shown = c.display().to_string();
            return Ok((
                Config::load(&c)?,
                format!("{shown} (found near the genome)"),
            ));
        }
    }
    Ok((Config::default(), "the paper's defaults".into()))
}

pub(crate) fn replay_cmd(a: ReplayArgs) -> Result<Outcome> {
    let genome_path = if a.genome.is_dir() {
        a.genome.join("genome.json")
    } else {
        a.genome.clone()
    };
    let genome = Genome::load(&genome_path)?;
    let (config, from) = replay_config(&a, &genome_path)?;
    let pool = super::run::pool(a.threads)?;
    let r = pool.install(|| replay(&genome, &config, a.fail, &a.out))?;
    let e = &r.evaluation;
    let mut o = std::io::stdout().lock();
    writeln!(o, "config: {from}")?;
    writeln!(o, "robot: {} modules, {} joints", r.modules, r.joints)?;
    if !e.stable {
        writeln!(
            o,
            "UNSTABLE: {}",
            e.note.as_deref().unwrap_or("simulation blew up")
        )?;
    }
    writeln!(o, "dis = {:.4} m, rem = {:.4} m", e.dis, e.rem)?;
    if let Some(n) = &r.note {
        writeln!(o, "note: {n}")?;
    }
    for (f, outcome) in &r.shown {
        let joints: Vec<String> = f.joints.iter().map(|j| j.to_string()).collect();
        let what = format!("{} {}", f.mode.name(), joints.join("+"));
        match outcome {
            Some(x) => writeln!(
                o,
                "{what:>14}: progress {:>8.4} m, distance to target {:.4} m",
                x.progress, x.rem
            )?,
            None => writeln!(o, "{what:>14}: (no outcome: the robot is unstable)")?,
        }
    }
    for f in &r.files {
        writeln!(o, "wrote {}", f.display())?;
    }
    Ok(if e.stable {
        Outcome::Ok
    } else {
        Outcome::Problem
    })
}
