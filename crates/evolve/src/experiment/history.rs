//! A run folder's history — `generations.csv`, `fronts.jsonl` and `costs.jsonl`, which
//! grow by one generation at a time — read strictly, so that resume, `modevo status` and
//! `modevo report` never build on a torn, broken or missing row (docs/runs.md, "What is
//! the record").
//!
//! The checkpoint is the state of a run and the history files are its record: neither
//! can be recomputed from the other (a checkpoint holds only the last generation's
//! population, and the wall times and costs are measured). What is derived —
//! `final_population.json`, `final_front.json`, `robots/`, a report — is rewritten from
//! the checkpoint and the history whenever it is needed.
//!
//! A scan reads a file line by line and keeps its longest *whole* prefix: every line
//! complete (ends in a newline), parseable, and in sequence — generation 0, 1, 2, … in
//! `generations.csv` and `costs.jsonl`, and in `fronts.jsonl` each generation's members
//! 0..front_size (the size its `generations.csv` row records). What follows that prefix is
//! described by a [`Stop`].

use super::{EvalStats, GenerationSummary, CSV_HEADER, CSV_HEADER_V1};
use crate::eval::FailureOutcome;
use modevo_model::genome::Genome;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The per-generation CSV.
pub const GENERATIONS: &str = "generations.csv";
/// Every generation's first front, one line per member.
pub const FRONTS: &str = "fronts.jsonl";
/// Every generation's evaluation cost, one line.
pub const COSTS: &str = "costs.jsonl";

/// Why a scan stopped before the end of its file.
#[derive(Clone, Debug, PartialEq)]
pub struct Stop {
    /// 1-based line number (of the file, header included).
    pub line: usize,
    pub reason: String,
    /// The stopping line is the file's last one and lacks its newline: a write cut short
    /// (a kill mid-append). Anything else is damage.
    pub torn: bool,
}

/// One history file, read as far as it is whole.
#[derive(Clone, Debug)]
pub struct Scan {
    pub path: PathBuf,
    /// The file exists.
    pub exists: bool,
    /// `ends[k]`: byte offset just after generation `first + k`'s last line.
    ends: Vec<usize>,
    /// Byte offset after the header (0 without one).
    header_end: usize,
    /// First generation the file records (0 but for `costs.jsonl` of a folder from
    /// before costs were recorded).
    first: usize,
    /// File length in bytes.
    len: usize,
    /// What stopped the scan; `None` when every line was taken.
    pub stop: Option<Stop>,
}

impl Scan {
    /// Number of generations (0, 1, …) that this file holds whole.
    pub fn whole(&self) -> usize {
        self.first + self.ends.len()
    }

    /// Byte length of the prefix that holds generations `0..n` (with the header).
    fn prefix_len(&self, n: usize) -> usize {
        match n.checked_sub(self.first + 1) {
            None => self.header_end,
            Some(k) => self.ends.get(k).copied().unwrap_or(self.len),
        }
    }

    /// Whether the stop (if any) is only a torn last line.
    pub fn clean_or_torn(&self) -> bool {
        self.stop.as_ref().is_none_or(|s| s.torn)
    }

    /// A sentence on what the file lacks after `whole()` generations.
    pub fn describe(&self) -> String {
        let name = self.path.display();
        if !self.exists {
            return format!("{name} is missing");
        }
        match &self.stop {
            Some(s) => format!("{name}, line {}: {}", s.line, s.reason),
            None if self.whole() == 0 => format!("{name} holds no generation"),
            None => format!("{name} ends after generation {}", self.whole() - 1),
        }
    }

    /// The text of each generation `0..n` (generation 0's with the header), as the
    /// runner appended it; `n` at most [`Scan::whole`].
    pub fn chunks(&self, n: usize) -> std::io::Result<Vec<String>> {
        if !self.exists {
            return Ok(vec![String::new(); n]);
        }
        let text = std::fs::read(&self.path)?;
        Ok((0..n)
            .map(|k| {
                let start = if k == 0 { 0 } else { self.prefix_len(k) };
                let end = self.prefix_len(k + 1).min(text.len());
                String::from_utf8_lossy(&text[start.min(end)..end]).into_owned()
            })
            .collect())
    }

    /// The chained digest (record.rs) of generations `0..n`, as a checkpoint records it.
    pub fn chain(&self, n: usize) -> std::io::Result<String> {
        Ok(self
            .chunks(n)?
            .iter()
            .fold(String::new(), |d, c| super::record::chain(&d, c.as_bytes())))
    }

    /// Cuts the file to generations `0..n` (header kept); no write when nothing changes.
    pub fn truncate_to(&self, n: usize) -> std::io::Result<()> {
        if !self.exists {
            return Ok(());
        }
        let keep = self.prefix_len(n);
        if keep == self.len {
            return Ok(());
        }
        let text = std::fs::read(&self.path)?;
        super::files::write_atomic(&self.path, &text[..keep.min(text.len())])
    }
}

/// The columns of `generations.csv`, found by name in its header.
pub struct CsvColumns {
    names: Vec<String>,
    at: Vec<usize>,
    optional: [Option<usize>; 2],
}

impl CsvColumns {
    /// Columns of `header`: every column of [`CSV_HEADER_V1`] must be there, the run
    /// counts may be missing (folders from before they were recorded).
    pub fn of(header: &str) -> Result<CsvColumns, String> {
        let names: Vec<String> = header.split(',').map(|c| c.trim().to_owned()).collect();
        let idx = |name: &str| {
            names
                .iter()
                .position(|c| c == name)
                .ok_or_else(|| format!("no `{name}` column in the header"))
        };
        let at = CSV_HEADER_V1
            .split(',')
            .map(idx)
            .collect::<Result<Vec<_>, _>>()?;
        let optional = ["runs_simulated", "runs_skipped"].map(|c| idx(c).ok());
        Ok(CsvColumns {
            names,
            at,
            optional,
        })
    }

    /// One data row, every field checked.
    pub fn parse(&self, line: &str) -> Result<GenerationSummary, String> {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != self.names.len() {
            return Err(format!(
                "{} fields, the header has {}",
                fields.len(),
                self.names.len()
            ));
        }
        let name = |k: usize| &self.names[k];
        let num = |k: usize| -> Result<f64, String> {
            let s = fields[self.at[k]];
            s.parse::<f64>()
                .map_err(|_| format!("`{}` is not a number: {s:?}", name(self.at[k])))
        };
        let int = |k: usize| -> Result<u64, String> {
            let s = fields[self.at[k]];
            s.parse::<u64>()
                .map_err(|_| format!("`{}` is not a whole number: {s:?}", name(self.at[k])))
        };
        let opt_int = |k: Option<usize>| -> Result<Option<u64>, String> {
            match k {
                None => Ok(None),
                Some(k) if fields[k].is_empty() => Ok(None),
                Some(k) => fields[k]
                    .parse::<u64>()
                    .map(Some)
                    .map_err(|_| format!("`{}` is not a whole number: {:?}", name(k), fields[k])),
            }
        };
        Ok(GenerationSummary {
            generation: int(0)? as usize,
            evaluations: int(1)?,
            hypervolume: num(2)?,
            front_size: int(3)? as usize,
            best_dis: num(4)?,
            best_dis_worst_progress: num(5)?,
            best_dis_rem: num(6)?,
            best_rem: num(7)?,
            best_rem_dis: num(8)?,
            best_rem_worst_progress: num(9)?,
            median_dis: num(10)?,
            median_rem: num(11)?,
            wall_time_s: num(12)?,
            runs_simulated: opt_int(self.optional[0])?,
            runs_skipped: opt_int(self.optional[1])?,
        })
    }
}

/// A `fronts.jsonl` line, every field the runner writes.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)] // read to check them: a line missing one is not whole
struct FrontLine {
    generation: usize,
    index: usize,
    dis: f64,
    rem: f64,
    worst_progress: f64,
    stable: bool,
    failures: Vec<FailureOutcome>,
    genome: Genome,
}

/// A `costs.jsonl` line.
#[derive(Deserialize)]
struct CostLine {
    generation: usize,
    #[serde(flatten)]
    #[allow(dead_code)]
    stats: EvalStats,
}

/// The lines of `text` with their 1-based numbers, end offsets and whether each ends in
/// a newline.
fn lines(text: &str) -> impl Iterator<Item = (usize, &str, usize, bool)> {
    let mut at = 0;
    text.split_inclusive('\n').enumerate().map(move |(n, l)| {
        at += l.len();
        let whole = l.ends_with('\n');
        let l = l.strip_suffix('\n').unwrap_or(l);
        (n + 1, l.strip_suffix('\r').unwrap_or(l), at, whole)
    })
}

fn read(path: &Path) -> std::io::Result<Option<String>> {
    match std::fs::read(path) {
        Ok(b) => Ok(Some(String::from_utf8_lossy(&b).into_owned())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e),
    }
}

/// A stop at line `n`: torn if it is the file's last line and lacks its newline.
fn stop(n: usize, reason: String, last: bool, whole: bool) -> Stop {
    Stop {
        line: n,
        reason: if whole {
            reason
        } else {
            format!("{reason} (the line is cut short: no newline)")
        },
        torn: last && !whole,
    }
}

/// The run folder's three history files, scanned.
#[derive(Clone, Debug)]
pub struct History {
    pub generations: Scan,
    /// The whole rows of `generations.csv`.
    pub rows: Vec<GenerationSummary>,
    /// `generations.csv` has the header of before the run counts.
    pub legacy_header: bool,
    pub fronts: Scan,
    pub costs: Scan,
}

impl History {
    /// Scans `dir`'s history files; only I/O errors other than a missing file are errors.
    pub fn scan(dir: &Path) -> std::io::Result<History> {
        let (generations, rows, legacy_header) = scan_generations(&dir.join(GENERATIONS))?;
        let sizes: Vec<usize> = rows.iter().map(|r| r.front_size).collect();
        let fronts = scan_fronts(&dir.join(FRONTS), &sizes)?;
        // Costs are recorded for the rows that have run counts: all of them, but in a
        // folder from before costs were recorded (its old rows have empty counts).
        let first = rows
            .iter()
            .position(|r| r.runs_simulated.is_some())
            .unwrap_or(rows.len());
        let costs = scan_costs(&dir.join(COSTS), first)?;
        Ok(History {
            generations,
            rows,
            legacy_header,
            fronts,
            costs,
        })
    }

    /// The three scans.
    pub fn files(&self) -> [&Scan; 3] {
        [&self.generations, &self.fronts, &self.costs]
    }

    /// Generations (0, 1, …) that every file holds whole.
    pub fn whole(&self) -> usize {
        self.files().iter().map(|s| s.whole()).min().unwrap_or(0)
    }

    /// The file that holds the fewest whole generations (the first of them).
    pub fn shortest(&self) -> &Scan {
        let w = self.whole();
        self.files()
            .into_iter()
            .find(|s| s.whole() == w)
            .expect("three files")
    }

    /// Damage that is not a write in progress: a broken or out-of-sequence line anywhere
    /// but a torn last line, a missing file, or a file more than one generation behind
    /// `generations.csv` (the runner appends the three in turn, so a reader may see one
    /// generation's lines in some and not yet in others). `None` for a sound history.
    pub fn problem(&self) -> Option<String> {
        let most = self.generations.whole();
        if !self.generations.exists {
            return Some(self.generations.describe());
        }
        for s in self.files() {
            // A missing costs.jsonl is empty in a folder from before costs were recorded.
            if (!s.exists && s.whole() < most) || !s.clean_or_torn() {
                return Some(s.describe());
            }
        }
        for s in [&self.fronts, &self.costs] {
            if s.whole() + 1 < most {
                return Some(format!(
                    "{}; {} holds generations up to {}",
                    s.describe(),
                    self.generations.path.display(),
                    most - 1
                ));
            }
        }
        None
    }

    /// The digests of generations `0..n` of the three files, as a checkpoint records
    /// them.
    pub fn digests(&self, n: usize) -> std::io::Result<super::HistoryDigests> {
        Ok(super::HistoryDigests {
            generations: self.generations.chain(n)?,
            fronts: self.fronts.chain(n)?,
            costs: self.costs.chain(n)?,
        })
    }

    /// Cuts every file to generations `0..n`.
    pub fn truncate_to(&self, n: usize) -> std::io::Result<()> {
        for s in self.files() {
            s.truncate_to(n)?;
        }
        Ok(())
    }
}

fn scan_generations(path: &Path) -> std::io::Result<(Scan, Vec<GenerationSummary>, bool)> {
    let text = read(path)?;
    let mut scan = Scan {
        path: path.to_owned(),
        exists: text.is_some(),
        ends: vec![],
        header_end: 0,
        first: 0,
        len: text.as_ref().map_or(0, |t| t.len()),
        stop: None,
    };
    let mut rows = Vec::new();
    let Some(text) = text else {
        return Ok((scan, rows, false));
    };
    let total = text.split_inclusive('\n').count();
    let mut it = lines(&text);
    let legacy = match it.next() {
        None => {
            scan.stop = Some(Stop {
                line: 1,
                reason: "the file is empty (no header)".into(),
                torn: false,
            });
            return Ok((scan, rows, false));
        }
        Some((n, header, end, whole)) => {
            if whole && (header == CSV_HEADER || header == CSV_HEADER_V1) {
                scan.header_end = end;
                header == CSV_HEADER_V1
            } else {
                scan.stop = Some(Stop {
                    line: n,
                    reason: "is not the header modevo writes (generation,evaluations,…)".into(),
                    torn: false,
                });
                return Ok((scan, rows, false));
            }
        }
    };
    let cols = CsvColumns::of(if legacy { CSV_HEADER_V1 } else { CSV_HEADER })
        .expect("modevo's own header has every column");
    for (n, line, end, whole) in it {
        let last = n == total;
        let row = match cols.parse(line) {
            Ok(r) => r,
            Err(reason) => {
                scan.stop = Some(stop(n, reason, last, whole));
                break;
            }
        };
        let expected = rows.len();
        if row.generation != expected {
            scan.stop = Some(stop(
                n,
                format!(
                    "generation {} where generation {expected} was expected",
                    row.generation
                ),
                last,
                whole,
            ));
            break;
        }
        if !whole {
            scan.stop = Some(stop(n, format!("generation {expected}'s row"), last, whole));
            break;
        }
        rows.push(row);
        scan.ends.push(end);
    }
    Ok((scan, rows, legacy))
}

fn scan_fronts(path: &Path, sizes: &[usize]) -> std::io::Result<Scan> {
    let text = read(path)?;
    let mut scan = Scan {
        path: path.to_owned(),
        exists: text.is_some(),
        ends: vec![],
        header_end: 0,
        first: 0,
        len: text.as_ref().map_or(0, |t| t.len()),
        stop: None,
    };
    let Some(text) = text else {
        return Ok(scan);
    };
    let total = text.split_inclusive('\n').count();
    // The generation being read and how many of its members were seen.
    let (mut gen, mut seen) = (0usize, 0usize);
    for (n, line, end, whole) in lines(&text) {
        let last = n == total;
        let f: FrontLine = match serde_json::from_str(line) {
            Ok(f) => f,
            Err(e) => {
                let reason = format!("not a front line: {e}");
                scan.stop = Some(stop(n, reason, last, whole));
                break;
            }
        };
        let done = scan.ends.len(); // generations 0..done are whole
        let ok = if done == gen {
            // Inside generation `gen` (or at its start).
            f.generation == gen && f.index == seen
        } else {
            // Generation `gen` just completed: the next one starts.
            f.generation == gen + 1 && f.index == 0
        };
        if !ok {
            let expected = if done == gen {
                format!("generation {gen}, member {seen}")
            } else {
                format!("generation {}, member 0", gen + 1)
            };
            let reason = format!(
                "generation {}, member {} where {expected} was expected{}",
                f.generation,
                f.index,
                if done == gen && seen > 0 {
                    format!(
                        " (generation {gen} has {seen} of its {} front members)",
                        sizes.get(gen).map_or("?".to_owned(), |s| s.to_string())
                    )
                } else {
                    String::new()
                }
            );
            scan.stop = Some(stop(n, reason, last, whole));
            break;
        }
        if !whole {
            let reason = format!("generation {}, member {}", f.generation, f.index);
            scan.stop = Some(stop(n, reason, last, whole));
            break;
        }
        if done != gen {
            gen += 1;
            seen = 0;
        }
        seen += 1;
        // Whole once it has the front_size its generations.csv row records (never, for a
        // generation that generations.csv does not hold).
        if sizes.get(gen) == Some(&seen) {
            scan.ends.push(end);
        }
    }
    Ok(scan)
}

fn scan_costs(path: &Path, first: usize) -> std::io::Result<Scan> {
    let text = read(path)?;
    let mut scan = Scan {
        path: path.to_owned(),
        exists: text.is_some(),
        ends: vec![],
        header_end: 0,
        first,
        len: text.as_ref().map_or(0, |t| t.len()),
        stop: None,
    };
    let Some(text) = text else {
        return Ok(scan);
    };
    let total = text.split_inclusive('\n').count();
    for (n, line, end, whole) in lines(&text) {
        let last = n == total;
        let c: CostLine = match serde_json::from_str(line) {
            Ok(c) => c,
            Err(e) => {
                let reason = format!("not a cost line: {e}");
                scan.stop = Some(stop(n, reason, last, whole));
                break;
            }
        };
        let expected = scan.whole();
        if c.generation != expected || !whole {
            let reason = if c.generation != expected {
                format!(
                    "generation {} where generation {expected} was expected",
                    c.generation
                )
            } else {
                format!("generation {expected}'s line")
            };
            scan.stop = Some(stop(n, reason, last, whole));
            break;
        }
        scan.ends.push(end);
    }
    Ok(scan)
}

/// The generation recorded in a checkpoint file, read from its first bytes (the runner
/// writes `{"format_version":…,"generation":N,…`); `None` if it cannot be told.
pub fn checkpoint_generation(path: &Path) -> Option<usize> {
    use std::io::Read;
    let mut head = [0u8; 128];
    let n = std::fs::File::open(path).ok()?.read(&mut head).ok()?;
    let head = std::str::from_utf8(&head[..n]).ok()?;
    let rest = &head[head.find("\"generation\":")? + "\"generation\":".len()..];
    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
    digits.parse().ok()
}
