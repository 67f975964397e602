//! Figures for the reproduction reports: a small description of panels of
//! x/y series (lines, dashed lines, points, error bars, log-scale y) and
//! [`Figure::save`], which renders it to `<stem>.png` and `<stem>.svg`.
//!
//! Colours come from a fixed palette by series index within a panel, so the
//! same series order gives the same colours in every figure. Belief profiles
//! (a distribution over states) are a [`Series::profile`] drawn as a line over
//! the state index.
//!
//! ```ignore
//! let panel = Panel::new("(a) squared L2", "number of bases", "mean squared L2")
//!     .series(Series::line_with_points("PCA", bases, mean).with_errors(std))
//!     .log_y();
//! Figure::new("Figure 9", 2).panel(panel).save(Path::new("results/toy/fig09"))?;
//! ```
//!
//! Text needs a TrueType font: DejaVu Sans ships with the project (compiled
//! in, licence in `xtask/assets/fonts/`), or the environment variable
//! `BELIEFCOMP_PLOT_FONT` names another `.ttf`. plotters rasterises the PNG
//! text with it and measures the text with it to lay out both the PNG and
//! the SVG. [`check_font`] loads it up front, before long computations.

mod font;
mod geometry;
mod log_axis;
pub mod map;
mod render;

use anyhow::{Context, Result, bail, ensure};
use std::fs;
use std::path::{Path, PathBuf};

/// Loads and registers the figure font now (the bundled DejaVu Sans, or the
/// `BELIEFCOMP_PLOT_FONT` override), so a bad override is reported before
/// any long stage rather than when the first figure is drawn.
pub fn check_font() -> Result<()> {
    font::ensure_registered()
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A solid line through the points in the order given; a NaN, infinite or
    /// (on a log axis) non-positive value breaks the line.
    Line,
    /// Like [`SeriesStyle::Line`], dashed (for example a reconstruction beside
    /// the original, as the paper's dotted lines).
    Dashed,
    /// A solid line with a filled circle at each point.
    LineWithPoints,
    /// A filled circle at each point, no line.
    Points,
}

/// One named data series of a [`Panel`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Name shown in the legend (the legend appears when a panel has more
    /// than one series).
    pub label: String,
    /// Abscissae, one per point.
    pub x: Vec<f64>,
    /// Ordinates, one per point.
    pub y: Vec<f64>,
    /// Optional symmetric error half-widths, one per point, drawn as vertical
    /// bars from `y - err` to `y + err` with caps. Must be non-negative; a NaN
    /// entry draws no bar for that point.
    pub y_err: Option<Vec<f64>>,
    /// How the series is drawn.
    pub style: SeriesStyle,
}

impl Series {
    /// A series of points `(x[i], y[i])` drawn in `style`.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>, style: SeriesStyle) -> Self {
        Self {
            label: label.into(),
            x,
            y,
            y_err: None,
            style,
        }
    }

    /// A solid line through `(x[i], y[i])`.
    pub fn line(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(label, x, y, SeriesStyle::Line)
    }

    /// A dashed line through `(x[i], y[i])`.
    pub fn dashed(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(label, x, y, SeriesStyle::Dashed)
    }

    /// A solid line with a marker at each `(x[i], y[i])`.
    pub fn line_with_points(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(label, x, y, SeriesStyle::LineWithPoints)
    }

    /// Markers only at `(x[i], y[i])`.
    pub fn points(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Self::new(label, x, y, SeriesStyle::Points)
    }

    /// A profile over indices: the solid line `(i, values[i])` for
    /// `i = 0..values.len()`, e.g. a belief over states 0..199.
    pub fn profile(label: impl Into<String>, values: &[f64]) -> Self {
        let x = (0..values.len()).map(|i| i as f64).collect();
        Self::line(label, x, values.to_vec())
    }

    /// The same series with symmetric error half-widths `y_err[i]`.
    pub fn with_errors(mut self, y_err: Vec<f64>) -> Self {
        self.y_err = Some(y_err);
        self
    }

    /// The same data drawn in another style (e.g. a dashed profile for a
    /// reconstruction: `Series::profile(..).with_style(SeriesStyle::Dashed)`).
    pub fn with_style(mut self, style: SeriesStyle) -> Self {
        self.style = style;
        self
    }

    /// Checks that `x`, `y` and `y_err` agree in length and that error
    /// half-widths are not negative; `context` names the series for the user.
    fn validate(&self, context: &str) -> Result<()> {
        ensure!(
            self.x.len() == self.y.len(),
            "{context}: x has {} values but y has {}; give one x per y",
            self.x.len(),
            self.y.len()
        );
        if let Some(err) = &self.y_err {
            ensure!(
                err.len() == self.y.len(),
                "{context}: y_err has {} values but y has {}; give one error per point",
                err.len(),
                self.y.len()
            );
            if let Some(i) = err.iter().position(|e| *e < 0.0) {
                bail!(
                    "{context}: y_err[{i}] = {} is negative; error bars are half-widths and must be >= 0",
                    err[i]
                );
            }
        }
        Ok(())
    }
}

/// One set of axes: a title, axis labels and the series drawn on them.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Caption above the axes.
    pub title: String,
    /// Label of the horizontal axis.
    pub x_label: String,
    /// Label of the vertical axis.
    pub y_label: String,
    /// The data, drawn in order (later series on top), coloured by index.
    pub series: Vec<Series>,
    /// Logarithmic y axis: non-positive values are skipped and error bars
    /// are clamped at the bottom of the axis.
    pub log_y: bool,
    /// Fixed x range `(low, high)`; computed from the data (with a small
    /// margin) when `None`. Data outside is clipped.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range `(low, high)`; computed from the data and error bars
    /// (with a small margin) when `None`. Data outside is clipped.
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    /// An empty panel with linear axes and automatic ranges.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            log_y: false,
            x_range: None,
            y_range: None,
        }
    }

    /// The panel with one more series.
    pub fn series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// The panel with a logarithmic y axis.
    pub fn log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    /// The panel with a fixed x range.
    pub fn x_range(mut self, low: f64, high: f64) -> Self {
        self.x_range = Some((low, high));
        self
    }

    /// The panel with a fixed y range.
    pub fn y_range(mut self, low: f64, high: f64) -> Self {
        self.y_range = Some((low, high));
        self
    }

    /// Checks the series and the fixed ranges; `context` names the panel.
    fn validate(&self, context: &str) -> Result<()> {
        for (i, series) in self.series.iter().enumerate() {
            series.validate(&format!("{context}, series {i} ({:?})", series.label))?;
        }
        for (axis, range) in [("x_range", self.x_range), ("y_range", self.y_range)] {
            if let Some((low, high)) = range {
                ensure!(
                    low.is_finite() && high.is_finite() && low < high,
                    "{context}: {axis} ({low}, {high}) must be finite with low < high"
                );
            }
        }
        if let (true, Some((low, _))) = (self.log_y, self.y_range) {
            ensure!(
                low > 0.0,
                "{context}: y_range starts at {low} but a log axis needs a positive lower bound"
            );
        }
        Ok(())
    }
}

/// Default size of one panel in pixels (width, height).
pub const DEFAULT_PANEL_SIZE: (u32, u32) = (1000, 600);

/// Height in pixels of the band holding the figure title (absent when the
/// title is empty).
const TITLE_BAND: u32 = 56;

/// A titled grid of panels, filled row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title across the top; empty for none.
    pub title: String,
    /// The panels, row by row.
    pub panels: Vec<Panel>,
    /// Number of panels per row (at least 1).
    pub columns: usize,
    /// Size of each panel in pixels (width, height).
    pub panel_size: (u32, u32),
}

impl Figure {
    /// An empty figure with `columns` panels per row and the default panel size.
    pub fn new(title: impl Into<String>, columns: usize) -> Self {
        Self {
            title: title.into(),
            panels: Vec::new(),
            columns,
            panel_size: DEFAULT_PANEL_SIZE,
        }
    }

    /// The figure with one more panel.
    pub fn panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    /// The figure with another panel size in pixels.
    pub fn panel_size(mut self, width: u32, height: u32) -> Self {
        self.panel_size = (width, height);
        self
    }

    /// Number of panel rows: the panels divided by the columns, rounded up.
    fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.columns.max(1))
    }

    /// Size of the whole image in pixels (width, height): `columns` panels
    /// across (fewer if there are fewer panels), the rows below, and the
    /// title band when there is a title.
    pub fn pixel_size(&self) -> (u32, u32) {
        let across = self.columns.min(self.panels.len()).max(1);
        let band = if self.title.is_empty() { 0 } else { TITLE_BAND };
        (
            self.panel_size.0.saturating_mul(across as u32),
            self.panel_size
                .1
                .saturating_mul(self.rows() as u32)
                .saturating_add(band),
        )
    }

    /// Checks that there is something to draw and that every series is
    /// consistent, with an error naming the figure, panel and series.
    fn validate(&self) -> Result<()> {
        let name = format!("figure {:?}", self.title);
        ensure!(
            !self.panels.is_empty(),
            "{name} has no panels; add at least one with Figure::panel"
        );
        ensure!(self.columns >= 1, "{name}: columns must be at least 1");
        ensure!(
            self.panel_size.0 >= 200 && self.panel_size.1 >= 150,
            "{name}: panel size {:?} is too small to draw axes; use at least 200 x 150 pixels",
            self.panel_size
        );
        let (width, height) = self.pixel_size();
        ensure!(
            u64::from(width) * u64::from(height) <= 100_000_000,
            "{name}: the image would be {width} x {height} pixels; use fewer or smaller panels"
        );
        for (i, panel) in self.panels.iter().enumerate() {
            panel.validate(&format!("{name}, panel {i} ({:?})", panel.title))?;
        }
        Ok(())
    }

    /// Renders the figure to `<stem>.png` and `<stem>.svg` (the extensions
    /// are appended to `stem`'s file name), creating the parent directory if
    /// needed. Each file is written to a temporary file in the same directory
    /// and renamed into place, so a reader never sees a partial figure.
    ///
    /// Errors on an empty figure, mismatched series lengths, invalid ranges,
    /// an unwritable directory, or an unusable font override (plotters
    /// measures text with the font to lay out both formats, so neither file
    /// is written).
    pub fn save(&self, stem: &Path) -> Result<()> {
        self.validate()?;
        let png = with_suffix(stem, "png")?;
        let svg = with_suffix(stem, "svg")?;
        if let Some(dir) = png.parent().filter(|d| !d.as_os_str().is_empty()) {
            fs::create_dir_all(dir)
                .with_context(|| format!("cannot create directory {}", dir.display()))?;
        }
        font::ensure_registered()?;
        let svg_text = render::to_svg(self)?;
        crate::files::save_atomic(&svg, |tmp| {
            fs::write(tmp, &svg_text).with_context(|| format!("cannot write {}", tmp.display()))
        })?;
        crate::files::save_atomic(&png, |tmp| render::to_png(self, tmp))
    }
}

/// `stem` with `.ext` appended to its file name (`fig.5` becomes `fig.5.png`).
fn with_suffix(stem: &Path, ext: &str) -> Result<PathBuf> {
    let name = stem
        .file_name()
        .with_context(|| format!("{} does not name a file", stem.display()))?;
    let mut name = name.to_os_string();
    name.push(".");
    name.push(ext);
    Ok(stem.with_file_name(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The contents of every `<text>` element of an SVG document, trimmed.
    fn svg_texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|element| {
                let body = &element[element.find('>')? + 1..];
                Some(body[..body.find("</text>")?].trim().to_string())
            })
            .collect()
    }

    /// A fresh empty directory under the system temp dir, unique per test.
    fn temp_dir(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xtask-plot-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// Two panels: log-y with error bars (one lower bar crosses zero), and a
    /// linear one with NaN, infinite and non-positive values and an empty series.
    fn sample_figure() -> Figure {
        let bases: Vec<f64> = (1..=8).map(f64::from).collect();
        let pca: Vec<f64> = bases.iter().map(|b| 0.5 * (-0.4 * b).exp()).collect();
        let epca: Vec<f64> = bases.iter().map(|b| 0.2 * (-1.2 * b).exp()).collect();
        let err: Vec<f64> = pca.iter().map(|v| 0.3 * v).collect();
        let mut epca_err: Vec<f64> = epca.iter().map(|v| 0.5 * v).collect();
        epca_err[2] = 2.0 * epca[2];
        let log_panel = Panel::new("(a) KL divergence", "number of bases", "mean KL(b || r)")
            .series(Series::line_with_points("PCA", bases.clone(), pca).with_errors(err))
            .series(Series::line_with_points("E-PCA", bases, epca).with_errors(epca_err))
            .log_y();
        let belief: Vec<f64> = (0..200)
            .map(|s| match s {
                10 => f64::NAN,
                20 => f64::INFINITY,
                30 => -0.01,
                _ => (f64::from(s) / 20.0).sin(),
            })
            .collect();
        let profile_panel = Panel::new("(b) belief", "state index", "probability")
            .series(Series::profile("original belief", &belief))
            .series(Series::dashed(
                "reconstruction",
                vec![0.0, 199.0],
                vec![0.0, 0.5],
            ))
            .series(Series::points("nothing yet", vec![], vec![]));
        Figure::new("Sample figure", 2)
            .panel(log_panel)
            .panel(profile_panel)
    }

    #[test]
    fn save_writes_png_and_svg_with_labels() {
        let dir = temp_dir("save");
        let figure = sample_figure();
        let stem = dir.join("sample");
        figure.save(&stem).unwrap();

        let png = fs::read(dir.join("sample.png")).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        assert_eq!(&png[12..16], b"IHDR", "first chunk is IHDR");
        let width = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let height = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert_eq!((width, height), figure.pixel_size());
        assert_eq!((width, height), (2000, 600 + TITLE_BAND));

        let svg = fs::read_to_string(dir.join("sample.svg")).unwrap();
        assert!(svg.starts_with("<svg"), "SVG root element");
        let texts = svg_texts(&svg);
        for text in [
            "Sample figure",
            "number of bases",
            "mean KL(b || r)",
            "state index",
            "probability",
            "PCA",
            "E-PCA",
            "original belief",
            "reconstruction",
            "nothing yet",
        ] {
            assert!(
                texts.iter().any(|t| t == text),
                "SVG lacks text {text:?}: {texts:?}"
            );
        }
        let leftovers: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .filter(|n| n.to_string_lossy().contains(".tmp."))
            .collect();
        assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn single_series_panel_has_no_legend() {
        let figure =
            Figure::new("", 1).panel(Panel::new("only", "x axis", "y axis").series(Series::line(
                "lonely label",
                vec![0.0, 1.0],
                vec![1.0, 2.0],
            )));
        font::ensure_registered().unwrap();
        let svg = render::to_svg(&figure).unwrap();
        let texts = svg_texts(&svg);
        assert!(texts.iter().any(|t| t == "x axis") && texts.iter().any(|t| t == "y axis"));
        assert!(
            !texts.iter().any(|t| t == "lonely label"),
            "legend drawn for one series"
        );
        assert_eq!(figure.pixel_size(), DEFAULT_PANEL_SIZE);
    }

    #[test]
    fn pixel_size_follows_grid() {
        let panel = || Panel::new("p", "x", "y");
        let figure = Figure::new("t", 2)
            .panel(panel())
            .panel(panel())
            .panel(panel())
            .panel_size(400, 300);
        assert_eq!(figure.pixel_size(), (800, 600 + TITLE_BAND));
    }

    #[test]
    fn empty_figure_is_an_error() {
        let dir = temp_dir("empty");
        let err = Figure::new("nothing", 2).save(&dir.join("x")).unwrap_err();
        assert!(err.to_string().contains("has no panels"), "{err}");
        assert!(!dir.join("x.png").exists() && !dir.join("x.svg").exists());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn zero_columns_is_an_error() {
        let figure = Figure::new("f", 0).panel(Panel::new("p", "x", "y"));
        let err = figure.validate().unwrap_err();
        assert!(
            err.to_string().contains("columns must be at least 1"),
            "{err}"
        );
    }

    #[test]
    fn mismatched_lengths_are_errors() {
        let figure = |series| Figure::new("f", 1).panel(Panel::new("p", "x", "y").series(series));
        let err = figure(Series::line("s", vec![0.0, 1.0], vec![1.0]))
            .validate()
            .unwrap_err()
            .to_string();
        assert!(err.contains("x has 2 values but y has 1"), "{err}");
        assert!(err.contains("\"s\""), "error names the series: {err}");
        let err = figure(Series::line("s", vec![0.0, 1.0], vec![1.0, 2.0]).with_errors(vec![0.1]))
            .validate()
            .unwrap_err()
            .to_string();
        assert!(err.contains("y_err has 1 values but y has 2"), "{err}");
        let err = figure(Series::line("s", vec![0.0], vec![1.0]).with_errors(vec![-0.1]))
            .validate()
            .unwrap_err()
            .to_string();
        assert!(err.contains("negative"), "{err}");
    }

    #[test]
    fn bad_ranges_are_errors() {
        let figure = |panel| Figure::new("f", 1).panel(panel);
        let err = figure(Panel::new("p", "x", "y").x_range(1.0, 1.0))
            .validate()
            .unwrap_err();
        assert!(err.to_string().contains("low < high"), "{err}");
        let err = figure(Panel::new("p", "x", "y").log_y().y_range(0.0, 1.0))
            .validate()
            .unwrap_err();
        assert!(err.to_string().contains("positive lower bound"), "{err}");
        let err = figure(Panel::new("p", "x", "y").y_range(0.0, f64::NAN))
            .validate()
            .unwrap_err();
        assert!(err.to_string().contains("finite"), "{err}");
    }

    #[test]
    fn suffix_is_appended_not_replaced() {
        let p = with_suffix(Path::new("out/fig.5"), "png").unwrap();
        assert_eq!(p, Path::new("out/fig.5.png"));
        assert!(with_suffix(Path::new(".."), "png").is_err());
    }
}
