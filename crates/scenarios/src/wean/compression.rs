//! Figure 12: beliefs gathered on the 799-state map by a heuristic
//! controller, for the PCA and E-PCA fits.

use std::collections::VecDeque;

use belief_filter::{BeliefSet, Controller, filter};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::ScenarioError;
use crate::mdp::argmax;
use crate::nav::{AXES, GridNavigation};
use crate::navigation::MapCompression;

/// The collection controller of Figure 12 ("a heuristic controller"):
/// goal-directed wandering. It keeps a goal cell drawn uniformly among the
/// free cells; each step it takes the most likely cell of the belief and
/// the move that shortens the shortest free path from there to the goal
/// (ties: east, north, west, south), drawing a new goal when the most
/// likely cell reaches it. With probability `explore_probability` it moves
/// in a uniformly random direction instead. So the robot crosses the map,
/// as a robot sent on errands would, and its belief goes through global
/// uncertainty, several modes and a single peak.
pub struct WanderingController<'a> {
    nav: &'a GridNavigation,
    explore_probability: f64,
    free: Vec<usize>,
    goal: Option<usize>,
    /// BFS distance (in moves) of every state to the goal; `u32::MAX` when unreachable.
    distance: Vec<u32>,
}

impl<'a> WanderingController<'a> {
    /// A controller on `nav` exploring with the given probability.
    pub fn new(nav: &'a GridNavigation, explore_probability: f64) -> Result<Self, ScenarioError> {
        if !(0.0..=1.0).contains(&explore_probability) {
            return Err(ScenarioError::Config(format!(
                "explore_probability = {explore_probability} must lie in [0, 1]"
            )));
        }
        let free: Vec<usize> = (0..nav.pomdp().n_states())
            .filter(|&s| nav.is_free_state(s))
            .collect();
        Ok(Self {
            nav,
            explore_probability,
            free,
            goal: None,
            distance: Vec::new(),
        })
    }

    fn set_goal(&mut self, goal: usize) {
        let n = self.nav.pomdp().n_states();
        self.distance = vec![u32::MAX; n];
        self.distance[goal] = 0;
        let mut queue = VecDeque::from([goal]);
        while let Some(s) = queue.pop_front() {
            for a in 0..AXES.len() {
                let t = self.nav.neighbour(s, a);
                if self.distance[t] == u32::MAX {
                    self.distance[t] = self.distance[s] + 1;
                    queue.push_back(t);
                }
            }
        }
        self.goal = Some(goal);
    }
}

impl Controller<()> for WanderingController<'_> {
    fn act(&mut self, _: &(), belief: &[f64], rng: &mut dyn RngCore) -> usize {
        let here = argmax(belief);
        if self.goal.is_none_or(|g| g == here) && !self.free.is_empty() {
            let goal = self.free[rng.random_range(0..self.free.len())];
            self.set_goal(goal);
        }
        if rng.random::<f64>() < self.explore_probability {
            return rng.random_range(0..AXES.len());
        }
        (0..AXES.len())
            .min_by_key(|&a| self.distance[self.nav.neighbour(here, a)])
            .unwrap_or(0)
    }

    fn reset(&mut self) {
        self.goal = None;
    }
}

/// Gathers the beliefs of Figure 12: episodes of `episode_steps` steps,
/// each from b₀ (uniform over the free cells) and a true cell drawn from
/// it, with the [`WanderingController`] and the exact filter; the belief
/// at every step is kept (the first of each episode is b₀).
pub fn collect_grid_beliefs(
    nav: &GridNavigation,
    settings: &MapCompression,
    seed: u64,
) -> Result<BeliefSet, ScenarioError> {
    let pomdp = nav.pomdp();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut controller = WanderingController::new(nav, settings.explore_probability)?;
    let mut set = BeliefSet::new(pomdp.n_states());
    while set.len() < settings.beliefs {
        let mut state = pomdp.sample_initial_state(&mut rng);
        let mut belief = pomdp.initial_belief().to_vec();
        controller.reset();
        for _ in 0..settings.episode_steps {
            if set.len() == settings.beliefs {
                break;
            }
            set.push(&belief);
            let action = controller.act(&(), &belief, &mut rng);
            let step = pomdp.sample(state, action, &mut rng);
            belief = filter::step(pomdp, &(), &belief, action, step.observation)?.1;
            state = step.next_state;
        }
    }
    Ok(set)
}
