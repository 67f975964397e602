//! Drawing a [`Figure`] with plotters, onto an SVG string or a PNG file.

use super::font::FAMILY;
use super::geometry::{self, Axes, Corner};
use super::log_axis::LogAxis;
use super::{Figure, Panel, Series, SeriesStyle, TITLE_BAND};
use anyhow::{Context, Result};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{Ranged, ValueFormatter};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// Series colours by index within a panel (Tableau 10: distinct, colour-blind
/// tolerant, readable on white).
const PALETTE: [RGBColor; 10] = [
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

/// Font sizes as the height of an em in pixels (what an SVG viewer calls
/// `font-size`): figure title, panel title, axis labels, tick labels, legend.
const TITLE_FONT: f64 = 26.0;
const CAPTION_FONT: f64 = 22.0;
const AXIS_FONT: f64 = 18.0;
const TICK_FONT: f64 = 15.0;
const LEGEND_FONT: f64 = 16.0;

/// plotters divides a requested font size by this to get the em height.
const PLOTTERS_SIZE_PER_EM: f64 = 1.24;

/// The sans-serif font with an em of `em_px` pixels.
fn font(em_px: f64) -> FontDesc<'static> {
    (FAMILY, em_px * PLOTTERS_SIZE_PER_EM).into_font()
}

/// Stroke widths and marker sizes in pixels.
const LINE_WIDTH: u32 = 3;
const MARKER_RADIUS: i32 = 5;
const ERROR_BAR_WIDTH: u32 = 2;
const CAP_HALF_WIDTH: i32 = 7;
const DASH: u32 = 12;
const DASH_GAP: u32 = 7;

/// The figure as an SVG document (text stays text); the font must already
/// be registered, as plotters measures text to lay out the axes and legend.
pub(super) fn to_svg(figure: &Figure) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, figure.pixel_size()).into_drawing_area();
        draw_figure(&root, figure)?;
        root.present().context("cannot finish the SVG")?;
    }
    Ok(svg)
}

/// The figure as a PNG at `path` (whose extension must be `png`); the font
/// must already be registered.
pub(super) fn to_png(figure: &Figure, path: &Path) -> Result<()> {
    let root = BitMapBackend::new(path, figure.pixel_size()).into_drawing_area();
    draw_figure(&root, figure)?;
    root.present()
        .with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}

/// White background, the title band, then the panels in a grid, row by row.
fn draw_figure<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, figure: &Figure) -> Result<()>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let body = if figure.title.is_empty() {
        root.clone()
    } else {
        let (band, body) = root.split_vertically(TITLE_BAND);
        let (width, height) = band.dim_in_pixel();
        let style = TextStyle::from(font(TITLE_FONT)).pos(Pos::new(HPos::Center, VPos::Center));
        band.draw(&Text::new(
            figure.title.clone(),
            ((width / 2) as i32, (height / 2) as i32),
            style,
        ))?;
        body
    };
    let columns = figure.columns.min(figure.panels.len()).max(1);
    let areas = body.split_evenly((figure.rows(), columns));
    for (index, (panel, area)) in figure.panels.iter().zip(&areas).enumerate() {
        draw_panel(area, panel).with_context(|| format!("cannot draw panel {index}"))?;
    }
    Ok(())
}

/// Space around a panel's axes, and the strips for tick and axis labels.
const PANEL_MARGIN: u32 = 18;
const X_LABEL_AREA: u32 = 70;
const Y_LABEL_AREA: u32 = 100;

/// Light grid lines between two labelled ones, at most.
const LIGHT_LINES: usize = 4;

/// Legend box padding and the width left for each entry's glyph.
const LEGEND_MARGIN: u32 = 14;
const LEGEND_GLYPH_AREA: u32 = 36;

/// One panel: caption, axes on linear or log y, its series, then the
/// legend when there is more than one series.
fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let mut axes = Axes::for_panel(panel);
    let legend = if panel.series.len() > 1 {
        let size = legend_fraction(area, panel)?;
        let obstacles = legend_obstacles(panel, &axes);
        Some(axes.place_legend(&obstacles, size, panel.y_range.is_none()))
    } else {
        None
    };
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(PANEL_MARGIN)
        .x_label_area_size(X_LABEL_AREA)
        .y_label_area_size(Y_LABEL_AREA);
    if !panel.title.is_empty() {
        builder.caption(&panel.title, font(CAPTION_FONT));
    }
    let x = axes.x.0..axes.x.1;
    let x_ticks = geometry::linear_ticks(axes.x);
    if axes.log_y {
        let mut chart = builder.build_cartesian_2d(x, LogAxis::new(axes.y.0, axes.y.1))?;
        draw_contents(
            &mut chart,
            panel,
            &axes,
            legend,
            &x_ticks,
            &geometry::log_ticks,
        )
    } else {
        let y_ticks = geometry::linear_ticks(axes.y);
        let mut chart = builder.build_cartesian_2d(x, axes.y.0..axes.y.1)?;
        draw_contents(&mut chart, panel, &axes, legend, &x_ticks, &y_ticks)
    }
}

/// The legend box of `panel` as a fraction (width, height) of the plotting
/// area of `area`, measured as plotters will lay it out.
fn legend_fraction<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(f64, f64)> {
    let style = TextStyle::from(font(LEGEND_FONT));
    let mut text = MultiLineText::<(i32, i32), &str>::new((0, 0), &style);
    for series in &panel.series {
        text.push_line(series.label.as_str());
    }
    let (text_w, text_h) = text
        .estimate_dimension()
        .map_err(|e| anyhow::anyhow!("cannot measure the legend text: {e:?}"))?;
    let width = text_w as f64 + f64::from(LEGEND_GLYPH_AREA + 2 * LEGEND_MARGIN);
    let height = text_h as f64 + f64::from(2 * LEGEND_MARGIN);
    let caption = if panel.title.is_empty() {
        0.0
    } else {
        CAPTION_FONT + 10.0
    };
    let (w, h) = area.dim_in_pixel();
    let plot_w = f64::from(w) - f64::from(2 * PANEL_MARGIN + Y_LABEL_AREA);
    let plot_h = f64::from(h) - f64::from(2 * PANEL_MARGIN + X_LABEL_AREA) - caption;
    Ok((width / plot_w.max(1.0), height / plot_h.max(1.0)))
}

/// Grid, axis labels, series and the legend (at `legend`, if any), on a
/// chart whose y coordinate is linear or logarithmic.
fn draw_contents<'a, DB, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
    panel: &Panel,
    axes: &Axes,
    legend: Option<Corner>,
    x_ticks: &dyn Fn(&f64) -> String,
    y_ticks: &dyn Fn(&f64) -> String,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    Y: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let mut mesh = chart.configure_mesh();
    if let Some(count) = geometry::integer_ticks(panel, axes) {
        mesh.x_labels(count);
    }
    mesh.x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(x_ticks)
        .y_label_formatter(y_ticks)
        .label_style(font(TICK_FONT))
        .axis_desc_style(font(AXIS_FONT))
        .max_light_lines(LIGHT_LINES)
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(240, 240, 240))
        .axis_style(BLACK.stroke_width(1))
        .draw()?;
    for (index, series) in panel.series.iter().enumerate() {
        let color = PALETTE[index % PALETTE.len()];
        if legend.is_some() {
            add_legend_entry(chart, series, color)?;
        }
        draw_series(chart, series, axes, color)?;
    }
    if let Some(corner) = legend {
        chart
            .configure_series_labels()
            .position(label_position(corner))
            .label_font(font(LEGEND_FONT))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .margin(LEGEND_MARGIN)
            .legend_area_size(LEGEND_GLYPH_AREA)
            .draw()?;
    }
    Ok(())
}

/// Registers `series` in the legend with a glyph matching its style.
fn add_legend_entry<'a, DB, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
    series: &Series,
    color: RGBColor,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    Y: Ranged<ValueType = f64>,
{
    let stroke = color.stroke_width(LINE_WIDTH);
    let anchor = chart.draw_series(std::iter::empty::<PathElement<(f64, f64)>>())?;
    anchor.label(series.label.as_str());
    match series.style {
        SeriesStyle::Line => {
            anchor.legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 26, y)], stroke));
        }
        SeriesStyle::Dashed => {
            anchor.legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (9, 0)], stroke)
                    + PathElement::new(vec![(17, 0), (26, 0)], stroke)
            });
        }
        SeriesStyle::LineWithPoints => {
            anchor.legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (26, 0)], stroke)
                    + Circle::new((13, 0), MARKER_RADIUS, color.filled())
            });
        }
        SeriesStyle::Points => {
            anchor.legend(move |(x, y)| Circle::new((x + 13, y), MARKER_RADIUS, color.filled()));
        }
    }
    Ok(())
}

/// The lines (broken at undrawable points, clipped to the axes), the error
/// bars, then the markers of one series.
fn draw_series<'a, DB, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, Y>>,
    series: &Series,
    axes: &Axes,
    color: RGBColor,
) -> Result<()>
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    Y: Ranged<ValueType = f64>,
{
    let stroke = color.stroke_width(LINE_WIDTH);
    let run_parts = || {
        geometry::runs(series, |x, y| axes.drawable(x, y))
            .into_iter()
            .flat_map(|run| axes.clip_polyline(&run))
    };
    match series.style {
        SeriesStyle::Line | SeriesStyle::LineWithPoints => {
            for part in run_parts() {
                chart.draw_series(LineSeries::new(part, stroke))?;
            }
        }
        SeriesStyle::Dashed => {
            for part in run_parts() {
                chart.draw_series(DashedLineSeries::new(part, DASH, DASH_GAP, stroke))?;
            }
        }
        SeriesStyle::Points => {}
    }
    if let Some(errors) = &series.y_err {
        let bar = color.stroke_width(ERROR_BAR_WIDTH);
        let spans =
            (0..series.y.len()).filter_map(|i| axes.error_bar(series.x[i], series.y[i], errors[i]));
        for span in spans {
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(span.x, span.low), (span.x, span.high)],
                bar,
            )))?;
            let caps = [(span.low, span.low_cut), (span.high, span.high_cut)];
            for (y, cut) in caps {
                if !cut {
                    chart.draw_series(std::iter::once(
                        EmptyElement::at((span.x, y))
                            + PathElement::new(
                                vec![(-CAP_HALF_WIDTH, 0), (CAP_HALF_WIDTH, 0)],
                                bar,
                            ),
                    ))?;
                }
            }
        }
    }
    if matches!(
        series.style,
        SeriesStyle::LineWithPoints | SeriesStyle::Points
    ) {
        let inside = series
            .x
            .iter()
            .zip(&series.y)
            .map(|(&x, &y)| (x, y))
            .filter(|&p| axes.contains(p));
        chart.draw_series(inside.map(|p| Circle::new(p, MARKER_RADIUS, color.filled())))?;
    }
    Ok(())
}

/// Points the legend should not cover: the drawable points of every
/// series, points along each line segment, and the ends of error bars.
fn legend_obstacles(panel: &Panel, axes: &Axes) -> Vec<(f64, f64)> {
    const STEPS: u32 = 8;
    let mut points = Vec::new();
    for series in &panel.series {
        for run in geometry::runs(series, |x, y| axes.drawable(x, y)) {
            points.extend_from_slice(&run);
            if series.style == SeriesStyle::Points {
                continue;
            }
            for pair in run.windows(2) {
                let ((x0, y0), (x1, y1)) = (pair[0], pair[1]);
                points.extend((1..STEPS).map(|k| {
                    let t = f64::from(k) / f64::from(STEPS);
                    let y = if axes.log_y {
                        y0 * (y1 / y0).powf(t)
                    } else {
                        y0 + t * (y1 - y0)
                    };
                    (x0 + t * (x1 - x0), y)
                }));
            }
        }
        if let Some(errors) = &series.y_err {
            let ends = (0..series.y.len())
                .filter_map(|i| axes.error_bar(series.x[i], series.y[i], errors[i]))
                .flat_map(|bar| [(bar.x, bar.low), (bar.x, bar.high)]);
            points.extend(ends);
        }
    }
    points
}

/// The plotters legend position for a corner.
fn label_position(corner: Corner) -> SeriesLabelPosition {
    match corner {
        Corner::UpperRight => SeriesLabelPosition::UpperRight,
        Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
        Corner::LowerRight => SeriesLabelPosition::LowerRight,
        Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
    }
}
