//! A short, deterministic pass of the fuzzer of `examples/fuzz` (docs/fuzz.md) over the
//! input kinds of [`SHORT_PASS`] against the binary under test: no input may crash, panic
//! or hang it, nor a killed study diverge. The full pass is `make fuzz` (10 minutes, every
//! kind).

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
#[allow(dead_code)]
#[path = "../examples/fuzz/records.rs"]
mod records;
#[allow(dead_code)]
#[path = "../examples/fuzz/values.rs"]
mod values;

use std::path::PathBuf;
use std::time::Duration;

/// The kinds of the short pass: every kind but record-edit, device and non-finite, which
/// find silent acceptances and hangs in the binary of today (run folders not yet
/// tamper-evident, device files read without a bound, a few non-finite values taken;
/// docs/fuzz.md): add them here once those are fixed.
const SHORT_PASS: [inputs::Kind; 9] = [
    inputs::Kind::Genome,
    inputs::Kind::Config,
    inputs::Kind::Mjcf,
    inputs::Kind::Cli,
    inputs::Kind::RunFolder,
    inputs::Kind::RecordEdit,
    inputs::Kind::Device,
    inputs::Kind::StudyKill,
    inputs::Kind::NonFinite,
];

#[test]
fn a_short_seeded_pass_finds_no_crash_panic_hang_or_silent_acceptance() {
    let work = tempfile::tempdir().unwrap();
    let opts = harness::Options {
        bin: PathBuf::from(env!("CARGO_BIN_EXE_modevo")),
        root: PathBuf::from(env!("CARGO_MANIFEST_DIR")),
        work: work.path().to_owned(),
        seed: 20_251,
        seconds: 600.0, // a bound only: the pass stops after its cases
        max_cases: Some(72),
        only_case: None,
        case_timeout: Duration::from_secs(60),
        kinds: SHORT_PASS.to_vec(),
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
    assert_eq!(report.cases + report.skipped, 72);
    for kind in SHORT_PASS {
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

#[test]
fn record_edits_change_one_digit_and_keep_numbers_valid() {
    use rand::SeedableRng;
    let config = modevo::config::Config::default().to_toml();
    let spans = records::number_spans(&config, true);
    assert!(spans.len() > 30, "{spans:?}");
    for (a, b) in &spans {
        // values only: never a key or a table header
        let line_start = config[..*a].rfind('\n').map_or(0, |i| i + 1);
        let line = &config[line_start..];
        assert!(!line.starts_with('['), "{line}");
        assert!(config[*a..*b].parse::<f64>().is_ok(), "{}", &config[*a..*b]);
    }
    let json = r#"{"a":[0.125,-3.5e-7,12,255,1],"s":"x9","n":10}"#;
    assert_eq!(records::number_spans(json, false).len(), 6);
    for seed in 0..200 {
        let mut rng = mutate::Rng8::seed_from_u64(seed);
        for tok in ["0.125", "-3.5e-7", "12", "255", "31", "9223372036854775807"] {
            let new = records::digit_edit(&mut rng, tok).unwrap();
            assert_ne!(new, tok);
            assert_eq!(new.len(), tok.len());
            if let Ok(i) = tok.parse::<i64>() {
                // an integer only shrinks (stays in its type) and keeps its leading digit
                let j: i64 = new.parse().unwrap();
                assert!(j.abs() < i.abs() && !new.starts_with('0'), "{tok} → {new}");
            } else {
                new.parse::<f64>().unwrap();
            }
        }
        assert_eq!(records::digit_edit(&mut rng, "0"), None);
    }
}

#[test]
fn float_keys_come_from_the_defaults_and_every_terrain_kind() {
    let keys = values::float_keys(&inputs::vocab().unwrap()).unwrap();
    let names: Vec<String> = keys.iter().map(|k| k.name()).collect();
    for want in [
        "evaluation.duration",
        "physics.timestep",
        "evaluation.max_com_drop",
        "genome.mutation.weight_sigma",
        "environment.angle (terrain = \"slope\")",
        "environment.resolution (terrain = \"rugged\")",
        "environment.depth (terrain = \"steps\")",
        "environment.size (terrain = \"file\")",
        "task.heading (kind = \"heading\")",
    ] {
        assert!(names.iter().any(|n| n == want), "{want} not in {names:?}");
    }
    assert!(!names.iter().any(|n| n.starts_with("experiment.population")));
}

#[test]
fn the_study_comparison_ignores_wall_times_and_finds_a_changed_result() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("base.toml"), inputs::TINY).unwrap();
    let file = dir.path().join("study.toml");
    std::fs::write(&file, inputs::STUDY).unwrap();
    let reference = dir.path().join("reference");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_modevo"))
        .arg("study")
        .arg(&file)
        .arg("--out")
        .arg(&reference)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let copy = dir.path().join("copy");
    inputs::copy_dir(&reference, &copy);
    history::same_study(&copy, &reference).unwrap();
    // Another wall time is the same result.
    let csv = copy.join("paper/run_000/generations.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let wall = lines[0]
        .split(',')
        .position(|c| c == "wall_time_s")
        .unwrap();
    let mut f: Vec<String> = lines[1].split(',').map(str::to_string).collect();
    f[wall] = "999.5".into();
    lines[1] = f.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    history::same_study(&copy, &reference).unwrap();
    // Another front is not.
    let fronts = copy.join("blind/run_000/fronts.jsonl");
    let text = std::fs::read_to_string(&fronts).unwrap();
    std::fs::write(&fronts, text.replacen("\"dis\":0.", "\"dis\":1.", 1)).unwrap();
    let e = history::same_study(&copy, &reference).unwrap_err();
    assert!(e.contains("blind/run_000/fronts.jsonl"), "{e}");
}
