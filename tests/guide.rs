//! docs/guide.md, executed: every ```` ```sh ```` block of the guide, in order, in one
//! temporary folder, each as `bash -e -o pipefail`; a command that exits non-zero fails
//! the test, naming the block and its line.
//!
//! What the guide says is what runs, but for this rewrite, all of it:
//! - every word `configs/NAME.toml` becomes `tiny.toml`, the tiny config [`TINY`] written
//!   into the folder (the quick config's physics and replicates; 4 robots of at most 4
//!   modules, 2 generations, 0.3 s settle + 0.5 s runs);
//! - a line `make run RUN_DIR=DIR` becomes the Makefile's own `run:` recipe, read from the
//!   Makefile, with `$(MODEVO)` → `modevo` and `$(RUN_DIR)` → `DIR` (its prerequisite
//!   `build` — install-deps, cargo build — is what `cargo test` has already done);
//! - `PATH` starts with a `bin/` folder holding `modevo` (a link to the binary cargo built)
//!   and a stand-in `sbatch` (tests/common/cli.rs: it runs the array's task 0 at once and
//!   records its arguments in `bin/sbatch.args`);
//! - `python/` and `scripts/` in the folder are links to the checkout's.
//!
//! The export block needs Python `mujoco` and `numpy` on the `python3` of `PATH`, as
//! tests/export.rs does; without them the test fails and says so (no block is skipped).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

const GUIDE: &str = "docs/guide.md";
const MAKEFILE: &str = "Makefile";
/// Fewer blocks than this means the guide lost a step (or the parser lost blocks).
const MIN_BLOCKS: usize = 10;

/// The tiny config every `configs/*.toml` of the guide becomes.
const TINY: &str = r#"# tests/guide.rs: configs/quick.toml's engine, physics and replicates, at a few seconds' scale.
[experiment]
name = "guide"
seed = 1
runs = 1
population = 4
generations = 2
threads = 1

[physics]
engine = "mujoco-4"
friction_model = "stick"
contacts = "stiff"
joint_limits = "stiff"

[evaluation]
settle_time = 0.3
duration = 0.5
max_com_drop = 0.05
replicates = 3
aggregate = "worst"

[development]
max_modules = 4
"#;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// One ```` ```sh ```` block: the line of its opening fence (1-based) and its text.
struct Block {
    line: usize,
    text: String,
}

/// The guide's `sh` blocks, in order. Every fence must open as ```` ```sh ```` or
/// ```` ```text ````, so that no command block escapes under another language tag.
fn sh_blocks(guide: &str) -> Vec<Block> {
    let mut blocks = Vec::new();
    let mut open: Option<(usize, bool, String)> = None;
    for (i, line) in guide.lines().enumerate() {
        let fence = line.trim_start();
        if !fence.starts_with("```") {
            if let Some((_, _, text)) = open.as_mut() {
                text.push_str(line);
                text.push('\n');
            }
            continue;
        }
        match open.take() {
            None => {
                let lang = fence.trim_start_matches('`').trim();
                assert!(
                    lang == "sh" || lang == "text",
                    "{GUIDE}:{}: a fence must be ```sh (executed) or ```text, not {fence:?}",
                    i + 1
                );
                open = Some((i + 1, lang == "sh", String::new()));
            }
            Some((line, sh, text)) => {
                assert_eq!(fence, "```", "{GUIDE}:{}: a closing fence", i + 1);
                if sh {
                    blocks.push(Block { line, text });
                }
            }
        }
    }
    assert!(open.is_none(), "{GUIDE}: a fence is never closed");
    blocks
}

/// The Makefile's `run:` recipe for `RUN_DIR=dir`, as shell lines.
fn make_run(makefile: &str, dir: &str) -> Vec<String> {
    let recipe: Vec<String> = makefile
        .lines()
        .skip_while(|l| !l.starts_with("run:"))
        .skip(1)
        .take_while(|l| l.starts_with('\t'))
        .map(|l| {
            l.trim_start_matches('\t')
                .trim_start_matches('@')
                .replace("$(MODEVO)", "modevo")
                .replace("$(RUN_DIR)", dir)
        })
        .collect();
    assert!(!recipe.is_empty(), "{MAKEFILE}: no `run:` recipe");
    for l in &recipe {
        assert!(
            !l.contains("$("),
            "{MAKEFILE}: `run:` uses a variable the guide's rewrite does not know: {l}"
        );
    }
    recipe
}

/// The rewrite of one block (the module's doc lists it): `make run` first, then configs.
fn rewrite(block: &str, makefile: &str) -> String {
    let mut lines = Vec::new();
    for line in block.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        if words.first() == Some(&"make") {
            let dir = match words.as_slice() {
                ["make", "run", arg, ..] if arg.starts_with("RUN_DIR=") => {
                    arg.trim_start_matches("RUN_DIR=")
                }
                _ => panic!("{GUIDE}: no rewrite for the make command {line:?}"),
            };
            lines.extend(make_run(makefile, dir));
        } else {
            lines.push(line.to_string());
        }
    }
    let mut out = String::new();
    for line in lines {
        let words: Vec<&str> = line
            .split(' ')
            .map(|w| {
                if w.starts_with("configs/") && w.ends_with(".toml") {
                    "tiny.toml"
                } else {
                    w
                }
            })
            .collect();
        out.push_str(&words.join(" "));
        out.push('\n');
    }
    out
}

fn link(from: &Path, to: &Path) {
    std::os::unix::fs::symlink(from, to)
        .unwrap_or_else(|e| panic!("link {} -> {}: {e}", to.display(), from.display()));
}

#[test]
fn the_guide_has_its_steps_and_the_rewrite_is_what_the_module_says() {
    let guide = std::fs::read_to_string(root().join(GUIDE)).unwrap();
    let makefile = std::fs::read_to_string(root().join(MAKEFILE)).unwrap();
    let blocks = sh_blocks(&guide);
    assert!(
        blocks.len() >= MIN_BLOCKS,
        "{GUIDE}: {} sh blocks, at least {MIN_BLOCKS} expected",
        blocks.len()
    );
    assert_eq!(
        blocks.len(),
        guide.lines().filter(|l| l.trim() == "```sh").count(),
        "every ```sh fence is a block"
    );
    let all: String = blocks.iter().map(|b| b.text.as_str()).collect();
    for step in [
        "make run",
        "modevo status",
        "summary.md",
        "modevo view",
        "modevo eval",
        "modevo damage",
        "modevo export",
        "python3 python/modevo_drive.py",
        "modevo crossval",
        "--engine rapier",
        "modevo repertoire",
        "modevo recover",
        "scripts/slurm/submit.sh",
    ] {
        assert!(all.contains(step), "{GUIDE}: no sh block runs {step:?}");
    }
    for b in &blocks {
        assert!(
            b.text
                .lines()
                .any(|l| !l.trim().is_empty() && !l.trim().starts_with('#')),
            "{GUIDE}:{}: an sh block with no command",
            b.line
        );
        let r = rewrite(&b.text, &makefile);
        assert!(!r.contains("configs/"), "{GUIDE}:{}: {r}", b.line);
        assert!(!r.contains("make "), "{GUIDE}:{}: {r}", b.line);
    }
    assert_eq!(
        rewrite("make run RUN_DIR=runs/x\n", &makefile)
            .lines()
            .filter(|l| l.starts_with("modevo "))
            .collect::<Vec<_>>(),
        [
            "modevo run --config tiny.toml --out runs/x",
            "modevo report runs/x --out runs/x/report"
        ]
    );
    assert_eq!(
        rewrite(
            "modevo eval g.json --config configs/paper.toml --json\n",
            &makefile
        ),
        "modevo eval g.json --config tiny.toml --json\n"
    );
}

#[test]
fn every_sh_block_of_the_guide_runs() {
    let started = Instant::now();
    let guide = std::fs::read_to_string(root().join(GUIDE)).unwrap();
    let makefile = std::fs::read_to_string(root().join(MAKEFILE)).unwrap();
    let blocks = sh_blocks(&guide);
    if guide.contains("python3 ") {
        // The guide drives an exported robot in Python: fails unless python3 can.
        common::tools::python_with_mujoco();
    }

    let t = tempfile::tempdir().unwrap();
    let dir = t.path();
    std::fs::write(dir.join("tiny.toml"), TINY).unwrap();
    let bin: PathBuf = common::cli::stand_in_sbatch(dir);
    link(Path::new(env!("CARGO_BIN_EXE_modevo")), &bin.join("modevo"));
    for d in ["python", "scripts"] {
        link(&root().join(d), &dir.join(d));
    }
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());

    let mut executed = Vec::new();
    for (k, b) in blocks.iter().enumerate() {
        let script = rewrite(&b.text, &makefile);
        let t0 = Instant::now();
        let o = Command::new("bash")
            .args(["-e", "-o", "pipefail", "-c", &script])
            .current_dir(dir)
            .env("PATH", &path)
            .env_remove("SLURM_ARRAY_TASK_ID")
            .env_remove("MODEVO")
            .output()
            .unwrap();
        let (out, err) = common::cli::text(&o);
        assert!(
            o.status.success(),
            "{GUIDE}:{}: block {k} failed ({:?})\n--- as run:\n{script}--- stdout:\n{out}\n--- stderr:\n{err}",
            b.line,
            o.status
        );
        eprintln!(
            "{GUIDE}:{}: block {k} ok in {:.1} s",
            b.line,
            t0.elapsed().as_secs_f64()
        );
        executed.push(b.line);
    }
    assert_eq!(
        executed,
        blocks.iter().map(|b| b.line).collect::<Vec<_>>(),
        "every block ran, in order"
    );

    // What the guide says its commands write.
    for f in [
        "runs/first/run_000/final_front.json",
        "runs/first/report/summary.md",
        "runs/first/report/index.html",
        "runs/first/report/luck.csv",
        "runs/first/report/robots/fastest/genome.json",
        "fastest.html",
        "fastest/robot.xml",
        "fastest/controller.json",
        "runs/first/crossval/crossval.md",
        "fastest-repertoire/archive.csv",
        "fastest-repertoire/archive.png",
        "fastest-repertoire/recovery_j0.json",
    ] {
        assert!(dir.join(f).is_file(), "the guide's commands wrote no {f}");
    }
    // The Slurm block: submit.sh called sbatch once, for a one-task array (the tiny
    // config's one run), and the stand-in's task 0 finished that run.
    let args = std::fs::read_to_string(bin.join("sbatch.args")).expect("sbatch was called");
    assert_eq!(args.lines().count(), 1, "{args}");
    assert!(args.contains("--array=0-0 "), "{args}");
    assert!(args.contains("--cpus-per-task=8"), "{args}");
    assert!(args.contains("experiment.sbatch"), "{args}");
    let task_log = std::fs::read_to_string(dir.join("runs/paper/task.log")).unwrap_or_default();
    assert!(
        dir.join("runs/paper/run_000/final_front.json").is_file(),
        "the Slurm task did not finish its run:\n{task_log}"
    );
    eprintln!(
        "{} blocks of {GUIDE} in {:.1} s",
        blocks.len(),
        started.elapsed().as_secs_f64()
    );
}
