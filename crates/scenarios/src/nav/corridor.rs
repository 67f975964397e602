//! The corridor problem of Figures 16 and 17: the robot on a path along a
//! corridor, facing one of its two ways, with actions forward, backward and
//! `at_goal`.

use pomdp_model::{CsrMatrix, Pomdp, Space};
use serde::{Deserialize, Serialize};

use super::beams::{BeamParams, Step, left_of};
use super::{Sensors, add_start, beam_ranges, check_goal_problem, merge_row, reset_transition};
use crate::ScenarioError;
use crate::maps::{OccupancyMap, ResampleParams, resample};

/// A compass heading on the map (east is +x, north is +y).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Compass {
    /// +x.
    East,
    /// +y.
    North,
    /// −x.
    West,
    /// −y.
    South,
}

impl Compass {
    /// The grid step of this heading.
    pub fn step(self) -> Step {
        match self {
            Self::East => (1, 0),
            Self::North => (0, 1),
            Self::West => (-1, 0),
            Self::South => (0, -1),
        }
    }
}

/// A beam direction relative to the way the robot faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RelativeBeam {
    /// Straight ahead.
    Front,
    /// Straight behind.
    Back,
    /// 90° to the left.
    Left,
    /// 90° to the right.
    Right,
    /// The longer of the left and right beams: a side-looking sensor that
    /// does not know which side it saw (it detects openings, not their side).
    Side,
}

impl RelativeBeam {
    /// The grid steps this sensor looks along (two for [`RelativeBeam::Side`]).
    pub(super) fn steps(self, facing: Step) -> Vec<Step> {
        let l = left_of(facing);
        let r = (-l.0, -l.1);
        match self {
            Self::Front => vec![facing],
            Self::Back => vec![(-facing.0, -facing.1)],
            Self::Left => vec![l],
            Self::Right => vec![r],
            Self::Side => vec![l, r],
        }
    }
}

/// One range sensor of the corridor robot: its direction, binning and noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeamSpec {
    /// Where it looks, relative to the way the robot faces.
    pub direction: RelativeBeam,
    /// Readings are capped here (metres).
    pub max_range: f64,
    /// Width of a reading bin (metres).
    pub bin: f64,
    /// P(the true bin); the rest goes to the two neighbouring bins.
    pub hit_probability: f64,
}

impl BeamSpec {
    /// The binning and noise.
    pub fn params(&self) -> BeamParams {
        BeamParams {
            max_range: self.max_range,
            bin: self.bin,
            hit_probability: self.hit_probability,
        }
    }
}

/// One mode of the initial belief.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// x in metres (snapped to the nearest path position).
    pub x: f64,
    /// y in metres.
    pub y: f64,
    /// The way the robot faces; must be along the path there.
    pub facing: Compass,
}

/// The constants of a corridor problem (`docs/wean.md` gives the reasons).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorridorConfig {
    /// Cell side and the free/occupied rule used to resample the map.
    pub cells: ResampleParams,
    /// Way points in metres; the path visits every cell between consecutive
    /// points, which must share a row or a column. Every path cell must be free.
    pub path: Vec<[f64; 2]>,
    /// The goal point in metres (snapped to the nearest path position).
    pub goal: [f64; 2],
    /// `at_goal` pays off at positions whose centre is within this many
    /// metres of the goal position's centre (the paper: 0.1 m, one cell).
    pub goal_tolerance: f64,
    /// The modes of the initial belief, equally weighted.
    pub starts: Vec<Start>,
    /// Standard deviation (metres) of the position about each start.
    pub start_sigma: f64,
    /// P(a motion advances exactly one cell).
    pub move_probability: f64,
    /// P(a motion advances two cells). The rest leaves the robot in place.
    pub overshoot_probability: f64,
    /// The range sensors.
    pub beams: Vec<BeamSpec>,
    /// R(s, at_goal) at the goal.
    pub goal_reward: f64,
    /// R(s, at_goal) anywhere else.
    pub wrong_goal_reward: f64,
    /// R(s, forward) = R(s, backward).
    pub move_reward: f64,
    /// γ (the paper: 1; trials end at `at_goal`).
    pub discount: f64,
}

impl CorridorConfig {
    /// Checks every value that does not need the map; the error names the field.
    pub fn check(&self) -> Result<(), ScenarioError> {
        let bad = |m: String| Err(ScenarioError::Config(format!("corridor.{m}")));
        if self.path.len() < 2 {
            return bad("path needs at least two way points".into());
        }
        if self.starts.is_empty() {
            return bad("starts needs at least one start".into());
        }
        let p = [self.move_probability, self.overshoot_probability];
        if p.iter().any(|q| !(0.0..=1.0).contains(q))
            || self.move_probability + self.overshoot_probability > 1.0 + 1e-12
        {
            return bad(format!(
                "move_probability = {} and overshoot_probability = {} must be probabilities \
                 summing to at most 1",
                self.move_probability, self.overshoot_probability
            ));
        }
        if !(self.start_sigma.is_finite() && self.start_sigma >= 0.0) {
            return bad(format!("start_sigma = {} must be >= 0", self.start_sigma));
        }
        if !(self.goal_tolerance.is_finite() && self.goal_tolerance >= 0.0) {
            return bad(format!(
                "goal_tolerance = {} must be >= 0",
                self.goal_tolerance
            ));
        }
        check_goal_problem(
            "corridor",
            &self.beams,
            [self.goal_reward, self.wrong_goal_reward, self.move_reward],
            self.discount,
        )
    }
}

/// Action `forward`: drive one cell the way the robot faces (with noise).
pub const FORWARD: usize = 0;
/// Action `backward`: drive one cell the other way (with noise), keeping the heading.
pub const BACKWARD: usize = 1;
/// Action `at_goal`: declare the goal; pays off or is penalised, and ends the trial.
pub const AT_GOAL: usize = 2;

/// The corridor POMDP. Positions 0..N−1 are consecutive cells of the path;
/// state `h·N + i` is position i facing the path's forward direction
/// (h = 0) or its backward direction (h = 1), so |S| = 2N. `at_goal`
/// resets to the initial belief, so every trial ends there.
#[derive(Debug, Clone)]
pub struct CorridorNavigation {
    layout: Layout,
    pomdp: Pomdp,
}

/// Everything but the POMDP: the path on the map and the constants.
#[derive(Debug, Clone)]
struct Layout {
    map: OccupancyMap,
    config: CorridorConfig,
    positions: Vec<(usize, usize)>,
    directions: Vec<Step>,
    goal: usize,
    goal_positions: Vec<bool>,
}

impl CorridorNavigation {
    /// Resamples `map`, lays the path and builds the POMDP.
    pub fn new(map: &OccupancyMap, config: CorridorConfig) -> Result<Self, ScenarioError> {
        config.check()?;
        let map = resample(map, &config.cells)?;
        let positions = lay_path(&map, &config.path)?;
        let directions = (0..positions.len())
            .map(|i| {
                let (a, b) = if i + 1 < positions.len() {
                    (positions[i], positions[i + 1])
                } else {
                    (positions[i - 1], positions[i])
                };
                (b.0 as i64 - a.0 as i64, b.1 as i64 - a.1 as i64)
            })
            .collect();
        let goal = nearest(&map, &positions, config.goal[0], config.goal[1]);
        let centre = |i: usize| map.cell_centre(positions[i].0, positions[i].1);
        let (gx, gy) = centre(goal);
        let goal_positions = (0..positions.len())
            .map(|i| {
                let (x, y) = centre(i);
                (x - gx).hypot(y - gy) <= config.goal_tolerance + 1e-9
            })
            .collect();
        let layout = Layout {
            map,
            config,
            positions,
            directions,
            goal,
            goal_positions,
        };
        let pomdp = layout.build()?;
        Ok(Self { layout, pomdp })
    }

    /// The resampled map.
    pub fn map(&self) -> &OccupancyMap {
        &self.layout.map
    }

    /// The constants.
    pub fn config(&self) -> &CorridorConfig {
        &self.layout.config
    }

    /// The POMDP.
    pub fn pomdp(&self) -> &Pomdp {
        &self.pomdp
    }

    /// N, the positions along the path.
    pub fn n_positions(&self) -> usize {
        self.layout.positions.len()
    }

    /// The cell of each position.
    pub fn positions(&self) -> &[(usize, usize)] {
        &self.layout.positions
    }

    /// The state of position `i` with heading `h` (0 forward, 1 backward).
    pub fn state(&self, i: usize, h: usize) -> usize {
        h * self.layout.positions.len() + i
    }

    /// (position, heading) of a state.
    pub fn pose_of(&self, s: usize) -> (usize, usize) {
        (
            s % self.layout.positions.len(),
            s / self.layout.positions.len(),
        )
    }

    /// The position whose cell centre is nearest (x, y) metres.
    pub fn nearest_position(&self, x: f64, y: f64) -> usize {
        nearest(&self.layout.map, &self.layout.positions, x, y)
    }

    /// The goal position.
    pub fn goal(&self) -> usize {
        self.layout.goal
    }

    /// Whether `at_goal` at position `i` collects the goal reward.
    pub fn is_goal_position(&self, i: usize) -> bool {
        self.layout.goal_positions[i]
    }

    /// The compass step the robot faces in state `s`.
    pub fn facing(&self, s: usize) -> Step {
        self.layout.facing(s)
    }

    /// The true beam ranges (metres, capped) in state `s`, in config order.
    pub fn ranges(&self, s: usize) -> Vec<f64> {
        self.layout.ranges(s)
    }
}

impl Layout {
    fn state(&self, i: usize, h: usize) -> usize {
        h * self.positions.len() + i
    }

    fn pose_of(&self, s: usize) -> (usize, usize) {
        (s % self.positions.len(), s / self.positions.len())
    }

    fn facing(&self, s: usize) -> Step {
        let (i, h) = self.pose_of(s);
        let d = self.directions[i];
        if h == 0 { d } else { (-d.0, -d.1) }
    }

    fn ranges(&self, s: usize) -> Vec<f64> {
        let (i, _) = self.pose_of(s);
        beam_ranges(
            &self.map,
            &self.config.beams,
            self.positions[i],
            self.facing(s),
        )
    }

    /// The position after `cells` cells of travel from `i` in path direction
    /// `sign` (±1), stopping at the path's ends (walls block).
    fn advance(&self, i: usize, sign: i64, cells: i64) -> usize {
        (i as i64 + sign * cells).clamp(0, self.positions.len() as i64 - 1) as usize
    }

    fn initial_belief(&self) -> Result<Vec<f64>, ScenarioError> {
        let n = self.positions.len();
        let mut b = vec![0.0; 2 * n];
        let sigma_cells = self.config.start_sigma / self.map.resolution();
        for start in &self.config.starts {
            let i = nearest(&self.map, &self.positions, start.x, start.y);
            let step = start.facing.step();
            let d = self.directions[i];
            let h = if step == d {
                0
            } else if step == (-d.0, -d.1) {
                1
            } else {
                return Err(ScenarioError::Config(format!(
                    "corridor.starts: facing {:?} at ({}, {}) is not along the path",
                    start.facing, start.x, start.y
                )));
            };
            let weights: Vec<(usize, f64)> = if sigma_cells == 0.0 {
                vec![(i, 1.0)]
            } else {
                let reach = (3.0 * sigma_cells).ceil() as i64;
                (-reach..=reach)
                    .filter_map(|k| {
                        let j = i as i64 + k;
                        (0..n as i64)
                            .contains(&j)
                            .then(|| (j as usize, (-0.5 * (k as f64 / sigma_cells).powi(2)).exp()))
                    })
                    .collect()
            };
            add_start(&mut b, &weights, self.config.starts.len(), |j| {
                self.state(j, h)
            });
        }
        Ok(b)
    }

    fn build(&self) -> Result<Pomdp, ScenarioError> {
        let c = &self.config;
        let n = self.positions.len();
        let ns = 2 * n;
        let stay = 1.0 - c.move_probability - c.overshoot_probability;
        let motion = |direction: i64| {
            CsrMatrix::from_rows(
                ns,
                (0..ns).map(|s| {
                    let (i, h) = self.pose_of(s);
                    let sign = direction * if h == 0 { 1 } else { -1 };
                    merge_row(
                        [
                            (1, c.move_probability),
                            (2, c.overshoot_probability),
                            (0, stay),
                        ]
                        .into_iter()
                        .map(|(k, p)| (self.state(self.advance(i, sign, k), h), p)),
                    )
                }),
            )
        };
        let initial = self.initial_belief()?;
        let reset = reset_transition(&initial)?;
        let sensors = Sensors::new(&c.beams, ns, |s| self.ranges(s))?;
        let mut rewards = vec![0.0; ns * 3];
        for s in 0..ns {
            rewards[s * 3 + FORWARD] = c.move_reward;
            rewards[s * 3 + BACKWARD] = c.move_reward;
            rewards[s * 3 + AT_GOAL] = if self.goal_positions[self.pose_of(s).0] {
                c.goal_reward
            } else {
                c.wrong_goal_reward
            };
        }
        let states = Space::named(
            (0..ns)
                .map(|s| {
                    let (i, h) = self.pose_of(s);
                    format!("p{i}{}", if h == 0 { "f" } else { "b" })
                })
                .collect(),
        );
        let actions = Space::named(
            ["forward", "backward", "at_goal"]
                .map(String::from)
                .to_vec(),
        );
        Ok(Pomdp::builder(states, actions, sensors.names)
            .discount(c.discount)
            .transition(FORWARD, motion(1)?)
            .transition(BACKWARD, motion(-1)?)
            .transition(AT_GOAL, reset)
            .observation(FORWARD, sensors.readings.clone())
            .observation(BACKWARD, sensors.readings)
            .observation(AT_GOAL, sensors.silent)
            .rewards(rewards)
            .initial_belief(initial)
            .build()?)
    }
}

/// The index of the position whose cell centre is nearest (x, y) metres.
fn nearest(map: &OccupancyMap, positions: &[(usize, usize)], x: f64, y: f64) -> usize {
    let d = |&(cx, cy): &(usize, usize)| {
        let (px, py) = map.cell_centre(cx, cy);
        (px - x).hypot(py - y)
    };
    (0..positions.len())
        .min_by(|&a, &b| d(&positions[a]).total_cmp(&d(&positions[b])))
        .unwrap_or(0)
}

/// The cells visited by the path, each way point snapped to its cell.
fn lay_path(map: &OccupancyMap, path: &[[f64; 2]]) -> Result<Vec<(usize, usize)>, ScenarioError> {
    let cell = |p: &[f64; 2]| {
        map.cell_at(p[0], p[1]).ok_or_else(|| {
            ScenarioError::Config(format!(
                "corridor.path: way point ({}, {}) lies outside the {} x {} m map",
                p[0],
                p[1],
                map.extent().0,
                map.extent().1
            ))
        })
    };
    let mut cells = vec![cell(&path[0])?];
    for pair in path.windows(2) {
        let (a, b) = (cell(&pair[0])?, cell(&pair[1])?);
        if a.0 != b.0 && a.1 != b.1 {
            return Err(ScenarioError::Config(format!(
                "corridor.path: ({}, {}) to ({}, {}) is neither a row nor a column of cells",
                pair[0][0], pair[0][1], pair[1][0], pair[1][1]
            )));
        }
        let step = (
            (b.0 as i64 - a.0 as i64).signum(),
            (b.1 as i64 - a.1 as i64).signum(),
        );
        let mut at = a;
        while at != b {
            at = (
                (at.0 as i64 + step.0) as usize,
                (at.1 as i64 + step.1) as usize,
            );
            if cells.contains(&at) {
                return Err(ScenarioError::Config(format!(
                    "corridor.path visits cell {at:?} twice"
                )));
            }
            cells.push(at);
        }
    }
    if cells.len() < 2 {
        return Err(ScenarioError::Config(
            "corridor.path covers a single cell".into(),
        ));
    }
    if let Some(&(x, y)) = cells
        .iter()
        .find(|&&(x, y)| !map.is_free(x as i64, y as i64))
    {
        let (mx, my) = map.cell_centre(x, y);
        return Err(ScenarioError::Config(format!(
            "corridor.path crosses cell ({x}, {y}) at ({mx:.2}, {my:.2}) m, which is not free"
        )));
    }
    Ok(cells)
}
