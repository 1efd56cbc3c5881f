//! Racing (docs/decisions.md, "Racing"): the protocol of [`evaluate_with`](super::evaluate_with)
//! run in rounds, so that a caller can stop simulating robots that can no longer matter.
//!
//! Round 0 drops, settles and runs every robot intact; each later round runs one more
//! failure of every robot still in the race. Robust evaluation (more than one
//! `evaluation.replicates`) is staged: the nominal protocol first, alone; once it is complete the other
//! replicates run their intact runs together, then one more failure each per round — so
//! a robot that cannot matter after its nominal protocol never costs a replicate. Between
//! rounds a judge sees what is known of each robot — its exact objectives once every run
//! is done, otherwise the best point it can still reach (for the paper's task exact dis
//! without replicates, a lower bound of rem) — and names the robots that may stay out of
//! the race: a pending robot it names is stopped, a stopped one it no longer names
//! resumes where it stopped.
//! Rounds are barriers and every (robot, run) pair of a round is a rayon task, so the
//! results and the judge's decisions do not depend on the thread count. A robot that is
//! never stopped gets exactly the evaluation `evaluate_with` gives it.

use super::runner::{self, settle, xy, RunKind, RunOutcome, Settled};
use super::{
    aggregate, combine, finish, toppled, worst, Evaluation, Failure, Measured, Protocol, Robot,
};
use modevo_moo::Sense;
use modevo_sim::{Backend, World};
use rayon::prelude::*;

/// What is known of a robot between two rounds, as its two objectives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RaceStatus {
    /// Every run is done: its exact objectives.
    Complete([f64; 2]),
    /// Runs remain: the best point it can still reach (`Task::bound`; for the paper its
    /// exact dis and a lower bound of rem, the penalised worst of the failures run so far,
    /// 0 before the first). Once a run blew up or the toppling guard fired, its objectives
    /// are the task's invalid ones, (0, 1e9) for the paper, though the note may still
    /// change. A task that cannot bound its objectives gives the best point there is
    /// (±∞), which nothing dominates.
    Pending([f64; 2]),
    /// Stopped by the judge at this point (it resumes if the judge stops naming it).
    Cut([f64; 2]),
}

/// One robot's result of a race.
#[derive(Clone, Debug)]
pub struct Raced {
    /// Complete, or (`complete == false`) what was known when it was cut.
    pub evaluation: Evaluation,
    /// Intact and failure runs simulated for it (the settle is not counted).
    pub runs_simulated: usize,
    /// Runs the full protocol has for it: 1 + its failures, 0 without joints or when it
    /// could not be settled.
    pub runs_total: usize,
    /// Failure runs of the nominal protocol done when it was cut.
    pub cut_after: Option<usize>,
}

/// A settled robot in the race.
struct Track<W: World> {
    settled: Settled<W>,
    /// The failure set in its configured order (the order of `Evaluation::failures`).
    failures: Vec<Failure>,
    /// Simulation order: indices into `failures`, likely worst first.
    order: Vec<usize>,
    /// One per replicate (`evaluation.replicates`; the nominal protocol first); none for a
    /// robot without joints. Staged: replicate 0 runs alone until it is complete, then
    /// the others together.
    reps: Vec<Rep>,
    cut: bool,
}

/// One replicate of a robot in the race.
struct Rep {
    /// Its joint-speed perturbation (empty for the nominal protocol).
    speeds: Vec<f64>,
    /// The intact run, once run.
    intact: Option<RunOutcome>,
    /// Finished failure runs, by index into the track's `failures`.
    done: Vec<Option<RunOutcome>>,
    /// Failure runs finished so far (a position in the track's `order`).
    next: usize,
}

impl Rep {
    fn finished(&self) -> impl Iterator<Item = &RunOutcome> {
        self.intact.iter().chain(self.done.iter().flatten())
    }

    fn runs(&self) -> usize {
        usize::from(self.intact.is_some()) + self.next
    }

    fn is_complete(&self) -> bool {
        self.intact.is_some() && self.next == self.done.len()
    }

    /// The best (dis, rem) this replicate can still reach (exact once complete; the best
    /// point there is before its intact run); `None` once a run blew up or the toppling
    /// guard fired: the robot is invalid.
    fn bound<W: World>(
        &self,
        settled: &Settled<W>,
        failures: &[Failure],
        p: &Protocol,
    ) -> Option<[f64; 2]> {
        let Some(intact) = &self.intact else {
            return Some(unbounded(p));
        };
        if self.finished().any(|r| !r.stable) || toppled(settled, intact, p).is_some() {
            return None;
        }
        let m = self.measured(settled, failures);
        Some(
            p.task
                .bound(&m, &p.eval.objective_params())
                .unwrap_or_else(|| unbounded(p)),
        )
    }

    /// What this replicate measured so far, for the task (after its intact run).
    fn measured<'a, W: World>(
        &self,
        settled: &Settled<W>,
        failures: &'a [Failure],
    ) -> Measured<'a> {
        let done: Vec<(&Failure, [f64; 2])> = failures
            .iter()
            .zip(&self.done)
            .filter_map(|(f, r)| r.as_ref().map(|r| (f, xy(r))))
            .collect();
        Measured {
            start: [settled.start[0], settled.start[1]],
            intact: xy(self.intact.as_ref().expect("measured after the intact run")),
            pending: failures.len() - done.len(),
            failures: done,
        }
    }
}

impl<W: World> Track<W> {
    fn is_complete(&self) -> bool {
        self.reps.iter().all(Rep::is_complete)
    }

    fn runs_simulated(&self) -> usize {
        self.reps.iter().map(Rep::runs).sum()
    }

    /// The runs of this robot's next round, as (replicate, failure index or `None` for
    /// the intact run): the nominal protocol's next failure while it is incomplete, then
    /// the next run of every other replicate.
    fn next_runs(&self) -> Vec<(usize, Option<usize>)> {
        match self.reps.first() {
            None => vec![],
            Some(nominal) if !nominal.is_complete() => vec![(0, Some(self.order[nominal.next]))],
            Some(_) => self
                .reps
                .iter()
                .enumerate()
                .skip(1)
                .filter(|(_, r)| !r.is_complete())
                .map(|(k, r)| (k, r.intact.as_ref().map(|_| self.order[r.next])))
                .collect(),
        }
    }

    /// The best (dis, rem) still reachable (exact once complete): with replicates, their
    /// aggregate, which is monotone in each replicate's values (`combine`), so the
    /// aggregate of the replicates' bounds bounds the robot's — a replicate not yet run
    /// counts as the best point there is.
    fn bound(&self, p: &Protocol) -> [f64; 2] {
        if self.reps.is_empty() {
            return objectives_of_jointless(&self.settled, p);
        }
        let bounds: Option<Vec<[f64; 2]>> = self
            .reps
            .iter()
            .map(|r| r.bound(&self.settled, &self.failures, p))
            .collect();
        match bounds {
            None => p.task.invalid(),
            // One replicate: its own point (the median or the worst of one value is it).
            Some(b) => combine(b.into_iter(), p),
        }
    }

    /// The evaluation of a complete robot, as [`evaluate_with`](super::evaluate_with)
    /// gives it: each replicate's runs in configured order through [`finish`], then
    /// [`aggregate`]d.
    fn finish(self, p: &Protocol) -> Evaluation {
        let failures = self.failures;
        let settled = self.settled;
        let mut done = self.reps.into_iter().map(|rep| {
            let mut runs = Vec::with_capacity(1 + failures.len());
            runs.push((
                RunKind::Intact,
                rep.intact.expect("a complete robot ran intact"),
            ));
            for (f, r) in failures.iter().zip(rep.done) {
                runs.push((
                    RunKind::Damaged(f.clone()),
                    r.expect("a complete robot ran every failure"),
                ));
            }
            finish(&settled, runs, p).0
        });
        match done.next() {
            None => finish(&settled, vec![], p).0,
            Some(nominal) => aggregate(nominal, done.collect(), p),
        }
    }

    /// What is known of a robot that was cut: its bound (the replicates' aggregate), the
    /// nominal protocol's failures run so far (in configured order), marked incomplete.
    fn partial(self, p: &Protocol) -> Evaluation {
        let [dis, rem] = self.bound(p);
        let nominal = self.reps.first().expect("cut after the intact run");
        let total = self.failures.len();
        let mut note = format!(
            "racing: stopped after {} of {total} failure runs",
            nominal.next
        );
        let started = self.reps.iter().filter(|r| r.intact.is_some()).count();
        if self.reps.len() > 1 {
            note.push_str(&format!(
                " (replicates started: {started} of {})",
                self.reps.len()
            ));
        }
        let settled = &self.settled;
        let i = [settled.start[0], settled.start[1]];
        let mut e = if [dis, rem] == p.task.invalid() {
            worst(note, p)
        } else {
            let m = nominal.measured(settled, &self.failures);
            let f = m.intact;
            let mut o = p.task.score(&m, &p.eval.objective_params());
            for (fo, (failure, _)) in o.failures.iter_mut().zip(&m.failures) {
                fo.label(failure);
            }
            Evaluation {
                dis,
                rem,
                start: i,
                intact_final: f,
                direction: o.direction,
                target: o.target,
                failures: o.failures,
                stable: true,
                note: Some(note),
                wall_time_s: 0.0,
                complete: false,
                replicates: vec![],
            }
        };
        e.start = i;
        e.complete = false;
        e
    }
}

/// The objectives of a robot without joints (it cannot move): what [`finish`] gives it.
fn objectives_of_jointless<W: World>(s: &Settled<W>, p: &Protocol) -> [f64; 2] {
    let e = finish(s, vec![], p).0;
    [e.dis, e.rem]
}

/// The best point there is, in the task's senses: the bound of a robot whose task cannot
/// bound its objectives, which no point dominates.
fn unbounded(p: &Protocol) -> [f64; 2] {
    p.task.senses().map(|s| match s {
        Sense::Maximize => f64::INFINITY,
        Sense::Minimize => f64::NEG_INFINITY,
    })
}

/// Simulation order of a robot's failures: the failure that leaves the most mass without
/// its motor first (the mass beyond the failed joint, the larger of a pair's), ties in
/// configured order. Only the speed of a race depends on it, never a result.
pub fn failure_order(robot: &Robot, failures: &[Failure]) -> Vec<usize> {
    let body = &robot.body;
    let moved = |j: usize| -> f64 {
        body.subtree(body.joints[j].child)
            .iter()
            .map(|&m| body.modules[m].mass)
            .sum()
    };
    let weight: Vec<f64> = failures
        .iter()
        .map(|f| f.joints.iter().map(|&j| moved(j)).fold(0.0, f64::max))
        .collect();
    let mut order: Vec<usize> = (0..failures.len()).collect();
    order.sort_by(|&a, &b| weight[b].total_cmp(&weight[a]).then(a.cmp(&b)));
    order
}

/// Evaluates `robots` in rounds. After every round `judge` sees every robot's
/// [`RaceStatus`] (in `robots` order) and returns the indices of the robots that may stay
/// out of the race: a pending robot named is stopped, a stopped robot not named resumes;
/// naming a complete robot does nothing. A judge that never names anyone gives every
/// robot the evaluation of `evaluate_with`; so does, for every robot it lets finish, any
/// judge (a resumed robot continues its runs where it stopped).
pub fn evaluate_raced<B: Backend>(
    backend: &B,
    robots: &[Robot],
    p: &Protocol,
    mut judge: impl FnMut(&[RaceStatus]) -> Vec<usize>,
) -> Vec<Raced> {
    let reps = p.eval.replicates.max(1);
    // Round 0: drop, settle and the nominal intact run, one task per robot.
    let mut tracks: Vec<Result<Track<B::World>, String>> = robots
        .par_iter()
        .map(|r| {
            let settled = settle(backend, &r.body, p)?;
            let joints = settled.joints;
            let failures = p.failures(joints);
            let reps = (0..if joints > 0 { reps } else { 0 })
                .map(|k| {
                    let speeds = p.eval.replicate_speeds(k, joints);
                    let intact = (k == 0).then(|| {
                        runner::run(backend, &settled, r, p, &RunKind::Intact, &speeds, false)
                    });
                    Rep {
                        speeds,
                        intact,
                        done: failures.iter().map(|_| None).collect(),
                        next: 0,
                    }
                })
                .collect();
            Ok(Track {
                order: failure_order(r, &failures),
                failures,
                settled,
                reps,
                cut: false,
            })
        })
        .collect();
    loop {
        let status: Vec<RaceStatus> = tracks
            .iter()
            .map(|t| match t {
                Err(_) => RaceStatus::Complete(p.task.invalid()),
                Ok(t) if t.is_complete() => RaceStatus::Complete(t.bound(p)),
                Ok(t) if t.cut => RaceStatus::Cut(t.bound(p)),
                Ok(t) => RaceStatus::Pending(t.bound(p)),
            })
            .collect();
        let mut out = vec![false; tracks.len()];
        for k in judge(&status) {
            if let Some(o) = out.get_mut(k) {
                *o = true;
            }
        }
        for (t, out) in tracks.iter_mut().zip(out) {
            if let Ok(t) = t {
                t.cut = out && !t.is_complete();
            }
        }
        // The next round: the next run(s) of every robot still in the race, one task per
        // (robot, replicate).
        let tasks: Vec<(usize, usize, Option<usize>)> = tracks
            .iter()
            .enumerate()
            .filter_map(|(i, t)| match t {
                Ok(t) if !t.cut => Some((i, t)),
                _ => None,
            })
            .flat_map(|(i, t)| t.next_runs().into_iter().map(move |(k, f)| (i, k, f)))
            .collect();
        if tasks.is_empty() {
            break;
        }
        let outcomes: Vec<RunOutcome> = tasks
            .par_iter()
            .map(|&(i, k, f)| {
                let t = tracks[i].as_ref().expect("tasks only for settled robots");
                let kind = match f {
                    None => RunKind::Intact,
                    Some(f) => RunKind::Damaged(t.failures[f].clone()),
                };
                runner::run(
                    backend,
                    &t.settled,
                    &robots[i],
                    p,
                    &kind,
                    &t.reps[k].speeds,
                    false,
                )
            })
            .collect();
        for ((i, k, f), o) in tasks.into_iter().zip(outcomes) {
            let rep = &mut tracks[i]
                .as_mut()
                .expect("tasks only for settled robots")
                .reps[k];
            match f {
                None => rep.intact = Some(o),
                Some(f) => {
                    rep.done[f] = Some(o);
                    rep.next += 1;
                }
            }
        }
    }
    tracks
        .into_iter()
        .map(|t| match t {
            Err(note) => Raced {
                evaluation: worst(note, p),
                runs_simulated: 0,
                runs_total: 0,
                cut_after: None,
            },
            Ok(t) => {
                let runs_simulated = t.runs_simulated();
                let runs_total = t.reps.len() * (1 + t.failures.len());
                if t.cut {
                    let cut_after = t.reps.first().map(|r| r.next);
                    Raced {
                        evaluation: t.partial(p),
                        runs_simulated,
                        runs_total,
                        cut_after,
                    }
                } else {
                    Raced {
                        evaluation: t.finish(p),
                        runs_simulated,
                        runs_total,
                        cut_after: None,
                    }
                }
            }
        })
        .collect()
}
