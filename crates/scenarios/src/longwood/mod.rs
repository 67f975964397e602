//! The Longwood experiments of sections 1, 2, 5 and 7: belief compression
//! on the 107 × 75 map (Figure 13; the beliefs are gathered as Figure 12's,
//! by [`crate::wean::collect_grid_beliefs`]) and policies on the headed
//! problem from the bottom right to the top left (Figures 2 and 18).

mod policy;
mod settings;

pub use policy::{
    Distances, HeadedEvaluation, HeadedHeuristic, HeadedTrial, PARTICLE_EVERY, PARTICLES,
    collect_headed_beliefs, evaluate_headed_compressed, evaluate_headed_heuristic, headed_mdp,
    run_headed_trials,
};
pub use settings::{LongwoodExperiment, LongwoodPolicy, LongwoodQuick};
