//! `python3 python/modevo_drive.py DIR --view`: an exported robot live in MuJoCo's
//! interactive viewer (Python `mujoco.viewer`), its controller running, a joint failed;
//! started under Xvfb and screenshotted with `xwd` (the screenshot is kept in
//! `target/browser-artifacts/live_view.png`).
//!
//! Without Xvfb, xwd or Python's `mujoco` (with its viewer) the test fails and says which
//! (never skips); `scripts/install-deps.sh` (run by `make test`) installs them.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod common;

use common::cli::{modevo, ok};
use common::tools;

/// Xvfb, xwd and a python3 with `mujoco.viewer`; the test fails naming the first missing.
#[track_caller]
fn tools_needed() -> (PathBuf, PathBuf, &'static Path) {
    let xvfb = tools::require("Xvfb", "Debian's xvfb");
    let xwd = tools::require("xwd", "Debian's x11-apps");
    let python = tools::python_with_mujoco();
    if let Err(e) = Command::new(python)
        .args(["-c", "import mujoco.viewer"])
        .output()
        .map_err(|e| e.to_string())
        .and_then(|o| {
            o.status
                .success()
                .then_some(())
                .ok_or_else(|| String::from_utf8_lossy(&o.stderr).into_owned())
        })
    {
        tools::missing(
            "Python's `mujoco.viewer` on python3",
            &format!("python3 -c 'import mujoco.viewer': {}", e.trim()),
        );
    }
    (xvfb, xwd, python)
}

/// RGB pixels of an XWD image (ZPixmap, 24 or 32 bits a pixel, as `xwd -root` writes).
fn xwd_pixels(b: &[u8]) -> (usize, usize, Vec<[u8; 3]>) {
    let h = |k: usize| u32::from_be_bytes(b[4 * k..4 * k + 4].try_into().unwrap()) as usize;
    let (header, width, height, lsb, bpp, line, ncolors) =
        (h(0), h(4), h(5), h(7) == 0, h(11), h(12), h(19));
    let masks = [h(14) as u32, h(15) as u32, h(16) as u32];
    assert!(bpp == 32 || bpp == 24, "{bpp} bits a pixel");
    let data = &b[header + 12 * ncolors..];
    let step = bpp / 8;
    let mut px = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            let o = y * line + x * step;
            let mut v = [0u8; 4];
            v[..step].copy_from_slice(&data[o..o + step]);
            let v = if lsb {
                u32::from_le_bytes(v)
            } else {
                u32::from_be_bytes(v) >> (32 - bpp)
            };
            px.push(masks.map(|m| ((v & m) >> m.trailing_zeros()) as u8));
        }
    }
    (width, height, px)
}

fn save_png(path: &Path, width: usize, height: usize, px: &[[u8; 3]]) {
    let f = std::fs::File::create(path).unwrap();
    let mut e = png::Encoder::new(f, width as u32, height as u32);
    e.set_color(png::ColorType::Rgb);
    e.set_depth(png::BitDepth::Eight);
    let data: Vec<u8> = px.iter().flatten().copied().collect();
    e.write_header().unwrap().write_image_data(&data).unwrap();
}

/// Kills a child process when dropped.
struct Reaped(std::process::Child);

impl Drop for Reaped {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn the_live_viewer_drives_a_failed_robot_under_xvfb() {
    let (xvfb_bin, xwd, python) = tools_needed();
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("short.toml");
    std::fs::write(&cfg, "[evaluation]\nsettle_time = 0.5\nduration = 2.0\n").unwrap();
    let dir = tmp.path().join("walker");
    let walker = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/walker_genome.json");
    ok(&modevo(&[
        "export",
        walker.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--config",
        cfg.to_str().unwrap(),
    ]));
    // Xvfb on a free display; it prints the display number on the descriptor given.
    let mut xvfb = Reaped(
        Command::new(&xvfb_bin)
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1280x1024x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let mut number = String::new();
    BufReader::new(xvfb.0.stdout.take().unwrap())
        .read_line(&mut number)
        .unwrap();
    let display = format!(":{}", number.trim());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("python/modevo_drive.py");
    let mut viewer = Reaped(
        Command::new(python)
            .arg(&script)
            .arg(&dir)
            .args(["--view", "--view-seconds", "5", "--fail", "1"])
            .env("DISPLAY", &display)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap(),
    );
    let mut out = BufReader::new(viewer.0.stdout.take().unwrap());
    let mut first = String::new();
    out.read_line(&mut first).unwrap();
    assert_eq!(first.trim(), "t = 0.00 s: failed joints: 1", "{first}");
    // Well into the run, the screen shows the viewer with the robot. Screenshots every
    // half second from 1 s on, while the viewer runs (a loaded machine draws its first
    // frames late); the richest one is kept and judged.
    std::thread::sleep(Duration::from_secs(1));
    let start = Instant::now();
    type Shot = (usize, usize, Vec<[u8; 3]>);
    let mut best: Option<(usize, Shot)> = None;
    loop {
        let shot = Command::new(&xwd)
            .args(["-root", "-silent", "-display", &display])
            .output()
            .unwrap();
        assert!(shot.status.success(), "xwd failed");
        let (w, h, px) = xwd_pixels(&shot.stdout);
        let colours: std::collections::HashSet<[u8; 3]> =
            px.iter().map(|p| p.map(|c| c >> 4)).collect();
        let n = colours.len();
        if best.as_ref().is_none_or(|(m, _)| n > *m) {
            best = Some((n, (w, h, px)));
        }
        let running = viewer.0.try_wait().unwrap().is_none();
        if n >= 40 && start.elapsed() >= Duration::from_secs(2)
            || !running
            || start.elapsed() > Duration::from_secs(20)
        {
            break;
        }
        std::thread::sleep(Duration::from_millis(500));
    }
    let (colours, (w, h, px)) = best.unwrap();
    let art = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .unwrap()
        .join("browser-artifacts");
    std::fs::create_dir_all(&art).unwrap();
    save_png(&art.join("live_view.png"), w, h, &px);
    assert!(colours >= 40, "the screen looks blank: {colours} colours");
    // The viewer closes itself after 5 simulated seconds and says where the robot is.
    let t = Instant::now();
    let status = loop {
        if let Some(s) = viewer.0.try_wait().unwrap() {
            break s;
        }
        assert!(
            t.elapsed() < Duration::from_secs(120),
            "the viewer did not close"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    let mut rest = String::new();
    out.read_to_string(&mut rest).unwrap();
    let mut err = String::new();
    viewer
        .0
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(status.success(), "{status:?}\n{rest}\n{err}");
    let last: serde_json::Value = serde_json::from_str(rest.lines().last().unwrap()).unwrap();
    assert!(last["t"].as_f64().unwrap() >= 5.0 - 1e-9, "{last}");
    assert_eq!(last["failed"], serde_json::json!([1]));
    let com: Vec<f64> = serde_json::from_value(last["com"].clone()).unwrap();
    assert!(com.iter().all(|x| x.is_finite()) && com[2] > 0.0, "{com:?}");
}
