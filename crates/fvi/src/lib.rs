//! Averagers and fitted value iteration (Gordon 1995) for continuous-state
//! MDPs with finitely many actions. Nothing here knows about beliefs.

mod averager;
mod mdp;

pub use averager::Averager;
pub use mdp::{ActionModel, ContinuousMdp};
