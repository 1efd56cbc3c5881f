//! The cross-validation scatter plots: one point per robot stable in both engines, MuJoCo
//! on x, Rapier on y, and the line y = x; drawn by the report's plot helpers
//! (`report::plot`, PNG and SVG, the same font rules).

use super::Row;
use modevo_plot::{scatter_with_identity, Axes, PlotError, Points, INTACT};
use std::path::{Path, PathBuf};

/// Which value of each engine a scatter plot shows.
#[derive(Clone, Copy, Debug)]
pub enum Quantity {
    Dis,
    Rem,
}

impl Quantity {
    fn of(self, r: &Row) -> (f64, f64) {
        match self {
            Quantity::Dis => (r.mujoco.dis, r.rapier.dis),
            Quantity::Rem => (r.mujoco.rem, r.rapier.rem),
        }
    }
    fn label(self) -> &'static str {
        match self {
            Quantity::Dis => "dis (m)",
            Quantity::Rem => "rem (m)",
        }
    }
}

/// Writes the scatter plot of `q` over the robots stable in both engines as `STEM.png` and
/// `STEM.svg`; returns both paths.
pub fn scatter(
    rows: &[Row],
    q: Quantity,
    title: &str,
    stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.stable())
        .map(|r| q.of(r))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect();
    let axes = Axes::new(
        title,
        format!("MuJoCo {}", q.label()),
        format!("Rapier {}", q.label()),
    );
    let robots = Points {
        label: "robot".into(),
        color: INTACT,
        points,
    };
    scatter_with_identity(stem, &axes, &[robots])
}
