#![doc = include_str!("../README.md")]
//!
//! ## In this crate
//!
//! The compressed belief space as a continuous MDP for fitted value iteration
//! (Table 2), the online controller that filters the true belief and acts on
//! its compression, and honest evaluation by simulation.
//!
//! - [`BeliefMdp`] implements [`fvi::ContinuousMdp`]: points are compressed
//!   beliefs b̃, rewards eq. 32, transitions eq. 34-36 then compression.
//! - [`IdentityCompressor`] plans on the belief's own coordinates (tiny |S|).
//! - [`support`] builds the support points B̃* (eq. 29); [`support_averager`]
//!   puts an fvi averager over them and [`solve`] builds (T̃*, R̃*) and runs
//!   value iteration (Table 2, steps 2-4).
//! - [`solve_capped`] solves the belief-metric plan with every successor's
//!   value capped by an upper bound on V*, as the capped lookahead acts.
//! - [`refine`] adds support points where simulated transitions disagree
//!   with the model's (the paper's "Refined E-PCA").
//! - [`CompressedModelController`] is Table 2's policy: compress b to b̃,
//!   act greedily on the low-dimensional model at b̃.
//! - [`CompressedController`] acts on exact beliefs by lookahead on V.
//! - [`evaluate`] runs seeded, parallel, thread-count-independent trials.
//! - [`distributed`] builds the tabular MDP and evaluates across processes
//!   (MPI ranks with the `mpi` feature), bit for bit as in one process.
//! - [`MdpGreedyExplorer`] is the default belief-collection controller.
//! - [`VisibleSupport`], [`solve_visible`] and [`VisibleController`] plan
//!   with a visible part: support points carry it (mixed observability).
// `# Errors` and `# Panics` sections on every public function that needs
// one (CI's clippy runs with `-D warnings`).
#![warn(clippy::missing_errors_doc, clippy::missing_panics_doc)]

mod belief_knn;
mod capped;
mod controller;
pub mod distributed;
mod error;
mod evaluate;
mod explore;
mod greedy;
mod identity;
pub mod mdp;
mod memo;
mod model;
mod params;
mod plan;
pub mod refine;
pub mod support;
mod visible;

pub use belief_knn::{BeliefDistance, BeliefKnn, BeliefLookahead};
pub use capped::{CapRule, solve_capped, solve_capped_floored, solve_capped_with};
pub use controller::{
    ActionRule, CompressedController, ControllerFailures, Lookahead, PlanController,
};
pub use error::BeliefMdpError;
pub use evaluate::{Evaluation, Trial, evaluate, run_trial, trial_rng};
pub use explore::{
    MdpGreedyExplorer, absorbing_states, collect_covering, collect_covering_observed,
    collect_default, default_collect_horizon,
};
pub use greedy::{CompressedModel, CompressedModelController};
pub use identity::{IdentityCompressor, IdentityError};
pub use model::{BeliefMdp, BeliefTransition, Successor};
pub use params::{Checked, EvaluationParams, PlanParams, RefineParams};
pub use plan::{Plan, SupportAverager, estimated_bytes, solve, solve_observed, support_averager};
pub use visible::{
    VisibleBeliefMdp, VisibleController, VisiblePlan, VisibleSupport, solve_visible,
};

// The types of the leaf crates that this crate's API shows, so a user needs
// no direct dependency on them to name them.
pub use belief_filter::{BeliefSet, Controller, FilterError, GenerativeModel};
pub use epca::Compressor;
pub use fvi::{
    ActionModel, Averager, ContinuousMdp, FviError, GridAverager, GridMode, KnnAverager,
    KnnWeighting, StopReason, TabularMdp, ViInfo, ViSolution,
};
pub use pomdp_model::Pomdp;
