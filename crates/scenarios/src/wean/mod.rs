//! The Wean Hall experiments of sections 5 and 7: belief compression on the
//! 799-state map (Figure 12) and policies on the corridor (Figures 16, 17).
//! The policy experiment is [`crate::navigation`]'s, on the corridor model.

mod compression;

pub use compression::{WanderingController, collect_grid_beliefs};

use crate::nav::CorridorConfig;
use crate::navigation::MapExperiment;

/// Everything `cargo xtask reproduce wean` reads (`fixtures/wean.toml`).
pub type WeanExperiment = MapExperiment<CorridorConfig>;
