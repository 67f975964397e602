//! The paper's policy: compress the belief, then act greedily on the
//! low-dimensional belief MDP that value iteration solved (Table 2).
use belief_filter::GenerativeModel;
use epca::Compressor;
use fvi::{Averager, ContinuousMdp};

use crate::BeliefMdpError;
use crate::controller::{ActionRule, PlanController, PlanRef};

/// The rule of Table 2's policy: the exact belief b (kept by the caller's
/// Bayes filter) is compressed to b̃ (eq. 26, warm-started from the previous
/// step's b̃) and the action is greedy on the low-dimensional model at b̃,
/// built exactly as the planner builds it at a support point:
///
/// `a* = argmax_a  R̃(b̃,a) + γ Σ_j T̃(b̃,a,b̃*_j) V(b̃*_j)`  (eq. 30 at b̃)
///
/// with `R̃(b̃,a) = Σ_s R(s,a) b̂(s)` on the reconstruction b̂ of b̃ (eq. 28,
/// 31-32), and `T̃(b̃,a,b̃*_j) = Σ_z p(z|b̂_a) w(b̃*_j, b̃'_z)` (eq. 33-36: b̂
/// predicted, updated on each z, the posterior compressed to b̃'_z, then
/// spread over the support points by the averager's weights w). The
/// reset mass ends the episode (γ = 1) or leads to b̃₀ (γ < 1), as in
/// [`BeliefMdp`](crate::BeliefMdp). The exact belief enters only through
/// b̃: this is what the compressed representation alone achieves.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CompressedModel;

impl ActionRule for CompressedModel {
    /// `R̃(b̃,a) + γ Σ_j T̃(b̃,a,b̃*_j) V(b̃*_j)` at b̃ = `coordinates` (eq. 30
    /// at a point that need not be a support point); `belief` is not used.
    fn action_value<M, C, A>(
        &self,
        plan: PlanRef<'_, '_, M, C, A>,
        _belief: &[f64],
        coordinates: &[f64],
        action: usize,
    ) -> Result<f64, BeliefMdpError>
    where
        M: GenerativeModel<Visible = ()>,
        C: Compressor,
        A: Averager,
    {
        let model = plan.mdp.action_model(coordinates, action)?;
        let mut future = 0.0;
        for (p, next) in &model.successors {
            future += p * plan.averager.interpolate(next, plan.values);
        }
        Ok(model.reward + plan.mdp.model().discount() * future)
    }
}

/// Acts as the policy of Table 2 does: [`PlanController`] with the rule
/// [`CompressedModel`]. Ties go to the lowest action; failures are counted
/// as [`PlanController`] says.
pub type CompressedModelController<'a, 'm, M, C, A> =
    PlanController<'a, 'm, M, C, A, CompressedModel>;

impl<M, C, A> CompressedModelController<'_, '_, M, C, A>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    A: Averager,
{
    /// `R̃(b̃,a) + γ Σ_j T̃(b̃,a,b̃*_j) V(b̃*_j)` for every action a (eq. 30
    /// at the point b̃, which need not be a support point).
    pub fn action_values(&self, coordinates: &[f64]) -> Vec<Result<f64, BeliefMdpError>> {
        self.values_of_actions(&[], coordinates)
    }
}
