//! The fully observed MDP underlying a POMDP: the policy the
//! maximum-likelihood, QMDP and belief-collection controllers consult (here
//! and in `scenarios`). It is solved by belief-filter's MDP solver
//! ([`belief_filter::mdp`], the one pbvi's bounds run too) with resets as
//! the end of the episode.

use belief_filter::mdp::{QFunction, QParams, Resets, mdp_q};
use pomdp_model::Pomdp;

use crate::BeliefMdpError;

pub use belief_filter::mdp::argmax;

/// The limits of [`solve_mdp`] (sweeps and tolerance; the discount comes
/// from the model or the caller).
pub type ValueIteration = QParams;

/// The optimal values of the fully observed MDP (S, A, T, R, γ).
#[derive(Debug, Clone, PartialEq)]
pub struct MdpSolution {
    q: QFunction,
    values: Vec<f64>,
    iterations: usize,
}

impl MdpSolution {
    /// V*(s).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Q*(s, a).
    ///
    /// # Panics
    /// If `state` or `action` is out of range.
    pub fn q(&self, state: usize, action: usize) -> f64 {
        self.q.q(state, action)
    }

    /// The greedy action at `state` (the lowest-numbered one on ties).
    ///
    /// # Panics
    /// If `state` is out of range.
    pub fn action(&self, state: usize) -> usize {
        self.q.action(state)
    }

    /// QMDP's score `Σ_s b(s) Q*(s, a)` for every action.
    pub fn belief_q(&self, belief: &[f64]) -> Vec<f64> {
        self.q.belief_q(belief)
    }

    /// Sweeps value iteration needed.
    pub fn iterations(&self) -> usize {
        self.iterations
    }
}

/// Solves the fully observed MDP by value iteration on Q (eq. 30 on the
/// states): `Q(s,a) = R(s,a) + γ Σ_s' T(s'|s,a) V(s')`, except that an
/// action that resets the problem ([`Pomdp::resets`]) ends the episode
/// ([`Resets::EndEpisode`]), so its Q is R(s,a) alone. With γ = 1 (the
/// paper's setting) this is the episodic value, finite when every policy
/// that never resets pays a cost per step.
///
/// # Errors
/// [`BeliefMdpError::Filter`] with
/// [`FilterError::NotConverged`](belief_filter::FilterError::NotConverged)
/// when value iteration does not converge within its cap (with γ = 1, a
/// policy that never reaches a reset and does not pay for it), or
/// [`FilterError::InvalidParameter`](belief_filter::FilterError::InvalidParameter)
/// for limits out of range.
pub fn solve_mdp(pomdp: &Pomdp, limits: ValueIteration) -> Result<MdpSolution, BeliefMdpError> {
    solve_mdp_with_discount(pomdp, pomdp.discount(), limits)
}

/// [`solve_mdp`] with the discount `gamma` in place of the model's.
///
/// # Errors
/// As [`solve_mdp`], and for `gamma` outside [0, 1].
pub fn solve_mdp_with_discount(
    pomdp: &Pomdp,
    gamma: f64,
    limits: ValueIteration,
) -> Result<MdpSolution, BeliefMdpError> {
    let (q, info) = mdp_q(pomdp, gamma, Resets::EndEpisode, &limits)?;
    let values = (0..q.n_states()).map(|s| q.state_value(s)).collect();
    Ok(MdpSolution {
        q,
        values,
        iterations: info.iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use belief_filter::FilterError;
    use pomdp_model::{CsrMatrix, Space};

    /// A chain 0 → 1 → 2 where action 1 ("stop") at state 2 resets with reward 10
    /// and action 0 ("go") moves right with cost 1.
    fn chain() -> Pomdp {
        let go = CsrMatrix::from_triplets(3, 3, [(0, 1, 1.0), (1, 2, 1.0), (2, 2, 1.0)]).unwrap();
        let stop = CsrMatrix::from_triplets(3, 3, (0..3).map(|s| (s, 0, 1.0))).unwrap();
        Pomdp::builder(Space::numbered(3), Space::numbered(2), Space::numbered(1))
            .transition(0, go)
            .transition(1, stop)
            .rewards(vec![-1.0, 0.0, -1.0, 0.0, -1.0, 10.0])
            .initial_belief(vec![1.0, 0.0, 0.0])
            .build()
            .unwrap()
    }

    #[test]
    fn episodic_values_count_the_steps_to_the_goal() {
        let sol = solve_mdp(&chain(), ValueIteration::default()).unwrap();
        assert_eq!(sol.values(), &[8.0, 9.0, 10.0]);
        assert_eq!(sol.action(0), 0);
        assert_eq!(sol.action(2), 1);
        // QMDP scores are belief-weighted Q values.
        let q = sol.belief_q(&[0.5, 0.0, 0.5]);
        assert!((q[0] - 0.5 * (-1.0 + 9.0) - 0.5 * (-1.0 + 10.0)).abs() < 1e-12);
    }

    /// Two states that stay put and pay +1 a step, discounted by `gamma`.
    fn stay_put(gamma: f64) -> Pomdp {
        Pomdp::builder(Space::numbered(2), Space::numbered(1), Space::numbered(1))
            .discount(gamma)
            .transition(0, CsrMatrix::identity(2))
            .rewards(vec![1.0, 1.0])
            .initial_belief(vec![0.5, 0.5])
            .build()
            .unwrap()
    }

    #[test]
    fn a_problem_that_never_ends_is_reported_not_looped_forever() {
        // Undiscounted: no transition row equals b0, so nothing resets and
        // values grow forever.
        let m = stay_put(1.0);
        let limits = ValueIteration {
            max_iterations: 50,
            tolerance: 1e-9,
        };
        let err = solve_mdp(&m, limits).unwrap_err();
        assert!(
            matches!(
                err,
                BeliefMdpError::Filter(FilterError::NotConverged { iterations: 50, .. })
            ),
            "{err}"
        );
    }

    #[test]
    fn a_discounted_run_stopped_at_its_cap_does_not_speak_of_discount_1() {
        // Issue 16: "with discount 1 ..." was printed for γ = 0.95.
        let m = stay_put(0.95);
        let limits = ValueIteration {
            max_iterations: 3,
            tolerance: 1e-12,
        };
        let text = solve_mdp(&m, limits).unwrap_err().to_string();
        assert!(!text.contains("discount 1"), "{text}");
        assert!(
            text.contains("the iteration cap after 3 iterations"),
            "{text}"
        );
        assert!(text.contains("raise the iteration cap"), "{text}");
    }

    #[test]
    fn argmax_takes_the_first_of_ties() {
        assert_eq!(argmax(&[1.0, 3.0, 3.0, 2.0]), 1);
    }
}
