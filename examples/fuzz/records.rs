//! Two kinds on record folders (docs/runs.md, docs/study.md, docs/recovery.md):
//!
//! * record-edit: a finished run, study or repertoire with one value changed to another
//!   *valid* one (the file still parses, a config still validates), then `resume`,
//!   `status`, `report` (`repertoire`, `recover` for a repertoire) on it. A correct modevo
//!   notices: its records are tamper-evident, so exit 0 is silent acceptance — except after
//!   `resume --accept-edits`, when `status` must then say that the record was amended.
//! * study-kill: the tiny study killed -9 at a seeded moment of its first 1.5 s, then
//!   `resume` (or `study` again): it must finish with the uninterrupted study's results.

use crate::inputs::{args, copy_dir, s, Case, Check, Local, Pre, Shared, REPERTOIRE};
use crate::mutate::{pick, Rng8};
use rand::Rng;
use std::path::Path;

/// Byte ranges of the numbers of `text` outside strings; with `toml`, only values (after
/// `=`, arrays included), not keys, table headers or comments.
pub fn number_spans(text: &str, toml: bool) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let (mut i, mut in_str, mut value, mut depth) = (0, false, !toml, 0usize);
    while i < b.len() {
        let c = b[i];
        if in_str {
            match c {
                b'\\' => i += 1,
                b'"' => in_str = false,
                _ => {}
            }
            i += 1;
            continue;
        }
        let starts = (c.is_ascii_digit()
            || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit)))
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || matches!(b[i - 1], b'_' | b'.')));
        match c {
            b'"' => in_str = true,
            b'#' if toml => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'=' if toml => value = true,
            b'[' if toml && value => depth += 1,
            b']' if toml && value => depth = depth.saturating_sub(1),
            b'\n' if toml && depth == 0 => value = false,
            _ if value && starts => {
                let start = i;
                i += 1;
                while i < b.len()
                    && (b[i].is_ascii_digit() || matches!(b[i], b'.' | b'e' | b'E' | b'+' | b'-'))
                {
                    i += 1;
                }
                out.push((start, i));
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// `token` (a number) with one digit of its mantissa changed, so that it stays a number of
/// its type: a fraction digit to any other digit, an integer digit only to a smaller one
/// (an integer stays within its type's range) and a leading one never to 0. None if no
/// digit can change (e.g. `0`).
pub fn digit_edit(rng: &mut Rng8, token: &str) -> Option<String> {
    let b = token.as_bytes();
    let mant = token.find(['e', 'E']).unwrap_or(token.len());
    let body = usize::from(token.starts_with('-'));
    let dot = token[..mant].find('.').unwrap_or(mant);
    let digit = |c: u8| c.is_ascii_digit().then(|| c - b'0');
    let mut choices: Vec<(usize, u8)> = Vec::new();
    for (p, &c) in b.iter().enumerate().take(mant).skip(body) {
        if p == dot {
            continue;
        }
        let cur = digit(c)?;
        if p < dot {
            let leading = p == body && dot - body > 1;
            choices.extend((u8::from(leading)..cur).map(|d| (p, d)));
        } else {
            choices.extend((0..10u8).filter(|d| *d != cur).map(|d| (p, d)));
        }
    }
    if choices.is_empty() {
        return None;
    }
    let (p, d) = *pick(rng, &choices);
    let mut t = b.to_vec();
    t[p] = b'0' + d;
    String::from_utf8(t).ok()
}

/// Where byte `at` of `text` lies, for the case's description: the line, and the JSON key
/// or TOML `section.key` before it (or the CSV column).
fn context(text: &str, at: usize, format: Format) -> String {
    let line = text[..at].matches('\n').count() + 1;
    let name = match format {
        Format::Json => text[..at]
            .rfind("\":")
            .and_then(|e| text[..e].rfind('"').map(|s| text[s + 1..e].to_string())),
        Format::Toml => toml_key(text, at),
        Format::Csv => {
            let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
            let col = text[start..at].matches(',').count();
            text.lines()
                .next()
                .and_then(|h| h.split(',').nth(col))
                .map(str::to_string)
        }
    };
    match name {
        Some(n) => format!("line {line} ({n})"),
        None => format!("line {line}"),
    }
}

/// `section.key` of the TOML value at byte `at` (modevo writes one key a line).
fn toml_key(text: &str, at: usize) -> Option<String> {
    let before = &text[..at];
    let key_line = before.lines().rev().find(|l| l.contains('='))?;
    let key = key_line.split('=').next()?.trim();
    let section = before
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('['))
        .map(|l| l.trim().trim_matches(['[', ']']).to_string())
        .unwrap_or_default();
    Some(format!("{section}.{key}"))
}

#[derive(Clone, Copy, PartialEq)]
enum Format {
    Json,
    Toml,
    Csv,
}

/// One digit of one number of `text` changed (numbers `keep` admits), such that `valid`
/// holds for the new text and its bytes differ; the new text and what changed.
fn edit_number(
    rng: &mut Rng8,
    text: &str,
    format: Format,
    keep: impl Fn(&str, (usize, usize)) -> bool,
    valid: impl Fn(&str) -> bool,
) -> Option<(String, String)> {
    let spans: Vec<(usize, usize)> = number_spans(text, format == Format::Toml)
        .into_iter()
        .filter(|sp| keep(text, *sp))
        .collect();
    if spans.is_empty() {
        return None;
    }
    for _ in 0..40 {
        let (a, b) = *pick(rng, &spans);
        let old = &text[a..b];
        let Some(new) = digit_edit(rng, old) else {
            continue;
        };
        let mut t = text.to_string();
        t.replace_range(a..b, &new);
        if t != text && valid(&t) {
            return Some((t, format!("{old} → {new} at {}", context(text, a, format))));
        }
    }
    None
}

/// Keys of a run's config.toml that no one may change by hand: everything but
/// `experiment.generations` and `experiment.threads` (which `resume --generations` and
/// `--threads` set, docs/runs.md). [evaluation] and [physics] most often.
fn config_key_allowed(key: &str) -> bool {
    !matches!(key, "experiment.generations" | "experiment.threads")
}

/// The valid edit of one number of a config file (it must still validate).
fn edit_config(rng: &mut Rng8, text: &str) -> Option<(String, String)> {
    let focus = rng.random_bool(0.7);
    edit_number(
        rng,
        text,
        Format::Toml,
        |t, (a, _)| {
            toml_key(t, a).is_some_and(|k| {
                config_key_allowed(&k)
                    && (!focus
                        || k.starts_with("evaluation.")
                        || k.starts_with("physics.")
                        || k == "experiment.seed"
                        || k == "experiment.crossover_rate")
            })
        },
        |t| modevo::config::Config::from_toml(t, "config.toml").is_ok(),
    )
}

/// The record files of a run folder an edit picks from (weights by repetition).
const RUN_RECORD: &[&str] = &[
    "config.toml",
    "config.toml",
    "checkpoint.json",
    "checkpoint.json",
    "checkpoint.prev.json",
    "generations.csv",
    "generations.csv",
    "fronts.jsonl",
    "fronts.jsonl",
    "costs.jsonl",
];

/// One valid edit of `file` in run folder `run`: a digit of one of its numbers (in a
/// finished run every line is of a checkpointed generation, so none is a torn tail).
fn edit_run_file(rng: &mut Rng8, run: &Path, file: &str) -> Option<String> {
    let p = run.join(file);
    let text = std::fs::read_to_string(&p).ok()?;
    let (new, what) = match file {
        "config.toml" => edit_config(rng, &text)?,
        "generations.csv" => edit_number(
            rng,
            &text,
            Format::Csv,
            |t, (a, _)| t[..a].contains('\n'), // not the header
            |_| true,
        )?,
        f if f.ends_with(".jsonl") => edit_number(
            rng,
            &text,
            Format::Json,
            |_, _| true,
            |t| {
                t.lines()
                    .all(|l| serde_json::from_str::<serde_json::Value>(l).is_ok())
            },
        )?,
        _ => edit_number(
            rng,
            &text,
            Format::Json,
            |_, _| true,
            |t| serde_json::from_str::<serde_json::Value>(t).is_ok(),
        )?,
    };
    std::fs::write(&p, new).expect("write edited file");
    Some(what)
}

/// Picks a run-folder record file and edits it (a few files, should one offer no edit):
/// the file and what changed.
fn edit_some_run_file(rng: &mut Rng8, run: &Path) -> Option<(String, String)> {
    (0..10).find_map(|_| {
        let f = *pick(rng, RUN_RECORD);
        edit_run_file(rng, run, f).map(|w| (f.to_string(), w))
    })
}

/// `resume DIR` with, sometimes, `--accept-edits` (then `status DIR` must mention the
/// edit) and, for a run, `--generations 4` (continue past the finished 3).
fn resume(rng: &mut Rng8, target: &Path, run: bool) -> (Vec<String>, Option<Vec<String>>) {
    let mut a = args(&["resume", &s(target), "-q", "--threads", "1"]);
    if run && rng.random_bool(0.4) {
        a.extend(args(&["--generations", "4"]));
    }
    let accept = rng.random_bool(0.15).then(|| {
        a.push("--accept-edits".into());
        args(&["status", &s(target)])
    });
    (a, accept)
}

fn status(rng: &mut Rng8, target: &Path) -> Vec<String> {
    let mut a = args(&["status", &s(target)]);
    if rng.random_bool(0.3) {
        a.push("--json".into());
    }
    a
}

/// The case of edit `edit` (file, what changed; None: none could be made, so the case
/// checks nothing more than any command's outcome).
fn edited(edit: Option<(String, String)>, a: Vec<String>, accept: Option<Vec<String>>) -> Case {
    match edit {
        Some((file, what)) => {
            let mut c = Case::plain(what.clone(), a);
            c.check = Check::Edited { file, what, accept };
            c
        }
        None => Case::plain("no edit could be made".into(), a),
    }
}

pub fn record_edit(rng: &mut Rng8, sh: &Shared, l: &Local, dir: &Path) -> Case {
    match rng.random_range(0..10) {
        6 | 7 if sh.study.is_some() => study_edit(rng, sh, dir),
        8 | 9 if sh.repertoire.is_some() => repertoire_edit(rng, sh, l, dir),
        _ => run_edit(rng, sh, dir),
    }
}

fn run_edit(rng: &mut Rng8, sh: &Shared, dir: &Path) -> Case {
    let exp = dir.join("exp");
    let run = exp.join("run_000");
    copy_dir(&sh.run, &run);
    let edit = edit_some_run_file(rng, &run).map(|(f, w)| (f.clone(), format!("run_000/{f}: {w}")));
    let target = if rng.random_bool(0.7) { &run } else { &exp };
    let (a, accept) = match rng.random_range(0..10) {
        0..=4 => resume(rng, target, true),
        5..=7 => (status(rng, target), None),
        _ => (
            args(&["report", &s(target), "--out", &s(&dir.join("report"))]),
            None,
        ),
    };
    edited(edit, a, accept)
}

fn study_edit(rng: &mut Rng8, sh: &Shared, dir: &Path) -> Case {
    let st = dir.join("study");
    copy_dir(sh.study.as_ref().expect("a study"), &st);
    let src = dir.join("study_src");
    copy_dir(sh.study_file.parent().expect("study_src"), &src);
    let conditions: Vec<String> = {
        let mut c: Vec<String> = std::fs::read_dir(&st)
            .map(|d| {
                d.flatten()
                    .filter(|e| e.path().join("config.toml").is_file())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        c.sort();
        c
    };
    let cond = pick(rng, &conditions).clone();
    let mut run_level = false;
    let edit = match rng.random_range(0..6) {
        0 => {
            let p = st.join("study.toml");
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            let runs: toml::Table = text.parse().unwrap_or_default();
            let n = runs.get("runs").and_then(|v| v.as_integer()).unwrap_or(1);
            let m = n + rng.random_range(1..=2);
            let new = text.replace(&format!("runs = {n}"), &format!("runs = {m}"));
            (new != text).then(|| {
                std::fs::write(&p, &new).expect("write study.toml");
                (
                    "study.toml".to_string(),
                    format!("study.toml: runs {n} → {m}"),
                )
            })
        }
        1 | 2 => {
            let p = st.join(&cond).join("config.toml");
            let text = std::fs::read_to_string(&p).unwrap_or_default();
            edit_config(rng, &text).map(|(new, w)| {
                std::fs::write(&p, new).expect("write config.toml");
                (
                    "config.toml".to_string(),
                    format!("{cond}/config.toml: {w}"),
                )
            })
        }
        3 => {
            std::fs::write(st.join(&cond).join("config.toml"), "").expect("empty config");
            Some(("config.toml".into(), format!("{cond}/config.toml emptied")))
        }
        _ => {
            run_level = true;
            edit_some_run_file(rng, &st.join(&cond).join("run_000"))
                .map(|(f, w)| (f.clone(), format!("{cond}/run_000/{f}: {w}")))
        }
    };
    let (a, accept) = match rng.random_range(0..10) {
        0..=4 => resume(rng, &st, false),
        5..=7 => (status(rng, &st), None),
        // report takes a condition's experiment folder, which holds the run folders
        8 if run_level => (
            args(&[
                "report",
                &s(&st.join(&cond)),
                "--out",
                &s(&dir.join("report")),
            ]),
            None,
        ),
        _ => (
            args(&["study", &s(&src.join("study.toml")), "--out", &s(&st), "-q"]),
            None,
        ),
    };
    edited(edit.map(|(f, w)| (f, format!("study {w}"))), a, accept)
}

fn repertoire_edit(rng: &mut Rng8, sh: &Shared, l: &Local, dir: &Path) -> Case {
    let rep = dir.join("rep");
    copy_dir(sh.repertoire.as_ref().expect("a repertoire"), &rep);
    let json = rng.random_bool(0.6);
    let edit = if json {
        let p = rep.join("repertoire.json");
        let text = std::fs::read_to_string(&p).unwrap_or_default();
        edit_number(
            rng,
            &text,
            Format::Json,
            |_, _| true,
            |t| serde_json::from_str::<serde_json::Value>(t).is_ok(),
        )
        .map(|(new, w)| {
            std::fs::write(&p, new).expect("write repertoire.json");
            ("repertoire.json", format!("repertoire.json: {w}"))
        })
    } else {
        let p = rep.join("progress.csv");
        let text = std::fs::read_to_string(&p).unwrap_or_default();
        let mut lines: Vec<&str> = text.split_inclusive('\n').collect();
        // line 3 (a middle row of the 3 batches) or line 2 (the first data row)
        let k = if rng.random_bool(0.5) { 2 } else { 1 };
        let cut = if k < lines.len() {
            lines.remove(k).trim_end().to_string()
        } else {
            String::new()
        };
        std::fs::write(&p, lines.concat()).expect("write progress.csv");
        (!cut.is_empty()).then(|| {
            (
                "progress.csv",
                format!("progress.csv: line {} ({cut:?}) deleted", k + 1),
            )
        })
    };
    let mut a = args(&[
        "repertoire",
        &s(&l.genome),
        "--out",
        &s(&rep),
        "--config",
        &s(&l.tiny),
    ]);
    a.extend(args(REPERTOIRE));
    match rng.random_range(0..10) {
        0..=5 => {} // the same command: continues (here: finds it finished)
        6 | 7 => {
            // a larger --evaluations extends a finished repertoire
            if let Some(i) = a.iter().position(|x| x == "--evaluations") {
                a[i + 1] = "32".into();
            }
        }
        _ => a = args(&["recover", &s(&rep), "--fail", "0"]),
    }
    edited(
        edit.map(|(f, w)| (f.to_string(), format!("repertoire {w}"))),
        a,
        None,
    )
}

// ---------------------------------------------------------------- killed studies

/// The tiny study started into a fresh folder and killed -9 at a seeded moment of its
/// first 1.5 s; then `resume` (70 %) or `study` again on the same `--out` (and `study`
/// whenever the kill came before the folder's study.toml was written, when there is no
/// study to resume). The case's check compares the result with the shared uninterrupted
/// study.
pub fn study_kill(rng: &mut Rng8, sh: &Shared, dir: &Path) -> Case {
    let Some(reference) = &sh.study else {
        return Case::plain("no reference study".into(), args(&["--version"]));
    };
    let src = dir.join("study_src");
    copy_dir(sh.study_file.parent().expect("study_src"), &src);
    let out = dir.join("study");
    let study = args(&[
        "study",
        &s(&src.join("study.toml")),
        "--out",
        &s(&out),
        "-q",
    ]);
    let at = rng.random_range(0.0..1.5);
    let again = rng.random_bool(0.3);
    let main = if again {
        study.clone()
    } else {
        args(&["resume", &s(&out), "-q"])
    };
    let mut c = Case::plain(
        format!(
            "study killed -9 after {at:.3} s, then {}",
            if again { "study again" } else { "resume" }
        ),
        main,
    );
    c.pre = Some(Pre {
        args: study.clone(),
        kill_after: std::time::Duration::from_secs_f64(at),
        fallback: Some((out.join("study.toml"), study)),
    });
    c.check = Check::SameAs {
        dir: out,
        reference: reference.clone(),
    };
    c
}
