//! Luck checks of a report's front robots (docs/report.md, "Luck checks"): is a robot's
//! distance a property of its gait, or of the one evaluation that selected it? Each robot
//! checked is run intact again in MuJoCo under [`REPLICATES`] − 1 held-out joint-speed
//! perturbations (the robust evaluation's perturbation, drawn from [`HELD_OUT_SEED`], a
//! seed no shipped config evolves with) and once in Rapier; a robot is flagged when the
//! spread of its distances, the engines' ratio or their headings say that its score
//! would not survive either test.

use super::{summary, FrontRobot, RunData};
use modevo_evolve::eval::{evaluate, Evaluation, Robot};
use modevo_evolve::task::{DamageBlind, TaskRef};
use modevo_sim::Engine;
use serde::Serialize;

/// `replicate_seed` of the held-out perturbations.
pub const HELD_OUT_SEED: u64 = 1000;
/// Intact runs per robot in MuJoCo: the nominal one and 7 perturbed (as `modevo eval
/// --replicates 8`).
pub const REPLICATES: usize = 8;
/// Largest spread of dis over the replicates, (max − min) / median, before a flag.
pub const MAX_SPREAD: f64 = 0.10;
/// Largest relative difference of Rapier's dis from MuJoCo's before a flag.
pub const MAX_ENGINE_DIFFERENCE: f64 = 0.30;
/// Largest angle between the engines' headings before a flag (degrees).
pub const MAX_HEADING_DEG: f64 = 45.0;
/// Below this intact distance (m) a spread, a ratio and a heading mean little: not judged.
pub const MIN_DIS: f64 = 0.05;

/// One front robot's checks.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LuckCheck {
    /// The run's label in the report.
    pub run: String,
    /// Position in the run's stored front.
    pub index: usize,
    /// Its objectives as the run scored them (with replicates: their aggregate).
    pub dis: f64,
    pub rem: f64,
    /// MuJoCo's nominal intact dis and its range over the replicates.
    pub nominal_dis: f64,
    pub replicate_min: f64,
    pub replicate_max: f64,
    /// (max − min) / median over the replicates; `None` if one of them was unstable.
    pub spread: Option<f64>,
    /// Rapier's nominal intact dis, its ratio to MuJoCo's, and the angle between the two
    /// headings (degrees); `None` where the robot was unstable in Rapier.
    pub rapier_dis: Option<f64>,
    pub ratio: Option<f64>,
    pub heading_deg: Option<f64>,
    /// Why its score looks like luck; empty if nothing does.
    pub flags: Vec<String>,
}

/// The robots to check: the distinct stable robots of every run's front, the fastest
/// first, at most `limit`.
pub fn candidates(runs: &[RunData], limit: usize) -> Vec<(&RunData, &FrontRobot)> {
    let mut all: Vec<(&RunData, &FrontRobot)> = runs
        .iter()
        .flat_map(|r| summary::distinct(&r.front).into_iter().map(move |f| (r, f)))
        .collect();
    all.sort_by(|a, b| b.1.dis.total_cmp(&a.1.dis));
    all.truncate(limit);
    all
}

/// Runs the checks on `robots`, each under its own run's config (in parallel on the
/// current rayon pool).
pub fn check(robots: &[(&RunData, &FrontRobot)]) -> Vec<LuckCheck> {
    let mut out = Vec::with_capacity(robots.len());
    // One batch per run: the protocol is the run's.
    let mut start = 0;
    while start < robots.len() {
        let run = robots[start].0;
        let end = start
            + robots[start..]
                .iter()
                .take_while(|(r, _)| std::ptr::eq(*r, run))
                .count();
        out.extend(check_run(run, &robots[start..end]));
        start = end;
    }
    out
}

fn check_run(run: &RunData, robots: &[(&RunData, &FrontRobot)]) -> Vec<LuckCheck> {
    let config = &run.config;
    let dev = config.develop();
    let developed: Vec<Robot> = robots
        .iter()
        .map(|(_, f)| Robot::develop(&f.genome, &dev))
        .collect();
    // Intact runs only: the damage-blind task simulates no failure.
    let mut p = config.protocol();
    p.task = TaskRef::new(DamageBlind);
    let mut perturbed = p.clone();
    perturbed.eval.replicates = REPLICATES;
    perturbed.eval.replicate_seed = HELD_OUT_SEED;
    p.eval.replicates = 1;
    let mujoco = evaluate(&Engine::Mujoco.backend(), &developed, &perturbed);
    let rapier = evaluate(&Engine::Rapier.backend(), &developed, &p);
    robots
        .iter()
        .zip(mujoco.iter().zip(&rapier))
        .map(|((_, f), (m, r))| judge(&run.label, f, m, r))
        .collect()
}

/// The checks of one robot from its MuJoCo replicates `m` and its Rapier evaluation `r`.
fn judge(run: &str, f: &FrontRobot, m: &Evaluation, r: &Evaluation) -> LuckCheck {
    let dis: Vec<f64> = m.replicates.iter().map(|x| x.dis).collect();
    let nominal_dis = dis.first().copied().unwrap_or(m.dis);
    let stable = m.replicates.iter().all(|x| x.stable) && m.stable;
    let lo = dis.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = dis.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let spread = stable.then(|| spread(&dis));
    let (rapier_dis, ratio, heading_deg) = if r.stable {
        let cos =
            (m.direction[0] * r.direction[0] + m.direction[1] * r.direction[1]).clamp(-1.0, 1.0);
        (
            Some(r.dis),
            Some(r.dis / nominal_dis),
            Some(cos.acos().to_degrees()),
        )
    } else {
        (None, None, None)
    };
    let mut c = LuckCheck {
        run: run.to_owned(),
        index: f.index,
        dis: f.dis,
        rem: f.rem,
        nominal_dis,
        replicate_min: lo,
        replicate_max: hi,
        spread,
        rapier_dis,
        ratio,
        heading_deg,
        flags: vec![],
    };
    c.flags = flags(&c, r.stable);
    c
}

/// The luck check's spread: [`modevo_stats::spread`], with 0 for replicates that all stay
/// at 0 m (they agree; 0 / 0 is no spread).
pub fn spread(values: &[f64]) -> f64 {
    let s = modevo_stats::spread(values);
    if s.is_nan() && !values.is_empty() {
        0.0
    } else {
        s
    }
}

/// The flags of a check (the thresholds are this module's constants).
pub fn flags(c: &LuckCheck, rapier_stable: bool) -> Vec<String> {
    let mut out = Vec::new();
    let moves = c.nominal_dis >= MIN_DIS;
    match c.spread {
        None => out.push("unstable when perturbed".to_owned()),
        Some(s) if moves && s > MAX_SPREAD => out.push(format!(
            "dis spans {:.3}–{:.3} m over {REPLICATES} perturbed runs ({:.0} %)",
            c.replicate_min,
            c.replicate_max,
            100.0 * s
        )),
        Some(_) => {}
    }
    if !rapier_stable {
        out.push("unstable in Rapier".to_owned());
    } else if moves {
        if let Some(ratio) = c.ratio.filter(|r| (r - 1.0).abs() > MAX_ENGINE_DIFFERENCE) {
            out.push(format!("Rapier/MuJoCo dis {ratio:.2}"));
        }
        if let Some(h) = c.heading_deg.filter(|&h| h > MAX_HEADING_DEG) {
            out.push(format!("headings {h:.0}° apart"));
        }
    }
    out
}

/// `luck.csv`: one row per check.
pub fn csv(checks: &[LuckCheck]) -> String {
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
    let mut s = String::from(
        "run,front_index,dis,rem,nominal_dis,replicate_min,replicate_max,spread,rapier_dis,ratio,heading_deg,flags\n",
    );
    for c in checks {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},\"{}\"\n",
            c.run,
            c.index,
            c.dis,
            c.rem,
            c.nominal_dis,
            c.replicate_min,
            c.replicate_max,
            opt(c.spread),
            opt(c.rapier_dis),
            opt(c.ratio),
            opt(c.heading_deg),
            c.flags.join("; ").replace('"', "'"),
        ));
    }
    s
}

/// The summary's section: a table and what it means.
pub fn markdown(checks: &[LuckCheck]) -> String {
    let mut s = String::from("## Luck checks\n\n");
    if checks.is_empty() {
        s.push_str("No stable front robot to check.\n");
        return s;
    }
    let flagged = checks.iter().filter(|c| !c.flags.is_empty()).count();
    s.push_str(&format!(
        "Each robot's intact run again in MuJoCo under {} held-out joint-speed perturbations \
         (replicate seed {HELD_OUT_SEED}) and once in Rapier. Flagged (\"luck?\"): a spread \
         of dis over the {REPLICATES} runs above {:.0} %, a Rapier/MuJoCo ratio beyond 1 ± \
         {MAX_ENGINE_DIFFERENCE} or headings more than {MAX_HEADING_DEG}° apart (these three \
         only for robots that move at least {MIN_DIS} m), or an unstable run. **{flagged} of \
         {} flagged.** A flagged robot's score belongs to one evaluation more than to its \
         gait; robust evaluation (`evaluation.replicates`, docs/config.md) selects against \
         it.\n\n",
        REPLICATES - 1,
        100.0 * MAX_SPREAD,
        checks.len()
    ));
    s.push_str(
        "| run | front robot | dis | rem | MuJoCo dis, nominal (range) | spread | Rapier dis | ratio | headings | luck? |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    let num = |x: Option<f64>, d: usize| x.map_or("—".to_owned(), |v| format!("{v:.d$}"));
    for c in checks {
        s.push_str(&format!(
            "| `{}` | {} | {:.3} | {:.3} | {:.3} ({:.3}–{:.3}) | {} | {} | {} | {} | {} |\n",
            c.run,
            c.index,
            c.dis,
            c.rem,
            c.nominal_dis,
            c.replicate_min,
            c.replicate_max,
            c.spread
                .map_or("—".to_owned(), |v| format!("{:.1} %", 100.0 * v)),
            num(c.rapier_dis, 3),
            num(c.ratio, 2),
            c.heading_deg.map_or("—".to_owned(), |v| format!("{v:.0}°")),
            if c.flags.is_empty() {
                "no".to_owned()
            } else {
                c.flags.join("; ")
            },
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(spread: Option<f64>, nominal: f64, ratio: f64, heading: f64) -> LuckCheck {
        LuckCheck {
            run: "r".into(),
            index: 0,
            dis: nominal,
            rem: 1.0,
            nominal_dis: nominal,
            replicate_min: nominal * 0.9,
            replicate_max: nominal,
            spread,
            rapier_dis: Some(ratio * nominal),
            ratio: Some(ratio),
            heading_deg: Some(heading),
            flags: vec![],
        }
    }

    #[test]
    fn flags_name_what_says_luck() {
        assert!(flags(&check(Some(0.02), 0.3, 1.1, 10.0), true).is_empty());
        let f = flags(&check(Some(0.4), 0.3, 1.1, 10.0), true);
        assert_eq!(f.len(), 1);
        assert!(f[0].contains("40 %"), "{f:?}");
        assert_eq!(
            flags(&check(Some(0.02), 0.3, 0.5, 60.0), true),
            ["Rapier/MuJoCo dis 0.50", "headings 60° apart"]
        );
        // A robot that hardly moves: spread, ratio and heading not judged.
        assert!(flags(&check(Some(0.5), 0.01, 0.2, 170.0), true).is_empty());
        assert_eq!(
            flags(&check(None, 0.3, 1.0, 0.0), false),
            ["unstable when perturbed", "unstable in Rapier"]
        );
    }

    #[test]
    fn spread_is_range_over_median() {
        assert_eq!(spread(&[0.2, 0.2]), 0.0);
        assert!((spread(&[0.1, 0.2, 0.3]) - 1.0).abs() < 1e-12);
        assert_eq!(spread(&[-0.1, 0.0, 0.1]), f64::INFINITY);
    }
}
