//! The report's tables: per run, the extremes of the last first front and the check of the
//! paper's reading of Fig. 4 (§4).

use super::run_data::{FrontRobot, RunData};
use modevo_stats::bands::median;
use serde::Serialize;

/// The intact distances (m) of the paper's reading: "robots that travel from 20 cm to
/// 40 cm, when damaged, have the capacity to maintain the same direction of locomotion and
/// almost can achieve half the distance in the same period of time" (§4, Fig. 4).
pub const MID_RANGE: (f64, f64) = (0.20, 0.40);

/// One front robot as the tables show it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotRow {
    pub index: usize,
    pub dis: f64,
    pub rem: f64,
    pub worst_progress: f64,
}

impl From<&FrontRobot> for RobotRow {
    fn from(r: &FrontRobot) -> Self {
        RobotRow {
            index: r.index,
            dis: r.dis,
            rem: r.rem,
            worst_progress: r.worst_progress,
        }
    }
}

/// The stable robots of a front with clones counted once (the first kept): front members
/// with the same dis and rem, bit for bit, are copies of one robot — an unchanged offspring,
/// or a variant whose change is not expressed — and a converged front can hold 80 copies
/// of a few robots.
pub fn distinct(front: &[FrontRobot]) -> Vec<&FrontRobot> {
    let mut seen = std::collections::HashSet::new();
    front
        .iter()
        .filter(|r| r.stable && seen.insert((r.dis.to_bits(), r.rem.to_bits())))
        .collect()
}

/// The paper's reading checked on front robots with dis in [`MID_RANGE`] (pass
/// [`distinct`] robots, so that clones do not count several times).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct PaperCheck {
    /// Front robots with 0.20 ≤ dis ≤ 0.40 m.
    pub n: usize,
    /// Of those, the ones whose worst-failure forward progress is > 0 (every single-joint
    /// failure still moves them forward along the intact direction).
    pub kept_direction: usize,
    /// Median of worst progress / dis over those robots ("about half" in the paper).
    pub median_ratio: Option<f64>,
}

impl PaperCheck {
    /// Checks the robots (stable ones only).
    pub fn of<'a>(robots: impl IntoIterator<Item = &'a FrontRobot>) -> PaperCheck {
        let mid: Vec<&FrontRobot> = robots
            .into_iter()
            .filter(|r| r.stable && r.dis >= MID_RANGE.0 && r.dis <= MID_RANGE.1)
            .collect();
        let ratios: Vec<f64> = mid.iter().map(|r| r.worst_progress / r.dis).collect();
        PaperCheck {
            n: mid.len(),
            kept_direction: mid.iter().filter(|r| r.worst_progress > 0.0).count(),
            median_ratio: median(&ratios),
        }
    }

    /// Fraction that kept their direction (None when there is no robot in the range).
    pub fn fraction_kept(&self) -> Option<f64> {
        (self.n > 0).then(|| self.kept_direction as f64 / self.n as f64)
    }
}

/// One row of the summary table.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    pub run: String,
    pub experiment: String,
    pub seed: u64,
    pub generation: usize,
    pub evaluations: u64,
    pub hypervolume: f64,
    /// Stable robots in the last first front.
    pub front_size: usize,
    /// Of those, distinct robots (clones counted once, [`distinct`]).
    pub front_distinct: usize,
    /// The front's fastest robot (max dis).
    pub fastest: Option<RobotRow>,
    /// The front's most resilient robot (min rem).
    pub most_resilient: Option<RobotRow>,
    pub check: PaperCheck,
}

/// The stable robots of a front with the largest dis and the smallest rem (first wins ties).
pub fn extremes(front: &[FrontRobot]) -> (Option<&FrontRobot>, Option<&FrontRobot>) {
    let stable = || front.iter().filter(|r| r.stable);
    let fastest = stable().fold(None, |b: Option<&FrontRobot>, r| match b {
        Some(b) if b.dis >= r.dis => Some(b),
        _ => Some(r),
    });
    let resilient = stable().fold(None, |b: Option<&FrontRobot>, r| match b {
        Some(b) if b.rem <= r.rem => Some(b),
        _ => Some(r),
    });
    (fastest, resilient)
}

impl RunSummary {
    pub fn of(run: &RunData) -> RunSummary {
        let last = run.last();
        let (fastest, resilient) = extremes(&run.front);
        RunSummary {
            run: run.label.clone(),
            experiment: run.info.experiment.clone(),
            seed: run.info.seed,
            generation: last.generation,
            evaluations: last.evaluations,
            hypervolume: last.hypervolume,
            front_size: run.front.iter().filter(|r| r.stable).count(),
            front_distinct: distinct(&run.front).len(),
            fastest: fastest.map(RobotRow::from),
            most_resilient: resilient.map(RobotRow::from),
            check: PaperCheck::of(distinct(&run.front)),
        }
    }
}

/// Header of `summary.csv`.
pub const SUMMARY_CSV_HEADER: &str =
    "run,experiment,seed,generation,evaluations,hypervolume,front_size,front_distinct,\
fastest_index,fastest_dis,fastest_rem,fastest_worst_progress,\
resilient_index,resilient_dis,resilient_rem,resilient_worst_progress,\
mid_n,mid_kept_direction,mid_fraction_kept,mid_median_ratio";

fn opt(x: Option<f64>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

fn robot_csv(r: &Option<RobotRow>) -> String {
    match r {
        Some(r) => format!("{},{},{},{}", r.index, r.dis, r.rem, r.worst_progress),
        None => ",,,".into(),
    }
}

/// `summary.csv`: one row per run, then the pooled check over all runs (`run` = `all`;
/// only its check columns are filled).
pub fn summary_csv(rows: &[RunSummary], pooled: &PaperCheck) -> String {
    let mut s = format!("{SUMMARY_CSV_HEADER}\n");
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            csv_field(&r.run),
            csv_field(&r.experiment),
            r.seed,
            r.generation,
            r.evaluations,
            r.hypervolume,
            r.front_size,
            r.front_distinct,
            robot_csv(&r.fastest),
            robot_csv(&r.most_resilient),
            r.check.n,
            r.check.kept_direction,
            opt(r.check.fraction_kept()),
            opt(r.check.median_ratio),
        ));
    }
    s.push_str(&format!(
        "all,,,,,,,,,,,,,,,,{},{},{},{}\n",
        pooled.n,
        pooled.kept_direction,
        opt(pooled.fraction_kept()),
        opt(pooled.median_ratio)
    ));
    s
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

fn m(x: f64) -> String {
    format!("{x:.3}")
}

fn pct(c: &PaperCheck) -> String {
    c.fraction_kept()
        .map(|f| format!("{}/{} ({:.0} %)", c.kept_direction, c.n, 100.0 * f))
        .unwrap_or_else(|| "–".into())
}

/// The Markdown table of the runs (one row per run and a pooled row).
pub fn summary_table_md(rows: &[RunSummary], pooled: &PaperCheck) -> String {
    let mut s = String::from(
        "| run | gen. | HV | front (distinct) | fastest: dis (m) | its rem (m) | its worst progress (m) \
         | most resilient: rem (m) | its dis (m) | its worst progress (m) \
         | dis 0.2–0.4 m: kept direction | median progress / dis |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    let robot =
        |r: &Option<RobotRow>, first: fn(&RobotRow) -> f64, second: fn(&RobotRow) -> f64| match r {
            Some(r) => format!(
                "{} | {} | {}",
                m(first(r)),
                m(second(r)),
                m(r.worst_progress)
            ),
            None => "– | – | –".into(),
        };
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {:.4} | {} ({}) | {} | {} | {} | {} |\n",
            r.run.replace('|', "\\|"),
            r.generation,
            r.hypervolume,
            r.front_size,
            r.front_distinct,
            robot(&r.fastest, |r| r.dis, |r| r.rem),
            robot(&r.most_resilient, |r| r.rem, |r| r.dis),
            pct(&r.check),
            r.check
                .median_ratio
                .map(|x| format!("{x:.2}"))
                .unwrap_or_else(|| "–".into()),
        ));
    }
    s.push_str(&format!(
        "| **all runs** | | | {} ({}) | | | | | | | {} | {} |\n",
        rows.iter().map(|r| r.front_size).sum::<usize>(),
        rows.iter().map(|r| r.front_distinct).sum::<usize>(),
        pct(pooled),
        pooled
            .median_ratio
            .map(|x| format!("{x:.2}"))
            .unwrap_or_else(|| "–".into()),
    ));
    s
}

/// A sentence reading the pooled check against the paper's claim.
/// The edits users accepted in the runs' records (`resume --accept-edits`) and the
/// sealing of older folders, as a Markdown section; `None` when there are none.
pub fn amendments_md(runs: &[RunData]) -> Option<String> {
    let lines: Vec<String> = runs
        .iter()
        .flat_map(|r| {
            r.info
                .amendments
                .iter()
                .map(move |a| format!("- `{}` {}\n", r.label, a.describe()))
        })
        .collect();
    (!lines.is_empty()).then(|| {
        format!(
            "\n## Records amended\n\nThese runs were continued after their records were \
             edited (`modevo resume --accept-edits`) or sealed from an older folder:\n\n{}",
            lines.concat()
        )
    })
}

pub fn paper_reading(pooled: &PaperCheck) -> String {
    match (pooled.fraction_kept(), pooled.median_ratio) {
        (Some(f), Some(r)) => format!(
            "On these runs, {} distinct front robot{} travel 0.20–0.40 m intact; {} of them ({:.0} %) keep \
             moving forward along their intact direction under every single-joint failure \
             (worst-failure progress > 0), and the median ratio worst-failure progress / dis is \
             {:.2} (the paper: about 0.5, \"almost half the distance\").",
            pooled.n,
            if pooled.n == 1 { "" } else { "s" },
            pooled.kept_direction,
            100.0 * f,
            r
        ),
        _ => "No stable front robot travels 0.20–0.40 m intact on these runs: the paper's reading \
              cannot be checked here."
            .into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use modevo_model::genome::examples::snake_genome;

    fn robot(index: usize, dis: f64, rem: f64, worst: f64) -> FrontRobot {
        FrontRobot {
            index,
            dis,
            rem,
            worst_progress: worst,
            stable: true,
            genome: snake_genome(),
        }
    }

    #[test]
    fn the_check_counts_only_the_mid_range() {
        let front = vec![
            robot(0, 0.10, 0.9, 0.05),  // too slow
            robot(1, 0.20, 0.9, 0.10),  // ratio 0.5, kept
            robot(2, 0.30, 0.8, -0.03), // ratio -0.1, turned
            robot(3, 0.40, 0.7, 0.30),  // ratio 0.75, kept
            robot(4, 0.70, 1.2, -0.2),  // too fast
        ];
        let c = PaperCheck::of(&front);
        assert_eq!((c.n, c.kept_direction), (3, 2));
        assert!((c.median_ratio.unwrap() - 0.5).abs() < 1e-12);
        assert!((c.fraction_kept().unwrap() - 2.0 / 3.0).abs() < 1e-12);
        assert_eq!(PaperCheck::of(&front[..1]).fraction_kept(), None);
    }

    #[test]
    fn clones_count_once() {
        let mut front = vec![
            robot(0, 0.30, 0.8, 0.10),
            robot(1, 0.30, 0.8, 0.10), // a clone of 0
            robot(2, 0.30, 0.7, -0.05),
            robot(3, 0.25, 0.8, 0.10), // same rem, other dis: another robot
        ];
        front.push(FrontRobot {
            stable: false,
            ..robot(4, 0.35, 0.9, 0.1)
        });
        let d: Vec<usize> = distinct(&front).iter().map(|r| r.index).collect();
        assert_eq!(d, [0, 2, 3]);
        let c = PaperCheck::of(distinct(&front));
        assert_eq!((c.n, c.kept_direction), (3, 2));
        assert_eq!(
            PaperCheck::of(&front).n,
            4,
            "without distinct the clone counts twice"
        );
    }

    #[test]
    fn extremes_skip_unstable_robots() {
        let mut front = vec![robot(0, 0.5, 0.9, 0.1), robot(1, 0.2, 0.6, 0.1)];
        front.push(FrontRobot {
            stable: false,
            ..robot(2, 9.0, 0.0, 0.0)
        });
        let (f, r) = extremes(&front);
        assert_eq!((f.unwrap().index, r.unwrap().index), (0, 1));
        assert_eq!(extremes(&[]).0.map(|r| r.index), None);
    }
}
