//! Compiled MuJoCo models.

use super::{ffi, handlers, init, screen, MujocoError};
use std::ffi::{c_char, CStr, CString};
use std::path::Path;
use std::ptr::NonNull;

/// MuJoCo's error buffer size; the docs' examples use 1000 and messages fit in it.
const ERROR_BUF: usize = 1000;
/// Name the MJCF text gets inside the in-memory VFS.
const VFS_NAME: &str = "model.xml";

thread_local! {
    /// One reusable VFS per thread for `Model::from_xml_str`.
    static VFS: std::cell::RefCell<Option<Box<ffi::mjVFS>>> = const { std::cell::RefCell::new(None) };
}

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
        unsafe { ffi::mj_deleteModel(self.ptr.as_ptr()) }
    }
}

impl Clone for Model {
    fn clone(&self) -> Self {
        // SAFETY: mj_copyModel with a null destination allocates a deep copy of a valid model.
        let p = unsafe { ffi::mj_copyModel(std::ptr::null_mut(), self.ptr.as_ptr()) };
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
    /// Compiles MJCF text, read through an in-memory VFS (no temporary files). `label`
    /// names the model in error messages (e.g. the file it came from). The text is first
    /// checked against modevo's limits ([`super::screen`]).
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
        let too_large = |what: &str| MujocoError::Load {
            model: label.to_owned(),
            message: format!("{what} larger than 2 GiB"),
        };
        let mut entries: Vec<(CString, &[u8])> = Vec::with_capacity(files.len() + 1);
        entries.push((
            CString::new(VFS_NAME).expect("no NUL in constant"),
            xml.as_bytes(),
        ));
        for (name, bytes) in files {
            let c = CString::new(name.as_str()).map_err(|_| MujocoError::Load {
                model: label.to_owned(),
                message: format!("file name {name:?} contains a NUL byte"),
            })?;
            entries.push((c, bytes.as_slice()));
        }
        for (name, bytes) in &entries {
            i32::try_from(bytes.len()).map_err(|_| too_large(&name.to_string_lossy()))?;
        }
        let mut err = vec![0 as c_char; ERROR_BUF];
        let result = VFS.with(|cell| {
            let mut slot = cell.borrow_mut();
            // mjVFS is ~2 MB: allocate it zeroed on the heap, never on the stack, once per
            // thread (allocating and clearing it costs more than compiling a small model).
            let vfs = slot.get_or_insert_with(|| {
                let mut v: Box<ffi::mjVFS> = zeroed_box();
                // SAFETY: v is a valid, exclusively owned mjVFS.
                unsafe { ffi::mj_defaultVFS(v.as_mut()) };
                v
            });
            handlers::catching(|| {
                // SAFETY: vfs is a valid mjVFS owned by this thread and holds no file (every
                // use below removes the ones it adds); mj_makeEmptyFileVFS allocates `len`
                // bytes for each new slot (every len fits an i32, checked above), which we
                // fill with exactly `len` bytes; mj_loadXML reads the VFS and writes at most
                // ERROR_BUF-1 bytes into `err`.
                unsafe {
                    let mut added = 0;
                    for (name, bytes) in &entries {
                        if ffi::mj_makeEmptyFileVFS(vfs.as_mut(), name.as_ptr(), bytes.len() as i32)
                            != 0
                        {
                            break;
                        }
                        let slot = (vfs.nfile - 1) as usize;
                        std::ptr::copy_nonoverlapping(
                            bytes.as_ptr(),
                            vfs.filedata[slot] as *mut u8,
                            bytes.len(),
                        );
                        added += 1;
                    }
                    let m = if added == entries.len() {
                        ffi::mj_loadXML(
                            entries[0].0.as_ptr(),
                            vfs.as_ref(),
                            err.as_mut_ptr(),
                            (ERROR_BUF - 1) as i32,
                        )
                    } else {
                        std::ptr::null_mut()
                    };
                    // Last in, first out: MuJoCo 2.2's mj_deleteFileVFS never ends when the
                    // file is not the VFS's last (its loop that moves the later files
                    // forward does not advance).
                    for (name, _) in entries[..added].iter().rev() {
                        ffi::mj_deleteFileVFS(vfs.as_mut(), name.as_ptr());
                    }
                    m
                }
            })
            .inspect_err(|_| {
                // An error unwound out of mj_loadXML: start from a fresh VFS next time.
                // SAFETY: vfs is valid; mj_deleteVFS frees whatever files it holds.
                unsafe { ffi::mj_deleteVFS(vfs.as_mut()) };
            })
        });
        Self::finish(result, &err, label)
    }

    /// Compiles an MJCF file (relative includes and assets resolve against its folder).
    /// The file and what it includes are first checked against modevo's limits
    /// ([`super::screen`]).
    pub fn from_xml_file(path: &Path) -> Result<Model, MujocoError> {
        init()?;
        let label = path.display().to_string();
        // Also refuses what is not a regular file, before MuJoCo opens it.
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
                ffi::mj_loadXML(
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
    /// None if every one is. MuJoCo 2.2 compiles `timestep="nan"` or `timestep="-1"` and then
    /// steps nothing meaningful, so every model that enters modevo is checked here: the
    /// options (timestep > 0; gravity, wind, magnetic field finite; medium density and
    /// viscosity, impratio and the tolerances ≥ 0, impratio > 0), and per joint and geom
    /// the dry friction, armature, stiffness and surface friction (finite; friction and
    /// armature ≥ 0) and the body masses (finite, ≥ 0). Joint damping must be finite but
    /// may be negative: MuJoCo integrates it, and tests use it to provoke a blow-up that
    /// the evaluation must contain ([physics] configs refuse it).
    pub fn unphysical(&self) -> Option<String> {
        use modevo_base::physical::{unphysical, Element, Settings};
        fn sl<'a, T>(ptr: *const T, len: usize) -> &'a [T] {
            if len == 0 || ptr.is_null() {
                &[]
            } else {
                // SAFETY: a non-null array of the model, `len` long (mjmodel.h's sizes),
                // that lives as long as the model.
                unsafe { std::slice::from_raw_parts(ptr, len) }
            }
        }
        let m = self.raw();
        let o = &m.opt;
        let (nv, njnt, ngeom, nbody) = (self.nv(), self.njnt(), self.ngeom(), self.nbody());
        let (jntid, fl, arm, damp, stiff, gf, mass) = (
            sl(m.dof_jntid, nv),
            sl(m.dof_frictionloss, nv),
            sl(m.dof_armature, nv),
            sl(m.dof_damping, nv),
            sl(m.jnt_stiffness, njnt),
            sl(m.geom_friction, 3 * ngeom),
            sl(m.body_mass, nbody),
        );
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

    /// Size (width, height) of the offscreen render buffer, `<visual><global offwidth
    /// offheight>` (MuJoCo's default 640 × 480): the largest image a renderer made from
    /// this model can produce.
    pub fn offscreen_size(&self) -> (u32, u32) {
        let g = &self.raw().vis.global;
        (g.offwidth.max(0) as u32, g.offheight.max(0) as u32)
    }

    /// Sets the offscreen render buffer size; it takes effect in renderers made afterwards.
    pub fn set_offscreen_size(&mut self, width: u32, height: u32) {
        let g = &mut self.raw_mut().vis.global;
        g.offwidth = width.min(i32::MAX as u32) as i32;
        g.offheight = height.min(i32::MAX as u32) as i32;
    }

    /// Size of the mjData stack in mjtNums, used by the next `Data::new`.
    pub fn set_nstack(&mut self, nstack: usize) {
        self.raw_mut().nstack = nstack.min(i32::MAX as usize) as i32;
    }

    /// Index of the named object, or `NoSuchName`.
    pub fn id(&self, kind: ObjectKind, name: &str) -> Result<usize, MujocoError> {
        let missing = || MujocoError::NoSuchName {
            kind: kind.name(),
            name: name.to_owned(),
        };
        let c = CString::new(name).map_err(|_| missing())?;
        // SAFETY: model pointer valid; c is NUL-terminated.
        let id = unsafe { ffi::mj_name2id(self.as_ptr(), kind.raw() as i32, c.as_ptr()) };
        usize::try_from(id).map_err(|_| missing())
    }

    /// Name of object `id` of `kind`, if it has one.
    pub fn name(&self, kind: ObjectKind, id: usize) -> Option<String> {
        // SAFETY: mj_id2name returns null or a pointer into the model's name buffer.
        let p = unsafe { ffi::mj_id2name(self.as_ptr(), kind.raw() as i32, id as i32) };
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
        unsafe { std::slice::from_raw_parts(self.raw().body_mass, self.nbody()) }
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

/// A zero-initialised heap value of a plain C struct (large ones must not touch the stack).
/// Only for MuJoCo structs for which all-zero bytes are a valid value.
pub(crate) fn zeroed_box<T>() -> Box<T> {
    let layout = std::alloc::Layout::new::<T>();
    // SAFETY: T here is a plain C struct (mjVFS, mjvScene, mjrContext) for which all-zero bytes is a valid value;
    // the layout is non-zero-sized; a null return is handled by handle_alloc_error.
    unsafe {
        let p = std::alloc::alloc_zeroed(layout) as *mut T;
        if p.is_null() {
            std::alloc::handle_alloc_error(layout);
        }
        Box::from_raw(p)
    }
}
