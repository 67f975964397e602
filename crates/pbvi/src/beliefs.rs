//! The belief points: b₀ first, then the distinct beliefs met by a
//! uniformly random controller (Spaan & Vlassis 2005, section 4), and later
//! the beliefs the upper bound's trials visit.

use std::collections::HashMap;

use belief_filter::{Controller, collect_beliefs};
use pomdp_model::Pomdp;
use rand::{Rng, RngCore};

use crate::PbviError;
use crate::alpha::Belief;

/// Acts uniformly at random.
#[derive(Debug, Clone, Copy)]
pub struct RandomController {
    n_actions: usize,
}

impl RandomController {
    /// A controller over `n_actions` actions (at least one).
    pub fn new(n_actions: usize) -> Self {
        Self { n_actions }
    }
}

impl Controller<()> for RandomController {
    fn act(&mut self, _: &(), _: &[f64], rng: &mut dyn RngCore) -> usize {
        rng.random_range(0..self.n_actions)
    }
}

/// Distinct beliefs (bit for bit), in the order first met.
#[derive(Debug, Clone, Default)]
pub(crate) struct BeliefPoints {
    points: Vec<Belief>,
    index: HashMap<Vec<u64>, usize>,
}

impl BeliefPoints {
    /// Adds `belief` unless it is already there; returns its index and
    /// whether it is new.
    pub(crate) fn insert(&mut self, belief: Belief) -> (usize, bool) {
        let key: Vec<u64> = belief
            .iter()
            .flat_map(|(s, p)| [s as u64, p.to_bits()])
            .collect();
        if let Some(&i) = self.index.get(&key) {
            return (i, false);
        }
        let i = self.points.len();
        self.index.insert(key, i);
        self.points.push(belief);
        (i, true)
    }

    pub(crate) fn len(&self) -> usize {
        self.points.len()
    }

    pub(crate) fn get(&self, i: usize) -> &Belief {
        &self.points[i]
    }

    pub(crate) fn as_slice(&self) -> &[Belief] {
        &self.points
    }
}

/// b₀ and the distinct beliefs of `steps` steps of [`RandomController`],
/// filtered exactly (restarting at resets).
pub(crate) fn collect(
    pomdp: &Pomdp,
    steps: usize,
    rng: &mut dyn RngCore,
) -> Result<BeliefPoints, PbviError> {
    let mut points = BeliefPoints::default();
    points.insert(Belief::new(pomdp.initial_belief().to_vec()));
    let mut controller = RandomController::new(pomdp.n_actions());
    let set = collect_beliefs(pomdp, &mut controller, steps, rng)?;
    for j in 0..set.len() {
        points.insert(Belief::new(set.belief(j).to_vec()));
    }
    Ok(points)
}
