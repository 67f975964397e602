//! The training beliefs of a navigation problem: episodes of a
//! goal-seeking collector, filtered exactly.

use std::sync::Arc;

use belief_filter::{BeliefSet, CollectParams, Controller, collect_episodes};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::settings::NavPolicy;
use crate::ScenarioError;
use crate::mdp::{MdpSolution, ValueIteration, solve_mdp};
use crate::nav::NavProblem;

/// The fully observed MDP of a navigation problem: its policy is the
/// shortest path to the goal (every motion costs the same), then `at_goal`.
pub fn nav_mdp<P: NavProblem + ?Sized>(nav: &P) -> Result<Arc<MdpSolution>, ScenarioError> {
    Ok(Arc::new(solve_mdp(nav.pomdp(), ValueIteration::default())?))
}

/// Training beliefs: episodes of [`GoalSeekingCollector`], filtered
/// exactly, restarting from b₀ at every `at_goal` and after
/// `settings.collect_horizon` steps, until `settings.beliefs` are kept.
pub fn collect_training_beliefs<P: NavProblem + ?Sized>(
    nav: &P,
    settings: &NavPolicy,
    seed: u64,
) -> Result<BeliefSet, ScenarioError> {
    let mut controller = GoalSeekingCollector::new(
        nav,
        nav_mdp(nav)?,
        settings.explore_probability,
        settings.declare_threshold,
    )?
    .with_motion(settings.collector_motion);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let params = CollectParams::new(settings.beliefs).horizon(settings.collect_horizon);
    Ok(collect_episodes(nav.pomdp(), &mut controller, &params, &mut rng)?.0)
}

/// How [`GoalSeekingCollector`] picks its motion when it neither explores
/// nor declares (`[policy] collector_motion`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollectorMotion {
    /// The motion of highest `Σ_s b(s) Q*(s, a)` (QMDP over the motions).
    #[default]
    Qmdp,
    /// The MDP's action in the most likely state (ties to the lower
    /// state), a motion drawn uniformly when that action is `at_goal` (the
    /// most likely state is a goal state but the belief is not yet
    /// confident enough to declare). Why for Longwood: with a bimodal b₀
    /// whose modes need different routes, QMDP's averaged values dither
    /// between them and its beliefs stay far from the goal
    /// (docs/longwood.md).
    Ml,
}

/// The belief-collection controller, after section 3's "exploration
/// actions and the MDP solution": with probability `explore_probability` a
/// motion drawn uniformly; otherwise `at_goal` if the belief's mass on goal
/// places is at least `declare_threshold`, else the motion of highest
/// `Σ_s b(s) Q*(s, a)` (QMDP over the motions; ties go to the later motion
/// of [`NavProblem::motions`]).
///
/// Why not the maximum-likelihood MDP action: on the Wean corridor it
/// declares as soon as the most likely state is the goal (14 motions on
/// average), so its episodes never reach the lab door, never return with a
/// known heading, and the sample holds almost no belief confident of the
/// goal (7 of 1,000 with P(goal) > 0.5, none above 0.7, measured on
/// thickwean): the support points then give the planner nothing to declare
/// from.
#[derive(Debug, Clone)]
pub struct GoalSeekingCollector {
    mdp: Arc<MdpSolution>,
    goal: Vec<bool>,
    motions: &'static [usize],
    at_goal: usize,
    explore_probability: f64,
    declare_threshold: f64,
    motion: CollectorMotion,
}

impl GoalSeekingCollector {
    /// The collector for `nav` with the solved MDP of its POMDP.
    ///
    /// # Errors
    /// [`ScenarioError::Config`] for a probability or threshold outside [0, 1].
    pub fn new<P: NavProblem + ?Sized>(
        nav: &P,
        mdp: Arc<MdpSolution>,
        explore_probability: f64,
        declare_threshold: f64,
    ) -> Result<Self, ScenarioError> {
        crate::check_probability("[policy] explore_probability", explore_probability)?;
        crate::check_probability("[policy] declare_threshold", declare_threshold)?;
        let goal = (0..nav.pomdp().n_states())
            .map(|s| nav.is_goal_state(s))
            .collect();
        Ok(Self {
            mdp,
            goal,
            motions: nav.motions(),
            at_goal: nav.at_goal(),
            explore_probability,
            declare_threshold,
            motion: CollectorMotion::Qmdp,
        })
    }

    /// The same collector choosing its motions by `motion`.
    #[must_use]
    pub fn with_motion(mut self, motion: CollectorMotion) -> Self {
        self.motion = motion;
        self
    }
}

impl Controller<()> for GoalSeekingCollector {
    fn act(&mut self, _: &(), belief: &[f64], rng: &mut dyn RngCore) -> usize {
        if rng.random::<f64>() < self.explore_probability {
            return self.motions[rng.random_range(0..self.motions.len())];
        }
        let at_goal: f64 = belief
            .iter()
            .zip(&self.goal)
            .filter(|(_, g)| **g)
            .map(|(p, _)| p)
            .sum();
        if at_goal >= self.declare_threshold {
            return self.at_goal;
        }
        if self.motion == CollectorMotion::Ml {
            let likely = (0..belief.len())
                .max_by(|&a, &b| belief[a].total_cmp(&belief[b]).then(b.cmp(&a)))
                .unwrap_or(0);
            let a = self.mdp.action(likely);
            return if a == self.at_goal {
                self.motions[rng.random_range(0..self.motions.len())]
            } else {
                a
            };
        }
        let q = self.mdp.belief_q(belief);
        self.motions
            .iter()
            .copied()
            .max_by(|&a, &b| q[a].partial_cmp(&q[b]).unwrap_or(std::cmp::Ordering::Equal))
            .unwrap_or(self.at_goal)
    }
}
