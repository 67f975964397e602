#![doc = include_str!("../README.md")]
//!
//! ## In this crate
//!
//! Averagers and fitted value iteration (Gordon 1995) for continuous-state
//! MDPs with finitely many actions. Nothing here knows about beliefs.
//!
//! Section 6 and Table 2 of Roy, Gordon & Thrun (JAIR 2005), in four steps:
//!
//! 1. **Support points and an averager** (eq. 29): [`GridAverager`] (a
//!    regular grid over a box, cell-representative as in the paper or
//!    multilinear) or [`KnnAverager`] (k nearest neighbours over any point
//!    set through a [`KdTree`]; `k = 1` is the paper's variable-resolution
//!    set). An averager's weights are non-negative and sum to one, so it is a
//!    max-norm non-expansion and fitted value iteration keeps Gordon's
//!    bounded-error guarantee.
//! 2. **A continuous MDP** ([`ContinuousMdp`]): for a point and an action,
//!    the expected reward (eq. 31-32) and the distribution of successors
//!    plus a terminal probability ([`ActionModel`]).
//! 3. **The tabular MDP** (T̃*, R̃*) over the support points
//!    ([`build_tabular`], Table 2 steps 2-3): each successor's probability is
//!    spread over support points by the averager's weights (eq. 36).
//! 4. **Value iteration** ([`value_iteration`], eq. 30, Table 2 step 4) and
//!    acting: [`lookahead`] from any point, [`nearest_action`] from the
//!    greedy table [`TabularMdp::greedy_actions`].
//!
//! # γ = 1
//!
//! The paper's problems are undiscounted: episodes end in terminal
//! outcomes (value zero). Value iteration then converges only if the values
//! stay bounded. It detects two kinds of divergence and stops with
//! [`StopReason::Unbounded`] instead of running to the iteration cap:
//!
//! * **+∞**: a set `E` of states where every action greedy during the last
//!   window of `p` backups stays in `E` with no terminal probability, and
//!   every value in `E` rose by more than `p · tolerance` over the window.
//!   The same policies then raise the values by at least as much in every
//!   later window, forever (a positive-reward cycle that never has to end).
//! * **−∞**: a set `E` closed under *every* action (no terminal probability,
//!   no way out) where every value fell by more than `p · tolerance`: every
//!   choice keeps paying (for example a cost per step and no terminal
//!   outcome reachable).
//!
//! Both are proofs in real arithmetic (the margin also stays far above
//! floating-point rounding), checked at iterations 16, 32, 64, … over the
//! window since the previous check; because `V^t − t g*` stays bounded in a
//! finite MDP (`g*` the optimal average reward), any divergence faster than
//! the tolerance per backup is caught once the window is long enough. A
//! problem that neither converges nor diverges (values oscillating forever
//! on a periodic chain) stops at the cap with [`StopReason::MaxIterations`].
//!
//! # Determinism
//!
//! The builder and value iteration run on the current rayon pool. Every
//! row and every value is computed by one thread in a fixed order and
//! reductions are maxima, so results are identical bit for bit whatever the
//! number of threads.
// `# Errors` and `# Panics` sections on every public function that needs
// one (CI's clippy runs with `-D warnings`).
#![warn(clippy::missing_errors_doc, clippy::missing_panics_doc)]

mod averager;
mod bellman;
mod build;
mod error;
mod grid;
mod kdtree;
mod knn;
mod mdp;
mod policy;
mod tabular;
mod unbounded;
mod vi;

pub use averager::Averager;
pub use build::{BuildParams, build_tabular, build_tabular_observed, build_tabular_part};
pub use error::FviError;
pub use grid::{GridAverager, GridMode, MAX_POINTS};
pub use kdtree::KdTree;
pub use knn::{KnnAverager, KnnWeighting};
pub use mdp::{ActionModel, ContinuousMdp};
pub use policy::{Lookahead, lookahead, nearest_action};
pub use tabular::{LOAD_TOLERANCE, ROW_TOLERANCE, TabularMdp, TabularPart, TabularRow};
pub use unbounded::Divergence;
pub use vi::{StopReason, ViInfo, ViParams, ViSolution, value_iteration, value_iteration_from};
