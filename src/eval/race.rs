//! Racing (docs/decisions.md, "Racing"): the protocol of [`evaluate_with`](super::evaluate_with)
//! run in rounds, so that a caller can stop simulating robots that can no longer matter.
//!
//! Round 0 drops, settles and runs every robot intact; each later round runs one more
//! failure of every robot still in the race. Between rounds a judge sees what is known of
//! each robot — its exact objectives once every run is done, otherwise the best point it
//! can still reach (exact dis, a lower bound of rem) — and names the robots to stop.
//! Rounds are barriers and every (robot, run) pair of a round is a rayon task, so the
//! results and the judge's decisions do not depend on the thread count. A robot that is
//! never stopped gets exactly the evaluation `evaluate_with` gives it.

use super::{
    finish, objectives, run_task, settle, toppled, worst, Evaluation, Failure, Protocol, Robot,
    RunKind, RunOutcome, Settled, UNSTABLE_REM,
};
use crate::sim::{Backend, World};
use rayon::prelude::*;

/// What is known of a robot between two rounds, as (dis, rem).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RaceStatus {
    /// Every run is done: its exact objectives.
    Complete([f64; 2]),
    /// Runs remain: the best point it can still reach — its exact dis and a lower bound of
    /// rem (the penalised worst of the failures run so far; 0 before the first). Once a run
    /// blew up or the toppling guard fired, its objectives are the worst, (0, 1e9), though
    /// the note may still change.
    Pending([f64; 2]),
    /// Stopped by the judge at this point.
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
    /// Failure runs done when it was cut.
    pub cut_after: Option<usize>,
}

/// A settled robot in the race.
struct Track<W: World> {
    settled: Settled<W>,
    /// The failure set in its configured order (the order of `Evaluation::failures`).
    failures: Vec<Failure>,
    /// Simulation order: indices into `failures`, likely worst first.
    order: Vec<usize>,
    intact: Option<RunOutcome>,
    /// Finished failure runs, by index into `failures`.
    done: Vec<Option<RunOutcome>>,
    /// Failure runs finished so far (a position in `order`).
    next: usize,
    cut: bool,
}

impl<W: World> Track<W> {
    fn is_complete(&self) -> bool {
        self.intact.is_none() || self.next == self.failures.len()
    }

    fn runs_simulated(&self) -> usize {
        usize::from(self.intact.is_some()) + self.next
    }

    /// The best (dis, rem) still reachable (exact once complete).
    fn bound(&self, p: &Protocol) -> [f64; 2] {
        let Some(intact) = &self.intact else {
            return [0.0, objectives_of_jointless(&self.settled, p)];
        };
        let finished = || self.done.iter().flatten();
        if !intact.stable
            || finished().any(|r| !r.stable)
            || toppled(&self.settled, intact, p).is_some()
        {
            return [0.0, UNSTABLE_REM];
        }
        let i = [self.settled.start[0], self.settled.start[1]];
        let ends: Vec<[f64; 2]> = finished()
            .map(|r| [r.final_com[0], r.final_com[1]])
            .collect();
        let o = objectives(
            i,
            [intact.final_com[0], intact.final_com[1]],
            &ends,
            &p.eval.objective_params(),
        );
        if ends.is_empty() && !self.failures.is_empty() {
            // No failure run yet: every |o − f^j| is ≥ 0, and so is rem.
            [o.dis, 0.0]
        } else {
            [o.dis, o.rem]
        }
    }

    /// All runs in the configured order, for [`finish`].
    fn runs(self) -> (Settled<W>, Vec<(RunKind, RunOutcome)>) {
        let mut runs = Vec::with_capacity(1 + self.failures.len());
        if let Some(intact) = self.intact {
            runs.push((RunKind::Intact, intact));
            for (f, r) in self.failures.into_iter().zip(self.done) {
                runs.push((
                    RunKind::Damaged(f),
                    r.expect("a complete robot ran every failure"),
                ));
            }
        }
        (self.settled, runs)
    }

    /// What is known of a robot that was cut: exact dis, rem's lower bound, the failures
    /// run so far (in configured order), marked incomplete.
    fn partial(self, p: &Protocol) -> Evaluation {
        let [dis, rem] = self.bound(p);
        let done = self.next;
        let total = self.failures.len();
        let note = format!("racing: stopped after {done} of {total} failure runs");
        let (settled, intact) = (
            &self.settled,
            self.intact.as_ref().expect("cut after the intact run"),
        );
        let i = [settled.start[0], settled.start[1]];
        let f = [intact.final_com[0], intact.final_com[1]];
        let mut e = if rem >= UNSTABLE_REM {
            worst(note)
        } else {
            let finished: Vec<(&Failure, &RunOutcome)> = self
                .failures
                .iter()
                .zip(&self.done)
                .filter_map(|(f, r)| r.as_ref().map(|r| (f, r)))
                .collect();
            let ends: Vec<[f64; 2]> = finished
                .iter()
                .map(|(_, r)| [r.final_com[0], r.final_com[1]])
                .collect();
            let mut o = objectives(i, f, &ends, &p.eval.objective_params());
            for (fo, (failure, _)) in o.failures.iter_mut().zip(&finished) {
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

/// rem of a robot without joints (it cannot move): what [`finish`] gives it.
fn objectives_of_jointless<W: World>(s: &Settled<W>, p: &Protocol) -> f64 {
    let i = [s.start[0], s.start[1]];
    objectives(i, i, &[], &p.eval.objective_params()).rem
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
/// [`RaceStatus`] (in `robots` order) and returns the indices of pending robots to stop;
/// naming a robot that is not pending does nothing. A judge that never stops anyone gives
/// every robot the evaluation of `evaluate_with`.
pub fn evaluate_raced<B: Backend>(
    backend: &B,
    robots: &[Robot],
    p: &Protocol,
    mut judge: impl FnMut(&[RaceStatus]) -> Vec<usize>,
) -> Vec<Raced> {
    let set = p.eval.failure_set();
    // Round 0: drop, settle and the intact run, one task per robot.
    let mut tracks: Vec<Result<Track<B::World>, String>> = robots
        .par_iter()
        .map(|r| {
            let settled = settle(backend, &r.body, p)?;
            let failures = if settled.joints > 0 {
                set.failures(settled.joints)
            } else {
                vec![]
            };
            let intact = (settled.joints > 0)
                .then(|| run_task(backend, &settled, r, p, &RunKind::Intact, &[], false));
            Ok(Track {
                order: failure_order(r, &failures),
                done: failures.iter().map(|_| None).collect(),
                failures,
                settled,
                intact,
                next: 0,
                cut: false,
            })
        })
        .collect();
    loop {
        let status: Vec<RaceStatus> = tracks
            .iter()
            .map(|t| match t {
                Err(_) => RaceStatus::Complete([0.0, UNSTABLE_REM]),
                Ok(t) if t.cut => RaceStatus::Cut(t.bound(p)),
                Ok(t) if t.is_complete() => RaceStatus::Complete(t.bound(p)),
                Ok(t) => RaceStatus::Pending(t.bound(p)),
            })
            .collect();
        for k in judge(&status) {
            if let (Some(Ok(t)), RaceStatus::Pending(_)) = (tracks.get_mut(k), status[k]) {
                t.cut = true;
            }
        }
        // The next round: one more failure of every robot still in the race.
        let tasks: Vec<(usize, usize)> = tracks
            .iter()
            .enumerate()
            .filter_map(|(i, t)| match t {
                Ok(t) if !t.cut && !t.is_complete() => Some((i, t.order[t.next])),
                _ => None,
            })
            .collect();
        if tasks.is_empty() {
            break;
        }
        let outcomes: Vec<RunOutcome> = tasks
            .par_iter()
            .map(|&(i, f)| {
                let t = tracks[i].as_ref().expect("tasks only for settled robots");
                let kind = RunKind::Damaged(t.failures[f].clone());
                run_task(backend, &t.settled, &robots[i], p, &kind, &[], false)
            })
            .collect();
        for ((i, f), o) in tasks.into_iter().zip(outcomes) {
            let t = tracks[i].as_mut().expect("tasks only for settled robots");
            t.done[f] = Some(o);
            t.next += 1;
        }
    }
    tracks
        .into_iter()
        .map(|t| match t {
            Err(note) => Raced {
                evaluation: worst(note),
                runs_simulated: 0,
                runs_total: 0,
                cut_after: None,
            },
            Ok(t) => {
                let runs_simulated = t.runs_simulated();
                let runs_total = usize::from(t.intact.is_some()) * (1 + t.failures.len());
                if t.cut {
                    let cut_after = Some(t.next);
                    Raced {
                        evaluation: t.partial(p),
                        runs_simulated,
                        runs_total,
                        cut_after,
                    }
                } else {
                    let (settled, runs) = t.runs();
                    Raced {
                        evaluation: finish(&settled, runs, p).0,
                        runs_simulated,
                        runs_total,
                        cut_after: None,
                    }
                }
            }
        })
        .collect()
}
