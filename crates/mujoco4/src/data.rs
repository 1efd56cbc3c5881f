//! Simulation state (`mjData`), reused across evaluations.

use super::library::api;
use super::{ffi, handlers, Model, MujocoError};
use std::ptr::NonNull;
use std::sync::Arc;

/// MuJoCo's instability warnings since the last reset (counts of `mjData.warning`).
/// After one of these MuJoCo resets the state by itself and goes on, so the counters are
/// the only trace: check them after stepping.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Instability {
    pub bad_qpos: u32,
    pub bad_qvel: u32,
    pub bad_qacc: u32,
    pub bad_ctrl: u32,
}

impl Instability {
    /// True when any instability warning fired.
    pub fn any(&self) -> bool {
        self.bad_qpos + self.bad_qvel + self.bad_qacc + self.bad_ctrl > 0
    }
}

impl std::fmt::Display for Instability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "BADQPOS {} BADQVEL {} BADQACC {} BADCTRL {}",
            self.bad_qpos, self.bad_qvel, self.bad_qacc, self.bad_ctrl
        )
    }
}

/// A frozen copy of a [`Data`], only ever read (by `Data::restore`, `Data::transfer_state`),
/// hence `Sync`.
pub struct Snapshot(Data);

// SAFETY: a Snapshot exposes no mutation: its Data is only read, by mj_copyData in
// `Data::restore` and mj_getState in `Data::transfer_state`, which take `const mjData*` and
// only read it. Concurrent reads of one mjData from several threads are therefore sound.
unsafe impl Sync for Snapshot {}

impl Snapshot {
    /// Simulation time when the snapshot was taken.
    pub fn time(&self) -> f64 {
        self.0.time()
    }

    /// The model of the snapshotted data.
    pub fn model_arc(&self) -> &Arc<Model> {
        self.0.model_arc()
    }
}

/// The state of one simulation of a [`Model`], which it keeps alive.
pub struct Data {
    ptr: NonNull<ffi::mjData>,
    model: Arc<Model>,
}

// SAFETY: an mjData is a heap block owned exclusively by this value; MuJoCo has no thread
// affinity, so moving it to another thread is sound. It is not Sync: stepping mutates it.
unsafe impl Send for Data {}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: ptr came from mj_makeData and is freed exactly once here.
        unsafe { api().mj_deleteData(self.ptr.as_ptr()) }
    }
}

/// The integration state [`Data::transfer_state`] carries over: time, qpos, qvel, act,
/// the history buffers (actuator/sensor delays), plastic state, plugin state and the
/// solver's warm start. What MuJoCo 2.2's layer copies (time, qpos, qvel, act, warm start),
/// plus the parts of the state that MuJoCo 3 and 4 added.
const TRANSFER_STATE: i32 =
    ffi::mjtState::mjSTATE_FULLPHYSICS as i32 | ffi::mjtState::mjSTATE_WARMSTART as i32;

macro_rules! slice {
    ($(#[$doc:meta])* $name:ident, $name_mut:ident, $field:ident, $len:expr) => {
        $(#[$doc])*
        pub fn $name(&self) -> &[f64] {
            let n = $len(self.model.raw()) as usize;
            // SAFETY: MuJoCo allocates this array with the given length for this model;
            // &self forbids concurrent mutation.
            unsafe { super::slice(self.raw().$field, n) }
        }
        $(#[$doc])*
        pub fn $name_mut(&mut self) -> &mut [f64] {
            let n = $len(self.model.raw()) as usize;
            // SAFETY: as above, and &mut self gives exclusive access.
            unsafe { super::slice_mut(self.raw_mut().$field, n) }
        }
    };
}

impl Data {
    /// Allocates data for `model` (make one per thread and reuse it).
    pub fn new(model: Arc<Model>) -> Result<Data, MujocoError> {
        super::init()?;
        // SAFETY: model is a valid compiled model kept alive by the Arc stored alongside.
        let p = handlers::catching(|| unsafe { api().mj_makeData(model.as_ptr()) })?;
        let ptr = NonNull::new(p)
            .ok_or_else(|| MujocoError::Runtime("mj_makeData could not allocate".into()))?;
        Ok(Data { ptr, model })
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The shared model handle.
    pub fn model_arc(&self) -> &Arc<Model> {
        &self.model
    }

    fn raw(&self) -> &ffi::mjData {
        // SAFETY: ptr is valid for the lifetime of self.
        unsafe { self.ptr.as_ref() }
    }

    fn raw_mut(&mut self) -> &mut ffi::mjData {
        // SAFETY: ptr is valid and &mut self gives exclusive access.
        unsafe { self.ptr.as_mut() }
    }

    /// Resets to the model's initial state (qpos0, zero velocity, time 0, warnings cleared).
    pub fn reset(&mut self) {
        // SAFETY: model and data belong together (data was made from this model).
        unsafe { api().mj_resetData(self.model.as_ptr(), self.ptr.as_ptr()) }
    }

    /// Copies the full state of `other` (same model) into this data: branch from a snapshot.
    pub fn copy_from(&mut self, other: &Data) {
        assert!(
            Arc::ptr_eq(&self.model, &other.model),
            "Data::copy_from needs data of the same model"
        );
        // SAFETY: both data were made from the same model, so their buffers have the same
        // layout; they are distinct allocations (&mut self vs &other).
        unsafe {
            api().mj_copyData(self.ptr.as_ptr(), self.model.as_ptr(), other.ptr.as_ptr());
        }
    }

    /// Advances one physics step. A MuJoCo error (e.g. the arena overflowing) resets the
    /// data and comes back as `Err`; instabilities are not errors: see [`Data::instability`].
    #[inline]
    pub fn step(&mut self) -> Result<(), MujocoError> {
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        // SAFETY: model and data belong together and are valid; &mut self is exclusive.
        let r = handlers::catching(|| unsafe { api().mj_step(m, d) });
        if r.is_err() {
            self.reset();
        }
        r
    }

    /// Computes derived quantities (positions, sensors, ...) without advancing time.
    pub fn forward(&mut self) -> Result<(), MujocoError> {
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        // SAFETY: as in `step`.
        let r = handlers::catching(|| unsafe { api().mj_forward(m, d) });
        if r.is_err() {
            self.reset();
        }
        r
    }

    /// A full copy of this data (mj_copyData) that many threads can branch from.
    pub fn snapshot(&self) -> Result<Snapshot, MujocoError> {
        let mut d = Data::new(self.model.clone())?;
        d.copy_from(self);
        Ok(Snapshot(d))
    }

    /// Continues from `snap` (same model): everything, positions and sensors included, is
    /// as it was when the snapshot was taken, so the run that follows is bit-identical to
    /// continuing the original.
    pub fn restore(&mut self, snap: &Snapshot) {
        self.copy_from(&snap.0);
    }

    /// Takes over the integration state (time, qpos, qvel, act, warm start, and MuJoCo's
    /// newer history, plastic and plugin state) of a snapshot of another model with the
    /// same degrees of freedom (e.g. the same robot with equality constraints added), then
    /// recomputes everything else (`mj_forward`).
    pub fn transfer_state(&mut self, snap: &Snapshot) -> Result<(), MujocoError> {
        let src = &snap.0;
        let (a, b) = (self.model.raw(), src.model.raw());
        if (a.nq, a.nv, a.na) != (b.nq, b.nv, b.na) {
            return Err(MujocoError::Runtime(format!(
                "state transfer between models of different sizes (nq {} vs {}, nv {} vs {})",
                a.nq, b.nq, a.nv, b.nv
            )));
        }
        let (ma, mb) = (self.model.as_ptr(), src.model.as_ptr());
        // SAFETY: both models are valid; mj_stateSize only reads their sizes.
        let (na, nb) = unsafe {
            (
                api().mj_stateSize(ma, TRANSFER_STATE),
                api().mj_stateSize(mb, TRANSFER_STATE),
            )
        };
        if na != nb {
            return Err(MujocoError::Runtime(format!(
                "state transfer between models of different state sizes ({na} vs {nb} numbers)"
            )));
        }
        let mut state = vec![0.0; na.max(0) as usize];
        self.reset();
        // SAFETY: `state` holds mj_stateSize(model, TRANSFER_STATE) numbers for both models
        // (checked equal); each model is used with its own data; src is only read.
        unsafe {
            api().mj_getState(mb, src.ptr.as_ptr(), state.as_mut_ptr(), TRANSFER_STATE);
            api().mj_setState(ma, self.ptr.as_ptr(), state.as_ptr(), TRANSFER_STATE);
        }
        self.forward()
    }

    /// Solves M·x = y with the mass matrix factorised in the last step or forward pass
    /// (`mj_solveM`); `x` and `y` have length nv.
    pub fn solve_mass(&mut self, x: &mut [f64], y: &[f64]) {
        let nv = self.model.nv();
        assert!(
            x.len() == nv && y.len() == nv,
            "solve_mass needs vectors of length nv"
        );
        let (m, d) = (self.model.as_ptr(), self.ptr.as_ptr());
        // SAFETY: model and data belong together; x and y are distinct buffers of nv values
        // (x is &mut, y is &); n = 1 right-hand side.
        unsafe { api().mj_solveM(m, d, x.as_mut_ptr(), y.as_ptr(), 1) }
    }

    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.raw().time
    }

    slice!(
        /// Generalised positions.
        qpos, qpos_mut, qpos, |m: &ffi::mjModel| m.nq);
    slice!(
        /// Generalised velocities.
        qvel, qvel_mut, qvel, |m: &ffi::mjModel| m.nv);
    slice!(
        /// Actuator activations (empty for plain motors).
        act, act_mut, act, |m: &ffi::mjModel| m.na);
    slice!(
        /// Solver warm start: part of the state that determines the next step exactly.
        qacc_warmstart, qacc_warmstart_mut, qacc_warmstart, |m: &ffi::mjModel| m.nv);
    slice!(
        /// Actuator controls (for a `motor` with gear 1: the torque in N·m).
        ctrl, ctrl_mut, ctrl, |m: &ffi::mjModel| m.nu);
    slice!(
        /// Applied generalised forces (kept across steps until changed).
        qfrc_applied, qfrc_applied_mut, qfrc_applied, |m: &ffi::mjModel| m.nv);
    slice!(
        /// Applied Cartesian force and torque per body (6 per body, world frame).
        xfrc_applied, xfrc_applied_mut, xfrc_applied, |m: &ffi::mjModel| 6 * m.nbody);
    slice!(
        /// Sensor readings; see [`Model::sensor`] for a sensor's slice.
        sensordata, sensordata_mut, sensordata, |m: &ffi::mjModel| m.nsensordata);
    slice!(
        /// Actuator forces computed in the last step, one per force output (`nout`: one
        /// per actuator for motors).
        actuator_force, actuator_force_mut, actuator_force, |m: &ffi::mjModel| m.nout);
    slice!(
        /// Actuator forces in joint space from the last step.
        qfrc_actuator, qfrc_actuator_mut, qfrc_actuator, |m: &ffi::mjModel| m.nv);

    fn vec3(&self, base: *const f64, id: usize, n: usize) -> [f64; 3] {
        assert!(id < n, "index out of range");
        // SAFETY: `base` is an n×3 array of this data (n = nbody or ngeom); id < n.
        unsafe { *(base.add(3 * id) as *const [f64; 3]) }
    }

    /// World position of body `id` (0 = world).
    pub fn body_position(&self, id: usize) -> [f64; 3] {
        self.vec3(self.raw().xpos, id, self.model.nbody())
    }

    /// World position of the centre of geom `id`.
    pub fn geom_position(&self, id: usize) -> [f64; 3] {
        self.vec3(self.raw().geom_xpos, id, self.model.ngeom())
    }

    /// World orientation of body `id` as a unit quaternion (w, x, y, z).
    pub fn body_quat(&self, id: usize) -> [f64; 4] {
        assert!(id < self.model.nbody(), "body index out of range");
        // SAFETY: xquat is an nbody×4 array; id < nbody.
        unsafe { *(self.raw().xquat.add(4 * id) as *const [f64; 4]) }
    }

    /// Centre of mass of the subtree rooted at body `id`; `id = 0` gives the whole model's.
    pub fn subtree_com(&self, id: usize) -> [f64; 3] {
        self.vec3(self.raw().subtree_com, id, self.model.nbody())
    }

    /// Number of active contacts.
    pub fn contact_count(&self) -> usize {
        self.raw().ncon.max(0) as usize
    }

    /// Instability warnings counted since the last reset.
    pub fn instability(&self) -> Instability {
        let w = &self.raw().warning;
        let n = |k: ffi::mjtWarning| w[k as usize].number.max(0) as u32;
        Instability {
            bad_qpos: n(ffi::mjtWarning::mjWARN_BADQPOS),
            bad_qvel: n(ffi::mjtWarning::mjWARN_BADQVEL),
            bad_qacc: n(ffi::mjtWarning::mjWARN_BADQACC),
            bad_ctrl: n(ffi::mjtWarning::mjWARN_BADCTRL),
        }
    }

    /// Zeroes the warning counters (without touching the state).
    pub fn clear_warnings(&mut self) {
        for w in self.raw_mut().warning.iter_mut() {
            *w = ffi::mjWarningStat::default();
        }
    }

    /// The last warning text MuJoCo emitted on this thread, if any (taken, not copied).
    pub fn take_warning_text() -> Option<String> {
        handlers::take_warning()
    }
}
