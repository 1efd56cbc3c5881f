//! The paper's objectives (§3.2–§3.3, Eq. 1–3), as pure functions of positions.

use serde::{Deserialize, Serialize};

/// Objective constants (config `[evaluation]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectiveParams {
    /// Distance of the target o ahead of the start (m): 1 m in the paper.
    pub target_distance: f64,
    /// Robots travelling less than this intact get their rem multiplied (m): 0.20.
    pub penalty_below: f64,
    /// The multiplier: 1.5.
    pub penalty_factor: f64,
}

impl ObjectiveParams {
    /// rem of Eq. 2 with the §3.3 penalty: the worst remaining distance over the damaged
    /// runs (the target distance when there are none), × `penalty_factor` when the intact
    /// distance `dis` is below `penalty_below`.
    pub fn penalised_worst(&self, dis: f64, outcomes: &[FailureOutcome]) -> f64 {
        let worst = if outcomes.is_empty() {
            self.target_distance
        } else {
            outcomes
                .iter()
                .map(|o| o.rem)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        if dis < self.penalty_below {
            worst * self.penalty_factor
        } else {
            worst
        }
    }
}

impl Default for ObjectiveParams {
    fn default() -> Self {
        ObjectiveParams {
            target_distance: 1.0,
            penalty_below: 0.20,
            penalty_factor: 1.5,
        }
    }
}

/// The outcome of one failure run, seen from the intact run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FailureOutcome {
    /// Index of the failed joint (the first one, for a pair).
    pub joint: usize,
    /// The kind of damage.
    #[serde(default)]
    pub mode: crate::eval::FailureMode,
    /// Every damaged joint (one, or two for a pair).
    #[serde(default)]
    pub joints: Vec<usize>,
    /// Final centre of mass (x, y) of the damaged robot.
    pub final_xy: [f64; 2],
    /// |o − f^j| (m), before any penalty.
    pub rem: f64,
    /// Forward progress (f^j − i)·d (m); negative = the wrong way.
    pub progress: f64,
}

impl FailureOutcome {
    /// Names the damage this outcome is of (`objectives` numbers failures 0, 1, … as
    /// passive single-joint ones).
    pub fn label(&mut self, failure: &super::Failure) {
        self.joint = failure.joints[0];
        self.mode = failure.mode;
        self.joints = failure.joints.clone();
    }
}

/// dis, rem and the per-failure details.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Objectives {
    /// Eq. 1: intact distance travelled (m).
    pub dis: f64,
    /// Eq. 2 (with the §3.3 penalty): worst remaining distance to the target (m).
    pub rem: f64,
    /// Unit direction of the intact run, d (+x when dis ≈ 0).
    pub direction: [f64; 2],
    /// Eq. 3: the target o.
    pub target: [f64; 2],
    pub failures: Vec<FailureOutcome>,
}

/// Below this intact distance the direction is taken as +x (m).
pub const MIN_DIRECTION_DISTANCE: f64 = 1e-9;

/// Computes Eq. 1–3 from the start `i`, the intact end `f` and the failure ends `f^j`.
/// With no failure runs (a robot without joints) rem is the penalised target distance
/// (1.5 m with the paper's constants): the robot cannot move toward the target at all.
pub fn objectives(
    i: [f64; 2],
    f: [f64; 2],
    failures: &[[f64; 2]],
    p: &ObjectiveParams,
) -> Objectives {
    let dx = f[0] - i[0];
    let dy = f[1] - i[1];
    let dis = (dx * dx + dy * dy).sqrt();
    let d = if dis > MIN_DIRECTION_DISTANCE {
        [dx / dis, dy / dis]
    } else {
        [1.0, 0.0]
    };
    let o = [
        i[0] + p.target_distance * d[0],
        i[1] + p.target_distance * d[1],
    ];
    let outcomes: Vec<FailureOutcome> = failures
        .iter()
        .enumerate()
        .map(|(j, fj)| {
            let rem = ((o[0] - fj[0]).powi(2) + (o[1] - fj[1]).powi(2)).sqrt();
            let progress = (fj[0] - i[0]) * d[0] + (fj[1] - i[1]) * d[1];
            FailureOutcome {
                joint: j,
                mode: crate::eval::FailureMode::Passive,
                joints: vec![j],
                final_xy: *fj,
                rem,
                progress,
            }
        })
        .collect();
    let rem = p.penalised_worst(dis, &outcomes);
    Objectives {
        dis,
        rem,
        direction: d,
        target: o,
        failures: outcomes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: ObjectiveParams = ObjectiveParams {
        target_distance: 1.0,
        penalty_below: 0.2,
        penalty_factor: 1.5,
    };

    #[test]
    fn known_displacement_gives_eq_1_to_3() {
        // Intact: from (1, 2) by (0.3, 0.4) → dis 0.5, d = (0.6, 0.8), o = (1.6, 2.8).
        let o = objectives(
            [1.0, 2.0],
            [1.3, 2.4],
            &[[1.0, 2.0], [1.3, 2.4], [0.7, 1.6]],
            &P,
        );
        assert!((o.dis - 0.5).abs() < 1e-15);
        assert!((o.target[0] - 1.6).abs() < 1e-15 && (o.target[1] - 2.8).abs() < 1e-15);
        // Failure 0 stays put: rem 1; failure 1 = intact: rem 0.5; failure 2 goes back 0.5: rem 1.5.
        let rems: Vec<f64> = o.failures.iter().map(|f| f.rem).collect();
        for (got, want) in rems.iter().zip([1.0, 0.5, 1.5]) {
            assert!((got - want).abs() < 1e-12, "{rems:?}");
        }
        let prog: Vec<f64> = o.failures.iter().map(|f| f.progress).collect();
        for (got, want) in prog.iter().zip([0.0, 0.5, -0.5]) {
            assert!((got - want).abs() < 1e-12, "{prog:?}");
        }
        assert!(
            (o.rem - 1.5).abs() < 1e-12,
            "worst failure, no penalty at 0.5 m"
        );
    }

    #[test]
    fn penalty_switches_at_20_cm() {
        let just_below = objectives([0.0, 0.0], [0.199, 0.0], &[[0.0, 0.0]], &P);
        assert!((just_below.rem - 1.5).abs() < 1e-12);
        let at = objectives([0.0, 0.0], [0.2, 0.0], &[[0.0, 0.0]], &P);
        assert!((at.rem - 1.0).abs() < 1e-12);
    }

    #[test]
    fn no_joints_gives_dis_0_rem_1_5() {
        let o = objectives([0.0, 0.0], [0.0, 0.0], &[], &P);
        assert_eq!(o.dis, 0.0);
        assert_eq!(o.rem, 1.5);
        assert_eq!(o.direction, [1.0, 0.0]);
    }
}
