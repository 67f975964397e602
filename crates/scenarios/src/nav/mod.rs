//! Robot navigation POMDPs on occupancy maps, after Fox, Burgard & Thrun
//! (1999): the pose on a grid of cells, noisy motion that walls block, and a
//! few range beams read from the map, binned and noisy. Everything is
//! sparse: a transition row has at most four entries, an observation row at
//! most 3^beams.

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
