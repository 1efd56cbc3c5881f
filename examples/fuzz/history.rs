//! Whether a run folder's history is consistent: the harness's own reading of docs/runs.md,
//! independent of modevo's. A command that exits 0 on a folder this refuses (status,
//! report), or leaves one behind (resume), accepted a corruption silently.

use std::collections::BTreeMap;
use std::path::Path;

/// The generation of the newest readable checkpoint (checkpoint.json, else
/// checkpoint.prev.json, as resume falls back to it).
fn checkpoint_generation(dir: &Path) -> Result<u64, String> {
    let mut why = Vec::new();
    for f in ["checkpoint.json", "checkpoint.prev.json"] {
        match std::fs::read_to_string(dir.join(f)) {
            Ok(t) => match serde_json::from_str::<serde_json::Value>(&t) {
                Ok(v) => match v.get("generation").and_then(|g| g.as_u64()) {
                    Some(g) if v.get("population").is_some_and(|p| p.is_array()) => return Ok(g),
                    _ => why.push(format!("{f} has no generation or population")),
                },
                Err(e) => why.push(format!("{f} is not JSON ({e})")),
            },
            Err(e) => why.push(format!("{f}: {e}")),
        }
    }
    Err(why.join("; "))
}

/// Checks the history up to the checkpoint: one whole `generations.csv` row, at least one
/// `fronts.jsonl` line and one `costs.jsonl` line per generation 0..=G, in order, every line
/// parseable; a parseable config.toml and run.json. Lines after generation G (a kill between
/// the appends and the checkpoint) may be whole or torn: resume drops them. With `settled`
/// (after resume) nothing may lie beyond G.
pub fn check(dir: &Path, settled: bool) -> Result<(), String> {
    let g = checkpoint_generation(dir)?;
    let config = std::fs::read_to_string(dir.join("config.toml"))
        .map_err(|e| format!("config.toml: {e}"))?;
    let config = modevo::config::Config::from_toml(&config, "config.toml")
        .map_err(|e| format!("config.toml: {e}"))?;
    if (config.experiment.generations as u64) < g && settled {
        return Err(format!(
            "checkpoint at generation {g} beyond config's {}",
            config.experiment.generations
        ));
    }
    let run =
        std::fs::read_to_string(dir.join("run.json")).map_err(|e| format!("run.json: {e}"))?;
    let run: serde_json::Value =
        serde_json::from_str(&run).map_err(|e| format!("run.json: {e}"))?;
    if run.get("run_index").and_then(|x| x.as_u64()).is_none() {
        return Err("run.json has no run_index".into());
    }
    csv(dir, g, settled)?;
    for f in ["fronts.jsonl", "costs.jsonl"] {
        jsonl(dir, f, g, settled)?;
    }
    Ok(())
}

fn csv(dir: &Path, g: u64, settled: bool) -> Result<(), String> {
    let text = std::fs::read_to_string(dir.join("generations.csv"))
        .map_err(|e| format!("generations.csv: {e}"))?;
    let mut lines = text.split_inclusive('\n');
    let header = lines.next().unwrap_or_default();
    if !header.starts_with("generation,evaluations,") || !header.ends_with('\n') {
        return Err("generations.csv: no header".into());
    }
    let width = header.trim_end().split(',').count();
    let mut expected = 0u64;
    for line in lines {
        let whole = line.ends_with('\n');
        let fields: Vec<&str> = line.trim_end().split(',').collect();
        let ok_row = whole
            && fields.len() == width
            && fields[0].parse::<u64>() == Ok(expected)
            && fields[1..]
                .iter()
                .all(|f| f.is_empty() || f.parse::<f64>().is_ok());
        if expected <= g {
            if !ok_row {
                return Err(format!(
                    "generations.csv: row for generation {expected} is {:?}",
                    line.chars().take(60).collect::<String>()
                ));
            }
        } else if settled {
            return Err(format!(
                "generations.csv: rows beyond the checkpoint's generation {g}"
            ));
        } else if !ok_row {
            break; // torn or stray lines after the checkpoint: resume drops them
        }
        expected += 1;
    }
    if expected <= g {
        return Err(format!(
            "generations.csv: rows for generations 0..={g} expected, {expected} found"
        ));
    }
    Ok(())
}

fn jsonl(dir: &Path, file: &str, g: u64, settled: bool) -> Result<(), String> {
    let text = std::fs::read_to_string(dir.join(file)).map_err(|e| format!("{file}: {e}"))?;
    let mut per_gen: BTreeMap<u64, usize> = BTreeMap::new();
    let mut members = std::collections::HashSet::new();
    let mut last = 0u64;
    for (n, line) in text.split_inclusive('\n').enumerate() {
        let value = serde_json::from_str::<serde_json::Value>(line.trim_end()).ok();
        let parsed = value
            .as_ref()
            .and_then(|v| v.get("generation").and_then(|x| x.as_u64()));
        let gen = match (parsed, line.ends_with('\n')) {
            (Some(x), true) => x,
            _ if last >= g && !settled => break, // a torn line after the checkpoint
            _ => return Err(format!("{file}: line {} is not a whole JSON record", n + 1)),
        };
        if gen < last {
            return Err(format!(
                "{file}: line {} goes back to generation {gen}",
                n + 1
            ));
        }
        if gen > g && settled {
            return Err(format!(
                "{file}: lines beyond the checkpoint's generation {g}"
            ));
        }
        last = gen;
        *per_gen.entry(gen).or_default() += 1;
        if let Some(i) = value.as_ref().and_then(|v| v.get("index")) {
            if !members.insert((gen, i.to_string())) {
                return Err(format!(
                    "{file}: line {} repeats front member {i} of generation {gen}",
                    n + 1
                ));
            }
        }
    }
    if let Some(missing) = (0..=g).find(|x| !per_gen.contains_key(x)) {
        return Err(format!("{file}: no line for generation {missing}"));
    }
    if file == "costs.jsonl" {
        if let Some((x, n)) = per_gen.iter().find(|(x, n)| **x <= g && **n > 1) {
            return Err(format!("{file}: {n} lines for generation {x}"));
        }
    }
    Ok(())
}

/// The result files of a run folder, named, as tests/common/run_folder.rs's `run_results`
/// reads them: `generations.csv` without its `wall_time_s` column (the only one that
/// varies between runs with the same results on one machine), `fronts.jsonl`, the final
/// files, the last checkpoint and the exported robots.
fn run_results(dir: &Path) -> Vec<(String, String)> {
    let read = |p: &Path| std::fs::read_to_string(p).unwrap_or_else(|e| format!("({e})"));
    let csv = read(&dir.join("generations.csv"));
    let wall = csv
        .lines()
        .next()
        .and_then(|h| h.split(',').position(|c| c == "wall_time_s"));
    let rows: Vec<String> = csv
        .lines()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(k, _)| Some(*k) != wall)
                .map(|(_, x)| x)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect();
    let mut out = vec![("generations.csv".to_string(), rows.join("\n"))];
    for f in [
        "fronts.jsonl",
        "final_population.json",
        "final_front.json",
        "checkpoint.json",
    ] {
        out.push((f.to_string(), read(&dir.join(f))));
    }
    let mut robots = Vec::new();
    files_under(&dir.join("robots"), &mut robots);
    robots.sort();
    for p in robots {
        let name = p.strip_prefix(dir).unwrap_or(&p).display().to_string();
        out.push((name, read(&p)));
    }
    out
}

fn files_under(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for p in std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
    {
        if p.is_dir() {
            files_under(&p, out);
        } else {
            out.push(p);
        }
    }
}

/// Folders of `dir` (sorted) for which `has` holds.
fn subfolders(dir: &Path, has: impl Fn(&Path) -> bool) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().is_dir() && has(&e.path()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Whether study folder `dir` holds the results of the uninterrupted `reference`: its
/// study.toml, every condition's config.toml and every run's result files ([`run_results`]).
pub fn same_study(dir: &Path, reference: &Path) -> Result<(), String> {
    let read = |p: &Path| std::fs::read_to_string(p).map_err(|e| e.to_string());
    let mut files = vec![(
        "study.toml".to_string(),
        read(&reference.join("study.toml")),
        read(&dir.join("study.toml")),
    )];
    for c in subfolders(reference, |p| p.join("config.toml").is_file()) {
        let f = format!("{c}/config.toml");
        files.push((f.clone(), read(&reference.join(&f)), read(&dir.join(&f))));
        for r in subfolders(&reference.join(&c), |p| p.join("run.json").is_file()) {
            let run = format!("{c}/{r}");
            if !dir.join(&run).join("run.json").is_file() {
                return Err(format!("{run} is missing after the resume"));
            }
            let want = run_results(&reference.join(&run));
            let got = run_results(&dir.join(&run));
            for ((name, w), (_, g)) in want.iter().zip(&got) {
                if w != g {
                    let line = w
                        .lines()
                        .zip(g.lines())
                        .position(|(a, b)| a != b)
                        .map_or(String::new(), |k| format!(", from line {}", k + 1));
                    return Err(format!(
                        "{run}/{name} differs from the uninterrupted study's{line}"
                    ));
                }
            }
            if want.len() != got.len() {
                return Err(format!(
                    "{run} has {} result files, the uninterrupted study {}",
                    got.len(),
                    want.len()
                ));
            }
        }
    }
    for (f, want, got) in files {
        if want != got {
            return Err(format!(
                "{f} differs from the uninterrupted study's ({})",
                match got {
                    Err(e) => e,
                    Ok(_) => "other content".into(),
                }
            ));
        }
    }
    Ok(())
}
