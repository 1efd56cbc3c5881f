//! The MuJoCo backends: the phenotype is emitted as MJCF (crates/model/src/mjcf),
//! compiled, and read through the sensors the writer names. The backend is written once,
//! as [`mujoco_backend!`], over the API that both FFI crates share, and made twice: here
//! over MuJoCo 2.2 (crates/mujoco22, engine `mujoco`), and in [`crate::mujoco4`] over the
//! current MuJoCo (crates/mujoco4, engine `mujoco-4`).

/// The backend, its worlds and snapshots over the FFI crate `$ffi`, named `$engine`.
macro_rules! mujoco_backend {
    ($ffi:ident, $engine:literal) => {
        use modevo_model::control::ModuleReading;
        use modevo_model::mjcf;
        use modevo_model::phenotype::Phenotype;
        use modevo_model::physics::PhysicsConfig;
        use modevo_model::terrain::Ground;
        use std::sync::Arc;
        use $crate::{gravity_in_frame, Backend, Pose, SimError, World, SANE_EXTENT};
        use $ffi::{Data, Model, ObjectKind, Snapshot};

        /// Builds MuJoCo worlds.
        #[derive(Clone, Copy, Debug, Default)]
        pub struct MujocoBackend;

        /// Where one module's sensors live in `sensordata`.
        #[derive(Clone, Copy, Debug)]
        struct ModuleSensors {
            joint: Option<[usize; 3]>, // jpos, jvel, jtrq
            quat: usize,
            vel: usize,
            gyro: usize,
            touch: usize,
        }

        /// A frozen MuJoCo world: the data plus the sensor map needed to fork it.
        pub struct MujocoSnapshot {
            snap: Snapshot,
            sensors: Arc<Vec<ModuleSensors>>,
            dofs: Arc<Vec<usize>>,
            bodies: Arc<Vec<usize>>,
        }

        /// One robot in MuJoCo.
        pub struct MujocoWorld {
            data: Data,
            /// Scratch vectors of length nv for `joint_inverse_inertias`.
            unit: Vec<f64>,
            column: Vec<f64>,
            sensors: Arc<Vec<ModuleSensors>>,
            /// qvel address of every joint (joint j ↔ hinge of module j + 1).
            dofs: Arc<Vec<usize>>,
            /// Body id of every module (`m{m}`).
            bodies: Arc<Vec<usize>>,
        }

        impl MujocoWorld {
            /// Compiles `xml` (from the MJCF writer) into a world.
            pub fn from_mjcf(xml: &str, label: &str, modules: usize) -> Result<Self, SimError> {
                Self::from_mjcf_with_files(xml, &[], label, modules)
            }

            /// As [`MujocoWorld::from_mjcf`], with the files the MJCF names (a height field's
            /// data) given as (name, contents).
            pub fn from_mjcf_with_files(
                xml: &str,
                files: &[(String, Vec<u8>)],
                label: &str,
                modules: usize,
            ) -> Result<Self, SimError> {
                let model = Arc::new(Model::from_xml_str_with_files(xml, files, label)?);
                let sensor =
                    |name: String| -> Result<usize, SimError> { Ok(model.sensor(&name)?.0) };
                let mut sensors = Vec::with_capacity(modules);
                let mut dofs = Vec::new();
                let mut bodies = Vec::with_capacity(modules);
                for m in 0..modules {
                    bodies.push(model.id(ObjectKind::Body, &format!("m{m}"))?);
                    let joint = if m == 0 {
                        None
                    } else {
                        let jid = model.id(ObjectKind::Joint, &format!("m{m}_hinge"))?;
                        dofs.push(model.joint_dof_adr(jid));
                        Some([
                            sensor(format!("m{m}_jpos"))?,
                            sensor(format!("m{m}_jvel"))?,
                            sensor(format!("m{m}_jtrq"))?,
                        ])
                    };
                    sensors.push(ModuleSensors {
                        joint,
                        quat: sensor(format!("m{m}_quat"))?,
                        vel: sensor(format!("m{m}_vel"))?,
                        gyro: sensor(format!("m{m}_gyro"))?,
                        touch: sensor(format!("m{m}_touch"))?,
                    });
                }
                let nv = model.nv();
                let mut data = Data::new(model)?;
                data.forward()?;
                Ok(MujocoWorld {
                    data,
                    unit: vec![0.0; nv],
                    column: vec![0.0; nv],
                    sensors: Arc::new(sensors),
                    dofs: Arc::new(dofs),
                    bodies: Arc::new(bodies),
                })
            }

            /// The underlying MuJoCo data (for tests and tools).
            pub fn data(&self) -> &Data {
                &self.data
            }

            /// The underlying MuJoCo data, taken out of the world.
            pub fn into_data(self) -> Data {
                self.data
            }

            /// The underlying MuJoCo data, mutable (tests set initial velocities through it).
            pub fn data_mut(&mut self) -> &mut Data {
                &mut self.data
            }
        }

        impl Backend for MujocoBackend {
            type World = MujocoWorld;

            fn name(&self) -> &'static str {
                $engine
            }

            fn locks_joints(&self) -> bool {
                true
            }

            fn build_on(
                &self,
                body: &Phenotype,
                physics: &PhysicsConfig,
                ground: &Ground,
            ) -> Result<MujocoWorld, SimError> {
                let doc = mjcf::to_mjcf_on(body, physics, ground, "robot")?;
                MujocoWorld::from_mjcf_with_files(&doc.xml, &doc.files, "robot", body.modules.len())
            }

            fn build_locked_on(
                &self,
                body: &Phenotype,
                physics: &PhysicsConfig,
                ground: &Ground,
                locks: &[(usize, f64)],
            ) -> Result<MujocoWorld, SimError> {
                let doc = mjcf::to_mjcf_locked_on(body, physics, ground, "robot", locks)?;
                MujocoWorld::from_mjcf_with_files(
                    &doc.xml,
                    &doc.files,
                    "robot (locked joints)",
                    body.modules.len(),
                )
            }
        }

        impl World for MujocoWorld {
            type Snapshot = MujocoSnapshot;

            fn timestep(&self) -> f64 {
                self.data.model().timestep()
            }
            fn time(&self) -> f64 {
                self.data.time()
            }
            fn modules(&self) -> usize {
                self.sensors.len()
            }
            fn joints(&self) -> usize {
                self.dofs.len()
            }
            fn reset(&mut self) {
                self.data.reset();
                // Derived quantities of the initial posture; a forward pass on a valid model at
                // rest cannot raise an error.
                let _ = self.data.forward();
            }
            fn snapshot(&self) -> Result<MujocoSnapshot, SimError> {
                Ok(MujocoSnapshot {
                    snap: self.data.snapshot()?,
                    sensors: self.sensors.clone(),
                    dofs: self.dofs.clone(),
                    bodies: self.bodies.clone(),
                })
            }
            fn fork(s: &MujocoSnapshot) -> Result<Self, SimError> {
                let mut data = Data::new(s.snap.model_arc().clone())?;
                data.restore(&s.snap);
                let nv = data.model().nv();
                Ok(MujocoWorld {
                    data,
                    unit: vec![0.0; nv],
                    column: vec![0.0; nv],
                    sensors: s.sensors.clone(),
                    dofs: s.dofs.clone(),
                    bodies: s.bodies.clone(),
                })
            }
            fn restore(&mut self, s: &MujocoSnapshot) {
                self.data.restore(&s.snap);
            }

            fn read_sensors(&self, out: &mut [ModuleReading]) {
                let s = self.data.sensordata();
                let v3 = |a: usize| [s[a], s[a + 1], s[a + 2]];
                for (r, ms) in out.iter_mut().zip(self.sensors.iter()) {
                    if let Some([p, v, t]) = ms.joint {
                        r.joint_angle = s[p];
                        r.joint_speed = s[v];
                        r.joint_torque = s[t];
                    }
                    r.gravity = gravity_in_frame([
                        s[ms.quat],
                        s[ms.quat + 1],
                        s[ms.quat + 2],
                        s[ms.quat + 3],
                    ]);
                    r.linvel = v3(ms.vel);
                    r.angvel = v3(ms.gyro);
                    r.touch = s[ms.touch];
                }
            }

            fn joint_speeds(&self, out: &mut [f64]) {
                let qvel = self.data.qvel();
                for (o, &d) in out.iter_mut().zip(self.dofs.iter()) {
                    *o = qvel[d];
                }
            }

            fn add_joint_speeds(&mut self, dv: &[f64]) {
                let qvel = self.data.qvel_mut();
                for (&d, &v) in self.dofs.iter().zip(dv) {
                    qvel[d] += v;
                }
            }

            fn joint_inverse_inertias(&mut self, out: &mut [f64]) {
                for (o, &d) in out.iter_mut().zip(self.dofs.iter()) {
                    self.unit[d] = 1.0;
                    self.data.solve_mass(&mut self.column, &self.unit);
                    self.unit[d] = 0.0;
                    *o = self.column[d].max(0.0);
                }
            }

            fn set_torques(&mut self, torques: &[f64]) {
                // Actuators are emitted in joint order, one motor (gear 1) per hinge.
                self.data.ctrl_mut().copy_from_slice(torques);
            }

            #[inline]
            fn step(&mut self) -> Result<(), SimError> {
                Ok(self.data.step()?)
            }

            fn com(&self) -> [f64; 3] {
                self.data.subtree_com(0)
            }

            fn module_poses(&self, out: &mut [Pose]) {
                for (o, &b) in out.iter_mut().zip(self.bodies.iter()) {
                    *o = Pose {
                        position: self.data.body_position(b),
                        quat: self.data.body_quat(b),
                    };
                }
            }

            fn transfer_from(&mut self, snap: &MujocoSnapshot) -> Result<(), SimError> {
                Ok(self.data.transfer_state(&snap.snap)?)
            }

            fn unstable(&self) -> bool {
                let c = self.com();
                self.data.instability().any()
                    || !c.iter().all(|x| x.is_finite() && x.abs() < SANE_EXTENT)
            }
        }
    };
}
pub(crate) use mujoco_backend;

mujoco_backend!(modevo_mujoco22, "mujoco");

/// The version of the MuJoCo library this backend runs ("2.2.2").
pub use modevo_mujoco22::version_string;
