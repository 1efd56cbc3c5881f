//! Experiment configuration: one TOML file with one section per stage. Every key has the
//! paper's value as default (docs/config.md lists them all); unknown keys and out-of-range
//! values are errors naming the file, the key and the reason.

use crate::eval::{EvalConfig, Protocol};
use crate::task::{TaskConfig, TaskRef, Unresolved};
use modevo_base::read_user_text;
use modevo_model::control::ControlConfig;
use modevo_model::genome::GenomeParams;
use modevo_model::phenotype::DevelopConfig;
use modevo_model::physics::PhysicsConfig;
use modevo_model::terrain::Terrain;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Longest simulated time modevo accepts for one settle or one run (`evaluation.settle_time`,
/// `evaluation.duration`), in seconds: 60× the paper's 10 s runs. One evaluation simulates
/// the settle, the intact run and one run per failure (21 runs for a 20-module robot), so
/// at 600 s it is already about 6 million steps at 2 ms; i64::MAX seconds would never end.
pub const MAX_SIMULATED_SECONDS: f64 = 600.0;

/// Longest distance (m) modevo accepts where a setting is a distance a robot travels in a
/// run (`evaluation.target_distance`, `evaluation.penalty_below`, `repertoire --range`):
/// 1000× the paper's 1 m target. The fastest robot modevo evolved walked 1.4 m in 10 s
/// (0.14 m/s), so even the longest run allowed ([`MAX_SIMULATED_SECONDS`]) takes it about
/// 85 m; a rem this far stays far below the 10⁹ an invalid robot scores
/// ([`crate::task::UNSTABLE_REM`]), and `1e308` made rem infinite.
pub const MAX_TRAVEL_DISTANCE: f64 = 1000.0;

/// Largest `evaluation.penalty_factor`: 1000× (the paper: 1.5). Times a rem of at most
/// about [`MAX_TRAVEL_DISTANCE`] that keeps a penalised robot's rem below the 10⁹ of an
/// invalid one, so that every valid robot still dominates every invalid one.
pub const MAX_PENALTY_FACTOR: f64 = 1000.0;

/// Largest `experiment.population` (μ = λ): 1250× the paper's 80. A generation holds
/// μ + λ genomes with their evaluations in memory and the checkpoint writes them all.
pub const MAX_POPULATION: usize = 100_000;
/// Largest `experiment.generations`: 2500× the paper's 400 (a paper run takes about a day
/// on 2 cores; a run can always be extended with `modevo resume --generations`).
pub const MAX_GENERATIONS: usize = 1_000_000;
/// Largest `experiment.runs`: 400× the paper's 25.
pub const MAX_RUNS: usize = 10_000;

/// Largest `evaluation.replicates`: every robot is evaluated this many times (robust.toml
/// uses 3); 1000 already multiplies a generation's cost by 1000.
pub const MAX_REPLICATES: usize = 1_000;

/// Most worker threads modevo starts: 16 per core the machine has, at least 64. Results do
/// not depend on the thread count and more threads than cores only add switching; the OS
/// needs seconds merely to start thousands of threads (2 000 take 8.6 s), and 100 000 exhaust
/// its limits.
pub fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    (16 * cores).max(64)
}

/// Checks a worker-thread count (0 = one per core) against [`max_threads`]; the error is
/// the reason, for the caller to put after the name of the setting.
pub fn check_threads(threads: usize) -> Result<(), String> {
    let max = max_threads();
    if threads > max {
        return Err(format!(
            "must be at most {max} (16 per core, at least 64; 0 = one per core), got {threads}"
        ));
    }
    Ok(())
}

/// Largest config file modevo reads (bytes): 16 MiB. A config is a few kilobytes; even a
/// `failure_joints` list naming thousands of joints is far below it.
pub const MAX_CONFIG_BYTES: u64 = 16 << 20;

/// A configuration problem: which file, which key, why.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("cannot read config file {path}")]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Parse { path: String, message: String },
    #[error("{path}: `{field}` {reason}")]
    BadValue {
        path: String,
        field: String,
        reason: String,
    },
}

/// The `[experiment]` section: the evolutionary run itself (paper §3.3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentConfig {
    /// Name used for run folders.
    pub name: String,
    /// Master seed; run k uses a seed derived from it and k.
    pub seed: u64,
    /// Independent runs (25 in the paper).
    pub runs: usize,
    /// Population size μ = offspring per generation λ (80).
    pub population: usize,
    /// Offspring generations after the random initial one (400).
    pub generations: usize,
    /// Probability that a pair of selected parents is crossed (0.35).
    pub crossover_rate: f64,
    /// Probability that an offspring is mutated (0.75).
    pub mutation_rate: f64,
    /// Of the crossed pairs, the fraction recombined by grafting instead of Sims crossover.
    pub graft_fraction: f64,
    /// Worker threads (0 = one per core; at most [`max_threads`]).
    pub threads: usize,
    /// Run the runs side by side on the thread pool instead of one after another.
    pub parallel_runs: bool,
    /// Exact racing of offspring (docs/decisions.md, "Racing"): stop simulating an
    /// offspring while the best point it can still reach lies in a front after the one
    /// that fills the μ survivors, and reuse the evaluation of an identical robot (same body, same expressed
    /// controllers). The run's files are bit-identical with it off; only the count of
    /// simulated runs differs.
    pub racing: bool,
    /// Replace offspring whose robot is identical to a parent's or to an earlier
    /// offspring's by fresh variation before evaluation (pymoo's duplicate elimination;
    /// off in the paper's protocol).
    pub eliminate_duplicates: bool,
}

impl Default for ExperimentConfig {
    fn default() -> Self {
        ExperimentConfig {
            name: "paper".into(),
            seed: 1,
            runs: 25,
            population: 80,
            generations: 400,
            crossover_rate: 0.35,
            mutation_rate: 0.75,
            graft_fraction: 0.5,
            threads: 0,
            parallel_runs: false,
            racing: true,
            eliminate_duplicates: false,
        }
    }
}

/// The `[development]` section (docs/config.md; the rules: docs/genome.md §2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DevelopmentSection {
    /// At most this many modules per robot.
    pub max_modules: usize,
    /// Gap between parent and child faces; the hinge sits in its middle (m).
    pub joint_gap: f64,
}

impl Default for DevelopmentSection {
    fn default() -> Self {
        let d = DevelopConfig::default();
        DevelopmentSection {
            max_modules: d.max_modules,
            joint_gap: d.joint_gap,
        }
    }
}

/// Only the `[environment]` table of a config file, the other sections ignored
/// ([`Config::from_toml_in`]).
#[derive(Deserialize)]
struct EnvironmentOnly {
    #[serde(default)]
    environment: Option<modevo_model::terrain::EnvironmentKeys>,
}

/// A whole configuration file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub experiment: ExperimentConfig,
    pub physics: PhysicsConfig,
    pub control: ControlConfig,
    pub evaluation: EvalConfig,
    pub development: DevelopmentSection,
    pub genome: GenomeParams,
    /// What the run optimises (`crate::task`); absent from a written config when it is the
    /// paper's, so that such files are the same as before tasks existed.
    #[serde(skip_serializing_if = "TaskConfig::is_paper")]
    pub task: TaskConfig,
    /// The ground (`modevo_model::terrain`); absent from a written config when flat, so that such
    /// files are the same as before terrain existed.
    #[serde(skip_serializing_if = "Terrain::is_flat")]
    pub environment: Terrain,
}

impl Config {
    /// Reads and validates a config file.
    pub fn load(path: &Path) -> Result<Config, ConfigError> {
        let text = read_user_text(path, MAX_CONFIG_BYTES, "a config file").map_err(|source| {
            ConfigError::Read {
                path: path.to_owned(),
                source,
            }
        })?;
        Config::from_toml_in(&text, &path.display().to_string(), path.parent())
    }

    /// Parses and validates TOML text; `label` names it in errors. A relative
    /// `genome.fixed_body` is taken from the current directory.
    pub fn from_toml(text: &str, label: &str) -> Result<Config, ConfigError> {
        Config::from_toml_in(text, label, None)
    }

    /// [`Config::from_toml`] with a relative `genome.fixed_body` taken from `base` (the
    /// config file's folder; `None`: the current directory).
    pub fn from_toml_in(
        text: &str,
        label: &str,
        base: Option<&Path>,
    ) -> Result<Config, ConfigError> {
        let parse_error = |e: toml::de::Error| ConfigError::Parse {
            path: label.to_owned(),
            message: toml_error(text, &e),
        };
        // `[environment]` first, on its own: which keys it may have depends on its
        // `terrain`, and an error about that found inside the whole parse (serde's
        // `try_from`) would point at the section's header, not name the key as a BadValue.
        let env: EnvironmentOnly = toml::from_str(text).map_err(parse_error)?;
        if let Some(keys) = env.environment {
            Terrain::from_keys(keys).map_err(|(field, reason)| ConfigError::BadValue {
                path: label.to_owned(),
                field,
                reason,
            })?;
        }
        let mut c: Config = toml::from_str(text).map_err(parse_error)?;
        c.genome
            .load_fixed_body(base)
            .map_err(|(f, reason)| ConfigError::BadValue {
                path: label.to_owned(),
                field: format!("genome.{f}"),
                reason,
            })?;
        // The terrain's ranges before its file is read: `height = nan` is about the height,
        // not about the map it would scale.
        c.environment
            .validate()
            .map_err(|(field, reason)| ConfigError::BadValue {
                path: label.to_owned(),
                field,
                reason,
            })?;
        c.environment
            .load_file(base)
            .map_err(|(field, reason)| ConfigError::BadValue {
                path: label.to_owned(),
                field,
                reason,
            })?;
        c.validate(label)?;
        Ok(c)
    }

    /// The resolved configuration as TOML (every key, defaults included).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a Config always serialises")
    }

    /// The engine `[physics] engine` names (validated configs always name one; MuJoCo 2.2
    /// otherwise).
    pub fn engine(&self) -> modevo_sim::Engine {
        self.physics.engine.parse().unwrap_or_default()
    }

    pub fn protocol(&self) -> Protocol {
        Protocol {
            physics: self.physics.clone(),
            control: self.control.clone(),
            eval: self.evaluation.clone(),
            task: self.task_ref(),
            engine: self.engine(),
            ground: Arc::new(self.environment.ground().expect(
                "a validated config's terrain builds (a file terrain is read by Config::load)",
            )),
            cancel: Default::default(),
        }
    }

    /// The task `[task]` selects (validated configs always resolve; one built in code
    /// that does not gets a task that scores every robot as invalid and says why).
    pub fn task_ref(&self) -> TaskRef {
        self.task.build().unwrap_or_else(|(field, why)| {
            TaskRef::new(Unresolved {
                kind: self.task.kind.clone(),
                why: format!("{field} {why}"),
            })
        })
    }

    pub fn develop(&self) -> DevelopConfig {
        DevelopConfig {
            max_modules: self.development.max_modules,
            joint_gap: self.development.joint_gap,
            density: self.physics.density,
        }
    }

    /// Checks every range; the error names the key as `section.key`.
    pub fn validate(&self, label: &str) -> Result<(), ConfigError> {
        let bad = |field: &str, reason: String| ConfigError::BadValue {
            path: label.to_owned(),
            field: field.to_owned(),
            reason,
        };
        let e = &self.experiment;
        if e.population < 2 {
            return Err(bad(
                "experiment.population",
                format!("must be at least 2, got {}", e.population),
            ));
        }
        if e.runs == 0 {
            return Err(bad("experiment.runs", "must be at least 1".into()));
        }
        for (k, v, max) in [
            ("experiment.population", e.population, MAX_POPULATION),
            ("experiment.generations", e.generations, MAX_GENERATIONS),
            ("experiment.runs", e.runs, MAX_RUNS),
        ] {
            if v > max {
                return Err(bad(k, format!("must be at most {max}, got {v}")));
            }
        }
        check_threads(e.threads).map_err(|r| bad("experiment.threads", r))?;
        for (k, v) in [
            ("experiment.crossover_rate", e.crossover_rate),
            ("experiment.mutation_rate", e.mutation_rate),
            ("experiment.graft_fraction", e.graft_fraction),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(bad(k, format!("must be a probability in [0, 1], got {v}")));
            }
        }
        self.physics.validate().map_err(|(f, r)| bad(&f, r))?;
        if let Err(e) = self.physics.engine.parse::<modevo_sim::Engine>() {
            return Err(bad("physics.engine", e.to_string()));
        }
        self.environment.validate().map_err(|(f, r)| bad(&f, r))?;
        let c = &self.control;
        for (k, v) in [
            ("control.rate", c.rate),
            ("control.linvel_scale", c.linvel_scale),
            ("control.angvel_scale", c.angvel_scale),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(k, format!("must be a positive number, got {v}")));
            }
        }
        if c.rate * self.physics.timestep > 1.0 {
            return Err(bad(
                "control.rate",
                format!(
                    "{} Hz is faster than the physics step ({} s)",
                    c.rate, self.physics.timestep
                ),
            ));
        }
        let v = &self.evaluation;
        for (k, x) in [
            ("evaluation.settle_time", v.settle_time),
            ("evaluation.penalty_below", v.penalty_below),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                return Err(bad(k, format!("must be a number ≥ 0, got {x}")));
            }
        }
        for (k, x) in [
            ("evaluation.settle_time", v.settle_time),
            ("evaluation.duration", v.duration),
        ] {
            if x > MAX_SIMULATED_SECONDS {
                return Err(bad(
                    k,
                    format!(
                        "must be at most {MAX_SIMULATED_SECONDS} s of simulated time, got {}",
                        modevo_base::num(x)
                    ),
                ));
            }
        }
        for (k, x) in [
            ("evaluation.duration", v.duration),
            ("evaluation.target_distance", v.target_distance),
            ("evaluation.penalty_factor", v.penalty_factor),
        ] {
            if !(x.is_finite() && x > 0.0) {
                return Err(bad(k, format!("must be a positive number, got {x}")));
            }
        }
        for (k, x) in [
            ("evaluation.target_distance", v.target_distance),
            ("evaluation.penalty_below", v.penalty_below),
        ] {
            if x > MAX_TRAVEL_DISTANCE {
                return Err(bad(
                    k,
                    format!(
                        "must be at most {MAX_TRAVEL_DISTANCE} m, far beyond what a robot travels in a run (the fastest modevo evolved: 1.4 m in 10 s), got {}",
                        modevo_base::num(x)
                    ),
                ));
            }
        }
        if v.penalty_factor > MAX_PENALTY_FACTOR {
            return Err(bad(
                "evaluation.penalty_factor",
                format!(
                    "must be at most {MAX_PENALTY_FACTOR}, so that a penalised rem stays below the 1e9 of an invalid robot, got {}",
                    modevo_base::num(v.penalty_factor)
                ),
            ));
        }
        let k = v.weak_factor;
        if !(k > 0.0 && k < 1.0) {
            return Err(bad(
                "evaluation.weak_factor",
                format!(
                    "must be a torque factor in (0, 1) (0 is the mode `passive`, 1 an intact motor), got {k}"
                ),
            ));
        }
        if let Some(x) = v.max_com_drop {
            if !(x.is_finite() && x > 0.0) {
                return Err(bad(
                    "evaluation.max_com_drop",
                    format!("must be a positive number of metres, got {x}"),
                ));
            }
        }
        if v.replicates == 0 {
            return Err(bad(
                "evaluation.replicates",
                "must be at least 1 (1 = the single nominal evaluation)".into(),
            ));
        }
        if v.replicates > MAX_REPLICATES {
            return Err(bad(
                "evaluation.replicates",
                format!("must be at most {MAX_REPLICATES}, got {}", v.replicates),
            ));
        }
        let x = v.replicate_joint_speed;
        if !(x.is_finite() && x >= 0.0) {
            return Err(bad(
                "evaluation.replicate_joint_speed",
                format!("must be a number of rad/s ≥ 0, got {x}"),
            ));
        }
        if v.failure_modes.is_empty() {
            return Err(bad(
                "evaluation.failure_modes",
                "must name at least one mode (\"passive\" is the paper's); for evolution that never sees damage use [task] kind = \"damage_blind\"".into(),
            ));
        }
        if let Some(r) = v.failure_joints.problem() {
            return Err(bad("evaluation.failure_joints", r));
        }
        self.task.build().map_err(|(f, r)| bad(&f, r))?;
        let d = &self.development;
        if d.max_modules == 0 {
            return Err(bad("development.max_modules", "must be at least 1".into()));
        }
        if !(d.joint_gap.is_finite() && d.joint_gap > 0.0 && d.joint_gap <= 0.05) {
            return Err(bad(
                "development.joint_gap",
                format!("must be in (0, 0.05] m, got {}", d.joint_gap),
            ));
        }
        self.genome
            .validate()
            .map_err(|(f, r)| bad(&format!("genome.{f}"), r))?;
        self.check_fixed_body()
            .map_err(|r| bad("genome.fixed_body", r))?;
        Ok(())
    }
}

impl Config {
    /// Fixed-body mode: the body must be loaded and have a joint to move under this
    /// config's development.
    fn check_fixed_body(&self) -> Result<(), String> {
        let g = &self.genome;
        let (Some(given), body) = (&g.fixed_body, &g.fixed_body_genome) else {
            return Ok(());
        };
        let shown = format!("is {:?}", given.display().to_string());
        let Some(body) = body else {
            return Err(format!(
                "{shown}, but the body was not loaded (GenomeParams::load_fixed_body; \
                 Config::load and Config::from_toml do it)"
            ));
        };
        let p = modevo_model::phenotype::develop(body, &self.develop());
        if p.joints.is_empty() {
            return Err(format!(
                "{shown}: that genome develops into a body without joints ({} module, \
                 development.max_modules = {}): there is no controller to evolve",
                p.modules.len(),
                self.development.max_modules
            ));
        }
        Ok(())
    }
}

/// A TOML error as one line: where (line, column and, when the line assigns a key, the key
/// as `section.key`) and why. toml's own text quotes the offending source line under a
/// caret, which for a long line (an array of thousands of numbers) is kilobytes.
fn toml_error(text: &str, e: &toml::de::Error) -> String {
    let why = e.message().trim().replace('\n', " ");
    let Some(span) = e.span() else {
        return why;
    };
    let at = span.start.min(text.len());
    let before = &text.as_bytes()[..at];
    let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |i| i + 1);
    let column = 1 + String::from_utf8_lossy(&before[line_start..])
        .chars()
        .count();
    let this_line = text[line_start..].lines().next().unwrap_or("");
    let section = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && !l.starts_with("[["))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_owned());
    let key = this_line
        .split_once('=')
        .map(|(k, _)| k.trim())
        .filter(|k| !k.is_empty() && k.len() <= 64 && !k.contains(['[', '"', '#']));
    let field = match (section, key) {
        (Some(s), Some(k)) => format!(" (`{s}.{k}`)"),
        (None, Some(k)) => format!(" (`{k}`)"),
        _ => String::new(),
    };
    format!("line {line}, column {column}{field}: {why}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers() {
        let c = Config::default();
        assert_eq!(
            (
                c.experiment.population,
                c.experiment.generations,
                c.experiment.runs
            ),
            (80, 400, 25)
        );
        assert_eq!(
            (c.experiment.crossover_rate, c.experiment.mutation_rate),
            (0.35, 0.75)
        );
        assert_eq!(c.physics.torque_limit, 1.75);
        assert_eq!(c.evaluation.duration, 10.0);
        c.validate("default").unwrap();
    }

    #[test]
    fn resolved_toml_round_trips() {
        let c = Config::default();
        let back = Config::from_toml(&c.to_toml(), "resolved").unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn values_no_user_means_are_refused_naming_the_key() {
        let cases = [
            (
                "[evaluation]\nsettle_time = 1e5\n",
                "evaluation.settle_time",
                "at most 600",
            ),
            (
                "[evaluation]\nsettle_time = 9223372036854775807\n",
                "evaluation.settle_time",
                "at most 600",
            ),
            (
                "[evaluation]\nduration = 1e5\n",
                "evaluation.duration",
                "at most 600",
            ),
            (
                "[evaluation]\nduration = 9223372036854775807\n",
                "evaluation.duration",
                "at most 600",
            ),
            (
                "[physics]\ntimestep = 1e-300\n",
                "physics.timestep",
                "too fine",
            ),
            (
                "[physics]\ntimestep = 1e-6\n",
                "physics.timestep",
                "too fine",
            ),
            (
                "[experiment]\nthreads = 100000\n",
                "experiment.threads",
                "at most",
            ),
            (
                "[experiment]\npopulation = 1000000\n",
                "experiment.population",
                "at most 100000",
            ),
            (
                "[experiment]\ngenerations = 9223372036854775807\n",
                "experiment.generations",
                "at most 1000000",
            ),
            (
                "[experiment]\nruns = 100000\n",
                "experiment.runs",
                "at most 10000",
            ),
            (
                "[evaluation]\nreplicates = 100000\n",
                "evaluation.replicates",
                "at most 1000",
            ),
        ];
        for (text, key, reason) in cases {
            let e = Config::from_toml(text, "x.toml").unwrap_err().to_string();
            assert!(
                e.starts_with("x.toml: ") && e.contains(key) && e.contains(reason),
                "{text}: {e}"
            );
        }
        // The bounds themselves are allowed.
        let ok = "[evaluation]\nsettle_time = 600\nduration = 600\n[physics]\ntimestep = 1e-5\n";
        Config::from_toml(ok, "ok.toml").unwrap();
    }

    /// Keys where a negative value means something: directions and angles, and the
    /// objectives an invalid robot gets (whatever the program driving the run says).
    const NEGATIVE_ALLOWED: &[&str] = &[
        "environment.angle",
        "environment.direction",
        "task.heading",
        "task.params.invalid",
    ];

    /// Where a float sits in a config table: the key's path and, in an array, the index.
    type FloatAt = (Vec<String>, Option<usize>);

    fn float_keys(t: &toml::Table, prefix: &[String], out: &mut Vec<FloatAt>) {
        for (k, v) in t {
            let path: Vec<String> = prefix.iter().cloned().chain([k.clone()]).collect();
            match v {
                toml::Value::Float(_) => out.push((path, None)),
                toml::Value::Array(a) => {
                    for (i, x) in a.iter().enumerate() {
                        if x.is_float() {
                            out.push((path.clone(), Some(i)));
                        }
                    }
                }
                toml::Value::Table(sub) => float_keys(sub, &path, out),
                _ => {}
            }
        }
    }

    fn set_float(t: &mut toml::Table, (path, index): &FloatAt, x: f64) {
        let (last, sections) = path.split_last().unwrap();
        let mut t = t;
        for s in sections {
            t = t.get_mut(s).unwrap().as_table_mut().unwrap();
        }
        match index {
            None => t[last] = toml::Value::Float(x),
            Some(i) => t[last].as_array_mut().unwrap()[*i] = toml::Value::Float(x),
        }
    }

    /// The config schema's every float key, from the resolved default config and the
    /// variants that have keys of their own (`evaluation.max_com_drop`, each terrain kind
    /// as it is written, the `heading` and `external` tasks): NaN, ∞ and −∞ are refused
    /// naming the key, and so is −1 but where [`NEGATIVE_ALLOWED`] (where it is accepted).
    /// A new float key is covered without a new test.
    #[test]
    fn every_float_key_refuses_nan_infinity_and_meaningless_negatives() {
        use modevo_model::terrain::{EnvironmentKeys, SizeKey, TERRAIN_KEYS};
        let dir = tempfile::tempdir().unwrap();
        let map = dir.path().join("map.csv");
        std::fs::write(&map, "0,1\n1,0\n").unwrap();
        let base: toml::Table = Config::default().to_toml().parse().unwrap();
        let mut variants = vec![base.clone()];
        let mut guard = base.clone();
        guard["evaluation"]
            .as_table_mut()
            .unwrap()
            .insert("max_com_drop".into(), toml::Value::Float(0.05));
        variants.push(guard);
        for (kind, _) in TERRAIN_KEYS {
            let file = kind == "file";
            let terrain = Terrain::from_keys(EnvironmentKeys {
                terrain: Some(kind.into()),
                path: file.then(|| map.clone()),
                size: file.then_some(SizeKey::Extent([2.0, 2.0])),
                ..EnvironmentKeys::default()
            })
            .unwrap();
            let mut t = base.clone();
            t.insert(
                "environment".into(),
                toml::Value::try_from(&terrain).unwrap(),
            );
            variants.push(t);
        }
        for task in [
            "kind = \"heading\"\nheading = 0.0\n",
            "kind = \"external\"\nparams = { invalid = [0.0, 1e9] }\n",
        ] {
            let mut t = base.clone();
            t.insert("task".into(), toml::Value::Table(task.parse().unwrap()));
            variants.push(t);
        }
        let mut cases = 0;
        for v in &variants {
            Config::from_toml(&toml::to_string(v).unwrap(), "ok.toml").unwrap();
            let mut floats = Vec::new();
            float_keys(v, &[], &mut floats);
            for at in floats {
                let key = at.0.join(".");
                let negative_ok = NEGATIVE_ALLOWED.contains(&key.as_str());
                for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0] {
                    let mut t = v.clone();
                    set_float(&mut t, &at, x);
                    let text = toml::to_string(&t).unwrap();
                    let r = Config::from_toml(&text, "x.toml");
                    if x == -1.0 && negative_ok {
                        r.unwrap_or_else(|e| panic!("{key} = -1 is meaningful: {e}"));
                        continue;
                    }
                    let e = match r {
                        Ok(_) => panic!("{key} = {x} was accepted"),
                        Err(e) => e.to_string(),
                    };
                    assert!(
                        e.starts_with("x.toml: ") && e.contains(&format!("`{key}")),
                        "{key} = {x}: {e}"
                    );
                    cases += 1;
                }
            }
        }
        // The defaults alone have more than 40 float keys; every kind adds its own.
        assert!(cases > 4 * 40, "only {cases} cases");
    }

    #[test]
    fn config_load_says_which_file_and_why() {
        // Config::load says which file and why.
        let e = Config::load(Path::new("/dev/zero")).unwrap_err();
        let shown = format!("{e}: {}", std::error::Error::source(&e).unwrap());
        assert_eq!(
            shown,
            "cannot read config file /dev/zero: is a character device, not a regular file"
        );
    }

    #[test]
    fn distances_and_factors_are_bounded() {
        for (text, key, reason) in [
            (
                "[evaluation]\ntarget_distance = 1e308\n",
                "evaluation.target_distance",
                "at most 1000 m",
            ),
            (
                "[evaluation]\npenalty_below = 1001\n",
                "evaluation.penalty_below",
                "at most 1000 m",
            ),
            (
                "[evaluation]\npenalty_factor = 1e300\n",
                "evaluation.penalty_factor",
                "at most 1000",
            ),
            (
                "[evaluation]\nweak_factor = 1\n",
                "evaluation.weak_factor",
                "in (0, 1)",
            ),
            (
                "[evaluation]\nweak_factor = 0\n",
                "evaluation.weak_factor",
                "in (0, 1)",
            ),
            (
                "[physics]\ntimestep = 1e308\n",
                "physics.timestep",
                "too coarse (max 0.05)",
            ),
        ] {
            let e = Config::from_toml(text, "x.toml").unwrap_err().to_string();
            assert!(e.contains(key) && e.contains(reason), "{text}: {e}");
        }
        let ok = "[evaluation]\ntarget_distance = 1000\npenalty_below = 1000\npenalty_factor = 1000\nweak_factor = 0.999\n";
        Config::from_toml(ok, "ok.toml").unwrap();
    }

    /// `[environment]`: a value of the wrong type names its key and line, a key of
    /// another terrain kind is a BadValue naming it, and a bound between two keys blames
    /// the one that was set.
    #[test]
    fn environment_errors_name_the_key() {
        for (env, expected) in [
            (
                "terrain = \"slope\"\nangle = \"abc\"\n",
                "x.toml: line 3, column 9 (`environment.angle`): invalid type: string \"abc\", expected f64",
            ),
            (
                "terrain = \"flat\"\nangle = 5\n",
                "x.toml: `environment.angle` applies to terrain = \"slope\", not \"flat\"",
            ),
            (
                "terrain = \"rugged\"\ndirection = 5\n",
                "x.toml: `environment.direction` applies to terrain = \"slope\" or \"steps\", not \"rugged\"",
            ),
            (
                "terrain = \"rugged\"\nsize = 1e-9\n",
                "x.toml: `environment.size` = 1e-9 m is smaller than the wavelength (0.3 m, the default): the field must span at least one wavelength",
            ),
            (
                "terrain = \"rugged\"\nwavelength = 10\n",
                "x.toml: `environment.wavelength` = 10 m is larger than the field (size = 4 m, the default): the field must span at least one wavelength",
            ),
            (
                "terrain = \"rugged\"\nwavelength = 0.06\n",
                "x.toml: `environment.wavelength` = 0.06 m is less than twice the grid resolution (0.05 m, the default): a wave needs at least two grid cells",
            ),
            (
                "terrain = \"rugged\"\nsize = [1, 2]\n",
                "x.toml: `environment.size` is one number for terrain = \"rugged\" (the side of the square field, m), got [1, 2]",
            ),
            (
                "angle = 5\n",
                "x.toml: `environment.terrain` is missing: the section needs terrain = one of \"flat\", \"slope\", \"rugged\", \"steps\", \"file\"",
            ),
            (
                "terrain = \"hills\"\n",
                "x.toml: `environment.terrain` must be one of \"flat\", \"slope\", \"rugged\", \"steps\", \"file\", got \"hills\"",
            ),
            (
                "terrain = \"steps\"\ncount = -1\n",
                "x.toml: line 3, column 9 (`environment.count`): invalid value: integer `-1`, expected usize",
            ),
        ] {
            let text = format!("[environment]\n{env}");
            let e = Config::from_toml(&text, "x.toml").unwrap_err().to_string();
            assert_eq!(e, expected, "{text}");
        }
        // Every value type error names its key, whatever the kind and the key.
        for (kind, keys) in modevo_model::terrain::TERRAIN_KEYS {
            for key in keys.iter() {
                let text = format!("[environment]\nterrain = \"{kind}\"\n{key} = {{ a = 1 }}\n");
                let e = Config::from_toml(&text, "x.toml").unwrap_err().to_string();
                assert!(e.contains(&format!("(`environment.{key}`)")), "{text}: {e}");
            }
        }
        // Written configs read back as they were, every kind.
        for kind in ["slope", "rugged", "steps"] {
            let c =
                Config::from_toml(&format!("[environment]\nterrain = \"{kind}\"\n"), "k").unwrap();
            assert_eq!(Config::from_toml(&c.to_toml(), "back").unwrap(), c);
        }
    }

    #[test]
    fn threads_are_bounded_by_a_multiple_of_the_cores() {
        let max = max_threads();
        assert!(max >= 64);
        assert!(check_threads(0).is_ok() && check_threads(max).is_ok());
        let e = check_threads(max + 1).unwrap_err();
        assert!(e.contains(&format!("at most {max}")), "{e}");
    }

    #[test]
    fn toml_errors_are_one_line_naming_the_key() {
        let long = format!("[genome]\nnodes = [{}]\n", vec!["-1"; 2000].join(", "));
        let e = Config::from_toml(&long, "x.toml").unwrap_err().to_string();
        assert!(!e.contains('\n'), "{e}");
        assert!(e.len() < 300, "{e}");
        assert!(e.contains("line 2") && e.contains("`genome.nodes`"), "{e}");
        let e = Config::from_toml("[evaluation]\nduration = 1\nduration = 2\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("duplicate key"), "{e}");
    }

    #[test]
    fn errors_name_the_key() {
        let e = Config::from_toml("[experiment]\npopulaton = 8\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("x.toml") && e.contains("populaton"), "{e}");
        let e = Config::from_toml("[experiment]\ncrossover_rate = 1.5\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("experiment.crossover_rate") && e.contains("1.5"),
            "{e}"
        );
        let e = Config::from_toml("[experiment]\npopulation = -4\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("population"), "{e}");
        let e = Config::from_toml("[physics]\ntimestep = 0\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("physics.timestep"), "{e}");
    }
}
