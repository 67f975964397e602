//! The figure parts every map scenario draws alike: beliefs over the cell
//! grid as map layers, KL against bases, mean reward per controller.

use scenarios::nav::GridNavigation;
use scenarios::navigation::{Ending, NavEvaluation};

use super::{Measured, Scenario};
use crate::plot::{Panel, Series};

/// A belief over the grid's states as a per-cell layer of its map.
pub fn grid_layer(grid: &GridNavigation, belief: &[f64]) -> Vec<f64> {
    let map = grid.map();
    let mut layer = vec![0.0; map.n_cells()];
    for (s, &(x, y)) in grid.cells().cells().iter().enumerate() {
        layer[y * map.width() + x] += belief[s];
    }
    layer
}

/// How a trial ended, in words for a caption.
pub fn ending_words(ending: Ending) -> &'static str {
    match ending {
        Ending::Goal => "at the goal",
        Ending::WrongPlace => "in the wrong place",
        Ending::Undeclared => "undeclared",
    }
}

fn kl_series<S: Scenario>(m: &Measured<S>, method: &str, label: &str) -> Series {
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
}

/// Mean KL (± its standard deviation) against bases, PCA and E-PCA.
pub fn kl_panel<S: Scenario>(m: &Measured<S>, caption: &str) -> Panel {
    Panel::new(caption, "number of bases", "mean KL(b || r)")
        .series(kl_series(m, "pca", "PCA"))
        .series(kl_series(m, "epca", "E-PCA"))
        .log_y()
}

/// Mean reward with its 95% CI per controller at x = 1, 2, …; the legend
/// numbers each controller and says how many trials it ran (the Table-2
/// controllers run fewer). The caption stays short: a list of every
/// controller there ran off the figure's edge.
pub fn reward_panel(policy: &[NavEvaluation], caption: &str) -> Panel {
    let mut panel = Panel::new(caption, "controller (legend order)", "mean reward");
    for (i, e) in policy.iter().enumerate() {
        panel = panel.series(
            Series::points(
                format!("{} {} ({} trials)", i + 1, e.controller, e.trials.len()),
                vec![(i + 1) as f64],
                vec![e.mean_reward],
            )
            .with_errors(vec![(e.ci95.1 - e.ci95.0) / 2.0]),
        );
    }
    panel.x_range(0.5, policy.len() as f64 + 0.5)
}
