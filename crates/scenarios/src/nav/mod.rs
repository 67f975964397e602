//! Robot navigation POMDPs on occupancy maps, after Fox, Burgard & Thrun
//! (1999): the pose on a grid of cells, noisy motion that walls block, and a
//! few range beams read from the map, binned and noisy. Everything is
//! sparse: a transition row has at most four entries, an observation row at
//! most 3^beams.

use pomdp_model::{CsrMatrix, Space};

use crate::maps::OccupancyMap;

mod beams;
mod corridor;
mod grid;
mod headed;
mod problem;

pub use beams::{
    AXES, BeamParams, Step, beam_range, joint_distribution, joint_observations, left_of,
    observation_names,
};
pub use corridor::{
    AT_GOAL, BACKWARD, BeamSpec, Compass, CorridorConfig, CorridorNavigation, FORWARD,
    RelativeBeam, Start,
};
pub use grid::{GRID_ACTIONS, GridNavConfig, GridNavigation};
pub use headed::{
    ForwardNoise, HEADED_ACTIONS, HEADED_AT_GOAL, HEADED_FORWARD, HeadedConfig, HeadedGeometry,
    HeadedNavigation, HeadedStart, TURN_LEFT, TURN_RIGHT, TurnNoise,
};
pub use problem::{Distances, NavProblem};

/// Sums the probabilities of repeated columns (blocked moves land on the
/// same cell) and drops zeros, sorted by column.
fn merge_row(entries: impl IntoIterator<Item = (usize, f64)>) -> Vec<(usize, f64)> {
    let mut row: Vec<(usize, f64)> = entries.into_iter().filter(|&(_, p)| p > 0.0).collect();
    row.sort_unstable_by_key(|&(c, _)| c);
    row.dedup_by(|b, a| {
        if a.0 == b.0 {
            a.1 += b.1;
            true
        } else {
            false
        }
    });
    row
}

/// The sensing side every goal-declaring navigation model shares: the
/// joint reading distribution of each beam set (`ranges(s)`: the beams'
/// true ranges in state s) after a motion, the one silent observation after
/// `at_goal`, and the observation names.
struct Sensors {
    readings: CsrMatrix,
    silent: CsrMatrix,
    names: Space,
}

impl Sensors {
    fn new(
        beams: &[BeamSpec],
        n_states: usize,
        ranges: impl Fn(usize) -> Vec<f64>,
    ) -> Result<Self, crate::ScenarioError> {
        let params: Vec<BeamParams> = beams.iter().map(BeamSpec::params).collect();
        let n_obs = joint_observations(&params)
            .ok_or_else(|| crate::ScenarioError::Config("too many beam observations".into()))?;
        let readings = CsrMatrix::from_rows(
            n_obs,
            (0..n_states).map(|s| {
                let bins: Vec<(BeamParams, usize)> = ranges(s)
                    .iter()
                    .zip(&params)
                    .map(|(&r, p)| (*p, p.bin_of(r)))
                    .collect();
                joint_distribution(&bins)
            }),
        )?;
        let silent = CsrMatrix::from_rows(n_obs, (0..n_states).map(|_| vec![(0, 1.0)]))?;
        let names = Space::named(observation_names(&params));
        Ok(Self {
            readings,
            silent,
            names,
        })
    }
}

/// The true range of each beam (metres, capped at its maximum) from cell
/// `(x, y)` of `map` facing `facing`; a two-sided beam reads its longer side.
fn beam_ranges(
    map: &OccupancyMap,
    beams: &[BeamSpec],
    (x, y): (usize, usize),
    facing: Step,
) -> Vec<f64> {
    beams
        .iter()
        .map(|b| {
            b.direction
                .steps(facing)
                .into_iter()
                .map(|d| beam_range(map, x, y, d, b.max_range))
                .fold(0.0, f64::max)
        })
        .collect()
}

/// The transition of `at_goal`: every row is the initial belief (a reset).
fn reset_transition(initial: &[f64]) -> Result<CsrMatrix, crate::ScenarioError> {
    let row: Vec<(usize, f64)> = initial
        .iter()
        .enumerate()
        .filter(|&(_, &p)| p > 0.0)
        .map(|(s, &p)| (s, p))
        .collect();
    Ok(CsrMatrix::from_rows(
        initial.len(),
        (0..initial.len()).map(|_| row.clone()),
    )?)
}

/// Adds one start's weighted cells to the initial belief `b`: weight w at
/// state `state(i)` becomes w / Σw / `n_starts` (the starts weigh equally).
fn add_start(
    b: &mut [f64],
    weights: &[(usize, f64)],
    n_starts: usize,
    state: impl Fn(usize) -> usize,
) {
    let total: f64 = weights.iter().map(|w| w.1).sum();
    for &(i, w) in weights {
        b[state(i)] += w / total / n_starts as f64;
    }
}

/// The checks every goal-declaring navigation model shares: at least one
/// beam, each valid; finite rewards `[goal, wrong goal, move]` with the
/// goal's above the wrong place's; γ in (0, 1], and a negative move reward
/// when γ = 1 (else an endless trial costs nothing). Errors name `table`.
fn check_goal_problem(
    table: &str,
    beams: &[BeamSpec],
    [goal, wrong, motion]: [f64; 3],
    discount: f64,
) -> Result<(), crate::ScenarioError> {
    let bad = |m: String| Err(crate::ScenarioError::Config(format!("{table}.{m}")));
    if beams.is_empty() {
        return bad("beams needs at least one beam".into());
    }
    for (k, b) in beams.iter().enumerate() {
        b.params().check(&format!("{table}.beams[{k}]"))?;
    }
    for (name, r) in [
        ("goal_reward", goal),
        ("wrong_goal_reward", wrong),
        ("move_reward", motion),
    ] {
        if !r.is_finite() {
            return bad(format!("{name} = {r} must be finite"));
        }
    }
    if goal <= wrong {
        return bad("goal_reward must exceed wrong_goal_reward".into());
    }
    if !(discount > 0.0 && discount <= 1.0) {
        return bad(format!("discount = {discount} must lie in (0, 1]"));
    }
    if discount == 1.0 && motion >= 0.0 {
        return bad("move_reward must be negative with discount = 1".into());
    }
    Ok(())
}
