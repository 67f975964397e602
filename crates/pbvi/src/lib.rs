#![doc = include_str!("../README.md")]
//!
//! ## In this crate
//!
//! A near-optimal baseline on the tabular model: upper bounds from
//! state-action values ([`bounds`]: the fully observed MDP, QMDP and the fast
//! informed bound) and, on top of them, Perseus point-based value iteration
//! (Spaan & Vlassis 2005) with a sawtooth upper bound, so that the gap to the
//! optimal value at b₀ is known.
//!
//! Resets are treated as `belief_mdp::evaluate` scores a controller
//! ([`ends_episode`]): with γ < 1 the problem goes on from b₀, with γ = 1 the
//! episode ends in an absorbing zero-reward state.
// `# Errors` and `# Panics` sections on every public function that needs
// one (CI's clippy runs with `-D warnings`).
#![warn(clippy::missing_errors_doc, clippy::missing_panics_doc)]

mod alpha;
mod backup;
mod beliefs;
pub mod bounds;
mod episode;
mod error;
mod export;
pub mod perseus;
mod sawtooth;

pub use alpha::{AlphaPolicy, AlphaVectors, Belief};
pub use beliefs::RandomController;
pub use bounds::{Bounds, BoundsInfo, BoundsParams, QFunction, upper_bounds};
pub use episode::ends_episode;
pub use error::PbviError;
pub use export::{EPISODE_END, absorbing_form};
pub use perseus::{
    AlphaStorage, IterationRecord, LookaheadPolicy, PerseusInfo, PerseusParams, PerseusSolution,
    SPARSE_ABOVE, StopReason, TrialRule, planned_bytes, solve, solve_with_progress,
};
pub use sawtooth::SawtoothBound;
