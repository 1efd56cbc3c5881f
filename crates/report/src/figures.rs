//! The report's figures (paper Fig. 3a, 3b, 4 and the hypervolume) and their data files.

use super::run_data::RunData;
use super::summary::MID_RANGE;
use modevo_evolve::experiment::GenerationSummary;
use modevo_plot::RGBColor;
use modevo_plot::SeriesLabelPosition;
use modevo_plot::{self as plot, Axes, BandSeries, Bands, Points, Scatter, DAMAGED, INTACT};
use modevo_stats::bands::{bands_per_generation, Band};

/// A per-generation column of `generations.csv` summarised across runs.
#[derive(Clone, Debug)]
pub struct Column {
    /// Column name in `generations.csv` (and in `bands.csv`).
    pub name: &'static str,
    pub bands: Vec<(usize, Band)>,
}

/// Reads one column of a `generations.csv` row.
pub type Getter = fn(&GenerationSummary) -> f64;

/// The columns the figures show, in `bands.csv` order.
pub const COLUMNS: [(&str, Getter); 5] = [
    ("best_dis", |g| g.best_dis),
    ("best_dis_worst_progress", |g| g.best_dis_worst_progress),
    ("best_rem_dis", |g| g.best_rem_dis),
    ("best_rem_worst_progress", |g| g.best_rem_worst_progress),
    ("hypervolume", |g| g.hypervolume),
];

/// Bands across runs of every column in [`COLUMNS`].
pub fn columns(runs: &[RunData]) -> Vec<Column> {
    COLUMNS
        .iter()
        .map(|&(name, get)| {
            let series: Vec<Vec<(usize, f64)>> = runs
                .iter()
                .map(|r| {
                    r.generations
                        .iter()
                        .map(|g| (g.generation, get(g)))
                        .collect()
                })
                .collect();
            Column {
                name,
                bands: bands_per_generation(&series),
            }
        })
        .collect()
}

/// `bands.csv`: long format, one row per (column, generation).
pub fn bands_csv(cols: &[Column]) -> String {
    let mut s = String::from("column,generation,runs,median,q1,q3,min,max\n");
    for c in cols {
        for (g, b) in &c.bands {
            s.push_str(&format!(
                "{},{g},{},{},{},{},{},{}\n",
                c.name, b.n, b.median, b.q1, b.q3, b.min, b.max
            ));
        }
    }
    s
}

/// `fronts.csv`: every robot of every run's last first front (Fig. 4's points).
pub fn fronts_csv(runs: &[RunData]) -> String {
    let mut s = String::from("run,generation,index,dis,rem,worst_progress,stable\n");
    for r in runs {
        for f in &r.front {
            s.push_str(&format!(
                "{},{},{},{},{},{},{}\n",
                r.label,
                r.last().generation,
                f.index,
                f.dis,
                f.rem,
                f.worst_progress,
                f.stable
            ));
        }
    }
    s
}

fn series(cols: &[Column], name: &str, label: &str, color: RGBColor) -> BandSeries {
    let c = cols
        .iter()
        .find(|c| c.name == name)
        .expect("a column of COLUMNS");
    BandSeries {
        label: label.into(),
        color,
        bands: c.bands.iter().map(|(g, b)| (*g as f64, *b)).collect(),
    }
}

fn runs_note(n: usize) -> String {
    if n == 1 {
        "1 run".into()
    } else {
        format!("median over {n} runs")
    }
}

/// Fig. 3a: the fastest robot of each generation (max dis), intact and worst failure.
pub fn fig3a(cols: &[Column], n_runs: usize) -> Bands {
    Bands {
        axes: Axes::new(
            format!(
                "Fig. 3a: fastest robot (max dis) per generation, {}",
                runs_note(n_runs)
            ),
            "generation",
            "distance travelled (m)",
        )
        .integer_x(),
        series: vec![
            series(cols, "best_dis", "intact: distance dis", INTACT),
            series(
                cols,
                "best_dis_worst_progress",
                "worst joint failure: forward progress",
                DAMAGED,
            ),
        ],
        zero_line: true,
        legend_position: Some(SeriesLabelPosition::UpperLeft),
    }
}

/// Fig. 3b: the most resilient robot of each generation (min rem), intact and worst failure.
pub fn fig3b(cols: &[Column], n_runs: usize) -> Bands {
    Bands {
        axes: Axes::new(
            format!(
                "Fig. 3b: most resilient robot (min rem) per generation, {}",
                runs_note(n_runs)
            ),
            "generation",
            "distance travelled (m)",
        )
        .integer_x(),
        series: vec![
            series(cols, "best_rem_dis", "intact: distance dis", INTACT),
            series(
                cols,
                "best_rem_worst_progress",
                "worst joint failure: progress toward the target",
                DAMAGED,
            ),
        ],
        zero_line: true,
        legend_position: Some(SeriesLabelPosition::UpperLeft),
    }
}

/// Hypervolume of the first front per generation.
pub fn hypervolume(cols: &[Column], n_runs: usize) -> Bands {
    let (d, r) = (
        modevo_evolve::experiment::HV_REFERENCE[0],
        modevo_evolve::experiment::HV_REFERENCE[1],
    );
    Bands {
        axes: Axes::new(
            format!("Hypervolume of the first front, {}", runs_note(n_runs)),
            "generation",
            format!("hypervolume (m², reference dis = {d} m, rem = {r} m)"),
        )
        .integer_x(),
        series: vec![series(
            cols,
            "hypervolume",
            "hypervolume",
            RGBColor(44, 160, 44),
        )],
        zero_line: false,
        legend_position: Some(SeriesLabelPosition::LowerRight),
    }
}

/// Fig. 4: the last generation's first fronts of all runs, one colour per run; rem on x so
/// that the resilient robots are on the left, as in the paper.
pub fn fig4(runs: &[RunData]) -> Scatter {
    let n = runs.len();
    let groups = runs
        .iter()
        .enumerate()
        .map(|(i, r)| Points {
            label: r.label.clone(),
            color: plot::palette(i, n),
            points: r
                .front
                .iter()
                .filter(|f| f.stable)
                .map(|f| (f.rem, f.dis))
                .collect(),
        })
        .collect();
    let gens: Vec<usize> = runs.iter().map(|r| r.last().generation).collect();
    let gen = match (gens.iter().min(), gens.iter().max()) {
        (Some(a), Some(b)) if a == b => format!("generation {a}"),
        (Some(a), Some(b)) => format!("generations {a}–{b}"),
        _ => String::new(),
    };
    Scatter {
        axes: Axes::new(
            format!(
                "Fig. 4: last first front of {n} run{} ({gen}), one colour per run",
                if n == 1 { "" } else { "s" }
            ),
            "rem: worst-failure distance to the target o (m)",
            "dis: intact distance travelled (m)",
        ),
        groups,
        identity: false,
        shade_y: Some((
            MID_RANGE.0,
            MID_RANGE.1,
            "dis 0.20–0.40 m (the paper's reading)".into(),
        )),
        legend: n <= 10,
    }
}
