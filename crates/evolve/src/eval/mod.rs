//! The evaluation protocol (paper §3.2; docs/export.md, "The protocol"): drop, passive
//! settle, snapshot, then the intact run and one run per single-joint failure, all from the
//! same snapshot.
//!
//! Every (robot, run) pair is an independent task scheduled on the current rayon pool;
//! results are gathered in a fixed order, so they do not depend on the thread count.

pub mod damage;
pub mod episode;
pub mod failures;
pub mod json;
pub mod race;
pub mod runner;
pub mod settled_body;

pub use damage::Damage;
pub use episode::{Actuation, ControllerPolicy, Episode, EpisodeError, EpisodeOutcome};
pub use failures::{joints_label, pairs, Failure, FailureMode, FailureSet, JointChoice};

pub use crate::task::objectives::{self, objectives, FailureOutcome, ObjectiveParams, Objectives};
pub use crate::task::{Measured, TaskRef, UNSTABLE_REM};
pub use race::{evaluate_raced, RaceStatus, Raced};
pub use runner::{
    damaged, drive, settle, settle_world, start_run, RunKind, RunPath, RunStart, Settled,
    Trajectory,
};
pub use settled_body::{RunResult, SettledBody};

use modevo_model::control::{ControlConfig, MotorLimits};
use modevo_model::genome::Genome;
use modevo_model::phenotype::Phenotype;
use modevo_model::physics::PhysicsConfig;
use modevo_moo::Sense;
use modevo_sim::{Backend, World};
use rayon::prelude::*;
use runner::{xy, RunOutcome};
use serde::{Deserialize, Serialize};

/// The `[evaluation]` config section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalConfig {
    /// Passive settling after the drop (s).
    pub settle_time: f64,
    /// Length of the intact run and of each failure run (s).
    pub duration: f64,
    /// Target distance ahead of the start (m).
    pub target_distance: f64,
    /// Intact distance below which rem is penalised (m).
    pub penalty_below: f64,
    /// Penalty multiplier on rem.
    pub penalty_factor: f64,
    /// Damage applied to every chosen joint in turn; rem is the worst over all of them
    /// (the paper: `["passive"]`). At least one.
    pub failure_modes: Vec<FailureMode>,
    /// Which joints fail: `"all"` (the paper), a list of indices, or `{ sample = k, seed
    /// = s }` ([`JointChoice`]).
    #[serde(skip_serializing_if = "JointChoice::is_all")]
    pub failure_joints: JointChoice,
    /// Torque factor of a `weak` motor.
    pub weak_factor: f64,
    /// Also fail every pair of joints together (per mode).
    pub pairs: bool,
    /// Robots with more joints than this get a sample of pairs instead of all of them.
    pub pairs_max_joints: usize,
    /// Size of that sample.
    pub pairs_sample: usize,
    /// Seed of that sample (mixed with the joint count).
    pub pairs_seed: u64,
    /// Opt-in guard against toppling (not in the paper): a robot whose centre of mass ends
    /// the intact run more than this many metres lower than it started counts as invalid
    /// (`stable = false`, a note saying so), like a blow-up. Tall chains that stand through
    /// the passive settle and then fall over otherwise score as resilient walkers
    /// (docs/notes/reproduction.md). `None` (absent): no guard, the paper's protocol.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_com_drop: Option<f64>,
    /// Robust evaluation (not in the paper; docs/decisions.md, "Robust evaluation"): every
    /// robot is evaluated this many times — the nominal protocol, and `replicates − 1`
    /// replicates in which every run starts with each joint's speed changed by a seeded
    /// draw in ±`replicate_joint_speed` — and dis and rem are aggregated over them. 1 is
    /// the paper's single evaluation, bit for bit.
    pub replicates: usize,
    /// Half-width of the uniform joint-speed perturbation of a replicate (rad/s).
    pub replicate_joint_speed: f64,
    /// Seed of the perturbations (replicate k draws the same for every robot).
    pub replicate_seed: u64,
    /// How replicates are combined: `median` of dis and of rem, or `worst` (smallest dis,
    /// largest rem).
    pub aggregate: Aggregate,
}

/// How the replicates of a robust evaluation are combined into dis and rem.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Aggregate {
    #[default]
    Median,
    Worst,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            settle_time: 2.0,
            duration: 10.0,
            target_distance: 1.0,
            penalty_below: 0.20,
            penalty_factor: 1.5,
            failure_modes: vec![FailureMode::Passive],
            failure_joints: JointChoice::All,
            weak_factor: 0.5,
            pairs: false,
            pairs_max_joints: 8,
            pairs_sample: 28,
            pairs_seed: 0,
            max_com_drop: None,
            replicates: 1,
            replicate_joint_speed: 1e-3,
            replicate_seed: 0,
            aggregate: Aggregate::Median,
        }
    }
}

impl EvalConfig {
    pub fn failure_set(&self) -> FailureSet {
        FailureSet {
            modes: self.failure_modes.clone(),
            joints: self.failure_joints.clone(),
            pairs: self.pairs,
            pairs_max_joints: self.pairs_max_joints,
            pairs_sample: self.pairs_sample,
            pairs_seed: self.pairs_seed,
        }
    }

    /// The joint-speed perturbation that starts every run of replicate `k` (none for the
    /// nominal replicate 0): a uniform draw in ±`replicate_joint_speed` per joint, from a
    /// generator seeded by (`replicate_seed`, k), so replicate k perturbs every robot alike.
    pub fn replicate_speeds(&self, k: usize, joints: usize) -> Vec<f64> {
        use rand::{Rng, SeedableRng};
        if k == 0 {
            return vec![];
        }
        let seed = self.replicate_seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let w = self.replicate_joint_speed;
        (0..joints)
            .map(|_| rng.random_range(-1.0..=1.0) * w)
            .collect()
    }

    pub fn objective_params(&self) -> ObjectiveParams {
        ObjectiveParams {
            target_distance: self.target_distance,
            penalty_below: self.penalty_below,
            penalty_factor: self.penalty_factor,
        }
    }
}

/// A flag that abandons an evaluation in flight (Ctrl-C in a program driving a run): once
/// it is set, every run not yet started is skipped and comes out unstable, noted
/// "cancelled", so the evaluation ends as soon as the runs in flight do. Such results mean
/// nothing: [`crate::experiment::Run`] throws the generation away. It is no part of what
/// the protocol computes: every `Cancel` equals every other.
#[derive(Clone, Debug, Default)]
pub struct Cancel(Option<std::sync::Arc<std::sync::atomic::AtomicBool>>);

impl Cancel {
    /// Abandons the evaluation once `flag` is set.
    pub fn on(flag: std::sync::Arc<std::sync::atomic::AtomicBool>) -> Cancel {
        Cancel(Some(flag))
    }

    /// Whether the evaluation is to be abandoned.
    pub fn is_set(&self) -> bool {
        self.0
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::SeqCst))
    }
}

impl PartialEq for Cancel {
    fn eq(&self, _: &Cancel) -> bool {
        true
    }
}

/// Everything the protocol needs: three config sections and the task, which says which
/// damaged runs to simulate and how runs become objectives (`crate::task`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Protocol {
    pub physics: PhysicsConfig,
    /// The ground every run is on (config `[environment]`).
    pub ground: std::sync::Arc<modevo_model::terrain::Ground>,
    pub control: ControlConfig,
    pub eval: EvalConfig,
    pub task: TaskRef,
    /// The engine experiments, studies and recovery simulate in (MuJoCo 2.2 by default;
    /// evaluation functions take a backend of their own and ignore it).
    pub engine: modevo_sim::Engine,
    /// Abandons the evaluation when set (never, by default).
    pub cancel: Cancel,
}

impl Protocol {
    /// Why `backend` cannot run this protocol (a failure mode it does not simulate), as a
    /// sentence naming the config field; None if it can. Without this check every robot
    /// would come out unstable, its note the only hint.
    pub fn unsupported_by<B: Backend>(&self, backend: &B) -> Option<String> {
        (self.eval.failure_modes.contains(&FailureMode::Locked) && !backend.locks_joints()).then(
            || {
                format!(
                    "evaluation.failure_modes: \"locked\" cannot run in {}: it does not support locked joints (use \"passive\", \"weak\", \"limb_loss\" or \"sensor_loss\")",
                    backend.name()
                )
            },
        )
    }

    /// The damaged runs of a robot with `joints` joints, in the task's order (none
    /// without joints: it cannot move: docs/export.md, "The protocol").
    pub fn failures(&self, joints: usize) -> Vec<Failure> {
        if joints == 0 {
            return vec![];
        }
        self.task.failures(joints, &self.eval.failure_set())
    }

    /// This protocol with the task robots are measured under damage with afterwards
    /// (`Task::damage_measure`: the paper's for `damage_blind`; itself otherwise).
    pub fn for_damage(mut self) -> Protocol {
        if let Some(t) = self.task.damage_measure() {
            self.task = t;
        }
        self
    }

    pub fn limits(&self) -> MotorLimits {
        MotorLimits {
            torque_limit: self.physics.torque_limit,
            max_joint_speed: self.physics.max_joint_speed,
        }
    }
}

/// One robot to evaluate: its genome (controllers) and developed body.
#[derive(Clone, Debug)]
pub struct Robot {
    pub genome: Genome,
    pub body: Phenotype,
}

impl Robot {
    /// Develops `genome` into its robot.
    pub fn develop(genome: &Genome, dev: &modevo_model::phenotype::DevelopConfig) -> Robot {
        Robot {
            genome: genome.clone(),
            body: modevo_model::phenotype::develop(genome, dev),
        }
    }

    /// What the simulation of this robot depends on, and nothing else: the developed body
    /// (every module's pose, size, mass and tree links, every joint) and the controllers it
    /// expresses (each module's MLP and sensor slots, the global MLP, the frequency range),
    /// floats by their bits. Two robots with equal keys have equal evaluations under any
    /// protocol; genome parts that develop into nothing (unreachable nodes, edges pruned
    /// or beyond the recursion limits) do not enter it.
    pub fn sim_key(&self) -> SimKey {
        let mut k = Vec::with_capacity(64 * self.body.modules.len());
        let vec3 = |k: &mut Vec<u64>, v: &nalgebra::Vector3<f64>| {
            k.extend(v.iter().map(|x| x.to_bits()));
        };
        let opt = |o: Option<usize>| o.map_or(u64::MAX, |x| x as u64);
        k.push(self.body.modules.len() as u64);
        for m in &self.body.modules {
            k.push(opt(m.parent));
            k.push(m.children.len() as u64);
            k.extend(m.children.iter().map(|&c| c as u64));
            vec3(&mut k, &m.position);
            k.extend(m.rotation.coords.iter().map(|x| x.to_bits()));
            vec3(&mut k, &m.half_size);
            k.push(m.mass.to_bits());
            k.push(opt(m.joint));
            k.push(m.depth as u64);
            k.push(u64::from(m.reflected));
            let node = &self.genome.nodes[m.node];
            k.extend(node.sensors.iter().map(|&c| c as u64));
            mlp_key(&mut k, &node.controller);
        }
        k.push(self.body.joints.len() as u64);
        for j in &self.body.joints {
            k.push(j.parent as u64);
            k.push(j.child as u64);
            vec3(&mut k, &j.anchor);
            vec3(&mut k, &j.axis);
            k.push(j.range.to_bits());
        }
        mlp_key(&mut k, &self.genome.global);
        k.extend(self.genome.freq_range.iter().map(|x| x.to_bits()));
        SimKey(k)
    }
}

fn mlp_key(k: &mut Vec<u64>, mlp: &modevo_model::genome::Mlp) {
    k.push(mlp.layers.len() as u64);
    for l in &mlp.layers {
        k.push(l.inputs as u64);
        k.push(l.outputs as u64);
        k.extend(l.weights.iter().chain(&l.biases).map(|x| x.to_bits()));
    }
}

/// A canonical form of what a robot's simulation sees ([`Robot::sim_key`]): the key of
/// phenotype-level reuse and of duplicate elimination.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct SimKey(Vec<u64>);

/// The result of evaluating one robot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    pub dis: f64,
    pub rem: f64,
    /// Centre of mass (x, y) after settling: i of Eq. 1.
    pub start: [f64; 2],
    /// Centre of mass (x, y) at the end of the intact run: f of Eq. 1.
    pub intact_final: [f64; 2],
    /// Unit direction of the intact run.
    pub direction: [f64; 2],
    pub target: [f64; 2],
    pub failures: Vec<FailureOutcome>,
    /// False when any run blew up, or when the opt-in `max_com_drop` guard caught a fall;
    /// dis and rem are then the worst values and `note` says why.
    pub stable: bool,
    /// Why the robot is unstable or could not be simulated, if so.
    pub note: Option<String>,
    /// Summed wall time of this robot's runs (s): informational, never compared.
    pub wall_time_s: f64,
    /// False for an offspring whose evaluation racing stopped early (docs/decisions.md,
    /// "Racing"): `dis` and `rem` are its bound (dis exact without replicates, rem a lower
    /// bound), `failures` the nominal runs done. Such
    /// an evaluation never survives selection, so it never reaches a file, a front or an
    /// export; complete evaluations omit the field.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub complete: bool,
    /// With `evaluation.replicates` > 1: each replicate's outcome (0 = nominal); dis and
    /// rem above are their aggregate, the positions and failures are the nominal run's.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub replicates: Vec<Replicate>,
}

/// One replicate of a robust evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Replicate {
    pub dis: f64,
    pub rem: f64,
    /// Smallest forward progress over the failure runs (dis if there are none).
    pub worst_progress: f64,
    pub stable: bool,
}

impl Evaluation {
    /// Whether the robot came to rest, so that `start` is where it did: always for a valid
    /// robot; for an invalid one, when a run blew up or the toppling guard caught it (its
    /// note names the run or says "toppled", after "replicate k: " where a replicate
    /// decided), not the drop and settle.
    pub fn settled(&self) -> bool {
        if self.stable {
            return true;
        }
        let Some(n) = self.note.as_deref() else {
            return false;
        };
        // An invalid replicate's note is "replicate k: <the run's note>" (`aggregate`).
        let n = match n.strip_prefix("replicate ") {
            Some(rest) => rest.split_once(": ").map_or(n, |(_, why)| why),
            None => n,
        };
        // Notes before the specified format named the run as `Intact` or `Damaged(…)`.
        n.starts_with("toppled")
            || n.contains(" run unstable")
            || n.contains(" run failed")
            || ["Intact", "Damaged"].iter().any(|k| n.starts_with(k))
    }

    /// Smallest forward progress over the failure runs, capped at the intact distance
    /// (so worst progress / dis ≤ 1): the paper's red curves, as the reports and
    /// generations.csv give them (docs/report.md).
    pub fn worst_progress(&self) -> f64 {
        self.worst_failure_progress().min(self.dis)
    }

    /// Smallest forward progress over the failure runs, not capped (the intact distance
    /// if there are none): what crossval compares between engines and each replicate
    /// records.
    pub fn worst_failure_progress(&self) -> f64 {
        self.failures
            .iter()
            .map(|f| f.progress)
            .reduce(f64::min)
            .unwrap_or(self.dis)
    }
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

/// The evaluation of an invalid robot: the task's invalid objectives, and why.
fn worst(note: String, p: &Protocol) -> Evaluation {
    let [dis, rem] = p.task.invalid();
    Evaluation {
        dis,
        rem,
        start: [0.0; 2],
        intact_final: [0.0; 2],
        direction: [1.0, 0.0],
        target: [0.0; 2],
        failures: vec![],
        stable: false,
        note: Some(note),
        wall_time_s: 0.0,
        complete: true,
        replicates: vec![],
    }
}

/// Evaluates robots in parallel on the current rayon pool. With `record`, also returns
/// each run's centre-of-mass trajectory (intact first, then joint 0, 1, ...). A run that
/// could not be simulated leaves no trajectory, so the list may be shorter than the runs:
/// [`evaluate_with_runs`] says which run each one is.
pub fn evaluate_with<B: Backend>(
    backend: &B,
    robots: &[Robot],
    p: &Protocol,
    record: bool,
) -> Vec<(Evaluation, Vec<Trajectory>)> {
    evaluate_runs(backend, robots, p, record)
        .0
        .into_iter()
        .map(|(e, t)| (e, t.into_iter().map(|(_, t)| t).collect()))
        .collect()
}

/// [`evaluate_with`], every trajectory with the run it belongs to (the nominal replicate's
/// runs, in the protocol's order). The runs are the protocol's whether or not the robot is
/// valid: an invalid robot's evaluation has no `failures`, its trajectories still name
/// their runs.
pub fn evaluate_with_runs<B: Backend>(
    backend: &B,
    robots: &[Robot],
    p: &Protocol,
    record: bool,
) -> Vec<(Evaluation, Vec<RunPath>)> {
    evaluate_runs(backend, robots, p, record).0
}

/// [`evaluate_with_runs`], and how many intact and failure runs it simulated.
fn evaluate_runs<B: Backend>(
    backend: &B,
    robots: &[Robot],
    p: &Protocol,
    record: bool,
) -> (Vec<(Evaluation, Vec<RunPath>)>, usize) {
    // Phase 1: drop and settle every robot.
    let settled: Vec<Result<Settled<B::World>, String>> = robots
        .par_iter()
        .map(|r| settle(backend, &r.body, p))
        .collect();
    // Phase 2: every (robot, replicate, run) triple. Jointless robots need no run
    // (docs/export.md, "The protocol").
    let reps = p.eval.replicates.max(1);
    let tasks: Vec<(usize, usize, RunKind)> = settled
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.as_ref().ok().map(|s| (i, s.joints)))
        .filter(|&(_, joints)| joints > 0)
        .flat_map(|(i, joints)| {
            let kinds: Vec<RunKind> = std::iter::once(RunKind::Intact)
                .chain(p.failures(joints).into_iter().map(RunKind::Damaged))
                .collect();
            (0..reps).flat_map(move |k| kinds.clone().into_iter().map(move |kind| (i, k, kind)))
        })
        .collect();
    let speeds: Vec<Vec<Vec<f64>>> = settled
        .iter()
        .map(|s| {
            let joints = s.as_ref().map_or(0, |s| s.joints);
            (0..reps)
                .map(|k| p.eval.replicate_speeds(k, joints))
                .collect()
        })
        .collect();
    let outcomes: Vec<RunOutcome> = tasks
        .par_iter()
        .map(|(i, k, kind)| {
            let s = settled[*i].as_ref().expect("tasks only for settled robots");
            // Only the nominal runs are recorded.
            runner::run(
                backend,
                s,
                &robots[*i],
                p,
                kind,
                &speeds[*i][*k],
                record && *k == 0,
            )
        })
        .collect();
    let runs = tasks.len();
    // Gather in task order.
    let mut per_robot: Vec<Vec<Vec<(RunKind, RunOutcome)>>> = robots
        .iter()
        .map(|_| (0..reps).map(|_| Vec::new()).collect())
        .collect();
    for ((i, k, kind), o) in tasks.into_iter().zip(outcomes) {
        per_robot[i][k].push((kind, o));
    }
    let evaluations = settled
        .into_iter()
        .zip(per_robot)
        .map(|(s, replicates)| match s {
            Ok(s) => {
                let mut done = replicates.into_iter().map(|runs| finish(&s, runs, p));
                let (nominal, trajectories) = done.next().expect("at least one replicate");
                let others: Vec<Evaluation> = done.map(|(e, _)| e).collect();
                (aggregate(nominal, others, p), trajectories)
            }
            Err(note) => (worst(note, p), vec![]),
        })
        .collect();
    (evaluations, runs)
}

/// Combines the nominal evaluation with its perturbed replicates (none: the nominal one,
/// untouched). The positions and failures stay the nominal run's; dis and rem become the
/// aggregate, or the worst values when any replicate was invalid (blew up, toppled).
fn aggregate(nominal: Evaluation, others: Vec<Evaluation>, p: &Protocol) -> Evaluation {
    if others.is_empty() {
        return nominal;
    }
    let all: Vec<&Evaluation> = std::iter::once(&nominal).chain(&others).collect();
    let summary: Vec<Replicate> = all
        .iter()
        .map(|e| Replicate {
            dis: e.dis,
            rem: e.rem,
            worst_progress: e.worst_failure_progress(),
            stable: e.stable,
        })
        .collect();
    let invalid = all.iter().position(|e| !e.stable);
    let mut e = match invalid {
        Some(k) => {
            let mut e = all[k].clone();
            e.note = e.note.map(|n| format!("replicate {k}: {n}"));
            e
        }
        None => {
            let [d, r] = combine(all.iter().map(|e| [e.dis, e.rem]), p);
            Evaluation {
                dis: d,
                rem: r,
                ..nominal.clone()
            }
        }
    };
    e.wall_time_s = all.iter().map(|e| e.wall_time_s).sum();
    e.replicates = summary;
    e
}

/// The aggregate objectives of the replicates' objectives: per objective the median, or
/// the worst in the task's sense (the smallest dis and the largest rem for the paper).
/// Both aggregates are monotone in every argument, so the aggregate of bounds is a bound
/// of the aggregate: racing relies on it (race.rs).
fn combine(points: impl Iterator<Item = [f64; 2]>, p: &Protocol) -> [f64; 2] {
    let (a, b): (Vec<f64>, Vec<f64>) = points.map(|[a, b]| (a, b)).unzip();
    let senses = p.task.senses();
    let one = |v: Vec<f64>, sense: Sense| match p.eval.aggregate {
        Aggregate::Median => modevo_stats::median(&v),
        Aggregate::Worst => match sense {
            Sense::Maximize => v.into_iter().fold(f64::INFINITY, f64::min),
            Sense::Minimize => v.into_iter().fold(f64::NEG_INFINITY, f64::max),
        },
    };
    [one(a, senses[0]), one(b, senses[1])]
}

/// The evaluation of a settled robot from all its runs (intact first, then every failure
/// of the configured set in its order), with the runs' trajectories when they were kept,
/// each with the run it belongs to.
fn finish<W: World>(
    s: &Settled<W>,
    runs: Vec<(RunKind, RunOutcome)>,
    p: &Protocol,
) -> (Evaluation, Vec<RunPath>) {
    let params = p.eval.objective_params();
    let i = [s.start[0], s.start[1]];
    if runs.is_empty() {
        // No joint: the robot cannot move (docs/export.md, "The protocol").
        let m = Measured {
            start: i,
            intact: i,
            failures: vec![],
            pending: 0,
        };
        let o = p.task.score(&m, &params);
        let e = Evaluation {
            dis: o.dis,
            rem: o.rem,
            start: i,
            intact_final: i,
            direction: o.direction,
            target: o.target,
            failures: vec![],
            stable: true,
            note: None,
            wall_time_s: 0.0,
            complete: true,
            replicates: vec![],
        };
        return (e, vec![]);
    }
    let f = xy(&runs[0].1);
    let m = Measured {
        start: i,
        intact: f,
        failures: runs[1..]
            .iter()
            .filter_map(|(kind, r)| kind.failure().map(|fail| (fail, xy(r))))
            .collect(),
        pending: 0,
    };
    let mut o = p.task.score(&m, &params);
    for (fo, (fail, _)) in o.failures.iter_mut().zip(&m.failures) {
        fo.label(fail);
    }
    let stable = runs.iter().all(|(_, r)| r.stable);
    let note = runs.iter().find_map(|(_, r)| r.note.clone());
    let wall = runs.iter().map(|(_, r)| r.seconds).sum();
    let invalid = if !stable {
        // Positions after a blow-up mean nothing (and may be NaN): worst values only.
        Some(note.clone().unwrap_or_default())
    } else {
        toppled(s, &runs[0].1, p)
    };
    let trajectories = runs
        .into_iter()
        .filter_map(|(kind, r)| r.trajectory.map(|t| (kind, t)))
        .collect();
    if let Some(why) = invalid {
        let mut e = worst(why, p);
        e.start = i;
        e.wall_time_s = wall;
        return (e, trajectories);
    }
    let e = Evaluation {
        dis: o.dis,
        rem: o.rem,
        start: i,
        intact_final: f,
        direction: o.direction,
        target: o.target,
        failures: o.failures,
        stable,
        note,
        wall_time_s: wall,
        complete: true,
        replicates: vec![],
    };
    (e, trajectories)
}

/// The opt-in toppling guard: a fall is not locomotion. `Some(why)` when the intact run's
/// centre of mass ended more than `evaluation.max_com_drop` lower above the ground under it
/// than it started: its height over the ground's surface at its own (x, y), so that walking
/// down a slope or off a step is not a fall (on flat ground: world z, bit for bit).
fn toppled<W: World>(s: &Settled<W>, intact: &RunOutcome, p: &Protocol) -> Option<String> {
    let above = |c: &[f64; 3]| c[2] - p.ground.height_at(c[0], c[1]);
    let drop = above(&s.start) - above(&intact.final_com);
    p.eval.max_com_drop.filter(|&d| drop > d).map(|d| {
        format!(
            "toppled: the centre of mass dropped {drop:.3} m in the intact run \
             (evaluation.max_com_drop = {d} m)"
        )
    })
}

/// How many intact and failure runs the protocol simulates for `robot`, whose evaluation
/// is `e`: none without joints or when it could not be settled (then `e` is invalid and
/// its note is the settle's, not a run's), else one intact run and one per failure, in
/// every replicate.
pub fn runs_of(robot: &Robot, e: &Evaluation, p: &Protocol) -> usize {
    let joints = robot.body.joints.len();
    if joints == 0 || !e.settled() {
        0
    } else {
        p.eval.replicates.max(1) * (1 + p.failures(joints).len())
    }
}

/// Evaluates robots in parallel (see [`evaluate_with`]), without trajectories.
pub fn evaluate<B: Backend>(backend: &B, robots: &[Robot], p: &Protocol) -> Vec<Evaluation> {
    evaluate_counted(backend, robots, p).0
}

/// [`evaluate`], and how many intact and failure runs it simulated.
pub fn evaluate_counted<B: Backend>(
    backend: &B,
    robots: &[Robot],
    p: &Protocol,
) -> (Vec<Evaluation>, usize) {
    let (results, runs) = evaluate_runs(backend, robots, p, false);
    (results.into_iter().map(|(e, _)| e).collect(), runs)
}
