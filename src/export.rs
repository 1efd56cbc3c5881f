//! Export of a robot for other tools: `robot.xml` (MJCF for MuJoCo 2.2 or current MuJoCo)
//! and `controller.json` (everything needed to run its controller outside modevo).

use crate::control::ControlConfig;
use crate::genome::{Genome, Mlp, SensorChannel};
use crate::mjcf;
use crate::phenotype::{develop, DevelopConfig, Phenotype};
use crate::physics::PhysicsConfig;
use serde::Serialize;
use std::path::Path;

/// Format version of `controller.json`.
pub const CONTROLLER_FORMAT_VERSION: u32 = 1;

#[derive(Serialize)]
struct ModuleController<'a> {
    module: usize,
    node: usize,
    parent: Option<usize>,
    children: &'a [usize],
    body: String,
    /// Hinge to the parent, its motor and its sensors (absent for the root).
    joint: Option<String>,
    motor: Option<String>,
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
struct ControllerFile<'a> {
    format_version: u32,
    description: &'static str,
    control_rate_hz: f64,
    torque_limit: f64,
    max_joint_speed: f64,
    freq_range_hz: [f64; 2],
    normalisation: &'a ControlConfig,
    global: &'a Mlp,
    modules: Vec<ModuleController<'a>>,
}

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

/// The `controller.json` text of a developed robot.
pub fn controller_json(
    genome: &Genome,
    body: &Phenotype,
    physics: &PhysicsConfig,
    control: &ControlConfig,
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
                joint: m.joint.map(|_| format!("m{i}_hinge")),
                motor: m.joint.map(|_| format!("m{i}_motor")),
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
    let file = ControllerFile {
        format_version: CONTROLLER_FORMAT_VERSION,
        description: "modevo controller (docs/export.md): every control tick, run `global` on \
            [root gravity xyz, root linvel/linvel_scale xyz, root angvel/angvel_scale xyz, mean comm], \
            then each module's `mlp` on [7 sensor slots, parent comm, mean children comm, broadcast] \
            (comm from the previous tick); each physics step, torque = torque_limit * (g+1)/2 * (a+1)/2 * \
            sin(theta + pi*phase), theta += 2*pi*f*dt, f = lo + (hi-lo)*(f_out+1)/2, then the speed-torque curve.",
        control_rate_hz: control.rate,
        torque_limit: physics.torque_limit,
        max_joint_speed: physics.max_joint_speed,
        freq_range_hz: genome.freq_range,
        normalisation: control,
        global: &genome.global,
        modules,
    };
    serde_json::to_string_pretty(&file).expect("controller serialises")
}

/// Writes `robot.xml`, `controller.json` and `genome.json` into `dir` (created if needed).
pub fn export_robot(
    genome: &Genome,
    develop_cfg: &DevelopConfig,
    physics: &PhysicsConfig,
    control: &ControlConfig,
    dir: &Path,
    name: &str,
) -> std::io::Result<Phenotype> {
    std::fs::create_dir_all(dir)?;
    let body = develop(genome, develop_cfg);
    let xml = mjcf::to_mjcf(&body, physics, name).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("robot.xml"), xml)?;
    std::fs::write(
        dir.join("controller.json"),
        controller_json(genome, &body, physics, control),
    )?;
    std::fs::write(dir.join("genome.json"), genome.to_json_pretty())?;
    Ok(body)
}
