//! The people-finding POMDP as a structured filter model: no tables, the
//! person's motion a sparse stencil, detection read from the per-pose
//! visibility lists.

use belief_filter::{FilterModel, GenerativeModel, Outcome};
use rand::{Rng, RngCore};

use crate::ScenarioError;
use crate::maps::OccupancyMap;
use crate::nav::AXES;

use super::{Layout, PeopleConfig};

/// Observation: the person was not seen this step.
pub const NOT_SEEN: usize = 0;
/// Observation: the person was seen (the hidden state is [`PeopleFinding::found`]).
pub const SEEN: usize = 1;
/// The action names, in action order: one navigation cell east, north, west, south.
pub const ACTION_NAMES: [&str; 4] = ["east", "north", "west", "south"];

/// The people-finding problem of section 7 (Figures 19-22).
///
/// **Visible part**: the robot pose, an index into [`Layout::nodes`]; it moves
/// deterministically by one navigation cell per action (a blocked move stays).
///
/// **Hidden part**: the person's cell (`0..n_cells`), plus one absorbing state
/// [`PeopleFinding::found`] (`n_cells`). A step is: the robot moves; the person
/// takes `person_substeps` random-walk sub-steps (the stencil); then, if the
/// person's cell is in view from the robot's new pose (line of sight within
/// `sensor_range`), the person is *found* with probability 1 − `false_negative`
/// and the hidden state becomes `found`. Out of view the person is never seen
/// (no false positives).
///
/// **Observations**: [`SEEN`] exactly when the state is `found`, else
/// [`NOT_SEEN`]; detection lives in the transition, so the observation is
/// deterministic in the state.
///
/// **Reward and end**: −1 per step taken while the person is not found, 0
/// from `found`; γ = 1. The step taken from `found` is a reset (the trial
/// ends there), so the return of a trial is minus the number of steps up to
/// and including the one in which the person was found: the time to find.
#[derive(Debug, Clone)]
pub struct PeopleFinding {
    config: PeopleConfig,
    layout: Layout,
    /// Per person cell, the sparse one-step motion `(s', p)`, sorted by s'.
    motion: Vec<Vec<(u32, f64)>>,
}

impl PeopleFinding {
    /// Builds the problem on `map` (any resolution that `config`'s cells are
    /// whole multiples of).
    ///
    /// # Errors
    /// [`ScenarioError::Config`] for an invalid configuration or start, and map errors.
    pub fn new(map: &OccupancyMap, config: PeopleConfig) -> Result<Self, ScenarioError> {
        let layout = Layout::new(map, &config)?;
        let motion = (0..layout.n_cells())
            .map(|s| stencil(&layout, s, &config))
            .collect();
        Ok(Self {
            config,
            layout,
            motion,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PeopleConfig {
        &self.config
    }

    /// The geometry.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Number of person cells.
    pub fn n_cells(&self) -> usize {
        self.layout.n_cells()
    }

    /// The absorbing hidden state "the person has been found".
    pub fn found(&self) -> usize {
        self.layout.n_cells()
    }

    /// The sparse one-step motion of the person from cell `s`: `(s', p)`
    /// sorted by s', summing to one.
    pub fn motion(&self, s: usize) -> &[(u32, f64)] {
        &self.motion[s]
    }

    /// The uniform belief over the person cells (the paper's initial belief).
    pub fn uniform(&self) -> Vec<f64> {
        let n = self.n_cells();
        let mut b = vec![1.0 / n as f64; n + 1];
        b[n] = 0.0;
        b
    }

    /// The person's motion only (eq. 34 without detection): `out = T_move b`
    /// on the person cells; `out[found] = belief[found]`.
    pub fn predict_motion(&self, belief: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        for (s, &p) in belief[..self.n_cells()].iter().enumerate() {
            if p != 0.0 {
                for &(t, q) in &self.motion[s] {
                    out[t as usize] += p * q;
                }
            }
        }
        out[self.found()] = belief[self.found()];
    }
}

/// The `person_substeps`-fold random walk from `s`: per sub-step, stay with
/// 1 − m, else move to each of the four neighbours with m / 4 (into a cell
/// that is not a person cell: stay).
fn stencil(layout: &Layout, s: usize, config: &PeopleConfig) -> Vec<(u32, f64)> {
    let m = config.person_move_probability;
    let mut row: Vec<(u32, f64)> = vec![(s as u32, 1.0)];
    for _ in 0..config.person_substeps {
        let mut next: Vec<(u32, f64)> = Vec::with_capacity(row.len() * 5);
        for &(c, p) in &row {
            let (x, y) = layout.cell(c as usize);
            next.push((c, p * (1.0 - m)));
            for (dx, dy) in AXES {
                let to = neighbour(layout, x, y, dx, dy).unwrap_or(c as usize);
                next.push((to as u32, p * m / 4.0));
            }
        }
        next.sort_unstable_by_key(|&(c, _)| c);
        next.dedup_by(|b, a| {
            if a.0 == b.0 {
                a.1 += b.1;
                true
            } else {
                false
            }
        });
        next.retain(|&(_, p)| p > 0.0);
        row = next;
    }
    row
}

fn neighbour(layout: &Layout, x: usize, y: usize, dx: i64, dy: i64) -> Option<usize> {
    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
    (nx >= 0 && ny >= 0)
        .then(|| layout.number_of(nx as usize, ny as usize))
        .flatten()
}

impl FilterModel for PeopleFinding {
    type Visible = usize;

    fn n_hidden(&self) -> usize {
        self.n_cells() + 1
    }

    fn n_actions(&self) -> usize {
        AXES.len()
    }

    fn n_observations(&self) -> usize {
        2
    }

    fn next_visible(&self, visible: &usize, action: usize) -> usize {
        self.layout.next(*visible, action)
    }

    /// Eq. 34: the person moves by the stencil, then the mass in view from
    /// the robot's new pose moves to `found` with probability 1 − false_negative.
    fn predict(&self, visible: &usize, belief: &[f64], action: usize, out: &mut [f64]) {
        self.predict_motion(belief, out);
        let seen = 1.0 - self.config.false_negative;
        let found = self.found();
        for &s in self.layout.visible(self.layout.next(*visible, action)) {
            let p = out[s as usize];
            out[found] += seen * p;
            out[s as usize] = p - seen * p;
        }
    }

    fn observation_likelihoods(&self, _: &usize, predicted: &[f64], _: usize, out: &mut [f64]) {
        let found = self.found();
        out[SEEN] = predicted[found];
        out[NOT_SEEN] = predicted[..found].iter().sum();
    }

    fn condition(
        &self,
        _: &usize,
        predicted: &[f64],
        _: usize,
        observation: usize,
        out: &mut [f64],
    ) {
        let found = self.found();
        out.fill(0.0);
        if observation == SEEN {
            out[found] = predicted[found];
        } else {
            out[..found].copy_from_slice(&predicted[..found]);
        }
    }
}

impl GenerativeModel for PeopleFinding {
    fn discount(&self) -> f64 {
        1.0
    }

    fn initial(&self) -> (usize, Vec<f64>) {
        (self.layout.start(), self.uniform())
    }

    fn sample_initial(&self, rng: &mut dyn RngCore) -> (usize, usize) {
        (self.layout.start(), rng.random_range(0..self.n_cells()))
    }

    /// Draws exactly `person_substeps + 1` uniform numbers per step whatever
    /// happens, so the person's path under a seed is the same for every
    /// controller until it is found (common random numbers).
    fn step(
        &self,
        visible: &usize,
        hidden: usize,
        action: usize,
        rng: &mut dyn RngCore,
    ) -> Outcome<usize> {
        let next = self.layout.next(*visible, action);
        let m = self.config.person_move_probability;
        let mut draws = [0.0f64; 9];
        for d in draws.iter_mut().take(self.config.person_substeps + 1) {
            *d = rng.random::<f64>();
        }
        if hidden == self.found() {
            return Outcome {
                visible: next,
                hidden,
                observation: SEEN,
                reward: 0.0,
                reset: true,
            };
        }
        let mut s = hidden;
        for &u in &draws[..self.config.person_substeps] {
            if u < m {
                let (dx, dy) = AXES[((u / m * 4.0) as usize).min(3)];
                let (x, y) = self.layout.cell(s);
                s = neighbour(&self.layout, x, y, dx, dy).unwrap_or(s);
            }
        }
        let detected = self.layout.sees(next, s)
            && draws[self.config.person_substeps] >= self.config.false_negative;
        Outcome {
            visible: next,
            hidden: if detected { self.found() } else { s },
            observation: if detected { SEEN } else { NOT_SEEN },
            reward: -1.0,
            reset: false,
        }
    }

    fn expected_reward(&self, _: &usize, belief: &[f64], _: usize) -> f64 {
        -(1.0 - belief[self.found()])
    }

    /// The step from `found` is the reset: its probability is the mass there.
    fn reset_probability(&self, _: &usize, belief: &[f64], _: usize) -> f64 {
        belief[self.found()]
    }
}
