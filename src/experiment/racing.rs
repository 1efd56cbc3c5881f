//! Evaluation of a generation's offspring with exact racing and phenotype-level reuse
//! (`[experiment] racing`, docs/decisions.md "Racing").
//!
//! An offspring that at least μ complete individuals (parents and finished offspring)
//! dominate cannot survive (μ+λ) selection, and its exact values change neither the
//! survivors nor their order; so it is stopped as soon as its best reachable point — exact
//! dis, rem's lower bound — is so dominated. Offspring whose robot is identical to a
//! parent's or to an earlier offspring's ([`Robot::sim_key`]) take that evaluation.

use super::Individual;
use crate::config::Config;
use crate::eval::{
    evaluate_counted, evaluate_raced, evaluate_with_runs, runs_of, Evaluation, Protocol,
    RaceStatus, Robot, RunPath, SimKey,
};
use crate::genome::Genome;
use crate::moo::dominates;
use crate::moo::Sense;
use crate::sim::mujoco::MujocoBackend;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// How a generation's offspring were evaluated: the cost, and what racing saved.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EvalStats {
    /// Offspring not identical (by genome) to a parent: the `evaluations` count.
    pub robots: usize,
    /// Intact and failure runs simulated.
    pub runs_simulated: u64,
    /// Runs the same offspring would have cost without racing (runs of robots reused by
    /// phenotype, of stopped robots, never simulated): `runs_simulated + runs_skipped` is
    /// the count with `racing = false`.
    pub runs_skipped: u64,
    /// Offspring whose evaluation was taken from an identical robot (not by genome).
    pub reused_phenotype: usize,
    /// `cut_after[k]`: offspring stopped after k failure runs.
    pub cut_after: Vec<usize>,
    /// Offspring replaced by fresh variation for duplicating a robot
    /// (`experiment.eliminate_duplicates`).
    pub duplicates_replaced: usize,
}

/// Where an offspring's evaluation comes from.
enum Source {
    /// A parent with the same genome or the same robot.
    Known(usize),
    /// Simulated: index among the raced robots.
    Raced(usize),
}

/// Evaluates `genomes` against the `known` individuals (the parents, all complete), with
/// racing for a (μ+λ) survival that keeps `mu`. `mu = usize::MAX` never stops anyone (the
/// initial population, which survives whole). Without `config.experiment.racing` this is
/// the plain protocol with genome-level reuse only. Robust evaluation
/// (`evaluation.replicates` > 1) is raced too: a robot's bound is the aggregate of its
/// replicates' bounds. `protocol` is `config`'s, its task included; a task that cannot
/// bound its objectives (`Task::bound`) is never cut, identical robots still share one
/// evaluation.
pub fn evaluate_offspring(
    config: &Config,
    protocol: &Protocol,
    genomes: Vec<Genome>,
    known: &[Individual],
    mu: usize,
) -> (Vec<Individual>, EvalStats) {
    let dev = config.develop();
    let senses = protocol.task.senses();
    let by_genome: Vec<Option<usize>> = genomes
        .iter()
        .map(|g| known.iter().position(|i| &i.genome == g))
        .collect();
    let mut stats = EvalStats {
        robots: by_genome.iter().filter(|k| k.is_none()).count(),
        ..EvalStats::default()
    };
    if !config.experiment.racing {
        let robots: Vec<Robot> = genomes
            .iter()
            .zip(&by_genome)
            .filter(|(_, k)| k.is_none())
            .map(|(g, _)| Robot::develop(g, &dev))
            .collect();
        let (results, runs) = evaluate_counted(&MujocoBackend, &robots, protocol);
        stats.runs_simulated = runs as u64;
        return (assemble(genomes, &by_genome, known, results), stats);
    }

    // Phenotype-level reuse: one simulation per distinct robot.
    let known_keys: HashMap<SimKey, usize> = known
        .iter()
        .enumerate()
        .rev() // the first of equal parents wins
        .map(|(k, i)| (Robot::develop(&i.genome, &dev).sim_key(), k))
        .collect();
    let mut raced: Vec<Robot> = Vec::new();
    let mut raced_keys: HashMap<SimKey, usize> = HashMap::new();
    // Copies of each raced robot among the offspring (the robot itself included).
    let mut copies: Vec<usize> = Vec::new();
    let sources: Vec<Source> = genomes
        .iter()
        .zip(&by_genome)
        .map(|(g, k)| {
            if let Some(k) = *k {
                return Source::Known(k);
            }
            let robot = Robot::develop(g, &dev);
            let key = robot.sim_key();
            if let Some(&k) = known_keys.get(&key) {
                stats.reused_phenotype += 1;
                stats.runs_skipped += runs_of(&robot, &known[k].evaluation, protocol) as u64;
                return Source::Known(k);
            }
            if let Some(&r) = raced_keys.get(&key) {
                stats.reused_phenotype += 1;
                copies[r] += 1;
                return Source::Raced(r);
            }
            raced_keys.insert(key, raced.len());
            raced.push(robot);
            copies.push(1);
            Source::Raced(raced.len() - 1)
        })
        .collect();

    // Complete individuals known before the race: the parents and the offspring that
    // reuse a parent's evaluation.
    let mut fixed: Vec<[f64; 2]> = known.iter().map(Individual::objectives).collect();
    fixed.extend(sources.iter().filter_map(|s| match s {
        Source::Known(k) => Some(known[*k].objectives()),
        Source::Raced(_) => None,
    }));
    let judge = |status: &[RaceStatus]| -> Vec<usize> {
        let mut complete = fixed.clone();
        for (s, &n) in status.iter().zip(&copies) {
            if let RaceStatus::Complete(q) = s {
                complete.extend(std::iter::repeat_n(*q, n));
            }
        }
        if complete.len() < mu {
            return vec![];
        }
        status
            .iter()
            .enumerate()
            .filter_map(|(i, s)| match s {
                RaceStatus::Pending(x) if stoppable(*x, &complete, mu, &senses) => Some(i),
                _ => None,
            })
            .collect()
    };
    let results = evaluate_raced(&MujocoBackend, &raced, protocol, judge);
    for (r, &n) in results.iter().zip(&copies) {
        stats.runs_simulated += r.runs_simulated as u64;
        stats.runs_skipped += (r.runs_total - r.runs_simulated + (n - 1) * r.runs_total) as u64;
        if let Some(k) = r.cut_after {
            if stats.cut_after.len() <= k {
                stats.cut_after.resize(k + 1, 0);
            }
            stats.cut_after[k] += n;
        }
    }
    let individuals = genomes
        .into_iter()
        .zip(sources)
        .map(|(genome, s)| {
            let evaluation = match s {
                Source::Known(k) => known[k].evaluation.clone(),
                Source::Raced(r) => results[r].evaluation.clone(),
            };
            individual(genome, evaluation)
        })
        .collect();
    (individuals, stats)
}

/// One robot simulated in a generation, as [`ExternalObjectives`] see it.
pub struct Simulated<'a> {
    pub genome: &'a Genome,
    pub robot: &'a Robot,
    /// Its evaluation under the paper's scoring (dis and rem are replaced by what the
    /// objectives return; an invalid robot keeps the task's invalid values).
    pub evaluation: &'a Evaluation,
    /// Every run's centre-of-mass path with the run it belongs to (intact first).
    pub runs: &'a [RunPath],
}

/// Objectives computed by the program that drives a run (`[task] kind = "external"`):
/// called once per generation with the robots it simulated (not those reusing a parent's
/// evaluation), in offspring order; returns one (objective 1, objective 2) per robot,
/// finite for every valid one. Must be a pure function of what it is given, or resume is
/// not exact. An error stops the run before the generation is recorded.
pub type ExternalObjectives =
    Box<dyn FnMut(&[Simulated]) -> Result<Vec<[f64; 2]>, String> + Send + Sync>;

/// [`evaluate_offspring`] for external objectives: genome-level reuse, every run of every
/// other robot simulated with its trajectory (never raced), then `objectives` on the
/// batch.
pub fn evaluate_external(
    config: &Config,
    protocol: &Protocol,
    genomes: Vec<Genome>,
    known: &[Individual],
    objectives: &mut ExternalObjectives,
) -> Result<(Vec<Individual>, EvalStats), String> {
    let dev = config.develop();
    let by_genome: Vec<Option<usize>> = genomes
        .iter()
        .map(|g| known.iter().position(|i| &i.genome == g))
        .collect();
    let new: Vec<&Genome> = genomes
        .iter()
        .zip(&by_genome)
        .filter(|(_, k)| k.is_none())
        .map(|(g, _)| g)
        .collect();
    let robots: Vec<Robot> = new.iter().map(|g| Robot::develop(g, &dev)).collect();
    let results = evaluate_with_runs(&MujocoBackend, &robots, protocol, true);
    let mut stats = EvalStats {
        robots: robots.len(),
        ..EvalStats::default()
    };
    stats.runs_simulated = robots
        .iter()
        .zip(&results)
        .map(|(r, (e, _))| runs_of(r, e, protocol) as u64)
        .sum();
    let batch: Vec<Simulated> = new
        .iter()
        .zip(&robots)
        .zip(&results)
        .map(|((g, r), (e, runs))| Simulated {
            genome: g,
            robot: r,
            evaluation: e,
            runs,
        })
        .collect();
    let values = objectives(&batch)?;
    if values.len() != batch.len() {
        return Err(format!(
            "returned {} pairs of objectives for {} robots",
            values.len(),
            batch.len()
        ));
    }
    let mut scored = Vec::with_capacity(results.len());
    for (k, ((mut e, _), v)) in results.into_iter().zip(values).enumerate() {
        if e.stable {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(format!(
                    "returned {v:?} for robot {k} of the batch, which is valid: objectives must be finite numbers"
                ));
            }
            [e.dis, e.rem] = v;
        }
        scored.push(e);
    }
    Ok((assemble(genomes, &by_genome, known, scored), stats))
}

/// The offspring as individuals: those identical by genome to a known individual
/// (`by_genome`) take its evaluation, the others the next of `results`, in order.
fn assemble(
    genomes: Vec<Genome>,
    by_genome: &[Option<usize>],
    known: &[Individual],
    results: Vec<Evaluation>,
) -> Vec<Individual> {
    let mut results = results.into_iter();
    genomes
        .into_iter()
        .zip(by_genome)
        .map(|(genome, k)| {
            let evaluation = match k {
                Some(k) => known[*k].evaluation.clone(),
                None => results.next().expect("one result per robot"),
            };
            individual(genome, evaluation)
        })
        .collect()
}

/// The racing rule: an offspring whose best reachable point `x` (exact dis, rem's lower
/// bound) at least `mu` of the `complete` individuals' exact points dominate cannot survive
/// (μ+λ) selection, and its exact values change nothing selection does
/// (docs/decisions.md, "Racing"). Equal points do not dominate each other.
pub fn stoppable(x: [f64; 2], complete: &[[f64; 2]], mu: usize, senses: &[Sense; 2]) -> bool {
    complete.len() >= mu
        && complete
            .iter()
            .filter(|q| dominates(&q[..], &x[..], senses))
            .count()
            >= mu
}

/// Stored evaluations carry no wall time, so run folders are identical whatever the
/// machine's speed.
fn individual(genome: Genome, mut evaluation: Evaluation) -> Individual {
    evaluation.wall_time_s = 0.0;
    Individual { genome, evaluation }
}
