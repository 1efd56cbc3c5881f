//! `modevo sim FILE.xml --seconds S`: load, step, report speed and stability.

use super::Outcome;
use crate::mujoco::{Data, Model};
use anyhow::{bail, Context, Result};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

#[derive(Args, Debug)]
pub(crate) struct SimArgs {
    /// MJCF model file.
    file: PathBuf,
    /// Simulated time to run (s).
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Physics timestep override (s); default: the model's.
    #[arg(long)]
    timestep: Option<f64>,
}

pub(crate) fn run(a: SimArgs) -> Result<Outcome> {
    if !(a.seconds.is_finite() && a.seconds > 0.0) {
        bail!("--seconds must be a positive number, got {}", a.seconds);
    }
    let mut model = Model::from_xml_file(&a.file)?;
    if let Some(dt) = a.timestep {
        if !(dt.is_finite() && dt > 0.0) {
            bail!("--timestep must be a positive number, got {dt}");
        }
        model.set_timestep(dt);
    }
    let steps = (a.seconds / model.timestep()).round().max(1.0) as u64;
    let model = Arc::new(model);
    let mut data = Data::new(model.clone())?;
    let mut contacts = 0u64;
    let start = Instant::now();
    for _ in 0..steps {
        data.step()
            .with_context(|| format!("simulating {}", a.file.display()))?;
        contacts += data.contact_count() as u64;
    }
    let wall = start.elapsed().as_secs_f64();
    let inst = data.instability();
    let com = data.subtree_com(0);
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{}: {} bodies, {} joints, {} actuators, {} sensors",
        a.file.display(),
        model.nbody(),
        model.njnt(),
        model.nu(),
        model.nsensor()
    )?;
    writeln!(
        out,
        "stepped {steps} steps ({:.3} s simulated, dt {} s) in {:.3} s wall: {:.0} steps/s, {:.1} contacts/step",
        steps as f64 * model.timestep(),
        model.timestep(),
        wall,
        steps as f64 / wall,
        contacts as f64 / steps as f64
    )?;
    writeln!(
        out,
        "centre of mass at end: ({:.4}, {:.4}, {:.4}) m",
        com[0], com[1], com[2]
    )?;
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
}
