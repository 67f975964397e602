//! Figures 2, 4, 13 and 18 from the measured data.

use std::path::Path;

use anyhow::Result;
use plotters::style::RGBColor;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scenarios::nav::{GridNavigation, HeadedNavigation};
use scenarios::navigation::{NavTrial, PARTICLE_EVERY};

use crate::longwood::Measured;
use crate::mapnav::figures::{ending_words, grid_layer, kl_panel, reward_panel};
use crate::plot::Figure;
use crate::plot::map::{MapFigure, MapPanel, Marker};

const GOAL: RGBColor = RGBColor(44, 160, 44);
const START: RGBColor = RGBColor(31, 119, 180);
const PATH: RGBColor = RGBColor(255, 127, 14);
const PARTICLE: RGBColor = RGBColor(20, 20, 160);

/// Particles drawn from a belief over the grid's states, each jittered
/// uniformly inside its cell (Figure 4's drawing).
fn grid_particles(grid: &GridNavigation, belief: &[f64], n: usize, seed: u64) -> Vec<(f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let map = grid.map();
    let r = map.resolution();
    let mut cdf = Vec::with_capacity(belief.len());
    let mut total = 0.0;
    for &p in belief {
        total += p;
        cdf.push(total);
    }
    (0..n)
        .map(|_| {
            let u = rng.random::<f64>() * total;
            let s = cdf.partition_point(|&c| c < u).min(belief.len() - 1);
            let (x, y) = grid.cells().cells()[s];
            let (cx, cy) = map.cell_centre(x, y);
            (
                cx + (rng.random::<f64>() - 0.5) * r,
                cy + (rng.random::<f64>() - 0.5) * r,
            )
        })
        .collect()
}

/// A belief over poses as a per-cell layer (headings summed).
fn headed_layer(nav: &HeadedNavigation, belief: &[f64]) -> Vec<f64> {
    let map = nav.map();
    let mut layer = vec![0.0; map.n_cells()];
    for (s, &p) in belief.iter().enumerate() {
        let (x, y) = nav.cell_of(s);
        layer[y * map.width() + x] += p;
    }
    layer
}

/// The centre of the cell of state `s`.
fn centre(nav: &HeadedNavigation, s: u32) -> (f64, f64) {
    let (x, y) = nav.cell_of(s as usize);
    nav.map().cell_centre(x, y)
}

/// The centre of cell number `i` (a trial's place).
fn place_centre(nav: &HeadedNavigation, i: u32) -> (f64, f64) {
    let (x, y) = nav.cells().cells()[i as usize];
    nav.map().cell_centre(x, y)
}

/// A trial's true path, and its particle snapshots jittered inside their cells.
fn trial_panel(nav: &HeadedNavigation, caption: String, t: &NavTrial) -> MapPanel {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let r = nav.map().resolution();
    let mut dots = Vec::new();
    for (_, states) in &t.particles {
        for &s in states {
            let (cx, cy) = centre(nav, s);
            dots.push((
                cx + (rng.random::<f64>() - 0.5) * 0.8 * r,
                cy + (rng.random::<f64>() - 0.5) * 0.8 * r,
            ));
        }
    }
    let [gx, gy] = nav.config().goal;
    MapPanel::new(caption, nav.map())
        .particles(dots, PARTICLE)
        .path(
            t.positions.iter().map(|&i| place_centre(nav, i)).collect(),
            PATH,
        )
        .marker(Marker {
            x: gx,
            y: gy,
            label: "goal".into(),
            color: GOAL,
        })
}

fn describe(t: &NavTrial) -> String {
    format!(
        "{} motions, ended {}, {:.1} m from the goal",
        t.motions(),
        ending_words(t.ending),
        t.goal_distance
    )
    .to_lowercase()
}

/// Draws every figure into `out`.
pub fn draw_all(m: &Measured, out: &Path) -> Result<()> {
    fig02(m, out)?;
    fig04(m, out)?;
    fig13(m, out)?;
    fig18(m, out)
}

fn fig02(m: &Measured, out: &Path) -> Result<()> {
    let mut fig = MapFigure::new(
        format!(
            "Figure 2: trial 0 (the same start) for the conventional planner and E-PCA; \
             particles every {} steps",
            PARTICLE_EVERY
        ),
        2,
        900,
    );
    for (name, label) in [
        ("ml", "(a) conventional (MDP on the most likely state)"),
        ("epca", "(b) E-PCA, 6 bases"),
    ] {
        if let Some(t) = m
            .policy
            .iter()
            .find(|e| e.controller == name)
            .and_then(|e| e.trials.first())
        {
            fig = fig.panel(trial_panel(
                &m.model,
                format!("{label}: {}", describe(t)),
                t,
            ));
        }
    }
    fig.save(&out.join("fig02"))
}

fn fig04(m: &Measured, out: &Path) -> Result<()> {
    let f = &m.extra;
    MapFigure::new(
        format!(
            "Figure 4: 500 particles of two beliefs; KL after {}-basis E-PCA reconstruction",
            f.bases
        ),
        2,
        900,
    )
    .panel(
        MapPanel::new(
            format!(
                "(a) sample belief {}: compact, unimodal; KL {:.4}",
                f.compact_index, f.compact_kl
            ),
            m.grid.map(),
        )
        .particles(grid_particles(&m.grid, &f.compact, 500, 1), PARTICLE),
    )
    .panel(
        MapPanel::new(
            format!(
                "(b) {} random modes of sigma {} m: spread, implausible; KL {:.4}",
                f.spread_modes, f.spread_sigma, f.spread_kl
            ),
            m.grid.map(),
        )
        .particles(grid_particles(&m.grid, &f.spread, 500, 2), PARTICLE),
    )
    .save(&out.join("fig04"))
}

fn fig13(m: &Measured, out: &Path) -> Result<()> {
    let ex = &m.example;
    let b = m.beliefs.belief(ex.index);
    MapFigure::new(
        format!(
            "Figure 13 (a, b): belief {} of {} on the {} x {} map at {} m, and its reconstruction",
            ex.index,
            m.beliefs.len(),
            m.grid.map().width(),
            m.grid.map().height(),
            m.grid.map().resolution()
        ),
        2,
        900,
    )
    .panel(MapPanel::new("(a) a sample belief", m.grid.map()).heat(grid_layer(&m.grid, b)))
    .panel(
        MapPanel::new(
            format!("(b) E-PCA reconstruction, {} bases", ex.bases),
            m.grid.map(),
        )
        .heat(grid_layer(&m.grid, &ex.epca)),
    )
    .save(&out.join("fig13"))?;
    Figure::new(
        "Figure 13 (c): reconstruction error of the sample beliefs",
        1,
    )
    .panel(kl_panel(m, "(c) KL divergence vs bases"))
    .save(&out.join("fig13c"))
}

fn fig18(m: &Measured, out: &Path) -> Result<()> {
    let nav = &m.model;
    let [gx, gy] = nav.config().goal;
    let mut problem = MapPanel::new(
        "(a) the problem: b0 (two modes: number, heading) and the goal",
        nav.map(),
    )
    .heat(headed_layer(nav, nav.pomdp().initial_belief()))
    .marker(Marker {
        x: gx,
        y: gy,
        label: "goal".into(),
        color: GOAL,
    });
    for (k, s) in nav.config().starts.iter().enumerate() {
        problem = problem.marker(Marker {
            x: s.x,
            y: s.y,
            // Short: the two modes are a few metres apart.
            label: format!("{} {:?}", k + 1, s.facing).to_lowercase(),
            color: START,
        });
    }
    let mut fig = MapFigure::new(
        "Figure 18 (a, c): the Longwood problem and an E-PCA trajectory",
        2,
        900,
    )
    .panel(problem);
    if let Some(t) = m
        .policy
        .iter()
        .find(|e| e.controller == "epca")
        .and_then(|e| e.trials.first())
    {
        fig = fig.panel(trial_panel(
            nav,
            format!("(c) E-PCA trial 0: {}", describe(t)),
            t,
        ));
    }
    fig.save(&out.join("fig18"))?;

    Figure::new(
        "Figure 18 (b, d): reconstruction error and policy performance",
        2,
    )
    .panel(kl_panel(m, "(b) KL vs bases (the Figure 13 beliefs)"))
    .panel(reward_panel(&m.policy, "(d) mean reward with 95% CI"))
    .save(&out.join("fig18bd"))
}
