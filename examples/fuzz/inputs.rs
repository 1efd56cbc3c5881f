//! The input kinds and how a case of each is made: the seeds (files of the repository and
//! of a tiny run, study and repertoire made at start-up), the mutations, and the `modevo`
//! command that reads the result. The kinds of records edited with valid values and of
//! killed studies are in `records.rs`, device files and non-finite values in `values.rs`.

use crate::mutate::{
    attr_value, damage_text, mutate_json, mutate_toml, number_literal, parse_xml, pick,
    raw_literal, splice_raw, write_xml, Element, Node, Rng8, FLOATS, INTS, JUNK,
};
use rand::Rng;
use std::path::{Path, PathBuf};

/// What a case feeds to modevo.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Kind {
    Genome,
    Config,
    Mjcf,
    Cli,
    RunFolder,
    /// A run, study or repertoire folder with one value changed to another valid one.
    RecordEdit,
    /// /dev/zero, /dev/urandom, /dev/null, a FIFO or a 300 MB sparse file as an input.
    Device,
    /// A study killed -9 in its first 1.5 s, then resumed.
    StudyKill,
    /// NaN, ±∞ or −1 in a float key of the config or a float flag of the CLI.
    NonFinite,
}

impl Kind {
    pub const ALL: [Kind; 9] = [
        Kind::Genome,
        Kind::Config,
        Kind::Mjcf,
        Kind::Cli,
        Kind::RunFolder,
        Kind::RecordEdit,
        Kind::Device,
        Kind::StudyKill,
        Kind::NonFinite,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Kind::Genome => "genome",
            Kind::Config => "config",
            Kind::Mjcf => "mjcf",
            Kind::Cli => "cli",
            Kind::RunFolder => "run-folder",
            Kind::RecordEdit => "record-edit",
            Kind::Device => "device",
            Kind::StudyKill => "study-kill",
            Kind::NonFinite => "non-finite",
        }
    }

    pub fn parse(s: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == s)
    }
}

/// What to verify about a run folder besides the exit status.
#[derive(Clone, Debug)]
pub enum Check {
    None,
    /// status/report read this folder; Err: the harness found its history inconsistent
    /// before the command ran, so exit 0 is silent acceptance.
    Before(Result<(), String>),
    /// resume wrote this folder: after exit 0 its history must be consistent.
    After(PathBuf),
    /// The input is one a correct modevo refuses (why): exit 0 is silent acceptance.
    Refuse(String),
    /// A record was edited to another valid value (`what`): exit 0 is silent acceptance,
    /// a failure must name `file`; with `accept` (`resume --accept-edits`) exit 0 is
    /// allowed, but then the `status` command `accept` must mention the edit.
    Edited {
        file: String,
        what: String,
        accept: Option<Vec<String>>,
    },
    /// A killed study continued: it must end with exit 0 and the results of `reference`.
    SameAs {
        dir: PathBuf,
        reference: PathBuf,
    },
}

/// A command run before the case's own, killed -9 after `kill_after` (if still running).
#[derive(Clone, Debug)]
pub struct Pre {
    pub args: Vec<String>,
    pub kill_after: std::time::Duration,
    /// If this path does not exist after the kill, the case runs `fallback` instead of its
    /// own command (a study killed before it wrote its study.toml is started again).
    pub fallback: Option<(PathBuf, Vec<String>)>,
}

/// One prepared case: the command line (files already written) and its description.
pub struct Case {
    pub what: String,
    pub args: Vec<String>,
    /// A mutation asked for more work within what a user may mean (a budget): running past
    /// the timeout is `slow`, not `hang`.
    pub budget: bool,
    pub check: Check,
    /// Run first, and killed (study-kill).
    pub pre: Option<Pre>,
    /// Run under the harness's address-space limit and a short timeout (device files): an
    /// unbounded read then ends in an allocation failure instead of taking the machine's
    /// memory.
    pub bounded: bool,
}

impl Case {
    /// A case with no check, no budget, nothing run before it.
    pub fn plain(what: String, args: Vec<String>) -> Case {
        Case {
            what,
            args,
            budget: false,
            check: Check::None,
            pre: None,
            bounded: false,
        }
    }
}

/// Inputs made once per session, shared (read-only) by every case.
pub struct Shared {
    /// The tiny experiment config (population 4, 3 generations, 0.5 s runs).
    pub tiny: PathBuf,
    pub genomes: Vec<(String, serde_json::Value)>,
    pub genome_file: PathBuf,
    pub configs: Vec<(String, toml::Table)>,
    pub vocab: Vec<(String, String, toml::Value)>,
    pub mjcf: Vec<(String, Element)>,
    pub model: PathBuf,
    /// A finished 3-generation run folder (exp/run_000).
    pub run: PathBuf,
    /// A small repertoire folder, if one could be made ([`REPERTOIRE`] of the walker).
    pub repertoire: Option<PathBuf>,
    /// The tiny study's file (with its base.toml beside it, `study_src/`), and the study
    /// folder it makes uninterrupted (record-edit and study-kill sessions only).
    pub study_file: PathBuf,
    pub study: Option<PathBuf>,
    /// Every float key of the config (non-finite sessions only; `values.rs`).
    pub float_keys: Vec<crate::values::FloatKey>,
    /// Every float-valued flag of every subcommand, `(subcommand, --flag, help line)`, as
    /// the binary parses them (non-finite sessions only).
    pub float_flags: Vec<crate::values::FloatFlag>,
}

/// The tiny experiment: what every config case and the run folder start from.
pub const TINY: &str = "[experiment]\nname = \"fuzz\"\nruns = 1\npopulation = 4\ngenerations = 3\nthreads = 1\n\n[evaluation]\nsettle_time = 0.2\nduration = 0.5\n\n[development]\nmax_modules = 6\n";

/// The tiny study: 2 conditions × 1 run of [`TINY`] (its `base.toml`).
pub const STUDY: &str = "[study]\nname = \"fuzz\"\nbase = \"base.toml\"\nruns = 1\n\n[conditions.paper]\n\n[conditions.blind.task]\nkind = \"damage_blind\"\n";

/// The settings of the shared repertoire of the walker (with [`TINY`]): 3 batches, so
/// `progress.csv` has a middle row.
pub const REPERTOIRE: &[&str] = &[
    "--evaluations",
    "24",
    "--initial",
    "8",
    "--batch",
    "8",
    "--bins",
    "4",
    "--threads",
    "1",
    "-q",
];

/// Budget keys of a config and the most a user may mean (modevo's documented bounds):
/// past the timeout with a value up to it is `slow`; with more, `hang`. For the timestep
/// the bound is a minimum.
const CONFIG_BUDGETS: &[(&str, &str, f64)] = &[
    ("experiment", "population", 100_000.0),
    ("experiment", "generations", 1_000_000.0),
    ("experiment", "runs", 10_000.0),
    ("evaluation", "settle_time", 600.0),
    ("evaluation", "duration", 600.0),
    ("evaluation", "replicates", 1_000.0),
    ("evaluation", "pairs_sample", 100_000.0),
    ("development", "max_modules", 1_000.0),
    ("control", "rate", 100_000.0),
];

/// CLI flags that set an amount of work: their default and the most a user may mean.
const CLI_BUDGETS: &[(&str, f64, f64)] = &[
    ("--seconds", 10.0, 3600.0),
    ("--time", 0.0, 3600.0),
    ("--frames", 1.0, 100_000.0),
    ("--width", 640.0, 8192.0),
    ("--height", 480.0, 8192.0),
    ("--generations", 3.0, 1_000_000.0),
    ("--runs", 1.0, 10_000.0),
    ("--evaluations", 10_000.0, 100_000_000.0),
    ("--initial", 128.0, 1_000_000.0),
    ("--batch", 64.0, 1_000_000.0),
    ("--bins", 20.0, 10_000.0),
    ("--max-trials", 20.0, 1_000_000.0),
    ("--count", 1.0, 1_000_000.0),
    ("--steps", 20_000.0, 1_000_000_000.0),
    ("--repeats", 3.0, 1_000.0),
    ("--replicates", 1.0, 1_000.0),
];

pub fn s(p: &Path) -> String {
    p.display().to_string()
}

pub fn args(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

fn toml_number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(x) => Some(*x),
        toml::Value::String(s) => raw_literal(s).and_then(|l| l.parse().ok()),
        _ => None,
    }
}

/// Builds the shared inputs in `dir` with the binary `bin` (a tiny run, a repertoire,
/// an exported robot, a few random genomes) and reads the repository's seeds from `root`.
/// Only what `kinds` need is made: the study for record-edit and study-kill, the float
/// keys and flags for non-finite.
pub fn setup(root: &Path, dir: &Path, bin: &Path, kinds: &[Kind]) -> Result<Shared, String> {
    let _ = std::fs::remove_dir_all(dir);
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let tiny = dir.join("tiny.toml");
    std::fs::write(&tiny, TINY).map_err(|e| e.to_string())?;
    let run_ok = |a: &[String]| -> Result<(), String> {
        let o = std::process::Command::new(bin)
            .args(a)
            .current_dir(dir)
            .output()
            .map_err(|e| format!("cannot run {}: {e}", bin.display()))?;
        if o.status.success() {
            Ok(())
        } else {
            Err(format!(
                "setup command {a:?} failed: {}",
                String::from_utf8_lossy(&o.stderr)
            ))
        }
    };
    let exp = dir.join("exp");
    if !exp.join("run_000").join("checkpoint.json").exists() {
        run_ok(&args(&[
            "run",
            "--config",
            &s(&tiny),
            "--out",
            &s(&exp),
            "-q",
        ]))?;
    }
    let golden = root.join("tests/golden");
    let mut genomes = Vec::new();
    for f in [
        "walker_genome.json",
        "tower_genome.json",
        "quick_front_genome.json",
    ] {
        let t = std::fs::read_to_string(golden.join(f)).map_err(|e| format!("{f}: {e}"))?;
        genomes.push((
            f.to_string(),
            serde_json::from_str(&t).map_err(|e| e.to_string())?,
        ));
    }
    let random = dir.join("random");
    if !random.join("genome_002.json").exists() {
        run_ok(&args(&[
            "random",
            "--count",
            "3",
            "--seed",
            "7",
            "--out",
            &s(&random),
            "--config",
            &s(&tiny),
        ]))?;
    }
    for i in 0..3 {
        let f = random.join(format!("genome_{i:03}.json"));
        if let Ok(t) = std::fs::read_to_string(&f) {
            if let Ok(v) = serde_json::from_str(&t) {
                genomes.push((format!("random genome_{i:03}.json"), v));
            }
        }
    }
    let genome_file = dir.join("walker_genome.json");
    std::fs::copy(golden.join("walker_genome.json"), &genome_file).map_err(|e| e.to_string())?;
    let export = dir.join("export");
    if !export.join("robot.xml").exists() {
        run_ok(&args(&[
            "export",
            &s(&genome_file),
            "--out",
            &s(&export),
            "--config",
            &s(&tiny),
        ]))?;
    }
    let rep = dir.join("repertoire");
    if !rep.join("archive.csv").exists() {
        let mut a = args(&[
            "repertoire",
            &s(&genome_file),
            "--out",
            &s(&rep),
            "--config",
            &s(&tiny),
        ]);
        a.extend(args(REPERTOIRE));
        let _ = run_ok(&a);
    }
    let repertoire = rep.join("archive.csv").exists().then_some(rep);
    let study_src = dir.join("study_src");
    std::fs::create_dir_all(&study_src).map_err(|e| e.to_string())?;
    std::fs::write(study_src.join("base.toml"), TINY).map_err(|e| e.to_string())?;
    let study_file = study_src.join("study.toml");
    std::fs::write(&study_file, STUDY).map_err(|e| e.to_string())?;
    let study_dir = dir.join("study");
    let study = if kinds
        .iter()
        .any(|k| matches!(k, Kind::RecordEdit | Kind::StudyKill | Kind::NonFinite))
    {
        run_ok(&args(&[
            "study",
            &s(&study_file),
            "--out",
            &s(&study_dir),
            "-q",
        ]))?;
        Some(study_dir)
    } else {
        None
    };

    let mut configs = Vec::new();
    let mut names: Vec<PathBuf> = std::fs::read_dir(root.join("configs"))
        .map_err(|e| format!("configs/: {e}"))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    let tiny_table: toml::Table = TINY.parse().map_err(|e| format!("{e}"))?;
    for p in names {
        let t = std::fs::read_to_string(&p).map_err(|e| e.to_string())?;
        let mut table: toml::Table = t.parse().map_err(|e| format!("{}: {e}", p.display()))?;
        // The seed's physics and protocol with the tiny experiment's budget.
        for (sec, v) in &tiny_table {
            let dst = table
                .entry(sec.clone())
                .or_insert_with(|| toml::Value::Table(Default::default()));
            if let (toml::Value::Table(dst), toml::Value::Table(src)) = (dst, v) {
                for (k, x) in src {
                    dst.insert(k.clone(), x.clone());
                }
            }
        }
        configs.push((p.file_name().unwrap().to_string_lossy().into_owned(), table));
    }
    let vocab = vocab()?;

    let mut mjcf = Vec::new();
    for p in [
        root.join("mjcf_templates/scene.xml"),
        golden.join("snake5.xml"),
        golden.join("quadruped.xml"),
        root.join("benches/models/snake5.xml"),
        export.join("robot.xml"),
    ] {
        if let Ok(t) = std::fs::read_to_string(&p) {
            if let Some(e) = parse_xml(&t) {
                mjcf.push((p.file_name().unwrap().to_string_lossy().into_owned(), e));
            }
        }
    }
    if mjcf.is_empty() {
        return Err("no MJCF seed could be read".into());
    }
    let (float_keys, float_flags) = if kinds.contains(&Kind::NonFinite) {
        (
            crate::values::float_keys(&vocab)?,
            crate::values::float_flags(bin),
        )
    } else {
        (vec![], vec![])
    };
    Ok(Shared {
        study_file,
        study,
        float_keys,
        float_flags,
        tiny,
        genomes,
        genome_file,
        configs,
        vocab,
        mjcf,
        model: golden.join("snake5.xml"),
        run: exp.join("run_000"),
        repertoire,
    })
}

/// Every `(section, key, default)` of the resolved default config, and a few keys it
/// leaves out (`evaluation.max_com_drop`, `physics.friction_model`).
pub fn vocab() -> Result<Vec<(String, String, toml::Value)>, String> {
    let defaults: toml::Table = modevo::config::Config::default()
        .to_toml()
        .parse()
        .map_err(|e| format!("{e}"))?;
    let mut vocab = Vec::new();
    for (sec, v) in &defaults {
        if let toml::Value::Table(t) = v {
            for (k, x) in t {
                if let toml::Value::Table(sub) = x {
                    for (k2, y) in sub {
                        // [genome.mutation] keys are mutated as dotted keys of [genome].
                        vocab.push((format!("{sec}.{k}"), k2.clone(), y.clone()));
                    }
                } else {
                    vocab.push((sec.clone(), k.clone(), x.clone()));
                }
            }
        }
    }
    // A few keys the resolved default leaves out.
    vocab.push((
        "evaluation".into(),
        "max_com_drop".into(),
        toml::Value::Float(0.05),
    ));
    vocab.push((
        "physics".into(),
        "friction_model".into(),
        toml::Value::String("stick".into()),
    ));
    Ok(vocab)
}

/// The valid inputs a case may name, copied into its folder: a command that writes where
/// it should not (an output flag given an input's path) damages only its own case.
pub struct Local {
    pub tiny: PathBuf,
    pub genome: PathBuf,
    pub model: PathBuf,
}

fn local(sh: &Shared, dir: &Path) -> Local {
    let copy = |from: &Path, name: &str| {
        let to = dir.join(name);
        std::fs::copy(from, &to).expect("copy a shared input");
        to
    };
    Local {
        tiny: copy(&sh.tiny, "tiny.toml"),
        genome: copy(&sh.genome_file, "walker_genome.json"),
        model: copy(&sh.model, "snake5.xml"),
    }
}

/// Makes case `kind` in the empty folder `dir`.
/// `slot` counts the cases of this kind in the session (case number / kinds): non-finite
/// cases walk through their keys and flags with it.
pub fn make(kind: Kind, rng: &mut Rng8, sh: &Shared, dir: &Path, slot: usize) -> Case {
    let l = local(sh, dir);
    match kind {
        Kind::Genome => genome(rng, sh, &l, dir),
        Kind::Config => config(rng, sh, &l, dir),
        Kind::Mjcf => mjcf(rng, sh, dir),
        Kind::Cli => cli(rng, sh, &l, dir),
        Kind::RunFolder => run_folder(rng, sh, dir),
        Kind::RecordEdit => crate::records::record_edit(rng, sh, &l, dir),
        Kind::Device => crate::values::device(rng, &l, dir),
        Kind::StudyKill => crate::records::study_kill(rng, sh, dir),
        Kind::NonFinite => crate::values::non_finite(rng, sh, &l, dir, slot),
    }
}

// ---------------------------------------------------------------- genomes

fn genome(rng: &mut Rng8, sh: &Shared, l: &Local, dir: &Path) -> Case {
    let (name, doc) = pick(rng, &sh.genomes);
    let mut doc = doc.clone();
    let mut what = vec![name.clone()];
    for _ in 0..rng.random_range(1..=3) {
        what.push(mutate_json(rng, &mut doc));
    }
    let mut text = splice_raw(&serde_json::to_string_pretty(&doc).expect("JSON serialises"));
    if rng.random_bool(0.1) {
        let (t, w) = damage_text(rng, &text);
        text = t;
        what.push(w);
    }
    let g = dir.join("genome.json");
    std::fs::write(&g, text).expect("write case genome");
    let (g, t, o) = (s(&g), s(&l.tiny), s(&dir.join("out")));
    let a = match rng.random_range(0..8) {
        0 | 1 => args(&["eval", &g, "--config", &t, "--threads", "1", "--json"]),
        2 => args(&["export", &g, "--out", &o, "--config", &t]),
        3 => args(&[
            "render",
            &g,
            "--out",
            &format!("{o}.png"),
            "--width",
            "64",
            "--height",
            "48",
            "--config",
            &t,
        ]),
        4 => args(&[
            "damage",
            &g,
            "--config",
            &t,
            "--modes",
            "passive,locked",
            "--threads",
            "1",
        ]),
        5 => args(&["replay", &g, "--out", &o, "--config", &t, "--threads", "1"]),
        6 => args(&[
            "crossval",
            &g,
            "--out",
            &o,
            "--config",
            &t,
            "--threads",
            "1",
        ]),
        _ => args(&[
            "repertoire",
            &g,
            "--out",
            &o,
            "--config",
            &t,
            "--evaluations",
            "8",
            "--initial",
            "4",
            "--batch",
            "4",
            "--bins",
            "3",
            "--threads",
            "1",
            "-q",
        ]),
    };
    Case {
        what: what.join("; "),
        args: a,
        budget: false,
        check: Check::None,
        pre: None,
        bounded: false,
    }
}

// ---------------------------------------------------------------- configs

/// The unmutated table of seed config `name`.
fn pick_seed_table(sh: &Shared, name: &str) -> toml::Table {
    sh.configs
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, t)| t.clone())
        .unwrap_or_default()
}

fn config(rng: &mut Rng8, sh: &Shared, l: &Local, dir: &Path) -> Case {
    let (name, table) = pick(rng, &sh.configs);
    let mut table = table.clone();
    let mut what = vec![name.clone()];
    for _ in 0..rng.random_range(1..=3) {
        what.push(mutate_toml(rng, &mut table, &sh.vocab));
    }
    // A budget: a work-setting key raised above the seed's value, within what a user may
    // mean (a finer timestep counts too).
    let value = |t: &toml::Table, sec: &str, key: &str| {
        t.get(sec).and_then(|t| t.get(key)).and_then(toml_number)
    };
    let seed = &pick_seed_table(sh, name);
    let default = |sec: &str, key: &str| {
        sh.vocab
            .iter()
            .find(|(s, k, _)| s == sec && k == key)
            .and_then(|(_, _, v)| toml_number(v))
    };
    let budget = CONFIG_BUDGETS.iter().any(|(sec, key, max)| {
        let before = value(seed, sec, key).or_else(|| default(sec, key));
        // A deleted key takes its default (the paper's budget, e.g. 400 generations).
        let after = value(&table, sec, key).or_else(|| default(sec, key));
        match (after, before) {
            (Some(v), Some(b)) => v.is_finite() && v > b && v <= *max,
            _ => false,
        }
    }) || match (
        value(&table, "physics", "timestep"),
        value(seed, "physics", "timestep").or_else(|| default("physics", "timestep")),
    ) {
        (Some(v), Some(b)) => (1e-5..b).contains(&v),
        _ => false,
    };
    let mut text = splice_raw(&toml::to_string(&table).expect("TOML serialises"));
    if rng.random_bool(0.1) {
        let (t, w) = damage_text(rng, &text);
        text = t;
        what.push(w);
    }
    let c = dir.join("config.toml");
    std::fs::write(&c, text).expect("write case config");
    let (c, g, o) = (s(&c), s(&l.genome), s(&dir.join("out")));
    let mut a = match rng.random_range(0..10) {
        0..=3 => args(&["run", "--config", &c, "--out", &o, "-q"]),
        4..=6 => args(&["eval", &g, "--config", &c, "--json"]),
        7 => args(&["export", &g, "--out", &o, "--config", &c]),
        8 => args(&["random", "--out", &o, "--config", &c, "--count", "2"]),
        _ => args(&[
            "render",
            &g,
            "--out",
            &format!("{o}.png"),
            "--width",
            "64",
            "--height",
            "48",
            "--config",
            &c,
        ]),
    };
    if a[0] == "run" && rng.random_bool(0.7) {
        a.extend(args(&["--generations", "0"]));
    }
    Case {
        what: what.join("; "),
        args: a,
        budget,
        check: Check::None,
        pre: None,
        bounded: false,
    }
}

// ---------------------------------------------------------------- MJCF

/// Sizes of textures and height fields: fine, at the limit, past it, overflowing.
const SIDES: &[&str] = &[
    "1",
    "16",
    "256",
    "4096",
    "4097",
    "8192",
    "30000",
    "46341",
    "65536",
    "100000",
    "99999999999",
    "-1",
    "0",
];

/// Attributes worth setting on any element, with plausible homes.
const ATTRS: &[&str] = &[
    "pos",
    "quat",
    "euler",
    "axisangle",
    "size",
    "fromto",
    "mass",
    "density",
    "friction",
    "solref",
    "solimp",
    "margin",
    "gap",
    "condim",
    "range",
    "axis",
    "damping",
    "stiffness",
    "armature",
    "frictionloss",
    "gear",
    "ctrlrange",
    "forcerange",
    "timestep",
    "iterations",
    "tolerance",
    "impratio",
    "gravity",
    "width",
    "height",
    "nrow",
    "ncol",
    "count",
    "spacing",
    "fovy",
    "ipd",
    "shadowsize",
    "offwidth",
    "offheight",
    "offsamples",
    "nstack",
    "njmax",
    "nconmax",
    "nkey",
    "nuserdata",
    "user",
    "group",
    "priority",
    "rgba",
    "texrepeat",
    "scale",
    "refpos",
    "springref",
    "ref",
    "margin",
    "dim",
    "noise",
    "cutoff",
];

/// Attributes of MuJoCo 2.2's elements (its XML reference), for the elements in the seeds.
const ELEMENT_ATTRS: &[(&str, &[&str])] = &[
    (
        "option",
        &[
            "timestep",
            "gravity",
            "wind",
            "magnetic",
            "density",
            "viscosity",
            "impratio",
            "tolerance",
            "noslip_tolerance",
            "mpr_tolerance",
            "iterations",
            "noslip_iterations",
            "mpr_iterations",
            "o_margin",
            "o_solref",
            "o_solimp",
            "integrator",
            "cone",
            "jacobian",
            "solver",
            "collision",
        ],
    ),
    (
        "size",
        &[
            "njmax",
            "nconmax",
            "nstack",
            "nuserdata",
            "nkey",
            "nuser_body",
            "nuser_jnt",
            "nuser_geom",
            "nuser_site",
            "nuser_cam",
            "nuser_tendon",
            "nuser_actuator",
            "nuser_sensor",
        ],
    ),
    (
        "compiler",
        &[
            "boundmass",
            "boundinertia",
            "settotalmass",
            "balanceinertia",
            "fitaabb",
            "inertiagrouprange",
            "angle",
            "eulerseq",
            "coordinate",
            "inertiafromgeom",
            "convexhull",
            "discardvisual",
        ],
    ),
    (
        "geom",
        &[
            "size",
            "pos",
            "quat",
            "euler",
            "axisangle",
            "xyaxes",
            "zaxis",
            "fromto",
            "mass",
            "density",
            "friction",
            "solref",
            "solimp",
            "solmix",
            "margin",
            "gap",
            "condim",
            "contype",
            "conaffinity",
            "priority",
            "group",
            "rgba",
            "user",
            "fluidshape",
        ],
    ),
    (
        "body",
        &[
            "pos",
            "quat",
            "euler",
            "axisangle",
            "xyaxes",
            "zaxis",
            "mocap",
            "gravcomp",
            "user",
        ],
    ),
    (
        "joint",
        &[
            "pos",
            "axis",
            "range",
            "damping",
            "stiffness",
            "armature",
            "frictionloss",
            "springref",
            "ref",
            "margin",
            "solreflimit",
            "solimplimit",
            "solreffriction",
            "user",
        ],
    ),
    (
        "inertial",
        &["pos", "mass", "diaginertia", "fullinertia", "quat"],
    ),
    (
        "site",
        &["size", "pos", "quat", "type", "fromto", "group", "user"],
    ),
    (
        "motor",
        &[
            "gear",
            "ctrlrange",
            "forcerange",
            "ctrllimited",
            "forcelimited",
            "lengthrange",
            "user",
        ],
    ),
    (
        "light",
        &[
            "pos",
            "dir",
            "diffuse",
            "ambient",
            "specular",
            "attenuation",
            "cutoff",
            "exponent",
        ],
    ),
    ("camera", &["pos", "fovy", "ipd", "quat", "mode"]),
    ("headlight", &["ambient", "diffuse", "specular"]),
    (
        "quality",
        &[
            "shadowsize",
            "offsamples",
            "numslices",
            "numstacks",
            "numquads",
        ],
    ),
    (
        "global",
        &["offwidth", "offheight", "fovy", "ipd", "linewidth", "glow"],
    ),
    (
        "map",
        &[
            "znear",
            "zfar",
            "stiffness",
            "force",
            "torque",
            "fogstart",
            "fogend",
            "shadowclip",
            "shadowscale",
        ],
    ),
    (
        "texture",
        &[
            "width", "height", "random", "gridsize", "rgb1", "rgb2", "markrgb",
        ],
    ),
    (
        "material",
        &[
            "texrepeat",
            "emission",
            "specular",
            "shininess",
            "reflectance",
            "rgba",
        ],
    ),
    ("touch", &["noise", "cutoff", "user"]),
    ("framequat", &["noise", "cutoff"]),
    ("velocimeter", &["noise", "cutoff"]),
    ("gyro", &["noise", "cutoff"]),
    ("jointpos", &["noise", "cutoff"]),
    ("jointvel", &["noise", "cutoff"]),
    ("actuatorfrc", &["noise", "cutoff"]),
];

fn mjcf(rng: &mut Rng8, sh: &Shared, dir: &Path) -> Case {
    let (name, root) = pick(rng, &sh.mjcf);
    let mut root = root.clone();
    let mut what = vec![name.clone()];
    for _ in 0..rng.random_range(1..=3) {
        what.push(mutate_mjcf(rng, &mut root, dir));
    }
    let mut text = write_xml(&root);
    if rng.random_bool(0.1) {
        let (t, w) = damage_text(rng, &text);
        text = t;
        what.push(w);
    }
    let m = dir.join("model.xml");
    std::fs::write(&m, text).expect("write case model");
    let (m, o) = (s(&m), s(&dir.join("out")));
    let secs = pick(rng, &["0.01", "0.05", "0.2"]).to_string();
    let a = match rng.random_range(0..10) {
        0..=5 => args(&["sim", &m, "--seconds", &secs]),
        6..=8 => {
            let mut a = args(&[
                "render",
                &m,
                "--out",
                &format!("{o}.png"),
                "--width",
                "64",
                "--height",
                "48",
            ]);
            if rng.random_bool(0.5) {
                a.extend(args(&["--time", &secs]));
            }
            a
        }
        _ => args(&[
            "bench",
            "--model",
            &m,
            "--steps",
            "50",
            "--repeats",
            "1",
            "--stepping-only",
            "--no-rapier",
            "--no-stick",
        ]),
    };
    Case {
        what: what.join("; "),
        args: a,
        budget: false,
        check: Check::None,
        pre: None,
        bounded: false,
    }
}

fn mutate_mjcf(rng: &mut Rng8, root: &mut Element, dir: &Path) -> String {
    let paths = root.paths();
    match rng.random_range(0..12) {
        0..=2 => {
            // change an attribute that is there
            let p = pick(rng, &paths).clone();
            let e = root.at_mut(&p);
            if e.attrs.is_empty() {
                return format!("<{}> has no attribute", e.name);
            }
            let i = rng.random_range(0..e.attrs.len());
            let v = attr_value(rng, Some(&e.attrs[i].1.clone()));
            e.attrs[i].1 = v.clone();
            format!("<{}> {}=\"{}\"", e.name, e.attrs[i].0, clip(&v))
        }
        3 => {
            let p = pick(rng, &paths).clone();
            let e = root.at_mut(&p);
            // Mostly an attribute MuJoCo knows for this element, else any.
            let known = ELEMENT_ATTRS
                .iter()
                .find(|(n, _)| *n == e.name)
                .map(|(_, a)| *a)
                .filter(|_| rng.random_bool(0.8));
            let k = pick(rng, known.unwrap_or(ATTRS)).to_string();
            let v = attr_value(rng, None);
            e.set(&k, v.clone());
            format!("<{}> +{k}=\"{}\"", e.name, clip(&v))
        }
        4..=7 => snippet(rng, root, dir),
        8 if paths.len() > 1 => {
            let p = pick(rng, &paths[1..]).clone();
            let (last, parent) = p.split_last().expect("not the root");
            let e = root.at_mut(parent);
            let removed = e.children.remove(*last);
            match removed {
                Node::El(x) => format!("deleted <{}>", x.name),
                Node::Text(_) => "deleted text".into(),
            }
        }
        9 if paths.len() > 1 => {
            let p = pick(rng, &paths[1..]).clone();
            let (last, parent) = p.split_last().expect("not the root");
            let n = *pick(rng, &[1usize, 2, 50, 12_000]);
            let e = root.at_mut(parent);
            let x = e.children[*last].clone();
            for _ in 0..n {
                e.children.insert(*last, x.clone());
            }
            format!("duplicated an element of <{}> {n} times", e.name)
        }
        10 => {
            let wb = root.child_mut("worldbody");
            let d = *pick(rng, &[3usize, 40, 99, 150]);
            let mut b = Element::new("body", &[("pos", "0 0 0.1".into())])
                .with(Element::new("geom", &[("size", "0.01".into())]));
            for _ in 0..d {
                b = Element::new("body", &[("pos", "0.01 0 0".into())]).with(b);
            }
            wb.children.push(Node::El(b));
            format!("a chain of {d} nested bodies")
        }
        _ => {
            let d = *pick(rng, &[1usize, 2, 3]);
            include_chain(rng, root, dir, d)
        }
    }
}

fn clip(v: &str) -> String {
    if v.len() > 40 {
        format!(
            "{}…({} chars)",
            &v[..v.char_indices().nth(30).map_or(v.len(), |x| x.0)],
            v.len()
        )
    } else {
        v.to_string()
    }
}

/// Adds an element that exercises one of MuJoCo's size computations.
fn snippet(rng: &mut Rng8, root: &mut Element, dir: &Path) -> String {
    let n = rng.random_range(0..1000);
    let side = |rng: &mut Rng8| pick(rng, SIDES).to_string();
    match rng.random_range(0..11) {
        0 => {
            let (w, h) = (side(rng), side(rng));
            let ty = pick(rng, &["2d", "cube", "skybox"]).to_string();
            let b = pick(rng, &["checker", "gradient", "flat"]).to_string();
            let mut t = Element::new(
                "texture",
                &[
                    ("name", format!("fz_tex{n}")),
                    ("type", ty.clone()),
                    ("builtin", b),
                    ("width", w.clone()),
                    ("height", h.clone()),
                ],
            );
            if rng.random_bool(0.3) {
                t.set("mark", "random".into());
                t.set("random", pick(rng, FLOATS).to_string());
            }
            root.child_mut("asset").children.push(Node::El(t));
            format!("<texture type={ty} {w}×{h}>")
        }
        1 => {
            let (r, c) = (side(rng), side(rng));
            let mut h = Element::new(
                "hfield",
                &[
                    ("name", format!("fz_hf{n}")),
                    ("nrow", r.clone()),
                    ("ncol", c.clone()),
                    ("size", attr_value(rng, Some("1 1 0.1 0.1"))),
                ],
            );
            if rng.random_bool(0.4) {
                let f = asset_file(rng, dir, "hf");
                h.attrs.retain(|(k, _)| k != "nrow" && k != "ncol");
                h.set("file", f.clone());
                root.child_mut("asset").children.push(Node::El(h));
                geom_using(root, "hfield", &format!("fz_hf{n}"));
                return format!("<hfield file={f}>");
            }
            root.child_mut("asset").children.push(Node::El(h));
            geom_using(root, "hfield", &format!("fz_hf{n}"));
            format!("<hfield {r}×{c}>")
        }
        2 => {
            let nv = *pick(rng, &[0usize, 3, 4, 8, 50]);
            let vert: Vec<String> = (0..3 * nv)
                .map(|_| {
                    if rng.random_bool(0.1) {
                        pick(rng, FLOATS).to_string()
                    } else {
                        format!("{:.3}", rng.random_range(-1.0..1.0))
                    }
                })
                .collect();
            let nf = rng.random_range(0..6);
            let face: Vec<String> = (0..3 * nf)
                .map(|_| {
                    if rng.random_bool(0.15) {
                        pick(rng, INTS).to_string()
                    } else {
                        rng.random_range(0..nv.max(1) + 1).to_string()
                    }
                })
                .collect();
            let mut m = Element::new(
                "mesh",
                &[("name", format!("fz_mesh{n}")), ("vertex", vert.join(" "))],
            );
            if !face.is_empty() {
                m.set("face", face.join(" "));
            }
            if rng.random_bool(0.3) {
                m.set("scale", attr_value(rng, Some("1 1 1")));
            }
            let w = format!("<mesh {nv} vertices, face=\"{}\">", clip(&face.join(" ")));
            root.child_mut("asset").children.push(Node::El(m));
            geom_using(root, "mesh", &format!("fz_mesh{n}"));
            w
        }
        3 => {
            let f = asset_file(rng, dir, "mesh");
            let m = Element::new(
                "mesh",
                &[("name", format!("fz_mf{n}")), ("file", f.clone())],
            );
            root.child_mut("asset").children.push(Node::El(m));
            geom_using(root, "mesh", &format!("fz_mf{n}"));
            format!("<mesh file={f}>")
        }
        4 => {
            let f = asset_file(rng, dir, "tex");
            let ty = pick(rng, &["2d", "cube", "skybox"]).to_string();
            let t = Element::new(
                "texture",
                &[
                    ("name", format!("fz_tf{n}")),
                    ("type", ty),
                    ("file", f.clone()),
                ],
            );
            root.child_mut("asset").children.push(Node::El(t));
            format!("<texture file={f}>")
        }
        5 => {
            let ty = pick(
                rng,
                &[
                    "particle",
                    "grid",
                    "rope",
                    "loop",
                    "cloth",
                    "box",
                    "cylinder",
                    "ellipsoid",
                ],
            )
            .to_string();
            let cnt = |rng: &mut Rng8| {
                pick(rng, &["1", "2", "5", "10", "31", "100", "99999"]).to_string()
            };
            let count = format!("{} {} {}", cnt(rng), cnt(rng), cnt(rng));
            let c = Element::new(
                "composite",
                &[
                    ("type", ty.clone()),
                    ("count", count.clone()),
                    ("spacing", "0.05".into()),
                    ("prefix", format!("fz{n}")),
                ],
            )
            .with(Element::new("geom", &[("size", "0.01".into())]));
            let b = Element::new("body", &[("pos", "0 0 1".into())]).with(c);
            root.child_mut("worldbody").children.push(Node::El(b));
            format!("<composite type={ty} count=\"{count}\">")
        }
        6 => {
            let key = pick(
                rng,
                &[
                    "nstack",
                    "njmax",
                    "nconmax",
                    "nuserdata",
                    "nkey",
                    "nuser_body",
                    "nuser_geom",
                    "nuser_jnt",
                    "nuser_actuator",
                    "nuser_sensor",
                ],
            )
            .to_string();
            let v = pick(rng, INTS).to_string();
            root.child_mut("size").set(&key, v.clone());
            format!("<size {key}={v}>")
        }
        7 => {
            let key = pick(
                rng,
                &[
                    "timestep",
                    "iterations",
                    "noslip_iterations",
                    "mpr_iterations",
                    "tolerance",
                    "impratio",
                    "o_margin",
                    "density",
                    "viscosity",
                    "apirate",
                ],
            )
            .to_string();
            let v = number_literal(rng, None);
            root.child_mut("option").set(&key, v.clone());
            format!("<option {key}={v}>")
        }
        8 => {
            let (sec, key) = *pick(
                rng,
                &[
                    ("quality", "shadowsize"),
                    ("quality", "offsamples"),
                    ("quality", "numslices"),
                    ("quality", "numstacks"),
                    ("quality", "numquads"),
                    ("global", "offwidth"),
                    ("global", "offheight"),
                    ("global", "fovy"),
                    ("map", "znear"),
                    ("map", "zfar"),
                    ("scale", "framelength"),
                ],
            );
            let v = number_literal(rng, None);
            root.child_mut("visual").child_mut(sec).set(key, v.clone());
            format!("<visual><{sec} {key}={v}>")
        }
        9 => {
            let len = *pick(rng, &[0usize, 1, 7, 100_000]);
            let qpos = vec!["0"; len].join(" ");
            let kf = root.child_mut("keyframe");
            kf.children.push(Node::El(Element::new(
                "key",
                &[("time", pick(rng, FLOATS).to_string()), ("qpos", qpos)],
            )));
            format!("<key qpos of {len}>")
        }
        _ => {
            let size = pick(rng, INTS).to_string();
            let c = root.child_mut("custom");
            c.children.push(Node::El(Element::new(
                "numeric",
                &[("name", format!("fz_num{n}")), ("size", size.clone())],
            )));
            format!("<numeric size={size}>")
        }
    }
}

/// A geom in the world that uses asset `name` of `kind` (mesh, hfield).
fn geom_using(root: &mut Element, kind: &str, name: &str) {
    root.child_mut("worldbody")
        .children
        .push(Node::El(Element::new(
            "geom",
            &[
                ("type", kind.into()),
                (kind, name.into()),
                ("pos", "0 0 -1".into()),
            ],
        )));
}

/// Writes an asset file with an edge header into `dir` and returns its name: a PNG whose
/// IHDR declares huge sides, MuJoCo's custom texture/height-field format (int32 sides
/// first), a binary STL with a huge face count, an MSH with huge counts, or garbage.
fn asset_file(rng: &mut Rng8, dir: &Path, what: &str) -> String {
    let n = rng.random_range(0..1_000_000);
    let big = |rng: &mut Rng8| {
        *pick(
            rng,
            &[1u32, 2, 4096, 4097, 46341, 65536, 0x7fff_ffff, 0xffff_ffff],
        )
    };
    let (name, bytes): (String, Vec<u8>) = match (what, rng.random_range(0..3)) {
        ("mesh", 0) => {
            let mut b = vec![0u8; 80];
            b.extend(big(rng).to_le_bytes());
            b.extend([0u8; 50]);
            (format!("fz{n}.stl"), b)
        }
        ("mesh", 1) => {
            let mut b = Vec::new();
            for _ in 0..4 {
                b.extend((big(rng) as i32).to_le_bytes());
            }
            b.extend([0u8; 48]);
            (format!("fz{n}.msh"), b)
        }
        (_, 0) => {
            let (w, h) = (big(rng), big(rng));
            let mut b = b"\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR".to_vec();
            b.extend(w.to_be_bytes());
            b.extend(h.to_be_bytes());
            b.extend([8, 2, 0, 0, 0, 0, 0, 0, 0]);
            (format!("fz{n}.png"), b)
        }
        (_, 1) => {
            let (w, h) = (big(rng), big(rng));
            let mut b = Vec::new();
            b.extend((w as i32).to_le_bytes());
            b.extend((h as i32).to_le_bytes());
            b.extend(vec![0u8; *pick(rng, &[0usize, 16, 4096])]);
            (format!("fz{n}.bin"), b)
        }
        _ => {
            let len = rng.random_range(0..64);
            let b = (0..len).map(|_| rng.random()).collect();
            let ext = pick(rng, &["png", "stl", "msh", "bin", "obj"]);
            (format!("fz{n}.{ext}"), b)
        }
    };
    std::fs::write(dir.join(&name), bytes).expect("write asset file");
    name
}

/// Includes: a chain of `d` files (the last may include the first: a cycle), one of them
/// carrying a texture at a size from `SIDES`, or a file including itself.
fn include_chain(rng: &mut Rng8, root: &mut Element, dir: &Path, d: usize) -> String {
    let n = rng.random_range(0..1_000_000);
    let names: Vec<String> = (0..d).map(|i| format!("inc{n}_{i}.xml")).collect();
    let cycle = rng.random_bool(0.3);
    for (i, f) in names.iter().enumerate() {
        let mut m = Element::new("mujoco", &[]);
        if i == d - 1 {
            let w = pick(rng, SIDES).to_string();
            m = m.with(Element::new("asset", &[]).with(Element::new(
                "texture",
                &[
                    ("name", format!("inc{n}")),
                    ("type", "2d".into()),
                    ("builtin", "checker".into()),
                    ("width", w.clone()),
                    ("height", w),
                ],
            )));
            if cycle {
                m = m.with(Element::new("include", &[("file", names[0].clone())]));
            }
        } else {
            m = m.with(Element::new("include", &[("file", names[i + 1].clone())]));
        }
        std::fs::write(dir.join(f), write_xml(&m)).expect("write include");
    }
    root.children.push(Node::El(Element::new(
        "include",
        &[("file", names[0].clone())],
    )));
    format!(
        "include chain of {d}{}",
        if cycle { " (cycle)" } else { "" }
    )
}

// ---------------------------------------------------------------- CLI values

/// How a flag's value is drawn.
#[derive(Clone, Copy)]
pub enum V {
    Int,
    Float,
    File,
    Out,
    Word(&'static [&'static str]),
}

/// A subcommand, its valid base arguments, and the flags the fuzzer varies.
/// A subcommand's valid base arguments and the flags the fuzzer varies.
pub type Subcommand = (Vec<String>, Vec<(&'static str, V)>);

pub fn commands(l: &Local, dir: &Path) -> Vec<Subcommand> {
    let g = s(&l.genome);
    let t = s(&l.tiny);
    let m = s(&l.model);
    let o = s(&dir.join("out"));
    let run = s(&dir.join("run"));
    let rep = s(&dir.join("rep"));
    let modes: &[&str] = &[
        "passive",
        "locked,weak",
        "pairs",
        "bogus",
        "",
        "passive,passive,limb_loss,sensor_loss",
    ];
    vec![
        (
            args(&["sim", &m]),
            vec![("--seconds", V::Float), ("--timestep", V::Float)],
        ),
        (
            args(&[
                "render",
                &g,
                "--out",
                &format!("{o}.png"),
                "--config",
                &t,
                "--no-video",
            ]),
            vec![
                ("--time", V::Float),
                ("--width", V::Int),
                ("--height", V::Int),
                ("--frames", V::Int),
                ("--azimuth", V::Float),
                ("--elevation", V::Float),
                ("--distance", V::Float),
            ],
        ),
        (
            args(&["render", &m, "--out", &format!("{o}.png"), "--no-video"]),
            vec![
                ("--time", V::Float),
                ("--width", V::Int),
                ("--height", V::Int),
                ("--frames", V::Int),
                ("--distance", V::Float),
            ],
        ),
        (
            args(&["eval", &g, "--config", &t]),
            vec![
                ("--threads", V::Int),
                ("--replicates", V::Int),
                ("--engine", V::Word(&["mujoco", "rapier", "bullet"])),
                ("--trajectory", V::Out),
            ],
        ),
        (
            args(&["export", &g, "--out", &o]),
            vec![("--config", V::File)],
        ),
        (
            args(&["damage", &g, "--config", &t]),
            vec![("--threads", V::Int), ("--modes", V::Word(modes))],
        ),
        (
            args(&["random", "--out", &o, "--config", &t]),
            vec![("--seed", V::Int), ("--count", V::Int)],
        ),
        (
            args(&["replay", &g, "--out", &o, "--config", &t]),
            vec![("--threads", V::Int), ("--fail", V::Int)],
        ),
        (
            args(&[
                "run",
                "--config",
                &t,
                "--out",
                &o,
                "-q",
                "--generations",
                "0",
            ]),
            vec![
                ("--seed", V::Int),
                ("--runs", V::Int),
                ("--generations", V::Int),
                ("--threads", V::Int),
                ("--array-index", V::Int),
            ],
        ),
        (
            args(&["resume", &run, "-q"]),
            vec![("--generations", V::Int), ("--threads", V::Int)],
        ),
        (args(&["status", &run]), vec![]),
        (args(&["report", &run, "--out", &o]), vec![]),
        (
            args(&[
                "repertoire",
                &g,
                "--out",
                &o,
                "--config",
                &t,
                "-q",
                "--evaluations",
                "8",
                "--initial",
                "4",
                "--batch",
                "4",
                "--bins",
                "3",
            ]),
            vec![
                ("--evaluations", V::Int),
                ("--bins", V::Int),
                ("--range", V::Float),
                ("--batch", V::Int),
                ("--initial", V::Int),
                ("--seed", V::Int),
                ("--threads", V::Int),
            ],
        ),
        (
            args(&["recover", &rep, "--fail", "0"]),
            vec![
                ("--fail", V::Word(&["0", "1", "all", "99", "-1", "x"])),
                (
                    "--mode",
                    V::Word(&[
                        "passive",
                        "locked",
                        "weak",
                        "limb_loss",
                        "sensor_loss",
                        "bogus",
                    ]),
                ),
                ("--max-trials", V::Int),
                ("--alpha", V::Float),
                ("--kappa", V::Float),
            ],
        ),
        (
            args(&["crossval", &g, "--out", &o, "--config", &t]),
            vec![("--threads", V::Int)],
        ),
        (
            args(&[
                "bench",
                "--model",
                &m,
                "--stepping-only",
                "--no-rapier",
                "--no-stick",
                "--steps",
                "50",
                "--repeats",
                "1",
            ]),
            vec![
                ("--steps", V::Int),
                ("--repeats", V::Int),
                ("--ctrl-noise", V::Float),
                ("--model", V::File),
            ],
        ),
    ]
}

/// A path of an awkward kind: missing, a folder, empty, /dev/null, a file of another
/// kind, a name with a newline.
fn odd_path(rng: &mut Rng8, l: &Local, dir: &Path) -> String {
    match rng.random_range(0..7) {
        0 => s(&dir.join("no/such/file")),
        1 => s(dir),
        2 => {
            let p = dir.join("empty");
            std::fs::write(&p, "").expect("write empty");
            s(&p)
        }
        3 => "/dev/null".into(),
        4 => s(&l.tiny),
        5 => s(&l.genome),
        _ => s(&dir.join("new\nline")),
    }
}

fn cli(rng: &mut Rng8, sh: &Shared, l: &Local, dir: &Path) -> Case {
    copy_dir(&sh.run, &dir.join("run"));
    if let Some(r) = &sh.repertoire {
        copy_dir(r, &dir.join("rep"));
    }
    let cmds = commands(l, dir);
    let (base, flags) = pick(rng, &cmds).clone();
    let mut a = base.clone();
    let mut what = Vec::new();
    let mut budget = false;
    let n = if flags.is_empty() {
        0
    } else {
        rng.random_range(1..=2)
    };
    for _ in 0..n {
        let (flag, kind) = *pick(rng, &flags);
        let value = match kind {
            V::Int => match rng.random_range(0..10) {
                0 => pick(rng, JUNK).to_string(),
                1 => pick(rng, FLOATS).to_string(),
                _ => pick(rng, INTS).to_string(),
            },
            V::Float => match rng.random_range(0..10) {
                0 => pick(rng, JUNK).to_string(),
                1..=3 => pick(rng, INTS).to_string(),
                _ => pick(rng, FLOATS).to_string(),
            },
            V::File | V::Out => odd_path(rng, l, dir),
            V::Word(ws) => pick(rng, ws).to_string(),
        };
        // The last occurrence of a flag wins for clap? No: clap refuses repeats of most
        // flags, so replace a base value and only sometimes repeat.
        if let Some(i) = a.iter().position(|x| x == flag) {
            if rng.random_bool(0.8) && i + 1 < a.len() {
                a[i + 1] = value.clone();
            } else {
                a.extend([flag.to_string(), value.clone()]);
            }
        } else {
            a.extend([flag.to_string(), value.clone()]);
        }
        what.push(format!("{flag} {value:?}"));
    }
    match rng.random_range(0..12) {
        0 => {
            a.push("--fuzz-unknown".into());
            what.push("unknown flag".into());
        }
        1 if a.len() > 1 => {
            let i = rng.random_range(1..a.len());
            what.push(format!("dropped argument {:?}", a[i]));
            a.remove(i);
        }
        2 if a.len() > 1 => {
            // the main input replaced by an awkward path
            let p = odd_path(rng, l, dir);
            what.push(format!("input {p:?}"));
            a[1] = p;
        }
        _ => {}
    }
    // A budget: the last value of a work-setting flag (clap takes the last) within what a
    // user may mean.
    for (i, x) in a.iter().enumerate() {
        let v = a.get(i + 1).and_then(|v| v.parse::<f64>().ok());
        let last = !a[i + 1..].contains(x);
        if let (Some(v), true) = (v, last) {
            let before = |flag: &str, default: f64| {
                base.iter()
                    .position(|y| y == flag)
                    .and_then(|j| base.get(j + 1))
                    .and_then(|y| y.parse::<f64>().ok())
                    .unwrap_or(default)
            };
            if CLI_BUDGETS
                .iter()
                .any(|(f, d, max)| f == x && v > before(f, *d) && v <= *max)
                || (x == "--timestep" && (1e-5..0.002).contains(&v))
            {
                budget = true;
            }
        }
    }
    let check = if a[0] == "resume" {
        Check::After(dir.join("run"))
    } else {
        Check::None
    };
    Case {
        what: format!("{}: {}", a[0], what.join("; ")),
        args: a,
        budget,
        check,
        pre: None,
        bounded: false,
    }
}

// ---------------------------------------------------------------- run folders

/// Copies a folder tree (files and folders only).
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("make folder");
    for e in std::fs::read_dir(from).expect("list folder").flatten() {
        let p = e.path();
        let q = to.join(e.file_name());
        if p.is_dir() {
            copy_dir(&p, &q);
        } else {
            std::fs::copy(&p, &q).expect("copy file");
        }
    }
}

/// The files of a run folder the corruptions pick from.
const RUN_FILES: &[&str] = &[
    "generations.csv",
    "generations.csv",
    "fronts.jsonl",
    "fronts.jsonl",
    "costs.jsonl",
    "checkpoint.json",
    "checkpoint.prev.json",
    "config.toml",
    "run.json",
    "final_front.json",
];

/// One corruption of `file` in run folder `dir`.
fn corrupt(rng: &mut Rng8, dir: &Path, file: &str) -> String {
    let p = dir.join(file);
    let text = std::fs::read_to_string(&p).unwrap_or_default();
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let nl = lines.len().max(1);
    let (new, what): (Option<String>, String) = match rng.random_range(0..11) {
        0 => {
            let i = rng.random_range(0..text.len().max(1));
            (
                Some(text[..floor(&text, i)].to_string()),
                format!("truncated at byte {i}"),
            )
        }
        1 => (
            Some(lines[..lines.len().saturating_sub(1)].concat()),
            "cut the last line".into(),
        ),
        2 => {
            let i = rng.random_range(0..nl);
            let mut l = lines.clone();
            if i < l.len() {
                l.remove(i);
            }
            (Some(l.concat()), format!("cut line {}", i + 1))
        }
        3 => (None, "deleted".into()),
        4 => {
            let i = rng.random_range(0..nl);
            let mut l = lines.clone();
            if let Some(x) = l.get(i).copied() {
                l.insert(i, x);
            }
            (Some(l.concat()), format!("duplicated line {}", i + 1))
        }
        5 => {
            let mut l = lines.clone();
            if l.len() >= 3 {
                let i = rng.random_range(1..l.len());
                let j = rng.random_range(1..l.len());
                l.swap(i, j);
                (
                    Some(l.concat()),
                    format!("swapped lines {} and {}", i + 1, j + 1),
                )
            } else {
                (Some(l.concat()), "swap: too few lines".into())
            }
        }
        6 => {
            let (t, w) = damage_text(rng, &text);
            (Some(t), w)
        }
        7 => (Some(String::new()), "emptied".into()),
        8 => (
            Some(format!("{text}{}", lines.last().copied().unwrap_or("x\n"))),
            "appended a copy of the last line".into(),
        ),
        9 => (
            Some(format!("{text}garbage,{{\n")),
            "appended garbage".into(),
        ),
        _ => {
            // a number in a line replaced by an edge value
            let mut t = text.clone();
            let starts: Vec<usize> = t
                .char_indices()
                .filter(|(i, c)| {
                    c.is_ascii_digit() && (*i == 0 || !t.as_bytes()[i - 1].is_ascii_alphanumeric())
                })
                .map(|(i, _)| i)
                .collect();
            if starts.is_empty() {
                (Some(t), "no number".into())
            } else {
                let i = *pick(rng, &starts);
                let end = t[i..]
                    .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                    .map_or(t.len(), |k| i + k);
                let v = number_literal(rng, t[i..end].parse().ok());
                t.replace_range(i..end, &v);
                (Some(t), format!("a number at byte {i} → {v}"))
            }
        }
    };
    match new {
        Some(t) => std::fs::write(&p, t).expect("write corrupted file"),
        None => {
            let _ = std::fs::remove_file(&p);
        }
    }
    format!("{file} {what}")
}

/// The largest char boundary ≤ i.
fn floor(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i.min(s.len())
}

fn run_folder(rng: &mut Rng8, sh: &Shared, dir: &Path) -> Case {
    let exp = dir.join("exp");
    let run = exp.join("run_000");
    copy_dir(&sh.run, &run);
    let mut what = Vec::new();
    for _ in 0..rng.random_range(1..=2) {
        let f = *pick(rng, RUN_FILES);
        what.push(corrupt(rng, &run, f));
    }
    let target = if rng.random_bool(0.7) { &run } else { &exp };
    let t = s(target);
    let (a, check) = match rng.random_range(0..10) {
        0..=4 => {
            let mut a = args(&["resume", &t, "-q", "--threads", "1"]);
            if rng.random_bool(0.6) {
                let g = pick(rng, &["4", "5", "3", "2"]).to_string();
                a.extend(args(&["--generations", &g]));
            }
            (a, Check::After(run.clone()))
        }
        5..=7 => {
            let mut a = args(&["status", &t]);
            if rng.random_bool(0.3) {
                a.push("--json".into());
            }
            (a, Check::Before(crate::history::check(&run, false)))
        }
        _ => (
            args(&["report", &t, "--out", &s(&dir.join("report"))]),
            Check::Before(crate::history::check(&run, false)),
        ),
    };
    Case {
        what: what.join("; "),
        args: a,
        budget: false,
        check,
        pre: None,
        bounded: false,
    }
}
