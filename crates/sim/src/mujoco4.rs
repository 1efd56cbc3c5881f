//! The current MuJoCo's backend (engine `mujoco-4`): the MuJoCo backend of
//! [`crate::mujoco`], made over crates/mujoco4 (the pinned `mujoco` wheel's library,
//! loaded beside MuJoCo 2.2's).

crate::mujoco::mujoco_backend!(modevo_mujoco4, "mujoco-4");

/// The version of the MuJoCo library this backend runs (e.g. "4.2.0"), or why it could
/// not be loaded.
pub fn version_string() -> Result<String, modevo_mujoco4::MujocoError> {
    modevo_mujoco4::version_string()
}
