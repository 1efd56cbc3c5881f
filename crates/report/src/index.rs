//! `index.html` of a report: the figures and the summary table, the front as an
//! interactive scatter, and the 3D playback of the front robots picked within a size
//! budget (docs/report.md, "index.html").

use super::summary::{self, PaperCheck, RunSummary};
use super::view::{
    self, base64, escape, estimated_bytes, md_table_html, FrontPoint, Page, PageRobot,
};
use super::{picks, write, FrontRobot, ReportError, RunData};
use modevo_evolve::eval::Robot;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// At most this many robots are recorded for a report's page.
pub const MAX_PAGE_ROBOTS: usize = 6;

/// Recordings in a report's page stop before their estimated size passes this (bytes),
/// once the first robot is in.
pub const PAGE_BUDGET: usize = 4_000_000;

/// A front robot chosen for the page, with its run.
struct Chosen<'a> {
    name: String,
    run: &'a RunData,
    robot: &'a FrontRobot,
}

/// The estimated page bytes of one robot's recording under its run's config.
fn cost(run: &RunData, robot: &FrontRobot) -> usize {
    let body = modevo_model::phenotype::develop(&robot.genome, &run.config.develop());
    let p = run.config.protocol();
    let runs = 1 + p.failures(body.joints.len()).len();
    estimated_bytes(
        body.modules.len(),
        runs,
        p.eval.duration,
        p.control.rate / view::stride(p.control.rate, view::PLAYBACK_HZ) as f64,
    )
}

/// The page's robots: the extremes (fastest, most resilient), then the other distinct
/// stable front robots spread along the front (by rem), within [`MAX_PAGE_ROBOTS`] and
/// [`PAGE_BUDGET`].
fn choose(runs: &[RunData]) -> Vec<Chosen<'_>> {
    let same = |a: &Chosen, run: &RunData, r: &FrontRobot| {
        a.run.dir == run.dir
            && a.robot.dis.to_bits() == r.dis.to_bits()
            && a.robot.rem.to_bits() == r.rem.to_bits()
    };
    let mut chosen: Vec<Chosen> = picks(runs)
        .into_iter()
        .map(|p| Chosen {
            name: p.name.replace('_', " "),
            run: p.run,
            robot: p.robot,
        })
        .collect();
    if chosen.len() == 2 && same(&chosen[0], chosen[1].run, chosen[1].robot) {
        chosen[0].name = "fastest and most resilient".into();
        chosen.pop();
    }
    let mut rest: Vec<(&RunData, &FrontRobot)> = runs
        .iter()
        .flat_map(|r| summary::distinct(&r.front).into_iter().map(move |f| (r, f)))
        .filter(|(r, f)| !chosen.iter().any(|c| same(c, r, f)))
        .collect();
    rest.sort_by(|a, b| a.1.rem.total_cmp(&b.1.rem));
    let slots = MAX_PAGE_ROBOTS.saturating_sub(chosen.len());
    // Evenly spaced along the front when there are more than the slots.
    let spread: Vec<(&RunData, &FrontRobot)> = if rest.len() > slots && slots > 0 {
        (0..slots)
            .map(|k| rest[k * (rest.len() - 1) / (slots - 1).max(1)])
            .collect()
    } else {
        rest.into_iter().take(slots).collect()
    };
    chosen.extend(spread.into_iter().map(|(run, robot)| Chosen {
        name: format!("{} front {}", run.label, robot.index),
        run,
        robot,
    }));
    let mut used = 0;
    chosen
        .into_iter()
        .enumerate()
        .filter_map(|(k, c)| {
            let b = cost(c.run, c.robot);
            (k == 0 || used + b <= PAGE_BUDGET).then(|| {
                used += b;
                c
            })
        })
        .collect()
}

/// The figures, inlined as data URIs, with their captions.
fn figures_html(out: &Path) -> Result<String, ReportError> {
    let figs = [
        ("fig3a_best_dis.png", "Fig. 3a: the fastest robot of each generation (max dis); blue its dis, red its worst forward progress under a failure."),
        ("fig3b_best_rem.png", "Fig. 3b: the most resilient robot of each generation (min rem); blue its dis, red its worst progress toward the target."),
        ("fig4_fronts.png", "Fig. 4: the last generation's first fronts (x = rem, y = dis)."),
        ("hypervolume.png", "Hypervolume of the first front per generation."),
    ];
    let mut s = String::from("<section id=\"figures\"><h2>Figures</h2>\n");
    for (file, caption) in figs {
        let path = out.join(file);
        let bytes = std::fs::read(&path).map_err(|source| ReportError::Read { path, source })?;
        s.push_str(&format!(
            "<figure><img alt=\"{file}\" src=\"data:image/png;base64,{}\"><figcaption>{}</figcaption></figure>\n",
            base64(&bytes),
            escape(caption)
        ));
    }
    s.push_str("</section>\n");
    Ok(s)
}

/// The page's robots recorded (in parallel on the current rayon pool) and the front's
/// points pointing at them.
fn recorded(runs: &[RunData]) -> Result<(Vec<PageRobot>, Vec<FrontPoint>), ReportError> {
    let chosen = choose(runs);
    let robots = chosen
        .par_iter()
        .map(|c| {
            let robot = Robot::develop(&c.robot.genome, &c.run.config.develop());
            let playback = view::record(&robot, &c.run.config.protocol(), view::PLAYBACK_HZ)?;
            Ok(PageRobot {
                name: c.name.clone(),
                run: Some(c.run.label.clone()),
                index: Some(c.robot.index),
                dis: c.robot.dis,
                rem: c.robot.rem,
                worst_progress: c.robot.worst_progress,
                playback,
            })
        })
        .collect::<Result<Vec<_>, ReportError>>()?;
    let front = runs
        .iter()
        .flat_map(|r| r.front.iter().filter(|f| f.stable).map(move |f| (r, f)))
        .map(|(r, f)| FrontPoint {
            run: r.label.clone(),
            index: f.index,
            dis: f.dis,
            rem: f.rem,
            worst_progress: f.worst_progress,
            robot: chosen.iter().position(|c| {
                c.run.dir == r.dir
                    && c.robot.dis.to_bits() == f.dis.to_bits()
                    && c.robot.rem.to_bits() == f.rem.to_bits()
            }),
        })
        .collect();
    Ok((robots, front))
}

/// Writes `out/index.html` (the figures must be in `out` already). None when there is no
/// stable front robot to play.
pub fn write_index(
    out: &Path,
    runs: &[RunData],
    rows: &[RunSummary],
    pooled: &PaperCheck,
) -> Result<Option<PathBuf>, ReportError> {
    let (robots, front) = recorded(runs)?;
    if robots.is_empty() {
        return Ok(None);
    }
    let mut body = figures_html(out)?;
    body.push_str("<section id=\"summary\"><h2>Summary per run (last generation's first front, stable robots)</h2>\n");
    body.push_str(&md_table_html(&summary::summary_table_md(rows, pooled)));
    if let Some(a) = summary::amendments_md(runs) {
        body.push_str(&format!("<pre class=\"amendments\">{}</pre>\n", escape(&a)));
    }
    body.push_str(&format!(
        "<p>{}</p>\n<p>Files: <a href=\"summary.md\">summary.md</a>, <a href=\"summary.csv\">summary.csv</a>, \
         <a href=\"fronts.csv\">fronts.csv</a>, <a href=\"bands.csv\">bands.csv</a>, <a href=\"robots/\">robots/</a>.</p>\n</section>\n",
        escape(&summary::paper_reading(pooled))
    ));
    let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
    let page = Page {
        title: "modevo report".into(),
        subtitle: format!(
            "{} run{}: {}; {} robot{} recorded from modevo's evaluation (MuJoCo), each intact and under every failure of its config",
            runs.len(),
            if runs.len() == 1 { "" } else { "s" },
            labels.join(", "),
            robots.len(),
            if robots.len() == 1 { "" } else { "s" },
        ),
        body_html: body,
        front,
        robots,
    };
    write(&out.join("index.html"), &view::page_html(&page)).map(Some)
}
