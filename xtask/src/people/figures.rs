//! Figures 19-23 of the people-finding reproduction.

use std::path::Path;

use anyhow::Result;
use plotters::style::RGBColor;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scenarios::maps::OccupancyMap;
use scenarios::people::PeopleFinding;

use super::{Frame, Measured, person_map};
use crate::plot::map::{MapFigure, MapPanel, Marker};
use crate::plot::{Figure, Panel, Series, SeriesStyle};

const GREY: RGBColor = RGBColor(110, 110, 110);
const BLACK: RGBColor = RGBColor(0, 0, 0);
const BLUE: RGBColor = RGBColor(30, 80, 220);

/// Particles per drawn belief.
const PARTICLES: usize = 600;

/// Draws every figure.
pub fn draw_all(m: &Measured, map: &OccupancyMap, out: &Path) -> Result<()> {
    let _ = map;
    fig19(m, out)?;
    trajectory(
        m,
        &m.trajectories.0,
        "fig20",
        "Figure 20: the MDP (maximum-likelihood) heuristic",
        out,
    )?;
    trajectory(
        m,
        &m.trajectories.1,
        "fig21",
        "Figure 21: the E-PCA controller, the same initial conditions",
        out,
    )?;
    fig22(m, out)?;
    fig23(m, out)
}

/// `PARTICLES` particles drawn from a belief over the person cells (seeded),
/// each at a uniform point of its cell, in metres.
fn particles(model: &PeopleFinding, belief: &[f64], seed: u64) -> Vec<(f64, f64)> {
    let n = model.n_cells();
    let total: f64 = belief[..n].iter().map(|p| p.max(0.0)).sum();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let r = person_map(model).resolution();
    let mut cumulative = Vec::with_capacity(n);
    let mut acc = 0.0;
    for &p in &belief[..n] {
        acc += p.max(0.0) / total;
        cumulative.push(acc);
    }
    (0..PARTICLES)
        .map(|_| {
            let u: f64 = rng.random();
            let s = cumulative.partition_point(|&c| c < u).min(n - 1);
            let (x, y) = model.layout().cell(s);
            (
                (x as f64 + rng.random::<f64>()) * r,
                (y as f64 + rng.random::<f64>()) * r,
            )
        })
        .collect()
}

fn fig19(m: &Measured, out: &Path) -> Result<()> {
    let (index, pca, epca) = &m.example;
    let map = person_map(&m.model);
    let b = m.beliefs.belief(*index);
    let c = &m.settings.compression;
    MapFigure::new(
        format!(
            "Figure 19: belief {index} of {} as particles, and its reconstructions",
            m.beliefs.len()
        ),
        1,
        1100,
    )
    .panel(MapPanel::new("(a) the belief", map).particles(particles(&m.model, b, 1), GREY))
    .panel(
        MapPanel::new(format!("(b) PCA, {} bases", c.pca_controller_bases), map)
            .particles(particles(&m.model, pca, 2), GREY),
    )
    .panel(
        MapPanel::new(format!("(c) E-PCA, {} bases", c.epca_controller_bases), map)
            .particles(particles(&m.model, epca, 3), GREY),
    )
    .save(&out.join("fig19"))
}

fn trajectory(m: &Measured, frames: &[Frame], stem: &str, title: &str, out: &Path) -> Result<()> {
    let map = person_map(&m.model);
    let layout = m.model.layout();
    let mut fig = MapFigure::new(
        format!(
            "{title} ({} steps; grey: belief particles, black: person, blue: robot)",
            frames.len().saturating_sub(1)
        ),
        2,
        700,
    );
    let panels = 6.min(frames.len());
    for k in 0..panels {
        let i = if panels == 1 {
            0
        } else {
            k * (frames.len() - 1) / (panels - 1)
        };
        let f = &frames[i];
        let robot = map.cell_centre(
            layout.cell(layout.nodes()[f.pose].cell).0,
            layout.cell(layout.nodes()[f.pose].cell).1,
        );
        let mut panel = MapPanel::new(format!("({}) step {i}", (b'a' + k as u8) as char), map)
            .particles(particles(&m.model, &f.belief, 10 + i as u64), GREY)
            .marker(Marker {
                x: robot.0,
                y: robot.1,
                label: "robot".into(),
                color: BLUE,
            });
        if f.person < m.model.n_cells() {
            let (x, y) = layout.cell(f.person);
            let p = map.cell_centre(x, y);
            panel = panel.marker(Marker {
                x: p.0,
                y: p.1,
                label: "person".into(),
                color: BLACK,
            });
        } else {
            panel = panel.marker(Marker {
                x: robot.0,
                y: robot.1 - 1.0,
                label: "found".into(),
                color: BLACK,
            });
        }
        fig = fig.panel(panel);
    }
    fig.save(&out.join(stem))
}

fn fig22(m: &Measured, out: &Path) -> Result<()> {
    let bound = m.policy.iter().find(|r| r.controller == "fully observable");
    let others: Vec<_> = m
        .policy
        .iter()
        .filter(|r| r.controller != "fully observable")
        .collect();
    let x: Vec<f64> = (1..=others.len()).map(|i| i as f64).collect();
    let names: Vec<String> = others
        .iter()
        .enumerate()
        .map(|(i, r)| format!("{} {}", i + 1, r.controller))
        .collect();
    let mut panel = Panel::new(
        names.join(", "),
        "controller",
        "steps to find (mean, 95% CI)",
    )
    .series(
        Series::new(
            "controllers",
            x.clone(),
            others.iter().map(|r| r.mean_time).collect(),
            SeriesStyle::Points,
        )
        .with_errors(others.iter().map(|r| (r.ci95.1 - r.ci95.0) / 2.0).collect()),
    )
    .x_range(0.5, others.len() as f64 + 0.5);
    if let Some(b) = bound {
        panel = panel.series(Series::line(
            "fully observable",
            vec![0.5, others.len() as f64 + 0.5],
            vec![b.mean_time; 2],
        ));
    }
    Figure::new(
        format!(
            "Figure 22: time to find the person, {} trials each",
            m.settings.policy.trials
        ),
        1,
    )
    .panel(panel)
    .save(&out.join("fig22"))
}

fn fig23(m: &Measured, out: &Path) -> Result<()> {
    let series = |method: &str, label: &str| {
        let rows: Vec<_> = m.fit_times.iter().filter(|r| r.method == method).collect();
        Series::line_with_points(
            label,
            rows.iter().map(|r| (r.states as f64).log10()).collect(),
            rows.iter().map(|r| r.seconds.max(1e-6)).collect(),
        )
    };
    Figure::new(
        format!(
            "Figure 23: fit time vs number of states, {} beliefs",
            m.beliefs.len()
        ),
        1,
    )
    .panel(
        Panel::new("fit time", "log10(number of states)", "seconds")
            .series(series(
                "epca",
                &format!("E-PCA, {} bases", m.settings.fit_time.epca_bases),
            ))
            .series(series(
                "pca",
                &format!("PCA, {} bases", m.settings.fit_time.pca_bases),
            ))
            .log_y(),
    )
    .save(&out.join("fig23"))
}
