//! Pictures and films of robots (docs/render.md): a genome is developed, dropped, settled
//! and driven by its controller (the intact run of the evaluation protocol, §3.2), or an
//! MJCF file is stepped passively; frames are drawn headless by [`Renderer`] and written as
//! PNG, and, where Debian's `ffmpeg` is installed, joined into an MP4.
//!
//! The camera looks at the robot's centre of mass from [`RenderOptions::azimuth`] /
//! [`RenderOptions::elevation`], at a distance fitted to the robot's size in the first
//! frame and kept for the film, so the robot's motion shows against the floor grid.

use modevo_evolve::config::Config;
use modevo_evolve::eval::{drive, settle_world};
use modevo_model::control::Controller;
use modevo_model::genome::Genome;
use modevo_model::phenotype::develop;
use modevo_mujoco22::{CameraSpec, Data, Image, Model, MujocoError, Renderer};
use modevo_sim::scene::Scene;
use modevo_sim::{Backend, SimError, World};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::Instant;

/// Errors of rendering; bad options and inputs say what to change.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(transparent)]
    Mujoco(#[from] MujocoError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("cannot write {path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot encode the PNG {path}")]
    Png {
        path: PathBuf,
        #[source]
        source: png::EncodingError,
    },
    #[error("bad render option: {0}")]
    BadOption(String),
    #[error("ffmpeg failed to make {path}: {message}")]
    Ffmpeg { path: PathBuf, message: String },
}

/// How to render: image size, how long to simulate, where the camera is.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    pub width: u32,
    pub height: u32,
    /// Seconds of the intact run after the settle (genome) or of passive stepping (MJCF)
    /// shown: a still is taken at the end, a film spans it. 0 = the settled pose.
    pub time: f64,
    /// Camera heading (degrees; 90 looks along +y, so a robot walking along x is seen
    /// from the side).
    pub azimuth: f64,
    /// Camera pitch (degrees, negative looks down).
    pub elevation: f64,
    /// Camera distance (m); `None` fits the robot in the first frame.
    pub distance: Option<f64>,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            width: 640,
            height: 480,
            time: 0.0,
            azimuth: 120.0,
            elevation: -25.0,
            distance: None,
        }
    }
}

impl RenderOptions {
    fn check(&self) -> Result<(), RenderError> {
        let bad = |m: String| Err(RenderError::BadOption(m));
        if !(self.time.is_finite() && self.time >= 0.0) {
            return bad(format!("time must be ≥ 0 s, got {}", self.time));
        }
        if self.time > 3600.0 {
            return bad(format!("time must be at most 3600 s, got {}", self.time));
        }
        if !(self.azimuth.is_finite() && self.elevation.is_finite()) {
            return bad("camera azimuth and elevation must be finite".into());
        }
        if let Some(d) = self.distance {
            if !(d.is_finite() && d > 0.0) {
                return bad(format!("camera distance must be > 0 m, got {d}"));
            }
        }
        let max = modevo_mujoco22::MAX_RENDER_SIDE;
        if self.width == 0 || self.height == 0 || self.width > max || self.height > max {
            return bad(format!(
                "image size {}x{} is out of range (1 to {max} pixels a side)",
                self.width, self.height
            ));
        }
        Ok(())
    }
}

/// What a render produced.
#[derive(Clone, Debug, PartialEq)]
pub struct Rendered {
    /// The PNG files written, in time order.
    pub images: Vec<PathBuf>,
    /// The MP4 written by ffmpeg, if one was asked for and ffmpeg is installed.
    pub video: Option<PathBuf>,
    /// Simulated seconds shown (less than asked when the simulation blew up).
    pub sim_time: f64,
    /// False when the simulation became unstable before the end.
    pub stable: bool,
    /// Mean wall time to draw and save one frame (s), simulation excluded.
    pub seconds_per_frame: f64,
}

/// Encodes an image as an 8-bit RGB PNG.
pub fn encode_png(image: &Image) -> Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, image.width, image.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header()?;
        w.write_image_data(&image.rgb)?;
        w.finish()?;
    }
    Ok(bytes)
}

/// Writes an image as an 8-bit RGB PNG file.
pub fn write_png(image: &Image, path: &Path) -> Result<(), RenderError> {
    let bytes = encode_png(image).map_err(|source| RenderError::Png {
        path: path.to_owned(),
        source,
    })?;
    std::fs::write(path, bytes).map_err(|source| RenderError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Renders one still of a genome's robot: settled, then `opts.time` seconds of its intact
/// run, written to `path` as PNG. What the report uses for "the most resilient and the
/// fastest robot" of a front.
pub fn render_genome_png(
    genome: &Genome,
    config: &Config,
    path: &Path,
    opts: &RenderOptions,
) -> Result<Rendered, RenderError> {
    let mut out = Output::still(path);
    film_genome(genome, config, 1, opts, &mut out)?;
    Ok(out.finish())
}

/// Renders `frames` images spanning `opts.time` seconds of a genome's intact run into
/// `dir/frame_0000.png`..., and `dir/robot.mp4` when `video` is set and ffmpeg is found.
pub fn render_genome_frames(
    genome: &Genome,
    config: &Config,
    dir: &Path,
    frames: usize,
    video: bool,
    opts: &RenderOptions,
) -> Result<Rendered, RenderError> {
    let mut out = Output::film(dir, frames)?;
    film_genome(genome, config, frames, opts, &mut out)?;
    out.video(video, frames, opts.time)
}

/// Renders one still of an MJCF model stepped passively for `opts.time` seconds.
pub fn render_mjcf_png(
    mjcf: &Path,
    path: &Path,
    opts: &RenderOptions,
) -> Result<Rendered, RenderError> {
    let mut out = Output::still(path);
    film_mjcf(mjcf, 1, opts, &mut out)?;
    Ok(out.finish())
}

/// As [`render_genome_frames`], for an MJCF model stepped passively.
pub fn render_mjcf_frames(
    mjcf: &Path,
    dir: &Path,
    frames: usize,
    video: bool,
    opts: &RenderOptions,
) -> Result<Rendered, RenderError> {
    let mut out = Output::film(dir, frames)?;
    film_mjcf(mjcf, frames, opts, &mut out)?;
    out.video(video, frames, opts.time)
}

/// True when an `ffmpeg` that runs is on PATH.
pub fn ffmpeg_available() -> bool {
    Command::new("ffmpeg")
        .arg("-version")
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Joins `dir/frame_%04d.png` into an H.264 MP4 at `fps` frames per second with ffmpeg.
pub fn frames_to_mp4(dir: &Path, fps: f64, out: &Path) -> Result<(), RenderError> {
    let o = Command::new("ffmpeg")
        .args(["-y", "-loglevel", "error", "-framerate"])
        .arg(format!("{fps:.4}"))
        .arg("-i")
        .arg(dir.join("frame_%04d.png"))
        // yuv420p (what players expect) needs even sides.
        .args([
            "-vf",
            "scale=trunc(iw/2)*2:trunc(ih/2)*2",
            "-c:v",
            "libx264",
            "-pix_fmt",
            "yuv420p",
        ])
        .arg(out)
        .output()
        .map_err(|e| RenderError::Ffmpeg {
            path: out.to_owned(),
            message: e.to_string(),
        })?;
    if !o.status.success() {
        return Err(RenderError::Ffmpeg {
            path: out.to_owned(),
            message: String::from_utf8_lossy(&o.stderr).trim().to_owned(),
        });
    }
    Ok(())
}

/// Simulation step of each frame: frame k of n at step round(k·S/(n−1)); a still at S.
fn schedule(frames: usize, total_steps: usize) -> Vec<usize> {
    match frames {
        0 => Vec::new(),
        1 => vec![total_steps],
        n => (0..n)
            .map(|k| ((k as f64) * total_steps as f64 / (n - 1) as f64).round() as usize)
            .collect(),
    }
}

/// Where frames go, and the camera and renderer, made at the first frame.
struct Output {
    paths: Vec<PathBuf>,
    dir: Option<PathBuf>,
    written: usize,
    renderer: Option<Renderer>,
    distance: f64,
    draw_seconds: f64,
    sim_time: f64,
    stable: bool,
    error: Option<RenderError>,
}

impl Output {
    fn still(path: &Path) -> Self {
        Self::new(vec![path.to_owned()], None)
    }

    fn film(dir: &Path, frames: usize) -> Result<Self, RenderError> {
        if frames == 0 {
            return Err(RenderError::BadOption("frames must be at least 1".into()));
        }
        if frames > 100_000 {
            return Err(RenderError::BadOption(format!(
                "frames must be at most 100000, got {frames}"
            )));
        }
        std::fs::create_dir_all(dir).map_err(|source| RenderError::Io {
            path: dir.to_owned(),
            source,
        })?;
        let paths = (0..frames)
            .map(|k| dir.join(format!("frame_{k:04}.png")))
            .collect();
        Ok(Self::new(paths, Some(dir.to_owned())))
    }

    fn new(paths: Vec<PathBuf>, dir: Option<PathBuf>) -> Self {
        Output {
            paths,
            dir,
            written: 0,
            renderer: None,
            distance: 0.0,
            draw_seconds: 0.0,
            sim_time: 0.0,
            stable: true,
            error: None,
        }
    }

    /// Draws and saves the next frame; after an error, does nothing (the error is kept).
    /// Poses `scene` as `world` stands and shoots it.
    fn shoot_world<W: World>(
        &mut self,
        scene: &mut Scene,
        world: &W,
        t: f64,
        opts: &RenderOptions,
    ) {
        if self.error.is_some() || self.written >= self.paths.len() {
            return;
        }
        match scene.pose(world) {
            Ok(()) => self.shoot(scene.data(), t, opts),
            Err(e) => self.error = Some(e.into()),
        }
    }

    fn shoot(&mut self, data: &Data, t: f64, opts: &RenderOptions) {
        if self.error.is_some() || self.written >= self.paths.len() {
            return;
        }
        if let Err(e) = self.try_shoot(data, opts) {
            self.error = Some(e);
        }
        self.sim_time = t;
    }

    fn try_shoot(&mut self, data: &Data, opts: &RenderOptions) -> Result<(), RenderError> {
        let clock = Instant::now();
        let lookat = data.subtree_com(0);
        if self.renderer.is_none() {
            self.renderer = Some(Renderer::new(data.model(), opts.width, opts.height)?);
            self.distance = opts.distance.unwrap_or_else(|| fit_distance(data, lookat));
        }
        let camera = CameraSpec {
            lookat,
            distance: self.distance,
            azimuth: opts.azimuth,
            elevation: opts.elevation,
        };
        let renderer = self.renderer.as_mut().expect("made above");
        let image = renderer.render(data, &camera)?;
        write_png(&image, &self.paths[self.written])?;
        self.written += 1;
        self.draw_seconds += clock.elapsed().as_secs_f64();
        Ok(())
    }

    fn finish(mut self) -> Rendered {
        self.paths.truncate(self.written);
        Rendered {
            seconds_per_frame: self.draw_seconds / self.written.max(1) as f64,
            images: self.paths,
            video: None,
            sim_time: self.sim_time,
            stable: self.stable,
        }
    }

    fn video(self, video: bool, frames: usize, time: f64) -> Result<Rendered, RenderError> {
        let dir = self.dir.clone().expect("films have a folder");
        let mut r = self.finish();
        if video && r.images.len() > 1 && ffmpeg_available() {
            // Real time: the frames span `time` seconds (at least 1 fps for short films).
            let fps = if time > 0.0 {
                ((frames - 1) as f64 / time).max(1.0)
            } else {
                25.0
            };
            let mp4 = dir.join("robot.mp4");
            frames_to_mp4(&dir, fps, &mp4)?;
            r.video = Some(mp4);
        }
        Ok(r)
    }

    /// The first error, or Ok once every frame was written or the simulation blew up.
    fn result(&mut self) -> Result<(), RenderError> {
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// A camera distance at which the whole robot fits in MuJoCo's 45° field of view with a
/// margin: the radius R of a sphere about the centre of mass holding every moving geom's
/// bounding sphere, seen at 4 R (it would touch the frame at R / sin 22.5° = 2.6 R). Static geoms (the floor) are left
/// out; a model without moving geoms is seen from 3 m.
fn fit_distance(data: &Data, com: [f64; 3]) -> f64 {
    let m = data.model();
    let radius = (0..m.ngeom())
        .filter(|&g| m.geom_body(g) != 0)
        .map(|g| {
            let p = data.geom_position(g);
            let d = (0..3).map(|k| (p[k] - com[k]).powi(2)).sum::<f64>().sqrt();
            d + m.geom_radius(g)
        })
        .filter(|r| r.is_finite())
        .fold(None, |a: Option<f64>, r| Some(a.map_or(r, |a| a.max(r))));
    match radius {
        Some(r) => (4.0 * r).clamp(0.3, 100.0),
        None => 3.0,
    }
}

/// Develops, drops and settles the genome's robot in the protocol's engine
/// (`Protocol::engine`), then drives its intact run for `opts.time` seconds, shooting
/// `frames` frames into `out` (drawn by MuJoCo, posed as that engine's world stands).
fn film_genome(
    genome: &Genome,
    config: &Config,
    frames: usize,
    opts: &RenderOptions,
    out: &mut Output,
) -> Result<(), RenderError> {
    opts.check()?;
    let p = config.protocol();
    let body = develop(genome, &config.develop());
    let mut scene = Scene::new(&body, &p.physics, &p.ground)?;
    let mut world = p.engine.backend().build_on(&body, &p.physics, &p.ground)?;
    if settle_world(&mut world, &p).is_err() {
        out.stable = false;
    }
    let t0 = world.time();
    let total = (opts.time / world.timestep()).round() as usize;
    let when = schedule(frames, total);
    let mut next = 0;
    while next < when.len() && when[next] == 0 {
        out.shoot_world(&mut scene, &world, 0.0, opts);
        next += 1;
    }
    if out.stable && next < when.len() {
        let mut ctrl = Controller::new(genome, &body, p.limits(), &p.control);
        let mut step = 0usize;
        let intact = modevo_evolve::eval::Damage::none(body.joints.len());
        let stable = drive(
            &mut world,
            &mut ctrl,
            &intact,
            opts.time,
            p.control.rate,
            |w, _| {
                step += 1;
                while next < when.len() && when[next] == step {
                    out.shoot_world(&mut scene, w, w.time() - t0, opts);
                    next += 1;
                }
            },
        )?;
        out.stable = stable;
    }
    if out.written == 0 {
        // Blew up before the still's time: show where it got to.
        out.shoot_world(&mut scene, &world, world.time() - t0, opts);
    }
    out.result()
}

/// Loads an MJCF file and steps it passively (zero controls) for `opts.time` seconds,
/// shooting `frames` frames into `out`.
fn film_mjcf(
    mjcf: &Path,
    frames: usize,
    opts: &RenderOptions,
    out: &mut Output,
) -> Result<(), RenderError> {
    opts.check()?;
    let model = Arc::new(Model::from_xml_file(mjcf)?);
    let total = (opts.time / model.timestep()).round() as usize;
    let mut data = Data::new(model)?;
    data.forward()?;
    let when = schedule(frames, total);
    let mut next = 0;
    for step in 0..=total {
        if step > 0 {
            data.step()?;
            if data.instability().any() {
                out.stable = false;
            }
        }
        while next < when.len() && when[next] == step {
            out.shoot(&data, data.time(), opts);
            next += 1;
        }
        if next == when.len() {
            break;
        }
    }
    out.result()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_spans_the_run() {
        assert_eq!(schedule(1, 500), vec![500]);
        assert_eq!(schedule(3, 500), vec![0, 250, 500]);
        assert_eq!(schedule(2, 0), vec![0, 0]);
        assert!(schedule(0, 10).is_empty());
    }

    #[test]
    fn bad_options_are_errors() {
        let bad = [
            RenderOptions {
                time: -1.0,
                ..Default::default()
            },
            RenderOptions {
                width: 0,
                ..Default::default()
            },
            RenderOptions {
                distance: Some(f64::NAN),
                ..Default::default()
            },
        ];
        for o in bad {
            assert!(matches!(o.check(), Err(RenderError::BadOption(_))), "{o:?}");
        }
        assert!(RenderOptions::default().check().is_ok());
    }
}
