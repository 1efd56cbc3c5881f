//! Which damaged runs a robot is evaluated under: the kinds of damage (the paper's is
//! `passive`, a motor that stops; others change the joint, the sensors or the body —
//! docs/damage.md says how each is modelled), the joints they hit, and pairs of them.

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

/// Which joints fail (config `evaluation.failure_joints`): every joint in turn (the
/// paper's), the listed ones (indices a robot does not have are skipped: bodies vary), or
/// a seeded sample of `sample` joints per robot (all of them when it has no more).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(try_from = "ChoiceRepr", into = "ChoiceRepr")]
pub enum JointChoice {
    /// `"all"`.
    #[default]
    All,
    /// `[0, 2]`: these joint indices, in this order.
    List(Vec<usize>),
    /// `{ sample = 3, seed = 0 }`.
    Sample { sample: usize, seed: u64 },
}

/// [`JointChoice`] as TOML writes it.
#[derive(Clone, Serialize, Deserialize)]
#[serde(
    untagged,
    expecting = "\"all\", a list of joint indices such as [0, 2], or { sample = 3, seed = 0 }"
)]
enum ChoiceRepr {
    Name(String),
    List(Vec<usize>),
    Sample { sample: usize, seed: u64 },
}

impl TryFrom<ChoiceRepr> for JointChoice {
    type Error = String;

    fn try_from(r: ChoiceRepr) -> Result<Self, String> {
        match r {
            ChoiceRepr::Name(s) if s == "all" => Ok(JointChoice::All),
            ChoiceRepr::Name(s) => Err(format!(
                "unknown joint choice \"{s}\" (expected \"all\", a list of joint indices such as [0, 2], or {{ sample = 3, seed = 0 }})"
            )),
            ChoiceRepr::List(l) => Ok(JointChoice::List(l)),
            ChoiceRepr::Sample { sample, seed } => Ok(JointChoice::Sample { sample, seed }),
        }
    }
}

impl From<JointChoice> for ChoiceRepr {
    fn from(c: JointChoice) -> Self {
        match c {
            JointChoice::All => ChoiceRepr::Name("all".into()),
            JointChoice::List(l) => ChoiceRepr::List(l),
            JointChoice::Sample { sample, seed } => ChoiceRepr::Sample { sample, seed },
        }
    }
}

impl JointChoice {
    pub fn is_all(&self) -> bool {
        *self == JointChoice::All
    }

    /// The joints that fail, of a robot with `n` joints.
    pub fn joints(&self, n: usize) -> Vec<usize> {
        match self {
            JointChoice::All => (0..n).collect(),
            JointChoice::List(js) => js.iter().copied().filter(|&j| j < n).collect(),
            JointChoice::Sample { sample, seed } => {
                let mut all: Vec<usize> = (0..n).collect();
                if n > *sample {
                    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ (n as u64) << 32);
                    all.shuffle(&mut rng);
                    all.truncate(*sample);
                    all.sort_unstable();
                }
                all
            }
        }
    }

    /// Why this choice is not valid, if it is not (for `evaluation.failure_joints`).
    pub fn problem(&self) -> Option<String> {
        match self {
            JointChoice::All => None,
            JointChoice::List(js) if js.is_empty() => Some(
                "must name at least one joint (or \"all\"); for evolution that never sees damage use [task] kind = \"damage_blind\"".into(),
            ),
            JointChoice::List(js) => {
                let mut seen = js.clone();
                seen.sort_unstable();
                seen.dedup();
                (seen.len() != js.len()).then(|| format!("names a joint twice: {js:?}"))
            }
            JointChoice::Sample { sample: 0, .. } => Some(
                "sample must be at least 1; for evolution that never sees damage use [task] kind = \"damage_blind\"".into(),
            ),
            JointChoice::Sample { .. } => None,
        }
    }
}

/// Which failures a robot is evaluated under (from `[evaluation]`).
#[derive(Clone, Debug, PartialEq)]
pub struct FailureSet {
    pub modes: Vec<FailureMode>,
    /// Which joints fail alone (and which may fail in pairs).
    pub joints: JointChoice,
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
            joints: JointChoice::All,
            pairs: false,
            pairs_max_joints: 8,
            pairs_sample: 28,
            pairs_seed: 0,
        }
    }

    /// Every single-joint failure of every mode (mode-major) of the chosen joints, then,
    /// with `pairs`, every pair of chosen joints per mode: all C(k, 2) when the robot has
    /// n ≤ `pairs_max_joints` joints, else a sample of `pairs_sample` pairs drawn with a
    /// seed from `pairs_seed` and n (so the same robot always gets the same pairs).
    pub fn failures(&self, joints: usize) -> Vec<Failure> {
        let chosen = self.joints.joints(joints);
        let mut out = Vec::new();
        for &mode in &self.modes {
            out.extend(chosen.iter().map(|&j| Failure {
                mode,
                joints: vec![j],
            }));
        }
        if self.pairs && chosen.len() >= 2 {
            let mut all: Vec<(usize, usize)> = pairs(chosen.len())
                .into_iter()
                .map(|(a, b)| (chosen[a].min(chosen[b]), chosen[a].max(chosen[b])))
                .collect();
            all.sort_unstable();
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

    #[test]
    fn joint_choices() {
        assert_eq!(JointChoice::All.joints(3), vec![0, 1, 2]);
        assert_eq!(JointChoice::List(vec![4, 1]).joints(3), vec![1]);
        let s = JointChoice::Sample { sample: 2, seed: 5 };
        assert_eq!(s.joints(2), vec![0, 1]);
        let k = s.joints(9);
        assert_eq!(k.len(), 2);
        assert!(k[0] < k[1] && k[1] < 9);
        assert_eq!(k, s.joints(9), "the sample is seeded");
        let mut set = FailureSet::paper();
        set.joints = JointChoice::List(vec![2, 0]);
        set.pairs = true;
        let f = set.failures(3);
        let js: Vec<Vec<usize>> = f.iter().map(|f| f.joints.clone()).collect();
        assert_eq!(js, vec![vec![2], vec![0], vec![0, 2]]);
        assert!(JointChoice::List(vec![]).problem().is_some());
        assert!(JointChoice::List(vec![1, 1]).problem().is_some());
        assert!(JointChoice::Sample { sample: 0, seed: 0 }
            .problem()
            .is_some());
    }

    #[test]
    fn joint_choices_read_from_toml() {
        #[derive(Deserialize)]
        struct T {
            j: JointChoice,
        }
        let t = |s: &str| toml::from_str::<T>(s).map(|t| t.j);
        assert_eq!(t("j = \"all\"").unwrap(), JointChoice::All);
        assert_eq!(t("j = [1, 3]").unwrap(), JointChoice::List(vec![1, 3]));
        assert_eq!(
            t("j = { sample = 2, seed = 9 }").unwrap(),
            JointChoice::Sample { sample: 2, seed: 9 }
        );
        assert!(t("j = \"some\"").is_err());
    }
}
