//! Seeded trials of a controller on a navigation problem, with the true
//! path of every trial kept, so a report can say where each controller
//! declared the goal, how close to a wall it drove and how far from the
//! goal it ended.

use belief_filter::{Controller, GenerativeModel, filter};
use belief_mdp::trial_rng;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::ScenarioError;
use crate::nav::{Distances, NavProblem};

/// How a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Ending {
    /// `at_goal` at the goal.
    Goal,
    /// `at_goal` anywhere else.
    WrongPlace,
    /// The horizon ran out before any `at_goal`.
    Undeclared,
}

/// Steps between the particle snapshots of trial 0.
pub const PARTICLE_EVERY: usize = 15;
/// Particles per snapshot.
pub const PARTICLES: usize = 200;

/// One trial: its return, how it ended and the true path of the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NavTrial {
    /// Total reward (undiscounted).
    pub reward: f64,
    /// How it ended.
    pub ending: Ending,
    /// The true place ([`NavProblem::place_of`]) at every step, the start
    /// first; the last is where the trial ended (`at_goal` does not move).
    pub positions: Vec<u32>,
    /// The true heading at the start.
    pub heading: u8,
    /// Distance (m) from the final place's centre to the goal point.
    pub goal_distance: f64,
    /// Mean over the path's places of their distance (m) to the nearest wall.
    pub wall_distance: f64,
    /// Trial 0 only (for the figures): every [`PARTICLE_EVERY`] steps and
    /// at the end, [`PARTICLES`] states drawn from the exact belief (on a
    /// random stream of their own, so the trial is the same with or without).
    pub particles: Vec<(u32, Vec<u32>)>,
}

impl NavTrial {
    /// Motions made (the declaration is not one).
    pub fn motions(&self) -> usize {
        self.positions.len() - 1
    }

    /// On a path (the corridor, whose places are consecutive positions):
    /// whether the robot went at least `margin` positions beyond `goal`
    /// (on the side away from its start) before the trial ended.
    pub fn passed_goal(&self, goal: usize, margin: usize) -> bool {
        self.first_beyond(goal, margin).is_some()
    }

    /// On a path: whether, after passing `goal` by `margin`, the robot came
    /// within `radius` positions of `landmark` before the trial ended.
    pub fn reached_after_passing(
        &self,
        goal: usize,
        margin: usize,
        landmark: usize,
        radius: usize,
    ) -> bool {
        self.first_beyond(goal, margin).is_some_and(|k| {
            self.positions[k..]
                .iter()
                .any(|&p| (p as usize).abs_diff(landmark) <= radius)
        })
    }

    fn first_beyond(&self, goal: usize, margin: usize) -> Option<usize> {
        let start = self.positions[0] as usize;
        self.positions.iter().position(|&p| {
            let p = p as usize;
            if start <= goal {
                p >= goal + margin
            } else {
                p + margin <= goal
            }
        })
    }
}

/// How many trials, how long, on which random streams.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrialParams {
    /// Trials.
    pub trials: usize,
    /// Steps per trial at most (a trial ends at `at_goal`).
    pub horizon: usize,
    /// Trial i runs on random stream i of this seed.
    pub seed: u64,
}

/// Runs the trials of `params` with controllers from `factory`, in
/// parallel, trial i on random stream i (the same trials for every
/// controller, whatever the thread count): the true state is drawn from
/// b₀, then each step the controller acts on the exact belief, the model is
/// simulated and the belief filtered, until `at_goal` or the horizon.
pub fn run_trials<P, K, F>(
    nav: &P,
    factory: F,
    params: TrialParams,
) -> Result<Vec<NavTrial>, ScenarioError>
where
    P: NavProblem + ?Sized,
    K: Controller<()>,
    F: Fn() -> K + Sync,
{
    let distances = Distances::new(nav);
    (0..params.trials)
        .into_par_iter()
        .map(|i| {
            let mut controller = factory();
            one_trial(nav, &distances, &mut controller, params, i)
        })
        .collect()
}

fn one_trial<P: NavProblem + ?Sized>(
    nav: &P,
    distances: &Distances,
    controller: &mut dyn Controller<()>,
    params: TrialParams,
    trial: usize,
) -> Result<NavTrial, ScenarioError> {
    let pomdp = nav.pomdp();
    let mut rng = trial_rng(params.seed, trial);
    let ((), mut state) = pomdp.sample_initial(&mut rng);
    let mut belief = pomdp.initial_belief().to_vec();
    controller.reset();
    let heading = nav.heading_of(state) as u8;
    let mut positions = vec![nav.place_of(state) as u32];
    let mut particles = Vec::new();
    let mut particle_rng = trial_rng(params.seed ^ 0x9e37_79b9_7f4a_7c15, trial);
    let mut snapshot = |step: usize, belief: &[f64]| {
        if trial == 0 {
            particles.push((step as u32, sample_states(belief, &mut particle_rng)));
        }
    };
    let mut reward = 0.0;
    let mut ending = Ending::Undeclared;
    for step in 0..params.horizon {
        if step % PARTICLE_EVERY == 0 {
            snapshot(step, &belief);
        }
        let action = controller.act(&(), &belief, &mut rng);
        let outcome = pomdp.step(&(), state, action, &mut rng);
        reward += outcome.reward;
        if action == nav.at_goal() {
            ending = if nav.is_goal_state(state) {
                Ending::Goal
            } else {
                Ending::WrongPlace
            };
            break;
        }
        belief = filter::step(pomdp, &(), &belief, action, outcome.observation)?.1;
        state = outcome.hidden;
        positions.push(nav.place_of(state) as u32);
    }
    snapshot(positions.len() - 1, &belief);
    let last = *positions.last().unwrap_or(&0) as usize;
    let wall_distance = positions
        .iter()
        .map(|&p| distances.wall[p as usize])
        .sum::<f64>()
        / positions.len() as f64;
    Ok(NavTrial {
        reward,
        ending,
        positions,
        heading,
        goal_distance: distances.goal[last],
        wall_distance,
        particles,
    })
}

/// [`PARTICLES`] states drawn from `belief` (inverse CDF on sorted uniforms).
fn sample_states(belief: &[f64], rng: &mut ChaCha8Rng) -> Vec<u32> {
    let mut u: Vec<f64> = (0..PARTICLES).map(|_| rng.random::<f64>()).collect();
    u.sort_by(f64::total_cmp);
    let mut out = Vec::with_capacity(PARTICLES);
    let (mut cum, mut s) = (0.0, 0);
    for v in u {
        while s + 1 < belief.len() && cum + belief[s] < v {
            cum += belief[s];
            s += 1;
        }
        out.push(s as u32);
    }
    out
}
