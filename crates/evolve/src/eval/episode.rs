//! Step-level runs of the evaluation protocol (docs/python.md, "The Gymnasium
//! environment"): an [`Episode`] is one run of a robot — intact, or under one failure —
//! that an outside policy drives one control period at a time, observe → act → step.
//!
//! Development, drop, passive settle, snapshot and the damage are exactly the protocol's
//! (`run_task`): the intact run and the controller-side damage (passive, weak,
//! sensor_loss) fork the settled snapshot, `locked` forks it into the model with the joints
//! welded at their snapshot angles, `limb_loss` builds and settles the reduced body and
//! measures its displacement from its own settled start. A period is what `drive` does
//! between two controller ticks: the sensors are read (blind modules zeroed) and the
//! joints' inverse inertias taken at its first physics step, then every physics step reads
//! the joint speeds and applies the commands. With [`ControllerPolicy`] (modevo's own
//! controller) as the policy the physics sees exactly the torques `drive` gives it, so the
//! final positions, dis and every failure's progress are `evaluate`'s bit for bit.

use super::runner::{self, damaged, settle, start_run, RunKind, RunOutcome, Settled};
use super::{Damage, Failure, FailureMode, Measured, Objectives, Protocol, Robot};
use modevo_model::control::{cap_for_step, motor_torque, Controller, ModuleReading, MotorLimits};
use modevo_model::genome::SENSOR_SLOTS;
use modevo_model::phenotype::Phenotype;
use modevo_sim::{Backend, World};

/// Raw readings per module in an observation: joint angle, speed, torque, gravity (3),
/// linear velocity (3), angular velocity (3), touch.
pub const RAW_READINGS: usize = 13;

/// Values per module in an observation: the module's [`SENSOR_SLOTS`] sensor slots as its
/// MLP sees them, then its [`RAW_READINGS`] raw readings.
pub const MODULE_OBSERVATION: usize = SENSOR_SLOTS + RAW_READINGS;

/// Values after the modules in an observation: the time since the run started (s) and the
/// centre of mass (x, y, z) relative to the settled start (m).
pub const GLOBAL_OBSERVATION: usize = 4;

/// Why an episode cannot be made or stepped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct EpisodeError(pub String);

fn fail<T>(why: impl Into<String>) -> Result<T, EpisodeError> {
    Err(EpisodeError(why.into()))
}

/// How the numbers of an action become joint torques.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Actuation {
    /// Motor commands before the speed–torque law (N·m): every physics step, the command
    /// goes through the law, the clamp to ±τ_max and the one-step speed cap at the joint's
    /// current speed, as modevo's controller's sine does (`Controller::torque`).
    #[default]
    Command,
    /// Torques after the law (N·m), applied as they are (clamped to ±τ_max).
    Torque,
}

/// What one [`Episode::step`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct StepOutcome {
    /// Forward progress of this period (m): the centre of mass's displacement in the floor
    /// plane along [`Episode::heading`].
    pub reward: f64,
    /// The run blew up (or a physics call failed): the episode is over, its positions mean
    /// nothing.
    pub terminated: bool,
    /// The run reached `evaluation.duration`.
    pub truncated: bool,
}

/// Where a run ended, measured as `evaluate` measures it.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeOutcome {
    /// The settled centre of mass (x, y) of the intact robot: i of Eq. 1.
    pub start: [f64; 2],
    /// The centre of mass (x, y, z) now (for limb loss relative to the intact start, as
    /// `evaluate` reports it).
    pub com: [f64; 3],
    /// |f − i| (m): Eq. 1 for this run's end.
    pub dis: f64,
    /// Forward progress (f − i)·d along the direction d of modevo's controller's intact run
    /// (m), and the distance to its target |o − f| before any penalty (m): a failure's
    /// `progress` and `rem` in `evaluate`. None when that intact run blew up.
    pub progress: Option<f64>,
    pub rem: Option<f64>,
    /// The direction d of modevo's controller's intact run (+x when it did not move or
    /// blew up).
    pub direction: [f64; 2],
    /// False once the run blew up or a physics call failed.
    pub stable: bool,
    pub note: Option<String>,
}

/// One run of a robot, driven by an outside policy one control period at a time.
pub struct Episode<B: Backend> {
    backend: B,
    robot: Robot,
    protocol: Protocol,
    failure: Option<Failure>,
    settled: Settled<B::World>,
    /// The simulated body (the reduced one under limb loss).
    body: Phenotype,
    damage: Damage,
    /// Intact end (x, y) of modevo's own controller (None: that run blew up).
    reference: Option<[f64; 2]>,
    direction: [f64; 2],
    heading: [f64; 2],
    limits: MotorLimits,
    dt: f64,
    steps: usize,
    every: usize,
    // The run.
    world: Option<B::World>,
    own_start: [f64; 3],
    step: usize,
    stable: bool,
    note: Option<String>,
    readings: Vec<ModuleReading>,
    speeds: Vec<f64>,
    torques: Vec<f64>,
    inv_inertia: Vec<f64>,
    applied: Vec<f64>,
}

impl<B: Backend + Clone> Episode<B> {
    /// Develops nothing (`robot` is developed), drops and settles the robot as the
    /// protocol does, runs modevo's own controller's intact run once (its direction is the
    /// paper's forward and the reference of `progress`), and makes the run ready for
    /// [`Episode::reset`]. `failure` None is the intact run; else every joint it names
    /// must exist, once. `heading` is the unit direction of the reward (None: the
    /// reference direction). The nominal protocol only: `evaluation.replicates` and the
    /// `max_com_drop` guard are `evaluate`'s judgement of the whole robot, not of a run.
    pub fn new(
        backend: B,
        robot: Robot,
        protocol: &Protocol,
        failure: Option<Failure>,
        heading: Option<[f64; 2]>,
    ) -> Result<Self, EpisodeError> {
        let p = protocol.clone();
        let joints = robot.body.joints.len();
        if joints == 0 {
            return fail("the robot has no joint: there is nothing to act on");
        }
        if let Some(f) = &failure {
            check_failure(f, joints)?;
            if f.mode == FailureMode::Locked && !backend.locks_joints() {
                return fail(format!(
                    "the {} backend does not support locked joints",
                    backend.name()
                ));
            }
        }
        let settled = settle(&backend, &robot.body, &p).map_err(EpisodeError)?;
        let reference = {
            let o: RunOutcome =
                runner::run(&backend, &settled, &robot, &p, &RunKind::Intact, &[], false);
            (o.stable && o.final_com.iter().all(|x| x.is_finite()))
                .then_some([o.final_com[0], o.final_com[1]])
        };
        let i = [settled.start[0], settled.start[1]];
        let direction = match reference {
            Some(f) => score(&p, i, f, None).direction,
            None => [1.0, 0.0],
        };
        let heading = match heading {
            None => direction,
            Some([x, y]) => {
                let n = (x * x + y * y).sqrt();
                if !(n.is_finite() && n > 0.0) {
                    return fail(format!(
                        "heading ({x}, {y}) must be a finite non-zero vector"
                    ));
                }
                [x / n, y / n]
            }
        };
        let run = prepare(&backend, &robot, &p, failure.as_ref())?;
        let (m, n) = (run.body.modules.len(), run.body.joints.len());
        Ok(Episode {
            limits: p.limits(),
            backend,
            robot,
            protocol: p,
            failure,
            settled,
            body: run.body,
            damage: run.damage,
            reference,
            direction,
            heading,
            dt: run.dt,
            steps: run.steps,
            every: run.every,
            world: None,
            own_start: [0.0; 3],
            step: 0,
            stable: false,
            note: Some("not reset yet".into()),
            readings: vec![ModuleReading::default(); m],
            speeds: vec![0.0; n],
            torques: vec![0.0; n],
            inv_inertia: vec![0.0; n],
            applied: Vec::with_capacity(run.every * n),
        })
    }

    /// Makes the next [`Episode::reset`] start the run under `failure` (None: intact)
    /// instead, keeping the settled robot and the reference run: what [`Episode::new`]
    /// with that failure would make, without settling again.
    pub fn set_failure(&mut self, failure: Option<Failure>) -> Result<(), EpisodeError> {
        let joints = self.robot.body.joints.len();
        if let Some(why) = failure
            .as_ref()
            .and_then(|f| failure_problem(&self.backend, f, joints))
        {
            return fail(why);
        }
        let run = prepare(&self.backend, &self.robot, &self.protocol, failure.as_ref())?;
        let (m, n) = (run.body.modules.len(), run.body.joints.len());
        self.failure = failure;
        self.body = run.body;
        self.damage = run.damage;
        (self.dt, self.steps, self.every) = (run.dt, run.steps, run.every);
        self.world = None;
        self.stable = false;
        self.note = Some("not reset yet".into());
        self.readings = vec![ModuleReading::default(); m];
        self.speeds = vec![0.0; n];
        self.torques = vec![0.0; n];
        self.inv_inertia = vec![0.0; n];
        self.applied = Vec::with_capacity(run.every * n);
        Ok(())
    }

    /// Starts the run anew from the settled robot, damaged as the protocol damages it, and
    /// observes its first tick. Deterministic: every reset starts the same run.
    pub fn reset(&mut self) -> Result<(), EpisodeError> {
        self.world = None;
        let run = start_run(
            &self.backend,
            &self.settled,
            &self.robot.body,
            &self.protocol,
            self.failure.as_ref(),
            &[],
        )
        .map_err(EpisodeError)?;
        let (world, own_start) = (run.world, run.own_start.unwrap_or(self.settled.start));
        self.world = Some(world);
        self.own_start = own_start;
        self.step = 0;
        self.stable = true;
        self.note = None;
        self.applied.clear();
        self.observe();
        Ok(())
    }
}

impl<B: Backend> Episode<B> {
    /// What `drive` does at a controller tick before the controller runs: the sensors (blind
    /// modules zeroed), then the joints' inverse inertias.
    fn observe(&mut self) {
        let w = self.world.as_mut().expect("observe after reset");
        w.read_sensors(&mut self.readings);
        for &m in &self.damage.blind {
            self.readings[m] = ModuleReading::default();
        }
        w.joint_inverse_inertias(&mut self.inv_inertia);
    }

    /// Runs one control period (fewer physics steps at the very end of the run) under
    /// `action`: one command per joint for each of its [`Episode::substeps`] physics steps
    /// (row-major, `substeps × joints`), or one per joint held over the period. A damaged
    /// motor scales the result as in `drive` (passive: exactly 0, weak: × weak_factor).
    pub fn step(
        &mut self,
        action: &[f64],
        actuation: Actuation,
    ) -> Result<StepOutcome, EpisodeError> {
        let n = self.body.joints.len();
        if self.world.is_none() || self.done() {
            return fail("the episode is over (or was never reset): call reset() first");
        }
        let held = action.len() == n;
        if !held && action.len() != self.every * n {
            return fail(format!(
                "the action has {} values; it takes {} × {} (physics steps of a control period × joints), or {} (one per joint, held over the period)",
                action.len(),
                self.every,
                n,
                n
            ));
        }
        if let Some(k) = action.iter().position(|x| !x.is_finite()) {
            return fail(format!("the action's value {k} is {}", action[k]));
        }
        let before = self.position();
        let rows = self.every.min(self.steps - self.step);
        let (limits, dt) = (self.limits, self.dt);
        self.applied.clear();
        let world = self.world.as_mut().expect("checked above");
        for k in 0..rows {
            world.joint_speeds(&mut self.speeds);
            let row = if held { 0 } else { k * n };
            for (j, t) in self.torques.iter_mut().enumerate() {
                let scale = self.damage.torque_scale[j];
                let (u, omega) = (action[row + j], self.speeds[j]);
                *t = if scale == 0.0 {
                    0.0 // exactly zero (never −0.0), as in `drive`
                } else {
                    scale
                        * match actuation {
                            Actuation::Command => cap_for_step(
                                motor_torque(u, omega, &limits),
                                omega,
                                self.inv_inertia[j],
                                dt,
                                &limits,
                            ),
                            Actuation::Torque => u.clamp(-limits.torque_limit, limits.torque_limit),
                        }
                };
            }
            world.set_torques(&self.torques);
            self.step += 1;
            if let Err(e) = world.step() {
                self.stable = false;
                self.note = Some(format!("run failed: {e}"));
                break;
            }
            self.applied.extend_from_slice(&self.torques);
            if world.unstable() {
                self.stable = false;
                self.note = Some("run unstable".into());
                break;
            }
        }
        if self.stable && self.step < self.steps {
            self.observe();
        }
        let after = self.position();
        let reward =
            (after[0] - before[0]) * self.heading[0] + (after[1] - before[1]) * self.heading[1];
        Ok(StepOutcome {
            reward: if reward.is_finite() { reward } else { 0.0 },
            terminated: !self.stable,
            truncated: self.stable && self.step == self.steps,
        })
    }

    /// The centre of mass (x, y, z) as `evaluate` measures it (for limb loss shifted from
    /// the reduced body's own settled start to the intact start).
    pub fn position(&self) -> [f64; 3] {
        let Some(w) = &self.world else {
            return self.settled.start;
        };
        let c = w.com();
        match self.failure.as_ref().map(|f| f.mode) {
            Some(FailureMode::LimbLoss) => {
                [0, 1, 2].map(|k| self.settled.start[k] + c[k] - self.own_start[k])
            }
            _ => c,
        }
    }

    /// The readings of the last tick, as the controller gets them (blind modules zeroed).
    pub fn readings(&self) -> &[ModuleReading] {
        &self.readings
    }

    /// The observation of the last tick (layout: [`MODULE_OBSERVATION`] values per module
    /// of the simulated body, then [`GLOBAL_OBSERVATION`]).
    pub fn observation(&self, out: &mut Vec<f64>) {
        out.clear();
        let scales = &self.protocol.control;
        for (m, r) in self.body.modules.iter().zip(&self.readings) {
            let node = &self.robot.genome.nodes[m.node];
            let range = m.joint.map_or(1.0, |j| self.body.joints[j].range.max(1e-6));
            out.extend(
                node.sensors
                    .iter()
                    .map(|&c| modevo_model::control::normalised(c, r, range, &self.limits, scales)),
            );
            out.extend([r.joint_angle, r.joint_speed, r.joint_torque]);
            out.extend(r.gravity);
            out.extend(r.linvel);
            out.extend(r.angvel);
            out.push(r.touch);
        }
        let c = self.position();
        let s = self.settled.start;
        out.extend([self.time(), c[0] - s[0], c[1] - s[1], c[2] - s[2]]);
    }

    /// Time since the run started (s).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.dt
    }

    /// True once the run reached its duration or blew up.
    pub fn done(&self) -> bool {
        !self.stable || self.step >= self.steps
    }

    /// Where the run stands, measured as `evaluate` measures it.
    pub fn outcome(&self) -> EpisodeOutcome {
        let i = [self.settled.start[0], self.settled.start[1]];
        let com = self.position();
        let f = [com[0], com[1]];
        let dis = score(&self.protocol, i, f, None).dis;
        let failure = self.failure.clone().unwrap_or(Failure {
            mode: FailureMode::Passive,
            joints: vec![0],
        });
        let (progress, rem) = match self.reference {
            Some(r) => {
                let o = score(&self.protocol, i, r, Some((&failure, f)));
                match o.failures.first() {
                    Some(fo) => (Some(fo.progress), Some(fo.rem)),
                    None => (None, None),
                }
            }
            None => (None, None),
        };
        EpisodeOutcome {
            start: i,
            com,
            dis,
            progress,
            rem,
            direction: self.direction,
            stable: self.stable,
            note: self.note.clone(),
        }
    }

    /// The torques the physics got in each physics step of the last period (row-major,
    /// steps × joints).
    pub fn applied_torques(&self) -> &[f64] {
        &self.applied
    }

    /// The simulated body (the reduced one under limb loss).
    pub fn body(&self) -> &Phenotype {
        &self.body
    }

    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    pub fn protocol(&self) -> &Protocol {
        &self.protocol
    }

    pub fn failure(&self) -> Option<&Failure> {
        self.failure.as_ref()
    }

    /// The world of the current run (None before the first reset).
    pub fn world(&self) -> Option<&B::World> {
        self.world.as_ref()
    }

    /// Physics steps per control period.
    pub fn substeps(&self) -> usize {
        self.every
    }

    /// Physics steps of the whole run.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Control periods of the whole run (the last one may be shorter).
    pub fn periods(&self) -> usize {
        self.steps.div_ceil(self.every)
    }

    /// Physics timestep (s).
    pub fn timestep(&self) -> f64 {
        self.dt
    }

    /// The unit direction of the reward.
    pub fn heading(&self) -> [f64; 2] {
        self.heading
    }

    /// The intact end (x, y) of modevo's own controller (None: it blew up).
    pub fn reference(&self) -> Option<[f64; 2]> {
        self.reference
    }

    pub fn limits(&self) -> MotorLimits {
        self.limits
    }

    /// modevo's own controller for this episode's body, as a policy.
    pub fn controller_policy(&self) -> ControllerPolicy {
        ControllerPolicy {
            ctrl: Controller::new(
                &self.robot.genome,
                &self.body,
                self.limits,
                &self.protocol.control,
            ),
            every: self.every,
            dt: self.dt,
            joints: self.body.joints.len(),
        }
    }
}

/// What one run of an [`Episode`] simulates under `failure`: the body, the controller-side
/// damage, the timestep and the step counts.
struct Prepared {
    body: Phenotype,
    damage: Damage,
    dt: f64,
    steps: usize,
    every: usize,
}

/// The run of `robot` under `failure` (None: intact), as `new` and `set_failure` make it.
fn prepare<B: Backend>(
    backend: &B,
    robot: &Robot,
    p: &Protocol,
    failure: Option<&Failure>,
) -> Result<Prepared, EpisodeError> {
    let (body, damage) = damaged(&robot.body, failure, p.eval.weak_factor);
    let body = body.into_owned();
    let probe = backend
        .build_on(&body, &p.physics, &p.ground)
        .map_err(|e| EpisodeError(e.to_string()))?;
    let dt = probe.timestep();
    let steps = (p.eval.duration / dt).round() as usize;
    let every = ((1.0 / (p.control.rate * dt)).round() as usize).max(1);
    Ok(Prepared {
        body,
        damage,
        dt,
        steps,
        every,
    })
}

/// The task's objectives of a robot that started at `i` and whose intact run ended at `f`,
/// with one damaged run that ended somewhere: what `evaluate` computes from them.
fn score(
    p: &Protocol,
    i: [f64; 2],
    f: [f64; 2],
    failure: Option<(&Failure, [f64; 2])>,
) -> Objectives {
    let m = Measured {
        start: i,
        intact: f,
        failures: failure.into_iter().collect(),
        pending: 0,
    };
    p.task.score(&m, &p.eval.objective_params())
}

/// The readings of one module from its raw part of an observation.
pub fn reading_from(raw: &[f64]) -> ModuleReading {
    ModuleReading {
        joint_angle: raw[0],
        joint_speed: raw[1],
        joint_torque: raw[2],
        gravity: [raw[3], raw[4], raw[5]],
        linvel: [raw[6], raw[7], raw[8]],
        angvel: [raw[9], raw[10], raw[11]],
        touch: raw[12],
    }
}

/// Fails on joints that do not exist or repeat.
fn check_failure(f: &Failure, joints: usize) -> Result<(), EpisodeError> {
    if f.joints.is_empty() {
        return fail("a failure names at least one joint");
    }
    for (k, &j) in f.joints.iter().enumerate() {
        if j >= joints {
            return fail(format!(
                "joint {j} does not exist: the robot has {joints} joint{} (0 to {})",
                if joints == 1 { "" } else { "s" },
                joints - 1
            ));
        }
        if f.joints[..k].contains(&j) {
            return fail(format!("joint {j} is named twice in one failure"));
        }
    }
    Ok(())
}

/// modevo's own controller as a policy of an [`Episode`]: at each tick it runs the MLPs on
/// the readings and gives, for every physics step of the period, each motor's command
/// before the speed–torque law (`τ_max · g · (a+1)/2 · sin(θ + πφ)`, θ advancing by each
/// step). Under [`Actuation::Command`] the episode then applies the law exactly as
/// `Controller::torque` does.
#[derive(Clone, Debug)]
pub struct ControllerPolicy {
    ctrl: Controller,
    every: usize,
    dt: f64,
    joints: usize,
}

impl ControllerPolicy {
    /// The commands (`substeps × joints`, row-major) for the period that starts with
    /// `readings`.
    pub fn act(&mut self, readings: &[ModuleReading], out: &mut Vec<f64>) {
        self.ctrl.tick(readings);
        out.clear();
        for _ in 0..self.every {
            // At zero speed and inverse inertia the law, the clamp (|τ| ≤ τ_max: g and
            // (a+1)/2 lie in [0, 1]) and the cap leave the sine's torque as it is.
            out.extend((1..=self.joints).map(|m| self.ctrl.torque(m, 0.0, 0.0, self.dt)));
            self.ctrl.advance(self.dt);
        }
    }

    /// Physics steps per control period: the rows of an action.
    pub fn substeps(&self) -> usize {
        self.every
    }

    /// Back to the controller's initial state (for the next episode).
    pub fn reset(&mut self) {
        self.ctrl.reset();
    }
}

/// Why `f` cannot run on a robot with `joints` joints (a joint that does not exist or is
/// named twice, no joint at all) or in `backend` (a mode it does not simulate); None if it
/// can.
pub fn failure_problem<B: Backend>(backend: &B, f: &Failure, joints: usize) -> Option<String> {
    if f.mode == FailureMode::Locked && !backend.locks_joints() {
        return Some(format!(
            "\"locked\" cannot run in {}: it does not support locked joints",
            backend.name()
        ));
    }
    check_failure(f, joints).err().map(|e| e.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::eval::{drive, evaluate_with_runs};
    use modevo_model::genome::Genome;
    use modevo_sim::{Engine, EngineBackend, EngineWorld};

    fn walker() -> (Robot, Protocol) {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../tests/golden/walker_genome.json"
        );
        let genome = Genome::load(std::path::Path::new(path)).expect("golden genome");
        let mut config = Config::default();
        config.evaluation.duration = 0.6;
        config.evaluation.settle_time = 0.3;
        config.evaluation.failure_modes = FailureMode::ALL.to_vec();
        let robot = Robot::develop(&genome, &config.develop());
        (robot, config.protocol())
    }

    /// Drives an episode with modevo's controller to its end; the torques of every step.
    fn run(ep: &mut Episode<EngineBackend>) -> Vec<f64> {
        ep.reset().unwrap();
        let mut policy = ep.controller_policy();
        let (mut action, mut torques) = (Vec::new(), Vec::new());
        while !ep.done() {
            policy.act(ep.readings(), &mut action);
            ep.step(&action, Actuation::Command).unwrap();
            torques.extend_from_slice(ep.applied_torques());
        }
        torques
    }

    #[test]
    fn intact_episode_sees_drives_torques() {
        let (robot, p) = walker();
        // `drive` on the same settled snapshot, every step's torques recorded.
        let settled = settle(&Engine::Mujoco.backend(), &robot.body, &p).unwrap();
        let mut w = EngineWorld::fork(&settled.snapshot).unwrap();
        let mut ctrl = Controller::new(&robot.genome, &robot.body, p.limits(), &p.control);
        let mut want = Vec::new();
        let n = robot.body.joints.len();
        let stable = drive(
            &mut w,
            &mut ctrl,
            &Damage::none(n),
            p.eval.duration,
            p.control.rate,
            |_, t| want.extend_from_slice(t),
        )
        .unwrap();
        assert!(stable);
        let mut ep = Episode::new(Engine::Mujoco.backend(), robot, &p, None, None).unwrap();
        let got = run(&mut ep);
        assert_eq!(got.len(), want.len());
        assert!(got
            .iter()
            .zip(&want)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert_eq!(ep.position(), w.com());
        assert!(ep.outcome().stable);
    }

    #[test]
    fn every_failure_episode_gives_evaluates_progress() {
        let (robot, p) = walker();
        let (e, _) = evaluate_with_runs(
            &Engine::Mujoco.backend(),
            std::slice::from_ref(&robot),
            &p,
            false,
        )
        .remove(0);
        assert!(e.stable && !e.failures.is_empty());
        let mut ep = Episode::new(Engine::Mujoco.backend(), robot.clone(), &p, None, None).unwrap();
        run(&mut ep);
        assert_eq!(ep.outcome().dis.to_bits(), e.dis.to_bits());
        for f in &e.failures {
            let failure = Failure {
                mode: f.mode,
                joints: f.joints.clone(),
            };
            let mut ep = Episode::new(
                Engine::Mujoco.backend(),
                robot.clone(),
                &p,
                Some(failure),
                None,
            )
            .unwrap();
            run(&mut ep);
            // Twice: a reset starts the same run.
            run(&mut ep);
            let o = ep.outcome();
            assert_eq!([o.com[0], o.com[1]], f.final_xy, "{f:?}");
            assert_eq!(o.progress.unwrap().to_bits(), f.progress.to_bits(), "{f:?}");
            assert_eq!(o.rem.unwrap().to_bits(), f.rem.to_bits(), "{f:?}");
        }
        // One episode switched from failure to failure runs the same runs.
        let mut ep = Episode::new(Engine::Mujoco.backend(), robot.clone(), &p, None, None).unwrap();
        for f in &e.failures {
            let failure = Failure {
                mode: f.mode,
                joints: f.joints.clone(),
            };
            ep.set_failure(Some(failure)).unwrap();
            run(&mut ep);
            let o = ep.outcome();
            assert_eq!([o.com[0], o.com[1]], f.final_xy, "{f:?}");
        }
        ep.set_failure(None).unwrap();
        run(&mut ep);
        assert_eq!(ep.outcome().dis.to_bits(), e.dis.to_bits());
        let bad = Failure {
            mode: FailureMode::Passive,
            joints: vec![robot.body.joints.len()],
        };
        assert!(ep.set_failure(Some(bad)).is_err());
    }

    #[test]
    fn bad_failures_and_actions_are_refused() {
        let (robot, p) = walker();
        let n = robot.body.joints.len();
        let bad = |joints: Vec<usize>| {
            Episode::new(
                Engine::Mujoco.backend(),
                robot.clone(),
                &p,
                Some(Failure {
                    mode: FailureMode::Passive,
                    joints,
                }),
                None,
            )
            .err()
            .unwrap()
            .0
        };
        assert!(bad(vec![n]).contains("does not exist"));
        assert!(bad(vec![0, 0]).contains("named twice"));
        assert!(bad(vec![]).contains("at least one"));
        let mut ep =
            Episode::new(Engine::Mujoco.backend(), robot, &p, None, Some([0.0, 2.0])).unwrap();
        assert_eq!(ep.heading(), [0.0, 1.0]);
        assert!(
            ep.step(&vec![0.0; n], Actuation::Torque).is_err(),
            "before reset"
        );
        ep.reset().unwrap();
        assert!(ep
            .step(&[0.0; 1000], Actuation::Torque)
            .unwrap_err()
            .0
            .contains("values"));
        assert!(ep.step(&vec![f64::NAN; n], Actuation::Torque).is_err());
        ep.step(&vec![0.0; n], Actuation::Torque).unwrap();
        assert_eq!(ep.time(), ep.substeps() as f64 * ep.timestep());
    }
}
