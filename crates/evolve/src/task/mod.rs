//! Tasks: what a run optimises and which runs it needs simulated for it.
//!
//! A [`Task`] names the damaged runs a robot is evaluated under (besides its intact run)
//! and turns what those runs measured — where the centre of mass started, where the intact
//! run and each damaged run ended — into the two objectives NSGA-II optimises. Evaluation
//! (`crate::eval`) simulates the runs a task asks for; the experiment optimises what the
//! task returns, in the senses it declares. The paper's (dis, rem) is one implementation,
//! [`Paper`]; [`DamageBlind`] is the paper's missing control (no damage during
//! evolution), [`Heading`] walks toward a configured direction. Tasks defined elsewhere
//! (a user's crate, the Python package) are [`register`]ed under a name and selected by
//! that name in `[task] kind`, like the built-ins (docs/architecture.md, "Tasks").
//!
//! This module knows nothing of simulation: it sits below `eval` in the layering, as the
//! vocabulary evaluation and experiment share.

pub mod builtin;
pub mod objectives;

use crate::eval::{Failure, FailureMode, FailureSet};
pub use builtin::{DamageBlind, External, Heading, Paper};
pub use objectives::{FailureOutcome, ObjectiveParams, Objectives};

use modevo_moo::Sense;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::sync::{Arc, Mutex, OnceLock};

/// The second objective of an invalid robot (one whose simulation blew up, or that the
/// toppling guard caught) under the paper's task: worse than any stable robot's rem.
pub const UNSTABLE_REM: f64 = 1e9;

/// What a robot's runs measured, as a task sees them: centre-of-mass positions (x, y).
#[derive(Clone, Debug, PartialEq)]
pub struct Measured<'a> {
    /// After the drop and the passive settle: i of the paper's Eq. 1.
    pub start: [f64; 2],
    /// At the end of the intact run: f (the start itself for a robot without joints).
    pub intact: [f64; 2],
    /// The damaged runs done, in the order [`Task::failures`] gave them, with where each
    /// ended. During racing some may still be missing (see `pending`).
    pub failures: Vec<(&'a Failure, [f64; 2])>,
    /// Damaged runs not done yet (0 for a complete evaluation).
    pub pending: usize,
}

impl Measured<'_> {
    /// Where the damaged runs ended, in order.
    pub fn ends(&self) -> Vec<[f64; 2]> {
        self.failures.iter().map(|(_, e)| *e).collect()
    }
}

/// What a run optimises, and which damaged runs it needs for that.
///
/// Implementations must be pure: the same measurements give the same objectives, bit for
/// bit, whatever the thread or the order of calls (run folders are reproducible and
/// resume is exact because of it).
pub trait Task: Send + Sync {
    /// The name `[task] kind` selects it by, and run folders record.
    fn name(&self) -> &str;

    /// The task's parameters in one line, for `PartialEq` of protocols and for `modevo
    /// status` (empty when it has none).
    fn describe(&self) -> String {
        String::new()
    }

    /// Names of the two objectives (in reports and the docs of a run): the paper's
    /// `["dis", "rem"]` by default. Run folders store them in the `dis` and `rem` fields
    /// and columns whatever their names.
    fn objective_names(&self) -> [&str; 2] {
        ["dis", "rem"]
    }

    /// Whether each objective is maximised or minimised: the paper's (maximise dis,
    /// minimise rem) by default.
    fn senses(&self) -> [Sense; 2] {
        [Sense::Maximize, Sense::Minimize]
    }

    /// The reference point of the hypervolume in `generations.csv`: the paper's (dis 0,
    /// rem 1.5 m — a robot that does not move, penalised) by default.
    fn reference(&self) -> [f64; 2] {
        [0.0, 1.5]
    }

    /// The objectives of an invalid robot: dominated by every valid robot's. The paper's
    /// (0, 1e9) by default.
    fn invalid(&self) -> [f64; 2] {
        [0.0, UNSTABLE_REM]
    }

    /// The damaged runs a robot with `joints` joints (≥ 1) is evaluated under, given the
    /// failures configured in `[evaluation]` (`failure_modes`, `failure_joints`,
    /// `pairs`): by default exactly those.
    fn failures(&self, joints: usize, configured: &FailureSet) -> Vec<Failure> {
        configured.failures(joints)
    }

    /// The task a run's robots are measured under damage with afterwards (`modevo damage`,
    /// `modevo crossval`, `report --damage`), when it is not this one: a task that runs no
    /// damage names one that does. None: this task.
    fn damage_measure(&self) -> Option<TaskRef> {
        None
    }

    /// The objectives of a robot whose runs are all done (`m.pending == 0`), with the
    /// direction, the target and one [`FailureOutcome`] per damaged run in `m`'s order.
    fn score(&self, m: &Measured, p: &ObjectiveParams) -> Objectives;

    /// For racing (docs/decisions.md, "Racing"): the best point this robot can still
    /// reach given the runs done so far — a value no better than the final one in each
    /// objective's sense (for the paper: the exact dis and a lower bound of rem). `None`:
    /// the task cannot bound its objectives from partial runs, and its runs are never cut
    /// (racing is then off for it: every offspring runs to the end; identical robots
    /// still share one evaluation).
    fn bound(&self, m: &Measured, p: &ObjectiveParams) -> Option<[f64; 2]> {
        let _ = (m, p);
        None
    }
}

/// A shared task, as a protocol holds it: compared by name and parameters.
#[derive(Clone)]
pub struct TaskRef(pub Arc<dyn Task>);

impl TaskRef {
    pub fn new(task: impl Task + 'static) -> TaskRef {
        TaskRef(Arc::new(task))
    }

    /// Whether the task can bound its objectives for racing ([`Task::bound`]).
    pub fn races(&self) -> bool {
        let f = Failure {
            mode: FailureMode::Passive,
            joints: vec![0],
        };
        let m = Measured {
            start: [0.0; 2],
            intact: [0.0; 2],
            failures: vec![(&f, [0.0; 2])],
            pending: 1,
        };
        self.bound(&m, &ObjectiveParams::default()).is_some()
    }
}

impl std::ops::Deref for TaskRef {
    type Target = dyn Task;

    fn deref(&self) -> &(dyn Task + 'static) {
        &*self.0
    }
}

impl Default for TaskRef {
    fn default() -> Self {
        TaskRef::new(Paper)
    }
}

impl fmt::Debug for TaskRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Task({}", self.name())?;
        let d = self.describe();
        if !d.is_empty() {
            write!(f, ", {d}")?;
        }
        write!(f, ")")
    }
}

impl PartialEq for TaskRef {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
            || (self.name() == other.name() && self.describe() == other.describe())
    }
}

/// The `[task]` config section.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    /// `paper` (the default), `damage_blind`, `heading`, `external` (objectives from the
    /// program driving the run), or the name of a registered task.
    pub kind: String,
    /// `heading` only: the direction to walk, in degrees counter-clockwise from +x.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading: Option<f64>,
    /// Parameters of a registered task, handed to its factory as they are.
    #[serde(skip_serializing_if = "toml::Table::is_empty")]
    pub params: toml::Table,
}

impl Default for TaskConfig {
    fn default() -> Self {
        TaskConfig {
            kind: "paper".into(),
            heading: None,
            params: toml::Table::new(),
        }
    }
}

/// Builds a task from its `[task]` section (registered tasks: the section's `params`).
pub type Factory = fn(&TaskConfig) -> Result<TaskRef, String>;

/// The built-in task names.
pub const BUILT_IN: [&str; 4] = ["paper", "damage_blind", "heading", "external"];

fn registry() -> &'static Mutex<BTreeMap<String, Factory>> {
    static R: OnceLock<Mutex<BTreeMap<String, Factory>>> = OnceLock::new();
    R.get_or_init(Default::default)
}

/// Makes a task defined outside modevo selectable as `[task] kind = "<name>"`; call it
/// before loading a config that names it (examples/custom_task.rs). A later registration
/// of the same name replaces the earlier one; built-in names cannot be taken.
pub fn register(name: &str, factory: Factory) -> Result<(), String> {
    if BUILT_IN.contains(&name) {
        return Err(format!("\"{name}\" is a built-in task"));
    }
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(format!(
            "task name \"{name}\" must be letters, digits and underscores"
        ));
    }
    registry()
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(name.to_owned(), factory);
    Ok(())
}

impl TaskConfig {
    pub fn is_paper(&self) -> bool {
        *self == TaskConfig::default()
    }

    /// The task this section selects; the error is the reason, naming the key (`task.kind`,
    /// `task.heading`, …) it is about.
    pub fn build(&self) -> Result<TaskRef, (String, String)> {
        let only = |key: &str, what: bool| -> Result<(), (String, String)> {
            if what {
                Err((
                    format!("task.{key}"),
                    format!("does not apply to kind = \"{}\"", self.kind),
                ))
            } else {
                Ok(())
            }
        };
        match self.kind.as_str() {
            "paper" | "damage_blind" => {
                only("heading", self.heading.is_some())?;
                only("params", !self.params.is_empty())?;
                Ok(if self.kind == "paper" {
                    TaskRef::new(Paper)
                } else {
                    TaskRef::new(DamageBlind)
                })
            }
            "heading" => {
                only("params", !self.params.is_empty())?;
                let deg = self.heading.ok_or_else(|| {
                    (
                        "task.heading".to_owned(),
                        "is required for kind = \"heading\" (degrees from +x, counter-clockwise)"
                            .to_owned(),
                    )
                })?;
                if !(deg.is_finite() && deg.abs() <= 360.0) {
                    return Err((
                        "task.heading".into(),
                        format!("must be a number of degrees in [-360, 360], got {deg}"),
                    ));
                }
                Ok(TaskRef::new(Heading::degrees(deg)))
            }
            "external" => {
                only("heading", self.heading.is_some())?;
                External::from_config(self).map(TaskRef::new)
            }
            name => {
                only("heading", self.heading.is_some())?;
                let factory = registry()
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .get(name)
                    .copied();
                let Some(factory) = factory else {
                    return Err((
                        "task.kind".into(),
                        format!(
                            "unknown task \"{name}\" (built in: {}; a task defined in code must be registered with modevo::task::register before the config is read — the modevo CLI knows only the built-in ones)",
                            BUILT_IN.join(", ")
                        ),
                    ));
                };
                let task = factory(self).map_err(|r| ("task.params".to_owned(), r))?;
                if task.name() != name {
                    return Err((
                        "task.kind".into(),
                        format!(
                            "the task registered as \"{name}\" calls itself \"{}\"",
                            task.name()
                        ),
                    ));
                }
                Ok(task)
            }
        }
    }
}

/// A task whose `[task]` section could not be resolved (a config built in code without
/// validation): every robot scores as invalid ([`Task::invalid`]); `describe` says why.
/// Never selected by a validated config.
pub struct Unresolved {
    pub kind: String,
    pub why: String,
}

impl Task for Unresolved {
    fn name(&self) -> &str {
        &self.kind
    }

    fn describe(&self) -> String {
        format!("unresolved: {}", self.why)
    }

    fn score(&self, _: &Measured, _: &ObjectiveParams) -> Objectives {
        let [dis, rem] = self.invalid();
        Objectives {
            dis,
            rem,
            direction: [1.0, 0.0],
            target: [0.0; 2],
            failures: vec![],
        }
    }
}
