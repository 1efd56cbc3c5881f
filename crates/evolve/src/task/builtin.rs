//! The built-in tasks: the paper's, its damage-blind control, and walking toward a heading.

use super::objectives::{objectives, FailureOutcome, ObjectiveParams, Objectives};
use super::{Failure, FailureSet, Measured, Task, TaskConfig, TaskRef, UNSTABLE_REM};
use modevo_moo::Sense;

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

    /// Measured afterwards as the paper's task: every configured failure.
    fn damage_measure(&self) -> Option<TaskRef> {
        Some(TaskRef::new(Paper))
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
        let rem = p.penalised_worst(dis, &failures);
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

/// Objectives computed by the program that drives the run (the Python package's
/// `Run.create(..., objectives=f)`; `crate::experiment::ExternalObjectives`), once per
/// generation on the batch of robots it simulated, from their evaluations and the
/// trajectories of their runs. The runs are the paper's (every configured failure); the
/// evaluations this task scores carry the paper's dis and rem until the program's values
/// replace them. It cannot bound what the program will return, so it is never raced.
pub struct External {
    pub senses: [Sense; 2],
    pub names: [String; 2],
    pub invalid: [f64; 2],
}

impl External {
    /// From `[task] kind = "external"` and its `params`: `senses` (two of `"max"`,
    /// `"min"`; default the paper's), `names` (default `["dis", "rem"]`), `invalid` (the
    /// objectives of an invalid robot; default 0 for a maximised objective and 10⁹ for a
    /// minimised one, as the paper's task). The error names the parameter
    /// (`task.params.invalid`) and the reason.
    pub fn from_config(c: &TaskConfig) -> Result<External, (String, String)> {
        let mut e = External {
            senses: [Sense::Maximize, Sense::Minimize],
            names: ["dis".into(), "rem".into()],
            invalid: [0.0, UNSTABLE_REM],
        };
        for (key, v) in &c.params {
            let bad = |reason: String| (format!("task.params.{key}"), reason);
            let pair = |v: &toml::Value| -> Result<[toml::Value; 2], (String, String)> {
                match v.as_array().map(|a| a.as_slice()) {
                    Some([a, b]) => Ok([a.clone(), b.clone()]),
                    _ => Err(bad(format!("must be a list of two values, got {v}"))),
                }
            };
            match key.as_str() {
                "senses" => {
                    let [a, b] = pair(v)?;
                    let one = |x: &toml::Value| match x.as_str() {
                        Some("max" | "maximize" | "maximise") => Ok(Sense::Maximize),
                        Some("min" | "minimize" | "minimise") => Ok(Sense::Minimize),
                        _ => Err(bad(format!("entries must be \"max\" or \"min\", got {x}"))),
                    };
                    e.senses = [one(&a)?, one(&b)?];
                    if !c.params.contains_key("invalid") {
                        e.invalid = e.senses.map(|s| match s {
                            Sense::Maximize => 0.0,
                            Sense::Minimize => UNSTABLE_REM,
                        });
                    }
                }
                "names" => {
                    let [a, b] = pair(v)?;
                    let one = |x: &toml::Value| {
                        x.as_str()
                            .map(str::to_owned)
                            .ok_or_else(|| bad(format!("entries must be strings, got {x}")))
                    };
                    e.names = [one(&a)?, one(&b)?];
                }
                "invalid" => {
                    let [a, b] = pair(v)?;
                    let one = |x: &toml::Value| {
                        x.as_float()
                            .or_else(|| x.as_integer().map(|i| i as f64))
                            .filter(|f| f.is_finite())
                            .ok_or_else(|| bad(format!("entries must be finite numbers, got {x}")))
                    };
                    e.invalid = [one(&a)?, one(&b)?];
                }
                _ => {
                    return Err(bad(
                        "is not a parameter of kind = \"external\" (senses, names, invalid)".into(),
                    ))
                }
            }
        }
        Ok(e)
    }
}

impl Task for External {
    fn name(&self) -> &str {
        "external"
    }

    fn describe(&self) -> String {
        let s = |s: Sense| match s {
            Sense::Maximize => "max",
            Sense::Minimize => "min",
        };
        format!(
            "{} ({}), {} ({}); invalid {:?}",
            self.names[0],
            s(self.senses[0]),
            self.names[1],
            s(self.senses[1]),
            self.invalid
        )
    }

    fn objective_names(&self) -> [&str; 2] {
        [&self.names[0], &self.names[1]]
    }

    fn senses(&self) -> [Sense; 2] {
        self.senses
    }

    fn invalid(&self) -> [f64; 2] {
        self.invalid
    }

    /// 0 for a maximised objective, 1.5 for a minimised one (the paper's (0, 1.5)).
    fn reference(&self) -> [f64; 2] {
        self.senses.map(|s| match s {
            Sense::Maximize => 0.0,
            Sense::Minimize => 1.5,
        })
    }

    fn score(&self, m: &Measured, p: &ObjectiveParams) -> Objectives {
        Paper.score(m, p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::FailureMode;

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
