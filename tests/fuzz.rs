//! A short, deterministic pass of the fuzzer of `examples/fuzz` (docs/fuzz.md) over every
//! input kind against the binary under test: no input may crash, panic or hang it. The
//! full pass is `make fuzz` (10 minutes).

#[allow(dead_code)]
#[path = "../examples/fuzz/harness.rs"]
mod harness;
#[allow(dead_code)]
#[path = "../examples/fuzz/history.rs"]
mod history;
#[allow(dead_code)]
#[path = "../examples/fuzz/inputs.rs"]
mod inputs;
#[allow(dead_code)]
#[path = "../examples/fuzz/mutate.rs"]
mod mutate;

use std::path::PathBuf;
use std::time::Duration;

#[test]
fn a_short_seeded_pass_finds_no_crash_panic_hang_or_silent_acceptance() {
    let work = tempfile::tempdir().unwrap();
    let opts = harness::Options {
        bin: PathBuf::from(env!("CARGO_BIN_EXE_modevo")),
        root: PathBuf::from(env!("CARGO_MANIFEST_DIR")),
        work: work.path().to_owned(),
        seed: 20_251,
        seconds: 600.0, // a bound only: the pass stops after its cases
        max_cases: Some(60),
        only_case: None,
        case_timeout: Duration::from_secs(60),
        kinds: inputs::Kind::ALL.to_vec(),
        jobs: 2,
        keep: false,
        verbose: false,
        // Budget cases can only be slow, never a failure; skipping them keeps the pass short.
        skip_budget: true,
    };
    let report = harness::run(&opts).unwrap();
    eprintln!("{}", report.table());
    for f in &report.findings {
        eprintln!(
            "case {} [{}] {}: {} | modevo {}\n  {}",
            f.case,
            f.kind.name(),
            f.class.name(),
            f.what,
            f.args.join(" "),
            f.detail
        );
    }
    assert_eq!(report.cases + report.skipped, 60);
    for kind in inputs::Kind::ALL {
        let n: usize = report
            .counts
            .iter()
            .filter(|((k, _), _)| *k == kind)
            .map(|(_, n)| n)
            .sum();
        assert!(n > 0, "no {} case ran", kind.name());
    }
    assert_eq!(
        report.failures(true),
        0,
        "crashes, panics, hangs or silent acceptance (see the cases above)"
    );
}

#[test]
fn mutations_are_reproducible_from_the_seed() {
    use rand::SeedableRng;
    let doc: serde_json::Value =
        serde_json::from_str(include_str!("golden/walker_genome.json")).unwrap();
    let run = |seed| {
        let mut rng = mutate::Rng8::seed_from_u64(seed);
        let mut d = doc.clone();
        let what: Vec<String> = (0..5)
            .map(|_| mutate::mutate_json(&mut rng, &mut d))
            .collect();
        (what, mutate::splice_raw(&d.to_string()))
    };
    assert_eq!(run(3), run(3));
    assert_ne!(run(3), run(4));
}

#[test]
fn the_history_check_accepts_a_whole_run_and_refuses_a_cut_one() {
    let dir = tempfile::tempdir().unwrap();
    let exp = dir.path().join("exp");
    let cfg = dir.path().join("tiny.toml");
    std::fs::write(&cfg, inputs::TINY).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(["run", "--config", cfg.to_str().unwrap(), "--out"])
        .arg(&exp)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run = exp.join("run_000");
    history::check(&run, true).unwrap();
    let csv = run.join("generations.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines.remove(2); // generation 1's row
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let e = history::check(&run, false).unwrap_err();
    assert!(e.contains("generations.csv"), "{e}");
}
