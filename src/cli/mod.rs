//! Command-line interface: argument parsing (clap) and one function per subcommand.
//!
//! Exit codes: 0 success, 1 bad input or failure (one-paragraph message on stderr),
//! 2 the command ran but found a problem it reports (e.g. `sim` saw an instability).

mod bench;
#[cfg(feature = "rapier")]
mod crossval;
mod damage;
mod flags;
mod recovery;
#[cfg(test)]
mod reference;
mod render;
mod report;
mod robot;
mod run;
mod sim;
mod status;
mod study;
mod view;

use clap::{Parser, Subcommand};
use modevo::base::error_message;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "modevo",
    version,
    about = "Co-evolve modular robots that keep walking when a motor fails"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Load any MJCF file, step it, print steps/s and instability warnings.
    Sim(sim::SimArgs),
    /// Measure modevo's stepping loop against mujoco-testspeed on the same model.
    Bench(bench::BenchArgs),
    /// Write random genomes (JSON) and their robots (MJCF).
    Random(robot::RandomArgs),
    /// Export a genome as robot.xml (MJCF) + controller.json for other tools.
    Export(robot::ExportArgs),
    /// Evaluate one genome: intact run and every single-joint failure.
    Eval(robot::EvalArgs),
    /// Resilience profile of one robot under every kind of damage.
    Damage(damage::DamageArgs),
    /// Re-evaluate a final front in MuJoCo and Rapier and compare the engines.
    #[cfg(feature = "rapier")]
    Crossval(crossval::CrossvalArgs),
    /// Run an experiment (one or many evolutionary runs).
    Run(run::RunArgs),
    /// Continue interrupted runs from their last checkpoint.
    Resume(run::ResumeArgs),
    /// Figures (Fig. 3, Fig. 4, hypervolume) and tables over run or experiment folders.
    Report(report::ReportArgs),
    /// Re-evaluate one genome and write its centre-of-mass paths (CSV and top-view plot).
    Replay(report::ReplayArgs),
    /// Behaviour repertoire of one robot: MAP-Elites over its controllers, body fixed.
    Repertoire(recovery::RepertoireArgs),
    /// Recover from a joint failure by Intelligent Trial and Error over a repertoire.
    Recover(recovery::RecoverArgs),
    /// Draw a genome's robot or an MJCF model headless: a PNG, or frames and an MP4.
    Render(render::RenderArgs),
    /// Show where each run of an experiment folder stands (e.g. a Slurm job array's runs).
    Status(status::StatusArgs),
    /// Run a study: named conditions (config overlays) × seeded runs, resumable.
    Study(study::StudyArgs),
    /// One robot's runs (intact and each failure) played back in 3D in an HTML page.
    View(view::ViewArgs),
    /// Compare a study's conditions: figures, statistics, held-out resilience, morphology.
    Compare(study::CompareArgs),
}

/// Outcome of a subcommand that ran to the end.
pub(crate) enum Outcome {
    Ok,
    /// Ran, but what it found is a problem (exit code 2).
    Problem,
}

/// Entry point of the binary.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // clap formats help/version/usage errors itself and picks the stream.
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match dispatch(cli.command) {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::Problem) => ExitCode::from(2),
        Err(e) => {
            if is_broken_pipe(&e) {
                return ExitCode::SUCCESS;
            }
            eprintln!("error: {}", error_message(&e));
            ExitCode::from(1)
        }
    }
}

/// Runs one subcommand.
fn dispatch(command: Command) -> anyhow::Result<Outcome> {
    match command {
        Command::Sim(a) => sim::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Random(a) => robot::random(a),
        Command::Export(a) => robot::export(a),
        Command::Eval(a) => robot::eval(a),
        Command::Damage(a) => damage::run(a),
        #[cfg(feature = "rapier")]
        Command::Crossval(a) => crossval::run(a),
        Command::Run(a) => run::run(a),
        Command::Resume(a) => run::resume(a),
        Command::Report(a) => report::report(a),
        Command::Replay(a) => report::replay_cmd(a),
        Command::Render(a) => render::run(a),
        Command::Repertoire(a) => recovery::repertoire(a),
        Command::Recover(a) => recovery::recover(a),
        Command::Status(a) => status::run(a),
        Command::Study(a) => study::run(a),
        Command::Compare(a) => study::compare(a),
        Command::View(a) => view::run(a),
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("{path}: {source}")]
    struct FileError {
        path: String,
        #[source]
        source: std::io::Error,
    }

    #[test]
    fn an_os_error_is_said_once() {
        let io = std::io::Error::from_raw_os_error(28);
        let os = io.to_string();
        let e = anyhow::Error::new(FileError {
            path: "run/generations.csv".into(),
            source: io,
        })
        .context("cannot record generation 3");
        let m = error_message(&e);
        assert_eq!(m.matches(&os).count(), 1, "{m}");
        assert!(
            m.starts_with("cannot record generation 3: run/generations.csv: "),
            "{m}"
        );
        // `{:#}` repeats it.
        assert_eq!(format!("{e:#}").matches(&os).count(), 2);
    }

    #[test]
    fn long_echoes_are_cut_and_short_ones_kept() {
        let value = "x".repeat(3_000_000);
        let e = anyhow::anyhow!("g.json: invalid type: string \"{value}\", expected f64 at line 1");
        let m = error_message(&e);
        assert!(m.len() < 400, "{} characters", m.len());
        assert!(m.starts_with("g.json: invalid type: string \"xxx"), "{m}");
        assert!(
            m.contains("characters cut") && m.ends_with("expected f64 at line 1"),
            "{m}"
        );
        let long_path = format!("/tmp/{}/a.toml", "d".repeat(500));
        let m = error_message(&anyhow::anyhow!("{long_path}: missing field `seed`"));
        assert!(m.len() < 300 && m.ends_with("missing field `seed`"), "{m}");
        let short = "c.toml: `evaluation.duration` = 1e5 s is above the limit";
        assert_eq!(error_message(&anyhow::anyhow!("{short}")), short);
    }
}
