//! `modevo render`: a PNG (or a film of PNGs and an MP4) of a genome's robot or an MJCF
//! model, drawn headless (docs/render.md). Without the `render` feature the command exists
//! but only says how to get it.
#![cfg_attr(not(feature = "render"), allow(dead_code, unused_imports))]

use super::robot::{load_genome, ConfigArg};
use super::{flags, Outcome};
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
pub(crate) struct RenderArgs {
    /// The robot: a genome (JSON; developed, dropped, settled, then its intact run) or an
    /// MJCF model (XML; stepped passively).
    robot: PathBuf,
    /// Output PNG file; with --frames, the folder for frame_0000.png... and robot.mp4.
    #[arg(long)]
    out: PathBuf,
    /// Seconds simulated after the settle (genome) or from the start (MJCF); 0 = the
    /// settled (or initial) pose.
    #[arg(long, default_value_t = 0.0)]
    time: f64,
    /// Image width in pixels.
    #[arg(long, default_value_t = 640)]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 480)]
    height: u32,
    /// Write N frames spanning --time seconds into the folder --out, and robot.mp4 where
    /// ffmpeg is installed.
    #[arg(long, value_name = "N")]
    frames: Option<usize>,
    /// Camera heading in degrees (90 looks along +y).
    #[arg(long, default_value_t = 120.0, allow_negative_numbers = true)]
    azimuth: f64,
    /// Camera pitch in degrees (negative looks down).
    #[arg(long, default_value_t = -25.0, allow_negative_numbers = true)]
    elevation: f64,
    /// Camera distance in metres (default: fitted to the robot).
    #[arg(long)]
    distance: Option<f64>,
    /// Skip the MP4 even where ffmpeg is installed.
    #[arg(long)]
    no_video: bool,
    /// Config file (physics, controller, settle time) for genomes; an MJCF model brings
    /// its own physics.
    #[command(flatten)]
    config: ConfigArg,
}

/// What kind of file ROBOT is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RobotFile {
    Genome,
    Mjcf,
}

/// By extension (.json / .xml, .mjcf), else by the first character of the text.
fn robot_kind(path: &Path) -> Result<RobotFile> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("json") => return Ok(RobotFile::Genome),
        Some("xml") | Some("mjcf") => return Ok(RobotFile::Mjcf),
        _ => {}
    }
    // Through the bounded read: `render /dev/zero` read without end.
    let text = modevo::base::read_user_file(
        path,
        modevo::mujoco::screen::MAX_FILE_BYTES,
        "a robot file (a genome or an MJCF model)",
    )
    .with_context(|| format!("cannot read {}", path.display()))?;
    match text.iter().find(|b| !b.is_ascii_whitespace()) {
        Some(b'{') => Ok(RobotFile::Genome),
        Some(b'<') => Ok(RobotFile::Mjcf),
        _ => bail!(
            "{} is neither a genome (JSON) nor an MJCF model (XML): ROBOT must be one of them",
            path.display()
        ),
    }
}

pub(crate) fn run(a: RenderArgs) -> Result<Outcome> {
    // The flags first, named as the user wrote them (crates/report/src/render.rs checks the same
    // options again for callers from code).
    flags::non_negative("--time", a.time, "seconds")?;
    flags::at_most("--time", a.time, MAX_TIME, "s", " of simulated time")?;
    flags::finite("--azimuth", a.azimuth, "degrees")?;
    flags::finite("--elevation", a.elevation, "degrees")?;
    if let Some(d) = a.distance {
        flags::positive("--distance", d, "metres")?;
    }
    draw(a)
}

/// Longest `--time` (s): an hour of simulated time (`sim --seconds` has the same bound).
const MAX_TIME: f64 = 3600.0;

#[cfg(not(feature = "render"))]
fn draw(_a: RenderArgs) -> Result<Outcome> {
    bail!(
        "this modevo was built without the `render` feature: rebuild with default features \
         (it needs Debian's libosmesa6-dev)"
    )
}

#[cfg(feature = "render")]
fn draw(a: RenderArgs) -> Result<Outcome> {
    use modevo::render::{self as r, RenderOptions};

    let kind = robot_kind(&a.robot)?;
    let opts = RenderOptions {
        width: a.width,
        height: a.height,
        time: a.time,
        azimuth: a.azimuth,
        elevation: a.elevation,
        distance: a.distance,
    };
    if a.frames.is_some() && a.time <= 0.0 {
        bail!("--frames needs --time > 0: the frames span --time seconds of the run");
    }
    let video = a.frames.is_some() && !a.no_video;
    if video && !r::ffmpeg_available() {
        println!(
            "ffmpeg not found: writing the frames only (install Debian's ffmpeg for {}/robot.mp4)",
            a.out.display()
        );
    }
    let what = || format!("cannot render {}", a.robot.display());
    let done = match (kind, a.frames) {
        (RobotFile::Genome, frames) => {
            let config = a.config.load()?;
            let genome = load_genome(&a.robot)?;
            match frames {
                None => r::render_genome_png(&genome, &config, &a.out, &opts),
                Some(n) => r::render_genome_frames(&genome, &config, &a.out, n, video, &opts),
            }
        }
        (RobotFile::Mjcf, None) => r::render_mjcf_png(&a.robot, &a.out, &opts),
        (RobotFile::Mjcf, Some(n)) => r::render_mjcf_frames(&a.robot, &a.out, n, video, &opts),
    }
    .with_context(what)?;
    match a.frames {
        None => println!(
            "wrote {} ({}x{}, t = {:.2} s, {:.3} s to draw)",
            a.out.display(),
            a.width,
            a.height,
            done.sim_time,
            done.seconds_per_frame
        ),
        Some(_) => println!(
            "wrote {} frames into {} ({}x{}, {:.2} s simulated, {:.3} s per frame){}",
            done.images.len(),
            a.out.display(),
            a.width,
            a.height,
            done.sim_time,
            done.seconds_per_frame,
            done.video
                .as_ref()
                .map(|v| format!(" and {}", v.display()))
                .unwrap_or_default()
        ),
    }
    if !done.stable {
        println!(
            "UNSTABLE: the simulation blew up at t = {:.2} s; the images show it up to then",
            done.sim_time
        );
        return Ok(Outcome::Problem);
    }
    Ok(Outcome::Ok)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robot_kind_by_extension_then_content() {
        let dir = tempfile::tempdir().unwrap();
        let g = dir.path().join("robot");
        std::fs::write(&g, " {\"nodes\": []}").unwrap();
        assert_eq!(robot_kind(&g).unwrap(), RobotFile::Genome);
        std::fs::write(&g, "\n<mujoco/>").unwrap();
        assert_eq!(robot_kind(&g).unwrap(), RobotFile::Mjcf);
        std::fs::write(&g, "hello").unwrap();
        let e = robot_kind(&g).unwrap_err().to_string();
        assert!(e.contains("neither a genome"), "{e}");
        assert_eq!(
            robot_kind(Path::new("x/robot.XML")).unwrap(),
            RobotFile::Mjcf
        );
    }
}
