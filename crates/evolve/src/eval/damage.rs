//! Damage as the simulation applies it (paper §6, Cully et al. 2015): the controller-side
//! part of a failure ([`Damage`]) and resilience profiles. What a failure is lives in
//! [`super::failures`]; which failures a robot runs is the task's choice.

use super::failures::{Failure, FailureMode};
use super::Evaluation;
use serde::Serialize;

/// What the controller loop must do differently during a damaged run (the damage that
/// changes the body — locked, limb_loss — is applied by building another world).
#[derive(Clone, Debug, PartialEq)]
pub struct Damage {
    /// Factor on each joint's motor torque: 1 intact, 0 passive, k weak.
    pub torque_scale: Vec<f64>,
    /// Modules whose sensor readings are zeroed.
    pub blind: Vec<usize>,
}

impl Damage {
    /// No damage.
    pub fn none(joints: usize) -> Damage {
        Damage {
            torque_scale: vec![1.0; joints],
            blind: vec![],
        }
    }

    /// The paper's damage: joint `j`'s motor gives zero torque.
    pub fn passive(joints: usize, j: usize) -> Damage {
        let mut d = Damage::none(joints);
        d.torque_scale[j] = 0.0;
        d
    }

    /// The controller-side part of `f`: a locked joint's motor is dead too (its torque
    /// would only strain the weld); limb_loss has none (the joint is gone).
    pub fn of(f: &Failure, joints: usize, weak_factor: f64) -> Damage {
        let mut d = Damage::none(joints);
        for &j in &f.joints {
            match f.mode {
                FailureMode::Passive | FailureMode::Locked => d.torque_scale[j] = 0.0,
                FailureMode::Weak => d.torque_scale[j] = weak_factor,
                FailureMode::SensorLoss => d.blind.push(j + 1),
                FailureMode::LimbLoss => {}
            }
        }
        d
    }
}

/// One damaged run, seen from the intact one.
#[derive(Serialize, Clone, Debug)]
pub struct ProfileRow {
    pub mode: FailureMode,
    pub joints: Vec<usize>,
    pub rem: f64,
    pub progress: f64,
    /// Angle between the intact heading and the damaged displacement (degrees).
    pub heading_change_deg: f64,
}

/// Per-mode summary.
#[derive(Serialize, Clone, Debug)]
pub struct ModeSummary {
    pub mode: FailureMode,
    pub runs: usize,
    pub worst_rem: f64,
    pub median_rem: f64,
    /// Fraction of damaged runs that still progress forward at ≥ 50% of the intact distance.
    pub keeps_half: f64,
}

/// A robot's resilience profile: the intact distance, every damaged run, per-mode summary.
#[derive(Serialize, Clone, Debug)]
pub struct Profile {
    pub dis: f64,
    pub stable: bool,
    pub rows: Vec<ProfileRow>,
    pub summary: Vec<ModeSummary>,
}

/// The profile of an evaluation under several modes.
pub fn profile(e: &Evaluation, modes: &[FailureMode]) -> (Vec<ProfileRow>, Vec<ModeSummary>) {
    let rows: Vec<ProfileRow> = e
        .failures
        .iter()
        .map(|f| {
            let dx = [f.final_xy[0] - e.start[0], f.final_xy[1] - e.start[1]];
            let len = (dx[0] * dx[0] + dx[1] * dx[1]).sqrt();
            let cos = if len > 1e-9 {
                (dx[0] * e.direction[0] + dx[1] * e.direction[1]) / len
            } else {
                0.0
            };
            ProfileRow {
                mode: f.mode,
                joints: f.joints.clone(),
                rem: f.rem,
                progress: f.progress,
                heading_change_deg: cos.clamp(-1.0, 1.0).acos().to_degrees(),
            }
        })
        .collect();
    let summary = modes
        .iter()
        .map(|&m| {
            let r: Vec<&ProfileRow> = rows.iter().filter(|r| r.mode == m).collect();
            ModeSummary {
                mode: m,
                runs: r.len(),
                worst_rem: r.iter().map(|r| r.rem).fold(f64::NAN, f64::max),
                median_rem: modevo_stats::median(&r.iter().map(|r| r.rem).collect::<Vec<_>>()),
                keeps_half: if r.is_empty() {
                    f64::NAN
                } else {
                    r.iter()
                        .filter(|r| e.dis > 0.0 && r.progress >= 0.5 * e.dis)
                        .count() as f64
                        / r.len() as f64
                },
            }
        })
        .collect();
    (rows, summary)
}
