//! Hand-made run folders for the tests of what reads them (`modevo report`, the pages):
//! the files a runner writes, with objectives chosen by the test.

use modevo::config::Config;
use modevo::eval::{Evaluation, FailureMode, FailureOutcome};
use modevo::experiment::{Individual, RunInfo};
use modevo::genome::Genome;
use std::path::Path;

/// A front robot as a run stores it: intact distance `dis` along +x, and two failures —
/// joint 0's progress `worst` (the worst, so rem = 1 − worst) and joint 1's `dis`.
pub fn front_robot(genome: Genome, dis: f64, worst: f64) -> Individual {
    let failure = |joint: usize, progress: f64| FailureOutcome {
        joint,
        mode: FailureMode::Passive,
        joints: vec![joint],
        final_xy: [progress, 0.0],
        rem: 1.0 - progress,
        progress,
    };
    Individual {
        genome,
        evaluation: Evaluation {
            dis,
            rem: 1.0 - worst,
            start: [0.0, 0.0],
            intact_final: [dis, 0.0],
            direction: [1.0, 0.0],
            target: [1.0, 0.0],
            failures: vec![failure(0, worst), failure(1, dis)],
            stable: true,
            note: None,
            wall_time_s: 0.0,
            complete: true,
            replicates: vec![],
        },
    }
}

/// A `fronts.jsonl` line as the runner writes it: front member `k` of generation `g`.
pub fn front_line(g: usize, k: usize, ind: &Individual) -> String {
    format!(
        "{{\"generation\":{g},\"index\":{k},\"dis\":{},\"rem\":{},\"worst_progress\":{},\
         \"stable\":true,\"failures\":[],\"genome\":{}}}\n",
        ind.evaluation.dis,
        ind.evaluation.rem,
        ind.worst_progress(),
        serde_json::to_string(&ind.genome).unwrap()
    )
}

/// Creates `dir` with the `run.json` of run `index` of `experiment` and its `config.toml`.
pub fn start_run(dir: &Path, experiment: &str, index: usize, seed: u64, config: &Config) {
    std::fs::create_dir_all(dir).unwrap();
    let info = RunInfo {
        experiment: experiment.into(),
        run_index: index,
        seed,
        modevo_version: "test".into(),
        mujoco_version: "2.2.2".into(),
        started: "2024-01-01T00:00:00Z".into(),
        record: None,
        amendments: Vec::new(),
    };
    std::fs::write(dir.join("run.json"), serde_json::to_string(&info).unwrap()).unwrap();
    std::fs::write(dir.join("config.toml"), config.to_toml()).unwrap();
}

/// Writes `costs.jsonl` with the same costs (4 robots, 40 runs simulated, 10 skipped) for
/// each of `generations`.
pub fn write_costs(dir: &Path, generations: impl IntoIterator<Item = usize>) {
    let costs: String = generations
        .into_iter()
        .map(|g| {
            format!(
                "{{\"generation\":{g},\"robots\":4,\"runs_simulated\":40,\"runs_skipped\":10,\
                 \"reused_phenotype\":0,\"cut_after\":[],\"duplicates_replaced\":0}}\n"
            )
        })
        .collect();
    std::fs::write(dir.join("costs.jsonl"), costs).unwrap();
}
