//! Finding a person who wanders (section 7, "Finding People", Figures
//! 19-22): the robot's pose is known (the filter model's visible part), the
//! person's cell is hidden, and the belief is kept over the person's cells
//! only. `docs/people.md` gives every constant and its reason.
//!
//! Nothing is |S| × |S|: the person's motion is a stencil of at most
//! `2 k² + 2 k + 1` entries per cell (k sub-steps), the sensor's view a
//! sorted list of cells per robot pose, and travel distances are between
//! robot poses only.

mod config;
mod exact;
mod experiment;
mod heuristics;
mod layout;
mod memo;
mod model;
mod settings;

pub use config::PeopleConfig;
pub use exact::{
    Disagreement, ExactLookahead, ExactMdp, ExactRefineSettings, ExactRound, ExactSupport,
    PaperController, PathStep, exact_seen_support, exact_time_to_find, not_seen_path,
    paper_time_to_find, plan_exact, refine_exact, successor_disagreements, view_features,
};
pub use experiment::{
    SearchSettings, SemiRandom, SuccessorStats, TimeToFind, collect_people_beliefs,
    fully_observed_time, people_belief_mdp, plan_on_support, search_beliefs, successor_stats,
    time_to_find,
};
pub use heuristics::{Closest, Densest, MostLikely, fully_observed_trial};
pub use layout::{Layout, RobotNode, line_of_sight};
pub use memo::{Memoized, StepFailures};
pub use model::{ACTION_NAMES, NOT_SEEN, PeopleFinding, SEEN};
pub use settings::{
    BeliefSettings, CompressionSettings, FitTimeSettings, PeopleExperiment, PolicySettings,
    QuickSettings,
};
