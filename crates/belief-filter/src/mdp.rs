//! The fully observed MDP (S, A, T, R, γ) under a POMDP, solved by Jacobi
//! iteration on the state-action values Q: the one MDP solver of the
//! workspace's tabular models, shared by the heuristic controllers
//! (`belief_mdp::mdp`) and the upper bounds (`pbvi::bounds`, which also
//! runs the fast informed bound through [`q_iteration`]).
//!
//! `Q(s,a) = R(s,a) + γ Σ_s' T(s'|s,a) max_a' Q(s',a')` from Q₀ = 0, in
//! parallel over states and bit-identical whatever the thread count; rows of
//! T are divided by their sum (files sum to one only to their tolerance).
//!
//! **Resets** are a parameter ([`Resets`]) because the callers differ: a
//! controller that plans to reach the goal treats a reset as the end of the
//! episode whatever γ ([`Resets::EndEpisode`]), while a bound that must
//! compare with `belief_mdp::evaluate`'s scores treats it as the end only
//! with γ = 1 and as an ordinary move to b₀ with γ < 1
//! ([`Resets::for_discount`]).
//!
//! **Tolerance.** Iteration stops when no Q changes by more than
//! [`QParams::tolerance`] in a sweep. With γ < 1 the operator is a
//! γ-contraction, so the fixed point lies within `γ/(1−γ)·residual` of the
//! last iterate; that slack is added to every Q, which makes the result a
//! certified upper bound on the fixed point. With γ = 1 there is no such
//! bound: the values are the episodic values to the tolerance, and a problem
//! whose episodes need not end is [`FilterError::NotConverged`].

use pomdp_model::Pomdp;
use rayon::prelude::*;

use crate::FilterError;

/// What a reset (an action whose transition row is b₀,
/// [`Pomdp::resets`]) means to the solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resets {
    /// A reset ends the episode: its Q is R(s,a) alone (the future counts 0).
    EndEpisode,
    /// A reset is an ordinary transition to b₀ and the problem goes on.
    Continue,
}

impl Resets {
    /// How `belief_mdp::evaluate` scores a controller: the episode ends at a
    /// reset when γ = 1 and goes on from b₀ when γ < 1.
    pub fn for_discount(gamma: f64) -> Self {
        if gamma >= 1.0 {
            Self::EndEpisode
        } else {
            Self::Continue
        }
    }

    /// Whether `action` at `state` ends the episode under this rule.
    pub fn ends_episode(self, pomdp: &Pomdp, state: usize, action: usize) -> bool {
        self == Self::EndEpisode && pomdp.resets(state, action)
    }
}

/// Limits of a Q iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QParams {
    /// Sweeps before giving up (default 100,000).
    pub max_iterations: usize,
    /// Stop when no Q(s,a) changes by more than this in one sweep
    /// (default 1e-9).
    pub tolerance: f64,
}

impl Default for QParams {
    fn default() -> Self {
        Self {
            max_iterations: 100_000,
            tolerance: 1e-9,
        }
    }
}

impl QParams {
    /// Returns the parameters if every one is in range.
    ///
    /// # Errors
    /// [`FilterError::InvalidParameter`] for `max_iterations = 0` or a
    /// tolerance that is not a finite number > 0.
    pub fn check(self) -> Result<Self, FilterError> {
        if self.max_iterations == 0 {
            return Err(FilterError::InvalidParameter {
                name: "max_iterations",
                reason: "at least one sweep is needed".into(),
            });
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(FilterError::InvalidParameter {
                name: "tolerance",
                reason: format!("must be a finite number > 0 (got {})", self.tolerance),
            });
        }
        Ok(self)
    }
}

/// How a Q iteration ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QInfo {
    /// Sweeps run.
    pub iterations: usize,
    /// The last sweep's largest change.
    pub residual: f64,
    /// What was added to every Q so that it bounds the fixed point
    /// (`γ/(1−γ)·residual`; 0 when γ = 1).
    pub slack: f64,
}

/// State-action values Q(s,a), |S| × |A|, and the belief values built on them.
#[derive(Debug, Clone, PartialEq)]
pub struct QFunction {
    n_actions: usize,
    /// Q(s,a) at `s * |A| + a`.
    q: Vec<f64>,
}

impl QFunction {
    /// |A|.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// |S|.
    pub fn n_states(&self) -> usize {
        self.q.len() / self.n_actions
    }

    /// Q(s,a).
    ///
    /// # Panics
    /// If `state` or `action` is out of range.
    pub fn q(&self, state: usize, action: usize) -> f64 {
        self.q[state * self.n_actions + action]
    }

    /// `Q(state, ·)`, one value per action.
    ///
    /// # Panics
    /// If `state` is out of range.
    pub fn row(&self, state: usize) -> &[f64] {
        &self.q[state * self.n_actions..(state + 1) * self.n_actions]
    }

    /// `max_a Q(s,a)`: the value at the corner belief of `state`.
    pub fn state_value(&self, state: usize) -> f64 {
        max_of(self.row(state))
    }

    /// The greedy action at `state` (the lowest-numbered one on ties).
    pub fn action(&self, state: usize) -> usize {
        argmax(self.row(state))
    }

    /// `Σ_s b(s) Q(s,a)` for every action.
    pub fn belief_q(&self, belief: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.n_actions];
        for (s, &p) in belief.iter().enumerate().filter(|&(_, &p)| p != 0.0) {
            for (slot, &q) in out.iter_mut().zip(self.row(s)) {
                *slot += p * q;
            }
        }
        out
    }

    /// `max_a Σ_s b(s) Q(s,a)`: the QMDP value (with the MDP's Q) or the
    /// fast informed bound (with FIB's Q) at `belief`. Positively
    /// homogeneous, so an unnormalised belief gives the scaled value.
    pub fn value(&self, belief: &[f64]) -> f64 {
        max_of(&self.belief_q(belief))
    }

    /// The action maximising `Σ_s b(s) Q(s,a)` (the first on ties).
    pub fn best_action(&self, belief: &[f64]) -> usize {
        argmax(&self.belief_q(belief))
    }

    /// `Σ_s b(s) max_a Q(s,a)`: the fully observed value of `belief` when
    /// this is the MDP's Q.
    pub fn fully_observed_value(&self, belief: &[f64]) -> f64 {
        belief
            .iter()
            .enumerate()
            .filter(|&(_, &p)| p != 0.0)
            .map(|(s, &p)| p * self.state_value(s))
            .sum()
    }
}

/// The fully observed MDP's optimal Q with discount `gamma` and the reset
/// rule `resets`:
/// `Q(s,a) = R(s,a) + γ Σ_s' T(s'|s,a) max_a' Q(s',a')`, the sum dropped
/// where the action ends the episode.
///
/// # Errors
/// [`FilterError::InvalidParameter`] for `gamma` outside [0, 1] or limits
/// out of range; [`FilterError::NotConverged`] at the iteration cap or when
/// the values become infinite.
pub fn mdp_q(
    pomdp: &Pomdp,
    gamma: f64,
    resets: Resets,
    params: &QParams,
) -> Result<(QFunction, QInfo), FilterError> {
    let (ns, na) = (pomdp.n_states(), pomdp.n_actions());
    q_iteration(
        ns,
        na,
        gamma,
        params,
        "the fully observed MDP value",
        |q, s, out| {
            for (a, slot) in out.iter_mut().enumerate() {
                let future = if resets.ends_episode(pomdp, s, a) {
                    0.0
                } else {
                    let (cols, probs) = pomdp.transition(a).row(s);
                    let total: f64 = probs.iter().sum();
                    cols.iter()
                        .zip(probs)
                        .map(|(&c, &p)| {
                            p / total * max_of(&q[c as usize * na..(c as usize + 1) * na])
                        })
                        .sum()
                };
                *slot = pomdp.reward(s, a) + gamma * future;
            }
        },
    )
}

/// Jacobi iteration `Q ← H Q` from 0 over `n_states × n_actions` values,
/// where `backup(q, s, out)` writes the new row of state `s` from the old
/// table `q` and `H` is a γ-contraction for γ < 1 (the slack of the module
/// documentation relies on it). `what` names the computation in errors.
///
/// # Errors
/// As [`mdp_q`].
pub fn q_iteration<F>(
    n_states: usize,
    n_actions: usize,
    gamma: f64,
    params: &QParams,
    what: &'static str,
    backup: F,
) -> Result<(QFunction, QInfo), FilterError>
where
    F: Fn(&[f64], usize, &mut [f64]) + Sync,
{
    let params = params.check()?;
    if !(0.0..=1.0).contains(&gamma) {
        return Err(FilterError::InvalidParameter {
            name: "gamma",
            reason: format!("the discount must be in [0, 1] (got {gamma})"),
        });
    }
    let mut q = vec![0.0; n_states * n_actions];
    let mut next = vec![0.0; n_states * n_actions];
    for iteration in 1..=params.max_iterations {
        next.par_chunks_mut(n_actions)
            .enumerate()
            .for_each(|(s, out)| backup(&q, s, out));
        let residual = q
            .iter()
            .zip(&next)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        std::mem::swap(&mut q, &mut next);
        let not_converged = || FilterError::NotConverged {
            what,
            gamma,
            iterations: iteration,
            residual,
        };
        if !residual.is_finite() {
            return Err(not_converged());
        }
        if residual <= params.tolerance {
            let slack = if gamma < 1.0 {
                gamma / (1.0 - gamma) * residual
            } else {
                0.0
            };
            q.iter_mut().for_each(|v| *v += slack);
            return Ok((
                QFunction { n_actions, q },
                QInfo {
                    iterations: iteration,
                    residual,
                    slack,
                },
            ));
        }
        if iteration == params.max_iterations {
            return Err(not_converged());
        }
    }
    unreachable!("the loop returns at its last iteration")
}

/// The largest value (−∞ for none).
pub fn max_of(values: &[f64]) -> f64 {
    values.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// The index of the largest value (the first on ties; 0 for none).
pub fn argmax(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate() {
        if v > values[best] {
            best = i;
        }
    }
    best
}
