//! Fitted value iteration on a continuous MDP: a point on the unit square
//! moves by 0.1 north, south, east or west (with a small drift), each step
//! costing 1, until it reaches the goal disc around (0.9, 0.9). A 21 × 21
//! multilinear grid is the averager (eq. 29); the tabular MDP over its nodes
//! is solved with γ = 1 (Table 2), and the policy acts by one-step lookahead.
//!
//! ```text
//! cargo run --release -p fvi --example grid_mdp
//! ```

use fvi::{
    ActionModel, Averager, BuildParams, ContinuousMdp, FviError, GridAverager, StopReason,
    ViParams, build_tabular, lookahead, value_iteration,
};

/// The square world.
struct Square;

const GOAL: [f64; 2] = [0.9, 0.9];
const GOAL_RADIUS: f64 = 0.1;
const STEP: f64 = 0.1;
const MOVES: [[f64; 2]; 4] = [[0.0, STEP], [0.0, -STEP], [STEP, 0.0], [-STEP, 0.0]];
const NAMES: [&str; 4] = ["north", "south", "east", "west"];

impl ContinuousMdp for Square {
    type Error = std::convert::Infallible;

    fn dim(&self) -> usize {
        2
    }

    fn n_actions(&self) -> usize {
        MOVES.len()
    }

    /// The intended move with probability 0.8, else drift by half a step
    /// along the other axis either way; reaching the goal ends the episode.
    fn action_model(&self, x: &[f64], action: usize) -> Result<ActionModel, Self::Error> {
        let [dx, dy] = MOVES[action];
        let outcomes = [
            (0.8, [dx, dy]),
            (0.1, [dx + dy.abs() * 0.5, dy + dx.abs() * 0.5]),
            (0.1, [dx - dy.abs() * 0.5, dy - dx.abs() * 0.5]),
        ];
        let mut successors = Vec::new();
        let mut terminal_probability = 0.0;
        for (p, [mx, my]) in outcomes {
            let next = [(x[0] + mx).clamp(0.0, 1.0), (x[1] + my).clamp(0.0, 1.0)];
            if (next[0] - GOAL[0]).hypot(next[1] - GOAL[1]) <= GOAL_RADIUS {
                terminal_probability += p;
            } else {
                successors.push((p, next.to_vec()));
            }
        }
        Ok(ActionModel {
            reward: -1.0,
            successors,
            terminal_probability,
        })
    }
}

fn main() -> Result<(), FviError> {
    let grid = GridAverager::multilinear(&[0.0, 0.0], &[1.0, 1.0], &[21, 21])?;
    let tabular = build_tabular(&Square, &grid, &BuildParams::default())?;
    let solution = value_iteration(&tabular, &ViParams::new(1.0))?;
    println!(
        "{} support points, {} transition entries; value iteration: {:?} after {} backups",
        tabular.n_states(),
        tabular.nnz(),
        solution.info.stop,
        solution.info.iterations
    );
    assert_eq!(solution.info.stop, StopReason::Converged);
    for x in [[0.1, 0.1], [0.5, 0.5], [0.9, 0.5], [0.5, 0.9]] {
        let v = grid.try_interpolate(&x, &solution.values)?;
        let best = lookahead(&Square, &grid, &solution.values, 1.0, &x)?;
        println!(
            "V({:.1}, {:.1}) = {v:6.2} (minus the expected steps to the goal); go {}",
            x[0], x[1], NAMES[best.action]
        );
    }
    // From (0.1, 0.1) axis-aligned steps of 0.1 must cover 0.8 + 0.8 less
    // the goal's radius: roughly 14 to 16 steps, more with the drift.
    let far = grid.try_interpolate(&[0.1, 0.1], &solution.values)?;
    assert!((-20.0..=-12.0).contains(&far), "V(0.1, 0.1) = {far}");
    Ok(())
}
