//! Headless rendering: MuJoCo's OpenGL renderer drawing into an OSMesa (software GL)
//! context, so images need no display and no GPU (docs/render.md, "How headless rendering works").
//!
//! Order of calls (MuJoCo's `record` sample): create an OSMesa context and make it current,
//! `mjr_makeContext`, `mjr_setBuffer(mjFB_OFFSCREEN)`; per image `mjv_updateScene`,
//! `mjr_render`, `mjr_readPixels`, then flip the rows (OpenGL reads bottom row first).

use super::model::zeroed_box;
use super::{ffi, handlers, init, Data, Model, MujocoError};
use std::ffi::{c_int, c_uchar, c_void};
use std::marker::PhantomData;
use std::ptr::NonNull;

/// The few OSMesa entry points used here (`GL/osmesa.h`); build.rs links libOSMesa.
mod osmesa {
    use std::ffi::{c_int, c_uchar, c_uint, c_void};

    /// `GL_RGBA`, the colour format of the OSMesa buffer.
    pub const RGBA: c_uint = 0x1908;
    /// `GL_UNSIGNED_BYTE`, the buffer's component type.
    pub const UNSIGNED_BYTE: c_uint = 0x1401;

    extern "C" {
        pub fn OSMesaCreateContextExt(
            format: c_uint,
            depth_bits: c_int,
            stencil_bits: c_int,
            accum_bits: c_int,
            sharelist: *mut c_void,
        ) -> *mut c_void;
        pub fn OSMesaMakeCurrent(
            ctx: *mut c_void,
            buffer: *mut c_void,
            kind: c_uint,
            width: c_int,
            height: c_int,
        ) -> c_uchar;
        pub fn OSMesaDestroyContext(ctx: *mut c_void);
    }
}

/// Extra scene slots beyond the model's own geoms (decorations, lights' markers).
const EXTRA_GEOMS: usize = 1000;
/// Distance (m) from a directional light's shadow origin to the look-at point.
const LIGHT_HEIGHT: f64 = 5.0;
/// The largest image side accepted (OSMesa's own limit is 16384).
pub const MAX_SIDE: u32 = 8192;

/// A free camera looking at a point (MuJoCo's `mjCAMERA_FREE`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraSpec {
    /// The point looked at (world frame, m), e.g. the robot's centre of mass.
    pub lookat: [f64; 3],
    /// Distance from the camera to `lookat` (m).
    pub distance: f64,
    /// Heading of the view (degrees): 90 looks along +y, 0 along +x.
    pub azimuth: f64,
    /// Pitch of the view (degrees): negative looks down.
    pub elevation: f64,
}

impl CameraSpec {
    /// A three-quarter view from the front-left and above, at `distance`.
    pub fn looking_at(lookat: [f64; 3], distance: f64) -> Self {
        CameraSpec {
            lookat,
            distance,
            azimuth: 120.0,
            elevation: -25.0,
        }
    }
}

/// An RGB image, 8 bits per channel, rows top first.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// `width * height * 3` bytes, row-major from the top-left pixel.
    pub rgb: Vec<u8>,
}

/// What a renderer was made for: rendering another model's data would index the GL
/// resources (meshes, textures, skins) of this one, so it is refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Fingerprint([i32; 7]);

impl Fingerprint {
    fn of(m: &ffi::mjModel) -> Self {
        Fingerprint([
            m.nbody, m.ngeom, m.nmesh, m.nskin, m.ntex, m.nmat, m.nhfield,
        ])
    }
}

/// A headless renderer for one model's data.
///
/// It owns an OSMesa context, a MuJoCo GPU context and a scene. OpenGL contexts belong
/// to a thread, so a `Renderer` is neither `Send` nor `Sync`: make it on the thread that
/// renders, and keep it there. Several renderers may live on one thread; each makes its
/// context current before drawing.
pub struct Renderer {
    osmesa: NonNull<c_void>,
    /// The OSMesa window buffer (RGBA); MuJoCo draws into its own offscreen buffer, but the
    /// context needs one to be current. Must outlive the OSMesa context.
    window: Vec<u8>,
    context: Box<ffi::mjrContext>,
    scene: Box<ffi::mjvScene>,
    option: ffi::mjvOption,
    perturb: ffi::mjvPerturb,
    /// Whether `context` / `scene` hold MuJoCo allocations that Drop must free.
    context_made: bool,
    scene_made: bool,
    width: u32,
    height: u32,
    model: Fingerprint,
    _not_send: PhantomData<*mut ()>,
}

impl std::fmt::Debug for Renderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Renderer")
            .field("width", &self.width)
            .field("height", &self.height)
            .finish_non_exhaustive()
    }
}

impl Renderer {
    /// Makes a renderer of `width × height` images of `model`'s data. If the model's
    /// offscreen buffer (`<visual><global offwidth offheight>`) is smaller, the GPU context
    /// is made from a copy with a large enough buffer; `model` itself is not changed.
    pub fn new(model: &Model, width: u32, height: u32) -> Result<Renderer, MujocoError> {
        init()?;
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(MujocoError::Render(format!(
                "image size {width}x{height} is out of range (1 to {MAX_SIDE} pixels a side)"
            )));
        }
        let (ow, oh) = model.offscreen_size();
        let resized;
        let source = if ow >= width && oh >= height {
            model
        } else {
            let mut copy = model.clone();
            copy.set_offscreen_size(ow.max(width), oh.max(height));
            resized = copy;
            &resized
        };

        // SAFETY: OSMesaCreateContextExt takes plain values and a null share list; it
        // returns null on failure, handled below.
        let ctx =
            unsafe { osmesa::OSMesaCreateContextExt(osmesa::RGBA, 24, 8, 0, std::ptr::null_mut()) };
        let osmesa = NonNull::new(ctx).ok_or_else(|| {
            MujocoError::Render("OSMesa could not create an OpenGL context".into())
        })?;
        let mut option = ffi::mjvOption::default();
        let mut perturb = ffi::mjvPerturb::default();
        // From here on Drop cleans up whatever was made, on any early return.
        let mut r = Renderer {
            osmesa,
            window: vec![0; width as usize * height as usize * 4],
            context: zeroed_box(),
            scene: zeroed_box(),
            option: ffi::mjvOption::default(),
            perturb: ffi::mjvPerturb::default(),
            context_made: false,
            scene_made: false,
            width,
            height,
            model: Fingerprint::of(model.raw()),
            _not_send: PhantomData,
        };
        r.make_current()?;
        let maxgeom = (model.ngeom() + EXTRA_GEOMS).min(i32::MAX as usize) as c_int;
        let (scene, context) = (r.scene.as_mut() as *mut _, r.context.as_mut() as *mut _);
        // SAFETY: option/perturb/scene/context are exclusively owned, zeroed or defaulted
        // structs that MuJoCo initialises; the model is valid for the call. The flags are
        // set before each allocating call so Drop frees exactly what exists, even if an
        // mju_error unwinds out of the next call.
        handlers::catching(|| unsafe {
            ffi::mjv_defaultOption(&mut option);
            ffi::mjv_defaultPerturb(&mut perturb);
            ffi::mjv_defaultScene(scene);
            ffi::mjr_defaultContext(context);
        })?;
        r.option = option;
        r.perturb = perturb;
        r.scene_made = true;
        // SAFETY: as above; mjv_makeScene allocates the scene's buffers for `model`.
        handlers::catching(|| unsafe { ffi::mjv_makeScene(model.as_ptr(), scene, maxgeom) })?;
        r.context_made = true;
        // SAFETY: the OSMesa context is current on this thread (make_current above), which
        // mjr_makeContext needs to load OpenGL and upload the model's resources; `source`
        // has the same resources as `model`, with a big enough offscreen buffer.
        handlers::catching(|| unsafe {
            ffi::mjr_makeContext(
                source.as_ptr(),
                context,
                ffi::mjtFontScale::mjFONTSCALE_100 as c_int,
            );
            ffi::mjr_setBuffer(ffi::mjtFramebuffer::mjFB_OFFSCREEN as c_int, context);
        })?;
        let c = r.context.as_ref();
        if c.currentBuffer != ffi::mjtFramebuffer::mjFB_OFFSCREEN as c_int {
            return Err(MujocoError::Render(
                "MuJoCo could not make its offscreen framebuffer (OpenGL lacks framebuffer objects?)"
                    .into(),
            ));
        }
        // SAFETY: the context was made above and is current.
        let max = unsafe { ffi::mjr_maxViewport(r.context.as_ref()) };
        if (max.width as i64) < width as i64 || (max.height as i64) < height as i64 {
            return Err(MujocoError::Render(format!(
                "the offscreen buffer is only {}x{} pixels, {width}x{height} were asked for",
                max.width, max.height
            )));
        }
        Ok(r)
    }

    /// Image width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Image height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    fn make_current(&mut self) -> Result<(), MujocoError> {
        // SAFETY: the context is live; `window` holds width*height RGBA bytes and outlives
        // the context (it is freed after OSMesaDestroyContext in Drop).
        let ok = unsafe {
            osmesa::OSMesaMakeCurrent(
                self.osmesa.as_ptr(),
                self.window.as_mut_ptr() as *mut c_void,
                osmesa::UNSIGNED_BYTE,
                self.width as c_int,
                self.height as c_int,
            )
        };
        if ok == 0 {
            return Err(MujocoError::Render(
                "OSMesa could not make its OpenGL context current".into(),
            ));
        }
        Ok(())
    }

    /// Renders `data` (of the model this renderer was made for) as seen by `camera`.
    pub fn render(&mut self, data: &Data, camera: &CameraSpec) -> Result<Image, MujocoError> {
        if Fingerprint::of(data.model().raw()) != self.model {
            return Err(MujocoError::Render(
                "this renderer was made for another model".into(),
            ));
        }
        let valid = camera.lookat.iter().all(|x| x.is_finite())
            && camera.azimuth.is_finite()
            && camera.elevation.is_finite()
            && camera.distance.is_finite()
            && camera.distance > 0.0;
        if !valid {
            return Err(MujocoError::Render(format!(
                "camera has a non-finite or non-positive value: {camera:?}"
            )));
        }
        self.make_current()?;
        let mut cam = ffi::mjvCamera {
            type_: ffi::mjtCamera::mjCAMERA_FREE as c_int,
            fixedcamid: -1,
            trackbodyid: -1,
            lookat: camera.lookat,
            distance: camera.distance,
            azimuth: camera.azimuth,
            elevation: camera.elevation,
        };
        let viewport = ffi::mjrRect {
            left: 0,
            bottom: 0,
            width: self.width as c_int,
            height: self.height as c_int,
        };
        let (w, h) = (self.width as usize, self.height as usize);
        let mut rgb = vec![0u8; w * h * 3];
        let (m, d) = (data.model().as_ptr(), data.as_ptr());
        let (opt, pert) = (&self.option as *const _, &self.perturb as *const _);
        let scene = self.scene.as_mut() as *mut ffi::mjvScene;
        // SAFETY: the scene was made for a model with this fingerprint. mjv_updateScene
        // takes `mjData*` but only reads the state (Data is not Sync, so nothing steps it
        // meanwhile); it writes the scene and the camera, both exclusively ours.
        handlers::catching(|| unsafe {
            ffi::mjv_updateScene(
                m,
                d,
                opt,
                pert,
                &mut cam,
                ffi::mjtCatBit::mjCAT_ALL as c_int,
                scene,
            );
        })?;
        follow_with_shadows(&mut self.scene, &mut self.context, camera);
        let (scene, context) = (
            self.scene.as_mut() as *mut _,
            self.context.as_mut() as *mut _,
        );
        // SAFETY: the context was made with this scene's model and is current on this
        // thread; `rgb` has the w*h*3 bytes that mjr_readPixels writes for this viewport,
        // and no depth is asked for.
        handlers::catching(|| unsafe {
            ffi::mjr_setBuffer(ffi::mjtFramebuffer::mjFB_OFFSCREEN as c_int, context);
            ffi::mjr_render(viewport, scene, context);
            ffi::mjr_readPixels(
                rgb.as_mut_ptr() as *mut c_uchar,
                std::ptr::null_mut(),
                viewport,
                context,
            );
        })?;
        flip_rows(&mut rgb, w * 3);
        Ok(Image {
            width: self.width,
            height: self.height,
            rgb,
        })
    }
}

/// Puts the shadow map of directional lights around the camera's look-at point. MuJoCo
/// renders a directional light's shadows in a box of half-width `shadowClip` (the model's
/// extent × `shadowclip`, ~10 m here) around the light's position, a fixed point: blocky
/// shadows near the origin, none once a robot walks out of the box. Moving the light above
/// the look-at point along its own direction changes no shading, and a box fitted to the
/// view gives sharp shadows wherever the robot is.
fn follow_with_shadows(
    scene: &mut ffi::mjvScene,
    context: &mut ffi::mjrContext,
    camera: &CameraSpec,
) {
    let n = (scene.nlight.max(0) as usize).min(scene.lights.len());
    for light in scene.lights[..n].iter_mut() {
        let dir = light.dir.map(f64::from);
        let norm = dir.iter().map(|x| x * x).sum::<f64>().sqrt();
        if light.directional != 0 && light.headlight == 0 && norm > 1e-9 {
            for ((p, &c), d) in light.pos.iter_mut().zip(&camera.lookat).zip(dir) {
                *p = (c - LIGHT_HEIGHT * d / norm) as f32;
            }
        }
    }
    context.shadowClip = camera.distance.max(0.5) as f32;
}

/// Reverses the order of rows (`stride` bytes each) in place.
fn flip_rows(pixels: &mut [u8], stride: usize) {
    let rows = pixels.len() / stride.max(1);
    for r in 0..rows / 2 {
        let (top, bottom) = pixels.split_at_mut((rows - 1 - r) * stride);
        top[r * stride..(r + 1) * stride].swap_with_slice(&mut bottom[..stride]);
    }
}

impl Drop for Renderer {
    fn drop(&mut self) {
        // The GPU context's objects belong to our OpenGL context: make it current first
        // (another renderer on this thread may have made its own current since).
        let current = self.make_current().is_ok();
        if self.context_made && current {
            // SAFETY: the context was initialised by mjr_defaultContext/mjr_makeContext and
            // is freed once; our GL context is current. mjr_freeContext only deletes the
            // objects it finds (ids not zero) and frees its arrays.
            let _ = handlers::catching(|| unsafe { ffi::mjr_freeContext(self.context.as_mut()) });
        }
        if self.scene_made {
            // SAFETY: the scene was initialised by mjv_defaultScene (and maybe
            // mjv_makeScene) and is freed once; mjv_freeScene frees only what was allocated.
            let _ = handlers::catching(|| unsafe { ffi::mjv_freeScene(self.scene.as_mut()) });
        }
        // SAFETY: release the thread's current context (null context and buffer is
        // OSMesa's "make nothing current"), then destroy ours once; `window` is freed only
        // after this, when the fields drop.
        unsafe {
            osmesa::OSMesaMakeCurrent(std::ptr::null_mut(), std::ptr::null_mut(), 0, 0, 0);
            osmesa::OSMesaDestroyContext(self.osmesa.as_ptr());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flip_rows_reverses_rows() {
        let mut p = vec![1, 1, 2, 2, 3, 3];
        flip_rows(&mut p, 2);
        assert_eq!(p, vec![3, 3, 2, 2, 1, 1]);
        let mut q = vec![1, 2, 3, 4];
        flip_rows(&mut q, 2);
        assert_eq!(q, vec![3, 4, 1, 2]);
    }
}
