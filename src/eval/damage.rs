//! Kinds of damage (issue "beyond the paper"; paper §6, Cully et al. 2015). The paper's is
//! `passive`: a motor that stops. Others change the joint, the sensors or the body.
//! docs/damage.md says how each is modelled.

use super::Evaluation;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// What happens to a damaged joint (config `evaluation.failure_modes`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FailureMode {
    /// The paper's: the motor gives zero torque; the joint swings freely with its damping
    /// and friction.
    #[default]
    Passive,
    /// The joint is rigid at the angle it had at the snapshot (a seized gearbox).
    Locked,
    /// The motor gives only `weak_factor` of its torque (a worn motor).
    Weak,
    /// The module beyond the joint and its whole subtree are gone (a lost limb).
    LimbLoss,
    /// The module beyond the joint feeds zeros to its controller (dead sensors); the motor
    /// works.
    SensorLoss,
}

impl FailureMode {
    pub const ALL: [FailureMode; 5] = [
        FailureMode::Passive,
        FailureMode::Locked,
        FailureMode::Weak,
        FailureMode::LimbLoss,
        FailureMode::SensorLoss,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FailureMode::Passive => "passive",
            FailureMode::Locked => "locked",
            FailureMode::Weak => "weak",
            FailureMode::LimbLoss => "limb_loss",
            FailureMode::SensorLoss => "sensor_loss",
        }
    }

    pub fn parse(s: &str) -> Option<FailureMode> {
        FailureMode::ALL.into_iter().find(|m| m.name() == s)
    }
}

/// One damaged run: a mode applied to one joint or to a pair of joints at once.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Failure {
    pub mode: FailureMode,
    pub joints: Vec<usize>,
}

impl Failure {
    /// The damaged joints as trajectory files and `modevo eval --json` name them: `2`, or
    /// `1+3` for a pair.
    pub fn joints_label(&self) -> String {
        joints_label(&self.joints)
    }
}

/// Joints joined by `+`: `2`, `1+3`.
pub fn joints_label(joints: &[usize]) -> String {
    let j: Vec<String> = joints.iter().map(|j| j.to_string()).collect();
    j.join("+")
}

/// Which failures a robot is evaluated under (from `[evaluation]`).
#[derive(Clone, Debug, PartialEq)]
pub struct FailureSet {
    pub modes: Vec<FailureMode>,
    pub pairs: bool,
    pub pairs_max_joints: usize,
    pub pairs_sample: usize,
    pub pairs_seed: u64,
}

impl FailureSet {
    /// The paper's set: every single joint, passive.
    pub fn paper() -> FailureSet {
        FailureSet {
            modes: vec![FailureMode::Passive],
            pairs: false,
            pairs_max_joints: 8,
            pairs_sample: 28,
            pairs_seed: 0,
        }
    }

    /// Every single-joint failure of every mode (mode-major), then, with `pairs`, every
    /// pair of joints per mode: all C(n, 2) when n ≤ `pairs_max_joints`, else a sample of
    /// `pairs_sample` pairs drawn with a seed from `pairs_seed` and n (so the same robot
    /// always gets the same pairs).
    pub fn failures(&self, joints: usize) -> Vec<Failure> {
        let mut out = Vec::new();
        for &mode in &self.modes {
            out.extend((0..joints).map(|j| Failure {
                mode,
                joints: vec![j],
            }));
        }
        if self.pairs && joints >= 2 {
            let mut all = pairs(joints);
            if joints > self.pairs_max_joints {
                let mut rng =
                    rand_chacha::ChaCha8Rng::seed_from_u64(self.pairs_seed ^ (joints as u64) << 32);
                all.shuffle(&mut rng);
                all.truncate(self.pairs_sample);
                all.sort_unstable();
            }
            for &mode in &self.modes {
                out.extend(all.iter().map(|&(a, b)| Failure {
                    mode,
                    joints: vec![a, b],
                }));
            }
        }
        out
    }
}

/// Every pair (a, b) with a < b < n, in lexicographic order: C(n, 2) of them.
pub fn pairs(n: usize) -> Vec<(usize, usize)> {
    (0..n)
        .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
        .collect()
}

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

/// Median (mean of the middle two for an even count); NaN for no values.
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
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
                median_rem: median(r.iter().map(|r| r.rem).collect()),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pairs_enumerate_n_choose_2() {
        for n in 0..10 {
            let p = pairs(n);
            assert_eq!(p.len(), n * n.saturating_sub(1) / 2);
            assert!(p.iter().all(|&(a, b)| a < b && b < n));
        }
    }

    #[test]
    fn failure_sets() {
        assert_eq!(FailureSet::paper().failures(3).len(), 3);
        let mut s = FailureSet::paper();
        s.modes.push(FailureMode::Weak);
        s.pairs = true;
        assert_eq!(s.failures(4).len(), 2 * 4 + 2 * 6);
        s.pairs_max_joints = 3;
        s.pairs_sample = 5;
        let f = s.failures(12);
        assert_eq!(f.len(), 2 * 12 + 2 * 5);
        assert_eq!(f, s.failures(12), "the sample is seeded");
    }
}
