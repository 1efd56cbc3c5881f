//! Cross-validation (docs/notes/crossval.md): the same robots, controllers and protocol evaluated
//! in MuJoCo and in Rapier, compared statistically — ranks, headings, resilience — since
//! trajectories of two engines never agree step by step.

pub mod plot;

use crate::eval::{evaluate, Aggregate, Evaluation, Protocol, Robot};
use modevo_sim::Engine;
use serde::Serialize;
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

/// One robot in both engines.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    pub label: String,
    pub modules: usize,
    pub joints: usize,
    pub mujoco: EngineResult,
    pub rapier: EngineResult,
    /// Forward progress of every failure run, per engine (joint order).
    #[serde(skip)]
    pub progress: [Vec<f64>; 2],
}

impl Row {
    pub fn stable(&self) -> bool {
        self.mujoco.stable && self.rapier.stable
    }
    /// Rapier's dis over MuJoCo's.
    pub fn dis_ratio(&self) -> f64 {
        self.rapier.dis / self.mujoco.dis
    }
    pub fn rem_ratio(&self) -> f64 {
        self.rapier.rem / self.mujoco.rem
    }
    /// |heading difference| in [0°, 180°].
    pub fn heading_diff_deg(&self) -> f64 {
        let d = (self.rapier.heading_deg - self.mujoco.heading_deg).rem_euclid(360.0);
        d.min(360.0 - d)
    }
}

/// The comparison of a set of robots (NaN-free: undefined statistics are `None`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub robots: usize,
    /// Robots stable in both engines: every statistic below is over these.
    pub stable_both: usize,
    pub unstable_mujoco: usize,
    pub unstable_rapier: usize,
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
    pub median_dis_mujoco: Option<f64>,
    pub median_dis_rapier: Option<f64>,
    pub median_rem_mujoco: Option<f64>,
    pub median_rem_rapier: Option<f64>,
    /// Median over robots of Rapier's dis / MuJoCo's.
    pub median_dis_ratio: Option<f64>,
    pub median_rem_ratio: Option<f64>,
    /// Robots with rem below the front's median in MuJoCo ("resilient").
    pub resilient_mujoco: usize,
    /// Of those, the fraction whose Rapier rem is also below Rapier's median (chance ≈ ½).
    pub resilient_kept: Option<f64>,
    /// Summed wall time of all runs per engine (s), and Rapier's over MuJoCo's.
    pub wall_s_mujoco: f64,
    pub wall_s_rapier: f64,
    pub rapier_time_ratio: Option<f64>,
}

/// Evaluates `robots` in both engines (each in parallel on the current rayon pool).
pub fn cross_evaluate(robots: &[Robot], labels: &[String], p: &Protocol) -> Vec<Row> {
    let mj = evaluate(&Engine::Mujoco.backend(), robots, p);
    let ra = evaluate(&Engine::Rapier.backend(), robots, p);
    robots
        .iter()
        .zip(labels)
        .zip(mj.iter().zip(&ra))
        .map(|((r, label), (a, b))| Row {
            label: label.clone(),
            modules: r.body.modules.len(),
            joints: r.body.joints.len(),
            mujoco: EngineResult::of(a, p.eval.aggregate),
            rapier: EngineResult::of(b, p.eval.aggregate),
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

/// Compares the engines over `rows`.
pub fn summarise(rows: &[Row]) -> Summary {
    let ok: Vec<&Row> = rows.iter().filter(|r| r.stable()).collect();
    let col = |f: &dyn Fn(&Row) -> f64| ok.iter().map(|r| f(r)).collect::<Vec<f64>>();
    let (dis_m, dis_r) = (col(&|r| r.mujoco.dis), col(&|r| r.rapier.dis));
    let (rem_m, rem_r) = (col(&|r| r.mujoco.rem), col(&|r| r.rapier.rem));
    let (wp_m, wp_r) = (
        col(&|r| r.mujoco.worst_progress),
        col(&|r| r.rapier.worst_progress),
    );
    let agree = |r: &&&Row| r.heading_diff_deg() <= HEADING_TOLERANCE_DEG;
    let moving: Vec<&Row> = ok
        .iter()
        .copied()
        .filter(|r| r.mujoco.dis >= MOVING && r.rapier.dis >= MOVING)
        .collect();
    let (mut same_sign, mut failure_runs) = (0, 0);
    let (mut runs_m, mut runs_r) = (vec![], vec![]);
    for r in &ok {
        for (a, b) in r.progress[0].iter().zip(&r.progress[1]) {
            failure_runs += 1;
            same_sign += usize::from((*a >= 0.0) == (*b >= 0.0));
            runs_m.push(*a);
            runs_r.push(*b);
        }
    }
    let (med_m, med_r) = (median(&rem_m), median(&rem_r));
    let resilient: Vec<&Row> = match med_m {
        Some(m) => ok.iter().copied().filter(|r| r.mujoco.rem < m).collect(),
        None => vec![],
    };
    let kept = match med_r {
        Some(m) => resilient.iter().filter(|r| r.rapier.rem < m).count(),
        None => 0,
    };
    let finite = |v: Vec<f64>| v.into_iter().filter(|x| x.is_finite()).collect::<Vec<_>>();
    let wall_m: f64 = rows.iter().map(|r| r.mujoco.wall_s).sum();
    let wall_r: f64 = rows.iter().map(|r| r.rapier.wall_s).sum();
    Summary {
        robots: rows.len(),
        stable_both: ok.len(),
        unstable_mujoco: rows.iter().filter(|r| !r.mujoco.stable).count(),
        unstable_rapier: rows.iter().filter(|r| !r.rapier.stable).count(),
        spearman_dis: spearman(&dis_m, &dis_r),
        spearman_rem: spearman(&rem_m, &rem_r),
        spearman_worst_progress: spearman(&wp_m, &wp_r),
        heading_agreement: fraction(ok.iter().filter(agree).count(), ok.len()),
        heading_agreement_moving: fraction(moving.iter().filter(agree).count(), moving.len()),
        moving_both: moving.len(),
        progress_sign_agreement: fraction(same_sign, failure_runs),
        spearman_failure_progress: spearman(&runs_m, &runs_r),
        median_dis_mujoco: median(&dis_m),
        median_dis_rapier: median(&dis_r),
        median_rem_mujoco: med_m,
        median_rem_rapier: med_r,
        median_dis_ratio: median(&finite(col(&|r| r.dis_ratio()))),
        median_rem_ratio: median(&finite(col(&|r| r.rem_ratio()))),
        resilient_mujoco: resilient.len(),
        resilient_kept: fraction(kept, resilient.len()),
        wall_s_mujoco: wall_m,
        wall_s_rapier: wall_r,
        rapier_time_ratio: (wall_m > 0.0).then(|| wall_r / wall_m),
    }
}

/// The per-robot table (CSV, one header line).
pub fn rows_csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "robot,modules,joints,stable_mujoco,stable_rapier,dis_mujoco,dis_rapier,dis_ratio,\
         rem_mujoco,rem_rapier,rem_ratio,worst_progress_mujoco,worst_progress_rapier,\
         heading_mujoco_deg,heading_rapier_deg,heading_diff_deg\n",
    );
    for r in rows {
        let (m, a) = (&r.mujoco, &r.rapier);
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.label,
            r.modules,
            r.joints,
            m.stable,
            a.stable,
            m.dis,
            a.dis,
            r.dis_ratio(),
            m.rem,
            a.rem,
            r.rem_ratio(),
            m.worst_progress,
            a.worst_progress,
            m.heading_deg,
            a.heading_deg,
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
    vec![
        format!(
            "{} robots, {} stable in both (unstable: {} in MuJoCo, {} in Rapier)",
            s.robots, s.stable_both, s.unstable_mujoco, s.unstable_rapier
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
            "median dis: MuJoCo {} m, Rapier {} m (median ratio Rapier/MuJoCo {})",
            opt(s.median_dis_mujoco, 3),
            opt(s.median_dis_rapier, 3),
            opt(s.median_dis_ratio, 2)
        ),
        format!(
            "median rem: MuJoCo {} m, Rapier {} m (median ratio {})",
            opt(s.median_rem_mujoco, 3),
            opt(s.median_rem_rapier, 3),
            opt(s.median_rem_ratio, 2)
        ),
        format!(
            "resilient (rem below the median): {} robots in MuJoCo, {} of them also in Rapier (chance ≈ 50%)",
            s.resilient_mujoco,
            pct(s.resilient_kept)
        ),
        format!(
            "wall time of all runs: MuJoCo {:.1} s, Rapier {:.1} s (×{})",
            s.wall_s_mujoco,
            s.wall_s_rapier,
            opt(s.rapier_time_ratio, 2)
        ),
    ]
}

/// The summary and the table as Markdown.
pub fn markdown(source: &str, s: &Summary, rows: &[Row]) -> String {
    let mut md = format!("# Cross-validation: MuJoCo vs Rapier\n\nRobots: {source}\n\n");
    for l in summary_lines(s) {
        let _ = writeln!(md, "- {l}");
    }
    md.push_str(
        "\n| robot | modules | joints | dis MuJoCo | dis Rapier | rem MuJoCo | rem Rapier | \
         worst progress MuJoCo | worst progress Rapier | heading MuJoCo | heading Rapier |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let (m, a) = (&r.mujoco, &r.rapier);
        let flag = |e: &EngineResult| if e.stable { "" } else { " (unstable)" };
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.3}{} | {:.3}{} | {:.3} | {:.3} | {:.3} | {:.3} | {:.0}° | {:.0}° |",
            r.label,
            r.modules,
            r.joints,
            m.dis,
            flag(m),
            a.dis,
            flag(a),
            m.rem,
            a.rem,
            m.worst_progress,
            a.worst_progress,
            m.heading_deg,
            a.heading_deg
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
            modules: 1,
            joints: 0,
            mujoco: e(a),
            rapier: e(b),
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
            modules: 3,
            joints: 2,
            mujoco: e(&m),
            rapier: e(&r),
            progress: [m, r],
        };
        let rows = [
            row(vec![0.001, 0.5], vec![0.003, 0.5]),
            row(vec![0.002, 0.3], vec![0.002, 0.3]),
            row(vec![0.003, 0.1], vec![0.001, 0.1]),
        ];
        let s = summarise(&rows);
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
