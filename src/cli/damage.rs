//! `modevo damage GENOME.json`: the resilience profile of one robot under every kind of
//! damage.

use super::Outcome;
use anyhow::{bail, Context, Result};
use clap::Args;
use modevo::eval::damage::{profile, Profile};
use modevo::eval::{evaluate, FailureMode, Robot};
use modevo::genome::Genome;
use modevo::phenotype::develop;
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
    #[command(flatten)]
    config: super::robot::ConfigArg,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Worker threads (0 = one per core; at most 16 per core, at least 64).
    #[arg(long, default_value_t = 0)]
    threads: usize,
}

pub(crate) fn run(a: DamageArgs) -> Result<Outcome> {
    let mut config = a.config.load()?;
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
    let pool = super::run::pool(a.threads)?;
    let robot = Robot { genome, body };
    let protocol = config.protocol().for_damage();
    let e = pool
        .install(|| {
            evaluate(
                &protocol.engine.backend(),
                std::slice::from_ref(&robot),
                &protocol,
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
