//! `cargo xtask reproduce wean`: Figure 12 (compression of 799-state
//! beliefs on the Wean Hall map) and Figures 16-17 (policies on the
//! corridor), through the shared map-scenario pipeline ([`crate::mapnav`]).

mod figures;
mod report;

use std::path::{Path, PathBuf};

use anyhow::Result;
use belief_filter::BeliefSet;
use scenarios::nav::{CorridorConfig, GridNavigation};

use crate::mapnav::{self, EpcaFit, Scenario};

pub use crate::mapnav::{MapChoice, Options};
pub(crate) use crate::mapnav::{pca_for_display, read_error_rows};

/// The map named by `--map`, else the shared thickwean.map, else the
/// fixture (the people scenario uses the Wean map too).
pub(crate) fn choose_map(
    root: &Path,
    map: Option<&PathBuf>,
) -> Result<(MapChoice, scenarios::maps::OccupancyMap)> {
    mapnav::choose_map(root, map, Wean::SHARED_MAP, Wean::FIXTURE_MAP)
}

/// The Wean Hall scenario.
pub struct Wean;

/// Everything the Wean figures and report are drawn from.
pub type Measured = mapnav::Measured<Wean>;

impl Scenario for Wean {
    type Config = CorridorConfig;
    type Extra = ();
    const NAME: &'static str = "wean";
    const SHARED_MAP: &'static str = "thickwean.map";
    const FIXTURE_MAP: &'static str = "wean-like.map";
    const EXAMPLE_FIGURE: &'static str = "fig12";
    const EXAMPLE_BASES: usize = 5;

    fn example_index(grid: &GridNavigation, beliefs: &BeliefSet) -> usize {
        figures::example_index(grid, beliefs)
    }

    fn extra(_: &GridNavigation, _: &BeliefSet, _: &EpcaFit, _: u64) -> Result<()> {
        Ok(())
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
    mapnav::reproduce::<Wean>(opts)
}
