//! The cross-validation scatter plots (PNG, plotters): one point per robot, MuJoCo on x,
//! Rapier on y, and the y = x line.
//!
//! Text is drawn with plotters' pure-Rust `ab_glyph` feature from DejaVu Sans read at run
//! time (Debian's `fonts-dejavu-core`, scripts/install-deps.sh), or from the TrueType file
//! named by `$MODEVO_FONT`.

use super::Row;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Environment variable naming a TrueType font to use instead of DejaVu Sans.
pub const FONT_ENV: &str = "MODEVO_FONT";
const FONT: &str = "sans-serif";
const FONT_PATHS: [&str; 3] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
];

/// A plot that could not be made.
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlotError {
    #[error(
        "no font for the plot text: none of {tried} exists; install the Debian package \
         fonts-dejavu-core (scripts/install-deps.sh) or set {FONT_ENV} to a .ttf file"
    )]
    NoFont { tried: String },
    #[error("{path}: not a usable TrueType font")]
    BadFont { path: PathBuf },
    #[error("cannot draw {path}: {message}")]
    Draw { path: PathBuf, message: String },
}

/// Registers the plot font with plotters, once per process.
fn ensure_font() -> Result<(), PlotError> {
    static DONE: OnceLock<Result<(), PlotError>> = OnceLock::new();
    DONE.get_or_init(|| {
        let path = match std::env::var_os(FONT_ENV) {
            Some(p) => PathBuf::from(p),
            None => FONT_PATHS
                .iter()
                .map(PathBuf::from)
                .find(|p| p.is_file())
                .ok_or_else(|| PlotError::NoFont {
                    tried: FONT_PATHS.join(", "),
                })?,
        };
        let bad = || PlotError::BadFont { path: path.clone() };
        // plotters keeps the bytes for the life of the process.
        let bytes: &'static [u8] = std::fs::read(&path).map_err(|_| bad())?.leak();
        plotters::style::register_font(FONT, FontStyle::Normal, bytes).map_err(|_| bad())
    })
    .clone()
}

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

/// Writes the scatter plot of `q` over the robots stable in both engines to `path` (PNG).
pub fn scatter(rows: &[Row], q: Quantity, title: &str, path: &Path) -> Result<(), PlotError> {
    ensure_font()?;
    let draw_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.stable())
        .map(|r| q.of(r))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect();
    let top = points
        .iter()
        .flat_map(|&(a, b)| [a, b])
        .fold(0.0f64, f64::max)
        .max(0.05)
        * 1.08;
    let root = BitMapBackend::new(path, (640, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| draw_err(&e))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 22))
        .margin(16)
        .x_label_area_size(48)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..top, 0.0..top)
        .map_err(|e| draw_err(&e))?;
    chart
        .configure_mesh()
        .x_desc(format!("MuJoCo {}", q.label()))
        .y_desc(format!("Rapier {}", q.label()))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()
        .map_err(|e| draw_err(&e))?;
    chart
        .draw_series(LineSeries::new(
            [(0.0, 0.0), (top, top)],
            BLACK.mix(0.5).stroke_width(1),
        ))
        .map_err(|e| draw_err(&e))?
        .label("y = x")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.5)));
    chart
        .draw_series(
            points
                .iter()
                .map(|&p| Circle::new(p, 5, RGBColor(31, 119, 180).mix(0.8).filled())),
        )
        .map_err(|e| draw_err(&e))?
        .label("robot")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RGBColor(31, 119, 180).filled()));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .label_font((FONT, 15))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK.mix(0.3))
        .draw()
        .map_err(|e| draw_err(&e))?;
    root.present().map_err(|e| draw_err(&e))?;
    Ok(())
}
