//! The compressed belief space as a continuous MDP for fitted value iteration
//! (Table 2), the online controller that filters the true belief and acts on
//! its compression, and honest evaluation by simulation.
