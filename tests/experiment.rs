//! The experiment runner: run folders, determinism, checkpoints and resume.

mod common;

use common::in_pool;
use common::run_folder::{full_run, tiny};

use modevo::config::Config;
use modevo::experiment::{Run, RunStatus};
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// The run folder's results, minus what legitimately differs (wall times, start time),
/// and its resolved config.
fn results(dir: &Path) -> Vec<(String, String)> {
    let mut out = common::run_folder::run_results(dir, true);
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    out.push(("config.toml".into(), config));
    out
}

#[test]
fn a_tiny_run_writes_every_file() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run_000");
    full_run(&tiny(), &dir);
    for f in [
        "config.toml",
        "run.json",
        "generations.csv",
        "fronts.jsonl",
        "checkpoint.json",
        "final_population.json",
        "final_front.json",
    ] {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    let csv = std::fs::read_to_string(dir.join("generations.csv")).unwrap();
    assert_eq!(
        csv.lines().count(),
        1 + 4,
        "header + generations 0..=3:\n{csv}"
    );
    let front: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("final_front.json")).unwrap())
            .unwrap();
    assert!(!front.is_empty());
    for k in 0..front.len() {
        let d = dir.join("robots").join(format!("front_{k:02}"));
        let xml = d.join("robot.xml");
        modevo::mujoco::Model::from_xml_file(&xml).expect("exported robot loads in MuJoCo");
        assert!(d.join("controller.json").is_file() && d.join("genome.json").is_file());
        modevo::Genome::load(d.join("genome.json")).expect("exported genome is valid");
    }
    let info: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
    assert_eq!(info["mujoco_version"], "2.2.2");
    // The resolved config reloads to the same config.
    assert_eq!(Config::load(&dir.join("config.toml")).unwrap(), tiny());
    // Every fronts.jsonl line is one JSON object with its generation.
    for line in std::fs::read_to_string(dir.join("fronts.jsonl"))
        .unwrap()
        .lines()
    {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert!(v["generation"].as_u64().unwrap() <= 3);
    }
}

#[test]
fn same_seed_same_files_whatever_the_thread_count() {
    let t = tempfile::tempdir().unwrap();
    let (a, b, c) = (t.path().join("a"), t.path().join("b"), t.path().join("c"));
    in_pool(1, || full_run(&tiny(), &a));
    in_pool(1, || full_run(&tiny(), &b));
    in_pool(2, || full_run(&tiny(), &c));
    assert_eq!(results(&a), results(&b));
    assert_eq!(results(&a), results(&c));
    let mut other = tiny();
    other.experiment.seed = 8;
    let d = t.path().join("d");
    full_run(&other, &d);
    assert_ne!(results(&a), results(&d), "another seed gives another run");
}

#[test]
fn interrupted_run_resumes_to_the_same_result() {
    let t = tempfile::tempdir().unwrap();
    let reference = t.path().join("reference");
    full_run(&tiny(), &reference);

    let dir = t.path().join("interrupted");
    let mut run = Run::create(&tiny(), 0, &dir).unwrap();
    let stop = AtomicBool::new(true); // as if Ctrl-C came during generation 1
    assert_eq!(
        run.advance(&stop, |_| {}).unwrap(),
        RunStatus::Interrupted(1)
    );
    drop(run);
    // A kill after the CSV row of generation 2 but before its checkpoint: a stray row.
    let csv = dir.join("generations.csv");
    let mut text = std::fs::read_to_string(&csv).unwrap();
    text.push_str("2,999,0,0,0,0,0,0,0,0,0,0,0,0,0\n");
    std::fs::write(&csv, text).unwrap();
    let (mut run, warning) = Run::open(&dir).unwrap();
    assert!(warning.is_none());
    assert_eq!(run.checkpoint.generation, 1);
    assert_eq!(
        run.advance(&AtomicBool::new(false), |_| {}).unwrap(),
        RunStatus::Finished
    );
    assert_eq!(results(&reference), results(&dir));
}

#[test]
fn truncated_checkpoint_falls_back_to_the_previous_one() {
    let t = tempfile::tempdir().unwrap();
    let reference = t.path().join("reference");
    full_run(&tiny(), &reference);

    let dir = t.path().join("broken");
    let mut run = Run::create(&tiny(), 0, &dir).unwrap();
    let stop = AtomicBool::new(true);
    run.advance(&stop, |_| {}).unwrap(); // generation 1 done
    run.advance(&stop, |_| {}).unwrap(); // generation 2 done
    drop(run);
    let ck = dir.join("checkpoint.json");
    let bytes = std::fs::read(&ck).unwrap();
    std::fs::write(&ck, &bytes[..bytes.len() / 2]).unwrap(); // killed mid-write, say
    let (mut run, warning) = Run::open(&dir).unwrap();
    let w = warning.expect("a warning about the corrupt checkpoint");
    assert!(
        w.contains("checkpoint.json") && w.contains("corrupt"),
        "{w}"
    );
    assert_eq!(
        run.checkpoint.generation, 1,
        "continues from checkpoint.prev.json"
    );
    run.advance(&AtomicBool::new(false), |_| {}).unwrap();
    assert_eq!(results(&reference), results(&dir));
}

#[test]
fn both_checkpoints_corrupt_is_refused_clearly() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    let mut run = Run::create(&tiny(), 0, &dir).unwrap();
    run.advance(&AtomicBool::new(true), |_| {}).unwrap();
    drop(run);
    std::fs::write(dir.join("checkpoint.json"), "{\"format_version\": 1, \"gen").unwrap();
    std::fs::write(dir.join("checkpoint.prev.json"), "").unwrap();
    let err = Run::open(&dir).err().expect("refused").to_string();
    assert!(
        err.contains("no usable checkpoint") && err.contains("checkpoint.json"),
        "{err}"
    );
    // The report says so too, instead of drawing a run that cannot be continued.
    let err = modevo::report::load_run(&dir).unwrap_err().to_string();
    assert!(
        err.contains("no usable checkpoint") && err.contains("checkpoint.json is corrupt"),
        "{err}"
    );
}

/// One process at a time continues a run: `modevo resume` of a folder another process
/// holds is refused and leaves it as it was. Within one process the newest handle wins
/// (a notebook re-running `run = Run.open(dir)`): the older one refuses to write.
#[test]
fn a_run_folder_in_use_is_refused_and_left_alone() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("run");
    let mut first = Run::create(&tiny(), 0, &dir).unwrap();
    let before = results(&dir);
    let o = common::cli::modevo(&["resume", dir.to_str().unwrap(), "-q"]);
    let (so, se) = common::cli::text(&o);
    assert_eq!(o.status.code(), Some(1), "{so}{se}");
    assert!(
        se.contains("in use by another modevo process") && se.contains(dir.to_str().unwrap()),
        "{se}"
    );
    assert!(
        !se.contains("panicked") && !se.contains("backtrace"),
        "{se}"
    );
    assert_eq!(before, results(&dir), "the refused resume changed nothing");
    // A second handle in this process supersedes the first, which then writes nothing.
    let (second, _) = Run::open(&dir).expect("the same process may open it again");
    let err = first.advance(&AtomicBool::new(false), |_| {}).err();
    let err = err.expect("the older handle refuses").to_string();
    assert!(err.contains("opened again in this process"), "{err}");
    assert_eq!(before, results(&dir), "the older handle changed nothing");
    let o = common::cli::modevo(&["resume", dir.to_str().unwrap(), "-q"]);
    assert_eq!(o.status.code(), Some(1), "still held by the newer handle");
    // Released with the newest handle and claimed again: the first stays superseded.
    drop(second);
    let (third, _) = Run::open(&dir).unwrap();
    let err = first.set_generations(5).expect_err("still superseded");
    assert!(err.to_string().contains("opened again"), "{err}");
    drop(third);
    // Released: another process continues the run.
    let o = common::cli::modevo(&["resume", dir.to_str().unwrap(), "-q"]);
    assert!(o.status.success(), "{:?}", common::cli::text(&o));
    assert!(dir.join("final_front.json").is_file());
}

#[test]
fn a_folder_that_is_not_a_run_is_refused() {
    let t = tempfile::tempdir().unwrap();
    let err = Run::open(t.path()).err().unwrap().to_string();
    assert!(err.contains("not a modevo run folder"), "{err}");
    let dir = t.path().join("r");
    full_run(&tiny(), &dir);
    let err = Run::create(&tiny(), 0, &dir).err().unwrap().to_string();
    assert!(err.contains("already holds a run"), "{err}");
}

#[test]
fn a_finished_run_extended_equals_a_longer_run() {
    let t = tempfile::tempdir().unwrap();
    let reference = t.path().join("reference");
    full_run(&tiny(), &reference); // 3 generations

    let mut short = tiny();
    short.experiment.generations = 1;
    let dir = t.path().join("extended");
    full_run(&short, &dir);
    let (mut run, _) = Run::open(&dir).unwrap();
    assert!(run.is_finished());
    let err = run.set_generations(0).unwrap_err().to_string();
    assert!(
        err.contains("below the 1 generations already done"),
        "{err}"
    );
    run.set_generations(3).unwrap();
    drop(run);
    // The new target is recorded in the folder, so a plain resume continues to it.
    let (mut run, _) = Run::open(&dir).unwrap();
    assert!(!run.is_finished());
    assert_eq!(
        run.advance(&AtomicBool::new(false), |_| {}).unwrap(),
        RunStatus::Finished
    );
    assert_eq!(results(&reference), results(&dir));
    // No robot exports left over from the shorter run's front.
    let fronts = std::fs::read_dir(dir.join("robots")).unwrap().count();
    let front: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(dir.join("final_front.json")).unwrap())
            .unwrap();
    assert_eq!(fronts, front.len());
}

#[test]
fn every_shipped_config_loads_and_guard_and_robust_are_the_paper_plus_their_changes() {
    // The three a user needs (configs/) and the research records (configs/research/).
    let mut names = Vec::new();
    for dir in ["configs", "configs/research"] {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "toml") {
                Config::load(&p).unwrap_or_else(|err| panic!("{}: {err}", p.display()));
                names.push(p);
            }
        }
    }
    assert!(names.len() >= 8, "{names:?}");
    let paper = Config::load(Path::new("configs/paper.toml")).unwrap();
    let mut guard = Config::load(Path::new("configs/research/paper_guard.toml")).unwrap();
    assert_eq!(
        paper.evaluation.max_com_drop, None,
        "the paper's protocol has no guard"
    );
    assert_eq!(guard.evaluation.max_com_drop, Some(0.05));
    guard.evaluation.max_com_drop = None;
    guard.experiment.name = paper.experiment.name.clone();
    assert_eq!(guard.to_toml(), paper.to_toml());
    // The recommended configuration: the paper + sticking friction + stiff contacts + the
    // guard + robust evaluation (worst of 3); the first study's (stick_guard.toml)
    // without the stiff contacts and the replicates.
    let mut robust = Config::load(Path::new("configs/robust.toml")).unwrap();
    let mut first = Config::load(Path::new("configs/research/stick_guard.toml")).unwrap();
    assert_eq!(
        robust.physics.contacts,
        modevo::physics::ContactModel::Stiff
    );
    assert_eq!(robust.evaluation.replicates, 3);
    assert_eq!(robust.evaluation.aggregate, modevo::eval::Aggregate::Worst);
    robust.evaluation.replicates = paper.evaluation.replicates;
    robust.evaluation.aggregate = paper.evaluation.aggregate;
    // ... on the current MuJoCo, where the paper's config stays on MuJoCo 2.2.
    assert_eq!(robust.engine(), modevo::sim::Engine::Mujoco4);
    assert_eq!(paper.engine(), modevo::sim::Engine::Mujoco);
    robust.physics.engine = paper.physics.engine.clone();
    assert_eq!(first.physics.contacts, modevo::physics::ContactModel::Soft);
    assert_eq!(
        robust.physics.joint_limits,
        modevo::physics::LimitModel::Stiff
    );
    for c in [&mut robust, &mut first] {
        assert_eq!(
            c.physics.friction_model,
            modevo::physics::FrictionModel::Stick
        );
        assert_eq!(c.evaluation.max_com_drop, Some(0.05));
        c.physics.friction_model = paper.physics.friction_model;
        c.physics.contacts = paper.physics.contacts;
        c.physics.joint_limits = paper.physics.joint_limits;
        c.evaluation.max_com_drop = None;
        c.experiment.name = paper.experiment.name.clone();
        assert_eq!(c.to_toml(), paper.to_toml());
    }
    // make run's quick config is on the recommended physics, on the current MuJoCo.
    let quick = Config::load(Path::new("configs/quick.toml")).unwrap();
    assert_eq!(quick.engine(), modevo::sim::Engine::Mujoco4);
    assert_eq!(
        quick.physics.friction_model,
        modevo::physics::FrictionModel::Stick
    );
    assert_eq!(quick.physics.contacts, modevo::physics::ContactModel::Stiff);
    assert_eq!(
        quick.physics.joint_limits,
        modevo::physics::LimitModel::Stiff
    );
    assert_eq!(quick.evaluation.max_com_drop, Some(0.05));
    // ... with robust evaluation, so that its first result is not a lucky one.
    assert_eq!(quick.evaluation.replicates, 3);
    assert_eq!(quick.evaluation.aggregate, modevo::eval::Aggregate::Worst);
}

#[test]
fn a_folder_from_before_the_run_counts_resumes_with_empty_counts_for_old_rows() {
    let t = tempfile::tempdir().unwrap();
    let dir = t.path().join("old");
    let mut run = Run::create(&tiny(), 0, &dir).unwrap();
    run.advance(&AtomicBool::new(true), |_| {}).unwrap(); // generation 1 done
    drop(run);
    // What an earlier modevo wrote: no run-count columns, no costs.jsonl, no seal in
    // run.json, no digests.json.
    let info = dir.join("run.json");
    let mut json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&info).unwrap()).unwrap();
    json.as_object_mut().unwrap().remove("record");
    std::fs::write(&info, json.to_string()).unwrap();
    std::fs::remove_file(dir.join("digests.json")).unwrap();
    let csv = dir.join("generations.csv");
    let old: String = std::fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .map(|l| l.rsplitn(3, ',').nth(2).unwrap().to_owned() + "\n")
        .collect();
    assert!(old.starts_with(modevo::experiment::CSV_HEADER_V1));
    std::fs::write(&csv, &old).unwrap();
    std::fs::remove_file(dir.join("costs.jsonl")).unwrap();
    let (mut run, _) = Run::open(&dir).unwrap();
    // Sealed as it stood, and saying so.
    let sealed = std::fs::read_to_string(&info).unwrap();
    assert!(
        sealed.contains("\"record\"") && sealed.contains("sealed as it stood"),
        "{sealed}"
    );
    run.advance(&AtomicBool::new(false), |_| {}).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows = modevo::report::run_data::parse_generations(&text, &csv).unwrap();
    assert_eq!(rows.len(), 4);
    assert_eq!((rows[1].runs_simulated, rows[1].runs_skipped), (None, None));
    assert!(rows[3].runs_simulated.is_some_and(|n| n > 0));
    let costs = std::fs::read_to_string(dir.join("costs.jsonl")).unwrap();
    assert_eq!(costs.lines().count(), 2, "generations 2 and 3: {costs}");
}
