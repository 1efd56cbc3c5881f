//! `modevo compare DIR`: the conditions of a study side by side (docs/study.md).
//!
//! Per condition, the hypervolume over generations (median and interquartile band); per
//! run, the final values that matter — hypervolume, the fastest robot's dis, the most
//! resilient robot's kept fraction, the front's median kept fraction, the same under
//! held-out damage in MuJoCo and in Rapier, and the front's median snake-likeness — as
//! box plots; and every pair of conditions compared on each of them by a two-sided
//! Mann–Whitney U test (Holm-corrected over the whole table), the Vargha–Delaney A12 and
//! bootstrap confidence intervals of the medians (`modevo_stats`).
//!
//! Every distinct stable robot of every run's final front is re-measured, so the numbers
//! do not depend on what the condition's task selected on:
//! - **in sample**: the condition's own physics and configured failures, scored as the
//!   paper's task (a damage-blind condition's robots meet the damage they never saw);
//! - **held out**: damage no condition selects on — every single joint `locked` and
//!   `weak`, every pair of joints passive, every limb lost (docs/damage.md) — in MuJoCo,
//!   and in Rapier (which cannot lock a joint: weak, pairs and limb loss there).
//!
//! A robot's kept fraction is its worst progress over the damaged runs over its intact
//! distance (≤ 1; negative when a failure sends it backwards); it is counted only for
//! robots that walk at least `min_dis` intact — a robot that does not move keeps its
//! nothing trivially.

use crate::run_data::{load_run, RunData};
use crate::summary::distinct;
use modevo_evolve::config::Config;
use modevo_evolve::eval::{evaluate, Evaluation, Failure, FailureMode, FailureSet, Robot};
use modevo_evolve::experiment::run_folder_name;
use modevo_evolve::task::{Measured, ObjectiveParams, Objectives, Paper, Task, TaskRef};
use modevo_plot::{self as plot, Axes, BandSeries, Bands, BoxGroup, BoxPlots};
use modevo_stats as stats;
use modevo_stats::bands::bands_per_generation;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What `compare` does beyond reading the runs.
#[derive(Clone, Debug)]
pub struct CompareOptions {
    /// Re-measure the fronts under held-out damage (MuJoCo, and Rapier with `rapier`).
    pub held_out: bool,
    /// Also in Rapier.
    pub rapier: bool,
    /// Robots that walk less than this intact (m) have no kept fraction.
    pub min_dis: f64,
    /// Bootstrap resamples of the medians' confidence intervals.
    pub resamples: usize,
    /// Seed of the bootstrap.
    pub seed: u64,
    /// One line on stderr per condition as it is measured.
    pub progress: bool,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            held_out: true,
            rapier: true,
            min_dis: 0.05,
            resamples: 2000,
            seed: 0,
            progress: false,
        }
    }
}

/// Damage that no built-in task selects on (see the module doc), scored as the paper's.
struct HeldOut {
    rapier: bool,
}

impl Task for HeldOut {
    fn name(&self) -> &str {
        "held_out"
    }

    fn describe(&self) -> String {
        if self.rapier {
            "weak singles, passive pairs, limb loss".into()
        } else {
            "locked and weak singles, passive pairs, limb loss".into()
        }
    }

    fn failures(&self, joints: usize, configured: &FailureSet) -> Vec<Failure> {
        let mut modes = vec![
            FailureMode::Locked,
            FailureMode::Weak,
            FailureMode::LimbLoss,
        ];
        if self.rapier {
            modes.remove(0);
        }
        let singles = FailureSet {
            modes,
            joints: modevo_evolve::eval::JointChoice::All,
            pairs: false,
            ..configured.clone()
        };
        let pairs = FailureSet {
            modes: vec![FailureMode::Passive],
            joints: modevo_evolve::eval::JointChoice::All,
            pairs: true,
            ..configured.clone()
        };
        let mut out = singles.failures(joints);
        out.extend(
            pairs
                .failures(joints)
                .into_iter()
                .filter(|f| f.joints.len() == 2),
        );
        out
    }

    fn score(&self, m: &Measured, p: &ObjectiveParams) -> Objectives {
        Paper.score(m, p)
    }
}

/// One re-measured robot.
#[derive(Clone, Debug)]
pub struct RobotRow {
    pub condition: String,
    pub run: usize,
    /// Its index in the run's final front.
    pub front_index: usize,
    /// In sample (MuJoCo): intact distance and worst progress over the configured failures.
    pub dis: f64,
    pub worst_progress: f64,
    /// Held out, MuJoCo: worst progress (its dis is `dis`).
    pub held_out_worst: Option<f64>,
    /// Held out, Rapier: its own intact distance and worst progress.
    pub rapier_dis: Option<f64>,
    pub rapier_worst: Option<f64>,
    /// Morphological measures (`modevo_model::phenotype::measures`), as JSON fields.
    pub morphology: serde_json::Map<String, serde_json::Value>,
    pub stable: bool,
}

/// The final values of one run.
#[derive(Clone, Debug)]
pub struct RunRow {
    pub condition: String,
    pub run: usize,
    pub generation: usize,
    pub values: Vec<f64>,
}

/// The per-run metrics, in column order: (name, what it is, the box plot's y label).
pub const METRICS: [(&str, &str, &str); 7] = [
    (
        "hypervolume",
        "hypervolume of the last generation's front (the condition's task)",
        "hypervolume",
    ),
    (
        "fastest_dis",
        "largest intact distance on the front (m)",
        "largest dis on the front (m)",
    ),
    (
        "resilient_kept",
        "the front's most resilient robot: its worst progress under the configured failures / dis",
        "kept fraction, most resilient",
    ),
    (
        "median_kept",
        "median over the front of worst progress under the configured failures / dis",
        "kept fraction, front median",
    ),
    (
        "held_out_kept_mujoco",
        "median over the front of worst progress under held-out damage / dis, MuJoCo",
        "held-out kept fraction (MuJoCo)",
    ),
    (
        "held_out_kept_rapier",
        "median over the front of worst progress under held-out damage / dis, Rapier",
        "held-out kept fraction (Rapier)",
    ),
    (
        "snake_likeness",
        "median over the front of the longest chain / modules",
        "snake-likeness, front median",
    ),
];

/// One pairwise comparison.
#[derive(Clone, Debug)]
pub struct Comparison {
    pub metric: String,
    pub a: String,
    pub b: String,
    pub n_a: usize,
    pub n_b: usize,
    pub median_a: f64,
    pub median_b: f64,
    pub ci_a: (f64, f64),
    pub ci_b: (f64, f64),
    pub u: f64,
    pub p: f64,
    pub p_holm: f64,
    pub method: &'static str,
    pub a12: f64,
    pub magnitude: &'static str,
}

/// Errors of `compare`, each naming the folder or file.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    #[error(transparent)]
    Config(#[from] modevo_evolve::config::ConfigError),
    #[error(transparent)]
    Report(#[from] crate::ReportError),
    #[error(transparent)]
    Plot(#[from] modevo_plot::PlotError),
    #[error("{path}: {reason}")]
    Folder { path: PathBuf, reason: String },
    #[error(transparent)]
    Run(#[from] modevo_evolve::experiment::RunError),
}

/// Everything `compare` computed.
pub struct Comparisons {
    pub conditions: Vec<String>,
    pub runs: Vec<RunRow>,
    pub robots: Vec<RobotRow>,
    pub comparisons: Vec<Comparison>,
    pub files: Vec<PathBuf>,
}

fn median_of(v: &[f64]) -> f64 {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        f64::NAN
    } else {
        stats::median(&v)
    }
}

/// The runs of the study folder `dir`, per condition (runs not started are skipped).
fn load_study(dir: &Path) -> Result<(Vec<String>, Vec<Vec<RunData>>), CompareError> {
    let check = modevo_evolve::study::inspect(dir)?;
    if !check.edits.is_empty() {
        return Err(CompareError::Folder {
            path: dir.to_owned(),
            reason: format!(
                "was changed since modevo wrote it: {}. Restore what was edited, or accept \
                 the edits with `modevo resume {} --accept-edits`",
                modevo_evolve::experiment::record::summary(&check.edits),
                dir.display()
            ),
        });
    }
    let record = check.record;
    let mut all = Vec::new();
    for c in &record.conditions {
        let mut runs = Vec::new();
        for r in 0..record.runs {
            let d = dir.join(c).join(run_folder_name(r));
            if d.join("run.json").is_file() {
                runs.push(load_run(&d)?);
            }
        }
        if runs.is_empty() {
            return Err(CompareError::Folder {
                path: dir.join(c),
                reason: "holds no run yet: run the study first (`modevo study` / `modevo resume`)"
                    .into(),
            });
        }
        all.push(runs);
    }
    Ok((record.conditions, all))
}

/// Re-measures the distinct stable front robots of `runs` (one condition).
fn measure_fronts(condition: &str, runs: &[RunData], opts: &CompareOptions) -> Vec<RobotRow> {
    let mut rows = Vec::new();
    for r in runs {
        let config: &Config = &r.config;
        let dev = config.develop();
        let front: Vec<_> = distinct(&r.front);
        let robots: Vec<Robot> = front
            .iter()
            .map(|f| Robot::develop(&f.genome, &dev))
            .collect();
        let protocol = config.protocol().for_damage();
        // Single evaluations: the nominal protocol of the condition's physics.
        let mut nominal = protocol.clone();
        nominal.eval.replicates = 1;
        nominal.task = TaskRef::new(Paper);
        let in_sample = evaluate(&nominal.engine.backend(), &robots, &nominal);
        let held = opts.held_out.then(|| {
            let mut p = nominal.clone();
            p.task = TaskRef::new(HeldOut { rapier: false });
            evaluate(&p.engine.backend(), &robots, &p)
        });
        let rapier = held_out_rapier(&robots, &nominal, opts);
        for (k, ((f, robot), e)) in front.iter().zip(&robots).zip(&in_sample).enumerate() {
            let morphology =
                match serde_json::to_value(modevo_model::phenotype::measures::measure(&robot.body))
                {
                    Ok(serde_json::Value::Object(m)) => m,
                    _ => serde_json::Map::new(),
                };
            let h: Option<&Evaluation> = held.as_ref().map(|h| &h[k]);
            let rp: Option<&Evaluation> = rapier.as_ref().map(|h| &h[k]);
            rows.push(RobotRow {
                condition: condition.to_owned(),
                run: r.info.run_index,
                front_index: f.index,
                dis: e.dis,
                worst_progress: e.worst_progress(),
                held_out_worst: h.filter(|h| h.stable).map(|h| h.worst_progress()),
                rapier_dis: rp.filter(|h| h.stable).map(|h| h.dis),
                rapier_worst: rp.filter(|h| h.stable).map(|h| h.worst_progress()),
                morphology,
                stable: e.stable && h.is_none_or(|h| h.stable),
            });
        }
    }
    rows
}

fn held_out_rapier(
    robots: &[Robot],
    nominal: &modevo_evolve::eval::Protocol,
    opts: &CompareOptions,
) -> Option<Vec<Evaluation>> {
    (opts.held_out && opts.rapier).then(|| {
        let mut p = nominal.clone();
        p.task = TaskRef::new(HeldOut { rapier: true });
        evaluate(&modevo_sim::Engine::Rapier.backend(), robots, &p)
    })
}

/// The kept fraction of a robot that walks at least `min_dis`.
fn kept(worst: f64, dis: f64, min_dis: f64) -> Option<f64> {
    (dis >= min_dis && dis > 0.0 && worst.is_finite()).then(|| worst.min(dis) / dis)
}

/// One run's metrics (in [`METRICS`] order) from its re-measured robots.
fn run_metrics(r: &RunData, robots: &[&RobotRow], min_dis: f64) -> Vec<f64> {
    let stable: Vec<&&RobotRow> = robots.iter().filter(|x| x.stable).collect();
    let fastest = stable.iter().map(|x| x.dis).fold(f64::NAN, f64::max);
    let in_kept: Vec<f64> = stable
        .iter()
        .filter_map(|x| kept(x.worst_progress, x.dis, min_dis))
        .collect();
    let resilient = in_kept.iter().copied().fold(f64::NAN, f64::max);
    let held: Vec<f64> = stable
        .iter()
        .filter_map(|x| x.held_out_worst.and_then(|w| kept(w, x.dis, min_dis)))
        .collect();
    let rapier: Vec<f64> = stable
        .iter()
        .filter_map(|x| match (x.rapier_worst, x.rapier_dis) {
            (Some(w), Some(d)) => kept(w, d, min_dis),
            _ => None,
        })
        .collect();
    let snake: Vec<f64> = stable
        .iter()
        .filter_map(|x| x.morphology.get("snake_likeness").and_then(|v| v.as_f64()))
        .collect();
    vec![
        r.last().hypervolume,
        fastest,
        resilient,
        median_of(&in_kept),
        median_of(&held),
        median_of(&rapier),
        median_of(&snake),
    ]
}

/// Compares the conditions of the study folder `dir`, writing figures, CSVs and
/// `compare.md` into `out`.
pub fn compare(dir: &Path, out: &Path, opts: &CompareOptions) -> Result<Comparisons, CompareError> {
    let (conditions, runs) = load_study(dir)?;
    std::fs::create_dir_all(out).map_err(|e| CompareError::Folder {
        path: out.to_owned(),
        reason: e.to_string(),
    })?;
    let mut robots = Vec::new();
    let mut run_rows = Vec::new();
    for (c, rs) in conditions.iter().zip(&runs) {
        if opts.progress {
            let n: usize = rs.iter().map(|r| distinct(&r.front).len()).sum();
            eprintln!(
                "compare: {c}: re-measuring {n} distinct front robots of {} runs{}",
                rs.len(),
                match (opts.held_out, opts.rapier) {
                    (true, true) => ", in sample and held out in MuJoCo and Rapier",
                    (true, false) => ", in sample and held out in MuJoCo",
                    _ => ", in sample",
                }
            );
        }
        let rows = measure_fronts(c, rs, opts);
        for r in rs {
            let mine: Vec<&RobotRow> = rows.iter().filter(|x| x.run == r.info.run_index).collect();
            run_rows.push(RunRow {
                condition: c.clone(),
                run: r.info.run_index,
                generation: r.last().generation,
                values: run_metrics(r, &mine, opts.min_dis),
            });
        }
        robots.extend(rows);
    }
    let comparisons = pairwise(&conditions, &run_rows, opts);
    let mut files = Vec::new();
    plot::ensure_font()?;
    files.extend(plot::save(
        &hypervolume_figure(&conditions, &runs),
        &out.join("hypervolume"),
    )?);
    for (m, (name, _, y_label)) in METRICS.iter().enumerate() {
        let groups: Vec<BoxGroup> = conditions
            .iter()
            .enumerate()
            .map(|(k, c)| BoxGroup {
                label: c.clone(),
                color: plot::palette(k, conditions.len()),
                values: run_rows
                    .iter()
                    .filter(|r| &r.condition == c)
                    .map(|r| r.values[m])
                    .filter(|v| v.is_finite())
                    .collect(),
            })
            .collect();
        if groups.iter().all(|g| g.values.is_empty()) {
            continue;
        }
        let fig = BoxPlots {
            axes: Axes::new(format!("{name} per run"), "condition", *y_label),
            groups,
        };
        files.extend(plot::save(&fig, &out.join(format!("box_{name}")))?);
    }
    let write = |name: &str, text: String| -> Result<PathBuf, CompareError> {
        let p = out.join(name);
        std::fs::write(&p, text).map_err(|e| CompareError::Folder {
            path: p.clone(),
            reason: e.to_string(),
        })?;
        Ok(p)
    };
    files.push(write("runs.csv", runs_csv(&run_rows))?);
    files.push(write("robots.csv", robots_csv(&robots))?);
    files.push(write("comparisons.csv", comparisons_csv(&comparisons))?);
    files.push(write("hypervolume_bands.csv", hv_csv(&conditions, &runs))?);
    files.push(write(
        "compare.md",
        markdown(dir, &conditions, &run_rows, &comparisons, opts),
    )?);
    Ok(Comparisons {
        conditions,
        runs: run_rows,
        robots,
        comparisons,
        files,
    })
}

/// Every pair of conditions on every metric, Holm-corrected over the whole table.
fn pairwise(conditions: &[String], rows: &[RunRow], opts: &CompareOptions) -> Vec<Comparison> {
    let values = |c: &str, m: usize| -> Vec<f64> {
        rows.iter()
            .filter(|r| r.condition == c)
            .map(|r| r.values[m])
            .filter(|v| v.is_finite())
            .collect()
    };
    let mut out = Vec::new();
    for (m, (name, _, _)) in METRICS.iter().enumerate() {
        for i in 0..conditions.len() {
            for j in i + 1..conditions.len() {
                let (a, b) = (values(&conditions[i], m), values(&conditions[j], m));
                if a.is_empty() || b.is_empty() {
                    continue;
                }
                let t = stats::mann_whitney_u(&a, &b);
                let seed = opts.seed ^ ((m as u64) << 40) ^ ((i as u64) << 20) ^ j as u64;
                let a12 = stats::a12(&a, &b);
                out.push(Comparison {
                    metric: name.to_string(),
                    a: conditions[i].clone(),
                    b: conditions[j].clone(),
                    n_a: a.len(),
                    n_b: b.len(),
                    median_a: stats::median(&a),
                    median_b: stats::median(&b),
                    ci_a: stats::bootstrap_median_ci(&a, 0.95, opts.resamples, seed),
                    ci_b: stats::bootstrap_median_ci(&b, 0.95, opts.resamples, seed ^ 1),
                    u: t.u,
                    p: t.p,
                    p_holm: f64::NAN,
                    method: t.method.as_str(),
                    a12,
                    magnitude: stats::a12_magnitude(a12),
                });
            }
        }
    }
    let adjusted = stats::holm(&out.iter().map(|c| c.p).collect::<Vec<_>>());
    for (c, p) in out.iter_mut().zip(adjusted) {
        c.p_holm = p;
    }
    out
}

fn hv_series(runs: &[RunData]) -> Vec<(usize, modevo_stats::bands::Band)> {
    let series: Vec<Vec<(usize, f64)>> = runs
        .iter()
        .map(|r| {
            r.generations
                .iter()
                .map(|g| (g.generation, g.hypervolume))
                .collect()
        })
        .collect();
    bands_per_generation(&series)
}

fn hypervolume_figure(conditions: &[String], runs: &[Vec<RunData>]) -> Bands {
    Bands {
        axes: Axes::new(
            "Hypervolume of the first front per condition (median, IQR, min–max over runs)",
            "generation",
            "hypervolume (each condition's own task and reference)",
        )
        .integer_x(),
        series: conditions
            .iter()
            .zip(runs)
            .enumerate()
            .map(|(k, (c, rs))| BandSeries {
                label: format!("{c} ({} runs)", rs.len()),
                color: plot::palette(k, conditions.len()),
                bands: hv_series(rs)
                    .into_iter()
                    .map(|(g, b)| (g as f64, b))
                    .collect(),
            })
            .collect(),
        zero_line: false,
        legend_position: None,
    }
}

fn num(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

fn runs_csv(rows: &[RunRow]) -> String {
    let mut s = String::from("condition,run,generation");
    for (m, _, _) in METRICS {
        s.push(',');
        s.push_str(m);
    }
    s.push('\n');
    for r in rows {
        let _ = write!(s, "{},{},{}", r.condition, r.run, r.generation);
        for v in &r.values {
            s.push(',');
            s.push_str(&num(*v));
        }
        s.push('\n');
    }
    s
}

fn robots_csv(rows: &[RobotRow]) -> String {
    let keys: Vec<String> = rows
        .first()
        .map(|r| r.morphology.keys().cloned().collect())
        .unwrap_or_default();
    let mut s = String::from(
        "condition,run,front_index,stable,dis,worst_progress,held_out_worst_mujoco,rapier_dis,held_out_worst_rapier",
    );
    for k in &keys {
        s.push(',');
        s.push_str(k);
    }
    s.push('\n');
    let opt = |x: Option<f64>| x.map(num).unwrap_or_default();
    for r in rows {
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{},{}",
            r.condition,
            r.run,
            r.front_index,
            r.stable,
            num(r.dis),
            num(r.worst_progress),
            opt(r.held_out_worst),
            opt(r.rapier_dis),
            opt(r.rapier_worst)
        );
        for k in &keys {
            s.push(',');
            match r.morphology.get(k) {
                Some(serde_json::Value::Number(n)) => s.push_str(&n.to_string()),
                Some(serde_json::Value::Bool(b)) => s.push_str(&b.to_string()),
                Some(v) if !v.is_null() => s.push_str(&v.to_string().replace(',', ";")),
                _ => {}
            }
        }
        s.push('\n');
    }
    s
}

fn comparisons_csv(cs: &[Comparison]) -> String {
    let mut s = String::from(
        "metric,a,b,n_a,n_b,median_a,ci_a_lo,ci_a_hi,median_b,ci_b_lo,ci_b_hi,u,p,p_holm,method,a12,magnitude\n",
    );
    for c in cs {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            c.metric,
            c.a,
            c.b,
            c.n_a,
            c.n_b,
            num(c.median_a),
            num(c.ci_a.0),
            num(c.ci_a.1),
            num(c.median_b),
            num(c.ci_b.0),
            num(c.ci_b.1),
            num(c.u),
            num(c.p),
            num(c.p_holm),
            c.method,
            num(c.a12),
            c.magnitude
        );
    }
    s
}

fn hv_csv(conditions: &[String], runs: &[Vec<RunData>]) -> String {
    let mut s = String::from("condition,generation,runs,median,q1,q3,min,max\n");
    for (c, rs) in conditions.iter().zip(runs) {
        for (g, b) in hv_series(rs) {
            let _ = writeln!(
                s,
                "{c},{g},{},{},{},{},{},{}",
                b.n, b.median, b.q1, b.q3, b.min, b.max
            );
        }
    }
    s
}

/// Whether a held-out difference between `a` and `b` holds in both engines: significant
/// after Holm in MuJoCo and in Rapier, in the same direction.
fn both_engines(cs: &[Comparison], a: &str, b: &str, alpha: f64) -> Option<bool> {
    let find = |m: &str| cs.iter().find(|c| c.metric == m && c.a == a && c.b == b);
    let (x, y) = (find("held_out_kept_mujoco")?, find("held_out_kept_rapier")?);
    let sig = |c: &Comparison| c.p_holm < alpha;
    let dir = |c: &Comparison| (c.a12 - 0.5).signum();
    Some(sig(x) && sig(y) && dir(x) == dir(y))
}

fn markdown(
    dir: &Path,
    conditions: &[String],
    runs: &[RunRow],
    cs: &[Comparison],
    opts: &CompareOptions,
) -> String {
    let mut s = format!("# Study comparison: {}\n\n", dir.display());
    for c in conditions {
        let n = runs.iter().filter(|r| &r.condition == c).count();
        let g: Vec<String> = runs
            .iter()
            .filter(|r| &r.condition == c)
            .map(|r| r.generation.to_string())
            .collect();
        let _ = writeln!(s, "- `{c}`: {n} runs (last generation {})", g.join(", "));
    }
    let _ =
        writeln!(
        s,
        "\nKept fractions count robots walking ≥ {} m intact. Held-out damage: locked and weak \
         single joints, passive pairs, limb loss in MuJoCo; weak, pairs and limb loss in Rapier \
         (it cannot lock a joint). p: two-sided Mann–Whitney U; p (Holm): corrected over the \
         {} comparisons of the table; A12: P(a > b) + ½P(a = b) with its magnitude \
         (Vargha–Delaney: negligible < 0.56 ≤ small < 0.64 ≤ medium < 0.71 ≤ large, \
         symmetrically below 0.5); medians with seeded bootstrap 95 % CIs ({} resamples).{}\n",
        opts.min_dis,
        cs.len(),
        opts.resamples,
        if opts.held_out { "" } else { " Held-out damage was not measured (--no-held-out)." }
    );
    s.push_str("![hypervolume](hypervolume.png)\n\n");
    s.push_str("| metric | a | b | median a [95 % CI] | median b [95 % CI] | U | p | p (Holm) | A12 |\n|---|---|---|---|---|---|---|---|---|\n");
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x:.3}")
        } else {
            "–".into()
        }
    };
    for c in cs {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} [{}, {}] | {} [{}, {}] | {} | {:.3} ({}) | {:.3} | {:.2} ({}) |",
            c.metric,
            c.a,
            c.b,
            f(c.median_a),
            f(c.ci_a.0),
            f(c.ci_a.1),
            f(c.median_b),
            f(c.ci_b.0),
            f(c.ci_b.1),
            f(c.u),
            c.p,
            c.method,
            c.p_holm,
            c.a12,
            c.magnitude
        );
    }
    if opts.held_out && opts.rapier {
        s.push_str("\n## Held-out resilience in both engines\n\n");
        for i in 0..conditions.len() {
            for j in i + 1..conditions.len() {
                let (a, b) = (&conditions[i], &conditions[j]);
                let verdict = match both_engines(cs, a, b, 0.05) {
                    Some(true) => "a difference in both engines (p (Holm) < 0.05, same direction)",
                    Some(false) => "no difference that holds in both engines",
                    None => "not measured in both engines",
                };
                let _ = writeln!(s, "- `{a}` vs `{b}`: {verdict}");
            }
        }
    }
    s.push_str("\n## Box plots\n\n");
    for (k, (m, what, _)) in METRICS.iter().enumerate() {
        if runs.iter().any(|r| r.values[k].is_finite()) {
            let _ = writeln!(s, "- `{m}`: {what} — ![{m}](box_{m}.png)");
        } else {
            let _ = writeln!(s, "- `{m}`: {what} — no run has a value");
        }
    }
    s.push_str(
        "\nFiles: `runs.csv` (every run's values), `robots.csv` (every re-measured robot, its \
         morphology included), `comparisons.csv` (this table in full), \
         `hypervolume_bands.csv`.\n",
    );
    s
}
