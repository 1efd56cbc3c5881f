//! Cross-validation (docs/notes/crossval.md): the same robots, controllers and protocol
//! evaluated in two engines — a reference engine (by default the config's) and another (by
//! default Rapier) — and compared statistically — ranks, headings, resilience — since
//! trajectories of two engines never agree step by step. Genomes that grow the same robot
//! (the same body and controllers: `Robot::sim_key`) are one robot here: a final population
//! holds many copies, and counting each copy would weigh the statistics by how often
//! selection copied a robot.

pub mod plot;

use crate::eval::{evaluate, Aggregate, Evaluation, Protocol, Robot, SimKey};
use modevo_sim::Engine;
use serde::Serialize;
use std::collections::HashMap;
use std::fmt::Write as _;

/// Intact distances below this (m) give a heading that means little.
pub const MOVING: f64 = 0.05;
/// Headings agree when they differ by at most this (degrees).
pub const HEADING_TOLERANCE_DEG: f64 = 45.0;

/// One robot's result in one engine.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EngineResult {
    pub dis: f64,
    pub rem: f64,
    /// Worst forward progress over the failures (m); dis if there is none. Under robust
    /// evaluation (`evaluation.replicates` > 1) the replicates' worst progresses combined
    /// like dis and rem (median, or the smallest for `aggregate = "worst"`).
    pub worst_progress: f64,
    /// Direction of the intact run (degrees, counter-clockwise from +x).
    pub heading_deg: f64,
    pub stable: bool,
    pub note: Option<String>,
    /// Summed wall time of the robot's runs (s).
    pub wall_s: f64,
}

impl EngineResult {
    pub fn of(e: &Evaluation, how: Aggregate) -> EngineResult {
        let nominal = e.worst_failure_progress();
        // Replicates are recorded only for K > 1; an invalid replicate made the whole
        // evaluation that replicate's.
        let w = e.replicates.iter().map(|r| r.worst_progress);
        let worst_progress = match how {
            _ if !e.stable || e.replicates.is_empty() => nominal,
            Aggregate::Median => modevo_stats::median(&w.collect::<Vec<_>>()),
            Aggregate::Worst => w.fold(f64::INFINITY, f64::min),
        };
        EngineResult {
            dis: e.dis,
            rem: e.rem,
            worst_progress,
            heading_deg: e.direction[1].atan2(e.direction[0]).to_degrees(),
            stable: e.stable,
            note: e.note.clone(),
            wall_s: e.wall_time_s,
        }
    }
}

/// The two engines compared: the reference (whose robots these are, usually) and the other.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Engines {
    pub reference: Engine,
    pub other: Engine,
}

impl Engines {
    /// MuJoCo 2.2 against Rapier, the comparison of the paper's engine with the
    /// independent one.
    pub const MUJOCO_RAPIER: Engines = Engines {
        reference: Engine::Mujoco,
        other: Engine::Rapier,
    };

    /// The config's engine against Rapier, or against MuJoCo 2.2 when the config's engine
    /// is Rapier.
    pub fn against_default(reference: Engine) -> Engines {
        let other = if reference == Engine::Rapier {
            Engine::Mujoco
        } else {
            Engine::Rapier
        };
        Engines { reference, other }
    }

    /// What users read: the engine name and its library's version ("mujoco-4 4.2.0").
    pub fn titles(&self) -> [String; 2] {
        [self.reference, self.other].map(title)
    }
}

/// An engine's name and exact version, for tables and plots.
pub fn title(e: Engine) -> String {
    match e.version() {
        Ok(v) => format!("{} {v}", e.name()),
        Err(_) => e.name().to_owned(),
    }
}

/// One distinct robot in both engines.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The label of the first genome that grows this robot.
    pub label: String,
    /// The labels of the other genomes that grow the same robot (body and controllers):
    /// they would give the same results in every engine, so they are evaluated once and
    /// counted once.
    pub copies: Vec<String>,
    pub modules: usize,
    pub joints: usize,
    pub reference: EngineResult,
    pub other: EngineResult,
    /// Forward progress of every failure run, per engine (reference, other; joint order).
    #[serde(skip)]
    pub progress: [Vec<f64>; 2],
}

impl Row {
    pub fn stable(&self) -> bool {
        self.reference.stable && self.other.stable
    }
    /// The other engine's dis over the reference's.
    pub fn dis_ratio(&self) -> f64 {
        self.other.dis / self.reference.dis
    }
    pub fn rem_ratio(&self) -> f64 {
        self.other.rem / self.reference.rem
    }
    /// |heading difference| in [0°, 180°].
    pub fn heading_diff_deg(&self) -> f64 {
        let d = (self.other.heading_deg - self.reference.heading_deg).rem_euclid(360.0);
        d.min(360.0 - d)
    }
}

/// The comparison of a set of robots (NaN-free: undefined statistics are `None`). Every
/// count and statistic is over distinct robots.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// The engines' names, reference first ("mujoco-4", "rapier").
    pub engines: [String; 2],
    /// Their libraries' exact versions, in the same order.
    pub versions: [String; 2],
    /// Genomes given, copies included.
    pub genomes: usize,
    /// Distinct robots among them: what every number below counts.
    pub robots: usize,
    /// Robots stable in both engines: every statistic below is over these.
    pub stable_both: usize,
    pub unstable_reference: usize,
    pub unstable_other: usize,
    /// Spearman rank correlation of dis between the engines.
    pub spearman_dis: Option<f64>,
    pub spearman_rem: Option<f64>,
    /// Spearman rank correlation of the worst failure progress.
    pub spearman_worst_progress: Option<f64>,
    /// Fraction of robots whose intact headings differ by at most 45°.
    pub heading_agreement: Option<f64>,
    /// The same over robots that move at least `MOVING` m in both engines, and their count.
    pub heading_agreement_moving: Option<f64>,
    pub moving_both: usize,
    /// Fraction of (robot, failed joint) runs whose progress has the same sign in both.
    pub progress_sign_agreement: Option<f64>,
    /// Spearman ρ of the progress of every (robot, failed joint) run, pooled (the nominal
    /// runs): whether the engines agree run by run, where the worst-progress ρ above
    /// only sees each robot's minimum (docs/notes/crossval.md, "What limits the damaged runs'
    /// agreement").
    pub spearman_failure_progress: Option<f64>,
    pub median_dis_reference: Option<f64>,
    pub median_dis_other: Option<f64>,
    pub median_rem_reference: Option<f64>,
    pub median_rem_other: Option<f64>,
    /// Median over robots of the other engine's dis / the reference's.
    pub median_dis_ratio: Option<f64>,
    pub median_rem_ratio: Option<f64>,
    /// Robots that walk (dis ≥ 0.15 m) in one engine and stand (dis < `MOVING`) in the
    /// other: gaits that belong to an engine, not to the robot.
    pub walk_in_one_only: usize,
    /// Robots with rem below the median in the reference engine ("resilient").
    pub resilient_reference: usize,
    /// Of those, the fraction whose rem in the other engine is also below its median
    /// there (chance ≈ ½).
    pub resilient_kept: Option<f64>,
    /// Summed wall time of all runs per engine (s), and the other's over the reference's.
    pub wall_s_reference: f64,
    pub wall_s_other: f64,
    pub time_ratio: Option<f64>,
}

/// A robot that walks, for `Summary::walk_in_one_only` (m).
pub const WALKS: f64 = 0.15;

/// The distinct robots of `robots` (equal `sim_key`, first one kept) with their labels and
/// the labels of their copies.
pub fn distinct<'r>(
    robots: &'r [Robot],
    labels: &[String],
) -> Vec<(&'r Robot, String, Vec<String>)> {
    let mut seen: HashMap<SimKey, usize> = HashMap::new();
    let mut out: Vec<(&Robot, String, Vec<String>)> = Vec::new();
    for (r, label) in robots.iter().zip(labels) {
        match seen.get(&r.sim_key()) {
            Some(&k) => out[k].2.push(label.clone()),
            None => {
                seen.insert(r.sim_key(), out.len());
                out.push((r, label.clone(), vec![]));
            }
        }
    }
    out
}

/// Evaluates the distinct robots of `robots` in both engines (each in parallel on the
/// current rayon pool): one row per distinct robot, in the order of their first copies.
pub fn cross_evaluate(
    robots: &[Robot],
    labels: &[String],
    p: &Protocol,
    engines: Engines,
) -> Vec<Row> {
    let unique = distinct(robots, labels);
    let once: Vec<Robot> = unique.iter().map(|(r, _, _)| (*r).clone()).collect();
    let a = evaluate(&engines.reference.backend(), &once, p);
    let b = evaluate(&engines.other.backend(), &once, p);
    unique
        .into_iter()
        .zip(a.iter().zip(&b))
        .map(|((r, label, copies), (a, b))| Row {
            label,
            copies,
            modules: r.body.modules.len(),
            joints: r.body.joints.len(),
            reference: EngineResult::of(a, p.eval.aggregate),
            other: EngineResult::of(b, p.eval.aggregate),
            progress: [
                a.failures.iter().map(|f| f.progress).collect(),
                b.failures.iter().map(|f| f.progress).collect(),
            ],
        })
        .collect()
}

/// Ranks 1..n, ties sharing their mean rank.
fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && x[idx[j + 1]] == x[idx[i]] {
            j += 1;
        }
        let mean = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = mean;
        }
        i = j + 1;
    }
    r
}

fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// Spearman's rank correlation (ties get mean ranks); `None` below 3 pairs or when one side
/// is constant.
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    if x.len() != y.len() || x.len() < 3 {
        return None;
    }
    pearson(&ranks(x), &ranks(y))
}

/// Median (mean of the two middle values for an even count); None for no values.
pub fn median(x: &[f64]) -> Option<f64> {
    (!x.is_empty()).then(|| modevo_stats::median(x))
}

fn fraction(hits: usize, of: usize) -> Option<f64> {
    (of > 0).then(|| hits as f64 / of as f64)
}

/// Compares the engines over `rows` (distinct robots, as `cross_evaluate` gives them).
pub fn summarise(rows: &[Row], engines: Engines) -> Summary {
    let ok: Vec<&Row> = rows.iter().filter(|r| r.stable()).collect();
    let col = |f: &dyn Fn(&Row) -> f64| ok.iter().map(|r| f(r)).collect::<Vec<f64>>();
    let (dis_a, dis_b) = (col(&|r| r.reference.dis), col(&|r| r.other.dis));
    let (rem_a, rem_b) = (col(&|r| r.reference.rem), col(&|r| r.other.rem));
    let (wp_a, wp_b) = (
        col(&|r| r.reference.worst_progress),
        col(&|r| r.other.worst_progress),
    );
    let agree = |r: &&&Row| r.heading_diff_deg() <= HEADING_TOLERANCE_DEG;
    let moving: Vec<&Row> = ok
        .iter()
        .copied()
        .filter(|r| r.reference.dis >= MOVING && r.other.dis >= MOVING)
        .collect();
    let one_only = |a: f64, b: f64| a >= WALKS && b < MOVING;
    let walk_in_one_only = ok
        .iter()
        .filter(|r| {
            one_only(r.reference.dis, r.other.dis) || one_only(r.other.dis, r.reference.dis)
        })
        .count();
    let (mut same_sign, mut failure_runs) = (0, 0);
    let (mut runs_a, mut runs_b) = (vec![], vec![]);
    for r in &ok {
        for (a, b) in r.progress[0].iter().zip(&r.progress[1]) {
            failure_runs += 1;
            same_sign += usize::from((*a >= 0.0) == (*b >= 0.0));
            runs_a.push(*a);
            runs_b.push(*b);
        }
    }
    let (med_a, med_b) = (median(&rem_a), median(&rem_b));
    let resilient: Vec<&Row> = match med_a {
        Some(m) => ok.iter().copied().filter(|r| r.reference.rem < m).collect(),
        None => vec![],
    };
    let kept = match med_b {
        Some(m) => resilient.iter().filter(|r| r.other.rem < m).count(),
        None => 0,
    };
    let finite = |v: Vec<f64>| v.into_iter().filter(|x| x.is_finite()).collect::<Vec<_>>();
    let wall_a: f64 = rows.iter().map(|r| r.reference.wall_s).sum();
    let wall_b: f64 = rows.iter().map(|r| r.other.wall_s).sum();
    let version = |e: Engine| e.version().unwrap_or_else(|e| e.to_string());
    Summary {
        engines: [engines.reference.name().into(), engines.other.name().into()],
        versions: [version(engines.reference), version(engines.other)],
        genomes: rows.iter().map(|r| 1 + r.copies.len()).sum(),
        robots: rows.len(),
        stable_both: ok.len(),
        unstable_reference: rows.iter().filter(|r| !r.reference.stable).count(),
        unstable_other: rows.iter().filter(|r| !r.other.stable).count(),
        spearman_dis: spearman(&dis_a, &dis_b),
        spearman_rem: spearman(&rem_a, &rem_b),
        spearman_worst_progress: spearman(&wp_a, &wp_b),
        heading_agreement: fraction(ok.iter().filter(agree).count(), ok.len()),
        heading_agreement_moving: fraction(moving.iter().filter(agree).count(), moving.len()),
        moving_both: moving.len(),
        progress_sign_agreement: fraction(same_sign, failure_runs),
        spearman_failure_progress: spearman(&runs_a, &runs_b),
        median_dis_reference: median(&dis_a),
        median_dis_other: median(&dis_b),
        median_rem_reference: med_a,
        median_rem_other: med_b,
        median_dis_ratio: median(&finite(col(&|r| r.dis_ratio()))),
        median_rem_ratio: median(&finite(col(&|r| r.rem_ratio()))),
        walk_in_one_only,
        resilient_reference: resilient.len(),
        resilient_kept: fraction(kept, resilient.len()),
        wall_s_reference: wall_a,
        wall_s_other: wall_b,
        time_ratio: (wall_a > 0.0).then(|| wall_b / wall_a),
    }
}

/// The per-robot table (CSV, one header line; `_reference` and `_other` columns are the
/// engines of the summary, in that order; `copies` counts the other genomes that grow the
/// same robot).
pub fn rows_csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "robot,copies,modules,joints,stable_reference,stable_other,dis_reference,dis_other,\
         dis_ratio,rem_reference,rem_other,rem_ratio,worst_progress_reference,\
         worst_progress_other,heading_reference_deg,heading_other_deg,heading_diff_deg\n",
    );
    for r in rows {
        let (a, b) = (&r.reference, &r.other);
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.label,
            r.copies.len(),
            r.modules,
            r.joints,
            a.stable,
            b.stable,
            a.dis,
            b.dis,
            r.dis_ratio(),
            a.rem,
            b.rem,
            r.rem_ratio(),
            a.worst_progress,
            b.worst_progress,
            a.heading_deg,
            b.heading_deg,
            r.heading_diff_deg()
        );
    }
    s
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "n/a".into(), |v| format!("{v:.digits$}"))
}

fn pct(x: Option<f64>) -> String {
    x.map_or_else(|| "n/a".into(), |v| format!("{:.0}%", 100.0 * v))
}

/// The summary as plain text lines (for the terminal and the Markdown file).
pub fn summary_lines(s: &Summary) -> Vec<String> {
    let [a, b] = [0, 1].map(|k| format!("{} {}", s.engines[k], s.versions[k]));
    vec![
        format!("engines: {a} (reference) against {b}"),
        format!(
            "{} distinct robots (of {} genomes), {} stable in both (unstable: {} in {}, {} in {})",
            s.robots,
            s.genomes,
            s.stable_both,
            s.unstable_reference,
            s.engines[0],
            s.unstable_other,
            s.engines[1]
        ),
        format!(
            "Spearman ρ: dis {}, rem {}, worst failure progress {}",
            opt(s.spearman_dis, 3),
            opt(s.spearman_rem, 3),
            opt(s.spearman_worst_progress, 3)
        ),
        format!(
            "intact heading within {HEADING_TOLERANCE_DEG}°: {} of robots; {} of the {} that move ≥ {MOVING} m in both",
            pct(s.heading_agreement),
            pct(s.heading_agreement_moving),
            s.moving_both
        ),
        format!(
            "failure runs: progress of the same sign {}, Spearman ρ of progress run by run {}",
            pct(s.progress_sign_agreement),
            opt(s.spearman_failure_progress, 3)
        ),
        format!(
            "median dis: {} {} m, {} {} m (median ratio {}/{} {})",
            s.engines[0],
            opt(s.median_dis_reference, 3),
            s.engines[1],
            opt(s.median_dis_other, 3),
            s.engines[1],
            s.engines[0],
            opt(s.median_dis_ratio, 2)
        ),
        format!(
            "median rem: {} {} m, {} {} m (median ratio {})",
            s.engines[0],
            opt(s.median_rem_reference, 3),
            s.engines[1],
            opt(s.median_rem_other, 3),
            opt(s.median_rem_ratio, 2)
        ),
        format!(
            "walk (dis ≥ {WALKS} m) in one engine and stand (< {MOVING} m) in the other: {} robots",
            s.walk_in_one_only
        ),
        format!(
            "resilient (rem below the median): {} robots in {}, {} of them also in {} (chance ≈ 50%)",
            s.resilient_reference,
            s.engines[0],
            pct(s.resilient_kept),
            s.engines[1]
        ),
        format!(
            "wall time of all runs: {} {:.1} s, {} {:.1} s (×{})",
            s.engines[0],
            s.wall_s_reference,
            s.engines[1],
            s.wall_s_other,
            opt(s.time_ratio, 2)
        ),
    ]
}

/// The summary and the table as Markdown.
pub fn markdown(source: &str, s: &Summary, rows: &[Row]) -> String {
    let [a, b] = &s.engines;
    let mut md = format!("# Cross-validation: {a} against {b}\n\nRobots: {source}\n\n");
    for l in summary_lines(s) {
        let _ = writeln!(md, "- {l}");
    }
    let _ = write!(
        md,
        "\n| robot | copies | modules | joints | dis {a} | dis {b} | rem {a} | rem {b} | \
         worst progress {a} | worst progress {b} | heading {a} | heading {b} |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let (x, y) = (&r.reference, &r.other);
        let flag = |e: &EngineResult| if e.stable { "" } else { " (unstable)" };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {:.3}{} | {:.3}{} | {:.3} | {:.3} | {:.3} | {:.3} | {:.0}° | {:.0}° |",
            r.label,
            r.copies.len(),
            r.modules,
            r.joints,
            x.dis,
            flag(x),
            y.dis,
            flag(y),
            x.rem,
            y.rem,
            x.worst_progress,
            y.worst_progress,
            x.heading_deg,
            y.heading_deg
        );
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_of_monotone_and_reversed_and_tied_data() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(spearman(&x, &[10.0, 20.0, 30.0, 40.0, 50.0]), Some(1.0));
        assert_eq!(spearman(&x, &[1.0, 4.0, 9.0, 16.0, 25.0]), Some(1.0));
        let r = spearman(&x, &[5.0, 4.0, 3.0, 2.0, 1.0]).unwrap();
        assert!((r + 1.0).abs() < 1e-12);
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
        assert_eq!(spearman(&x, &[1.0; 5]), None);
        assert_eq!(spearman(&x[..2], &x[..2]), None);
        // scipy.stats.spearmanr([1,2,3,4,5], [2,1,4,3,5]) = 0.8
        let r = spearman(&x, &[2.0, 1.0, 4.0, 3.0, 5.0]).unwrap();
        assert!((r - 0.8).abs() < 1e-12);
    }

    #[test]
    fn medians_and_headings() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&[]), None);
        let e = |heading: f64| EngineResult {
            dis: 1.0,
            rem: 1.0,
            worst_progress: 0.0,
            heading_deg: heading,
            stable: true,
            note: None,
            wall_s: 0.0,
        };
        let row = |a: f64, b: f64| Row {
            label: String::new(),
            copies: vec![],
            modules: 1,
            joints: 0,
            reference: e(a),
            other: e(b),
            progress: [vec![], vec![]],
        };
        assert!((row(170.0, -170.0).heading_diff_deg() - 20.0).abs() < 1e-9);
        assert!((row(-90.0, 90.0).heading_diff_deg() - 180.0).abs() < 1e-9);
        assert!((row(10.0, 50.0).heading_diff_deg() - 40.0).abs() < 1e-9);
    }

    #[test]
    fn failure_runs_are_compared_run_by_run_as_well_as_by_their_minimum() {
        // Three robots whose failure runs agree one for one, but whose minima (one near-zero
        // run each, a few millimetres apart) the engines order the other way round.
        let e = |progress: &[f64]| EngineResult {
            dis: 1.0,
            rem: 1.0,
            worst_progress: progress.iter().copied().fold(f64::INFINITY, f64::min),
            heading_deg: 0.0,
            stable: true,
            note: None,
            wall_s: 0.0,
        };
        let row = |m: Vec<f64>, r: Vec<f64>| Row {
            label: String::new(),
            copies: vec![],
            modules: 3,
            joints: 2,
            reference: e(&m),
            other: e(&r),
            progress: [m, r],
        };
        let rows = [
            row(vec![0.001, 0.5], vec![0.003, 0.5]),
            row(vec![0.002, 0.3], vec![0.002, 0.3]),
            row(vec![0.003, 0.1], vec![0.001, 0.1]),
        ];
        let s = summarise(&rows, Engines::MUJOCO_RAPIER);
        assert!((s.spearman_worst_progress.unwrap() + 1.0).abs() < 1e-12);
        // Pooled: the three near-zero runs reverse, the three others agree.
        let pooled = s.spearman_failure_progress.unwrap();
        let expected = spearman(
            &[0.001, 0.5, 0.002, 0.3, 0.003, 0.1],
            &[0.003, 0.5, 0.002, 0.3, 0.001, 0.1],
        )
        .unwrap();
        assert_eq!(pooled, expected);
        assert!(pooled > 0.7, "{pooled}");
        assert_eq!(s.progress_sign_agreement, Some(1.0));
    }
}
