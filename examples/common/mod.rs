//! What the study examples share: reading their inputs, with a clear message and exit 1
//! instead of a panic when an input is bad (as the `modevo` CLI does).

use std::fmt::Display;
use std::path::Path;

use modevo::config::Config;
use modevo::eval::Robot;
use modevo::genome::Genome;

/// The value, or the error printed to stderr and exit 1.
pub fn or_exit<T, E: Display>(result: Result<T, E>) -> T {
    result.unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(1)
    })
}

/// The config at `path`, or the paper's when there is none.
pub fn config(path: Option<&String>) -> Config {
    path.map(|p| or_exit(Config::load(Path::new(p))))
        .unwrap_or_default()
}

/// The robots of a genome file (`Genome::load_list`: a front, a population, a list of
/// `{genome, …}` or one genome), developed under `config`; the first `max` of them,
/// genomes that repeat an earlier one left out when `distinct`.
pub fn robots(path: &str, config: &Config, max: usize, distinct: bool) -> Vec<Robot> {
    let mut genomes = or_exit(Genome::load_list(path));
    if distinct {
        let mut kept: Vec<Genome> = Vec::new();
        for g in genomes {
            if !kept.contains(&g) {
                kept.push(g);
            }
        }
        genomes = kept;
    }
    genomes
        .iter()
        .take(max)
        .map(|g| Robot::develop(g, &config.develop()))
        .collect()
}
