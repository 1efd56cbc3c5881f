//! Export of a robot for other tools: `robot.xml` (MJCF for MuJoCo 2.2 or current MuJoCo)
//! and `controller.json` (everything needed to run its controller outside modevo). The
//! format is specified in docs/export.md; python/modevo_drive.py is its reference driver.

use crate::eval::{Aggregate, EvalConfig, FailureMode, Protocol};
use modevo_model::control::ControlConfig;
use modevo_model::genome::{Genome, Mlp, SensorChannel};
use modevo_model::mjcf;
use modevo_model::phenotype::{develop, DevelopConfig, Phenotype};
use modevo_model::physics::PhysicsConfig;
use modevo_model::terrain::Ground;
use serde::Serialize;
use std::path::Path;

/// Format version of `controller.json` (and of how `robot.xml` is written): 2 since the
/// numbers of both read back exactly and the file states the protocol, 3 since the
/// protocol states the robust evaluation, its perturbations drawn (docs/export.md).
pub const CONTROLLER_FORMAT_VERSION: u32 = 3;

/// The specification of the exported files, relative to the repository root.
pub const SPEC: &str = "docs/export.md";

#[derive(Serialize)]
struct ModuleController<'a> {
    module: usize,
    node: usize,
    parent: Option<usize>,
    children: &'a [usize],
    body: String,
    /// Index of the module's joint in the failure list and of its motor among the
    /// actuators (module − 1); absent for the root.
    joint_index: Option<usize>,
    /// Hinge to the parent, its motor and its sensors (absent for the root).
    joint: Option<String>,
    motor: Option<String>,
    /// Half range of the hinge (rad), exactly as the controller divides the angle by.
    joint_range: Option<f64>,
    /// The 7 sensor slots, in MLP input order: channel and the MJCF sensor it reads.
    sensor_slots: Vec<SensorSlot>,
    mlp: &'a Mlp,
}

#[derive(Serialize)]
struct SensorSlot {
    channel: SensorChannel,
    sensor: Option<String>,
}

#[derive(Serialize)]
struct Normalisation {
    linvel_scale: f64,
    angvel_scale: f64,
}

#[derive(Serialize)]
struct FailureRun {
    mode: FailureMode,
    joints: Vec<usize>,
}

/// The evaluation protocol the robot was exported with (docs/export.md §Protocol).
#[derive(Serialize)]
struct ProtocolFile {
    /// The task whose objectives `dis` and `rem` are (`[task] kind`: "paper",
    /// "damage_blind", "heading", ...): another tool recomputes the paper's objectives
    /// only when this is "paper".
    task: String,
    settle_time: f64,
    settle_steps: usize,
    duration: f64,
    run_steps: usize,
    target_distance: f64,
    penalty_below: f64,
    penalty_factor: f64,
    weak_factor: f64,
    max_com_drop: Option<f64>,
    /// Every damaged run, in the order of `modevo eval`'s `failures`.
    failures: Vec<FailureRun>,
    /// Robust evaluation (docs/export.md §Replicates): how many times the protocol is
    /// run (1: the paper's single evaluation) and how dis and rem are combined.
    replicates: usize,
    aggregate: Aggregate,
    /// Half-width (rad/s) and seed of the joint-speed perturbations, for the record: the
    /// drawn values are `replicate_joint_speeds`.
    replicate_joint_speed: f64,
    replicate_seed: u64,
    /// Per replicate k, the speed change Δq̇_j (rad/s) added to joint j at the start of
    /// every run of replicate k (`EvalConfig::replicate_speeds`): replicate 0, the
    /// nominal one, is empty (nothing is added).
    replicate_joint_speeds: Vec<Vec<f64>>,
}

/// The engine the robot was evolved and evaluated in, and the exact version of it.
#[derive(Serialize)]
struct EngineFile {
    name: String,
    version: String,
}

#[derive(Serialize)]
struct ControllerFile<'a> {
    format_version: u32,
    spec: &'static str,
    description: &'static str,
    engine: EngineFile,
    /// Physics timestep (s): the value in robot.xml's `<option timestep>`.
    timestep: f64,
    control_rate_hz: f64,
    /// Physics steps per control tick: round(1 / (control_rate_hz · timestep)), at least 1.
    control_every_steps: usize,
    torque_limit: f64,
    max_joint_speed: f64,
    freq_range_hz: [f64; 2],
    normalisation: Normalisation,
    /// Absent (null) when exported without the `[evaluation]` settings.
    protocol: Option<ProtocolFile>,
    global: &'a Mlp,
    modules: Vec<ModuleController<'a>>,
}

const DESCRIPTION: &str = "modevo controller, format 3; the specification is docs/export.md. \
    Every control_every_steps physics steps (from step 0), run `global` on [root gravity x y z, \
    root linvel x y z / linvel_scale, root angvel x y z / angvel_scale, mean comm of all modules] \
    -> [broadcast, gain, frequency], then each module's `mlp` on [7 sensor slots, parent comm, \
    mean children comm, previous broadcast] -> [comm, amplitude, phase] (comm from the previous \
    tick; every layer tanh). Every physics step, for the motor of module m: \
    tau = torque_limit * (gain+1)/2 * (amplitude_m+1)/2 * sin(theta + pi*phase_m), then the \
    speed-torque curve, the clamp and the one-step speed cap; after mj_step, \
    theta += 2*pi*f*timestep with f = lo + (hi-lo)*(frequency+1)/2. With protocol.replicates > 1 \
    the protocol runs once per replicate k, every run of replicate k starting with \
    protocol.replicate_joint_speeds[k][j] added to joint j's qvel, and dis and rem are the \
    protocol.aggregate over the replicates.";

fn sensor_for(module: usize, c: SensorChannel) -> Option<String> {
    use SensorChannel::*;
    let s = match c {
        None => return Option::None,
        JointAngle => "jpos",
        JointSpeed => "jvel",
        JointTorque => "jtrq",
        GravityX | GravityY | GravityZ => "quat",
        LinVelX | LinVelY | LinVelZ => "vel",
        AngVelX | AngVelY | AngVelZ => "gyro",
        Touch => "touch",
    };
    if module == 0 && matches!(c, JointAngle | JointSpeed | JointTorque) {
        return Option::None; // the root has no joint: the slot reads 0
    }
    Some(format!("m{module}_{s}"))
}

/// The `controller.json` text of a developed robot; `eval` and the name of its task, when
/// given, fill its `protocol` section.
pub fn controller_json(
    genome: &Genome,
    body: &Phenotype,
    physics: &PhysicsConfig,
    control: &ControlConfig,
    eval: Option<(&EvalConfig, &str)>,
) -> String {
    let modules = body
        .modules
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let node = &genome.nodes[m.node];
            ModuleController {
                module: i,
                node: m.node,
                parent: m.parent,
                children: &m.children,
                body: format!("m{i}"),
                joint_index: m.joint,
                joint: m.joint.map(|_| format!("m{i}_hinge")),
                motor: m.joint.map(|_| format!("m{i}_motor")),
                joint_range: m.joint.map(|j| body.joints[j].range),
                sensor_slots: node
                    .sensors
                    .iter()
                    .map(|&c| SensorSlot {
                        channel: c,
                        sensor: sensor_for(i, c),
                    })
                    .collect(),
                mlp: &node.controller,
            }
        })
        .collect();
    // The same step counts as the protocol (crates/evolve/src/eval): the timestep MuJoCo compiles from
    // robot.xml is exactly `physics.timestep`, since the number is written in full.
    let dt = physics.timestep;
    let steps = |t: f64| (t / dt).round() as usize;
    let protocol = eval.map(|(e, task)| ProtocolFile {
        task: task.to_owned(),
        settle_time: e.settle_time,
        settle_steps: steps(e.settle_time),
        duration: e.duration,
        run_steps: steps(e.duration),
        target_distance: e.target_distance,
        penalty_below: e.penalty_below,
        penalty_factor: e.penalty_factor,
        weak_factor: e.weak_factor,
        max_com_drop: e.max_com_drop,
        failures: e
            .failure_set()
            .failures(body.joints.len())
            .into_iter()
            .map(|f| FailureRun {
                mode: f.mode,
                joints: f.joints,
            })
            .collect(),
        replicates: e.replicates.max(1),
        aggregate: e.aggregate,
        replicate_joint_speed: e.replicate_joint_speed,
        replicate_seed: e.replicate_seed,
        replicate_joint_speeds: (0..e.replicates.max(1))
            .map(|k| e.replicate_speeds(k, body.joints.len()))
            .collect(),
    });
    let engine: modevo_sim::Engine = physics.engine.parse().unwrap_or_default();
    let file = ControllerFile {
        format_version: CONTROLLER_FORMAT_VERSION,
        spec: SPEC,
        description: DESCRIPTION,
        engine: EngineFile {
            name: engine.name().to_owned(),
            version: engine
                .version()
                .unwrap_or_else(|why| format!("unavailable ({why})")),
        },
        timestep: dt,
        control_rate_hz: control.rate,
        control_every_steps: ((1.0 / (control.rate * dt)).round() as usize).max(1),
        torque_limit: physics.torque_limit,
        max_joint_speed: physics.max_joint_speed,
        freq_range_hz: genome.freq_range,
        normalisation: Normalisation {
            linvel_scale: control.linvel_scale,
            angvel_scale: control.angvel_scale,
        },
        protocol,
        global: &genome.global,
        modules,
    };
    serde_json::to_string_pretty(&file).expect("controller serialises")
}

/// Writes `robot.xml`, `controller.json` (without its `protocol` section) and
/// `genome.json` into `dir` (created if needed). Prefer [`export_robot_with_protocol`],
/// which also records the evaluation settings.
pub fn export_robot(
    genome: &Genome,
    develop_cfg: &DevelopConfig,
    physics: &PhysicsConfig,
    control: &ControlConfig,
    dir: &Path,
    name: &str,
) -> std::io::Result<Phenotype> {
    write_export(
        genome,
        develop_cfg,
        physics,
        &Ground::Flat,
        control,
        None,
        dir,
        name,
    )
}

/// Writes `robot.xml`, `controller.json` and `genome.json` into `dir` (created if
/// needed), with the protocol of `p` in `controller.json`; on a height-field ground also
/// `terrain.bin`, which `robot.xml` names (docs/export.md).
pub fn export_robot_with_protocol(
    genome: &Genome,
    develop_cfg: &DevelopConfig,
    p: &Protocol,
    dir: &Path,
    name: &str,
) -> std::io::Result<Phenotype> {
    write_export(
        genome,
        develop_cfg,
        &p.physics,
        &p.ground,
        &p.control,
        Some((&p.eval, p.task.name())),
        dir,
        name,
    )
}

#[allow(clippy::too_many_arguments)]
fn write_export(
    genome: &Genome,
    develop_cfg: &DevelopConfig,
    physics: &PhysicsConfig,
    ground: &Ground,
    control: &ControlConfig,
    eval: Option<(&EvalConfig, &str)>,
    dir: &Path,
    name: &str,
) -> std::io::Result<Phenotype> {
    std::fs::create_dir_all(dir)?;
    let body = develop(genome, develop_cfg);
    let doc = mjcf::to_mjcf_on(&body, physics, ground, name).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("robot.xml"), doc.xml)?;
    for (file, bytes) in &doc.files {
        std::fs::write(dir.join(file), bytes)?;
    }
    std::fs::write(
        dir.join("controller.json"),
        controller_json(genome, &body, physics, control, eval),
    )?;
    std::fs::write(dir.join("genome.json"), genome.to_json_pretty())?;
    Ok(body)
}
