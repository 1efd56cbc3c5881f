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
