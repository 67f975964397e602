//! What the map scenarios (Wean Hall, Longwood) share: one schema of
//! settings, one belief collector, one trial runner, one set of
//! controllers and one `policy.csv` row, generic over the navigation model
//! ([`crate::nav::NavProblem`]: the corridor's position × two headings or
//! the headed problem's cell × four headings). A fix here applies to both.

mod collect;
mod controllers;
mod evaluation;
mod settings;
mod trials;

pub use collect::{CollectorMotion, GoalSeekingCollector, collect_training_beliefs, nav_mdp};
pub use controllers::{
    NavHeuristic, OnlineController, SupportMetric, ValueCap, evaluate_compressed,
    evaluate_heuristic,
};
pub use evaluation::NavEvaluation;
pub use settings::{
    Baseline, MapCompression, MapExperiment, Method, ModelConfig, NavPolicy, NavQuick,
};
pub use trials::{Ending, NavTrial, PARTICLE_EVERY, PARTICLES, TrialParams, run_trials};
