//! Fixed-body mode (`[genome] fixed_body`, docs/config.md): only controllers evolve, every
//! individual of a run develops into the given body, the run folder keeps its own copy of
//! the body (resume, status, report and crossval need nothing else), runs are
//! reproducible and resume exactly after kill -9, a Slurm task finds the body, and a bad
//! body is a clear error.

mod common;

use common::cli::{assert_clean_failure, kill_after, ok, text};
use common::in_pool;
use common::run_folder::{full_run, run_results, TINY_TOML};
use modevo::config::Config;
use modevo::experiment::{RobotVariation, Run, RunStatus};
use modevo::genome::examples::quadruped_genome;
use modevo::genome::{Genome, JointAxis, Node};
use modevo::moo::{make_offspring, RankCrowding};
use modevo::phenotype::develop;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::AtomicBool;

/// The body: the example quadruped, of which `[development] max_modules = 4` grows the
/// front body, both thighs and the rear body (4 modules, 3 joints, 4 nodes).
fn body() -> Genome {
    quadruped_genome()
}

/// Writes the body to `dir/bodies/quad.json` and a tiny config naming it by the relative
/// path `bodies/quad.json` to `dir/fixed.toml`; returns the config's path.
fn fixed_config(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir.join("bodies")).unwrap();
    body().save(dir.join("bodies/quad.json")).unwrap();
    let p = dir.join("fixed.toml");
    let toml = format!("{TINY_TOML}[genome]\nfixed_body = \"bodies/quad.json\"\n");
    std::fs::write(&p, toml).unwrap();
    p
}

fn modevo_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_modevo"))
        .args(args)
        .current_dir(cwd)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap()
}

fn genomes_of_fronts(dir: &Path) -> Vec<Genome> {
    std::fs::read_to_string(dir.join("fronts.jsonl"))
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            Genome::from_json_str(&v["genome"].to_string()).unwrap()
        })
        .collect()
}

#[test]
fn every_individual_of_a_fixed_body_run_develops_into_the_given_body() {
    let t = tempfile::tempdir().unwrap();
    let config = Config::load(&fixed_config(t.path())).unwrap();
    assert_eq!(config.genome.fixed_body_genome.as_deref(), Some(&body()));
    let dev = config.develop();
    let expected = develop(&body(), &dev);
    assert_eq!((expected.modules.len(), expected.joints.len()), (4, 3));
    let check = |g: &Genome, what: &str| {
        assert!(g.same_body(&body()), "{what}: body genes changed");
        assert_eq!(develop(g, &dev), expected, "{what}: another phenotype");
        // Random controllers: nobody has the body file's own (all-zero) global MLP.
        assert_ne!(g.global, body().global, "{what}: the file's controller");
    };

    let dir = t.path().join("run");
    let mut run = Run::create(&config, 0, &dir).unwrap();
    let first: Vec<Genome> = run
        .checkpoint
        .population
        .iter()
        .map(|i| i.genome.clone())
        .collect();
    for (i, g) in first.iter().enumerate() {
        assert!(!first[..i].contains(g), "random controllers differ");
    }
    loop {
        let g = run.checkpoint.generation;
        for (k, ind) in run.checkpoint.population.iter().enumerate() {
            check(&ind.genome, &format!("generation {g}, individual {k}"));
        }
        match run.advance(&AtomicBool::new(true), |_| {}).unwrap() {
            RunStatus::Interrupted(_) => continue,
            RunStatus::Finished => break,
        }
    }
    let last: Vec<Genome> = run
        .checkpoint
        .population
        .iter()
        .map(|i| i.genome.clone())
        .collect();
    for (k, g) in last.iter().enumerate() {
        check(g, &format!("final individual {k}"));
    }
    assert!(
        last.iter().any(|g| !first.contains(g)),
        "some offspring (new controllers) survived into the last generation"
    );
    for (k, g) in genomes_of_fronts(&dir).iter().enumerate() {
        check(g, &format!("fronts.jsonl line {k}"));
    }
    for f in std::fs::read_dir(dir.join("robots")).unwrap() {
        let g = Genome::load(f.unwrap().path().join("genome.json")).unwrap();
        check(&g, "an exported robot");
    }

    // The variation the run uses, on many offspring: bodies frozen, controllers changed.
    let parents = first;
    let pts: Vec<[f64; 2]> = (0..parents.len()).map(|i| [i as f64, 0.0]).collect();
    let rc = RankCrowding::new(&pts, &modevo::experiment::SENSES);
    let variation = RobotVariation {
        params: &config.genome,
        graft_fraction: config.experiment.graft_fraction,
    };
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let kids = make_offspring(&variation, &parents, &rc, 300, 0.35, 0.75, &mut rng);
    let mut new = 0;
    for (k, g) in kids.iter().enumerate() {
        g.validate().unwrap();
        check(g, &format!("offspring {k}"));
        new += usize::from(!parents.contains(g));
    }
    assert!(
        new > 200,
        "only {new} of 300 offspring differ from their parents"
    );

    // The folder keeps its own copy of the body, and its config names that copy.
    assert_eq!(Genome::load(dir.join("fixed_body.json")).unwrap(), body());
    let written = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(
        written.contains("fixed_body = \"fixed_body.json\""),
        "{written}"
    );
    let again = Config::load(&dir.join("config.toml")).unwrap();
    assert_eq!(again.genome.fixed_body_genome.as_deref(), Some(&body()));
    assert_eq!(again.genome.fixed_body, Some("fixed_body.json".into()));
}

#[test]
fn fixed_body_runs_are_reproducible_and_resume_without_the_original_file() {
    let t = tempfile::tempdir().unwrap();
    let src = t.path().join("src");
    let config = Config::load(&fixed_config(&src)).unwrap();
    let (a, b, c) = (t.path().join("a"), t.path().join("b"), t.path().join("c"));
    in_pool(1, || full_run(&config, &a));
    in_pool(2, || full_run(&config, &b));
    assert!(
        run_results(&a, true) == run_results(&b, true),
        "1 vs 2 threads"
    );
    for f in ["config.toml", "fixed_body.json"] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    let mut run = Run::create(&config, 0, &c).unwrap();
    assert_eq!(
        run.advance(&AtomicBool::new(true), |_| {}).unwrap(),
        RunStatus::Interrupted(1)
    );
    drop(run);
    // Without the config and the body it was made from, the folder still resumes.
    std::fs::remove_dir_all(&src).unwrap();
    let (mut run, warning) = Run::open(&c).unwrap();
    assert!(warning.is_none(), "{warning:?}");
    assert_eq!(
        run.advance(&AtomicBool::new(false), |_| {}).unwrap(),
        RunStatus::Finished
    );
    assert!(
        run_results(&a, true) == run_results(&c, true),
        "resumed run"
    );

    let mut other = config.clone();
    other.experiment.seed = 8;
    let d = t.path().join("d");
    full_run(&other, &d);
    assert!(
        run_results(&a, true) != run_results(&d, true),
        "another seed"
    );
}

#[test]
fn cli_run_resume_status_report_and_crossval_need_only_the_run_folder() {
    let t = tempfile::tempdir().unwrap();
    let exp = t.path().join("exp");
    fixed_config(&exp);
    // From the library, for reference: the whole run at once.
    let reference = t.path().join("reference");
    full_run(&Config::load(&exp.join("fixed.toml")).unwrap(), &reference);
    // The CLI, run from another folder with a relative config path: the body is found
    // beside the config, not in the current directory.
    ok(&modevo_in(
        t.path(),
        &[
            "run",
            "--config",
            "exp/fixed.toml",
            "--out",
            "out",
            "--quiet",
            "--generations",
            "2",
        ],
    ));
    std::fs::remove_dir_all(&exp).unwrap();
    let run = t.path().join("out/run_000");
    let r = run.to_str().unwrap();
    ok(&modevo_in(
        t.path(),
        &["resume", r, "--generations", "3", "--quiet"],
    ));
    assert!(
        run_results(&reference, false) == run_results(&run, false),
        "run + resume from the CLI differs from the library's whole run"
    );
    let status = ok(&modevo_in(t.path(), &["status", r]));
    assert!(status.contains("1 of 1 runs finished"), "{status}");
    let report = ok(&modevo_in(t.path(), &["report", r]));
    assert!(report.contains("report of 1 run(s)"), "{report}");
    assert!(run.join("report/summary.md").is_file());
    let cv = t.path().join("cv");
    ok(&modevo_in(
        t.path(),
        &["crossval", r, "--out", cv.to_str().unwrap()],
    ));
    assert!(std::fs::read_dir(&cv).unwrap().count() > 0);
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

#[test]
fn kill_9_of_a_fixed_body_run_resumes_to_the_uninterrupted_files() {
    let t = tempfile::tempdir().unwrap();
    let cfg = fixed_config(t.path());
    let toml = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("population = 4", "population = 6")
        .replace("generations = 3", "generations = 5");
    std::fs::write(&cfg, toml).unwrap();
    let c = cfg.to_str().unwrap();
    let reference = t.path().join("reference");
    let start = std::time::Instant::now();
    let args = |out: &Path| -> Vec<String> {
        ["run", "--config", c, "--threads", "1", "--quiet", "--out"]
            .iter()
            .map(|s| s.to_string())
            .chain([out.display().to_string()])
            .collect()
    };
    ok(&modevo_in(t.path(), &strs(&args(&reference))));
    let whole = start.elapsed();
    let expected = run_results(&reference.join("run_000"), true);
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut kills = 0;
    for k in 0..3 {
        let out = t.path().join(format!("killed_{k}"));
        let run = args(&out);
        if !kill_after(&strs(&run), whole.mul_f64(rng.random_range(0.05..0.6))) {
            kills += 1;
        }
        let o = out.join("run_000");
        let resume = ["resume", o.to_str().unwrap(), "--threads", "1", "--quiet"];
        if o.join("run.json").exists() {
            if !kill_after(&resume, whole.mul_f64(rng.random_range(0.05..0.4))) {
                kills += 1;
            }
            ok(&modevo_in(t.path(), &resume));
        } else {
            ok(&modevo_in(t.path(), &strs(&run)));
        }
        assert!(
            run_results(&o, true) == expected,
            "run {k} differs from the uninterrupted run"
        );
    }
    assert!(kills >= 3, "only {kills} kills landed before the end");
}

#[test]
fn a_slurm_task_finds_the_body_beside_the_config() {
    let t = tempfile::tempdir().unwrap();
    fixed_config(&t.path().join("exp"));
    let o = common::cli::submit_task_0(t.path(), "exp/fixed.toml", "out");
    assert_eq!(ok(&o).trim(), "4242");
    let log = std::fs::read_to_string(t.path().join("out/task.log")).unwrap();
    let run = t.path().join("out/run_000");
    assert!(run.join("final_front.json").is_file(), "{log}");
    assert_eq!(Genome::load(run.join("fixed_body.json")).unwrap(), body());
}

#[test]
fn a_bad_fixed_body_is_a_clear_error() {
    let t = tempfile::tempdir().unwrap();
    let genome = |name: &str, text: &str| {
        std::fs::write(t.path().join(name), text).unwrap();
    };
    genome("broken.json", "{ \"format_version\": 1, \"nodes\": [");
    let mut big = body();
    big.nodes[1].size[2] = 0.2;
    genome("invalid.json", &big.to_json_pretty());
    let pair = format!("[{}, {}]", body().to_json_pretty(), body().to_json_pretty());
    genome("pair.json", &pair);
    let lonely = Genome::from_parts(
        vec![Node::simple([0.1, 0.1, 0.1], 1, JointAxis::TangentU)],
        vec![],
    );
    genome("lonely.json", &lonely.to_json_pretty());
    let cases = [
        ("missing.json", "genome file"),
        ("broken.json", "genome JSON error at line 1"),
        ("invalid.json", "`nodes[1].size[2]` is 0.2"),
        ("pair.json", "holds a list of 2 genomes"),
        ("lonely.json", "develops into a body without joints"),
        ("", "is empty"),
    ];
    for (file, why) in cases {
        let cfg = t.path().join("bad.toml");
        std::fs::write(
            &cfg,
            format!("{TINY_TOML}[genome]\nfixed_body = \"{file}\"\n"),
        )
        .unwrap();
        let e = Config::load(&cfg).unwrap_err().to_string();
        assert!(
            e.contains("bad.toml") && e.contains("`genome.fixed_body`") && e.contains(why),
            "{file}: {e}"
        );
        let out = t.path().join("out");
        let o = modevo_in(
            t.path(),
            &[
                "run",
                "--config",
                cfg.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert_clean_failure(&o, "`genome.fixed_body`");
        let (_, err) = text(&o);
        assert!(
            err.contains(why) && err.contains("bad.toml"),
            "{file}: {err}"
        );
        assert!(!out.join("run_000").exists(), "{file}: a run was started");
    }
    // A body that the config's development prunes to one module has no joint either.
    let cfg = fixed_config(&t.path().join("one"));
    let text = std::fs::read_to_string(&cfg)
        .unwrap()
        .replace("max_modules = 4", "max_modules = 1");
    std::fs::write(&cfg, text).unwrap();
    let e = Config::load(&cfg).unwrap_err().to_string();
    assert!(e.contains("without joints"), "{e}");
    // Set in code but never loaded: refused rather than run with evolving bodies.
    let mut c = Config::from_toml(TINY_TOML, "tiny").unwrap();
    assert!(!c.to_toml().contains("fixed_body"), "absent, not written");
    c.genome.fixed_body = Some("body.json".into());
    let e = c.validate("code").unwrap_err().to_string();
    assert!(e.contains("not loaded"), "{e}");
    // An absolute path needs no base folder.
    let abs = t.path().join("one/bodies/quad.json");
    let text = format!(
        "{TINY_TOML}[genome]\nfixed_body = {:?}\n",
        abs.display().to_string()
    );
    let c = Config::from_toml(&text, "abs").unwrap();
    assert_eq!(c.genome.fixed_body_genome.as_deref(), Some(&body()));
}
