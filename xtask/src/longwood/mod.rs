//! `cargo xtask reproduce longwood`: Figure 13 (compression of 8,025-state
//! beliefs on the Longwood map), Figure 4 (a compact and a spread belief
//! and their reconstruction errors) and Figures 2 and 18 (policies on the
//! headed problem from the bottom right to the top left), through the
//! shared map-scenario pipeline ([`crate::mapnav`]).

mod beliefs;
mod figures;
mod report;

use std::path::Path;

use anyhow::Result;
use belief_filter::BeliefSet;
use scenarios::nav::{GridNavigation, HeadedConfig};

use crate::mapnav::{self, EpcaFit, Scenario};

pub use beliefs::Figure4;

/// What the command line asked for: the same options as every map scenario.
pub use crate::mapnav::Options;

/// The Longwood scenario.
pub struct Longwood;

/// Everything the Longwood figures and report are drawn from.
pub type Measured = mapnav::Measured<Longwood>;

impl Scenario for Longwood {
    type Config = HeadedConfig;
    type Extra = Figure4;
    const NAME: &'static str = "longwood";
    const SHARED_MAP: &'static str = "longwood.map";
    const FIXTURE_MAP: &'static str = "longwood-like.map";
    const EXAMPLE_FIGURE: &'static str = "fig13";
    const EXAMPLE_BASES: usize = 6;

    fn example_index(grid: &GridNavigation, beliefs: &BeliefSet) -> usize {
        beliefs::example_index(grid, beliefs)
    }

    fn extra(
        grid: &GridNavigation,
        beliefs: &BeliefSet,
        model: &EpcaFit,
        seed: u64,
    ) -> Result<Figure4> {
        beliefs::figure4(grid, beliefs, model, seed)
    }

    fn draw(m: &Measured, out: &Path) -> Result<()> {
        figures::draw_all(m, out)
    }

    fn report(m: &Measured) -> String {
        report::render(m)
    }
}

/// Runs (or resumes) every stage and writes all outputs into `opts.out`.
pub fn reproduce(opts: &Options) -> Result<()> {
    mapnav::reproduce::<Longwood>(opts)
}
