//! A seeded, structure-aware fuzzer of modevo's inputs (docs/fuzz.md): genomes (JSON),
//! configs (TOML), MJCF models, CLI values, corrupted run folders, records edited to other
//! valid values, device files, killed studies and non-finite values, each fed to the real
//! release binary as a subprocess. Every outcome is classified (ok, clean error, unclear
//! error, slow, hang, crash, panic, silent acceptance, diverged) and counted per input
//! kind.
//!
//! ```text
//! cargo build --release
//! cargo run --release --example fuzz -- --seconds 600 --seed 1
//! ```
//!
//! Options: `--seconds S` (default 60), `--seed N` (1), `--cases N`, `--case N` (rerun one
//! case), `--kinds genome,config,mjcf,cli,run-folder,record-edit,device,study-kill,non-finite`,
//! `--timeout S` per case (30),
//! `--jobs J` (1), `--bin PATH` (target/release/modevo beside this example), `--work DIR`
//! (target/fuzz), `--keep` (keep findings' folders in DIR/findings), `--fail-on-silent`
//! (silent acceptance fails the session too), `--verbose`. Exit status: 0, or 1 when a
//! case crashed, panicked, hung or diverged (or was silently accepted, with
//! `--fail-on-silent`).

mod harness;
mod history;
mod inputs;
mod mutate;
mod records;
mod values;

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

fn usage(msg: &str) -> ExitCode {
    eprintln!("error: {msg}\nusage: fuzz [--seconds S] [--seed N] [--cases N] [--case N] [--kinds K,..] [--timeout S] [--jobs J] [--bin PATH] [--work DIR] [--keep] [--fail-on-silent] [--verbose]");
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let default_bin = std::env::current_exe()
        .ok()
        .and_then(|p| Some(p.parent()?.parent()?.join("modevo")))
        .unwrap_or_else(|| root.join("target/release/modevo"));
    let mut opts = harness::Options {
        bin: default_bin,
        root: root.clone(),
        work: root.join("target/fuzz"),
        seed: 1,
        seconds: 60.0,
        max_cases: None,
        only_case: None,
        case_timeout: Duration::from_secs(30),
        kinds: vec![],
        jobs: 1,
        keep: false,
        verbose: false,
        skip_budget: false,
    };
    let mut fail_on_silent = false;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |name: &str| args.next().ok_or(format!("{name} needs a value"));
        let r: Result<(), String> = (|| {
            match a.as_str() {
                "--seconds" => {
                    opts.seconds = value(&a)?.parse().map_err(|e| format!("--seconds: {e}"))?
                }
                "--seed" => opts.seed = value(&a)?.parse().map_err(|e| format!("--seed: {e}"))?,
                "--cases" => {
                    opts.max_cases = Some(value(&a)?.parse().map_err(|e| format!("--cases: {e}"))?)
                }
                "--case" => {
                    opts.only_case = Some(value(&a)?.parse().map_err(|e| format!("--case: {e}"))?)
                }
                "--timeout" => {
                    let s: f64 = value(&a)?.parse().map_err(|e| format!("--timeout: {e}"))?;
                    opts.case_timeout = Duration::from_secs_f64(s.max(0.1));
                }
                "--jobs" => opts.jobs = value(&a)?.parse().map_err(|e| format!("--jobs: {e}"))?,
                "--bin" => opts.bin = PathBuf::from(value(&a)?),
                "--work" => opts.work = PathBuf::from(value(&a)?),
                "--kinds" => {
                    opts.kinds = value(&a)?
                        .split(',')
                        .map(|k| inputs::Kind::parse(k.trim()).ok_or(format!("unknown kind {k:?}")))
                        .collect::<Result<_, _>>()?
                }
                "--keep" => opts.keep = true,
                "--fail-on-silent" => fail_on_silent = true,
                "--verbose" => opts.verbose = true,
                other => return Err(format!("unknown option {other:?}")),
            }
            Ok(())
        })();
        if let Err(e) = r {
            return usage(&e);
        }
    }
    if !opts.bin.exists() {
        return usage(&format!(
            "{} does not exist: run `cargo build --release` first (or pass --bin)",
            opts.bin.display()
        ));
    }
    eprintln!(
        "fuzz: seed {}, {} s, binary {}, work {}",
        opts.seed,
        opts.seconds,
        opts.bin.display(),
        opts.work.display()
    );
    let report = match harness::run(&opts) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    println!(
        "\n{} cases in {:.0} s (seed {}):\n\n{}",
        report.cases,
        report.seconds,
        opts.seed,
        report.table()
    );
    for f in &report.findings {
        println!(
            "- case {} [{}] {}: {} | modevo {}\n  {}",
            f.case,
            f.kind.name(),
            f.class.name(),
            f.what,
            f.args.join(" "),
            f.detail.replace('\n', "\n  ")
        );
    }
    let failures = report.failures(fail_on_silent);
    if failures > 0 {
        println!(
            "\n{failures} failing case(s); rerun one with --case N{}",
            if opts.keep { "" } else { " --keep" }
        );
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}
