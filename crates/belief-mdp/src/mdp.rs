//! The fully observed MDP underlying a POMDP, solved by fvi's value
//! iteration: the policy the maximum-likelihood, QMDP and belief-collection
//! controllers consult (here and in `scenarios`).

use fvi::{StopReason, TabularMdp, TabularRow, ViParams, value_iteration};
use pomdp_model::Pomdp;

use crate::BeliefMdpError;

/// The limits of [`solve_mdp`] (fvi's [`ViParams`] without the discount,
/// which comes from the model or the caller).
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

/// The fully observed MDP (S, A, T, R) as an fvi tabular MDP: row (s, a)
/// is T(·|s,a) with reward R(s,a), except that an action that resets the
/// problem ([`Pomdp::resets`]) ends the episode (terminal probability 1).
///
/// # Errors
/// [`BeliefMdpError::Fvi`] if fvi refuses the rows (a model with more states
/// than fvi can index).
pub fn tabular_mdp(pomdp: &Pomdp) -> Result<TabularMdp, BeliefMdpError> {
    let (ns, na) = (pomdp.n_states(), pomdp.n_actions());
    let rows = (0..ns)
        .flat_map(|s| (0..na).map(move |a| (s, a)))
        .map(|(s, a)| {
            let reward = pomdp.reward(s, a);
            if pomdp.resets(s, a) {
                return TabularRow {
                    reward,
                    transitions: Vec::new(),
                    terminal_probability: 1.0,
                };
            }
            let (cols, probs) = pomdp.transition(a).row(s);
            // Rows of a file sum to one only to the model's tolerance (Tag:
            // 1 + 1e-6); fvi wants a distribution to rounding.
            let total: f64 = probs.iter().sum();
            TabularRow {
                reward,
                transitions: cols
                    .iter()
                    .map(|&c| c as usize)
                    .zip(probs.iter().map(|p| p / total))
                    .collect(),
                terminal_probability: 0.0,
            }
        })
        .collect();
    Ok(TabularMdp::new(ns, na, rows)?)
}

/// Solves the fully observed MDP by value iteration (eq. 30 on
/// [`tabular_mdp`]): `Q(s,a) = R(s,a) + γ Σ_s' T(s'|s,a) V(s')`, except that
/// an action that resets the problem ends the episode, so its Q is R(s,a)
/// alone. With γ = 1 (the paper's setting) this is the episodic value,
/// finite when every policy that never resets pays a cost per step.
///
/// # Errors
/// [`BeliefMdpError::MdpNotSolved`] when value iteration stops other than
/// by converging (the cap, or certified divergence with γ = 1).
pub fn solve_mdp(pomdp: &Pomdp, limits: ValueIteration) -> Result<MdpSolution, BeliefMdpError> {
    solve_mdp_with_discount(pomdp, pomdp.discount(), limits)
}

/// [`solve_mdp`] with the discount `gamma` in place of the model's.
///
/// # Errors
/// As [`solve_mdp`], and [`BeliefMdpError::Fvi`] for `gamma` outside [0, 1]
/// or invalid limits.
pub fn solve_mdp_with_discount(
    pomdp: &Pomdp,
    gamma: f64,
    limits: ValueIteration,
) -> Result<MdpSolution, BeliefMdpError> {
    let tabular = tabular_mdp(pomdp)?;
    let params = ViParams::new(gamma)
        .tolerance(limits.tolerance)
        .max_iterations(limits.max_iterations);
    let solution = value_iteration(&tabular, &params)?;
    if solution.info.stop != StopReason::Converged {
        return Err(BeliefMdpError::MdpNotSolved {
            info: solution.info,
        });
    }
    let q = tabular.q_values(gamma, &solution.values)?;
    Ok(MdpSolution {
        n_actions: pomdp.n_actions(),
        values: solution.values,
        q,
        iterations: solution.info.iterations,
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
        // fvi certifies the divergence (at iteration 16) before the cap.
        let BeliefMdpError::MdpNotSolved { info } = err else {
            panic!("expected MdpNotSolved, got {err}");
        };
        assert!(
            matches!(info.stop, StopReason::Unbounded { .. }),
            "{info:?}"
        );
        assert!(info.iterations <= 50);
    }

    #[test]
    fn a_discounted_run_stopped_at_its_cap_does_not_speak_of_discount_1() {
        // Issue 16: "with discount 1 ..." was printed for γ = 0.95.
        let m = Pomdp::builder(Space::numbered(2), Space::numbered(1), Space::numbered(1))
            .discount(0.95)
            .transition(0, CsrMatrix::identity(2))
            .rewards(vec![1.0, 1.0])
            .initial_belief(vec![0.5, 0.5])
            .build()
            .unwrap();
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
