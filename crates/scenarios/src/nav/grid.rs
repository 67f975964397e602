//! Grid navigation without heading (Figure 12): the robot's cell on the
//! whole map, four compass moves with slip, four world-aligned range beams.

use pomdp_model::{CsrMatrix, Pomdp, Space};
use serde::{Deserialize, Serialize};

use super::beams::{
    AXES, BeamParams, Step, beam_range, joint_distribution, joint_observations, left_of,
    observation_names,
};
use super::merge_row;
use crate::ScenarioError;
use crate::maps::{CellIndex, CellSelection, OccupancyMap, ResampleParams, resample};

/// The constants of a grid navigation problem (`docs/wean.md` gives the reasons).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridNavConfig {
    /// Cell side and the free/occupied rule used to resample the map.
    pub cells: ResampleParams,
    /// Every cell of the grid, or only the free ones.
    pub selection: CellSelection,
    /// P(the move reaches the intended neighbour).
    pub move_probability: f64,
    /// P(the robot slips to each of the two cells beside the intended one,
    /// i.e. the neighbours at ±90° from the move). The rest keeps the robot in place.
    pub slip_probability: f64,
    /// The beams east, north, west and south.
    pub beams: BeamParams,
    /// R(s, a) of every move.
    pub move_reward: f64,
    /// γ (there is no goal in this problem; it only gathers beliefs).
    pub discount: f64,
}

impl GridNavConfig {
    /// Checks every value; the error names the field.
    pub fn check(&self) -> Result<(), ScenarioError> {
        let p = [self.move_probability, self.slip_probability];
        if p.iter().any(|q| !(0.0..=1.0).contains(q))
            || self.move_probability + 2.0 * self.slip_probability > 1.0 + 1e-12
        {
            return Err(ScenarioError::Config(format!(
                "grid.move_probability = {} and slip_probability = {} must be probabilities \
                 with move + 2 slip <= 1",
                self.move_probability, self.slip_probability
            )));
        }
        self.beams.check("grid.beams")?;
        if !self.move_reward.is_finite() {
            return Err(ScenarioError::Config(
                "grid.move_reward must be finite".into(),
            ));
        }
        if !(self.discount > 0.0 && self.discount <= 1.0) {
            return Err(ScenarioError::Config(format!(
                "grid.discount = {} must lie in (0, 1]",
                self.discount
            )));
        }
        Ok(())
    }
}

/// The action names, in the order of [`AXES`].
pub const GRID_ACTIONS: [&str; 4] = ["east", "north", "west", "south"];

/// A grid navigation POMDP: state i is cell `cells().cells()[i]` of the
/// resampled map; actions east, north, west, south; observation the four
/// binned beam readings. Cells that are not free are states too (with
/// `selection = whole`) but can never receive probability: nothing moves
/// into them and the initial belief is uniform over free cells.
#[derive(Debug, Clone)]
pub struct GridNavigation {
    map: OccupancyMap,
    cells: CellIndex,
    config: GridNavConfig,
    pomdp: Pomdp,
}

impl GridNavigation {
    /// Resamples `map` and builds the POMDP.
    pub fn new(map: &OccupancyMap, config: GridNavConfig) -> Result<Self, ScenarioError> {
        config.check()?;
        let map = resample(map, &config.cells)?;
        let cells = CellIndex::new(&map, config.selection)?;
        let pomdp = build(&map, &cells, &config)?;
        Ok(Self {
            map,
            cells,
            config,
            pomdp,
        })
    }

    /// The resampled map the states live on.
    pub fn map(&self) -> &OccupancyMap {
        &self.map
    }

    /// The numbering of states as cells.
    pub fn cells(&self) -> &CellIndex {
        &self.cells
    }

    /// The constants.
    pub fn config(&self) -> &GridNavConfig {
        &self.config
    }

    /// The POMDP.
    pub fn pomdp(&self) -> &Pomdp {
        &self.pomdp
    }

    /// Whether state `s` is a free cell.
    pub fn is_free_state(&self, s: usize) -> bool {
        let (x, y) = self.cells.cells()[s];
        self.map.is_free(x as i64, y as i64)
    }

    /// The state one move `action` away from state `s` without noise (itself when blocked).
    pub fn neighbour(&self, s: usize, action: usize) -> usize {
        target(&self.map, &self.cells, s, AXES[action])
    }
}

/// The state reached by one step from `s` (s itself when the cell is not free).
fn target(map: &OccupancyMap, cells: &CellIndex, s: usize, step: Step) -> usize {
    let (x, y) = cells.cells()[s];
    let (nx, ny) = (x as i64 + step.0, y as i64 + step.1);
    if map.is_free(x as i64, y as i64) && map.is_free(nx, ny) {
        cells.number_of(nx as usize, ny as usize).unwrap_or(s)
    } else {
        s
    }
}

fn build(map: &OccupancyMap, cells: &CellIndex, c: &GridNavConfig) -> Result<Pomdp, ScenarioError> {
    let n = cells.len();
    let beams = [c.beams; 4];
    let n_obs = joint_observations(&beams)
        .ok_or_else(|| ScenarioError::Config("too many beam observations".into()))?;
    let stay = 1.0 - c.move_probability - 2.0 * c.slip_probability;
    let motion = |step: Step| {
        CsrMatrix::from_rows(
            n,
            (0..n).map(move |s| {
                let (x, y) = cells.cells()[s];
                if !map.is_free(x as i64, y as i64) {
                    return vec![(s, 1.0)];
                }
                let left = left_of(step);
                let right = (-left.0, -left.1);
                merge_row(
                    [
                        (step, c.move_probability),
                        (left, c.slip_probability),
                        (right, c.slip_probability),
                        ((0, 0), stay),
                    ]
                    .into_iter()
                    .map(|(d, p)| (target(map, cells, s, d), p)),
                )
            }),
        )
    };
    let observation = CsrMatrix::from_rows(
        n_obs,
        cells.cells().iter().map(|&(x, y)| {
            let bins: Vec<(BeamParams, usize)> = AXES
                .iter()
                .map(|&d| {
                    let range = beam_range(map, x, y, d, c.beams.max_range);
                    (c.beams, c.beams.bin_of(range))
                })
                .collect();
            joint_distribution(&bins)
        }),
    )?;
    let free: Vec<bool> = cells
        .cells()
        .iter()
        .map(|&(x, y)| map.is_free(x as i64, y as i64))
        .collect();
    let n_free = free.iter().filter(|&&f| f).count() as f64;
    let initial: Vec<f64> = free
        .iter()
        .map(|&f| if f { 1.0 / n_free } else { 0.0 })
        .collect();
    let states = Space::named(
        cells
            .cells()
            .iter()
            .map(|&(x, y)| format!("x{x}y{y}"))
            .collect(),
    );
    let actions = Space::named(GRID_ACTIONS.map(String::from).to_vec());
    let observations = Space::named(observation_names(&beams));
    let mut builder = Pomdp::builder(states, actions, observations)
        .discount(c.discount)
        .rewards(vec![c.move_reward; n * AXES.len()])
        .initial_belief(initial);
    for (a, &step) in AXES.iter().enumerate() {
        builder = builder
            .transition(a, motion(step)?)
            .observation(a, observation.clone());
    }
    Ok(builder.build()?)
}
