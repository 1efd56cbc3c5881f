//! Interactive pages (docs/report.md, "index.html" and "modevo view"): robots' runs
//! recorded from modevo's own evaluation code path and played back in 3D in a
//! self-contained HTML page (three.js inlined, no network).
//!
//! A recording drives an [`Episode`] in the protocol's engine (`Protocol::engine`) with
//! modevo's own controller (the protocol of the robot's config: settle, then the intact run
//! and each configured failure) and samples, every `stride` control periods, every module's pose and the
//! centre of mass as `evaluate` measures it — the instants at which `modevo eval
//! --trajectory` writes its rows, so the drawn path is that file's path.

use super::ReportError;
use modevo_evolve::eval::{
    Actuation, Episode, EpisodeError, Failure, FailureMode, Measured, Protocol, Robot,
};
use modevo_model::phenotype::Phenotype;
use modevo_model::terrain::Ground;
use modevo_sim::{EngineBackend, Pose, World};
use serde::Serialize;

/// Default playback rate (Hz): poses are sampled every round(control rate / this) control
/// periods.
pub const PLAYBACK_HZ: f64 = 20.0;

/// Quantum of module positions in a page (m).
pub const POSITION_QUANTUM: f64 = 1e-4;

/// Quantum of the centre of mass in a page (m).
pub const COM_QUANTUM: f64 = 1e-5;

/// Quantum of the orientation quaternions' components in a page.
pub const QUAT_QUANTUM: f64 = 1e-4;

/// A module as drawn: a box of `size` (full edge lengths, m) with its hinge, if any, at
/// `hinge` about `axis` (both in the module's frame).
#[derive(Clone, Debug, Serialize)]
pub struct Shape {
    pub size: [f64; 3],
    pub parent: Option<usize>,
    pub hinge: Option<[f64; 3]>,
    pub axis: Option<[f64; 3]>,
}

/// One recorded run of a robot.
#[derive(Clone, Debug, Serialize)]
pub struct RunRecord {
    /// `intact`, or the damage and its joints (`passive 2`, `passive 1+3`).
    pub label: String,
    /// The damage's name (None: the intact run).
    pub mode: Option<String>,
    pub joints: Vec<usize>,
    /// Modules drawn as damaged: the ones the failed joints move (none under limb loss,
    /// whose limbs are gone).
    pub failed_modules: Vec<usize>,
    /// The simulated body when it is not the robot's (limb loss), else None.
    pub body: Option<Vec<Shape>>,
    /// Sample times from the start of the run (s).
    pub t: Vec<f64>,
    /// Centre of mass per sample (x, y, z) in units of [`COM_QUANTUM`], each sample's
    /// three numbers minus the previous sample's (the first as they are).
    pub com: Vec<i64>,
    /// Per sample, per module: position (x, y, z) in units of [`POSITION_QUANTUM`] and
    /// orientation (w, x, y, z) in units of [`QUAT_QUANTUM`], each minus the same
    /// number of the previous sample.
    pub pose: Vec<i64>,
    pub stable: bool,
    pub note: Option<String>,
    /// |f − i| (m), forward progress and distance to the target as `evaluate` gives them.
    pub dis: f64,
    pub progress: Option<f64>,
    pub rem: Option<f64>,
}

/// A robot's runs, ready for the player.
#[derive(Clone, Debug, Serialize)]
pub struct Playback {
    pub modules: Vec<Shape>,
    /// Samples per second of simulated time.
    pub hz: f64,
    /// The settled start i (x, y, z), the intact direction d and the target o (Eq. 3).
    pub start: [f64; 3],
    pub direction: [f64; 2],
    pub target: [f64; 2],
    pub runs: Vec<RunRecord>,
    /// The ground around the start when it is not flat (config `[environment]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ground: Option<GroundMesh>,
}

/// The ground's heights on a square grid around the start, for drawing: point (r, c) is at
/// (x0 + c·step, y0 + r·step) and height z[r·n + c] / 10⁴ m (its cells split along the same
/// diagonal as the engines').
#[derive(Clone, Debug, Serialize)]
pub struct GroundMesh {
    pub x0: f64,
    pub y0: f64,
    pub step: f64,
    pub n: usize,
    pub z: Vec<i32>,
}

/// Half-width (m) of the ground drawn around the start.
pub const GROUND_HALF: f64 = 1.6;
/// Grid spacing (m) of the ground drawn.
pub const GROUND_STEP: f64 = 0.04;

/// The ground of `protocol` around `start`, sampled for drawing; None on flat ground.
pub fn ground_mesh(ground: &Ground, start: [f64; 3]) -> Option<GroundMesh> {
    if ground.is_flat() {
        return None;
    }
    let n = (2.0 * GROUND_HALF / GROUND_STEP).round() as usize + 1;
    let (x0, y0) = (start[0] - GROUND_HALF, start[1] - GROUND_HALF);
    let mut z = Vec::with_capacity(n * n);
    for r in 0..n {
        for c in 0..n {
            let h = ground.height_at(x0 + c as f64 * GROUND_STEP, y0 + r as f64 * GROUND_STEP);
            z.push((h * 1e4).round() as i32);
        }
    }
    Some(GroundMesh {
        x0,
        y0,
        step: GROUND_STEP,
        n,
        z,
    })
}

/// The shapes of a body's modules.
pub fn shapes(body: &Phenotype) -> Vec<Shape> {
    body.modules
        .iter()
        .map(|m| {
            let joint = m.joint.map(|j| &body.joints[j]);
            let inv = m.rotation.inverse();
            let v = |x: nalgebra::Vector3<f64>| [x.x, x.y, x.z];
            Shape {
                size: v(m.half_size * 2.0),
                parent: m.parent,
                hinge: joint.map(|j| v(inv * (j.anchor - m.position))),
                axis: joint.map(|j| v(inv * j.axis)),
            }
        })
        .collect()
}

/// Control periods between two samples at `hz` for a control rate of `rate` (at least 1).
pub fn stride(rate: f64, hz: f64) -> usize {
    ((rate / hz).round() as usize).max(1)
}

fn episode_error(e: EpisodeError) -> ReportError {
    ReportError::Record(e.0)
}

/// Records `robot`'s intact run and each of its protocol's failure runs at about `hz`
/// samples per second (in the protocol's engine, with modevo's controller).
pub fn record(robot: &Robot, protocol: &Protocol, hz: f64) -> Result<Playback, ReportError> {
    let mut ep = Episode::new(
        protocol.engine.backend(),
        robot.clone(),
        protocol,
        None,
        None,
    )
    .map_err(episode_error)?;
    // Before the first reset the episode's position is the settled start.
    let start = ep.position();
    let stride = stride(protocol.control.rate, hz);
    let failures = protocol.failures(robot.body.joints.len());
    let mut runs = Vec::with_capacity(failures.len() + 1);
    runs.push(record_run(&mut ep, stride)?);
    for f in failures {
        ep.set_failure(Some(f)).map_err(episode_error)?;
        runs.push(record_run(&mut ep, stride)?);
    }
    let intact = ep.reference().unwrap_or([start[0], start[1]]);
    let objectives = protocol.task.score(
        &Measured {
            start: [start[0], start[1]],
            intact,
            failures: vec![],
            pending: 0,
        },
        &protocol.eval.objective_params(),
    );
    Ok(Playback {
        modules: shapes(&robot.body),
        hz: protocol.control.rate / stride as f64,
        start,
        direction: objectives.direction,
        target: objectives.target,
        runs,
        ground: ground_mesh(&protocol.ground, start),
    })
}

/// Quantised samples of one run, appended as they come.
struct Samples {
    t: Vec<f64>,
    com: Vec<i64>,
    pose: Vec<i64>,
    last_com: [i64; 3],
    last_pose: Vec<i64>,
    quats: Vec<[f64; 4]>,
    poses: Vec<Pose>,
}

impl Samples {
    fn new(modules: usize) -> Self {
        Samples {
            t: Vec::new(),
            com: Vec::new(),
            pose: Vec::new(),
            last_com: [0; 3],
            last_pose: vec![0; 7 * modules],
            quats: vec![[1.0, 0.0, 0.0, 0.0]; modules],
            poses: vec![Pose::default(); modules],
        }
    }

    /// One sample: the episode's time, centre of mass and module poses.
    fn push(&mut self, ep: &Episode<EngineBackend>) {
        let w = ep.world().expect("sampled after reset");
        let com = ep.position();
        // Limb loss: modules are shown where `position` puts the centre of mass.
        let c = w.com();
        let shift = [0, 1, 2].map(|k| com[k] - c[k]);
        self.t.push((ep.time() * 1e6).round() / 1e6);
        for (x, last) in com.iter().zip(self.last_com.iter_mut()) {
            let q = (x / COM_QUANTUM).round() as i64;
            self.com.push(q - *last);
            *last = q;
        }
        w.module_poses(&mut self.poses);
        for (m, pose) in self.poses.iter().enumerate() {
            let p = pose.position;
            let mut q = pose.quat;
            // q and −q are the same rotation: keep the one nearest the last sample's.
            let prev = self.quats[m];
            if (0..4).map(|k| q[k] * prev[k]).sum::<f64>() < 0.0 {
                q = q.map(|x| -x);
            }
            self.quats[m] = q;
            let values = [
                (p[0] + shift[0]) / POSITION_QUANTUM,
                (p[1] + shift[1]) / POSITION_QUANTUM,
                (p[2] + shift[2]) / POSITION_QUANTUM,
                q[0] / QUAT_QUANTUM,
                q[1] / QUAT_QUANTUM,
                q[2] / QUAT_QUANTUM,
                q[3] / QUAT_QUANTUM,
            ];
            for (k, v) in values.iter().enumerate() {
                let q = v.round() as i64;
                self.pose.push(q - self.last_pose[7 * m + k]);
                self.last_pose[7 * m + k] = q;
            }
        }
    }
}

/// Runs the episode's current run to its end under modevo's controller, sampling every
/// `stride` control periods and at the end.
fn record_run(ep: &mut Episode<EngineBackend>, stride: usize) -> Result<RunRecord, ReportError> {
    ep.reset().map_err(episode_error)?;
    let modules = ep.world().expect("reset made the world").modules();
    let mut samples = Samples::new(modules);
    samples.push(ep);
    let mut policy = ep.controller_policy();
    let mut action = Vec::new();
    let mut periods = 0usize;
    while !ep.done() {
        policy.act(ep.readings(), &mut action);
        ep.step(&action, Actuation::Command)
            .map_err(episode_error)?;
        periods += 1;
        if periods.is_multiple_of(stride) || ep.done() {
            samples.push(ep);
        }
    }
    let o = ep.outcome();
    let failure = ep.failure().cloned();
    Ok(RunRecord {
        label: run_label(failure.as_ref()),
        mode: failure.as_ref().map(|f| f.mode.name().to_string()),
        joints: failure.as_ref().map_or(vec![], |f| f.joints.clone()),
        failed_modules: match &failure {
            Some(f) if f.mode != FailureMode::LimbLoss => f.joints.iter().map(|j| j + 1).collect(),
            _ => vec![],
        },
        body: matches!(&failure, Some(f) if f.mode == FailureMode::LimbLoss)
            .then(|| shapes(ep.body())),
        t: samples.t,
        com: samples.com,
        pose: samples.pose,
        stable: o.stable,
        note: o.note,
        dis: o.dis,
        progress: failure.as_ref().and(o.progress),
        rem: failure.as_ref().and(o.rem),
    })
}

/// `intact`, or the damage's name and its joints (`passive 2`, `passive 1+3`).
pub fn run_label(failure: Option<&Failure>) -> String {
    match failure {
        None => "intact".into(),
        Some(f) => format!("{} {}", f.mode.name(), f.joints_label()),
    }
}

/// The centre-of-mass path of a recorded run, decoded (x, y, z per sample, m).
pub fn decoded_com(run: &RunRecord) -> Vec<[f64; 3]> {
    let mut acc = [0i64; 3];
    run.com
        .chunks(3)
        .map(|c| {
            for (a, x) in acc.iter_mut().zip(c) {
                *a += x;
            }
            acc.map(|q| q as f64 * COM_QUANTUM)
        })
        .collect()
}

/// A recorded robot on a page.
#[derive(Clone, Debug, Serialize)]
pub struct PageRobot {
    /// What the page calls it (`fastest`, `run_000 front 3`, the genome's file name).
    pub name: String,
    /// Its run's label and its index in that run's front (None outside a report).
    pub run: Option<String>,
    pub index: Option<usize>,
    /// Its objectives as its run recorded them (or as the recording measured them).
    pub dis: f64,
    pub rem: f64,
    pub worst_progress: f64,
    pub playback: Playback,
}

/// A point of the front explorer: one stable front robot.
#[derive(Clone, Debug, Serialize)]
pub struct FrontPoint {
    pub run: String,
    pub index: usize,
    pub dis: f64,
    pub rem: f64,
    pub worst_progress: f64,
    /// The page robot it plays (itself or a clone with the same dis and rem), if recorded.
    pub robot: Option<usize>,
}

/// What a page shows: a title, HTML after the player (figures, tables), the front and the
/// recorded robots (at least one).
#[derive(Clone, Debug)]
pub struct Page {
    pub title: String,
    pub subtitle: String,
    pub body_html: String,
    pub front: Vec<FrontPoint>,
    pub robots: Vec<PageRobot>,
}

const TEMPLATE: &str = include_str!("page/page.html");
const STYLE: &str = include_str!("page/page.css");
const PLAYER: &str = include_str!("page/player.js");
const THREE: &str = include_str!("../../../vendor/three/three.min.js");

/// The page as one self-contained HTML document (three.js, the player and the data
/// inlined; nothing is fetched).
pub fn page_html(page: &Page) -> String {
    let data = serde_json::json!({
        "format": 1,
        "quanta": { "position": POSITION_QUANTUM, "com": COM_QUANTUM, "quat": QUAT_QUANTUM },
        "front": page.front,
        "robots": page.robots,
    });
    // `<` only occurs inside JSON strings, where \u003c means the same: no `</script>`.
    let data = serde_json::to_string(&data)
        .expect("page data serialises")
        .replace('<', "\\u003c");
    fill(
        TEMPLATE,
        &[
            ("VERSION", env!("CARGO_PKG_VERSION")),
            ("TITLE", &escape(&page.title)),
            ("SUBTITLE", &escape(&page.subtitle)),
            ("STYLE", STYLE),
            ("BODY", &page.body_html),
            ("THREE", THREE),
            ("DATA", &data),
            ("PLAYER", PLAYER),
        ],
    )
}

/// `template` with every `{{KEY}}` replaced by its value, in one pass (values are not
/// searched for keys).
fn fill(template: &str, values: &[(&str, &str)]) -> String {
    let mut out =
        String::with_capacity(template.len() + values.iter().map(|v| v.1.len()).sum::<usize>());
    let mut rest = template;
    while let Some(i) = rest.find("{{") {
        out.push_str(&rest[..i]);
        let after = &rest[i + 2..];
        match after.find("}}").and_then(|j| {
            values
                .iter()
                .find(|(k, _)| *k == &after[..j])
                .map(|(_, v)| (j, v))
        }) {
            Some((j, v)) => {
                out.push_str(v);
                rest = &after[j + 2..];
            }
            None => {
                out.push_str("{{");
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// Text escaped for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Standard base64 (RFC 4648, with padding) of `bytes`, for data URIs.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n = (c[0] as u32) << 16
            | (*c.get(1).unwrap_or(&0) as u32) << 8
            | *c.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            if k <= c.len() {
                out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A markdown pipe table (as `summary::summary_table_md` writes it) as an HTML table.
pub fn md_table_html(md: &str) -> String {
    let mut out = String::from("<table>\n");
    let cells = |line: &str| -> Vec<String> {
        let inner = line.trim().trim_start_matches('|').trim_end_matches('|');
        inner
            .replace("\\|", "\u{0}")
            .split('|')
            .map(|c| escape(c.trim().replace('\u{0}', "|").trim_matches('`')))
            .collect()
    };
    for (k, line) in md
        .lines()
        .filter(|l| l.trim_start().starts_with('|'))
        .enumerate()
    {
        if k == 1 {
            continue; // the alignment row
        }
        let tag = if k == 0 { "th" } else { "td" };
        out.push_str("<tr>");
        for c in cells(line) {
            out.push_str(&format!("<{tag}>{c}</{tag}>"));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n");
    out
}

/// Bytes a recording of a robot with `modules` modules and `runs` runs of `duration`
/// seconds at `hz` takes in a page, about (4 characters a number).
pub fn estimated_bytes(modules: usize, runs: usize, duration: f64, hz: f64) -> usize {
    let samples = (duration * hz).ceil() as usize + 1;
    runs * samples * (7 * modules + 3) * 4
}

#[cfg(test)]
mod tests {
    use super::*;
    use modevo_evolve::config::Config;
    use modevo_evolve::eval::evaluate_with_runs;
    use modevo_model::genome::Genome;

    #[test]
    fn base64_matches_rfc_4648() {
        for (plain, coded) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(plain.as_bytes()), coded);
        }
    }

    #[test]
    fn fill_replaces_keys_once_and_keeps_the_rest() {
        let t = "a {{X}} b {{Y}} {{Z}} {{";
        assert_eq!(
            fill(t, &[("X", "{{Y}}"), ("Y", "<y>")]),
            "a {{Y}} b <y> {{Z}} {{"
        );
    }

    #[test]
    fn the_summary_table_becomes_html() {
        let html = md_table_html("| a | b |\n|---|--:|\n| `x\\|y` | <1 |\n");
        assert_eq!(
            html,
            "<table>\n<tr><th>a</th><th>b</th></tr>\n<tr><td>x|y</td><td>&lt;1</td></tr>\n</table>\n"
        );
    }

    #[test]
    fn a_recording_decodes_to_evaluates_paths() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../tests/golden/walker_genome.json"
        );
        let genome = Genome::load(std::path::Path::new(path)).unwrap();
        let mut config = Config::default();
        config.evaluation.duration = 0.6;
        config.evaluation.settle_time = 0.3;
        let robot = Robot::develop(&genome, &config.develop());
        let p = config.protocol();
        let playback = record(&robot, &p, PLAYBACK_HZ).unwrap();
        let (_, paths) =
            evaluate_with_runs(&p.engine.backend(), std::slice::from_ref(&robot), &p, true)
                .remove(0);
        assert_eq!(playback.runs.len(), paths.len());
        let stride = stride(p.control.rate, PLAYBACK_HZ);
        for (run, (kind, path)) in playback.runs.iter().zip(&paths) {
            assert_eq!(run.label, run_label(kind.failure()));
            let com = decoded_com(run);
            assert_eq!(com.len(), (path.len() - 1) / stride + 1);
            for (j, c) in com.iter().enumerate() {
                let want = path[j * stride];
                assert!((run.t[j] - want[0]).abs() < 1e-6);
                for k in 0..3 {
                    assert!((c[k] - want[k + 1]).abs() <= 0.5 * COM_QUANTUM + 1e-12);
                }
            }
        }
    }
}
