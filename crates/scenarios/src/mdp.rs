//! The fully observed MDP underlying a POMDP, which the ML, QMDP, AMDP and
//! belief-collection controllers consult. It is solved in `belief-mdp`
//! (whose default belief collector needs it too) and re-exported here.

pub use belief_mdp::mdp::{MdpSolution, ValueIteration, argmax, solve_mdp};
