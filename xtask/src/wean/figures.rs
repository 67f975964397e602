//! Figures 12, 16 and 17 from the measured data.

use std::path::Path;

use anyhow::Result;
use belief_filter::BeliefSet;
use plotters::style::RGBColor;
use scenarios::heuristics::entropy;
use scenarios::maps::OccupancyMap;
use scenarios::nav::{CorridorNavigation, GridNavigation};
use scenarios::wean::CorridorEvaluation;

use crate::plot::map::{MapFigure, MapPanel, Marker};
use crate::plot::{Figure, Panel, Series};
use crate::wean::Measured;

const GOAL: RGBColor = RGBColor(44, 160, 44);
const START: RGBColor = RGBColor(31, 119, 180);
const PATH: RGBColor = RGBColor(255, 127, 14);

/// The belief Figure 12 shows: the first with at least two separated modes
/// (two cells ≥ 4 m apart each holding ≥ 10% of the mass), else the one of
/// median entropy.
pub fn example_index(beliefs: &BeliefSet) -> usize {
    let n = beliefs.len();
    let mut by_entropy: Vec<(f64, usize)> =
        (0..n).map(|j| (entropy(beliefs.belief(j)), j)).collect();
    by_entropy.sort_by(|a, b| a.0.total_cmp(&b.0));
    let median = by_entropy[n / 2].1;
    (0..n)
        .find(|&j| {
            let b = beliefs.belief(j);
            let strong: Vec<usize> = (0..b.len()).filter(|&s| b[s] >= 0.1).collect();
            strong.len() >= 2
                && strong
                    .iter()
                    .any(|&a| strong.iter().any(|&c| a.abs_diff(c) >= 4))
        })
        .unwrap_or(median)
}

/// Draws every figure into `out`.
pub fn draw_all(m: &Measured, out: &Path) -> Result<()> {
    fig12(m, out)?;
    fig16(m, out)?;
    fig17(m, out)
}

/// A belief over the grid's states as a per-cell layer of its map.
fn grid_layer(grid: &GridNavigation, belief: &[f64]) -> Vec<f64> {
    let map = grid.map();
    let mut layer = vec![0.0; map.n_cells()];
    for (s, &(x, y)) in grid.cells().cells().iter().enumerate() {
        layer[y * map.width() + x] += belief[s];
    }
    layer
}

fn fig12(m: &Measured, out: &Path) -> Result<()> {
    let ex = &m.example;
    let b = m.beliefs.belief(ex.index);
    MapFigure::new(
        format!(
            "Figure 12 (a, b): belief {} of {} on the {} x {} map at 1 m, and its reconstructions",
            ex.index,
            m.beliefs.len(),
            m.grid.map().width(),
            m.grid.map().height()
        ),
        1,
        1100,
    )
    .panel(MapPanel::new("(a) a sample belief", m.grid.map()).heat(grid_layer(&m.grid, b)))
    .panel(
        MapPanel::new(
            format!("(b) E-PCA reconstruction, {} bases", ex.bases),
            m.grid.map(),
        )
        .heat(grid_layer(&m.grid, &ex.epca)),
    )
    .panel(
        MapPanel::new(
            format!(
                "PCA reconstruction, {} bases (shifted non-negative)",
                ex.bases
            ),
            m.grid.map(),
        )
        .heat(grid_layer(&m.grid, &ex.pca)),
    )
    .save(&out.join("fig12"))?;

    let series = |method: &str, label: &str| {
        let rows: Vec<_> = m
            .compression
            .iter()
            .filter(|r| r.method == method)
            .collect();
        Series::line_with_points(
            label,
            rows.iter().map(|r| r.bases as f64).collect(),
            rows.iter().map(|r| r.mean_kl).collect(),
        )
        .with_errors(rows.iter().map(|r| r.std_kl).collect())
    };
    Figure::new(
        "Figure 12 (c): reconstruction error of the sample beliefs",
        1,
    )
    .panel(
        Panel::new(
            "(c) KL divergence vs bases",
            "number of bases",
            "mean KL(b || r)",
        )
        .series(series("pca", "PCA"))
        .series(series("epca", "E-PCA"))
        .log_y(),
    )
    .save(&out.join("fig12c"))
}

/// The corridor positions drawn at their cell centres, with time spread
/// across the corridor (`lane` metres per step) so back-and-forth shows.
fn trajectory(nav: &CorridorNavigation, positions: &[u32], lane: f64) -> Vec<(f64, f64)> {
    let map = nav.map();
    positions
        .iter()
        .enumerate()
        .map(|(t, &i)| {
            let (x, y) = nav.positions()[i as usize];
            let (cx, cy) = map.cell_centre(x, y);
            (cx, cy - 0.8 + lane * t as f64)
        })
        .collect()
}

fn corridor_layer(nav: &CorridorNavigation, belief: &[f64]) -> Vec<f64> {
    let map: &OccupancyMap = nav.map();
    let mut layer = vec![0.0; map.n_cells()];
    for (s, &p) in belief.iter().enumerate() {
        let (i, _) = nav.pose_of(s);
        let (x, y) = nav.positions()[i];
        layer[y * map.width() + x] += p;
    }
    layer
}

/// The E-PCA trial drawn in Figure 16: the first (in trial order) that
/// started at the first start, else trial 0.
pub fn shown_trial(nav: &CorridorNavigation, e: &CorridorEvaluation) -> usize {
    let first = nav.config().starts[0];
    let target = nav
        .positions()
        .iter()
        .enumerate()
        .min_by(|a, b| {
            let d = |&(x, y): &(usize, usize)| {
                let (cx, cy) = nav.map().cell_centre(x, y);
                (cx - first.x).hypot(cy - first.y)
            };
            d(a.1).total_cmp(&d(b.1))
        })
        .map(|(i, _)| i)
        .unwrap_or(0);
    e.trials
        .iter()
        .position(|t| (t.positions[0] as usize).abs_diff(target) <= 3)
        .unwrap_or(0)
}

fn fig16(m: &Measured, out: &Path) -> Result<()> {
    let nav = &m.corridor;
    let (gx, gy) = {
        let (x, y) = nav.positions()[nav.goal()];
        nav.map().cell_centre(x, y)
    };
    let goal = |label: &str| Marker {
        x: gx,
        y: gy,
        label: label.to_string(),
        color: GOAL,
    };
    let mut left = MapPanel::new("start conditions (b0, two modes) and the goal", nav.map())
        .heat(corridor_layer(nav, nav.pomdp().initial_belief()))
        .marker(goal("goal"));
    for (k, s) in nav.config().starts.iter().enumerate() {
        left = left.marker(Marker {
            x: s.x,
            y: s.y,
            label: format!("start {} facing {:?}", k + 1, s.facing).to_lowercase(),
            color: START,
        });
    }
    let mut fig = MapFigure::new(
        "Figure 16: the corridor problem and an E-PCA trajectory",
        1,
        1400,
    )
    .panel(left);
    if let Some(e) = m.policy.iter().find(|e| e.controller == "epca") {
        let k = shown_trial(nav, e);
        let t = &e.trials[k];
        let lane = 1.6 / t.positions.len().max(2) as f64;
        fig = fig.panel(
            MapPanel::new(
                format!(
                    "E-PCA trial {k}: {} motions, ended {:?} (time runs upward across the corridor)",
                    t.positions.len() - 1,
                    t.ending
                )
                .to_lowercase(),
                nav.map(),
            )
            .path(trajectory(nav, &t.positions, lane), PATH)
            .marker(goal("goal")),
        );
    }
    fig.save(&out.join("fig16"))
}

fn fig17(m: &Measured, out: &Path) -> Result<()> {
    let mut panel = Panel::new(
        format!(
            "mean reward with 95% CI, {} trials each (x: controller)",
            m.policy.first().map_or(0, |e| e.trials.len())
        ),
        m.policy
            .iter()
            .enumerate()
            .map(|(i, e)| format!("{}={}", i + 1, e.controller))
            .collect::<Vec<_>>()
            .join("  "),
        "mean reward",
    );
    for (i, e) in m.policy.iter().enumerate() {
        panel = panel.series(
            Series::points(
                e.controller.clone(),
                vec![(i + 1) as f64],
                vec![e.mean_reward],
            )
            .with_errors(vec![(e.ci95.1 - e.ci95.0) / 2.0]),
        );
    }
    Figure::new("Figure 17: policy performance on the corridor", 1)
        .panel(panel.x_range(0.5, m.policy.len() as f64 + 0.5))
        .save(&out.join("fig17"))
}
