//! Plot helpers shared by `modevo report`, `modevo replay` and other tools: every figure is
//! written twice, as `STEM.png` (bitmap) and `STEM.svg` (vector), by plotters.
//!
//! Text is drawn with plotters' `ab_glyph` feature (pure Rust: no fontconfig or freetype)
//! from DejaVu Sans read at run time — Debian's `fonts-dejavu-core`, installed by
//! `scripts/install-deps.sh` — or from the TrueType file named by `$MODEVO_FONT`.

use modevo_stats::bands::Band;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Where a legend goes.
pub use plotters::prelude::SeriesLabelPosition;
/// A colour of the palette or of a mark.
pub use plotters::style::RGBColor;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Environment variable naming a TrueType font to use instead of DejaVu Sans.
pub const FONT_ENV: &str = "MODEVO_FONT";

/// Where DejaVu Sans is looked for (Debian/Ubuntu, Arch, Fedora), regular then bold.
const FONT_PATHS: [(&str, &str); 3] = [
    (
        "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
        "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/TTF/DejaVuSans.ttf",
        "/usr/share/fonts/TTF/DejaVuSans-Bold.ttf",
    ),
    (
        "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
        "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans-Bold.ttf",
    ),
];

/// The font family every figure uses.
pub const FONT: &str = "sans-serif";

/// A plot that could not be made.
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlotError {
    #[error(
        "no font for the plot text: none of {tried} exists; install the Debian package \
         fonts-dejavu-core (scripts/install-deps.sh) or set {FONT_ENV} to a .ttf file"
    )]
    NoFont { tried: String },
    #[error("font {path} {reason}")]
    BadFont { path: PathBuf, reason: String },
    #[error("cannot draw {path}: {message}")]
    Draw { path: PathBuf, message: String },
}

/// Registers the plot font with plotters, once per process (the font file's bytes are
/// kept for the life of the process, as plotters requires).
pub fn ensure_font() -> Result<(), PlotError> {
    static DONE: OnceLock<Result<(), PlotError>> = OnceLock::new();
    DONE.get_or_init(load_font).clone()
}

fn load_font() -> Result<(), PlotError> {
    let (regular, bold) = match std::env::var_os(FONT_ENV) {
        Some(p) => (PathBuf::from(p), None),
        None => {
            let found = FONT_PATHS.iter().find(|(r, _)| Path::new(r).is_file());
            match found {
                Some((r, b)) => (PathBuf::from(r), Some(PathBuf::from(b))),
                None => {
                    let tried: Vec<&str> = FONT_PATHS.iter().map(|(r, _)| *r).collect();
                    return Err(PlotError::NoFont {
                        tried: tried.join(", "),
                    });
                }
            }
        }
    };
    let register = |path: &Path, style: FontStyle| -> Result<(), PlotError> {
        let bad = |reason: String| PlotError::BadFont {
            path: path.to_owned(),
            reason,
        };
        let bytes: &'static [u8] = std::fs::read(path)
            .map_err(|e| bad(format!("cannot be read: {e}")))?
            .leak();
        plotters::style::register_font(FONT, style, bytes)
            .map_err(|_| bad("is not a TrueType/OpenType font".into()))
    };
    register(&regular, FontStyle::Normal)?;
    if let Some(b) = bold.filter(|b| b.is_file()) {
        register(&b, FontStyle::Bold)?;
    }
    Ok(())
}

/// Blue, for the intact robot (paper Fig. 3).
pub const INTACT: RGBColor = RGBColor(31, 119, 180);
/// Red, for the damaged robot (paper Fig. 3).
pub const DAMAGED: RGBColor = RGBColor(214, 39, 40);

/// `i`-th of `n` distinguishable colours: Tableau 10 up to 10, evenly spaced hues beyond.
pub fn palette(i: usize, n: usize) -> RGBColor {
    const TAB10: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    if n <= TAB10.len() {
        return TAB10[i % TAB10.len()];
    }
    // Hues around the circle, alternating two lightnesses so neighbours differ.
    let h = (i as f64 / n as f64) * 360.0;
    let l = if i.is_multiple_of(2) { 0.42 } else { 0.58 };
    hsl_to_rgb(h, 0.75, l)
}

fn hsl_to_rgb(h: f64, s: f64, l: f64) -> RGBColor {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let hp = h / 60.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    let u = |v: f64| ((v + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    RGBColor(u(r), u(g), u(b))
}

/// Title and axis labels (with units) of a figure.
#[derive(Clone, Debug, Default)]
pub struct Axes {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// The x axis counts whole things (generations): integer tick labels only.
    pub x_integer: bool,
}

impl Axes {
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Axes {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_integer: false,
        }
    }

    /// Marks the x axis as whole numbers (generations).
    pub fn integer_x(mut self) -> Self {
        self.x_integer = true;
        self
    }
}

/// Result of drawing on a backend.
pub type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// Something that can draw itself on any plotters backend (so once as PNG, once as SVG).
pub trait Figure {
    /// Size in pixels (the SVG's user units).
    fn size(&self) -> (u32, u32) {
        (1100, 700)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB>;
}

/// Writes `fig` as `STEM.png` and `STEM.svg`; returns both paths.
pub fn save(fig: &impl Figure, stem: &Path) -> Result<Vec<PathBuf>, PlotError> {
    ensure_font()?;
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    let err = |path: &Path| {
        let path = path.to_owned();
        move |e: String| PlotError::Draw { path, message: e }
    };
    {
        let root = BitMapBackend::new(&png, fig.size()).into_drawing_area();
        fig.draw(&root)
            .and_then(|_| root.present())
            .map_err(|e| e.to_string())
            .map_err(err(&png))?;
    }
    {
        let root = SVGBackend::new(&svg, fig.size()).into_drawing_area();
        fig.draw(&root)
            .and_then(|_| root.present())
            .map_err(|e| e.to_string())
            .map_err(err(&svg))?;
    }
    Ok(vec![png, svg])
}

/// A range covering the finite `values` with 5 % padding (`(0, 1)` when there are none;
/// ±0.5 around a single value), optionally stretched to include 0.
pub fn padded_range(values: impl IntoIterator<Item = f64>, include_zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.into_iter().filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        return (0.0, 1.0);
    }
    if include_zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let pad = 0.05 * (hi - lo);
    (lo - pad, hi + pad)
}

const CAPTION: u32 = 26;
const AXIS_DESC: u32 = 21;
const TICKS: u32 = 17;
const LEGEND: u32 = 17;
const MARGIN: u32 = 18;
const X_AREA: u32 = 55;
const Y_AREA: u32 = 85;

/// A chart with f64 axes.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

fn frame<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    axes: &Axes,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let x_labels = if axes.x_integer {
        ((x.1 - x.0).round() as usize + 1).clamp(2, 11)
    } else {
        10
    };
    frame_with(
        root,
        axes,
        x,
        y,
        x_labels,
        &tick_format(x, axes.x_integer),
        true,
    )
}

/// [`frame`] with its x tick labels: how many, how each is written, and whether vertical
/// grid lines are drawn.
fn frame_with<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    axes: &Axes,
    x: (f64, f64),
    y: (f64, f64),
    x_labels: usize,
    fx: &dyn Fn(&f64) -> String,
    x_mesh: bool,
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(root)
        .caption(&axes.title, (FONT, CAPTION))
        .margin(MARGIN)
        .x_label_area_size(X_AREA)
        .y_label_area_size(Y_AREA)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    let fy = tick_format(y, false);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&axes.x_label)
        .y_desc(&axes.y_label)
        .x_labels(x_labels)
        .x_label_formatter(fx)
        .y_label_formatter(&fy)
        .label_style((FONT, TICKS))
        .axis_desc_style((FONT, AXIS_DESC))
        .light_line_style(RGBColor(244, 244, 244))
        .bold_line_style(RGBColor(215, 215, 215));
    if !x_mesh {
        mesh.disable_x_mesh();
    }
    mesh.draw()?;
    Ok(chart)
}

/// Tick labels with as many decimals as the range needs (none for whole-number axes such as
/// generations), and never "-0".
fn tick_format(range: (f64, f64), integer: bool) -> impl Fn(&f64) -> String {
    let step = (range.1 - range.0).abs() / 10.0;
    let decimals = if integer || step <= 0.0 {
        0
    } else {
        (-step.log10()).ceil().clamp(0.0, 6.0) as usize
    };
    move |v: &f64| {
        if integer && (v - v.round()).abs() > 1e-6 {
            return String::new();
        }
        let s = format!("{v:.decimals$}");
        match s.strip_prefix('-') {
            Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_owned(),
            _ => s,
        }
    }
}

fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> DrawResult<DB> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FONT, LEGEND))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .draw()
}

/// Named points of one colour.
#[derive(Clone, Debug)]
pub struct Points {
    pub label: String,
    pub color: RGBColor,
    pub points: Vec<(f64, f64)>,
}

/// A scatter plot: one colour per group, optionally the identity line y = x and a shaded
/// horizontal band (`shade_y`: from, to, legend label).
#[derive(Clone, Debug, Default)]
pub struct Scatter {
    pub axes: Axes,
    pub groups: Vec<Points>,
    pub identity: bool,
    pub shade_y: Option<(f64, f64, String)>,
    /// Show the groups in a legend (turn off for many groups).
    pub legend: bool,
}

impl Figure for Scatter {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let all = || self.groups.iter().flat_map(|g| g.points.iter());
        let (mut x, mut y) = (
            padded_range(all().map(|p| p.0), false),
            padded_range(all().map(|p| p.1), false),
        );
        if self.identity {
            // Same range on both axes, so y = x is the diagonal.
            let r = (x.0.min(y.0), x.1.max(y.1));
            (x, y) = (r, r);
        }
        if let Some((a, b, _)) = &self.shade_y {
            y = (y.0.min(*a), y.1.max(*b));
        }
        let mut chart = frame(root, &self.axes, x, y)?;
        if let Some((a, b, label)) = &self.shade_y {
            let c = RGBColor(120, 120, 120);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x.0, *a), (x.1, *b)],
                    c.mix(0.12).filled(),
                )))?
                .label(label)
                .legend(move |(px, py)| {
                    Rectangle::new([(px, py - 6), (px + 20, py + 6)], c.mix(0.25).filled())
                });
        }
        if self.identity {
            chart
                .draw_series(LineSeries::new(
                    [(x.0, x.0), (x.1, x.1)],
                    BLACK.stroke_width(1),
                ))?
                .label("y = x")
                .legend(|(px, py)| PathElement::new([(px, py), (px + 20, py)], BLACK));
        }
        for g in &self.groups {
            let c = g.color;
            let s = chart.draw_series(
                g.points
                    .iter()
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .map(move |&p| Circle::new(p, 4, c.mix(0.8).filled())),
            )?;
            if self.legend {
                s.label(&g.label)
                    .legend(move |(px, py)| Circle::new((px + 10, py), 4, c.filled()));
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

/// A scatter plot of labelled point groups with the identity line y = x (e.g. one
/// engine's value against another's), as `STEM.png` and `STEM.svg`.
pub fn scatter_with_identity(
    stem: &Path,
    axes: &Axes,
    groups: &[Points],
) -> Result<Vec<PathBuf>, PlotError> {
    save(
        &Scatter {
            axes: axes.clone(),
            groups: groups.to_vec(),
            identity: true,
            shade_y: None,
            legend: groups.len() <= 10,
        },
        stem,
    )
}

/// A median line with its interquartile band (dark) and min–max band (light).
#[derive(Clone, Debug)]
pub struct BandSeries {
    pub label: String,
    pub color: RGBColor,
    /// (x, band) pairs, ascending x.
    pub bands: Vec<(f64, Band)>,
}

/// Lines with bands over a common x axis (paper Fig. 3 style), optionally with y = 0.
#[derive(Clone, Debug, Default)]
pub struct Bands {
    pub axes: Axes,
    pub series: Vec<BandSeries>,
    pub zero_line: bool,
    pub legend_position: Option<SeriesLabelPosition>,
}

impl Figure for Bands {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let all = || self.series.iter().flat_map(|s| s.bands.iter());
        // x spans the data exactly (generations), or ±0.5 around a single one.
        let (lo, hi) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), b| {
            (lo.min(b.0), hi.max(b.0))
        });
        let x = match (lo, hi) {
            (lo, hi) if lo > hi => (0.0, 1.0),
            (lo, hi) if hi - lo < 1e-12 => (lo - 0.5, hi + 0.5),
            r => r,
        };
        let y = padded_range(all().flat_map(|b| [b.1.min, b.1.max]), self.zero_line);
        let mut chart = frame(root, &self.axes, x, y)?;
        if self.zero_line {
            chart.draw_series(LineSeries::new(
                [(x.0, 0.0), (x.1, 0.0)],
                BLACK.stroke_width(1),
            ))?;
        }
        let band = |s: &BandSeries, lo: fn(&Band) -> f64, hi: fn(&Band) -> f64| {
            let mut pts: Vec<(f64, f64)> = s.bands.iter().map(|(x, b)| (*x, hi(b))).collect();
            pts.extend(s.bands.iter().rev().map(|(x, b)| (*x, lo(b))));
            pts
        };
        for s in &self.series {
            chart.draw_series(std::iter::once(Polygon::new(
                band(s, |b| b.min, |b| b.max),
                s.color.mix(0.13).filled(),
            )))?;
            chart.draw_series(std::iter::once(Polygon::new(
                band(s, |b| b.q1, |b| b.q3),
                s.color.mix(0.35).filled(),
            )))?;
        }
        for s in &self.series {
            let c = s.color;
            let line = s.bands.iter().map(|(x, b)| (*x, b.median));
            chart
                .draw_series(LineSeries::new(line, c.stroke_width(3)))?
                .label(&s.label)
                .legend(move |(px, py)| {
                    PathElement::new([(px, py), (px + 24, py)], c.stroke_width(3))
                });
            if s.bands.len() == 1 {
                let (x, b) = s.bands[0];
                chart.draw_series(std::iter::once(Circle::new((x, b.median), 4, c.filled())))?;
            }
        }
        let grey = RGBColor(90, 90, 90);
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
            .label("dark band: interquartile range")
            .legend(move |(px, py)| {
                Rectangle::new([(px, py - 6), (px + 24, py + 6)], grey.mix(0.45).filled())
            });
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
            .label("light band: min–max")
            .legend(move |(px, py)| {
                Rectangle::new([(px, py - 6), (px + 24, py + 6)], grey.mix(0.18).filled())
            });
        legend(
            &mut chart,
            self.legend_position
                .clone()
                .unwrap_or(SeriesLabelPosition::UpperLeft),
        )
    }
}

/// A polyline in the plane.
#[derive(Clone, Debug)]
pub struct PathSeries {
    /// Legend text; empty for none.
    pub label: String,
    pub color: RGBColor,
    pub width: u32,
    pub points: Vec<(f64, f64)>,
}

/// A labelled point drawn as a marker with its name beside it.
#[derive(Clone, Debug)]
pub struct Mark {
    /// Short text next to the marker (e.g. "i").
    pub name: String,
    /// Legend text.
    pub label: String,
    pub color: RGBColor,
    pub at: (f64, f64),
}

/// Paths in the plane with equal scales on both axes (a top view), plus marked points; the
/// first path is drawn on top, each path's end is a dot.
#[derive(Clone, Debug, Default)]
pub struct PathsView {
    pub axes: Axes,
    pub paths: Vec<PathSeries>,
    pub marks: Vec<Mark>,
}

impl PathsView {
    /// Ranges with equal metres per pixel on both axes for a plot area of `w` × `h` pixels.
    fn equal_ranges(&self, w: f64, h: f64) -> ((f64, f64), (f64, f64)) {
        let xs = self
            .paths
            .iter()
            .flat_map(|p| p.points.iter().map(|q| q.0))
            .chain(self.marks.iter().map(|m| m.at.0));
        let ys = self
            .paths
            .iter()
            .flat_map(|p| p.points.iter().map(|q| q.1))
            .chain(self.marks.iter().map(|m| m.at.1));
        let (x, y) = (padded_range(xs, false), padded_range(ys, false));
        let scale = ((x.1 - x.0) / w).max((y.1 - y.0) / h);
        let (cx, cy) = ((x.0 + x.1) / 2.0, (y.0 + y.1) / 2.0);
        let (hx, hy) = (scale * w / 2.0, scale * h / 2.0);
        ((cx - hx, cx + hx), (cy - hy, cy + hy))
    }
}

impl Figure for PathsView {
    fn size(&self) -> (u32, u32) {
        (1000, 900)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let (w, h) = root.dim_in_pixel();
        // The plot area: the figure less margins, caption and label areas (see `frame`).
        let caption = CAPTION * 4 / 5 + 10; // text height (size / 1.24) and its padding
        let pw = w.saturating_sub(2 * MARGIN + Y_AREA).max(1) as f64;
        let ph = h.saturating_sub(2 * MARGIN + X_AREA + caption).max(1) as f64;
        let (x, y) = self.equal_ranges(pw, ph);
        let mut chart = frame(root, &self.axes, x, y)?;
        // Legend in the given order, lines in reverse so that the first path is on top.
        for p in self.paths.iter().filter(|p| !p.label.is_empty()) {
            let (c, width) = (p.color, p.width);
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
                .label(&p.label)
                .legend(move |(px, py)| {
                    PathElement::new([(px, py), (px + 24, py)], c.stroke_width(width))
                });
        }
        for p in self.paths.iter().rev() {
            let c = p.color;
            chart.draw_series(LineSeries::new(
                p.points.iter().copied(),
                c.stroke_width(p.width),
            ))?;
            if let Some(&end) = p.points.last() {
                chart.draw_series(std::iter::once(Circle::new(end, 4, c.filled())))?;
            }
        }
        for m in &self.marks {
            let c = m.color;
            chart
                .draw_series(std::iter::once(Cross::new(m.at, 9, c.stroke_width(3))))?
                .label(&m.label)
                .legend(move |(px, py)| Cross::new((px + 12, py), 6, c.stroke_width(3)));
            // The name 12 px right of and above the marker, clear of the paths through it.
            let name = EmptyElement::at(m.at)
                + Text::new(m.name.clone(), (12, -30), (FONT, 26).into_font().color(&c));
            chart.draw_series(std::iter::once(name))?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_pad_and_survive_degenerate_input() {
        assert_eq!(padded_range([], false), (0.0, 1.0));
        assert_eq!(padded_range([2.0], false), (1.5, 2.5));
        let (a, b) = padded_range([0.0, 10.0, f64::NAN], false);
        assert!((a + 0.5).abs() < 1e-12 && (b - 10.5).abs() < 1e-12);
        let (a, _) = padded_range([1.0, 2.0], true);
        assert!(a < 0.0);
    }

    #[test]
    fn tick_labels_have_the_decimals_the_range_needs() {
        let f = tick_format((-0.35, 0.35), false);
        assert_eq!(
            (f(&0.1), f(&-0.0), f(&-0.000001)),
            ("0.10".into(), "0.00".into(), "0.00".into())
        );
        let g = tick_format((0.0, 400.0), true);
        assert_eq!((g(&50.0), g(&2.5)), ("50".into(), String::new()));
    }

    #[test]
    fn palette_colours_differ() {
        for n in [3, 10, 25] {
            let c: Vec<RGBColor> = (0..n).map(|i| palette(i, n)).collect();
            for i in 0..n {
                for j in 0..i {
                    assert_ne!(c[i], c[j], "{n} colours: {i} and {j} equal");
                }
            }
        }
    }

    #[test]
    fn equal_ranges_have_equal_scales() {
        let v = PathsView {
            paths: vec![PathSeries {
                label: "p".into(),
                color: INTACT,
                width: 1,
                points: vec![(0.0, 0.0), (1.0, 0.1)],
            }],
            ..Default::default()
        };
        let ((x0, x1), (y0, y1)) = v.equal_ranges(800.0, 600.0);
        assert!(((x1 - x0) / 800.0 - (y1 - y0) / 600.0).abs() < 1e-12);
        assert!(x0 <= 0.0 && x1 >= 1.0 && y0 <= 0.0 && y1 >= 0.1);
    }
}

/// A colour for `t` in [0, 1] on a perceptually ordered dark-blue → green → yellow scale
/// (viridis, 5 stops, linearly interpolated).
pub fn viridis(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let mix = |u: f64, v: f64| (u + f * (v - u)).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// A map of rectangular cells coloured by value (a MAP-Elites archive), with a colour
/// legend of `legend_steps` swatches, and optional marked points.
#[derive(Clone, Debug, Default)]
pub struct Heatmap {
    pub axes: Axes,
    /// (x₀, y₀, x₁, y₁, value) per filled cell.
    pub cells: Vec<(f64, f64, f64, f64, f64)>,
    pub x_range: (f64, f64),
    pub y_range: (f64, f64),
    /// Name of the value in the legend.
    pub value_label: String,
    pub marks: Vec<Mark>,
}

impl Figure for Heatmap {
    fn size(&self) -> (u32, u32) {
        (900, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let mut chart = frame(root, &self.axes, self.x_range, self.y_range)?;
        // The colour scale spans the values exactly (the legend shows their min and max).
        let finite = || self.cells.iter().map(|c| c.4).filter(|v| v.is_finite());
        let (mut lo, mut hi) = (
            finite().fold(f64::INFINITY, f64::min),
            finite().fold(f64::NEG_INFINITY, f64::max),
        );
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        } else if lo >= hi {
            (lo, hi) = (lo - 0.5, lo + 0.5);
        }
        let t = |v: f64| (v - lo) / (hi - lo);
        chart.draw_series(self.cells.iter().map(|&(x0, y0, x1, y1, v)| {
            Rectangle::new([(x0, y0), (x1, y1)], viridis(t(v)).filled())
        }))?;
        for (k, q) in [0.0, 0.25, 0.5, 0.75, 1.0].into_iter().enumerate() {
            let v = lo + q * (hi - lo);
            let c = viridis(q);
            let s = chart.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?;
            let label = if k == 0 {
                format!("{} {v:.3}", self.value_label)
            } else {
                format!("{v:.3}")
            };
            s.label(label).legend(move |(px, py)| {
                Rectangle::new([(px, py - 7), (px + 20, py + 7)], c.filled())
            });
        }
        for m in &self.marks {
            let c = m.color;
            chart
                .draw_series(std::iter::once(Cross::new(m.at, 8, c.stroke_width(3))))?
                .label(&m.label)
                .legend(move |(px, py)| Cross::new((px + 10, py), 6, c.stroke_width(3)));
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

/// One box of a [`BoxPlots`]: a group's values.
#[derive(Clone, Debug)]
pub struct BoxGroup {
    pub label: String,
    pub color: RGBColor,
    pub values: Vec<f64>,
}

/// Box plots of groups side by side (a study's conditions): the box spans the quartiles
/// (numpy's linear quantiles), the line is the median, the whiskers reach the most extreme
/// values within 1.5 interquartile ranges, and every value is drawn as a dot beside its box
/// (studies have few runs per condition).
#[derive(Clone, Debug, Default)]
pub struct BoxPlots {
    pub axes: Axes,
    pub groups: Vec<BoxGroup>,
}

impl Figure for BoxPlots {
    fn size(&self) -> (u32, u32) {
        (900, 620)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult<DB> {
        let n = self.groups.len().max(1) as f64;
        let y = padded_range(
            self.groups.iter().flat_map(|g| g.values.iter().copied()),
            false,
        );
        let axes = Axes {
            x_integer: true,
            ..self.axes.clone()
        };
        let mut chart = frame_labelled(root, &axes, (-0.5, n - 0.5), y, &self.groups)?;
        for (k, g) in self.groups.iter().enumerate() {
            let x = k as f64;
            let mut v: Vec<f64> = g.values.iter().copied().filter(|v| v.is_finite()).collect();
            v.sort_by(f64::total_cmp);
            let Some(b) = modevo_stats::bands::band(&v) else {
                continue;
            };
            let iqr = b.q3 - b.q1;
            let lo = v
                .iter()
                .copied()
                .find(|&x| x >= b.q1 - 1.5 * iqr)
                .unwrap_or(b.min);
            let hi = v
                .iter()
                .rev()
                .copied()
                .find(|&x| x <= b.q3 + 1.5 * iqr)
                .unwrap_or(b.max);
            let c = g.color;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x - 0.25, b.q1), (x + 0.25, b.q3)],
                c.mix(0.35).filled(),
            )))?;
            chart.draw_series(std::iter::once(Rectangle::new(
                [(x - 0.25, b.q1), (x + 0.25, b.q3)],
                c.stroke_width(2),
            )))?;
            chart.draw_series(std::iter::once(PathElement::new(
                [(x - 0.25, b.median), (x + 0.25, b.median)],
                c.stroke_width(4),
            )))?;
            for (from, to) in [(b.q1, lo), (b.q3, hi)] {
                chart.draw_series(std::iter::once(PathElement::new(
                    [(x, from), (x, to)],
                    c.stroke_width(2),
                )))?;
                chart.draw_series(std::iter::once(PathElement::new(
                    [(x - 0.1, to), (x + 0.1, to)],
                    c.stroke_width(2),
                )))?;
            }
            let m = v.len().max(1) as f64;
            chart.draw_series(v.iter().enumerate().map(|(i, &val)| {
                // Spread the dots a little, deterministically, so equal values show.
                let dx = 0.32 + 0.08 * (i as f64 / m);
                Circle::new((x + dx, val), 4, BLACK.mix(0.7).filled())
            }))?;
        }
        Ok(())
    }
}

/// [`frame`] with the groups' names as the x tick labels.
fn frame_labelled<'a, DB: DrawingBackend + 'a>(
    root: &'a DrawingArea<DB, Shift>,
    axes: &Axes,
    x: (f64, f64),
    y: (f64, f64),
    groups: &[BoxGroup],
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let names: Vec<String> = groups.iter().map(|g| g.label.clone()).collect();
    let fx = move |v: &f64| {
        let k = v.round();
        if (v - k).abs() < 1e-6 && k >= 0.0 {
            names.get(k as usize).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    };
    frame_with(root, axes, x, y, groups.len().max(1) * 2 + 1, &fx, false)
}
