//! The cross-validation scatter plots: one point per distinct robot stable in both engines,
//! the reference engine on x, the other on y, and the line y = x; drawn by the report's plot helpers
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
            Quantity::Dis => (r.reference.dis, r.other.dis),
            Quantity::Rem => (r.reference.rem, r.other.rem),
        }
    }
    fn title(self) -> &'static str {
        match self {
            Quantity::Dis => "Intact distance",
            Quantity::Rem => "Worst remaining distance",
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
/// `STEM.svg`, the axes named after `engines` (reference, other); returns both paths.
pub fn scatter(
    rows: &[Row],
    q: Quantity,
    engines: &[String; 2],
    stem: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.stable())
        .map(|r| q.of(r))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect();
    let title = format!("{}: {} against {}", q.title(), engines[1], engines[0]);
    let axes = Axes::new(
        title,
        format!("{} {}", engines[0], q.label()),
        format!("{} {}", engines[1], q.label()),
    );
    let robots = Points {
        label: "robot".into(),
        color: INTACT,
        points,
    };
    scatter_with_identity(stem, &axes, &[robots])
}
