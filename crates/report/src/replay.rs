//! `modevo replay`: one robot's evaluation again, with its centre-of-mass paths — the
//! intact run and the damaged runs of its config's failure set (the paper's: each single
//! joint, passive) — as CSV and as a top view (x–y) with the start i and the target o of
//! Eq. 1–3.

use super::ReportError;
use modevo_evolve::config::Config;
use modevo_evolve::eval::{
    evaluate_with_runs, Evaluation, Failure, FailureOutcome, Robot, RunKind, Trajectory,
};
use modevo_model::genome::Genome;
use modevo_model::phenotype::develop;
use modevo_plot::RGBColor;
use modevo_plot::{self as plot, Axes, Mark, PathSeries, PathsView, DAMAGED, INTACT};
use serde_json::json;
use std::path::{Path, PathBuf};

/// Beyond this many damaged runs the plot's legend names only the intact run.
const LEGEND_RUNS: usize = 12;

/// What a replay wrote and found.
#[derive(Clone, Debug)]
pub struct Replay {
    pub evaluation: Evaluation,
    pub modules: usize,
    pub joints: usize,
    /// The damaged runs written (those of the failure set that left a path, or of them
    /// those involving `--fail J`), each found by its run label, with its outcome (None for
    /// an invalid robot, whose outcomes are not kept).
    pub shown: Vec<(Failure, Option<FailureOutcome>)>,
    /// Why the damaged runs could not be shown, if so.
    pub note: Option<String>,
    pub files: Vec<PathBuf>,
}

/// `2`, or `1+3` for a pair.
fn joints_label(f: &Failure) -> String {
    let j: Vec<String> = f.joints.iter().map(|j| j.to_string()).collect();
    j.join("+")
}

/// Evaluates `genome` under `config` (every run is simulated, as the objectives need them)
/// and writes into `out`: `trajectories.csv` (run, mode, joint, t, x, y, z: the intact run
/// and each damaged run shown), `replay.json` (the evaluation) and `paths.png`/`.svg`.
/// `fail = Some(j)` shows only the damaged runs that involve joint j.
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
    let protocol = config.protocol();
    let (evaluation, paths) = evaluate_with_runs(
        &protocol.engine.backend(),
        std::slice::from_ref(&robot),
        &protocol,
        true,
    )
    .into_iter()
    .next()
    .expect("one robot in, one result out");
    let e = &evaluation;
    // Every path comes with the run it belongs to: a run that could not be simulated
    // leaves none, and an invalid robot (blown up, toppled) has no `failures` to pair the
    // paths with, so nothing is paired by position.
    let runs = if joints > 0 {
        1 + config.evaluation.failure_set().failures(joints).len()
    } else {
        0
    };
    let intact: Option<&Trajectory> = paths
        .iter()
        .find(|(kind, _)| *kind == RunKind::Intact)
        .map(|(_, t)| t);
    let damaged: Vec<(&Failure, &Trajectory)> = paths
        .iter()
        .filter_map(|(kind, t)| match kind {
            RunKind::Damaged(f) if fail.is_none_or(|j| f.joints.contains(&j)) => Some((f, t)),
            _ => None,
        })
        .collect();
    let note = (paths.len() < runs).then(|| {
        format!(
            "only {} of {runs} runs left a path (a simulation error): the others are not shown",
            paths.len()
        )
    });
    // A damaged run's outcome, found by its damage (None for an invalid robot, whose
    // outcomes are not kept).
    let outcome = |f: &Failure| {
        e.failures
            .iter()
            .filter(|_| e.stable)
            .find(|o| o.mode == f.mode && o.joints == f.joints)
    };
    std::fs::create_dir_all(out).map_err(|source| ReportError::Write {
        path: out.to_owned(),
        source,
    })?;
    let mut files = Vec::new();
    let mut csv = String::from("run,mode,joint,t,x,y,z\n");
    let rows = intact
        .map(|t| ("intact".to_string(), String::new(), t))
        .into_iter()
        .chain(damaged.iter().map(|&(f, t)| {
            (
                "damaged".to_string(),
                format!("{},{}", f.mode.name(), joints_label(f)),
                t,
            )
        }));
    for (run, what, traj) in rows {
        let what = if what.is_empty() { ",".into() } else { what };
        for s in traj {
            csv.push_str(&format!(
                "{run},{what},{},{},{},{}\n",
                s[0], s[1], s[2], s[3]
            ));
        }
    }
    files.push(super::write(&out.join("trajectories.csv"), &csv)?);
    let summary = json!({
        "dis": e.dis,
        "rem": e.rem,
        "stable": e.stable,
        "note": e.note.clone().or(note.clone()),
        "start": e.start,
        "intact_final": e.intact_final,
        "direction": e.direction,
        "target": e.target,
        "modules": modules,
        "joints": joints,
        "duration_s": config.evaluation.duration,
        "damaged_runs": damaged.iter().map(|&(f, _)| {
            let o = outcome(f);
            json!({
                "mode": f.mode.name(),
                "joints": f.joints,
                "final": o.map(|o| o.final_xy),
                "rem": o.map(|o| o.rem),
                "progress": o.map(|o| o.progress),
            })
        }).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&summary).expect("json serialises");
    files.push(super::write(&out.join("replay.json"), &text)?);
    let runs: Vec<(&Failure, Option<&FailureOutcome>, &Trajectory)> =
        damaged.iter().map(|&(f, t)| (f, outcome(f), t)).collect();
    let view = paths_view(e, intact, &runs, config);
    files.extend(plot::save(&view, &out.join("paths"))?);
    Ok(Replay {
        shown: damaged
            .iter()
            .map(|&(f, _)| (f.clone(), outcome(f).cloned()))
            .collect(),
        evaluation,
        modules,
        joints,
        note,
        files,
    })
}

fn paths_view(
    e: &Evaluation,
    intact: Option<&Trajectory>,
    damaged: &[(&Failure, Option<&FailureOutcome>, &Trajectory)],
    config: &Config,
) -> PathsView {
    let xy = |t: &Trajectory| t.iter().map(|s| (s[1], s[2])).collect::<Vec<_>>();
    let n = damaged.len();
    let mut paths = Vec::new();
    if let Some(t) = intact {
        paths.push(PathSeries {
            label: format!("intact (dis = {:.3} m)", e.dis),
            color: INTACT,
            width: 3,
            points: xy(t),
        });
    }
    for (k, (f, o, t)) in damaged.iter().enumerate() {
        let color = if n == 1 {
            DAMAGED
        } else {
            // Skip palette entry 0 (blue, the intact run's colour).
            plot::palette(k + 1, n + 1)
        };
        let label = if n > LEGEND_RUNS {
            String::new()
        } else {
            let progress = o
                .map(|o| format!(", progress {:.3} m", o.progress))
                .unwrap_or_default();
            let what = if f.joints.len() == 1 {
                "joint"
            } else {
                "joints"
            };
            format!("{what} {} {}{progress}", joints_label(f), f.mode.name())
        };
        paths.push(PathSeries {
            label,
            color,
            width: 2,
            points: xy(t),
        });
    }
    if n > LEGEND_RUNS {
        // A legend entry for all of them, with no line of its own.
        paths.push(PathSeries {
            label: format!("{n} damaged runs (one colour each)"),
            color: RGBColor(120, 120, 120),
            width: 2,
            points: vec![],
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
                "Centre-of-mass paths, top view ({} s runs; rem = {:.3} m){stability}",
                config.evaluation.duration, e.rem
            ),
            "x (m)",
            "y (m)",
        ),
        paths,
        marks,
    }
}
