//! `modevo eval --json`'s object (docs/export.md, "modevo eval --json"), written once for the CLI
//! and for the Python package's `Evaluation.to_dict()`, which differ only in what an
//! invalid robot's placeholders become.

use super::failures::joints_label;
use super::{Aggregate, EvalConfig, Evaluation, Replicate};
use serde_json::{json, Value};

/// Version of `modevo eval --json`'s shape (its `format` field, docs/export.md, "modevo
/// eval --json"): 2 since it says which fields are the aggregate over the replicates and
/// which the nominal run's, and names every joint of a failure. Without the field: 1.
pub const EVAL_JSON_FORMAT: u32 = 2;

/// The fields that are the aggregate over the replicates.
pub const AGGREGATED_FIELDS: [&str; 4] = ["dis", "rem", "stable", "note"];

/// The fields that are the nominal run's (replicate 0), unless an invalid replicate
/// decided the evaluation.
pub const NOMINAL_FIELDS: [&str; 5] = ["start", "intact_final", "direction", "target", "failures"];

/// What an invalid robot's objectives and positions are written as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Placeholders {
    /// As the evaluation holds them (dis 0, rem 10⁹, …): the CLI.
    Kept,
    /// null (Python: None), as every number that does not describe the robot.
    Null,
}

/// The robot the evaluation is of: its size.
#[derive(Clone, Copy, Debug)]
pub struct Size {
    pub modules: usize,
    pub joints: usize,
}

pub use modevo_stats::spread;

/// The object (format [`EVAL_JSON_FORMAT`]) of evaluation `e` made under `cfg` by
/// `engine`, taking `wall` seconds; with replicates, their outcomes (`replicates`) and
/// spreads (`spread`) too.
pub fn evaluation_json(
    e: &Evaluation,
    cfg: &EvalConfig,
    engine: &str,
    size: Size,
    wall: f64,
    placeholders: Placeholders,
) -> Value {
    let keep = placeholders == Placeholders::Kept;
    // A number, or null where `ok` is false and placeholders are null (JSON has no NaN).
    let num = |ok: bool, x: f64| if ok || keep { json!(x) } else { Value::Null };
    let pos = |ok: bool, p: [f64; 2]| if ok || keep { json!(p) } else { Value::Null };
    let valid = e.stable;
    let reps = cfg.replicates.max(1);
    // The replicate whose invalidity decided the evaluation (`aggregate` in crates/evolve/src/eval).
    let invalid = e.replicates.iter().position(|r| !r.stable);
    let aggregate = (reps > 1).then(|| {
        json!({
            "how": match cfg.aggregate {
                Aggregate::Median => "median",
                Aggregate::Worst => "worst",
            },
            "replicates": reps,
            "fields": AGGREGATED_FIELDS,
            "invalid_replicate": invalid,
        })
    });
    let (dis, rem, worst_progress, stable) = match e.replicates.first() {
        Some(r) => (r.dis, r.rem, r.worst_progress, r.stable),
        None => (e.dis, e.rem, e.worst_failure_progress(), e.stable),
    };
    let failures: Vec<Value> = e
        .failures
        .iter()
        .map(|f| {
            let joints = if f.joints.is_empty() {
                vec![f.joint]
            } else {
                f.joints.clone()
            };
            // A single joint stays a number, as in format 1; a pair is "a+b".
            let joint = match joints.as_slice() {
                [j] => json!(j),
                js => json!(joints_label(js)),
            };
            json!({
                "mode": f.mode.name(), "joints": joints, "joint": joint,
                "final": f.final_xy, "rem": f.rem, "progress": f.progress,
            })
        })
        .collect();
    let mut v = json!({
        "format": EVAL_JSON_FORMAT,
        "engine": engine,
        "dis": num(valid, e.dis),
        "rem": num(valid, e.rem),
        "stable": e.stable,
        "note": e.note,
        "start": pos(e.settled(), e.start),
        "intact_final": pos(valid, e.intact_final),
        "direction": pos(valid, e.direction),
        "target": pos(valid, e.target),
        "modules": size.modules,
        "joints": size.joints,
        "failures": failures,
        "aggregate": aggregate,
        "nominal": {
            "dis": num(stable, dis),
            "rem": num(stable, rem),
            "worst_progress": num(stable, worst_progress),
            "stable": stable,
            "fields": NOMINAL_FIELDS,
        },
        "wall_time_s": wall,
    });
    if !e.replicates.is_empty() {
        v["replicates"] = e
            .replicates
            .iter()
            .map(|r| {
                json!({
                    "dis": num(r.stable, r.dis),
                    "rem": num(r.stable, r.rem),
                    "worst_progress": num(r.stable, r.worst_progress),
                    "stable": r.stable,
                })
            })
            .collect();
        let col = |f: fn(&Replicate) -> f64| -> Value {
            let v: Vec<f64> = e.replicates.iter().map(f).collect();
            num(invalid.is_none(), spread(&v))
        };
        v["spread"] = json!({
            "dis": col(|r| r.dis),
            "rem": col(|r| r.rem),
            "worst_progress": col(|r| r.worst_progress),
        });
    }
    v
}
