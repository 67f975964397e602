//! Value iteration on the fully observed MDP underlying a POMDP: the policy
//! the maximum-likelihood, QMDP and belief-collection controllers consult
//! (here and in `scenarios`).

use pomdp_model::Pomdp;

use crate::BeliefMdpError;

/// The limits of [`solve_mdp`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValueIteration {
    /// Sweeps before giving up.
    pub max_iterations: usize,
    /// Stop when no value changes by more than this in a sweep.
    pub tolerance: f64,
}

impl Default for ValueIteration {
    fn default() -> Self {
        Self {
            max_iterations: 100_000,
            tolerance: 1e-9,
        }
    }
}

/// The optimal values of the fully observed MDP (S, A, T, R, γ).
#[derive(Debug, Clone, PartialEq)]
pub struct MdpSolution {
    n_actions: usize,
    values: Vec<f64>,
    q: Vec<f64>,
    iterations: usize,
}

impl MdpSolution {
    /// V*(s).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Q*(s, a).
    pub fn q(&self, state: usize, action: usize) -> f64 {
        self.q[state * self.n_actions + action]
    }

    /// The greedy action at `state` (the lowest-numbered one on ties).
    pub fn action(&self, state: usize) -> usize {
        argmax(&self.q[state * self.n_actions..(state + 1) * self.n_actions])
    }

    /// QMDP's score `Σ_s b(s) Q*(s, a)` for every action.
    pub fn belief_q(&self, belief: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n_actions];
        for (s, &p) in belief.iter().enumerate().filter(|&(_, &p)| p != 0.0) {
            for (a, slot) in out.iter_mut().enumerate() {
                *slot += p * self.q(s, a);
            }
        }
        out
    }

    /// Sweeps value iteration needed.
    pub fn iterations(&self) -> usize {
        self.iterations
    }
}

/// Solves the fully observed MDP by value iteration over the sparse T:
/// `Q(s,a) = R(s,a) + γ Σ_s' T(s'|s,a) V(s')`, except that an action that
/// resets the problem ([`Pomdp::resets`]) ends the episode, so its Q is
/// R(s,a) alone. With γ = 1 (the paper's setting) this is the episodic
/// value, finite when every policy that never resets pays a cost per step.
pub fn solve_mdp(pomdp: &Pomdp, limits: ValueIteration) -> Result<MdpSolution, BeliefMdpError> {
    solve_mdp_with_discount(pomdp, pomdp.discount(), limits)
}

/// [`solve_mdp`] with the discount `gamma` in place of the model's.
pub fn solve_mdp_with_discount(
    pomdp: &Pomdp,
    gamma: f64,
    limits: ValueIteration,
) -> Result<MdpSolution, BeliefMdpError> {
    let (ns, na) = (pomdp.n_states(), pomdp.n_actions());
    let mut values = vec![0.0; ns];
    let mut q = vec![0.0; ns * na];
    for iteration in 1..=limits.max_iterations {
        for s in 0..ns {
            for a in 0..na {
                let future = if pomdp.resets(s, a) {
                    0.0
                } else {
                    let (cols, probs) = pomdp.transition(a).row(s);
                    cols.iter()
                        .zip(probs)
                        .map(|(&c, &p)| p * values[c as usize])
                        .sum()
                };
                q[s * na + a] = pomdp.reward(s, a) + gamma * future;
            }
        }
        let mut residual: f64 = 0.0;
        for (s, v) in values.iter_mut().enumerate() {
            let best = q[s * na..(s + 1) * na]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            residual = residual.max((best - *v).abs());
            *v = best;
        }
        if !residual.is_finite() {
            return Err(BeliefMdpError::NotConverged {
                iterations: iteration,
                residual,
            });
        }
        if residual <= limits.tolerance {
            return Ok(MdpSolution {
                n_actions: na,
                values,
                q,
                iterations: iteration,
            });
        }
        if iteration == limits.max_iterations {
            return Err(BeliefMdpError::NotConverged {
                iterations: iteration,
                residual,
            });
        }
    }
    Err(BeliefMdpError::NotConverged {
        iterations: 0,
        residual: f64::INFINITY,
    })
}

/// The index of the largest value (the first on ties).
pub fn argmax(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v > values[best] {
            best = i;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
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

    #[test]
    fn a_problem_that_never_ends_is_reported_not_looped_forever() {
        // Two states that stay put and pay +1 a step, undiscounted: no
        // transition row equals b0, so nothing resets and values grow forever.
        let m = Pomdp::builder(Space::numbered(2), Space::numbered(1), Space::numbered(1))
            .transition(0, CsrMatrix::identity(2))
            .rewards(vec![1.0, 1.0])
            .initial_belief(vec![0.5, 0.5])
            .build()
            .unwrap();
        let limits = ValueIteration {
            max_iterations: 50,
            tolerance: 1e-9,
        };
        let err = solve_mdp(&m, limits).unwrap_err();
        assert!(matches!(
            err,
            BeliefMdpError::NotConverged { iterations: 50, .. }
        ));
    }

    #[test]
    fn argmax_takes_the_first_of_ties() {
        assert_eq!(argmax(&[1.0, 3.0, 3.0, 2.0]), 1);
    }
}
