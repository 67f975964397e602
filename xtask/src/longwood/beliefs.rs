//! The beliefs the Longwood figures show: Figure 13's sample belief and
//! Figure 4's compact and spread beliefs with their reconstruction errors.

use anyhow::Result;
use belief_filter::BeliefSet;
use epca::{Distributions, FittedModel, reconstruction_errors};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scenarios::heuristics::entropy;
use scenarios::mdp::argmax;
use scenarios::nav::GridNavigation;
use serde::{Deserialize, Serialize};

/// Figure 4: (a) a compact unimodal belief from the sample, (b) a spread
/// multimodal one drawn at random, and the mean KL of each after
/// projection onto the E-PCA model with `bases` bases and reconstruction.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Figure4 {
    /// Index of (a) in `beliefs.csv`.
    pub compact_index: usize,
    /// (a), a belief over the grid's states.
    pub compact: Vec<f64>,
    /// KL(a ‖ reconstruction of a).
    pub compact_kl: f64,
    /// Share of (a)'s mass within 1.5 m of its most likely cell.
    pub compact_mass_near_mode: f64,
    /// (b), a mixture of `spread_modes` wide Gaussians at random cells of
    /// the whole grid (free or not).
    pub spread: Vec<f64>,
    /// KL(b ‖ reconstruction of b).
    pub spread_kl: f64,
    /// Number of modes of (b).
    pub spread_modes: usize,
    /// Standard deviation (m) of each mode of (b).
    pub spread_sigma: f64,
    /// Bases of the model.
    pub bases: usize,
}

/// The share of `b`'s mass within `radius` metres of its most likely cell.
fn mass_near_mode(grid: &GridNavigation, b: &[f64], radius: f64) -> f64 {
    let cells = grid.cells().cells();
    let map = grid.map();
    let (mx, my) = cells[argmax(b)];
    let (cx, cy) = map.cell_centre(mx, my);
    b.iter()
        .zip(cells)
        .filter(|&(_, &(x, y))| {
            let (px, py) = map.cell_centre(x, y);
            (px - cx).hypot(py - cy) <= radius + 1e-9
        })
        .map(|(p, _)| p)
        .sum()
}

/// The belief Figure 13 shows: the first with two separated modes (two
/// cells at least 4 m apart each holding at least 5% of the mass), else
/// the one of median entropy.
pub fn example_index(grid: &GridNavigation, beliefs: &BeliefSet) -> usize {
    let n = beliefs.len();
    let mut by_entropy: Vec<(f64, usize)> =
        (0..n).map(|j| (entropy(beliefs.belief(j)), j)).collect();
    by_entropy.sort_by(|a, b| a.0.total_cmp(&b.0));
    let median = by_entropy[n / 2].1;
    let cells = grid.cells().cells();
    let res = grid.map().resolution();
    (0..n)
        .find(|&j| {
            let b = beliefs.belief(j);
            let strong: Vec<(usize, usize)> = (0..b.len())
                .filter(|&s| b[s] >= 0.05)
                .map(|s| cells[s])
                .collect();
            strong.iter().any(|a| {
                strong.iter().any(|c| {
                    let d = ((a.0 as f64 - c.0 as f64).hypot(a.1 as f64 - c.1 as f64)) * res;
                    d >= 4.0
                })
            })
        })
        .unwrap_or(median)
}

/// KL of one distribution after projection and reconstruction.
fn projected_kl<M: FittedModel>(model: &M, b: &[f64]) -> Result<f64> {
    let data = Distributions::new(b, b.len())?;
    Ok(reconstruction_errors(model, data, None)?.kl.mean)
}

/// Figure 4's beliefs: (a) among the sample beliefs with at least 90% of
/// their mass within 1.5 m of the most likely cell, the one of median
/// entropy (else the sample's lowest-entropy belief); (b) four Gaussians
/// of σ = 4 m at uniformly drawn cells of the whole grid, equally weighted.
pub fn figure4<M: FittedModel>(
    grid: &GridNavigation,
    beliefs: &BeliefSet,
    model: &M,
    seed: u64,
) -> Result<Figure4> {
    let mut compact: Vec<(f64, usize)> = (0..beliefs.len())
        .filter(|&j| mass_near_mode(grid, beliefs.belief(j), 1.5) >= 0.9)
        .map(|j| (entropy(beliefs.belief(j)), j))
        .collect();
    compact.sort_by(|a, b| a.0.total_cmp(&b.0));
    let compact_index = match compact.get(compact.len() / 2) {
        Some(&(_, j)) => j,
        None => (0..beliefs.len())
            .min_by(|&a, &b| entropy(beliefs.belief(a)).total_cmp(&entropy(beliefs.belief(b))))
            .unwrap_or(0),
    };
    let a = beliefs.belief(compact_index).to_vec();

    let (modes, sigma) = (4, 4.0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let cells = grid.cells().cells();
    let map = grid.map();
    let centres: Vec<(f64, f64)> = (0..modes)
        .map(|_| {
            let (x, y) = cells[rng.random_range(0..cells.len())];
            map.cell_centre(x, y)
        })
        .collect();
    let mut b: Vec<f64> = cells
        .iter()
        .map(|&(x, y)| {
            let (px, py) = map.cell_centre(x, y);
            centres
                .iter()
                .map(|&(cx, cy)| {
                    (-0.5 * ((px - cx).powi(2) + (py - cy).powi(2)) / sigma / sigma).exp()
                })
                .sum::<f64>()
        })
        .collect();
    let total: f64 = b.iter().sum();
    b.iter_mut().for_each(|v| *v /= total);
    Ok(Figure4 {
        compact_index,
        compact_kl: projected_kl(model, &a)?,
        compact_mass_near_mode: mass_near_mode(grid, &a, 1.5),
        compact: a,
        spread_kl: projected_kl(model, &b)?,
        spread: b,
        spread_modes: modes,
        spread_sigma: sigma,
        bases: model.n_bases(),
    })
}
