//! A robot to draw, whatever engine simulates it: the robot's MuJoCo model on its ground,
//! posed from any [`World`] — the root module where that world has it, every hinge at its
//! angle — so that MuJoCo's renderer can draw a run of MuJoCo or of Rapier alike.

use crate::mujoco::MujocoBackend;
use crate::{Backend, Pose, SimError, World};
use modevo_model::control::ModuleReading;
use modevo_model::phenotype::Phenotype;
use modevo_model::physics::PhysicsConfig;
use modevo_model::terrain::Ground;
use modevo_mujoco22::{Data, ObjectKind};

/// The MuJoCo model of one robot on its ground, posed as a world stands.
pub struct Scene {
    data: Data,
    /// qpos address of the root's free joint.
    root: usize,
    /// qpos address of every joint's hinge (joint j ↔ module j + 1).
    hinges: Vec<usize>,
    readings: Vec<ModuleReading>,
    poses: Vec<Pose>,
}

impl Scene {
    /// The scene of `body` on `ground` (the model MuJoCo would simulate it in).
    pub fn new(
        body: &Phenotype,
        physics: &PhysicsConfig,
        ground: &Ground,
    ) -> Result<Scene, SimError> {
        let world = MujocoBackend.build_on(body, physics, ground)?;
        let data = world.into_data();
        let model = data.model();
        let root = model.joint_qpos_adr(model.id(ObjectKind::Joint, "root")?);
        let hinges = (1..body.modules.len())
            .map(|m| Ok(model.joint_qpos_adr(model.id(ObjectKind::Joint, &format!("m{m}_hinge"))?)))
            .collect::<Result<Vec<usize>, SimError>>()?;
        let modules = body.modules.len();
        Ok(Scene {
            data,
            root,
            hinges,
            readings: vec![ModuleReading::default(); modules],
            poses: vec![Pose::default(); modules],
        })
    }

    /// Poses the scene as `world` (a world of the same body, in any engine) stands: the
    /// root module's position and orientation, and every joint's angle.
    pub fn pose<W: World>(&mut self, world: &W) -> Result<(), SimError> {
        world.module_poses(&mut self.poses);
        world.read_sensors(&mut self.readings);
        let root = self.poses[0];
        let qpos = self.data.qpos_mut();
        qpos[self.root..self.root + 3].copy_from_slice(&root.position);
        qpos[self.root + 3..self.root + 7].copy_from_slice(&root.quat);
        for (j, &adr) in self.hinges.iter().enumerate() {
            qpos[adr] = self.readings[j + 1].joint_angle;
        }
        Ok(self.data.forward()?)
    }

    /// The posed MuJoCo data, for the renderer.
    pub fn data(&self) -> &Data {
        &self.data
    }
}
