//! `modevo replay`: one robot's evaluation again, with its centre-of-mass paths — the
//! intact run and the single-joint failure runs — as CSV and as a top view (x–y) with the
//! start i and the target o of Eq. 1–3.

use super::plot::{self, Axes, Mark, PathSeries, PathsView, DAMAGED, INTACT};
use super::ReportError;
use crate::config::Config;
use crate::eval::{evaluate_with, Evaluation, Robot, Trajectory};
use crate::genome::Genome;
use crate::phenotype::develop;
use crate::sim::mujoco::MujocoBackend;
use plotters::style::RGBColor;
use serde_json::json;
use std::path::{Path, PathBuf};

/// What a replay wrote and found.
#[derive(Clone, Debug)]
pub struct Replay {
    pub evaluation: Evaluation,
    pub modules: usize,
    pub joints: usize,
    /// Failed joints whose runs were written (all, or the one asked for).
    pub failures_shown: Vec<usize>,
    pub files: Vec<PathBuf>,
}

/// Evaluates `genome` under `config` (all runs are simulated, as the objectives need them)
/// and writes into `out`: `trajectories.csv` (run, joint, t, x, y, z; the intact run and
/// each failure run shown), `replay.json` (the evaluation) and `paths.png`/`paths.svg`.
/// `fail = Some(j)` shows only joint j's failure run beside the intact one.
pub fn replay(
    genome: &Genome,
    config: &Config,
    fail: Option<usize>,
    out: &Path,
) -> Result<Replay, ReportError> {
    let body = develop(genome, &config.develop());
    let (modules, joints) = (body.modules.len(), body.joints.len());
    if let Some(j) = fail {
        if j >= joints {
            return Err(ReportError::NoSuchJoint { joint: j, joints });
        }
    }
    plot::ensure_font()?;
    let robot = Robot {
        genome: genome.clone(),
        body,
    };
    let (evaluation, trajectories) = evaluate_with(
        &MujocoBackend,
        std::slice::from_ref(&robot),
        &config.protocol(),
        true,
    )
    .into_iter()
    .next()
    .expect("one robot in, one result out");
    let failures_shown: Vec<usize> = match fail {
        Some(j) => vec![j],
        None => (0..joints).collect(),
    };
    // trajectories[0] is the intact run, trajectories[1 + j] joint j's failure run.
    let shown: Vec<(Option<usize>, &Trajectory)> = trajectories
        .first()
        .map(|t| (None, t))
        .into_iter()
        .chain(
            failures_shown
                .iter()
                .filter_map(|&j| trajectories.get(1 + j).map(|t| (Some(j), t))),
        )
        .collect();
    std::fs::create_dir_all(out).map_err(|source| ReportError::Write {
        path: out.to_owned(),
        source,
    })?;
    let mut files = Vec::new();
    let mut csv = String::from("run,joint,t,x,y,z\n");
    for (joint, traj) in &shown {
        let (run, j) = match joint {
            None => ("intact", String::new()),
            Some(j) => ("failed", j.to_string()),
        };
        for s in traj.iter() {
            csv.push_str(&format!("{run},{j},{},{},{},{}\n", s[0], s[1], s[2], s[3]));
        }
    }
    files.push(super::write(&out.join("trajectories.csv"), &csv)?);
    let e = &evaluation;
    let summary = json!({
        "dis": e.dis,
        "rem": e.rem,
        "stable": e.stable,
        "note": e.note,
        "start": e.start,
        "intact_final": e.intact_final,
        "direction": e.direction,
        "target": e.target,
        "modules": modules,
        "joints": joints,
        "duration_s": config.evaluation.duration,
        "failures": e.failures.iter().filter(|f| failures_shown.contains(&f.joint)).map(|f| json!({
            "joint": f.joint, "final": f.final_xy, "rem": f.rem, "progress": f.progress,
        })).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&summary).expect("json serialises");
    files.push(super::write(&out.join("replay.json"), &text)?);
    let view = paths_view(e, &shown, config);
    files.extend(plot::save(&view, &out.join("paths"))?);
    Ok(Replay {
        evaluation,
        modules,
        joints,
        failures_shown,
        files,
    })
}

fn paths_view(
    e: &Evaluation,
    shown: &[(Option<usize>, &Trajectory)],
    config: &Config,
) -> PathsView {
    let duration = config.evaluation.duration;
    let n_fail = shown.iter().filter(|(j, _)| j.is_some()).count();
    let mut paths = Vec::new();
    for (k, (joint, traj)) in shown.iter().enumerate() {
        let points: Vec<(f64, f64)> = traj.iter().map(|s| (s[1], s[2])).collect();
        let (label, color, width) = match joint {
            None => (format!("intact (dis = {:.3} m)", e.dis), INTACT, 3),
            Some(j) => {
                let progress = e
                    .failures
                    .iter()
                    .find(|f| f.joint == *j)
                    .map(|f| format!(", progress {:.3} m", f.progress))
                    .unwrap_or_default();
                let color = if n_fail == 1 {
                    DAMAGED
                } else {
                    // Skip palette entry 0 (blue, the intact run's colour).
                    plot::palette(k, n_fail + 1)
                };
                (format!("joint {j} failed{progress}"), color, 2)
            }
        };
        paths.push(PathSeries {
            label,
            color,
            width,
            points,
        });
    }
    let marks = vec![
        Mark {
            name: "i".into(),
            label: "i: start (after settling)".into(),
            color: RGBColor(0, 0, 0),
            at: (e.start[0], e.start[1]),
        },
        Mark {
            name: "o".into(),
            label: format!(
                "o: target ({} m along the intact direction)",
                config.evaluation.target_distance
            ),
            color: RGBColor(0, 140, 60),
            at: (e.target[0], e.target[1]),
        },
    ];
    let stability = if e.stable { "" } else { " — UNSTABLE" };
    PathsView {
        axes: Axes::new(
            format!(
                "Centre-of-mass paths, top view ({duration} s runs; rem = {:.3} m){stability}",
                e.rem
            ),
            "x (m)",
            "y (m)",
        ),
        paths,
        marks,
    }
}
