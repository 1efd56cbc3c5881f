//! `modevo crossval`: re-evaluates a final front (or any genomes) in two engines — the
//! config's and Rapier by default — and compares them over distinct robots
//! (crates/evolve/src/crossval, docs/notes/crossval.md).

use super::Outcome;
use anyhow::{bail, Context, Result};
use clap::Args;
use modevo::config::Config;
use modevo::crossval::{self, plot};
use modevo::eval::Robot;
use modevo::genome::{Genome, GenomeFile};
use modevo::phenotype::develop;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub(crate) struct CrossvalArgs {
    /// A run folder (its final_front.json and config.toml), a folder of runs, a
    /// final_front.json, or genome files.
    #[arg(required = true, value_name = "RUN_DIR | FILE")]
    inputs: Vec<PathBuf>,
    /// Output folder (default: RUN_DIR/crossval, or ./crossval for files).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Config for physics, controller and evaluation (default: the run folder's
    /// config.toml, else the paper's).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The two engines, reference first: `REFERENCE,OTHER` (e.g. `mujoco-4,rapier`,
    /// `mujoco-4,mujoco`). Default: the config's `[physics] engine` against Rapier (against
    /// `mujoco` when the config's engine is Rapier).
    #[arg(long, value_name = "REFERENCE,OTHER", value_parser = engines)]
    engines: Option<crossval::Engines>,
    /// Worker threads (0 = one per core; at most 16 per core, at least 64).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
}

/// `REFERENCE,OTHER`: two different engines.
fn engines(s: &str) -> std::result::Result<crossval::Engines, String> {
    let Some((a, b)) = s.split_once(',') else {
        return Err(format!(
            "expected two engines separated by a comma (e.g. mujoco-4,rapier), not {s:?}"
        ));
    };
    let parse = |n: &str| super::flags::engine(n.trim()).map_err(|e| e.to_string());
    let (reference, other) = (parse(a)?, parse(b)?);
    if reference == other {
        return Err(format!("the two engines are the same ({reference})"));
    }
    Ok(crossval::Engines { reference, other })
}

/// Robots to compare, with labels, and the run folder config if one was found.
struct Inputs {
    genomes: Vec<(String, Genome)>,
    config: Option<PathBuf>,
}

/// Genomes of a JSON file (`Genome::load_file`), labelled `prefix` + index for a list
/// or `prefix` + file stem for one genome.
fn genomes_in_file(path: &Path, prefix: &str) -> Result<Vec<(String, Genome)>> {
    Ok(match Genome::load_file(path)? {
        GenomeFile::List(list) => list
            .into_iter()
            .enumerate()
            .map(|(k, g)| (format!("{prefix}{k:02}"), g))
            .collect(),
        GenomeFile::One(g) => {
            let stem = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            vec![(format!("{prefix}{stem}"), g)]
        }
    })
}

fn collect(inputs: &[PathBuf]) -> Result<Inputs> {
    let mut genomes = Vec::new();
    let mut config = None;
    for p in inputs {
        if p.is_dir() {
            for dir in super::run::run_folders(p)? {
                let front = dir.join("final_front.json");
                if !front.exists() {
                    bail!(
                        "{} has no final_front.json: the run has not finished (modevo resume)",
                        dir.display()
                    );
                }
                let name = dir
                    .file_name()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                genomes.extend(genomes_in_file(&front, &format!("{name}/front_"))?);
                let c = dir.join("config.toml");
                if config.is_none() && c.exists() {
                    config = Some(c);
                }
            }
        } else {
            genomes.extend(genomes_in_file(p, "")?);
        }
    }
    if genomes.is_empty() {
        bail!("no robot to compare: the inputs hold no genome");
    }
    Ok(Inputs { genomes, config })
}

pub(crate) fn run(a: CrossvalArgs) -> Result<Outcome> {
    let inputs = collect(&a.inputs)?;
    let config_path = a.config.as_ref().or(inputs.config.as_ref());
    let config = match config_path {
        Some(p) => Config::load(p)?,
        None => Config::default(),
    };
    // A damage-blind run's robots are compared under the damage they never saw.
    let protocol = config.protocol().for_damage();
    let engines = a
        .engines
        .unwrap_or_else(|| crossval::Engines::against_default(config.engine()));
    for e in [engines.reference, engines.other] {
        if let Some(why) = protocol.unsupported_by(&e.backend()) {
            bail!(
                "{}: {why}",
                config_path.map_or("the config".into(), |p| p.display().to_string())
            );
        }
    }
    let out = a.out.clone().unwrap_or_else(|| match &a.inputs[..] {
        [dir] if dir.is_dir() => dir.join("crossval"),
        _ => PathBuf::from("crossval"),
    });
    std::fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let dev = config.develop();
    let (labels, robots): (Vec<String>, Vec<Robot>) = inputs
        .genomes
        .into_iter()
        .map(|(label, genome)| {
            let body = develop(&genome, &dev);
            (label, Robot { genome, body })
        })
        .unzip();
    let pool = super::run::pool(a.threads)?;
    let rows = pool.install(|| crossval::cross_evaluate(&robots, &labels, &protocol, engines));
    let summary = crossval::summarise(&rows, engines);
    let source = a
        .inputs
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let write = |name: &str, bytes: &[u8]| -> Result<()> {
        let p = out.join(name);
        std::fs::write(&p, bytes).with_context(|| format!("cannot write {}", p.display()))
    };
    write("crossval.csv", crossval::rows_csv(&rows).as_bytes())?;
    let json = serde_json::json!({ "source": source, "summary": summary, "robots": rows });
    write(
        "crossval.json",
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    write(
        "crossval.md",
        crossval::markdown(&source, &summary, &rows).as_bytes(),
    )?;
    let titles = engines.titles();
    plot::scatter(
        &rows,
        plot::Quantity::Dis,
        &titles,
        &out.join("dis_scatter"),
    )?;
    plot::scatter(
        &rows,
        plot::Quantity::Rem,
        &titles,
        &out.join("rem_scatter"),
    )?;
    if a.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        for l in crossval::summary_lines(&summary) {
            println!("{l}");
        }
        println!(
            "wrote {}/crossval.csv, crossval.json, crossval.md, dis_scatter.png/.svg, rem_scatter.png/.svg",
            out.display()
        );
    }
    Ok(Outcome::Ok)
}
