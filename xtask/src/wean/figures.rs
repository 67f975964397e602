//! Figures 12, 16 and 17 from the measured data.

use std::path::Path;

use anyhow::Result;
use belief_filter::BeliefSet;
use plotters::style::RGBColor;
use scenarios::heuristics::entropy;
use scenarios::maps::OccupancyMap;
use scenarios::nav::{CorridorNavigation, GridNavigation};
use scenarios::navigation::NavEvaluation;

use crate::mapnav::figures::{ending_words, grid_layer, kl_panel, reward_panel};
use crate::plot::Figure;
use crate::plot::map::{MapFigure, MapPanel, Marker};
use crate::wean::Measured;

const GOAL: RGBColor = RGBColor(44, 160, 44);
const START: RGBColor = RGBColor(31, 119, 180);
const PATH: RGBColor = RGBColor(255, 127, 14);

/// The belief Figure 12 shows: the first with at least two separated modes
/// (two cells ≥ 4 m apart each holding ≥ 10% of the mass), else the one of
/// median entropy.
pub fn example_index(_grid: &GridNavigation, beliefs: &BeliefSet) -> usize {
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

    Figure::new(
        "Figure 12 (c): reconstruction error of the sample beliefs",
        1,
    )
    .panel(kl_panel(m, "(c) KL divergence vs bases"))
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
pub fn shown_trial(nav: &CorridorNavigation, e: &NavEvaluation) -> usize {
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
    let nav = &m.model;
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
    // The headings go in the caption: a long label beside start 1 ran over
    // the goal's, 2 m away.
    let headings = nav
        .config()
        .starts
        .iter()
        .enumerate()
        .map(|(k, s)| format!("start {} facing {:?}", k + 1, s.facing).to_lowercase())
        .collect::<Vec<_>>()
        .join(", ");
    let mut left = MapPanel::new(
        format!("start conditions (b0, two modes: {headings}) and the goal"),
        nav.map(),
    )
    .heat(corridor_layer(nav, nav.pomdp().initial_belief()))
    .marker(goal("goal"));
    for (k, s) in nav.config().starts.iter().enumerate() {
        left = left.marker(Marker {
            x: s.x,
            y: s.y,
            label: format!("start {}", k + 1),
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
                    "E-PCA trial {k}: {} motions, ended {} (time runs upward across the corridor)",
                    t.positions.len() - 1,
                    ending_words(t.ending)
                ),
                nav.map(),
            )
            .path(trajectory(nav, &t.positions, lane), PATH)
            .marker(goal("goal")),
        );
    }
    fig.save(&out.join("fig16"))
}

fn fig17(m: &Measured, out: &Path) -> Result<()> {
    Figure::new("Figure 17: policy performance on the corridor", 1)
        .panel(reward_panel(&m.policy, "mean reward with 95% CI"))
        .save(&out.join("fig17"))
}
