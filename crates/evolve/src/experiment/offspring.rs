//! Evaluation of a generation's offspring with exact racing and phenotype-level reuse
//! (`[experiment] racing`, docs/decisions.md "Racing").
//!
//! An offspring whose best reachable point — exact dis, rem's lower bound — lies in a
//! front after the one that fills the μ survivors of (μ+λ) selection cannot survive, and
//! its exact values change neither the survivors nor their order; so it is stopped as long
//! as it lies there (and resumed if the others' bounds worsen and it comes back within
//! reach). Offspring whose robot is identical to a
//! parent's or to an earlier offspring's ([`Robot::sim_key`]) take that evaluation.

use super::Individual;
use crate::config::Config;
use crate::eval::{
    evaluate_counted, evaluate_raced, evaluate_with_runs, runs_of, Evaluation, Protocol,
    RaceStatus, Robot, RunPath, SimKey,
};
use modevo_model::genome::Genome;
use modevo_moo::fast_non_dominated_sort;
use modevo_moo::Sense;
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
        let (results, runs) = evaluate_counted(&protocol.engine.backend(), &robots, protocol);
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

    // Individuals known before the race, all complete: the parents and the offspring
    // that reuse a parent's evaluation.
    let fixed: Vec<[f64; 2]> = known
        .iter()
        .map(Individual::objectives)
        .chain(sources.iter().filter_map(|s| match s {
            Source::Known(k) => Some(known[*k].objectives()),
            Source::Raced(_) => None,
        }))
        .collect();
    // The merged list of the coming survival, as far as it is known: every raced robot
    // once per copy, at its exact point if complete, else at its bound.
    let judge = |status: &[RaceStatus]| -> Vec<usize> {
        let mut points = fixed.clone();
        let mut owner: Vec<Option<usize>> = vec![None; fixed.len()];
        for (i, (s, &n)) in status.iter().zip(&copies).enumerate() {
            let (RaceStatus::Complete(x) | RaceStatus::Pending(x) | RaceStatus::Cut(x)) = *s;
            points.extend(std::iter::repeat_n(x, n));
            owner.extend(std::iter::repeat_n(Some(i), n));
        }
        let mut out = vec![true; status.len()];
        for (k, reach) in out_of_reach(&points, mu, &senses).into_iter().enumerate() {
            if let (Some(i), false) = (owner[k], reach) {
                out[i] = false;
            }
        }
        (0..status.len()).filter(|&i| out[i]).collect()
    };
    let results = evaluate_raced(&protocol.engine.backend(), &raced, protocol, judge);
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
    let results = evaluate_with_runs(&protocol.engine.backend(), &robots, protocol, true);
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
    if protocol.cancel.is_set() {
        // The runs were abandoned: the objectives would score nothing real.
        return Err("the evaluation was cancelled".into());
    }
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

/// The racing rule: which individuals of a (μ+λ) survival's merged list — at their exact
/// points if complete, at their best reachable points (their bounds) if not — lie in a
/// front after the one that fills the μ survivors (the first whose members, with those of
/// the fronts before it, number at least μ). Once no incomplete individual lies in that
/// front or before it, giving every incomplete one its true point (no better than its
/// bound) changes neither the fronts up to it nor their members' crowding, so survival
/// keeps the same individuals in the same order and none of them is incomplete
/// (docs/decisions.md, "Racing"). Equal points do not dominate each other. With at most μ
/// points everyone survives and nobody is out of reach.
pub fn out_of_reach(points: &[[f64; 2]], mu: usize, senses: &[Sense; 2]) -> Vec<bool> {
    let mut out = vec![false; points.len()];
    if points.len() <= mu {
        return out;
    }
    let mut filled = 0;
    for front in fast_non_dominated_sort(points, senses) {
        if filled >= mu {
            for k in front {
                out[k] = true;
            }
        } else {
            filled += front.len();
        }
    }
    out
}

/// Stored evaluations carry no wall time, so run folders are identical whatever the
/// machine's speed.
fn individual(genome: Genome, mut evaluation: Evaluation) -> Individual {
    evaluation.wall_time_s = 0.0;
    Individual { genome, evaluation }
}
