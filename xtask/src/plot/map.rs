//! Occupancy maps drawn as figures: the grid's free, occupied and unknown
//! cells, a per-cell intensity (a belief), polylines (trajectories) and
//! labelled markers (places, starts, goals), saved as PNG and SVG.

use std::path::Path;

use anyhow::{Result, ensure};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use scenarios::maps::{CellClass, OccupancyMap};

use super::font::{FAMILY, ensure_registered};
use super::with_suffix;

const FREE: RGBColor = RGBColor(255, 255, 255);
const OCCUPIED: RGBColor = RGBColor(40, 40, 40);
const UNKNOWN: RGBColor = RGBColor(205, 205, 205);
const HEAT: RGBColor = RGBColor(200, 20, 20);
const TITLE_HEIGHT: u32 = 44;
const CAPTION_HEIGHT: u32 = 32;
const MARGIN: u32 = 12;

/// A labelled point on a map, in metres.
#[derive(Debug, Clone)]
pub struct Marker {
    /// x in metres.
    pub x: f64,
    /// y in metres.
    pub y: f64,
    /// Text drawn beside it (may be empty).
    pub label: String,
    /// Its colour.
    pub color: RGBColor,
}

/// One map panel.
#[derive(Debug, Clone)]
pub struct MapPanel {
    caption: String,
    map: OccupancyMap,
    heat: Option<Vec<f64>>,
    paths: Vec<(Vec<(f64, f64)>, RGBColor)>,
    markers: Vec<Marker>,
    particles: Vec<(Vec<(f64, f64)>, RGBColor)>,
}

impl MapPanel {
    /// A panel showing `map` (cells drawn by class).
    pub fn new(caption: impl Into<String>, map: &OccupancyMap) -> Self {
        Self {
            caption: caption.into(),
            map: map.clone(),
            heat: None,
            paths: Vec::new(),
            markers: Vec::new(),
            particles: Vec::new(),
        }
    }

    /// Shades each cell (`values[y * width + x]`, non-negative) in red by
    /// its share of the panel's largest value (square-root scale, so small
    /// modes stay visible).
    pub fn heat(mut self, values: Vec<f64>) -> Self {
        self.heat = Some(values);
        self
    }

    /// A polyline in metres.
    pub fn path(mut self, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        self.paths.push((points, color));
        self
    }

    /// Particles: small dots at points in metres (Figure 4's way of
    /// drawing a belief).
    pub fn particles(mut self, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        self.particles.push((points, color));
        self
    }

    /// A labelled marker.
    pub fn marker(mut self, marker: Marker) -> Self {
        self.markers.push(marker);
        self
    }
}

/// Map panels stacked in `columns` columns under a title.
#[derive(Debug, Clone)]
pub struct MapFigure {
    title: String,
    columns: usize,
    panel_width: u32,
    panels: Vec<MapPanel>,
}

impl MapFigure {
    /// An empty figure; each panel is `panel_width` pixels wide (its height follows the map).
    pub fn new(title: impl Into<String>, columns: usize, panel_width: u32) -> Self {
        Self {
            title: title.into(),
            columns: columns.max(1),
            panel_width,
            panels: Vec::new(),
        }
    }

    /// Adds a panel.
    pub fn panel(mut self, panel: MapPanel) -> Self {
        self.panels.push(panel);
        self
    }

    fn cell_pixels(&self) -> f64 {
        let widest = self.panels.iter().map(|p| p.map.width()).max().unwrap_or(1);
        (self.panel_width - 2 * MARGIN) as f64 / widest as f64
    }

    fn panel_height(&self) -> u32 {
        let tallest = self
            .panels
            .iter()
            .map(|p| p.map.height())
            .max()
            .unwrap_or(1);
        (tallest as f64 * self.cell_pixels()).ceil() as u32 + CAPTION_HEIGHT + 2 * MARGIN
    }

    fn size(&self) -> (u32, u32) {
        let rows = self.panels.len().div_ceil(self.columns) as u32;
        (
            self.panel_width * self.columns.min(self.panels.len()) as u32,
            TITLE_HEIGHT + rows * self.panel_height(),
        )
    }

    /// Writes `<stem>.png` and `<stem>.svg` (each atomically).
    pub fn save(&self, stem: &Path) -> Result<()> {
        ensure!(!self.panels.is_empty(), "a map figure needs a panel");
        for p in &self.panels {
            if let Some(h) = &p.heat {
                ensure!(
                    h.len() == p.map.n_cells() && h.iter().all(|v| v.is_finite() && *v >= 0.0),
                    "panel {:?}: the heat layer needs {} finite non-negative values",
                    p.caption,
                    p.map.n_cells()
                );
            }
        }
        ensure_registered()?;
        let (png, svg) = (with_suffix(stem, "png")?, with_suffix(stem, "svg")?);
        if let Some(dir) = png.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let size = self.size();
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
            self.draw(&root)?;
            root.present()
                .map_err(|e| anyhow::anyhow!("cannot draw the SVG: {e}"))?;
        }
        crate::files::save_atomic(&svg, |tmp| Ok(std::fs::write(tmp, &text)?))?;
        crate::files::save_atomic(&png, |tmp| {
            let root = BitMapBackend::new(tmp, size).into_drawing_area();
            self.draw(&root)?;
            root.present()
                .map_err(|e| anyhow::anyhow!("cannot write the PNG: {e}"))?;
            Ok(())
        })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("drawing failed: {e}");
        root.fill(&WHITE).map_err(err)?;
        let centre = Pos::new(HPos::Center, VPos::Center);
        let title = TextStyle::from((FAMILY, 21.0).into_font()).pos(centre);
        root.draw(&Text::new(
            self.title.clone(),
            (self.size().0 as i32 / 2, TITLE_HEIGHT as i32 / 2),
            title,
        ))
        .map_err(err)?;
        let cell = self.cell_pixels();
        for (k, p) in self.panels.iter().enumerate() {
            let x0 = (k % self.columns) as u32 * self.panel_width + MARGIN;
            let y0 = TITLE_HEIGHT + (k / self.columns) as u32 * self.panel_height();
            let caption =
                TextStyle::from((FAMILY, 17.0).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
            root.draw(&Text::new(
                p.caption.clone(),
                (x0 as i32, (y0 + CAPTION_HEIGHT / 2) as i32),
                caption,
            ))
            .map_err(err)?;
            let top = (y0 + CAPTION_HEIGHT + MARGIN) as f64;
            let (w, h) = (p.map.width(), p.map.height());
            let to_px = |mx: f64, my: f64| {
                let r = p.map.resolution();
                (
                    (x0 as f64 + mx / r * cell).round() as i32,
                    (top + (h as f64 - my / r) * cell).round() as i32,
                )
            };
            let max_heat = p
                .heat
                .as_ref()
                .map(|v| v.iter().copied().fold(0.0, f64::max))
                .unwrap_or(0.0);
            for y in 0..h {
                for x in 0..w {
                    let base = match p.map.class(x as i64, y as i64) {
                        CellClass::Free => FREE,
                        CellClass::Occupied => OCCUPIED,
                        CellClass::Unknown => UNKNOWN,
                    };
                    let colour = match &p.heat {
                        Some(v) if max_heat > 0.0 && v[y * w + x] > 0.0 => {
                            blend(base, HEAT, (v[y * w + x] / max_heat).sqrt())
                        }
                        _ => base,
                    };
                    let r = p.map.resolution();
                    let a = to_px(x as f64 * r, (y + 1) as f64 * r);
                    let b = to_px((x + 1) as f64 * r, y as f64 * r);
                    root.draw(&Rectangle::new([a, b], colour.filled()))
                        .map_err(err)?;
                }
            }
            for (points, colour) in &p.particles {
                for &(x, y) in points {
                    root.draw(&Circle::new(to_px(x, y), 2, colour.filled()))
                        .map_err(err)?;
                }
            }
            for (points, colour) in &p.paths {
                let px: Vec<(i32, i32)> = points.iter().map(|&(x, y)| to_px(x, y)).collect();
                root.draw(&PathElement::new(px, colour.stroke_width(3)))
                    .map_err(err)?;
            }
            for m in &p.markers {
                let at = to_px(m.x, m.y);
                root.draw(&Circle::new(at, 6, m.color.filled()))
                    .map_err(err)?;
                if !m.label.is_empty() {
                    // Above right of the marker, or below left of it where the text
                    // (about 8 px a character at 15 px) would leave the map's panel.
                    let right_edge = (x0 as f64 + w as f64 * cell).round() as i32;
                    let fits_right = at.0 + 8 + 8 * m.label.chars().count() as i32 <= right_edge;
                    let (h, v, x, y) = if fits_right {
                        (HPos::Left, VPos::Bottom, at.0 + 8, at.1 - 6)
                    } else {
                        (HPos::Right, VPos::Top, at.0 - 8, at.1 + 6)
                    };
                    let style = TextStyle::from((FAMILY, 15.0).into_font())
                        .color(&m.color)
                        .pos(Pos::new(h, v));
                    root.draw(&Text::new(m.label.clone(), (x, y), style))
                        .map_err(err)?;
                }
            }
        }
        Ok(())
    }
}

/// `base` moved toward `toward` by `t` in [0, 1].
fn blend(base: RGBColor, toward: RGBColor, t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
    RGBColor(
        mix(base.0, toward.0),
        mix(base.1, toward.1),
        mix(base.2, toward.2),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn room() -> OccupancyMap {
        OccupancyMap::new(3, 2, 1.0, vec![0.0, 1.0, -1.0, 0.0, 0.0, 0.0]).unwrap()
    }

    #[test]
    fn a_heat_layer_of_the_wrong_size_or_sign_is_an_error() {
        let stem = std::env::temp_dir().join(format!("xtask-map-{}", std::process::id()));
        let short = MapFigure::new("t", 1, 200).panel(MapPanel::new("p", &room()).heat(vec![1.0]));
        assert!(short.save(&stem).is_err());
        let negative = MapFigure::new("t", 1, 200)
            .panel(MapPanel::new("p", &room()).heat(vec![0.0, -1.0, 0.0, 0.0, 0.0, 0.0]));
        assert!(negative.save(&stem).is_err());
        assert!(MapFigure::new("t", 1, 200).save(&stem).is_err(), "no panel");
    }

    #[test]
    fn the_figure_is_as_wide_as_its_columns_and_as_tall_as_its_rows() {
        let fig = MapFigure::new("t", 2, 300)
            .panel(MapPanel::new("a", &room()))
            .panel(MapPanel::new("b", &room()))
            .panel(MapPanel::new("c", &room()));
        let (w, h) = fig.size();
        assert_eq!(w, 600);
        assert_eq!(h, TITLE_HEIGHT + 2 * fig.panel_height());
        assert_eq!(blend(FREE, HEAT, 1.0), HEAT);
        assert_eq!(blend(FREE, HEAT, 0.0), FREE);
    }
}
