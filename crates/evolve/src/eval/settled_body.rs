//! Many controllers run on one body (behaviour repertoires, and the trials of recovery
//! after damage; docs/recovery.md). The drop and the passive settle do not depend on the
//! controller, so a [`SettledBody`] settles the body once and every run forks its
//! snapshot — the same runs, bit for bit, as the intact and damaged runs of
//! [`super::evaluate_with`].

use super::runner::{self, settle, RunKind, Settled};
use super::{Protocol, Robot};
use modevo_model::genome::Genome;
use modevo_model::phenotype::Phenotype;
use modevo_sim::Backend;

/// What one run of a [`SettledBody`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct RunResult {
    /// Centre of mass (x, y) after the settle: where every run starts.
    pub start: [f64; 2],
    /// Centre of mass (x, y) at the end of the run.
    pub end: [f64; 2],
    /// Length of the centre of mass's path in the floor plane, sampled at the control rate
    /// (m).
    pub path_length: f64,
    /// False when the run blew up (then `end` is NaN).
    pub stable: bool,
}

impl RunResult {
    /// Displacement (x, y) from the start.
    pub fn displacement(&self) -> [f64; 2] {
        [self.end[0] - self.start[0], self.end[1] - self.start[1]]
    }

    /// Progress (m) along the unit direction `d`; negative = the wrong way.
    pub fn progress(&self, d: [f64; 2]) -> f64 {
        let v = self.displacement();
        v[0] * d[0] + v[1] * d[1]
    }
}

/// A body dropped and settled once, ready for the runs of many controllers.
pub struct SettledBody<'a, B: Backend> {
    backend: &'a B,
    body: Phenotype,
    settled: Settled<B::World>,
    protocol: Protocol,
}

impl<'a, B: Backend> SettledBody<'a, B> {
    /// Drops and settles `body` under the protocol's physics.
    pub fn new(backend: &'a B, body: &Phenotype, protocol: &Protocol) -> Result<Self, String> {
        Ok(SettledBody {
            backend,
            settled: settle(backend, body, protocol)?,
            body: body.clone(),
            protocol: protocol.clone(),
        })
    }

    /// The settled body.
    pub fn body(&self) -> &Phenotype {
        &self.body
    }

    /// Centre of mass (x, y) after the settle.
    pub fn start(&self) -> [f64; 2] {
        [self.settled.start[0], self.settled.start[1]]
    }

    /// Runs the controllers of `genome` (whose body must be this bench's) from the settled
    /// pose for the protocol's duration, intact or under one damage. Safe to call from many
    /// threads at once.
    pub fn run(&self, genome: &Genome, kind: &RunKind) -> RunResult {
        let robot = Robot {
            genome: genome.clone(),
            body: self.body.clone(),
        };
        let o = runner::run(
            self.backend,
            &self.settled,
            &robot,
            &self.protocol,
            kind,
            &[],
            true,
        );
        let path_length = o.trajectory.as_ref().map_or(f64::NAN, |t| {
            t.windows(2)
                .map(|w| (w[1][1] - w[0][1]).hypot(w[1][2] - w[0][2]))
                .sum()
        });
        RunResult {
            start: self.start(),
            end: [o.final_com[0], o.final_com[1]],
            path_length,
            stable: o.stable,
        }
    }
}
