//! `modevo damage GENOME.json`: the resilience profile of one robot under every kind of
//! damage.

use super::Outcome;
use crate::config::Config;
use crate::eval::{evaluate, Evaluation, FailureMode, Robot};
use crate::genome::Genome;
use crate::phenotype::develop;
use crate::sim::mujoco::MujocoBackend;
use anyhow::{bail, Context, Result};
use clap::Args;
use serde::Serialize;
use std::io::Write;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub(crate) struct DamageArgs {
    /// Genome file (JSON).
    genome: PathBuf,
    /// Damage modes, comma-separated: passive, locked, weak, limb_loss, sensor_loss, and
    /// `pairs` (also every pair of joints per mode). Default: all five, no pairs.
    #[arg(long, value_delimiter = ',')]
    modes: Option<Vec<String>>,
    /// Config for physics, controller and evaluation settings (default: the paper's).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Worker threads (0 = one per core).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

/// One damaged run, seen from the intact one.
#[derive(Serialize, Clone, Debug)]
pub(crate) struct ProfileRow {
    pub mode: FailureMode,
    pub joints: Vec<usize>,
    pub rem: f64,
    pub progress: f64,
    /// Angle between the intact heading and the damaged displacement (degrees).
    pub heading_change_deg: f64,
}

/// Per-mode summary.
#[derive(Serialize, Clone, Debug)]
pub(crate) struct ModeSummary {
    pub mode: FailureMode,
    pub runs: usize,
    pub worst_rem: f64,
    pub median_rem: f64,
    /// Fraction of damaged runs that still progress forward at ≥ 50% of the intact distance.
    pub keeps_half: f64,
}

#[derive(Serialize)]
struct Profile {
    dis: f64,
    stable: bool,
    rows: Vec<ProfileRow>,
    summary: Vec<ModeSummary>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// The profile of an evaluation under several modes.
pub(crate) fn profile(
    e: &Evaluation,
    modes: &[FailureMode],
) -> (Vec<ProfileRow>, Vec<ModeSummary>) {
    let rows: Vec<ProfileRow> = e
        .failures
        .iter()
        .map(|f| {
            let dx = [f.final_xy[0] - e.start[0], f.final_xy[1] - e.start[1]];
            let len = (dx[0] * dx[0] + dx[1] * dx[1]).sqrt();
            let cos = if len > 1e-9 {
                (dx[0] * e.direction[0] + dx[1] * e.direction[1]) / len
            } else {
                0.0
            };
            ProfileRow {
                mode: f.mode,
                joints: f.joints.clone(),
                rem: f.rem,
                progress: f.progress,
                heading_change_deg: cos.clamp(-1.0, 1.0).acos().to_degrees(),
            }
        })
        .collect();
    let summary = modes
        .iter()
        .map(|&m| {
            let r: Vec<&ProfileRow> = rows.iter().filter(|r| r.mode == m).collect();
            ModeSummary {
                mode: m,
                runs: r.len(),
                worst_rem: r.iter().map(|r| r.rem).fold(f64::NAN, f64::max),
                median_rem: median(r.iter().map(|r| r.rem).collect()),
                keeps_half: if r.is_empty() {
                    f64::NAN
                } else {
                    r.iter()
                        .filter(|r| e.dis > 0.0 && r.progress >= 0.5 * e.dis)
                        .count() as f64
                        / r.len() as f64
                },
            }
        })
        .collect();
    (rows, summary)
}

pub(crate) fn run(a: DamageArgs) -> Result<Outcome> {
    let mut config = match &a.config {
        Some(p) => Config::load(p)?,
        None => Config::default(),
    };
    let mut modes = FailureMode::ALL.to_vec();
    let mut pairs = false;
    if let Some(list) = &a.modes {
        modes.clear();
        for m in list {
            match m.trim() {
                "pairs" => pairs = true,
                s => modes.push(FailureMode::parse(s).with_context(|| {
                    format!("--modes: unknown mode {s:?} (passive, locked, weak, limb_loss, sensor_loss, pairs)")
                })?),
            }
        }
        if modes.is_empty() {
            modes.push(FailureMode::Passive);
        }
    }
    config.evaluation.failure_modes = modes.clone();
    config.evaluation.pairs = pairs;
    let genome = Genome::load(&a.genome)?;
    let body = develop(&genome, &config.develop());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()
        .context("cannot start worker threads")?;
    let robot = Robot { genome, body };
    let e = pool
        .install(|| {
            evaluate(
                &MujocoBackend,
                std::slice::from_ref(&robot),
                &config.protocol(),
            )
        })
        .remove(0);
    if !e.stable {
        bail!(
            "{}: the simulation is unstable ({})",
            a.genome.display(),
            e.note.unwrap_or_default()
        );
    }
    let (rows, summary) = profile(&e, &modes);
    let mut out = std::io::stdout().lock();
    if a.json {
        writeln!(
            out,
            "{}",
            serde_json::to_string(&Profile {
                dis: e.dis,
                stable: e.stable,
                rows,
                summary
            })?
        )?;
        return Ok(Outcome::Ok);
    }
    writeln!(
        out,
        "{}: {} modules, {} joints; intact dis {:.4} m",
        a.genome.display(),
        robot.body.modules.len(),
        robot.body.joints.len(),
        e.dis
    )?;
    writeln!(
        out,
        "{:<12} {:>7} {:>9} {:>9} {:>9}",
        "mode", "joints", "rem (m)", "prog (m)", "turn (°)"
    )?;
    for r in &rows {
        let j: Vec<String> = r.joints.iter().map(|j| j.to_string()).collect();
        writeln!(
            out,
            "{:<12} {:>7} {:>9.4} {:>9.4} {:>9.1}",
            r.mode.name(),
            j.join("+"),
            r.rem,
            r.progress,
            r.heading_change_deg
        )?;
    }
    writeln!(
        out,
        "\n{:<12} {:>5} {:>10} {:>11} {:>15}",
        "mode", "runs", "worst rem", "median rem", "≥50% progress"
    )?;
    for s in &summary {
        writeln!(
            out,
            "{:<12} {:>5} {:>10.4} {:>11.4} {:>14.0}%",
            s.mode.name(),
            s.runs,
            s.worst_rem,
            s.median_rem,
            100.0 * s.keeps_half
        )?;
    }
    Ok(Outcome::Ok)
}
