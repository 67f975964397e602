//! Heuristic controllers that act on a belief through the fully observed
//! MDP or an augmented MDP: the paper's baselines (section 7) and QMDP.

mod amdp;
mod explore;
mod ml;
mod qmdp;

pub use amdp::{Amdp, AmdpController, AmdpParams, entropy};
pub use explore::ExplorationController;
pub use ml::MlController;
pub use qmdp::QmdpController;
