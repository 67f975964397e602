//! The Longwood experiments of sections 1, 2, 5 and 7: belief compression
//! on the 107 × 75 map (Figure 13; the beliefs are gathered as Figure 12's,
//! by [`crate::wean::collect_grid_beliefs`]) and policies on the headed
//! problem from the bottom right to the top left (Figures 2 and 18), the
//! policy experiment of [`crate::navigation`] on the headed model.

use crate::nav::HeadedConfig;
use crate::navigation::MapExperiment;

/// Everything `cargo xtask reproduce longwood` reads (`fixtures/longwood.toml`).
pub type LongwoodExperiment = MapExperiment<HeadedConfig>;
