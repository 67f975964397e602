//! The paper's policy: compress the belief, then act greedily on the
//! low-dimensional belief MDP that value iteration solved (Table 2).
use belief_filter::GenerativeModel;
use epca::Compressor;
use fvi::Averager;

use crate::BeliefMdpError;
use crate::controller::{ActionRule, PlanController, sealed};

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

impl sealed::Sealed for CompressedModel {}

impl ActionRule for CompressedModel {
    const TABLE_2: bool = true;
}

/// Acts as the policy of Table 2 does: [`PlanController`] with the rule
/// [`CompressedModel`]. Ties go to the lowest action; failures are counted
/// as [`PlanController`] says.
pub type CompressedModelController<'a, 'm, M, C, A> =
    PlanController<'a, 'm, M, C, A, CompressedModel>;

impl<M: GenerativeModel<Visible = ()>, C: Compressor, A: Averager>
    CompressedModelController<'_, '_, M, C, A>
{
    /// `R̃(b̃,a) + γ Σ_j T̃(b̃,a,b̃*_j) V(b̃*_j)` for every action a (eq. 30
    /// at the point b̃, which need not be a support point).
    pub fn action_values(&self, coordinates: &[f64]) -> Vec<Result<f64, BeliefMdpError>> {
        self.values_of_actions(&[], coordinates)
    }
}
