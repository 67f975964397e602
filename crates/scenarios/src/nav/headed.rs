//! Navigation with a heading (Figures 2 and 18): the robot's pose is a cell
//! of the map and one of the four compass headings; it drives forward or
//! turns on the spot, with high motion variance, and reads short range
//! beams relative to the way it faces. `at_goal` declares the goal.

use pomdp_model::{CsrMatrix, Pomdp, Space};
use serde::{Deserialize, Serialize};

use super::beams::{AXES, Step, left_of};
use super::corridor::{BeamSpec, Compass};
use super::{Sensors, add_start, beam_ranges, check_goal_problem, merge_row, reset_transition};
use crate::ScenarioError;
use crate::maps::{CellIndex, CellSelection, OccupancyMap, ResampleParams, resample};

/// One mode of the initial belief.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadedStart {
    /// x in metres.
    pub x: f64,
    /// y in metres.
    pub y: f64,
    /// The way the robot faces.
    pub facing: Compass,
}

/// The noise of one `forward` action. The rest of the probability leaves
/// the robot where it is (wheel slip).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForwardNoise {
    /// P(exactly one cell ahead).
    pub advance: f64,
    /// P(two cells ahead).
    pub overshoot: f64,
    /// P(one cell ahead and one to the left), and as much to the right.
    pub drift: f64,
}

/// The noise of one turn. The rest of the probability leaves the heading unchanged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurnNoise {
    /// P(the intended quarter turn).
    pub quarter: f64,
    /// P(a half turn).
    pub half: f64,
}

/// The constants of a headed navigation problem (`docs/longwood.md` gives the reasons).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadedConfig {
    /// Cell side and the free/occupied rule used to resample the map.
    pub cells: ResampleParams,
    /// Every cell of the grid, or only the free ones.
    pub selection: CellSelection,
    /// The goal point in metres.
    pub goal: [f64; 2],
    /// `at_goal` pays off in free cells whose centre is within this many
    /// metres of the goal point.
    pub goal_tolerance: f64,
    /// The modes of the initial belief, equally weighted.
    pub starts: Vec<HeadedStart>,
    /// Standard deviation (metres) of the position about each start, per axis.
    pub start_sigma: f64,
    /// Motion noise of `forward`.
    pub forward: ForwardNoise,
    /// Motion noise of `turn_left` and `turn_right`.
    pub turn: TurnNoise,
    /// The range sensors, relative to the heading.
    pub beams: Vec<BeamSpec>,
    /// R(s, at_goal) at the goal.
    pub goal_reward: f64,
    /// R(s, at_goal) anywhere else.
    pub wrong_goal_reward: f64,
    /// R(s, a) of every motion (forward and turns).
    pub move_reward: f64,
    /// γ (the paper: 1; trials end at `at_goal`).
    pub discount: f64,
}

impl HeadedConfig {
    /// Checks every value that does not need the map; the error names the field.
    pub fn check(&self) -> Result<(), ScenarioError> {
        let bad = |m: String| Err(ScenarioError::Config(format!("headed.{m}")));
        let f = self.forward;
        let probs = [
            f.advance,
            f.overshoot,
            f.drift,
            self.turn.quarter,
            self.turn.half,
        ];
        if probs.iter().any(|p| !(0.0..=1.0).contains(p))
            || f.advance + f.overshoot + 2.0 * f.drift > 1.0 + 1e-12
            || self.turn.quarter + self.turn.half > 1.0 + 1e-12
        {
            return bad(format!(
                "forward = {f:?} and turn = {:?} must be probabilities with \
                 advance + overshoot + 2 drift <= 1 and quarter + half <= 1",
                self.turn
            ));
        }
        if self.starts.is_empty() {
            return bad("starts needs at least one start".into());
        }
        for (name, v) in [
            ("start_sigma", self.start_sigma),
            ("goal_tolerance", self.goal_tolerance),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("{name} = {v} must be a finite number >= 0"));
            }
        }
        check_goal_problem(
            "headed",
            &self.beams,
            [self.goal_reward, self.wrong_goal_reward, self.move_reward],
            self.discount,
        )
    }
}

/// Action `forward`: drive one cell the way the robot faces (with noise).
pub const HEADED_FORWARD: usize = 0;
/// Action `turn_left`: a quarter turn counter-clockwise on the spot (with noise).
pub const TURN_LEFT: usize = 1;
/// Action `turn_right`: a quarter turn clockwise on the spot (with noise).
pub const TURN_RIGHT: usize = 2;
/// Action `at_goal`: declare the goal; pays off or is penalised, and ends the trial.
pub const HEADED_AT_GOAL: usize = 3;
/// The action names, by index.
pub const HEADED_ACTIONS: [&str; 4] = ["forward", "turn_left", "turn_right", "at_goal"];

/// The headed navigation POMDP. State `h·N + i` is cell `cells().cells()[i]`
/// with heading `AXES[h]` (east, north, west, south), so |S| = 4N. A motion
/// into a cell that is not free (or not a state) leaves the robot where it
/// was. `at_goal` resets to the initial belief, so every trial ends there.
/// The geometry's queries ([`HeadedGeometry`]) are available on it directly.
#[derive(Debug, Clone)]
pub struct HeadedNavigation {
    geometry: HeadedGeometry,
    pomdp: Pomdp,
}

impl HeadedNavigation {
    /// Resamples `map` and builds the POMDP.
    pub fn new(map: &OccupancyMap, config: HeadedConfig) -> Result<Self, ScenarioError> {
        let geometry = HeadedGeometry::new(map, config)?;
        let pomdp = geometry.build()?;
        Ok(Self { geometry, pomdp })
    }

    /// The POMDP.
    pub fn pomdp(&self) -> &Pomdp {
        &self.pomdp
    }
}

impl std::ops::Deref for HeadedNavigation {
    type Target = HeadedGeometry;

    fn deref(&self) -> &HeadedGeometry {
        &self.geometry
    }
}

/// Everything of a headed problem but its POMDP: the resampled map, the
/// numbering of cells, the constants and the goal cells.
#[derive(Debug, Clone)]
pub struct HeadedGeometry {
    map: OccupancyMap,
    cells: CellIndex,
    config: HeadedConfig,
    goal_cells: Vec<bool>,
}

impl HeadedGeometry {
    fn new(map: &OccupancyMap, config: HeadedConfig) -> Result<Self, ScenarioError> {
        config.check()?;
        let map = resample(map, &config.cells)?;
        let cells = CellIndex::new(&map, config.selection)?;
        let [gx, gy] = config.goal;
        let goal_cells: Vec<bool> = cells
            .cells()
            .iter()
            .map(|&(x, y)| {
                let (cx, cy) = map.cell_centre(x, y);
                map.is_free(x as i64, y as i64)
                    && (cx - gx).hypot(cy - gy) <= config.goal_tolerance + 1e-9
            })
            .collect();
        if !goal_cells.iter().any(|&g| g) {
            return Err(ScenarioError::Config(format!(
                "headed.goal: no free cell centre lies within {} m of ({gx}, {gy})",
                config.goal_tolerance
            )));
        }
        Ok(Self {
            map,
            cells,
            config,
            goal_cells,
        })
    }

    /// The resampled map the states live on.
    pub fn map(&self) -> &OccupancyMap {
        &self.map
    }

    /// The numbering of cells.
    pub fn cells(&self) -> &CellIndex {
        &self.cells
    }

    /// The constants.
    pub fn config(&self) -> &HeadedConfig {
        &self.config
    }

    /// N, the cells.
    pub fn n_cells(&self) -> usize {
        self.cells.len()
    }

    /// The state of cell number `i` with heading `h` (an index of [`AXES`]).
    pub fn state(&self, i: usize, h: usize) -> usize {
        h * self.cells.len() + i
    }

    /// (cell number, heading) of state `s`.
    pub fn pose_of(&self, s: usize) -> (usize, usize) {
        (s % self.cells.len(), s / self.cells.len())
    }

    /// The grid cell (x, y) of state `s`.
    pub fn cell_of(&self, s: usize) -> (usize, usize) {
        self.cells.cells()[self.pose_of(s).0]
    }

    /// Whether `at_goal` in state `s` collects the goal reward.
    pub fn is_goal_state(&self, s: usize) -> bool {
        self.goal_cells[self.pose_of(s).0]
    }

    /// Whether the cell of state `s` is free.
    pub fn is_free_state(&self, s: usize) -> bool {
        let (x, y) = self.cell_of(s);
        self.map.is_free(x as i64, y as i64)
    }

    /// The true beam ranges (metres, capped) in state `s`, in config order.
    pub fn ranges(&self, s: usize) -> Vec<f64> {
        let facing = AXES[self.pose_of(s).1];
        beam_ranges(&self.map, &self.config.beams, self.cell_of(s), facing)
    }

    /// The cell number one step `step` from cell `i` (itself when blocked).
    pub fn step_cell(&self, i: usize, step: Step) -> usize {
        let (x, y) = self.cells.cells()[i];
        let (nx, ny) = (x as i64 + step.0, y as i64 + step.1);
        if self.map.is_free(x as i64, y as i64) && self.map.is_free(nx, ny) {
            self.cells.number_of(nx as usize, ny as usize).unwrap_or(i)
        } else {
            i
        }
    }

    /// The state after a noiseless action from `s` (`at_goal` stays).
    pub fn successor(&self, s: usize, action: usize) -> usize {
        let (i, h) = self.pose_of(s);
        match action {
            HEADED_FORWARD => self.state(self.step_cell(i, AXES[h]), h),
            TURN_LEFT => self.state(i, (h + 1) % 4),
            TURN_RIGHT => self.state(i, (h + 3) % 4),
            _ => s,
        }
    }

    fn forward_row(&self, s: usize) -> Vec<(usize, f64)> {
        let (i, h) = self.pose_of(s);
        let f = self.config.forward;
        let ahead = AXES[h];
        let left = left_of(ahead);
        let right = (-left.0, -left.1);
        let one = self.step_cell(i, ahead);
        let two = self.step_cell(one, ahead);
        let stay = (1.0 - f.advance - f.overshoot - 2.0 * f.drift).max(0.0);
        merge_row(
            [
                (one, f.advance),
                (two, f.overshoot),
                (self.step_cell(one, left), f.drift),
                (self.step_cell(one, right), f.drift),
                (i, stay),
            ]
            .into_iter()
            .map(|(c, p)| (self.state(c, h), p)),
        )
    }

    fn turn_row(&self, s: usize, quarter: usize) -> Vec<(usize, f64)> {
        let (i, h) = self.pose_of(s);
        let t = self.config.turn;
        let stay = (1.0 - t.quarter - t.half).max(0.0);
        merge_row(
            [
                ((h + quarter) % 4, t.quarter),
                ((h + 2) % 4, t.half),
                (h, stay),
            ]
            .into_iter()
            .map(|(k, p)| (self.state(i, k), p)),
        )
    }

    fn initial_belief(&self) -> Result<Vec<f64>, ScenarioError> {
        let n = self.cells.len();
        let mut b = vec![0.0; 4 * n];
        let sigma = self.config.start_sigma;
        for start in &self.config.starts {
            let h = AXES
                .iter()
                .position(|&d| d == start.facing.step())
                .unwrap_or(0);
            let weight = |i: usize| {
                let (x, y) = self.cells.cells()[i];
                if !self.map.is_free(x as i64, y as i64) {
                    return 0.0;
                }
                let (cx, cy) = self.map.cell_centre(x, y);
                let d2 = (cx - start.x).powi(2) + (cy - start.y).powi(2);
                if sigma == 0.0 {
                    0.0
                } else {
                    (-0.5 * d2 / (sigma * sigma)).exp()
                }
            };
            let mut weights: Vec<(usize, f64)> = (0..n)
                .map(|i| (i, weight(i)))
                .filter(|&(_, w)| w > 1e-6)
                .collect();
            if weights.is_empty() {
                match self.map.cell_at(start.x, start.y) {
                    Some((x, y))
                        if self.map.is_free(x as i64, y as i64)
                            && self.cells.number_of(x, y).is_some() =>
                    {
                        weights = vec![(self.cells.number_of(x, y).unwrap_or(0), 1.0)];
                    }
                    _ => {
                        return Err(ScenarioError::Config(format!(
                            "headed.starts: ({}, {}) is not in a free cell of the map",
                            start.x, start.y
                        )));
                    }
                }
            }
            add_start(&mut b, &weights, self.config.starts.len(), |i| {
                self.state(i, h)
            });
        }
        Ok(b)
    }

    fn build(&self) -> Result<Pomdp, ScenarioError> {
        let c = &self.config;
        let ns = 4 * self.cells.len();
        let initial = self.initial_belief()?;
        let reset = reset_transition(&initial)?;
        let sensors = Sensors::new(&c.beams, ns, |s| self.ranges(s))?;
        let mut rewards = vec![c.move_reward; ns * 4];
        for s in 0..ns {
            rewards[s * 4 + HEADED_AT_GOAL] = if self.is_goal_state(s) {
                c.goal_reward
            } else {
                c.wrong_goal_reward
            };
        }
        let names = ["e", "n", "w", "s"];
        let states = Space::named(
            (0..ns)
                .map(|s| {
                    let ((x, y), h) = (self.cell_of(s), self.pose_of(s).1);
                    format!("x{x}y{y}{}", names[h])
                })
                .collect(),
        );
        let actions = Space::named(HEADED_ACTIONS.map(String::from).to_vec());
        Ok(Pomdp::builder(states, actions, sensors.names)
            .discount(c.discount)
            .transition(
                HEADED_FORWARD,
                CsrMatrix::from_rows(ns, (0..ns).map(|s| self.forward_row(s)))?,
            )
            .transition(
                TURN_LEFT,
                CsrMatrix::from_rows(ns, (0..ns).map(|s| self.turn_row(s, 1)))?,
            )
            .transition(
                TURN_RIGHT,
                CsrMatrix::from_rows(ns, (0..ns).map(|s| self.turn_row(s, 3)))?,
            )
            .transition(HEADED_AT_GOAL, reset)
            .observation(HEADED_FORWARD, sensors.readings.clone())
            .observation(TURN_LEFT, sensors.readings.clone())
            .observation(TURN_RIGHT, sensors.readings)
            .observation(HEADED_AT_GOAL, sensors.silent)
            .rewards(rewards)
            .initial_belief(initial)
            .build()?)
    }
}
