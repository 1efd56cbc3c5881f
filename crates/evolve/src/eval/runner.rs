//! The protocol runner (docs/export.md, "The protocol"): the steps every simulation of a
//! robot goes through, written once, generic over the engine. Evaluation, racing, the
//! [`Episode`](super::Episode) that Python's Env steps, the runs of recovery and
//! repertoires, renders and benchmarks all call these:
//!
//! 1. [`settle`]: build the robot on the ground, drop it and let it settle passively;
//!    snapshot the settled state.
//! 2. [`start_run`]: the world one run starts in — the snapshot forked, damaged as the
//!    run's failure says (a controller-side [`Damage`], welded joints, or the reduced body
//!    of `limb_loss` settled on its own), a replicate's joint-speed perturbation added.
//! 3. [`drive`]: step that world under the robot's controller for the run's duration.
//!
//! [`run`] is the three together for one (robot, run) pair, what the evaluation schedules
//! as one rayon task.

use super::{Damage, Failure, FailureMode, Protocol, Robot};
use modevo_model::control::{Controller, ModuleReading};
use modevo_model::genome::Genome;
use modevo_model::phenotype::Phenotype;
use modevo_sim::{Backend, SimError, World};
use std::borrow::Cow;
use std::time::Instant;

/// Centre-of-mass samples (t, x, y, z) of one run.
pub type Trajectory = Vec<[f64; 4]>;

/// A run's trajectory with the run it belongs to.
pub type RunPath = (RunKind, Trajectory);

/// Which run of a robot: the intact one or a damaged one.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RunKind {
    Intact,
    Damaged(Failure),
}

impl RunKind {
    /// The failure of a damaged run.
    pub fn failure(&self) -> Option<&Failure> {
        match self {
            RunKind::Intact => None,
            RunKind::Damaged(f) => Some(f),
        }
    }

    /// The run as invalid-robot notes name it (docs/export.md, "Objectives"): `intact`,
    /// or the mode and the damaged joints joined by `+` (`passive 2`, `weak 2+5`).
    pub fn describe(&self) -> String {
        match self.label() {
            (run, joints) if joints.is_empty() => run.to_owned(),
            (run, joints) => format!("{run} {joints}"),
        }
    }

    /// The run's label in trajectory files (`modevo eval --trajectory`, docs/export.md):
    /// `("intact", "")`, or the mode's name and the damaged joints joined by `+`
    /// (`("passive", "2")`, `("passive", "2+5")`).
    pub fn label(&self) -> (&'static str, String) {
        match self {
            RunKind::Intact => ("intact", String::new()),
            RunKind::Damaged(f) => (f.mode.name(), f.joints_label()),
        }
    }
}

/// A robot after the drop and the passive settle: the snapshot every run forks.
pub struct Settled<W: World> {
    pub(crate) snapshot: W::Snapshot,
    pub(crate) start: [f64; 3],
    pub(crate) joints: usize,
}

impl<W: World> Settled<W> {
    /// The settled state.
    pub fn snapshot(&self) -> &W::Snapshot {
        &self.snapshot
    }

    /// The whole robot's centre of mass after the settle (world frame, m): where every
    /// run starts (i of Eq. 1 is its x and y).
    pub fn start(&self) -> [f64; 3] {
        self.start
    }

    /// The settled robot's joint count.
    pub fn joints(&self) -> usize {
        self.joints
    }
}

/// Drop and passive settle of `body` (docs/export.md, "The protocol", steps 1–2).
pub fn settle<B: Backend>(
    backend: &B,
    body: &Phenotype,
    p: &Protocol,
) -> Result<Settled<B::World>, String> {
    if p.cancel.is_set() {
        return Err("cancelled".into());
    }
    let mut world = backend
        .build_on(body, &p.physics, &p.ground)
        .map_err(|e| e.to_string())?;
    settle_world(&mut world, p)?;
    Ok(Settled {
        snapshot: world.snapshot().map_err(|e| e.to_string())?,
        start: world.com(),
        joints: world.joints(),
    })
}

/// The settle of a world that was just built: back to the dropped posture, then
/// `settle_time` seconds with every motor off. Fails if the world blows up.
pub fn settle_world<W: World>(world: &mut W, p: &Protocol) -> Result<(), String> {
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
    Ok(())
}

/// The body a run under `failure` simulates and the controller-side damage it drives with:
/// the whole body and [`Damage::of`] the failure, or, for `limb_loss`, the body without
/// the lost limbs, driven intact.
pub fn damaged<'a>(
    body: &'a Phenotype,
    failure: Option<&Failure>,
    weak_factor: f64,
) -> (Cow<'a, Phenotype>, Damage) {
    let joints = body.joints.len();
    match failure {
        None => (Cow::Borrowed(body), Damage::none(joints)),
        Some(f) if f.mode == FailureMode::LimbLoss => {
            let reduced = body.without_limbs_beyond(&f.joints);
            let n = reduced.joints.len();
            (Cow::Owned(reduced), Damage::none(n))
        }
        Some(f) => (Cow::Borrowed(body), Damage::of(f, joints, weak_factor)),
    }
}

/// A run ready to be driven: [`start_run`]'s world, body and damage.
pub struct RunStart<'a, W> {
    pub world: W,
    /// The simulated body: the robot's, or the reduced one under `limb_loss`.
    pub body: Cow<'a, Phenotype>,
    /// What the controller side of the failure does (stopped, weak motors, blind modules).
    pub damage: Damage,
    /// Under `limb_loss`, the reduced body's own settled centre of mass, from which its
    /// displacement is measured (and reported relative to the intact start:
    /// [`RunStart::shift`]); None for every other run, which starts at the settled start.
    pub own_start: Option<[f64; 3]>,
    /// The intact robot's settled start.
    pub start: [f64; 3],
}

impl<W> RunStart<'_, W> {
    /// A centre of mass `c` of this run's world, as the protocol reports it: moved by the
    /// intact start minus the run's own start (no move but under `limb_loss`).
    pub fn shift(&self, c: [f64; 3]) -> [f64; 3] {
        match self.own_start {
            None => c,
            Some(own) => [0, 1, 2].map(|k| self.start[k] + c[k] - own[k]),
        }
    }
}

/// The world one run of `body` (settled as `settled`) starts in (docs/export.md, "The
/// protocol", steps 3–4): the snapshot forked for the intact run and for damage of the
/// controller (passive, weak, sensor_loss); forked into a model with the joints welded at
/// their snapshot angles for `locked`; for `limb_loss` the reduced body built and settled
/// anew. `dv` is a replicate's joint-speed perturbation, added to the start (empty: none).
pub fn start_run<'a, B: Backend>(
    backend: &B,
    settled: &Settled<B::World>,
    body: &'a Phenotype,
    p: &Protocol,
    failure: Option<&Failure>,
    dv: &[f64],
) -> Result<RunStart<'a, B::World>, String> {
    let err = |e: SimError| e.to_string();
    let (run_body, damage) = damaged(body, failure, p.eval.weak_factor);
    let mut own_start = None;
    let mut world = match failure {
        Some(f) if f.mode == FailureMode::Locked => {
            let probe = B::World::fork(&settled.snapshot).map_err(err)?;
            let mut readings = vec![ModuleReading::default(); probe.modules()];
            probe.read_sensors(&mut readings);
            let locks: Vec<(usize, f64)> = f
                .joints
                .iter()
                .map(|&j| (j, readings[j + 1].joint_angle))
                .collect();
            let mut w = backend
                .build_locked_on(body, &p.physics, &p.ground, &locks)
                .map_err(err)?;
            w.transfer_from(&settled.snapshot).map_err(err)?;
            w
        }
        Some(f) if f.mode == FailureMode::LimbLoss => {
            let mut w = backend
                .build_on(&run_body, &p.physics, &p.ground)
                .map_err(err)?;
            settle_world(&mut w, p)?;
            own_start = Some(w.com());
            w
        }
        _ => B::World::fork(&settled.snapshot).map_err(err)?,
    };
    if !dv.is_empty() {
        world.add_joint_speeds(dv);
    }
    Ok(RunStart {
        world,
        body: run_body,
        damage,
        own_start,
        start: settled.start,
    })
}

/// Steps a world for `duration` seconds under the controller, with the controller-side
/// `damage` (torque factors, blind modules). `on_step(world, torques)` is called after
/// every physics step with the torques that step applied. Returns false if the world
/// became unstable. Buffers are allocated once per run, never per step.
pub fn drive<W: World>(
    world: &mut W,
    ctrl: &mut Controller,
    damage: &Damage,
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
            for &m in &damage.blind {
                readings[m] = ModuleReading::default();
            }
            world.joint_inverse_inertias(&mut inv_inertia);
            ctrl.tick(&readings);
        }
        world.joint_speeds(&mut speeds);
        for (j, t) in torques.iter_mut().enumerate() {
            let scale = damage.torque_scale[j];
            *t = if scale == 0.0 {
                0.0 // exactly zero (never −0.0): the paper's stopped motor
            } else {
                scale * ctrl.torque(j + 1, speeds[j], inv_inertia[j], dt)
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
        if n.is_multiple_of(every) {
            let c = w.com();
            out.push([w.time() - t0, c[0], c[1], c[2]]);
        }
    }
}

/// What one run did.
pub(crate) struct RunOutcome {
    /// Final centre of mass, as the protocol reports it ([`RunStart::shift`]).
    pub(crate) final_com: [f64; 3],
    pub(crate) stable: bool,
    pub(crate) note: Option<String>,
    pub(crate) seconds: f64,
    pub(crate) trajectory: Option<Trajectory>,
}

/// (x, y) of a run's final centre of mass.
pub(crate) fn xy(r: &RunOutcome) -> [f64; 2] {
    [r.final_com[0], r.final_com[1]]
}

/// One run of a settled robot, start to end ([`start_run`], then [`drive`] under the
/// robot's controller for `evaluation.duration`), with its centre-of-mass trajectory at
/// the control rate when `record`. A run that could not be simulated, or blew up, is
/// unstable, its note saying why.
pub(crate) fn run<B: Backend>(
    backend: &B,
    settled: &Settled<B::World>,
    robot: &Robot,
    p: &Protocol,
    kind: &RunKind,
    dv: &[f64],
    record: bool,
) -> RunOutcome {
    let t = Instant::now();
    if p.cancel.is_set() {
        return RunOutcome {
            final_com: [f64::NAN; 3],
            stable: false,
            note: Some(format!("{} run cancelled", kind.describe())),
            seconds: 0.0,
            trajectory: None,
        };
    }
    let result = (|| -> Result<([f64; 3], bool, Option<Trajectory>), String> {
        let mut s = start_run(backend, settled, &robot.body, p, kind.failure(), dv)?;
        let (end, stable, traj) =
            drive_run(&mut s.world, &robot.genome, &s.body, &s.damage, p, record)
                .map_err(|e| e.to_string())?;
        let traj = traj.map(|t| match s.own_start {
            None => t,
            Some(_) => t
                .into_iter()
                .map(|[t, x, y, z]| {
                    let [x, y, z] = s.shift([x, y, z]);
                    [t, x, y, z]
                })
                .collect(),
        });
        Ok((s.shift(end), stable, traj))
    })();
    let seconds = t.elapsed().as_secs_f64();
    match result {
        Ok((final_com, stable, trajectory)) => RunOutcome {
            final_com,
            stable,
            note: (!stable).then(|| format!("{} run unstable", kind.describe())),
            seconds,
            trajectory,
        },
        Err(e) => RunOutcome {
            final_com: [f64::NAN; 3],
            stable: false,
            note: Some(format!("{} run failed: {e}", kind.describe())),
            seconds,
            trajectory: None,
        },
    }
}

/// Drives `world` under the controllers of `genome` on `body` for the protocol's duration:
/// (final centre of mass, stable, the trajectory at the control rate if `record`).
fn drive_run<W: World>(
    world: &mut W,
    genome: &Genome,
    body: &Phenotype,
    damage: &Damage,
    p: &Protocol,
    record: bool,
) -> Result<([f64; 3], bool, Option<Trajectory>), SimError> {
    let mut ctrl = Controller::new(genome, body, p.limits(), &p.control);
    let (d, rate) = (p.eval.duration, p.control.rate);
    if record {
        let every = ((1.0 / (rate * world.timestep())).round() as usize).max(1);
        let c = world.com();
        let mut traj = vec![[0.0, c[0], c[1], c[2]]];
        let t0 = world.time();
        let stable = drive(
            world,
            &mut ctrl,
            damage,
            d,
            rate,
            recorder(t0, every, &mut traj),
        )?;
        Ok((world.com(), stable, Some(traj)))
    } else {
        let stable = drive(world, &mut ctrl, damage, d, rate, |_, _| {})?;
        Ok((world.com(), stable, None))
    }
}
