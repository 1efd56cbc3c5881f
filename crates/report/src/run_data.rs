//! Reading run folders (docs/runs.md) for the report: `run.json`, `config.toml`,
//! `generations.csv`, and the last generation's first front (`final_front.json`, or the
//! last generation of `fronts.jsonl` for a run still in progress).

use super::ReportError;
use modevo_evolve::config::Config;
use modevo_evolve::experiment::history::{CsvColumns, History};
use modevo_evolve::experiment::{GenerationSummary, Individual, RunInfo};
use modevo_model::genome::Genome;
use serde::Deserialize;
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// One robot of a run's last first front.
#[derive(Clone, Debug)]
pub struct FrontRobot {
    /// Position in the front as stored (`robots/front_NN` of a finished run).
    pub index: usize,
    pub dis: f64,
    pub rem: f64,
    /// Worst forward progress over the single-joint failures (m; negative = backwards).
    pub worst_progress: f64,
    pub stable: bool,
    pub genome: Genome,
}

/// Where a run's front came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrontSource {
    /// `final_front.json` (a finished run).
    FinalFront,
    /// The last generation of `fronts.jsonl` (a run in progress).
    FrontsJsonl,
    /// Neither file holds a front.
    Missing,
}

/// Everything the report reads from one run folder.
#[derive(Clone, Debug)]
pub struct RunData {
    pub dir: PathBuf,
    /// Short unique name in tables and legends (the folder name, or parent/name).
    pub label: String,
    pub info: RunInfo,
    pub config: Config,
    /// Rows of `generations.csv` (at least one).
    pub generations: Vec<GenerationSummary>,
    /// The last generation's first front.
    pub front: Vec<FrontRobot>,
    pub front_source: FrontSource,
}

impl RunData {
    /// The last row of `generations.csv`.
    pub fn last(&self) -> &GenerationSummary {
        self.generations
            .last()
            .expect("a loaded run has a generation")
    }
}

/// The run folders named by `inputs`: each is a run folder (holding `run.json`) or an
/// experiment folder whose `run_*` subfolders are runs (the one rule of
/// [`modevo_evolve::experiment::folders`]).
pub fn run_folders(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, ReportError> {
    Ok(modevo_evolve::experiment::folders::discover_all(inputs)?)
}

/// Loads runs and gives them unique labels.
pub fn load_runs(dirs: &[PathBuf]) -> Result<Vec<RunData>, ReportError> {
    let mut runs = dirs
        .iter()
        .map(|d| load_run(d))
        .collect::<Result<Vec<_>, _>>()?;
    let name = |d: &Path| {
        d.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| d.display().to_string())
    };
    let names: Vec<String> = runs.iter().map(|r| name(&r.dir)).collect();
    for (i, r) in runs.iter_mut().enumerate() {
        let dup = names.iter().filter(|n| **n == names[i]).count() > 1;
        r.label = if dup {
            let parent = r.dir.parent().map(name).unwrap_or_default();
            format!("{parent}/{}", names[i])
        } else {
            names[i].clone()
        };
    }
    Ok(runs)
}

fn read(path: &Path) -> Result<String, ReportError> {
    std::fs::read_to_string(path).map_err(|source| ReportError::Read {
        path: path.to_owned(),
        source,
    })
}

/// Loads one run folder.
pub fn load_run(dir: &Path) -> Result<RunData, ReportError> {
    if !dir.is_dir() {
        return Err(ReportError::NotARun {
            path: dir.to_owned(),
        });
    }
    let p = dir.join("run.json");
    if !p.is_file() {
        return Err(ReportError::NotARun {
            path: dir.to_owned(),
        });
    }
    // What resume would read, read the same way: a folder edited since modevo wrote it
    // (docs/runs.md, "What is checked on resume") or one that cannot be continued is
    // refused.
    let ins = modevo_evolve::experiment::inspect(dir)?;
    if !ins.edits.is_empty() {
        return Err(ReportError::BadFile {
            path: dir.to_owned(),
            reason: format!(
                "was changed since modevo wrote it: {}. Restore it, or accept the edits with \
                 `modevo resume --accept-edits`",
                modevo_evolve::experiment::record::summary(&ins.edits)
            ),
        });
    }
    let (info, config, history) = (ins.info, ins.config, ins.history);
    if let Some(problem) = history.problem() {
        return Err(ReportError::BadFile {
            path: dir.to_owned(),
            reason: format!(
                "its history is damaged: {problem} (`modevo resume` repairs a cut last \
                 generation and refuses other damage; docs/runs.md)"
            ),
        });
    }
    // The checkpoint is written after the rows, so they never lag behind it.
    let ck =
        modevo_evolve::experiment::history::checkpoint_generation(&dir.join("checkpoint.json"));
    if let Some(g) = ck.filter(|&g| history.whole() <= g) {
        return Err(ReportError::BadFile {
            path: dir.to_owned(),
            reason: format!(
                "its history lacks generation {g}, which its checkpoint holds: {} \
                 (`modevo resume` recomputes it)",
                history.shortest().describe()
            ),
        });
    }
    // Whole rows only: a run in progress may be appending its next one.
    let generations = history.rows.clone();
    if generations.is_empty() {
        return Err(ReportError::NoGenerations {
            path: history.generations.path.clone(),
        });
    }
    let (front, front_source) = load_front(dir, &history)?;
    Ok(RunData {
        dir: dir.to_owned(),
        label: String::new(),
        info,
        config,
        generations,
        front,
        front_source,
    })
}

/// Parses `generations.csv` by its header, so column order does not matter; every column
/// of [`modevo_evolve::experiment::CSV_HEADER_V1`] must be there, the run counts may be missing
/// (folders from before they were recorded) or empty. An empty file has no rows.
pub fn parse_generations(text: &str, path: &Path) -> Result<Vec<GenerationSummary>, ReportError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Ok(vec![]);
    };
    let bad = |line: usize, reason: String| ReportError::Parse {
        path: path.to_owned(),
        line,
        reason,
    };
    let cols = CsvColumns::of(header).map_err(|r| bad(1, r))?;
    lines
        .map(|(n, line)| cols.parse(line).map_err(|r| bad(n + 1, r)))
        .collect()
}

/// One line of `fronts.jsonl` (the fields the report needs).
#[derive(Deserialize)]
struct FrontLine {
    generation: usize,
    index: usize,
    dis: f64,
    rem: f64,
    worst_progress: f64,
    stable: bool,
    genome: Genome,
}

impl FrontLine {
    fn robot(self) -> FrontRobot {
        FrontRobot {
            index: self.index,
            dis: self.dis,
            rem: self.rem,
            worst_progress: self.worst_progress,
            stable: self.stable,
            genome: self.genome,
        }
    }
}

/// Every line of `dir/fronts.jsonl` (every generation's first front) as (generation,
/// robot); none if the file is missing.
pub fn read_fronts(dir: &Path) -> Result<Vec<(usize, FrontRobot)>, ReportError> {
    let p = dir.join("fronts.jsonl");
    if !p.is_file() {
        return Ok(vec![]);
    }
    read(&p)?
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(n, line)| {
            let f: FrontLine = serde_json::from_str(line).map_err(|e| ReportError::Parse {
                path: p.clone(),
                line: n + 1,
                reason: e.to_string(),
            })?;
            Ok((f.generation, f.robot()))
        })
        .collect()
}

fn load_front(
    dir: &Path,
    history: &History,
) -> Result<(Vec<FrontRobot>, FrontSource), ReportError> {
    let p = dir.join("final_front.json");
    if p.is_file() {
        let front: Vec<Individual> =
            serde_json::from_str(&read(&p)?).map_err(|e| ReportError::BadFile {
                path: p.clone(),
                reason: format!("not a valid front (a JSON list of {{genome, evaluation}}): {e}"),
            })?;
        let robots = front
            .iter()
            .enumerate()
            .map(|(index, ind)| FrontRobot {
                index,
                dis: ind.evaluation.dis,
                rem: ind.evaluation.rem,
                worst_progress: ind.worst_progress(),
                stable: ind.evaluation.stable,
                genome: ind.genome.clone(),
            })
            .collect();
        return Ok((robots, FrontSource::FinalFront));
    }
    let p = dir.join("fronts.jsonl");
    if !p.is_file() {
        return Ok((vec![], FrontSource::Missing));
    }
    // Keep only the last whole generation's lines (a run in progress may be appending
    // the next one); the file can be large.
    let Some(last_whole) = history.fronts.whole().checked_sub(1) else {
        return Ok((vec![], FrontSource::Missing));
    };
    let file = std::fs::File::open(&p).map_err(|source| ReportError::Read {
        path: p.clone(),
        source,
    })?;
    let last = Some(last_whole);
    let mut kept: Vec<(usize, String)> = Vec::new();
    for (n, line) in std::io::BufReader::new(file).lines().enumerate() {
        let line = line.map_err(|source| ReportError::Read {
            path: p.clone(),
            source,
        })?;
        let g = line
            .strip_prefix("{\"generation\":")
            .and_then(|r| r.split(',').next())
            .and_then(|x| x.trim().parse::<usize>().ok());
        match g {
            Some(g) if g == last_whole => kept.push((n + 1, line)),
            Some(g) if g > last_whole => break,
            Some(_) => {}
            // Past the whole prefix: a line being written.
            None => break,
        }
    }
    let robots = kept
        .iter()
        .map(|(n, line)| {
            let f: FrontLine = serde_json::from_str(line).map_err(|e| ReportError::Parse {
                path: p.clone(),
                line: *n,
                reason: e.to_string(),
            })?;
            debug_assert_eq!(Some(f.generation), last);
            Ok(f.robot())
        })
        .collect::<Result<Vec<_>, ReportError>>()?;
    let source = if robots.is_empty() {
        FrontSource::Missing
    } else {
        FrontSource::FrontsJsonl
    };
    Ok((robots, source))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_columns_are_found_by_name() {
        let text = format!(
            "{}\n0,4,0.1,2,0.3,-0.1,0.9,0.8,0.2,0.05,0.1,1.1,0.5,120,40\n",
            modevo_evolve::experiment::CSV_HEADER
        );
        let rows = parse_generations(&text, Path::new("g.csv")).unwrap();
        assert_eq!(rows.len(), 1);
        assert_eq!((rows[0].generation, rows[0].evaluations), (0, 4));
        assert_eq!(rows[0].best_dis_worst_progress, -0.1);
        assert_eq!(rows[0].best_rem_worst_progress, 0.05);
        assert_eq!(
            (rows[0].runs_simulated, rows[0].runs_skipped),
            (Some(120), Some(40))
        );
        // A folder from before the run counts: no such columns.
        let old = format!(
            "{}\n0,4,0.1,2,0.3,-0.1,0.9,0.8,0.2,0.05,0.1,1.1,0.5\n",
            modevo_evolve::experiment::CSV_HEADER_V1
        );
        let rows = parse_generations(&old, Path::new("g.csv")).unwrap();
        assert_eq!((rows[0].runs_simulated, rows[0].runs_skipped), (None, None));
    }

    #[test]
    fn bad_csv_names_file_line_and_column() {
        let text = format!(
            "{}\n0,4,x,2,0.3,-0.1,0.9,0.8,0.2,0.05,0.1,1.1,0.5,1,0\n",
            modevo_evolve::experiment::CSV_HEADER
        );
        let e = parse_generations(&text, Path::new("g.csv"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("g.csv") && e.contains("line 2") && e.contains("hypervolume"),
            "{e}"
        );
        let e = parse_generations("generation,dis\n", Path::new("g.csv"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("evaluations"), "{e}");
        assert!(parse_generations("", Path::new("g.csv"))
            .unwrap()
            .is_empty());
    }
}
