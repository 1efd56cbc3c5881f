//! How early each robot's worst failure comes in the racing order
//! (`eval::race::failure_order`: most mass beyond the idle motor first) against the
//! configured order (joint 0, 1, ...): the earlier it comes, the sooner racing can stop a
//! hopeless offspring. Reads a run folder's checkpoint (or final population).
//!
//! `cargo run --release --example failure_order -- RUN_DIR`

use modevo::config::Config;
use modevo::eval::race::failure_order;
use modevo::eval::Robot;
use modevo::experiment::Individual;
use std::path::PathBuf;

fn main() {
    let dir = PathBuf::from(
        std::env::args()
            .nth(1)
            .expect("usage: failure_order RUN_DIR"),
    );
    let config = Config::load(&dir.join("config.toml")).expect("config.toml");
    let text = std::fs::read_to_string(dir.join("checkpoint.json")).expect("checkpoint.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("checkpoint JSON");
    let pop: Vec<Individual> = serde_json::from_value(v["population"].clone()).expect("population");
    let set = config.evaluation.failure_set();
    let (mut by_mass, mut by_index, mut n, mut first_mass, mut first_index) = (0.0, 0.0, 0, 0, 0);
    let mut seen = std::collections::HashSet::new();
    for ind in &pop {
        let e = &ind.evaluation;
        if !e.stable || e.failures.len() < 2 || !seen.insert(format!("{}{}", e.dis, e.rem)) {
            continue;
        }
        let robot = Robot::develop(&ind.genome, &config.develop());
        let failures = set.failures(robot.body.joints.len());
        let worst = (0..e.failures.len())
            .max_by(|&a, &b| e.failures[a].rem.total_cmp(&e.failures[b].rem))
            .unwrap();
        let order = failure_order(&robot, &failures);
        let pos = order.iter().position(|&k| k == worst).unwrap();
        let m = (e.failures.len() - 1) as f64;
        by_mass += pos as f64 / m;
        by_index += worst as f64 / m;
        first_mass += usize::from(pos == 0);
        first_index += usize::from(worst == 0);
        n += 1;
    }
    let n_f = n as f64;
    println!("{n} distinct robots with ≥ 2 failures");
    println!(
        "worst failure's position (0 = first, 1 = last), mean: mass order {:.3}, joint order {:.3}",
        by_mass / n_f,
        by_index / n_f
    );
    println!(
        "worst failure first: mass order {first_mass} of {n}, joint order {first_index} of {n}"
    );
}
