//! The evaluation protocol (paper §3.2, DESIGN §5): drop, passive settle, snapshot, then
//! the intact run and one run per single-joint failure, all from the same snapshot.
//!
//! Every (robot, run) pair is an independent task scheduled on the current rayon pool;
//! results are gathered in a fixed order, so they do not depend on the thread count.

pub mod objectives;

pub use objectives::{objectives, FailureOutcome, ObjectiveParams, Objectives};

use crate::control::{ControlConfig, Controller, ModuleReading, MotorLimits};
use crate::genome::Genome;
use crate::phenotype::Phenotype;
use crate::physics::PhysicsConfig;
use crate::sim::{Backend, SimError, World};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// rem given to a robot whose simulation blew up (worse than any stable robot's).
pub const UNSTABLE_REM: f64 = 1e9;

/// What a failed joint does (config `evaluation.failure_mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FailureMode {
    /// The paper's: the motor gives zero torque; the joint keeps its damping and friction.
    #[default]
    Passive,
}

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
    pub failure_mode: FailureMode,
}

impl Default for EvalConfig {
    fn default() -> Self {
        EvalConfig {
            settle_time: 2.0,
            duration: 10.0,
            target_distance: 1.0,
            penalty_below: 0.20,
            penalty_factor: 1.5,
            failure_mode: FailureMode::Passive,
        }
    }
}

impl EvalConfig {
    pub fn objective_params(&self) -> ObjectiveParams {
        ObjectiveParams {
            target_distance: self.target_distance,
            penalty_below: self.penalty_below,
            penalty_factor: self.penalty_factor,
        }
    }
}

/// Everything the protocol needs, from the three config sections.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Protocol {
    pub physics: PhysicsConfig,
    pub control: ControlConfig,
    pub eval: EvalConfig,
}

impl Protocol {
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
    /// False when any run blew up; dis and rem are then the worst values.
    pub stable: bool,
    /// Why the robot is unstable or could not be simulated, if so.
    pub note: Option<String>,
    /// Summed wall time of this robot's runs (s): informational, never compared.
    pub wall_time_s: f64,
}

/// Centre-of-mass samples (t, x, y, z) of one run.
pub type Trajectory = Vec<[f64; 4]>;

/// Which run of a robot: the intact one or one with joint `j` failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunKind {
    Intact,
    Failed(usize),
}

struct RunOutcome {
    final_com: [f64; 3],
    stable: bool,
    note: Option<String>,
    seconds: f64,
    trajectory: Option<Trajectory>,
}

/// Steps a world for `duration` seconds under the controller, joint `failed` (if any)
/// getting zero motor torque. `on_step(world, torques)` is called after every physics step
/// with the torques that step applied. Returns false if the world became unstable.
/// Buffers are allocated once per run, never per step.
pub fn drive<W: World>(
    world: &mut W,
    ctrl: &mut Controller,
    failed: Option<usize>,
    duration: f64,
    control_rate: f64,
    mut on_step: impl FnMut(&W, &[f64]),
) -> Result<bool, SimError> {
    let dt = world.timestep();
    let steps = (duration / dt).round() as usize;
    let every = ((1.0 / (control_rate * dt)).round() as usize).max(1);
    let mut readings = vec![ModuleReading::default(); world.modules()];
    let mut speeds = vec![0.0; world.joints()];
    let mut torques = vec![0.0; world.joints()];
    let mut inv_inertia = vec![0.0; world.joints()];
    for s in 0..steps {
        if s % every == 0 {
            world.read_sensors(&mut readings);
            world.joint_inverse_inertias(&mut inv_inertia);
            ctrl.tick(&readings);
        }
        world.joint_speeds(&mut speeds);
        for (j, t) in torques.iter_mut().enumerate() {
            *t = if failed == Some(j) {
                0.0
            } else {
                ctrl.torque(j + 1, speeds[j], inv_inertia[j], dt)
            };
        }
        world.set_torques(&torques);
        world.step()?;
        ctrl.advance(dt);
        on_step(world, &torques);
        if world.unstable() {
            return Ok(false);
        }
    }
    Ok(true)
}

/// Samples of the centre of mass every `every` steps, times relative to the run start.
fn recorder<W: World>(t0: f64, every: usize, out: &mut Trajectory) -> impl FnMut(&W, &[f64]) + '_ {
    let mut n = 0usize;
    move |w: &W, _| {
        n += 1;
        if n % every == 0 {
            let c = w.com();
            out.push([w.time() - t0, c[0], c[1], c[2]]);
        }
    }
}

/// A robot after the drop and the passive settle.
struct Settled<W: World> {
    snapshot: W::Snapshot,
    start: [f64; 3],
    runs: usize,
}

fn settle<B: Backend>(
    backend: &B,
    robot: &Robot,
    p: &Protocol,
) -> Result<Settled<B::World>, String> {
    let mut world = backend
        .build(&robot.body, &p.physics)
        .map_err(|e| e.to_string())?;
    world.reset();
    let zeros = vec![0.0; world.joints()];
    world.set_torques(&zeros);
    let steps = (p.eval.settle_time / world.timestep()).round() as usize;
    for _ in 0..steps {
        world.step().map_err(|e| e.to_string())?;
        if world.unstable() {
            return Err("unstable while settling".into());
        }
    }
    Ok(Settled {
        snapshot: world.snapshot().map_err(|e| e.to_string())?,
        start: world.com(),
        runs: 1 + world.joints(),
    })
}

fn run_task<W: World>(
    snap: &W::Snapshot,
    robot: &Robot,
    p: &Protocol,
    kind: RunKind,
    record: bool,
) -> RunOutcome {
    let t = Instant::now();
    let result = W::fork(snap).and_then(|mut world| {
        let mut ctrl = Controller::new(&robot.genome, &robot.body, p.limits(), &p.control);
        let failed = match kind {
            RunKind::Intact => None,
            RunKind::Failed(j) => Some(j),
        };
        let (d, rate) = (p.eval.duration, p.control.rate);
        if record {
            let every = ((1.0 / (rate * world.timestep())).round() as usize).max(1);
            let c = world.com();
            let mut traj = vec![[0.0, c[0], c[1], c[2]]];
            let t0 = world.time();
            let stable = drive(
                &mut world,
                &mut ctrl,
                failed,
                d,
                rate,
                recorder(t0, every, &mut traj),
            )?;
            Ok((world.com(), stable, Some(traj)))
        } else {
            let stable = drive(&mut world, &mut ctrl, failed, d, rate, |_, _| {})?;
            Ok((world.com(), stable, None))
        }
    });
    let seconds = t.elapsed().as_secs_f64();
    match result {
        Ok((final_com, stable, trajectory)) => RunOutcome {
            final_com,
            stable,
            note: (!stable).then(|| format!("{kind:?} run unstable")),
            seconds,
            trajectory,
        },
        Err(e) => RunOutcome {
            final_com: [f64::NAN; 3],
            stable: false,
            note: Some(format!("{kind:?} run failed: {e}")),
            seconds,
            trajectory: None,
        },
    }
}

fn worst(note: String) -> Evaluation {
    Evaluation {
        dis: 0.0,
        rem: UNSTABLE_REM,
        start: [0.0; 2],
        intact_final: [0.0; 2],
        direction: [1.0, 0.0],
        target: [0.0; 2],
        failures: vec![],
        stable: false,
        note: Some(note),
        wall_time_s: 0.0,
    }
}

/// Evaluates robots in parallel on the current rayon pool. With `record`, also returns
/// each run's centre-of-mass trajectory (intact first, then joint 0, 1, ...).
pub fn evaluate_with<B: Backend>(
    backend: &B,
    robots: &[Robot],
    p: &Protocol,
    record: bool,
) -> Vec<(Evaluation, Vec<Trajectory>)> {
    // Phase 1: drop and settle every robot.
    let settled: Vec<Result<Settled<B::World>, String>> =
        robots.par_iter().map(|r| settle(backend, r, p)).collect();
    // Phase 2: every (robot, run) pair. Jointless robots need no run (DESIGN §5.6).
    let tasks: Vec<(usize, RunKind)> = settled
        .iter()
        .enumerate()
        .filter_map(|(i, s)| s.as_ref().ok().map(|s| (i, s.runs)))
        .filter(|&(_, runs)| runs > 1)
        .flat_map(|(i, runs)| {
            std::iter::once((i, RunKind::Intact))
                .chain((0..runs - 1).map(move |j| (i, RunKind::Failed(j))))
        })
        .collect();
    let outcomes: Vec<RunOutcome> = tasks
        .par_iter()
        .map(|&(i, kind)| {
            let s = settled[i].as_ref().expect("tasks only for settled robots");
            run_task::<B::World>(&s.snapshot, &robots[i], p, kind, record)
        })
        .collect();
    // Gather in task order.
    let mut per_robot: Vec<Vec<RunOutcome>> = robots.iter().map(|_| Vec::new()).collect();
    for ((i, _), o) in tasks.iter().zip(outcomes) {
        per_robot[*i].push(o);
    }
    let params = p.eval.objective_params();
    settled
        .into_iter()
        .zip(per_robot)
        .map(|(s, runs)| {
            let s = match s {
                Ok(s) => s,
                Err(note) => return (worst(note), vec![]),
            };
            let i = [s.start[0], s.start[1]];
            if runs.is_empty() {
                // No joint: the robot cannot move (DESIGN §5.6).
                let o = objectives(i, i, &[], &params);
                let e = Evaluation {
                    dis: 0.0,
                    rem: o.rem,
                    start: i,
                    intact_final: i,
                    direction: o.direction,
                    target: o.target,
                    failures: vec![],
                    stable: true,
                    note: None,
                    wall_time_s: 0.0,
                };
                return (e, vec![]);
            }
            let xy = |r: &RunOutcome| [r.final_com[0], r.final_com[1]];
            let f = xy(&runs[0]);
            let ends: Vec<[f64; 2]> = runs[1..].iter().map(xy).collect();
            let o = objectives(i, f, &ends, &params);
            let stable = runs.iter().all(|r| r.stable);
            let note = runs.iter().find_map(|r| r.note.clone());
            let wall = runs.iter().map(|r| r.seconds).sum();
            let trajectories = runs.into_iter().filter_map(|r| r.trajectory).collect();
            if !stable {
                // Positions after a blow-up mean nothing (and may be NaN): worst values only.
                let mut e = worst(note.unwrap_or_default());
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
            };
            (e, trajectories)
        })
        .collect()
}

/// Evaluates robots in parallel (see [`evaluate_with`]), without trajectories.
pub fn evaluate<B: Backend>(backend: &B, robots: &[Robot], p: &Protocol) -> Vec<Evaluation> {
    evaluate_with(backend, robots, p, false)
        .into_iter()
        .map(|(e, _)| e)
        .collect()
}
