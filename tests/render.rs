//! Headless rendering (feature `render`): PNGs of robots that show the robot, differ
//! between robots, and clear errors for bad input.
#![cfg(feature = "render")]

mod common;

use common::cli::{assert_clean_failure, modevo};
use modevo::config::Config;
use modevo::genome::examples::{quadruped_genome, snake_genome};
use modevo::mujoco::{CameraSpec, Data, Model, Renderer};
use modevo::render::{render_genome_frames, render_genome_png, render_mjcf_png, RenderOptions};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Decoded 8-bit RGB PNG: (width, height, pixels).
fn decode(path: &Path) -> (u32, u32, Vec<u8>) {
    let bytes = std::fs::read(path).expect("png written");
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("one frame");
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn variance(px: &[u8]) -> f64 {
    let n = px.len() as f64;
    let mean = px.iter().map(|&v| v as f64).sum::<f64>() / n;
    px.iter().map(|&v| (v as f64 - mean).powi(2)).sum::<f64>() / n
}

fn mean_abs_diff(a: &[u8], b: &[u8]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(&x, &y)| (x as f64 - y as f64).abs())
        .sum::<f64>()
        / a.len() as f64
}

/// Where images are kept after the test run, to look at them.
fn keep_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("render");
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn genome_pngs_show_the_robot_and_differ_between_robots() {
    let dir = keep_dir();
    let opts = RenderOptions {
        width: 320,
        height: 240,
        ..Default::default()
    };
    let config = Config::default();
    let mut pixels = Vec::new();
    for (name, g) in [("snake", snake_genome()), ("quadruped", quadruped_genome())] {
        let path = dir.join(format!("{name}.png"));
        let r = render_genome_png(&g, &config, &path, &opts).unwrap();
        assert!(r.stable);
        assert_eq!(r.images, vec![path.clone()]);
        let (w, h, px) = decode(&path);
        assert_eq!((w, h), (320, 240));
        assert_eq!(px.len(), 320 * 240 * 3);
        let var = variance(&px);
        assert!(var > 100.0, "{name}: nearly blank image (variance {var})");
        // The robot is blue (material "module"): a fair share of pixels is clearly blue.
        let blue = px
            .chunks(3)
            .filter(|p| p[2] as i32 > p[0] as i32 + 40)
            .count();
        assert!(
            blue > 500,
            "{name}: only {blue} blue pixels: robot not visible?"
        );
        pixels.push(px);
    }
    let d = mean_abs_diff(&pixels[0], &pixels[1]);
    assert!(d > 2.0, "snake and quadruped look alike (mean |diff| {d})");
}

#[test]
fn frames_span_the_intact_run() {
    let dir = tempfile::tempdir().unwrap();
    let opts = RenderOptions {
        width: 160,
        height: 120,
        time: 0.2,
        ..Default::default()
    };
    let r = render_genome_frames(
        &snake_genome(),
        &Config::default(),
        dir.path(),
        3,
        false,
        &opts,
    )
    .unwrap();
    let names: Vec<_> = r
        .images
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["frame_0000.png", "frame_0001.png", "frame_0002.png"]
    );
    assert!((r.sim_time - 0.2).abs() < 1e-9, "{}", r.sim_time);
    assert_eq!(r.video, None);
    for p in &r.images {
        assert_eq!(decode(p).0, 160);
    }
}

const BOX_ON_FLOOR: &str = r#"<mujoco>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom type="plane" size="5 5 0.1" rgba="0.8 0.8 0.8 1"/>
    <body pos="0 0 0.3"><freejoint/><geom type="box" size="0.1 0.1 0.1" rgba="1 0 0 1"/></body>
  </worldbody>
</mujoco>"#;

#[test]
fn renderer_grows_the_offscreen_buffer_and_refuses_other_models() {
    let model = Arc::new(Model::from_xml_str(BOX_ON_FLOOR, "box").unwrap());
    assert_eq!(model.offscreen_size(), (640, 480));
    let mut data = Data::new(model.clone()).unwrap();
    data.forward().unwrap();
    // Larger than the default 640x480 offscreen buffer.
    let mut r = Renderer::new(&model, 800, 600).unwrap();
    let cam = CameraSpec::looking_at([0.0, 0.0, 0.2], 1.5);
    let img = r.render(&data, &cam).unwrap();
    assert_eq!(
        (img.width, img.height, img.rgb.len()),
        (800, 600, 800 * 600 * 3)
    );
    // The red box is in the middle, the top row is background (sky), not the box.
    let at = |x: u32, y: u32| &img.rgb[((y * 800 + x) * 3) as usize..][..3];
    let c = at(400, 300);
    assert!(c[0] > 100 && c[1] < 60 && c[2] < 60, "centre pixel {c:?}");
    assert_ne!(at(400, 0), c);
    // Two renderers on one thread take turns.
    let mut small = Renderer::new(&model, 64, 48).unwrap();
    assert_eq!(small.render(&data, &cam).unwrap().rgb.len(), 64 * 48 * 3);
    assert_eq!(r.render(&data, &cam).unwrap(), img);

    let other = Arc::new(Model::from_xml_str("<mujoco/>", "empty").unwrap());
    let od = Data::new(other).unwrap();
    let e = r.render(&od, &cam).unwrap_err().to_string();
    assert!(e.contains("another model"), "{e}");
    let e = Renderer::new(&model, 0, 10).unwrap_err().to_string();
    assert!(e.contains("out of range"), "{e}");
    let bad = CameraSpec {
        distance: f64::NAN,
        ..cam
    };
    assert!(r.render(&data, &bad).is_err());
}

#[test]
fn mjcf_png_of_a_falling_box() {
    let dir = tempfile::tempdir().unwrap();
    let xml = dir.path().join("box.xml");
    std::fs::write(&xml, BOX_ON_FLOOR).unwrap();
    let png = dir.path().join("box.png");
    let opts = RenderOptions {
        width: 200,
        height: 150,
        time: 0.5,
        ..Default::default()
    };
    let r = render_mjcf_png(&xml, &png, &opts).unwrap();
    assert!((r.sim_time - 0.5).abs() < 1e-9);
    let (w, h, px) = decode(&png);
    assert_eq!((w, h), (200, 150));
    assert!(variance(&px) > 100.0);
}

#[test]
fn cli_renders_a_genome_and_rejects_bad_robot_files() {
    let dir = tempfile::tempdir().unwrap();
    let g = dir.path().join("snake.json");
    snake_genome().save(&g).unwrap();
    let out = dir.path().join("snake.png");
    let o = modevo(&[
        "render",
        g.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--width",
        "96",
        "--height",
        "64",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(decode(&out).0, 96);

    let o = modevo(&["render", "no/such/robot.json", "--out", "x.png"]);
    assert_clean_failure(&o, "no/such/robot.json");
    let junk = dir.path().join("robot.txt");
    std::fs::write(&junk, "not a robot").unwrap();
    let o = modevo(&["render", junk.to_str().unwrap(), "--out", "x.png"]);
    assert_clean_failure(&o, "neither a genome (JSON) nor an MJCF model");
    let bad_xml = dir.path().join("bad.xml");
    std::fs::write(
        &bad_xml,
        "<mujoco><worldbody><geom type='nonsense'/></worldbody></mujoco>",
    )
    .unwrap();
    let o = modevo(&["render", bad_xml.to_str().unwrap(), "--out", "x.png"]);
    assert_clean_failure(&o, "MuJoCo could not load");
    let bad_json = dir.path().join("bad.json");
    std::fs::write(&bad_json, "{\"nodes\": 3}").unwrap();
    let o = modevo(&["render", bad_json.to_str().unwrap(), "--out", "x.png"]);
    assert_clean_failure(&o, "bad.json");
    let o = modevo(&[
        "render",
        g.to_str().unwrap(),
        "--out",
        dir.path().join("f").to_str().unwrap(),
        "--frames",
        "3",
    ]);
    assert_clean_failure(&o, "--frames needs --time > 0");
}
