//! Reports over run folders (paper §4–§5): the convergence bands of Fig. 3, the fronts of
//! Fig. 4, the hypervolume, a summary table with the check of the paper's reading, and the
//! front's extreme robots, and `index.html`, the interactive page that plays the front's
//! robots in 3D (`index`, `view`); plus `replay` of one robot's paths (docs/report.md).

pub mod compare;
pub mod figures;
pub mod index;
pub mod luck;
#[cfg(feature = "render")]
pub mod render;
pub mod replay;
pub mod run_data;
pub mod summary;
pub mod view;

pub use modevo_plot::PlotError;
pub use modevo_stats::bands::{band, bands_per_generation, quantile, Band};
pub use replay::{replay, Replay};
pub use run_data::{load_run, load_runs, run_folders, FrontRobot, FrontSource, RunData};
pub use summary::{PaperCheck, RunSummary, MID_RANGE};

use modevo_evolve::config::ConfigError;
use modevo_evolve::export::export_robot_with_protocol;
use modevo_plot as plot;
use std::path::{Path, PathBuf};

/// Why a report or a replay could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(
        "{path} is not a modevo run folder (no run.json) nor an experiment folder (no run_*/ \
         folders inside); give the folder that `modevo run --out` wrote"
    )]
    NotARun { path: PathBuf },
    #[error(
        "{path} has no generations yet (no rows after the header): the run has not finished \
         its first generation; report it later"
    )]
    NoGenerations { path: PathBuf },
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}, line {line}: {reason}")]
    Parse {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    #[error("{path}: {reason}")]
    BadFile { path: PathBuf, reason: String },
    #[error(transparent)]
    Folders(#[from] modevo_evolve::experiment::folders::FoldersError),
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error(transparent)]
    Run(#[from] modevo_evolve::experiment::RunError),
    #[error("cannot write {path}: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("cannot record the robot's runs: {0}")]
    Record(String),
    #[error("there is no joint {joint}: the robot has {joints} joint(s){}", if *joints > 0 { format!(", numbered 0–{}", joints - 1) } else { String::new() })]
    NoSuchJoint { joint: usize, joints: usize },
}

/// Writes `text` to `path`; returns the path.
pub(crate) fn write(path: &Path, text: &str) -> Result<PathBuf, ReportError> {
    std::fs::write(path, text).map_err(|source| ReportError::Write {
        path: path.to_owned(),
        source,
    })?;
    Ok(path.to_owned())
}

/// What [`write_report`] made.
#[derive(Debug)]
pub struct Report {
    /// The luck checks made (`ReportOptions::luck_checks`).
    pub luck: Vec<luck::LuckCheck>,
    pub runs: Vec<RunSummary>,
    /// The check of the paper's reading pooled over all runs' fronts.
    pub pooled: PaperCheck,
    /// Every file written, in the order written.
    pub files: Vec<PathBuf>,
}

/// A front robot chosen for the report's pictures.
#[derive(Clone, Copy, Debug)]
pub struct Pick<'a> {
    /// Folder name under `robots/`: `fastest` or `most_resilient`.
    pub name: &'static str,
    pub run: &'a RunData,
    pub robot: &'a FrontRobot,
}

/// The robots of the report's pictures: over all runs' last fronts, the fastest (max dis)
/// and the most resilient (min rem), stable robots only (first run wins ties).
pub fn picks(runs: &[RunData]) -> Vec<Pick<'_>> {
    let all = || {
        runs.iter()
            .flat_map(|r| r.front.iter().filter(|f| f.stable).map(move |f| (r, f)))
    };
    let mut out = Vec::new();
    let fastest = all().fold(None, |b: Option<(&RunData, &FrontRobot)>, x| match b {
        Some(b) if b.1.dis >= x.1.dis => Some(b),
        _ => Some(x),
    });
    let resilient = all().fold(None, |b: Option<(&RunData, &FrontRobot)>, x| match b {
        Some(b) if b.1.rem <= x.1.rem => Some(b),
        _ => Some(x),
    });
    for (name, p) in [("fastest", fastest), ("most_resilient", resilient)] {
        if let Some((run, robot)) = p {
            out.push(Pick { name, run, robot });
        }
    }
    out
}

/// The pictures of the picked robots, in `out/robots/<name>/`: for now each robot's
/// `robot.xml`, `controller.json` and `genome.json` (exported with its run's config), that
/// `config.toml`, and `pick.json` (which run, which front robot, its objectives). Returns
/// the files written.
/// The resilience profile of each picked robot under every damage mode (its run's config
/// otherwise), written as `robots/<name>/damage.json`.
pub fn damage_profiles(out: &Path, picks: &[Pick<'_>]) -> Result<Vec<PathBuf>, ReportError> {
    use modevo_evolve::eval::{damage, evaluate, FailureMode, Robot};
    let mut files = Vec::new();
    for p in picks {
        let mut c = p.run.config.clone();
        c.evaluation.failure_modes = FailureMode::ALL.to_vec();
        let body = modevo_model::phenotype::develop(&p.robot.genome, &c.develop());
        let robot = Robot {
            genome: p.robot.genome.clone(),
            body,
        };
        let protocol = c.protocol().for_damage();
        let e = evaluate(
            &protocol.engine.backend(),
            std::slice::from_ref(&robot),
            &protocol,
        )
        .remove(0);
        let (rows, summary) = damage::profile(&e, &FailureMode::ALL);
        let profile = damage::Profile {
            dis: e.dis,
            stable: e.stable,
            rows,
            summary,
        };
        let text = serde_json::to_string_pretty(&profile).expect("profile serialises");
        files.push(write(
            &out.join("robots").join(p.name).join("damage.json"),
            &text,
        )?);
    }
    Ok(files)
}

pub fn renders(out: &Path, picks: &[Pick<'_>]) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = Vec::new();
    for p in picks {
        let dir = out.join("robots").join(p.name);
        let c = &p.run.config;
        let name = format!("{}_{}_front_{:02}", p.name, p.run.label, p.robot.index)
            .replace(|ch: char| !ch.is_ascii_alphanumeric() && ch != '_', "_");
        let _body =
            export_robot_with_protocol(&p.robot.genome, &c.develop(), &c.protocol(), &dir, &name)
                .map_err(|source| ReportError::Write {
                path: dir.clone(),
                source,
            })?;
        files.extend(
            ["robot.xml", "controller.json", "genome.json"]
                .iter()
                .map(|f| dir.join(f)),
        );
        // The run's config beside the genome, so `modevo replay` develops the same body.
        files.push(write(&dir.join("config.toml"), &c.to_toml())?);
        // A real MuJoCo render of the robot, settled then 2 s into its intact run (Fig. 5);
        // `summary.md` links it.
        #[cfg(feature = "render")]
        {
            let png = dir.join("robot.png");
            let opts = crate::render::RenderOptions {
                time: 2.0,
                ..Default::default()
            };
            crate::render::render_genome_png(&p.robot.genome, c, &png, &opts).map_err(|e| {
                ReportError::BadFile {
                    path: png.clone(),
                    reason: format!("render failed: {e}"),
                }
            })?;
            files.push(png);
        }
        let pick = serde_json::json!({
            "name": p.name,
            "run": p.run.label,
            "run_dir": p.run.dir,
            "generation": p.run.last().generation,
            "front_index": p.robot.index,
            "dis": p.robot.dis,
            "rem": p.robot.rem,
            "worst_progress": p.robot.worst_progress,
        });
        let text = serde_json::to_string_pretty(&pick).expect("json serialises");
        files.push(write(&dir.join("pick.json"), &text)?);
    }
    Ok(files)
}

/// Reads the run folders named by `inputs` (run folders or experiment folders) and writes
/// the report into `out` (created if needed). docs/report.md describes every file.
pub fn write_report(inputs: &[PathBuf], out: &Path) -> Result<Report, ReportError> {
    write_report_with(inputs, out, &ReportOptions::default())
}

/// What a report computes beyond its figures and tables.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReportOptions {
    /// Profile the picked robots under every damage mode (`robots/<name>/damage.json`).
    pub damage: bool,
    /// Front robots to give luck checks (`luck.csv`, [`luck`]); 0 = none.
    pub luck_checks: usize,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            damage: false,
            luck_checks: 8,
        }
    }
}

/// As [`write_report`], with `options`.
pub fn write_report_with(
    inputs: &[PathBuf],
    out: &Path,
    options: &ReportOptions,
) -> Result<Report, ReportError> {
    let dirs = run_folders(inputs)?;
    let runs = load_runs(&dirs)?;
    plot::ensure_font()?;
    std::fs::create_dir_all(out).map_err(|source| ReportError::Write {
        path: out.to_owned(),
        source,
    })?;
    let mut files = Vec::new();
    let cols = figures::columns(&runs);
    let n = runs.len();
    files.extend(plot::save(
        &figures::fig3a(&cols, n),
        &out.join("fig3a_best_dis"),
    )?);
    files.extend(plot::save(
        &figures::fig3b(&cols, n),
        &out.join("fig3b_best_rem"),
    )?);
    files.extend(plot::save(&figures::fig4(&runs), &out.join("fig4_fronts"))?);
    files.extend(plot::save(
        &figures::hypervolume(&cols, n),
        &out.join("hypervolume"),
    )?);
    files.push(write(&out.join("bands.csv"), &figures::bands_csv(&cols))?);
    files.push(write(&out.join("fronts.csv"), &figures::fronts_csv(&runs))?);
    let rows: Vec<RunSummary> = runs.iter().map(RunSummary::of).collect();
    let pooled = PaperCheck::of(runs.iter().flat_map(|r| summary::distinct(&r.front)));
    files.push(write(
        &out.join("summary.csv"),
        &summary::summary_csv(&rows, &pooled),
    )?);
    let picked = picks(&runs);
    let mut robot_files = renders(out, &picked)?;
    if options.damage {
        robot_files.extend(damage_profiles(out, &picked)?);
    }
    let checks = luck::check(&luck::candidates(&runs, options.luck_checks));
    if options.luck_checks > 0 {
        files.push(write(&out.join("luck.csv"), &luck::csv(&checks))?);
    }
    let mut md = summary_md(&runs, &rows, &pooled, &picked, out);
    if options.luck_checks > 0 {
        md.push('\n');
        md.push_str(&luck::markdown(&checks));
    }
    files.push(write(&out.join("summary.md"), &md)?);
    files.extend(robot_files);
    if let Some(page) = index::write_index(out, &runs, &rows, &pooled)? {
        files.push(page);
    }
    Ok(Report {
        luck: checks,
        runs: rows,
        pooled,
        files,
    })
}

fn summary_md(
    runs: &[RunData],
    rows: &[RunSummary],
    pooled: &PaperCheck,
    picks: &[Pick<'_>],
    out: &Path,
) -> String {
    let mut s = String::from("# modevo report\n\n");
    let experiments: std::collections::BTreeSet<&str> =
        runs.iter().map(|r| r.info.experiment.as_str()).collect();
    let exp: Vec<&str> = experiments.into_iter().collect();
    s.push_str(&format!(
        "{} run{} of experiment{} {}; generated by modevo {}.\n\n",
        runs.len(),
        if runs.len() == 1 { "" } else { "s" },
        if exp.len() == 1 { "" } else { "s" },
        exp.join(", "),
        env!("CARGO_PKG_VERSION"),
    ));
    for r in runs {
        let state = match r.front_source {
            FrontSource::FinalFront => "finished",
            FrontSource::FrontsJsonl => "in progress (front from fronts.jsonl)",
            FrontSource::Missing => "no front recorded",
        };
        s.push_str(&format!(
            "- `{}`: {} — seed {}, generation {} of {}, {} evaluations, {state}\n",
            r.label,
            r.dir.display(),
            r.info.seed,
            r.last().generation,
            r.config.experiment.generations,
            r.last().evaluations,
        ));
    }
    let tasks: std::collections::BTreeSet<String> = runs
        .iter()
        .filter(|r| !r.config.task.is_paper())
        .map(|r| {
            let t = r.config.task_ref();
            let [a, b] = t.objective_names();
            let d = t.describe();
            let d = if d.is_empty() { d } else { format!(", {d}") };
            format!("`{}`{d} (objective 1 = {a}, objective 2 = {b})", t.name())
        })
        .collect();
    if !tasks.is_empty() {
        s.push_str(&format!(
            "\nTask: {}. The figures and tables below name the two objectives dis and rem as \
             the paper's task does; for this task read them as its own (docs/config.md, \
             `[task]`).\n",
            tasks.into_iter().collect::<Vec<_>>().join("; ")
        ));
    }
    let grounds: std::collections::BTreeSet<String> = runs
        .iter()
        .filter(|r| !r.config.environment.is_flat())
        .map(|r| r.config.environment.describe())
        .collect();
    if !grounds.is_empty() {
        s.push_str(&format!(
            "\nGround: {} (docs/config.md, `[environment]`; distances are horizontal).\n",
            grounds.into_iter().collect::<Vec<_>>().join("; ")
        ));
    }
    s.push_str(
        "\nBands are across runs, per generation: the line is the median, the dark band the \
         interquartile range, the light band min–max (quartiles by linear interpolation, \
         numpy's default).\n\n",
    );
    s.push_str("## Fig. 3a: the fastest robot of each generation (max dis)\n\n");
    s.push_str("![Fig. 3a](fig3a_best_dis.png)\n\n");
    s.push_str(
        "Blue: its intact distance dis. Red: its worst forward progress over the single-joint \
         failures (negative: the damaged robot moves backwards along the intact direction).\n\n",
    );
    s.push_str("## Fig. 3b: the most resilient robot of each generation (min rem)\n\n");
    s.push_str("![Fig. 3b](fig3b_best_rem.png)\n\n");
    s.push_str(
        "Blue: its intact distance dis. Red: its worst progress toward the target over the \
         single-joint failures.\n\n",
    );
    s.push_str("## Fig. 4: the last generation's first fronts\n\n");
    s.push_str("![Fig. 4](fig4_fronts.png)\n\n");
    s.push_str("## Hypervolume\n\n![Hypervolume](hypervolume.png)\n\n");
    s.push_str("## Summary per run (last generation's first front, stable robots)\n\n");
    s.push_str(&summary::summary_table_md(rows, pooled));
    if let Some(a) = summary::amendments_md(runs) {
        s.push_str(&a);
    }
    s.push_str("\n## The paper's reading (§4, Fig. 4)\n\n");
    s.push_str(
        "> \"robots that travel from 20 cm to 40 cm, when damaged, have the capacity to \
         maintain the same direction of locomotion and almost can achieve half the distance \
         in the same period of time\"\n\n",
    );
    s.push_str(&summary::paper_reading(pooled));
    s.push_str("\n\n## Robots\n\n");
    if picks.is_empty() {
        s.push_str("No stable front robot to show.\n");
    }
    for p in picks {
        let what = if p.name == "fastest" {
            "fastest (max dis)"
        } else {
            "most resilient (min rem)"
        };
        s.push_str(&format!(
            "- {what}: `{}` front robot {} — dis {:.3} m, rem {:.3} m, worst progress {:.3} m; \
             [robot.xml](robots/{name}/robot.xml), [genome.json](robots/{name}/genome.json)\n",
            p.run.label,
            p.robot.index,
            p.robot.dis,
            p.robot.rem,
            p.robot.worst_progress,
            name = p.name,
        ));
        if out.join("robots").join(p.name).join("robot.png").is_file() {
            s.push_str(&format!("\n  ![{what}](robots/{}/robot.png)\n", p.name));
        }
    }
    s.push_str(
        "\nReplay one (its run's config.toml is beside the genome): \
         `modevo replay robots/most_resilient/genome.json --out replay_most_resilient`.\n",
    );
    s
}
