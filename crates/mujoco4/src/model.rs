//! Compiled MuJoCo models.

use super::library::api;
use super::{ffi, handlers, init, screen, MujocoError};
use std::ffi::{c_char, CStr, CString};
use std::path::Path;
use std::ptr::NonNull;

/// MuJoCo's error buffer size; the docs' examples use 1000 and messages fit in it.
const ERROR_BUF: usize = 1000;
/// Name the MJCF text gets inside the in-memory VFS.
const VFS_NAME: &str = "model.xml";

/// Kinds of named objects looked up with [`Model::id`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObjectKind {
    Body,
    Joint,
    Geom,
    Actuator,
    Sensor,
}

impl ObjectKind {
    fn raw(self) -> ffi::mjtObj {
        match self {
            ObjectKind::Body => ffi::mjtObj::mjOBJ_BODY,
            ObjectKind::Joint => ffi::mjtObj::mjOBJ_JOINT,
            ObjectKind::Geom => ffi::mjtObj::mjOBJ_GEOM,
            ObjectKind::Actuator => ffi::mjtObj::mjOBJ_ACTUATOR,
            ObjectKind::Sensor => ffi::mjtObj::mjOBJ_SENSOR,
        }
    }

    fn name(self) -> &'static str {
        match self {
            ObjectKind::Body => "body",
            ObjectKind::Joint => "joint",
            ObjectKind::Geom => "geom",
            ObjectKind::Actuator => "actuator",
            ObjectKind::Sensor => "sensor",
        }
    }
}

/// An in-memory VFS (`mjVFS`, an opaque handle since MuJoCo 3), deleted on drop.
struct Vfs(Box<ffi::mjVFS>);

impl Vfs {
    fn new() -> Vfs {
        // Boxed: the handle keeps one address for its whole life.
        let mut v = Box::<ffi::mjVFS>::default();
        // SAFETY: v is a valid, exclusively owned mjVFS; mj_defaultVFS allocates its
        // implementation, freed by mj_deleteVFS in Drop.
        unsafe { api().mj_defaultVFS(v.as_mut()) };
        Vfs(v)
    }

    /// Copies `bytes` into the VFS under `name`; MuJoCo's code (0, 2: repeated name,
    /// -1: failed).
    fn add(&mut self, name: &CStr, bytes: &[u8]) -> i32 {
        let Ok(n) = i32::try_from(bytes.len()) else {
            return -1;
        };
        // SAFETY: the VFS is valid; name is NUL-terminated; MuJoCo copies n bytes from a
        // buffer of that length.
        unsafe { api().mj_addBufferVFS(self.0.as_mut(), name.as_ptr(), bytes.as_ptr().cast(), n) }
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: the VFS was initialised by mj_defaultVFS and is deleted exactly once.
        unsafe { api().mj_deleteVFS(self.0.as_mut()) }
    }
}

/// A compiled model (`mjModel`), freed on drop.
pub struct Model {
    ptr: NonNull<ffi::mjModel>,
}

// SAFETY: an mjModel is a plain heap block with no thread affinity; after compilation modevo
// only mutates it through `&mut self`, so shared references are read-only.
unsafe impl Send for Model {}
// SAFETY: see above: `&Model` gives read-only access; MuJoCo reads mjModel concurrently
// from many threads in its own samples (one mjData per thread).
unsafe impl Sync for Model {}

impl Drop for Model {
    fn drop(&mut self) {
        // SAFETY: ptr came from mj_loadXML/mj_copyModel and is freed exactly once here.
        unsafe { api().mj_deleteModel(self.ptr.as_ptr()) }
    }
}

impl Clone for Model {
    fn clone(&self) -> Self {
        // SAFETY: mj_copyModel with a null destination allocates a deep copy of a valid model.
        let p = unsafe { api().mj_copyModel(std::ptr::null_mut(), self.ptr.as_ptr()) };
        Model {
            ptr: NonNull::new(p).expect("mj_copyModel ran out of memory"),
        }
    }
}

impl std::fmt::Debug for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Model")
            .field("nbody", &self.nbody())
            .field("njnt", &self.njnt())
            .field("nu", &self.nu())
            .field("nsensor", &self.nsensor())
            .finish()
    }
}

fn error_text(buf: &[c_char]) -> String {
    // SAFETY: MuJoCo writes a NUL-terminated string into the zero-initialised buffer; the
    // last byte is never written, so a terminator exists.
    let s = one_paragraph(&unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy());
    if s.is_empty() {
        String::from("unknown error (MuJoCo gave no message)")
    } else {
        s
    }
}

/// MuJoCo's message on one line: its parser puts the element and line after a blank line
/// ("XML Error: …\n\nElement 'geom', line 3"), its compiler the object on a line of its
/// own; modevo's errors are one paragraph.
fn one_paragraph(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

impl Model {
    /// Compiles MJCF text, read through an in-memory VFS (no temporary files), after it is
    /// checked against modevo's limits ([`super::screen`]). `label` names the model in
    /// error messages (e.g. the file it came from).
    pub fn from_xml_str(xml: &str, label: &str) -> Result<Model, MujocoError> {
        Self::from_xml_str_with_files(xml, &[], label)
    }

    /// As [`Model::from_xml_str`], with the files the MJCF names (e.g. a height field's
    /// `terrain.bin`) put into the VFS beside it as (name, contents).
    pub fn from_xml_str_with_files(
        xml: &str,
        files: &[(String, Vec<u8>)],
        label: &str,
    ) -> Result<Model, MujocoError> {
        init()?;
        screen::check_str(xml, label)?;
        let load_error = |message: String| MujocoError::Load {
            model: label.to_owned(),
            message,
        };
        let mut vfs = Vfs::new();
        let main = CString::new(VFS_NAME).expect("no NUL in constant");
        let mut entries: Vec<(&str, CString, &[u8])> = vec![(VFS_NAME, main, xml.as_bytes())];
        for (name, bytes) in files {
            let c = CString::new(name.as_str())
                .map_err(|_| load_error(format!("file name {name:?} contains a NUL byte")))?;
            entries.push((name, c, bytes));
        }
        for (name, c, bytes) in &entries {
            match vfs.add(c, bytes) {
                0 => {}
                2 => return Err(load_error(format!("file {name:?} is given twice"))),
                _ if bytes.len() > i32::MAX as usize => {
                    return Err(load_error(format!("{name} is larger than 2 GiB")))
                }
                code => {
                    return Err(load_error(format!(
                        "MuJoCo could not put {name} into its VFS (code {code})"
                    )))
                }
            }
        }
        let mut err = vec![0 as c_char; ERROR_BUF];
        let result = handlers::catching(|| {
            // SAFETY: the VFS holds the files; the name is NUL-terminated; `err` has
            // ERROR_BUF bytes and MuJoCo writes at most ERROR_BUF-1.
            unsafe {
                api().mj_loadXML(
                    entries[0].1.as_ptr(),
                    vfs.0.as_ref(),
                    err.as_mut_ptr(),
                    (ERROR_BUF - 1) as i32,
                )
            }
        });
        drop(vfs);
        Self::finish(result, &err, label)
    }

    /// Compiles an MJCF file (relative includes and assets resolve against its folder).
    /// The file and what it includes are first checked against modevo's limits
    /// ([`super::screen`]).
    pub fn from_xml_file(path: &Path) -> Result<Model, MujocoError> {
        init()?;
        let label = path.display().to_string();
        // Also refuses what is not a regular file (with the OS's message for a missing
        // one, clearer than MuJoCo's), before MuJoCo opens it.
        screen::check_file(path)?;
        let cpath =
            CString::new(path.as_os_str().as_encoded_bytes()).map_err(|_| MujocoError::Load {
                model: label.clone(),
                message: "path contains a NUL byte".into(),
            })?;
        let mut err = vec![0 as c_char; ERROR_BUF];
        let result = handlers::catching(|| {
            // SAFETY: cpath is NUL-terminated; a null VFS makes MuJoCo read the file itself;
            // `err` has ERROR_BUF bytes and MuJoCo writes at most ERROR_BUF-1.
            unsafe {
                api().mj_loadXML(
                    cpath.as_ptr(),
                    std::ptr::null(),
                    err.as_mut_ptr(),
                    (ERROR_BUF - 1) as i32,
                )
            }
        });
        Self::finish(result, &err, &label)
    }

    fn finish(
        result: Result<*mut ffi::mjModel, MujocoError>,
        err: &[c_char],
        label: &str,
    ) -> Result<Model, MujocoError> {
        match result {
            Ok(p) => match NonNull::new(p) {
                Some(ptr) => {
                    let model = Model { ptr };
                    match model.unphysical() {
                        None => Ok(model),
                        Some(message) => Err(MujocoError::Load {
                            model: label.to_owned(),
                            message,
                        }),
                    }
                }
                None => Err(MujocoError::Load {
                    model: label.to_owned(),
                    message: error_text(err),
                }),
            },
            Err(MujocoError::Runtime(message)) => Err(MujocoError::Load {
                model: label.to_owned(),
                message,
            }),
            Err(e) => Err(e),
        }
    }

    /// The first setting that cannot be physical, as a sentence naming it and its value;
    /// None if every one is. The same checks as crates/mujoco22's `Model::unphysical` (so
    /// both engines refuse the same models): the options (timestep > 0; gravity, wind,
    /// magnetic field finite; medium density and viscosity, the tolerances ≥ 0, impratio
    /// positive), and per joint and geom the dry friction, armature, stiffness and surface
    /// friction (finite; friction and armature ≥ 0) and the body masses (finite, ≥ 0).
    /// Joint damping must be finite but may be negative (tests use it to provoke a blow-up).
    pub fn unphysical(&self) -> Option<String> {
        use modevo_base::physical::{unphysical, Element, Settings};
        let m = self.raw();
        let o = &m.opt;
        let (nv, njnt, ngeom, nbody) = (self.nv(), self.njnt(), self.ngeom(), self.nbody());
        // SAFETY: these arrays have the sizes given in mjmodel.h (nv, njnt, 3·ngeom, nbody)
        // and live as long as the model.
        let (jntid, fl, arm, damp, stiff, gf, mass) = unsafe {
            use super::slice as sl;
            (
                sl(m.dof_jntid, nv),
                sl(m.dof_frictionloss, nv),
                sl(m.dof_armature, nv),
                sl(m.dof_damping, nv),
                sl(m.jnt_stiffness, njnt),
                sl(m.geom_friction, 3 * ngeom),
                sl(m.body_mass, nbody),
            )
        };
        let settings = Settings {
            timestep: o.timestep,
            gravity: o.gravity,
            wind: o.wind,
            magnetic: o.magnetic,
            density: o.density,
            viscosity: o.viscosity,
            tolerance: o.tolerance,
            noslip_tolerance: o.noslip_tolerance,
            impratio: o.impratio,
            dof_joint: jntid,
            dof_frictionloss: fl,
            dof_armature: arm,
            dof_damping: damp,
            joint_stiffness: stiff,
            geom_friction: gf,
            body_mass: mass,
        };
        unphysical(&settings, |kind, i| {
            let kind = match kind {
                Element::Joint => ObjectKind::Joint,
                Element::Geom => ObjectKind::Geom,
                Element::Body => ObjectKind::Body,
            };
            self.name(kind, i)
        })
    }

    pub(crate) fn raw(&self) -> &ffi::mjModel {
        // SAFETY: ptr is a valid mjModel for the lifetime of self.
        unsafe { self.ptr.as_ref() }
    }

    fn raw_mut(&mut self) -> &mut ffi::mjModel {
        // SAFETY: ptr is valid and `&mut self` guarantees exclusive access.
        unsafe { self.ptr.as_mut() }
    }

    pub(crate) fn as_ptr(&self) -> *const ffi::mjModel {
        self.ptr.as_ptr()
    }

    pub fn nq(&self) -> usize {
        self.raw().nq as usize
    }
    pub fn nv(&self) -> usize {
        self.raw().nv as usize
    }
    pub fn nu(&self) -> usize {
        self.raw().nu as usize
    }
    /// Activation states (`dim(act)`; 0 for plain motors).
    pub fn na(&self) -> usize {
        self.raw().na as usize
    }
    pub fn nbody(&self) -> usize {
        self.raw().nbody as usize
    }
    pub fn njnt(&self) -> usize {
        self.raw().njnt as usize
    }
    pub fn ngeom(&self) -> usize {
        self.raw().ngeom as usize
    }
    pub fn nsensor(&self) -> usize {
        self.raw().nsensor as usize
    }
    pub fn nsensordata(&self) -> usize {
        self.raw().nsensordata as usize
    }

    /// Physics timestep (s).
    pub fn timestep(&self) -> f64 {
        self.raw().opt.timestep
    }
    pub fn set_timestep(&mut self, dt: f64) {
        self.raw_mut().opt.timestep = dt;
    }

    /// Gravity vector (m/s²).
    pub fn gravity(&self) -> [f64; 3] {
        self.raw().opt.gravity
    }

    /// Size in bytes of the mjData arena (the stack and the constraint data together,
    /// `<size memory>`), used by the next `Data::new`. MuJoCo 2.2's `nstack` counted
    /// mjtNums of stack alone.
    pub fn set_arena_bytes(&mut self, bytes: usize) {
        self.raw_mut().narena = bytes.min(i64::MAX as usize) as i64;
    }

    /// Index of the named object, or `NoSuchName`.
    pub fn id(&self, kind: ObjectKind, name: &str) -> Result<usize, MujocoError> {
        let missing = || MujocoError::NoSuchName {
            kind: kind.name(),
            name: name.to_owned(),
        };
        let c = CString::new(name).map_err(|_| missing())?;
        // SAFETY: model pointer valid; c is NUL-terminated.
        let id = unsafe { api().mj_name2id(self.as_ptr(), kind.raw() as i32, c.as_ptr()) };
        usize::try_from(id).map_err(|_| missing())
    }

    /// Name of object `id` of `kind`, if it has one.
    pub fn name(&self, kind: ObjectKind, id: usize) -> Option<String> {
        let id = i32::try_from(id).ok()?;
        // SAFETY: mj_id2name returns null or a pointer into the model's name buffer.
        let p = unsafe { api().mj_id2name(self.as_ptr(), kind.raw() as i32, id) };
        if p.is_null() {
            None
        } else {
            // SAFETY: non-null names are NUL-terminated inside the model.
            Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
        }
    }

    /// `(address, dimension)` of sensor `id` in `Data::sensordata`.
    pub fn sensor_slice(&self, id: usize) -> (usize, usize) {
        assert!(id < self.nsensor(), "sensor index out of range");
        let m = self.raw();
        // SAFETY: sensor_adr and sensor_dim are arrays of nsensor ints; id < nsensor.
        unsafe {
            (
                *m.sensor_adr.add(id) as usize,
                *m.sensor_dim.add(id) as usize,
            )
        }
    }

    /// `(address, dimension)` of the named sensor in `Data::sensordata`.
    pub fn sensor(&self, name: &str) -> Result<(usize, usize), MujocoError> {
        Ok(self.sensor_slice(self.id(ObjectKind::Sensor, name)?))
    }

    /// Total mass of all bodies (kg).
    pub fn total_mass(&self) -> f64 {
        self.body_masses().iter().sum()
    }

    /// Mass of every body, world (0) first.
    pub fn body_masses(&self) -> &[f64] {
        // SAFETY: body_mass is an array of nbody mjtNums owned by the model.
        unsafe { super::slice(self.raw().body_mass, self.nbody()) }
    }

    /// The body geom `id` belongs to (0 = world: floor and other static geoms).
    pub fn geom_body(&self, id: usize) -> usize {
        assert!(id < self.ngeom(), "geom index out of range");
        // SAFETY: geom_bodyid has ngeom entries.
        unsafe { *self.raw().geom_bodyid.add(id) as usize }
    }

    /// Radius of geom `id`'s bounding sphere around its centre (m; 0 for planes).
    pub fn geom_radius(&self, id: usize) -> f64 {
        assert!(id < self.ngeom(), "geom index out of range");
        // SAFETY: geom_rbound has ngeom entries.
        unsafe { *self.raw().geom_rbound.add(id) }
    }

    /// qpos address of joint `id`.
    pub fn joint_qpos_adr(&self, id: usize) -> usize {
        assert!(id < self.njnt(), "joint index out of range");
        // SAFETY: jnt_qposadr has njnt entries.
        unsafe { *self.raw().jnt_qposadr.add(id) as usize }
    }

    /// qvel (dof) address of joint `id`.
    pub fn joint_dof_adr(&self, id: usize) -> usize {
        assert!(id < self.njnt(), "joint index out of range");
        // SAFETY: jnt_dofadr has njnt entries.
        unsafe { *self.raw().jnt_dofadr.add(id) as usize }
    }
}
