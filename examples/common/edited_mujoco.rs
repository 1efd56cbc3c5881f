//! MuJoCo with an edit of the emitted MJCF (another contact model, solver setting…), shared
//! by the physics-study examples.

use modevo::mjcf;
use modevo::phenotype::Phenotype;
use modevo::physics::PhysicsConfig;
use modevo::sim::mujoco::MujocoWorld;
use modevo::sim::{Backend, SimError};
use modevo::terrain::Ground;

/// The MuJoCo backend, with `edit` applied to every robot's MJCF before it is compiled.
pub struct Edited<F>(pub F);

impl<F: Fn(String) -> String + Sync> Backend for Edited<F> {
    type World = MujocoWorld;
    fn name(&self) -> &'static str {
        "mujoco"
    }
    fn build_on(
        &self,
        body: &Phenotype,
        physics: &PhysicsConfig,
        ground: &Ground,
    ) -> Result<MujocoWorld, SimError> {
        let doc = mjcf::to_mjcf_on(body, physics, ground, "robot")?;
        let xml = (self.0)(doc.xml);
        MujocoWorld::from_mjcf_with_files(&xml, &doc.files, "robot", body.modules.len())
    }
}
