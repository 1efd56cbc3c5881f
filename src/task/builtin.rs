//! The built-in tasks: the paper's, its damage-blind control, and walking toward a heading.

use super::objectives::{objectives, FailureOutcome, ObjectiveParams, Objectives};
use super::{Failure, FailureSet, Measured, Task, UNSTABLE_REM};

/// The paper's task (§3.2–§3.3, Eq. 1–3): dis, the intact distance travelled in whatever
/// direction (maximised), and rem, the worst remaining distance to a target 1 m ahead in
/// the intact run's direction over every damaged run, × 1.5 below 20 cm (minimised).
pub struct Paper;

impl Task for Paper {
    fn name(&self) -> &str {
        "paper"
    }

    fn score(&self, m: &Measured, p: &ObjectiveParams) -> Objectives {
        objectives(m.start, m.intact, &m.ends(), p)
    }

    /// Exact dis; rem is the penalised maximum over damaged runs, so the runs done so far
    /// bound it from below (0 before the first).
    fn bound(&self, m: &Measured, p: &ObjectiveParams) -> Option<[f64; 2]> {
        let o = objectives(m.start, m.intact, &m.ends(), p);
        if m.failures.is_empty() && m.pending > 0 {
            Some([o.dis, 0.0])
        } else {
            Some([o.dis, o.rem])
        }
    }
}

/// The paper's missing control: evolution that never sees damage. The same two objectives,
/// with rem measured on the intact run alone — |o − f|, the intact run's own remaining
/// distance to the target, with the same penalty — and no damaged run simulated. Its
/// robots can still be measured under every failure afterwards (`modevo damage`).
pub struct DamageBlind;

impl Task for DamageBlind {
    fn name(&self) -> &str {
        "damage_blind"
    }

    fn failures(&self, _joints: usize, _configured: &FailureSet) -> Vec<Failure> {
        vec![]
    }

    fn score(&self, m: &Measured, p: &ObjectiveParams) -> Objectives {
        let mut o = objectives(m.start, m.intact, &[m.intact], p);
        o.failures.clear();
        o
    }

    /// No damaged runs: every robot is complete after its intact run.
    fn bound(&self, m: &Measured, p: &ObjectiveParams) -> Option<[f64; 2]> {
        let o = self.score(m, p);
        Some([o.dis, o.rem])
    }
}

/// Walking toward a fixed direction h instead of the one the intact run chose: dis is the
/// intact run's signed progress (f − i)·h (maximised; negative backwards), rem the worst
/// remaining distance over the damaged runs to the target o = i + L·h, × the penalty when
/// dis is below `penalty_below` (minimised) — the paper's Eq. 2–3 with d fixed to h.
pub struct Heading {
    /// Unit direction (x, y).
    pub direction: [f64; 2],
    /// The configured angle (degrees from +x, counter-clockwise).
    pub degrees: f64,
}

impl Heading {
    pub fn degrees(deg: f64) -> Heading {
        let r = deg.to_radians();
        Heading {
            direction: [r.cos(), r.sin()],
            degrees: deg,
        }
    }

    fn objectives(&self, m: &Measured, p: &ObjectiveParams) -> Objectives {
        let [i, f, h] = [m.start, m.intact, self.direction];
        let along = |e: [f64; 2]| (e[0] - i[0]) * h[0] + (e[1] - i[1]) * h[1];
        let o = [
            i[0] + p.target_distance * h[0],
            i[1] + p.target_distance * h[1],
        ];
        let failures: Vec<FailureOutcome> = m
            .failures
            .iter()
            .map(|(fail, e)| FailureOutcome {
                joint: fail.joints[0],
                mode: fail.mode,
                joints: fail.joints.clone(),
                final_xy: *e,
                rem: ((o[0] - e[0]).powi(2) + (o[1] - e[1]).powi(2)).sqrt(),
                progress: along(*e),
            })
            .collect();
        let dis = along(f);
        let worst = failures
            .iter()
            .map(|f| f.rem)
            .reduce(f64::max)
            .unwrap_or(p.target_distance);
        let rem = if dis < p.penalty_below {
            worst * p.penalty_factor
        } else {
            worst
        };
        Objectives {
            dis,
            rem,
            direction: h,
            target: o,
            failures,
        }
    }
}

impl Task for Heading {
    fn name(&self) -> &str {
        "heading"
    }

    fn describe(&self) -> String {
        format!("heading = {}°", self.degrees)
    }

    fn objective_names(&self) -> [&str; 2] {
        ["progress", "rem"]
    }

    /// dis can be negative: an invalid robot gets −1e9 so that every valid one dominates it.
    fn invalid(&self) -> [f64; 2] {
        [-UNSTABLE_REM, UNSTABLE_REM]
    }

    fn score(&self, m: &Measured, p: &ObjectiveParams) -> Objectives {
        self.objectives(m, p)
    }

    /// Exact progress; rem is a penalised maximum, bounded below by the runs done (0
    /// before the first).
    fn bound(&self, m: &Measured, p: &ObjectiveParams) -> Option<[f64; 2]> {
        let o = self.objectives(m, p);
        if m.failures.is_empty() && m.pending > 0 {
            Some([o.dis, 0.0])
        } else {
            Some([o.dis, o.rem])
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::FailureMode;

    fn measured(f: &Failure) -> Measured<'_> {
        Measured {
            start: [1.0, 2.0],
            intact: [1.3, 2.4],
            failures: vec![(f, [1.0, 2.5])],
            pending: 0,
        }
    }

    const P: ObjectiveParams = ObjectiveParams {
        target_distance: 1.0,
        penalty_below: 0.2,
        penalty_factor: 1.5,
    };

    #[test]
    fn heading_along_plus_y_measures_progress_along_y() {
        let f = Failure {
            mode: FailureMode::Passive,
            joints: vec![3],
        };
        let o = Heading::degrees(90.0).score(&measured(&f), &P);
        assert!((o.dis - 0.4).abs() < 1e-12, "{}", o.dis);
        assert!((o.target[0] - 1.0).abs() < 1e-12 && (o.target[1] - 3.0).abs() < 1e-12);
        assert!((o.failures[0].progress - 0.5).abs() < 1e-12);
        assert!((o.rem - 0.5).abs() < 1e-12, "|(1, 3) − (1, 2.5)| = 0.5");
        assert_eq!(o.failures[0].joints, vec![3]);
        // Backwards along −y: negative progress and the penalty.
        let back = Heading::degrees(-90.0).score(&measured(&f), &P);
        assert!((back.dis + 0.4).abs() < 1e-12);
        assert!((back.rem - 1.5 * 1.5).abs() < 1e-12, "{}", back.rem);
    }

    #[test]
    fn heading_zero_is_the_paper_for_a_robot_walking_along_x() {
        let f = Failure {
            mode: FailureMode::Passive,
            joints: vec![0],
        };
        let m = Measured {
            start: [0.0, 0.0],
            intact: [0.5, 0.0],
            failures: vec![(&f, [0.2, 0.1])],
            pending: 0,
        };
        let a = Paper.score(&m, &P);
        let b = Heading::degrees(0.0).score(&m, &P);
        assert_eq!((a.dis, a.rem), (b.dis, b.rem));
        assert_eq!(a.failures[0].progress, b.failures[0].progress);
    }

    #[test]
    fn damage_blind_rem_is_the_intact_runs_own() {
        let m = Measured {
            start: [0.0, 0.0],
            intact: [0.3, 0.4],
            failures: vec![],
            pending: 0,
        };
        let o = DamageBlind.score(&m, &P);
        assert!((o.dis - 0.5).abs() < 1e-15);
        assert!((o.rem - 0.5).abs() < 1e-12, "1 m target, 0.5 m walked");
        assert!(o.failures.is_empty());
        let short = Measured {
            intact: [0.1, 0.0],
            ..m
        };
        assert!((DamageBlind.score(&short, &P).rem - 0.9 * 1.5).abs() < 1e-12);
        assert!(DamageBlind.failures(5, &FailureSet::paper()).is_empty());
    }
}
