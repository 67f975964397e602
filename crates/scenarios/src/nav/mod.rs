//! Robot navigation POMDPs on occupancy maps, after Fox, Burgard & Thrun
//! (1999): the pose on a grid of cells, noisy motion that walls block, and a
//! few range beams read from the map, binned and noisy. Everything is
//! sparse: a transition row has at most four entries, an observation row at
//! most 3^beams.

mod beams;
mod corridor;
mod grid;
mod headed;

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
