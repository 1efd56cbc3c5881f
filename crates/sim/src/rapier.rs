//! The Rapier backend (rapier3d-f64 0.36): the same phenotype as a reduced-coordinate
//! multibody, so the controller and the evaluation protocol can be re-run in a second engine
//! (docs/notes/crossval.md).
//!
//! Modelling choices, each mirroring the MJCF writer (crates/model/src/mjcf) where Rapier allows:
//! * every module is a cuboid collider of the module's mass (density = mass / volume) on
//!   its own dynamic body, friction `physics.friction` combined with the floor's by `Max`
//!   (MuJoCo's rule), restitution 0; the floor is a fixed half-space z ≤ 0; contacts
//!   are as stiff as Rapier's defaults, and with `contacts = "stiff"` keep the defaults'
//!   stiffness per step at any timestep (docs/decisions.md, "Contacts that converge");
//! * hinges are multibody revolute joints (reduced coordinates, like MuJoCo): limits ±range,
//!   viscous damping `physics.joint_damping` (implicit, as in MuJoCo's Euler) and dry
//!   friction `physics.joint_friction` per hinge DOF, nothing on the free root (Rapier's
//!   default of 0.1 is overwritten); parent and child collide;
//! * motors: Rapier has no joint-torque input, so ±τ·axis are applied as body torques on
//!   child and parent (they project to exactly τ on the hinge DOF);
//! * sleeping, CCD and contact recycling are off (recycling reuses contact points while a
//!   pair moves less than a tolerance), and `length_unit` is the module scale (0.1 m) so
//!   Rapier's tolerances fit 5–10 cm boxes. A multibody's contacts always get per-point
//!   friction without a twist row (Rapier's generic contact path); a lone body (a robot
//!   without joints) gets Rapier's default "simplified" model. Both brake a sliding box
//!   at μg (tests/physics.rs), Rapier's per-point "Coulomb" model for lone bodies only at
//!   0.94 μg.
//!
//! A world is single-threaded (rapier's `parallel` feature stays off) and its whole state
//! is cloned for a snapshot, so results are bit-identical for any thread count.

use super::{gravity_in_frame, Backend, SimError, World, SANE_EXTENT};
use modevo_model::control::ModuleReading;
use modevo_model::phenotype::Phenotype;
use modevo_model::physics::PhysicsConfig;
use modevo_model::terrain::Ground;
use rapier3d_f64::na::Unit;
use rapier3d_f64::prelude::*;
use std::sync::Arc;

/// Builds Rapier worlds.
#[derive(Clone, Copy, Debug, Default)]
pub struct RapierBackend {
    /// Weld the root module to the world (for test rigs such as a pendulum).
    pub fixed_root: bool,
    /// Rapier's numerical settings (the defaults are modevo's choices, module doc).
    pub settings: RapierSettings,
}

/// Rapier's own numerical knobs, for studying how much results depend on them
/// (docs/notes/crossval.md); not a config-file section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RapierSettings {
    /// Length that Rapier's tolerances are scaled to (m): the size of a module.
    pub length_unit: f64,
    /// Reuse contact points while a pair moves less than 0.05 `length_unit`.
    pub contact_recycling: bool,
    /// Per-point Coulomb friction instead of the simplified model (one friction row per
    /// manifold plus a "twist" row that resists spinning about the contact normal). Only
    /// bodies outside a multibody see it: a multibody's contacts are always per point.
    pub coulomb_friction: bool,
    /// Solver iterations (substeps) per step.
    pub solver_iterations: usize,
    /// Natural frequency of contacts with the floor (Hz): their stiffness.
    pub floor_contact_hz: f64,
}

impl Default for RapierSettings {
    fn default() -> Self {
        let d = IntegrationParameters::default();
        RapierSettings {
            length_unit: 0.1,
            contact_recycling: false,
            coulomb_friction: false,
            solver_iterations: d.num_solver_iterations,
            floor_contact_hz: d.static_contact_softness.natural_frequency,
        }
    }
}

/// One hinge: the bodies it joins and where its DOF sits in the multibody.
#[derive(Clone, Copy, Debug)]
struct Hinge {
    parent: usize,
    child: usize,
    /// Hinge axis in the parent's body frame.
    axis_in_parent: Vector,
    /// Multibody link of the child module.
    link: usize,
    /// Index of the hinge DOF in the multibody's generalized vectors.
    dof: usize,
}

/// What never changes after building: handles, masses, the joint map, the settings.
#[derive(Clone, Debug)]
struct Layout {
    params: IntegrationParameters,
    gravity: Vector,
    bodies: Vec<RigidBodyHandle>,
    colliders: Vec<ColliderHandle>,
    masses: Vec<f64>,
    total_mass: f64,
    hinges: Vec<Hinge>,
    multibody: Option<MultibodyIndex>,
}

/// The whole mutable physics state: what a snapshot clones.
#[derive(Clone)]
struct State {
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    time: f64,
    /// Motor torques applied during the next (and the last) step.
    torques: Vec<f64>,
    /// Rapier quarantined a body whose state went non-finite.
    blown_up: bool,
}

/// A frozen Rapier world.
pub struct RapierSnapshot {
    state: State,
    layout: Arc<Layout>,
    initial: Arc<State>,
}

/// One robot in Rapier.
pub struct RapierWorld {
    state: State,
    layout: Arc<Layout>,
    /// The dropped posture at time 0, for `reset`.
    initial: Arc<State>,
    /// Rapier's per-step scratch memory (not part of the physics state).
    pipeline: PhysicsPipeline,
}

fn vec3(v: &::nalgebra::Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

fn quat(q: &::nalgebra::UnitQuaternion<f64>) -> Rotation {
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

fn rapier_err(what: impl Into<String>) -> SimError {
    SimError::Rapier(what.into())
}

impl RapierBackend {
    fn params(&self, physics: &PhysicsConfig) -> IntegrationParameters {
        let s = &self.settings;
        let mut p = IntegrationParameters {
            dt: physics.timestep,
            length_unit: s.length_unit,
            contact_recycling: s.contact_recycling,
            num_solver_iterations: s.solver_iterations.max(1),
            max_ccd_substeps: 0,
            ..IntegrationParameters::default()
        };
        if s.coulomb_friction {
            p.friction_model = FrictionModel::Coulomb;
        }
        let scale = physics.contacts.rapier_frequency_scale(physics.timestep);
        p.static_contact_softness.natural_frequency = s.floor_contact_hz * scale;
        p.contact_softness.natural_frequency *= scale;
        p.min_ccd_dt = p.dt / 100.0;
        p
    }
}

/// The ground's colliders, all on one fixed body (friction set by the caller): the floor
/// half-space (tilted for a slope, lowered below a field), one cuboid per step, and a
/// height field triangulated along the same diagonals as MuJoCo's.
fn ground_colliders(ground: &Ground) -> Vec<ColliderBuilder> {
    let floor = |normal: Vector, z: f64| {
        let b = ColliderBuilder::halfspace(Unit::new_unchecked(normal));
        if z == 0.0 {
            b
        } else {
            b.translation(Vector::new(0.0, 0.0, z))
        }
    };
    match ground {
        Ground::Flat => vec![floor(Vector::Z, 0.0)],
        Ground::Plane { normal: n } => vec![floor(Vector::new(n[0], n[1], n[2]), 0.0)],
        Ground::Steps(boxes) => {
            let mut v = vec![floor(Vector::Z, 0.0)];
            for b in boxes {
                v.push(
                    ColliderBuilder::cuboid(b.half[0], b.half[1], b.half[2]).position(
                        Pose::from_parts(
                            Vector::new(b.centre[0], b.centre[1], b.centre[2]),
                            Rotation::from_axis_angle(Vector::Z, b.yaw),
                        ),
                    ),
                );
            }
            v
        }
        Ground::Field(g) => {
            // Parry's field lies in its local x–z plane with heights along y: row i runs
            // along local z, column j along x. Turned +90° about x, local z becomes world
            // −y, so parry row i is MuJoCo's row nrow − 1 − i; the cells' diagonals then
            // join the same corners as MuJoCo's prisms ((−x, −y) to (+x, +y)).
            let (nrow, ncol) = (g.nrow, g.ncol);
            let mut heights = Vec::with_capacity(nrow * ncol);
            for j in 0..ncol {
                for i in 0..nrow {
                    heights.push(g.elevation * g.data[(nrow - 1 - i) * ncol + j] as f64);
                }
            }
            let heights = rapier3d_f64::parry::utils::Array2::new(nrow, ncol, heights);
            let scale = Vector::new(2.0 * g.half[0], 1.0, 2.0 * g.half[1]);
            vec![
                floor(Vector::Z, ground.floor_z()),
                ColliderBuilder::heightfield_with_flags(
                    heights,
                    scale,
                    HeightFieldFlags::FIX_INTERNAL_EDGES,
                )
                .position(Pose::from_parts(
                    Vector::new(0.0, 0.0, g.z_min),
                    Rotation::from_axis_angle(Vector::X, std::f64::consts::FRAC_PI_2),
                )),
            ]
        }
    }
}

impl Backend for RapierBackend {
    type World = RapierWorld;

    fn name(&self) -> &'static str {
        "rapier"
    }

    fn build_on(
        &self,
        body: &Phenotype,
        physics: &PhysicsConfig,
        ground: &Ground,
    ) -> Result<RapierWorld, SimError> {
        let lift = Vector::new(0.0, 0.0, ground.lift(body, physics.drop_height));
        let mut bodies = RigidBodySet::new();
        let mut colliders = ColliderSet::new();
        let mut multibody_joints = MultibodyJointSet::new();
        let floor = bodies.insert(RigidBodyBuilder::fixed());
        for c in ground_colliders(ground) {
            colliders.insert_with_parent(
                c.friction(physics.friction)
                    .friction_combine_rule(CoefficientCombineRule::Max),
                floor,
                &mut bodies,
            );
        }
        let mut handles = Vec::with_capacity(body.modules.len());
        let mut collider_handles = Vec::with_capacity(body.modules.len());
        let mut poses = Vec::with_capacity(body.modules.len());
        for (i, m) in body.modules.iter().enumerate() {
            let pose = Pose::from_parts(vec3(&m.position) + lift, quat(&m.rotation));
            let rb = if i == 0 && self.fixed_root {
                RigidBodyBuilder::fixed()
            } else {
                RigidBodyBuilder::dynamic()
            };
            let h = bodies.insert(rb.pose(pose).can_sleep(false));
            let hs = m.half_size;
            let volume = 8.0 * hs.x * hs.y * hs.z;
            let density = if volume > 0.0 {
                m.mass / volume
            } else {
                physics.density
            };
            let c = colliders.insert_with_parent(
                ColliderBuilder::cuboid(hs.x, hs.y, hs.z)
                    .density(density)
                    .friction(physics.friction)
                    .friction_combine_rule(CoefficientCombineRule::Max)
                    .restitution(0.0),
                h,
                &mut bodies,
            );
            handles.push(h);
            collider_handles.push(c);
            poses.push(pose);
        }
        for j in &body.joints {
            let axis = vec3(&j.axis).normalize();
            let frame = Pose::from_parts(
                vec3(&j.anchor) + lift,
                Rotation::from_rotation_arc(Vector::X, axis),
            );
            let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(poses[j.parent].inverse() * frame)
                .local_frame2(poses[j.child].inverse() * frame)
                .limits(JointAxis::AngX, [-j.range, j.range])
                .contacts_enabled(true)
                .build();
            multibody_joints
                .insert(handles[j.parent], handles[j.child], joint, true)
                .ok_or_else(|| {
                    rapier_err(format!(
                        "hinge {}→{} cannot join the multibody",
                        j.parent, j.child
                    ))
                })?;
        }
        // Resolve the root (free or fixed) so DOF indices are final, then set every DOF's
        // damping and dry friction.
        let mut hinges = Vec::with_capacity(body.joints.len());
        let mut multibody = None;
        if let Some(&root) = handles.first().filter(|_| !body.joints.is_empty()) {
            let index = multibody_joints
                .rigid_body_link(root)
                .ok_or_else(|| rapier_err("the root is not in a multibody"))?
                .multibody;
            let links: Vec<usize> = body
                .joints
                .iter()
                .map(|j| {
                    multibody_joints
                        .rigid_body_link(handles[j.child])
                        .map(|l| l.id)
                        .ok_or_else(|| rapier_err(format!("module {} has no link", j.child)))
                })
                .collect::<Result<_, _>>()?;
            let mb = multibody_joints
                .get_multibody_mut(index)
                .ok_or_else(|| rapier_err("multibody vanished"))?;
            mb.forward_kinematics(&bodies, true);
            mb.damping_mut().fill(0.0);
            mb.frictions_mut().fill(0.0);
            for (j, &link) in body.joints.iter().zip(&links) {
                let dof = mb
                    .link(link)
                    .ok_or_else(|| rapier_err("missing multibody link"))?
                    .assembly_id();
                mb.damping_mut()[dof] = physics.joint_damping;
                mb.frictions_mut()[dof] = physics.joint_friction;
                let axis = vec3(&j.axis).normalize();
                hinges.push(Hinge {
                    parent: j.parent,
                    child: j.child,
                    axis_in_parent: poses[j.parent].rotation.inverse() * axis,
                    link,
                    dof,
                });
            }
            multibody = Some(index);
        }
        let masses: Vec<f64> = handles.iter().map(|&h| bodies[h].mass()).collect();
        let total_mass = masses.iter().sum();
        let layout = Layout {
            params: self.params(physics),
            gravity: Vector::new(0.0, 0.0, -physics.gravity),
            bodies: handles,
            colliders: collider_handles,
            masses,
            total_mass,
            hinges,
            multibody,
        };
        let state = State {
            bodies,
            colliders,
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints,
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            time: 0.0,
            torques: vec![0.0; body.joints.len()],
            blown_up: false,
        };
        Ok(RapierWorld {
            initial: Arc::new(state.clone()),
            state,
            layout: Arc::new(layout),
            pipeline: PhysicsPipeline::new(),
        })
    }
}

impl RapierWorld {
    fn multibody(&self) -> Option<&Multibody> {
        self.layout
            .multibody
            .and_then(|i| self.state.multibody_joints.get_multibody(i))
    }

    /// Total mass of the robot (kg).
    pub fn total_mass(&self) -> f64 {
        self.layout.total_mass
    }

    /// Sets the gravity vector (m/s², world frame) from the next step on, e.g. to tilt it
    /// so the floor becomes a slope in a test. Snapshots taken before keep theirs.
    pub fn set_gravity(&mut self, g: [f64; 3]) {
        Arc::make_mut(&mut self.layout).gravity = Vector::new(g[0], g[1], g[2]);
    }

    /// Sets the speed of joint `j` (rad/s), e.g. to start a test rig moving.
    pub fn set_joint_speed(&mut self, j: usize, speed: f64) {
        let (Some(i), Some(h)) = (self.layout.multibody, self.layout.hinges.get(j)) else {
            return;
        };
        if let Some(mb) = self.state.multibody_joints.get_multibody_mut(i) {
            mb.generalized_velocity_mut()[h.dof] = speed;
        }
    }

    /// Sets the root module's velocity, world frame (m/s, rad/s); for a multibody the
    /// joints keep their speeds, so the whole robot moves along.
    pub fn set_root_velocity(&mut self, linvel: [f64; 3], angvel: [f64; 3]) {
        if !self.state.bodies[self.layout.bodies[0]].is_dynamic() {
            return;
        }
        match self.layout.multibody {
            Some(i) => {
                if let Some(mb) = self.state.multibody_joints.get_multibody_mut(i) {
                    let mut v = mb.generalized_velocity_mut();
                    for k in 0..3 {
                        v[k] = linvel[k];
                        v[3 + k] = angvel[k];
                    }
                }
            }
            None => {
                if let Some(rb) = self.state.bodies.get_mut(self.layout.bodies[0]) {
                    rb.set_linvel(Vector::from_array(linvel), true);
                    rb.set_angvel(Vector::from_array(angvel), true);
                }
            }
        }
    }

    /// World position of module `m`'s centre (m).
    pub fn module_position(&self, m: usize) -> [f64; 3] {
        self.state.bodies[self.layout.bodies[m]]
            .translation()
            .to_array()
    }

    /// World orientation of module `m` as a unit quaternion (w, x, y, z).
    pub fn module_rotation(&self, m: usize) -> [f64; 4] {
        let q = *self.state.bodies[self.layout.bodies[m]].rotation();
        [q.w, q.x, q.y, q.z]
    }

    /// Applies the stored motor torques as body torques ±τ·axis for the next step.
    fn apply_torques(&mut self) {
        let st = &mut self.state;
        for &h in &self.layout.bodies {
            if let Some(rb) = st.bodies.get_mut(h) {
                rb.reset_torques(false);
            }
        }
        for (hinge, &tau) in self.layout.hinges.iter().zip(&st.torques) {
            if tau == 0.0 {
                continue;
            }
            let parent = self.layout.bodies[hinge.parent];
            let axis = *st.bodies[parent].rotation() * hinge.axis_in_parent;
            st.bodies[self.layout.bodies[hinge.child]].add_torque(axis * tau, false);
            st.bodies[parent].add_torque(-axis * tau, false);
        }
    }
}

impl World for RapierWorld {
    type Snapshot = RapierSnapshot;

    fn timestep(&self) -> f64 {
        self.layout.params.dt
    }
    fn time(&self) -> f64 {
        self.state.time
    }
    fn modules(&self) -> usize {
        self.layout.bodies.len()
    }
    fn joints(&self) -> usize {
        self.layout.hinges.len()
    }
    fn reset(&mut self) {
        self.state = (*self.initial).clone();
        self.pipeline = PhysicsPipeline::new();
    }
    fn snapshot(&self) -> Result<RapierSnapshot, SimError> {
        Ok(RapierSnapshot {
            state: self.state.clone(),
            layout: self.layout.clone(),
            initial: self.initial.clone(),
        })
    }
    fn fork(s: &RapierSnapshot) -> Result<Self, SimError> {
        Ok(RapierWorld {
            state: s.state.clone(),
            layout: s.layout.clone(),
            initial: s.initial.clone(),
            pipeline: PhysicsPipeline::new(),
        })
    }
    fn restore(&mut self, s: &RapierSnapshot) {
        self.state = s.state.clone();
        self.layout = s.layout.clone();
        self.initial = s.initial.clone();
        // A fresh pipeline, exactly as `fork` has: restored and forked worlds then agree.
        self.pipeline = PhysicsPipeline::new();
    }

    fn read_sensors(&self, out: &mut [ModuleReading]) {
        let st = &self.state;
        let dt = self.layout.params.dt;
        for (m, r) in out.iter_mut().enumerate().take(self.layout.bodies.len()) {
            let rb = &st.bodies[self.layout.bodies[m]];
            let q = *rb.rotation();
            r.gravity = gravity_in_frame([q.w, q.x, q.y, q.z]);
            let inv = q.inverse();
            r.linvel = (inv * rb.linvel()).to_array();
            r.angvel = (inv * rb.angvel()).to_array();
            let impulse: f64 = st
                .narrow_phase
                .contact_pairs_with(self.layout.colliders[m])
                .map(|p| p.total_impulse_magnitude())
                .sum();
            r.touch = if dt > 0.0 { impulse / dt } else { 0.0 };
        }
        if let Some(mb) = self.multibody() {
            for (h, &tau) in self.layout.hinges.iter().zip(&st.torques) {
                let Some(r) = out.get_mut(h.child) else {
                    continue;
                };
                if let Some(link) = mb.link(h.link) {
                    r.joint_angle = link.joint().coords()[3];
                }
                r.joint_speed = mb.generalized_velocity()[h.dof];
                r.joint_torque = tau;
            }
        }
    }

    fn joint_speeds(&self, out: &mut [f64]) {
        if let Some(mb) = self.multibody() {
            let v = mb.generalized_velocity();
            for (o, h) in out.iter_mut().zip(&self.layout.hinges) {
                *o = v[h.dof];
            }
        }
    }

    fn add_joint_speeds(&mut self, dv: &[f64]) {
        let Some(i) = self.layout.multibody else {
            return;
        };
        if let Some(mb) = self.state.multibody_joints.get_multibody_mut(i) {
            let mut v = mb.generalized_velocity_mut();
            for (h, &d) in self.layout.hinges.iter().zip(dv) {
                v[h.dof] += d;
            }
        }
    }

    fn joint_inverse_inertias(&mut self, out: &mut [f64]) {
        let Some(i) = self.layout.multibody else {
            return;
        };
        let st = &mut self.state;
        if let Some(mb) = st.multibody_joints.get_multibody_mut(i) {
            // (M⁻¹)_jj at the current posture, the free root's coupling included.
            let inv = mb.dof_inverse_inertia(&st.bodies);
            for (o, h) in out.iter_mut().zip(&self.layout.hinges) {
                *o = inv[h.dof].max(0.0);
            }
        }
    }

    fn set_torques(&mut self, torques: &[f64]) {
        self.state.torques.copy_from_slice(torques);
    }

    fn step(&mut self) -> Result<(), SimError> {
        self.apply_torques();
        let st = &mut self.state;
        self.pipeline.step(
            self.layout.gravity,
            &self.layout.params,
            &mut st.islands,
            &mut st.broad_phase,
            &mut st.narrow_phase,
            &mut st.bodies,
            &mut st.colliders,
            &mut st.impulse_joints,
            &mut st.multibody_joints,
            &mut st.soft_bodies,
            &mut st.ccd,
            &(),
            &(),
        );
        st.time += self.layout.params.dt;
        if !self.pipeline.quarantine().is_empty() {
            st.blown_up = true;
        }
        Ok(())
    }

    fn module_poses(&self, out: &mut [crate::Pose]) {
        for (m, o) in out.iter_mut().enumerate().take(self.layout.bodies.len()) {
            *o = crate::Pose {
                position: self.module_position(m),
                quat: self.module_rotation(m),
            };
        }
    }

    fn com(&self) -> [f64; 3] {
        let mut c = Vector::ZERO;
        for (&h, &m) in self.layout.bodies.iter().zip(&self.layout.masses) {
            c += self.state.bodies[h].center_of_mass() * m;
        }
        (c / self.layout.total_mass.max(f64::MIN_POSITIVE)).to_array()
    }

    fn unstable(&self) -> bool {
        if self.state.blown_up {
            return true;
        }
        let finite = self.layout.bodies.iter().all(|&h| {
            let rb = &self.state.bodies[h];
            rb.translation().is_finite()
                && rb.rotation().is_finite()
                && rb.linvel().is_finite()
                && rb.angvel().is_finite()
        });
        let c = self.com();
        !finite || !c.iter().all(|x| x.is_finite() && x.abs() < SANE_EXTENT)
    }
}
