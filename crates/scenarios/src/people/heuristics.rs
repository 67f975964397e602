//! The hand-made controllers of Figure 22 (Closest, Densest, MDP) and the
//! fully observable bound, each driving the robot to one target pose.

use belief_filter::{Controller, GenerativeModel};
use belief_mdp::trial_rng;
use rand::RngCore;

use super::PeopleFinding;
use crate::mdp::argmax;

/// Drives to the nearest person cell of non-negligible probability: the
/// cell of probability at least `min_ratio / n_cells` whose
/// [`home`](super::Layout::home) pose is fewest moves away (ties: the lowest
/// cell). With false negatives no probability is ever exactly zero, so the
/// literal "non-zero" would never move; a ratio below 1 leaves out every
/// cell that was in view since the mass last flowed back.
#[derive(Debug, Clone)]
pub struct Closest<'a> {
    model: &'a PeopleFinding,
    min_ratio: f64,
}

impl<'a> Closest<'a> {
    /// The controller with threshold `min_ratio / n_cells`.
    pub fn new(model: &'a PeopleFinding, min_ratio: f64) -> Self {
        Self { model, min_ratio }
    }
}

impl Controller<usize> for Closest<'_> {
    fn act(&mut self, pose: &usize, belief: &[f64], _: &mut dyn RngCore) -> usize {
        let layout = self.model.layout();
        let n = self.model.n_cells();
        let threshold = self.min_ratio / n as f64;
        let target = (0..n)
            .filter(|&s| belief[s] >= threshold)
            .min_by_key(|&s| (layout.distance(*pose, layout.home(s)), s))
            .map_or_else(|| layout.home(argmax(&belief[..n])), |s| layout.home(s));
        layout.toward(*pose, target)
    }
}

/// Drives to the pose from which the most probability mass is in view
/// (ties: the nearest pose, then the lowest).
#[derive(Debug, Clone)]
pub struct Densest<'a> {
    model: &'a PeopleFinding,
}

impl<'a> Densest<'a> {
    /// The controller.
    pub fn new(model: &'a PeopleFinding) -> Self {
        Self { model }
    }
}

impl Controller<usize> for Densest<'_> {
    fn act(&mut self, pose: &usize, belief: &[f64], _: &mut dyn RngCore) -> usize {
        let layout = self.model.layout();
        let mut best = (f64::NEG_INFINITY, usize::MAX, 0);
        for u in 0..layout.nodes().len() {
            let mass: f64 = layout.visible(u).iter().map(|&s| belief[s as usize]).sum();
            let d = layout.distance(*pose, u);
            if mass > best.0 || (mass == best.0 && d < best.1) {
                best = (mass, d, u);
            }
        }
        layout.toward(*pose, best.2)
    }
}

/// The paper's "MDP" controller: drives to the maximum-likelihood cell of
/// the belief (its home pose; ties: the lowest cell). It is also the
/// collector of the sample beliefs.
#[derive(Debug, Clone)]
pub struct MostLikely<'a> {
    model: &'a PeopleFinding,
}

impl<'a> MostLikely<'a> {
    /// The controller.
    pub fn new(model: &'a PeopleFinding) -> Self {
        Self { model }
    }
}

impl Controller<usize> for MostLikely<'_> {
    fn act(&mut self, pose: &usize, belief: &[f64], _: &mut dyn RngCore) -> usize {
        let layout = self.model.layout();
        let s = argmax(&belief[..self.model.n_cells()]);
        layout.toward(*pose, layout.home(s))
    }
}

/// One trial of the fully observable (cheating) controller: it knows the
/// person's true cell at every step and drives to that cell's home pose.
/// The trial draws the same random numbers as [`belief_mdp::run_trial`]
/// with the same master seed and trial index (the same person path), and
/// returns the time to find (`None`: not found within `horizon` steps).
pub fn fully_observed_trial(
    model: &PeopleFinding,
    seed: u64,
    trial: usize,
    horizon: usize,
) -> Option<usize> {
    let mut rng = trial_rng(seed, trial);
    let layout = model.layout();
    let (mut pose, mut hidden) = model.sample_initial(&mut rng);
    for step in 0..horizon {
        let action = layout.toward(pose, layout.home(hidden));
        let outcome = model.step(&pose, hidden, action, &mut rng);
        if outcome.hidden == model.found() {
            return Some(step + 1);
        }
        pose = outcome.visible;
        hidden = outcome.hidden;
    }
    None
}
