//! The paper's policy: compress the belief, then act greedily on the
//! low-dimensional belief MDP that value iteration solved (Table 2).
use belief_filter::{Controller, GenerativeModel};
use epca::Compressor;
use fvi::{Averager, ContinuousMdp};
use rand::RngCore;

use crate::controller::PlanCore;
use crate::{BeliefMdp, BeliefMdpError, ControllerFailures};

/// Acts as the policy of Table 2 does: the exact belief b (kept by the
/// caller's Bayes filter) is compressed to b̃ (eq. 26, warm-started from the
/// previous step's b̃) and the action is greedy on the low-dimensional model
/// at b̃, built exactly as the planner builds it at a support point:
///
/// `a* = argmax_a  R̃(b̃,a) + γ Σ_j T̃(b̃,a,b̃*_j) V(b̃*_j)`  (eq. 30 at b̃)
///
/// with `R̃(b̃,a) = Σ_s R(s,a) b̂(s)` on the reconstruction b̂ of b̃ (eq. 28,
/// 31-32), and `T̃(b̃,a,b̃*_j) = Σ_z p(z|b̂_a) w(b̃*_j, b̃'_z)` (eq. 33-36: b̂
/// predicted, updated on each z, the posterior compressed to b̃'_z, then
/// spread over the support points by the averager's weights w). The
/// reset mass ends the episode (γ = 1) or leads to b̃₀ (γ < 1), as in
/// [`BeliefMdp`]. The exact belief enters only through b̃: this is what the
/// compressed representation alone achieves. Ties go to the lowest action.
///
/// `act` cannot return an error. If the compressor fails on the current
/// belief, the previous coordinates are kept (b̃₀ at the start of an
/// episode); if an action's model fails, it is skipped; if all fail, action
/// 0 is taken. Each is counted ([`CompressedModelController::failures`],
/// shared with every clone).
pub struct CompressedModelController<'a, 'm, M: GenerativeModel, C, A> {
    core: PlanCore<'a, 'm, M, C, A>,
}

impl<M: GenerativeModel, C, A> Clone for CompressedModelController<'_, '_, M, C, A> {
    fn clone(&self) -> Self {
        Self {
            core: self.core.clone(),
        }
    }
}

impl<'a, 'm, M, C, A> CompressedModelController<'a, 'm, M, C, A>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    A: Averager,
{
    /// A controller greedy on `values` (one per support point of `averager`,
    /// whose points are coordinates of `mdp`'s compressor).
    ///
    /// # Errors
    /// [`BeliefMdpError::SizeMismatch`] when the averager's dimension is not the compressor's
    /// number of bases or `values` is not one per support point.
    pub fn new(
        mdp: &'a BeliefMdp<'m, M, C>,
        averager: &'a A,
        values: &'a [f64],
    ) -> Result<Self, BeliefMdpError> {
        Ok(Self {
            core: PlanCore::new(mdp, averager, values)?,
        })
    }

    /// The coordinates b̃ of the last belief acted on.
    pub fn coordinates(&self) -> Option<&[f64]> {
        self.core.coordinates()
    }

    /// How many compressions or action models failed, and how many steps
    /// fell back to action 0, so far, over this controller and all its clones.
    pub fn failures(&self) -> ControllerFailures {
        self.core.failures.snapshot()
    }

    /// `R̃(b̃,a) + γ Σ_j T̃(b̃,a,b̃*_j) V(b̃*_j)` for every action a (eq. 30
    /// at the point b̃, which need not be a support point).
    pub fn action_values(&self, coordinates: &[f64]) -> Vec<Result<f64, BeliefMdpError>> {
        let PlanCore {
            mdp,
            averager,
            values,
            ..
        } = self.core;
        let gamma = mdp.model().discount();
        (0..mdp.model().n_actions())
            .map(|a| {
                let model = mdp.action_model(coordinates, a)?;
                let mut future = 0.0;
                for (p, next) in &model.successors {
                    future += p * averager.interpolate(next, values);
                }
                Ok(model.reward + gamma * future)
            })
            .collect()
    }
}

impl<M, C, A> Controller<()> for CompressedModelController<'_, '_, M, C, A>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    A: Averager,
{
    fn act(&mut self, _visible: &(), belief: &[f64], _rng: &mut dyn RngCore) -> usize {
        let coordinates = self.core.track(belief);
        self.core
            .failures
            .best_action(self.action_values(&coordinates))
    }

    fn reset(&mut self) {
        self.core.reset();
    }
}
