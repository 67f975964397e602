//! The toy POMDP of section 3 (Figure 7) assembled from a [`ToyConfig`].

use pomdp_model::{CsrMatrix, Pomdp, Space};

use crate::von_mises::von_mises_pmf;
use crate::{ScenarioError, ToyConfig};

/// Action `left`: move `step` cells down the corridor with von Mises noise.
pub const LEFT: usize = 0;
/// Action `right`: move `step` cells up the corridor with von Mises noise.
pub const RIGHT: usize = 1;
/// Action `sense_corridor`: observe which corridor, correctly.
pub const SENSE: usize = 2;
/// Action `declare_goal`: collect the goal reward or penalty and reset.
pub const DECLARE: usize = 3;

/// The toy problem: two circular corridors of N cells (|S| = 2N), actions
/// left, right, sense_corridor, declare_goal, and N + 2 observations (N
/// position readings, then "corridor 0" and "corridor 1").
///
/// State `c·N + p` is position p of corridor c. Motion and position readings
/// are discretised von Mises distributions that wrap around; both act the
/// same way in both corridors, so only `sense_corridor` says anything about
/// the corridor. `declare_goal` resets to the initial belief, and its
/// observation (reading 0 with certainty) carries no information.
#[derive(Debug, Clone)]
pub struct Toy {
    config: ToyConfig,
    pomdp: Pomdp,
}

impl Toy {
    /// Checks the configuration and builds the validated POMDP.
    pub fn new(config: ToyConfig) -> Result<Self, ScenarioError> {
        config.check()?;
        let pomdp = build(&config)?;
        Ok(Self { config, pomdp })
    }

    /// The constants the problem was built from.
    pub fn config(&self) -> &ToyConfig {
        &self.config
    }

    /// The POMDP.
    pub fn pomdp(&self) -> &Pomdp {
        &self.pomdp
    }

    /// N, the positions per corridor.
    pub fn positions(&self) -> usize {
        self.config.positions
    }

    /// The state index of `position` in `corridor` (0 or 1).
    pub fn state(&self, corridor: usize, position: usize) -> usize {
        corridor * self.config.positions + position
    }

    /// The corridor (0 or 1) of a state.
    pub fn corridor_of(&self, state: usize) -> usize {
        state / self.config.positions
    }

    /// The position of a state within its corridor.
    pub fn position_of(&self, state: usize) -> usize {
        state % self.config.positions
    }

    /// Whether `declare_goal` in `state` collects the goal reward.
    pub fn in_goal_region(&self, state: usize) -> bool {
        in_goal_region(
            &self.config,
            self.corridor_of(state),
            self.position_of(state),
        )
    }

    /// The probability of each corridor under a belief.
    pub fn corridor_probabilities(&self, belief: &[f64]) -> [f64; 2] {
        let n = self.config.positions;
        [belief[..n].iter().sum(), belief[n..].iter().sum()]
    }
}

/// Circular distance between two cells of a corridor of `n` cells.
fn circular_distance(a: usize, b: usize, n: usize) -> usize {
    let d = a.abs_diff(b);
    d.min(n - d)
}

fn in_goal_region(config: &ToyConfig, corridor: usize, position: usize) -> bool {
    circular_distance(position, config.goals[corridor], config.positions) <= config.goal_half_width
}

fn build(config: &ToyConfig) -> Result<Pomdp, ScenarioError> {
    let n = config.positions;
    let ns = 2 * n;
    let nz = n + 2;
    let states = Space::named(
        (0..2)
            .flat_map(|c| (0..n).map(move |p| format!("c{c}p{p}")))
            .collect(),
    );
    let actions = Space::named(
        ["left", "right", "sense_corridor", "declare_goal"]
            .map(String::from)
            .to_vec(),
    );
    let observations = Space::named(
        (0..n)
            .map(|z| format!("z{z}"))
            .chain(["corridor0".to_string(), "corridor1".to_string()])
            .collect(),
    );

    // Left/right: the same von Mises row in both corridors, about p ∓ step.
    let motion = |shift: usize| {
        CsrMatrix::from_rows(
            ns,
            (0..ns).map(|s| {
                let (c, p) = (s / n, s % n);
                let mean = ((p + shift) % n) as f64;
                sparse_row(c * n, &von_mises_pmf(n, mean, config.motion_concentration))
            }),
        )
    };
    let initial: Vec<f64> = {
        let position = von_mises_pmf(n, config.initial_mean, config.initial_concentration);
        position.iter().chain(&position).map(|p| 0.5 * p).collect()
    };
    let reset = CsrMatrix::from_rows(ns, (0..ns).map(|_| sparse_row(0, &initial)))?;

    // Position reading after a move: von Mises about the true position mod N.
    let reading = CsrMatrix::from_rows(
        nz,
        (0..ns).map(|s| {
            sparse_row(
                0,
                &von_mises_pmf(n, (s % n) as f64, config.observation_concentration),
            )
        }),
    )?;
    let sense = CsrMatrix::from_rows(nz, (0..ns).map(|s| vec![(n + s / n, 1.0)]))?;
    let silent = CsrMatrix::from_rows(nz, (0..ns).map(|_| vec![(0, 1.0)]))?;

    let mut rewards = vec![0.0; ns * 4];
    for s in 0..ns {
        rewards[s * 4 + LEFT] = config.move_reward;
        rewards[s * 4 + RIGHT] = config.move_reward;
        rewards[s * 4 + SENSE] = config.sense_reward;
        rewards[s * 4 + DECLARE] = if in_goal_region(config, s / n, s % n) {
            config.goal_reward
        } else {
            config.wrong_goal_reward
        };
    }

    Ok(Pomdp::builder(states, actions, observations)
        .discount(config.discount)
        .transition(LEFT, motion(n - config.step)?)
        .transition(RIGHT, motion(config.step)?)
        .transition(SENSE, CsrMatrix::identity(ns))
        .transition(DECLARE, reset)
        .observation(LEFT, reading.clone())
        .observation(RIGHT, reading)
        .observation(SENSE, sense)
        .observation(DECLARE, silent)
        .rewards(rewards)
        .initial_belief(initial)
        .build()?)
}

/// `(offset + k, p_k)` for every non-zero `p_k`.
fn sparse_row(offset: usize, p: &[f64]) -> Vec<(usize, f64)> {
    p.iter()
        .enumerate()
        .filter(|&(_, &v)| v > 0.0)
        .map(|(k, &v)| (offset + k, v))
        .collect()
}
