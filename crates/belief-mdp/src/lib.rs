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
//! - [`refine`] adds support points where simulated transitions disagree
//!   with the model's (the paper's "Refined E-PCA").
//! - [`CompressedModelController`] is Table 2's policy: compress b to b̃,
//!   act greedily on the low-dimensional model at b̃.
//! - [`CompressedController`] acts on exact beliefs by lookahead on V.
//! - [`evaluate`] runs seeded, parallel, thread-count-independent trials.
//! - [`MdpGreedyExplorer`] is the default belief-collection controller.
//! - [`VisibleSupport`], [`solve_visible`] and [`VisibleController`] plan
//!   with a visible part: support points carry it (mixed observability).

mod belief_knn;
mod controller;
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
pub use belief_filter::{BeliefSet, Controller, GenerativeModel};
pub use epca::Compressor;
pub use fvi::{
    ActionModel, Averager, ContinuousMdp, FviError, GridAverager, GridMode, KnnAverager,
    KnnWeighting, StopReason, TabularMdp, ViInfo, ViSolution,
};
