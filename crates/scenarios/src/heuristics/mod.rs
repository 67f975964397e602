//! Heuristic controllers that act on a belief through the fully observed
//! MDP or an augmented MDP: the paper's baselines (section 7), the entropy
//! heuristic it names (Cassandra, Kaelbling & Kurien 1996) and QMDP.

mod amdp;
mod entropy;
mod explore;
mod ml;
mod qmdp;

pub use amdp::{Amdp, AmdpController, AmdpParams, entropy};
pub use entropy::EntropyController;
pub use explore::ExplorationController;
pub use ml::MlController;
pub use qmdp::QmdpController;
