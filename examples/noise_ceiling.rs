//! How well can two engines agree on a ranking when each engine does not agree with
//! itself? Evaluates robots under K perturbed replicates (`evaluation.replicates`, seeded
//! joint-speed nudges of ±`replicate_joint_speed`) in MuJoCo and in Rapier and compares
//! three agreements of each measure (dis, worst failure progress, rem's resilient half):
//!
//! * within an engine: MuJoCo's replicate k against MuJoCo's replicate l (k ≠ l), the
//!   same for Rapier — the test–retest agreement of one engine with itself;
//! * across engines, one evaluation each: MuJoCo's replicate k against Rapier's replicate
//!   k — what `modevo crossval` measures (k = 0 is its nominal run);
//! * across engines, denoised: the median over the K replicates in each engine.
//!
//! Two measurements that each agree with a repeat of themselves only to ρ_M and ρ_R
//! cannot be expected to agree with each other beyond about √(ρ_M ρ_R) (Spearman's
//! attenuation). If the across-engine ρ sits at that ceiling, the engines differ by no
//! more than each differs from itself; if the denoised ρ rises above it, the residual
//! disagreement was noise (docs/notes/crossval.md, "What limits the damaged runs' agreement").
//!
//! cargo run --release --example noise_ceiling -- ROBOTS.json CONFIG.toml [K] [SEED]
//!     ROBOTS.json: a JSON list of {"genome": …}; K replicates (default 8, the nominal one
//!     included) drawn from replicate_seed SEED (default 1000: not the seed evolution
//!     selected on). Per-robot values go to stdout as JSON after the table.

mod common;

use modevo::crossval::{median, spearman};
use modevo::eval::{evaluate, Evaluation};
use modevo::sim::mujoco::MujocoBackend;
use modevo::sim::rapier::RapierBackend;

/// Per robot, per replicate: (dis, worst failure progress, rem).
type Table = Vec<Vec<[f64; 3]>>;

fn table(evals: &[Evaluation]) -> Table {
    evals
        .iter()
        .map(|e| {
            e.replicates
                .iter()
                // An unstable replicate (blow-up, fall) has no measurement.
                .map(|r| match r.stable {
                    true => [r.dis, r.worst_progress, r.rem],
                    false => [f64::NAN; 3],
                })
                .collect()
        })
        .collect()
}

/// Column `m` of replicate `k` over robots.
fn column(t: &Table, k: usize, m: usize) -> Vec<f64> {
    t.iter().map(|reps| reps[k][m]).collect()
}

/// Median over replicates of measure `m`, per robot.
fn denoised(t: &Table, m: usize) -> Vec<f64> {
    t.iter()
        .map(|reps| median(&reps.iter().map(|r| r[m]).collect::<Vec<_>>()).unwrap_or(f64::NAN))
        .collect()
}

/// Share of `a`'s lower half (below its median) that is also in `b`'s lower half.
fn lower_half_kept(a: &[f64], b: &[f64]) -> f64 {
    let (Some(ma), Some(mb)) = (median(a), median(b)) else {
        return f64::NAN;
    };
    let half: Vec<usize> = (0..a.len()).filter(|&i| a[i] < ma).collect();
    half.iter().filter(|&&i| b[i] < mb).count() as f64 / half.len().max(1) as f64
}

/// Agreement of measure `m` between two columns: Spearman ρ, or the resilient half kept
/// for rem (lower is better), as `modevo crossval` reports them.
fn agreement(m: usize, a: &[f64], b: &[f64]) -> f64 {
    if m == 2 {
        lower_half_kept(a, b)
    } else {
        spearman(a, b).unwrap_or(f64::NAN)
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(robots_path), Some(config_path)) = (args.first(), args.get(1)) else {
        eprintln!("usage: noise_ceiling ROBOTS.json CONFIG.toml [K] [SEED]");
        std::process::exit(2);
    };
    let k: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(8);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1000);
    let config = common::config(Some(config_path));
    let robots = common::robots(robots_path, &config, usize::MAX, false);
    let mut p = config.protocol();
    p.eval.replicates = k;
    p.eval.replicate_seed = seed;
    let mj = table(&evaluate(&MujocoBackend, &robots, &p));
    let ra = table(&evaluate(&RapierBackend::default(), &robots, &p));
    // Unstable robots (a blow-up or a fall in either engine, any replicate) are left out,
    // as crossval leaves them out.
    let ok: Vec<usize> = (0..robots.len())
        .filter(|&i| {
            mj[i].len() == k
                && ra[i].len() == k
                && mj[i]
                    .iter()
                    .chain(&ra[i])
                    .all(|r| r.iter().all(|x| x.is_finite()))
        })
        .collect();
    let pick = |t: &Table| -> Table { ok.iter().map(|&i| t[i].clone()).collect() };
    let (mj, ra) = (pick(&mj), pick(&ra));
    println!(
        "{} robots ({} left out), {k} replicates (seed {seed}), config {config_path}",
        ok.len(),
        robots.len() - ok.len()
    );
    println!("| measure | within MuJoCo (replicate k vs l) | within Rapier | ceiling √(ρ_M ρ_R) | MuJoCo vs Rapier, one evaluation each (mean over k; nominal) | MuJoCo vs Rapier, medians of {k} |");
    println!("|---|---|---|---|---|---|");
    for (m, name) in [
        "ρ(dis)",
        "ρ(worst failure progress)",
        "resilient half kept (rem)",
    ]
    .iter()
    .enumerate()
    {
        let within = |t: &Table| {
            let mut v = vec![];
            for a in 0..k {
                for b in 0..k {
                    if a != b {
                        v.push(agreement(m, &column(t, a, m), &column(t, b, m)));
                    }
                }
            }
            mean(&v)
        };
        let (wm, wr) = (within(&mj), within(&ra));
        let across: Vec<f64> = (0..k)
            .map(|j| agreement(m, &column(&mj, j, m), &column(&ra, j, m)))
            .collect();
        let medians = agreement(m, &denoised(&mj, m), &denoised(&ra, m));
        println!(
            "| {name} | {wm:.2} | {wr:.2} | {:.2} | {:.2}; {:.2} | {medians:.2} |",
            (wm * wr).sqrt(),
            mean(&across),
            across[0],
        );
    }
    let robots_json: Vec<serde_json::Value> = ok
        .iter()
        .enumerate()
        .map(|(j, &i)| serde_json::json!({"index": i, "mujoco": mj[j], "rapier": ra[j]}))
        .collect();
    println!("{}", serde_json::Value::Array(robots_json));
}
