//! The Wean Hall experiments of sections 5 and 7: belief compression on the
//! 799-state map (Figure 12) and policies on the corridor (Figures 16, 17).

mod compression;
mod policy;
mod settings;

pub use compression::{WanderingController, collect_grid_beliefs};
pub use policy::{
    CorridorEvaluation, CorridorTrial, Ending, GoalSeekingCollector, OnlineController,
    SupportMetric, collect_corridor_beliefs, corridor_mdp, evaluate_corridor_compressed,
    evaluate_corridor_heuristic, run_corridor_trials,
};
pub use settings::{WeanBaseline, WeanCompression, WeanExperiment, WeanPolicy, WeanQuick};
