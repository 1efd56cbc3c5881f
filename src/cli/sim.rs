//! `modevo sim FILE.xml --seconds S [--engine mujoco-4]`: load, step, report speed and
//! stability, in either MuJoCo version. Ctrl-C stops the stepping and reports what was
//! stepped so far.

use super::flags;
use super::Outcome;
use anyhow::{bail, Context, Result};
use clap::Args;
use modevo::base::num;
use modevo::physics::{MAX_TIMESTEP, MIN_TIMESTEP};
use std::io::Write;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;

#[derive(Args, Debug)]
pub(crate) struct SimArgs {
    /// MJCF model file.
    file: PathBuf,
    /// Simulated time to run (s), at most 3600 (as `render --time`).
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Physics timestep override (s), from 1e-5 (10 µs, 25× finer than modevo's finest
    /// studies) to 0.05 (as physics.timestep); default: the model's.
    #[arg(long)]
    timestep: Option<f64>,
    /// The MuJoCo version: `mujoco` (MuJoCo 2.2, the default) or `mujoco-4` (the current
    /// MuJoCo). Rapier does not load MJCF.
    #[arg(long, value_parser = super::flags::engine, default_value = "mujoco")]
    engine: modevo::sim::Engine,
}

/// Longest `--seconds` (s): an hour of simulated time, `render --time`'s bound; at the
/// finest step allowed that is already 3.6·10⁸ steps (Ctrl-C stops early).
const MAX_SECONDS: f64 = 3600.0;

/// Loads, steps and reports `$a.file` in the MuJoCo binding `modevo::$m` (both have the
/// same API).
macro_rules! simulate {
    ($m:ident, $a:ident) => {{
        use modevo::$m::{Data, Model};
        let a = &$a;
        let mut model = Model::from_xml_file(&a.file)?;
        if let Some(dt) = a.timestep {
            model.set_timestep(dt);
        }
        if model.timestep() < MIN_TIMESTEP {
            bail!(
                "{}: the model's timestep {} s is below modevo's limit of {} s",
                a.file.display(),
                num(model.timestep()),
                num(MIN_TIMESTEP)
            );
        }
        let planned = (a.seconds / model.timestep()).round().max(1.0) as u64;
        let model = Arc::new(model);
        let mut data = Data::new(model.clone())?;
        let mut contacts = 0u64;
        let stop = super::run::stop_flag();
        let start = Instant::now();
        let mut steps = 0u64;
        while steps < planned {
            // Checking the flag costs nothing next to a step; every 1024 steps is plenty.
            if steps.is_multiple_of(1024) && stop.load(Ordering::Relaxed) {
                break;
            }
            data.step()
                .with_context(|| format!("simulating {}", a.file.display()))?;
            contacts += data.contact_count() as u64;
            steps += 1;
        }
        let wall = start.elapsed().as_secs_f64();
        let inst = data.instability();
        let com = data.subtree_com(0);
        let mut out = std::io::stdout().lock();
        writeln!(
            out,
            "{}: {} bodies, {} joints, {} actuators, {} sensors (MuJoCo {})",
            a.file.display(),
            model.nbody(),
            model.njnt(),
            model.nu(),
            model.nsensor(),
            a.engine.version().unwrap_or_else(|e| e.to_string())
        )?;
        writeln!(
            out,
            "stepped {steps} steps ({:.3} s simulated, dt {} s) in {:.3} s wall: {:.0} steps/s, {:.1} contacts/step",
            steps as f64 * model.timestep(),
            model.timestep(),
            wall,
            steps as f64 / wall,
            contacts as f64 / steps.max(1) as f64
        )?;
        if steps < planned {
            writeln!(
                out,
                "interrupted after {steps} of {planned} steps ({:.3} s simulated)",
                data.time()
            )?;
        }
        writeln!(
            out,
            "centre of mass at end: ({:.4}, {:.4}, {:.4}) m",
            com[0], com[1], com[2]
        )?;
        if steps < planned {
            return Ok(Outcome::Problem);
        }
        if inst.any() {
            let text = Data::take_warning_text().unwrap_or_default();
            writeln!(
                out,
                "UNSTABLE: {inst}{}",
                if text.is_empty() {
                    String::new()
                } else {
                    format!(" ({text})")
                }
            )?;
            Ok(Outcome::Problem)
        } else {
            writeln!(out, "warnings: none")?;
            Ok(Outcome::Ok)
        }
    }};
}

pub(crate) fn run(a: SimArgs) -> Result<Outcome> {
    flags::positive("--seconds", a.seconds, "seconds")?;
    flags::at_most(
        "--seconds",
        a.seconds,
        MAX_SECONDS,
        "s",
        " of simulated time",
    )?;
    if let Some(dt) = a.timestep {
        flags::positive("--timestep", dt, "seconds")?;
        if dt < MIN_TIMESTEP {
            bail!(
                "--timestep must be at least {} s, got {}: a simulated second would take more than 100000 steps",
                num(MIN_TIMESTEP),
                num(dt)
            );
        }
        flags::at_most(
            "--timestep",
            dt,
            MAX_TIMESTEP,
            "s",
            " (physics.timestep's bound: 25× the paper's 2 ms)",
        )?;
    }
    match a.engine {
        modevo::sim::Engine::Mujoco => simulate!(mujoco, a),
        modevo::sim::Engine::Mujoco4 => simulate!(mujoco4, a),
        other => bail!("--engine {other}: `sim` runs an MJCF file in MuJoCo (`mujoco` or `mujoco-4`); Rapier does not load MJCF"),
    }
}
