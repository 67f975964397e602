//! The Bellman backup of eq. 30 on a [`TabularMdp`], and Q values at the support points.

use rayon::prelude::*;

use crate::FviError;
use crate::averager::check_values;
use crate::tabular::TabularMdp;

/// States per rayon task: a backup of one state is cheap.
const MIN_STATES_PER_TASK: usize = 256;

impl TabularMdp {
    /// `Q(i, a) = R̃*(i, a) + γ Σ_j T̃*(i, a, j) V(j)`, the bracket of eq. 30
    /// (a terminal outcome contributes zero).
    ///
    /// # Panics
    /// If `state`, `action` are out of range or `values` is shorter than `n_states()`.
    pub fn q_value(&self, state: usize, action: usize, gamma: f64, values: &[f64]) -> f64 {
        let r = self.row(state, action);
        self.rewards()[r] + gamma * self.expected_next(r, values)
    }

    /// All Q values, `q[i * n_actions + a] = Q(i, a)` (see [`TabularMdp::q_value`]),
    /// computed in parallel.
    ///
    /// # Errors
    /// `gamma` outside [0, 1], or `values` not one finite number per state.
    pub fn q_values(&self, gamma: f64, values: &[f64]) -> Result<Vec<f64>, FviError> {
        self.check_backup_input(gamma, values)?;
        let n_actions = self.n_actions();
        let mut q = vec![0.0; self.n_states() * n_actions];
        q.par_chunks_mut(n_actions)
            .with_min_len(MIN_STATES_PER_TASK)
            .enumerate()
            .for_each(|(i, qi)| {
                for (a, qa) in qi.iter_mut().enumerate() {
                    *qa = self.q_value(i, a, gamma, values);
                }
            });
        Ok(q)
    }

    /// One Bellman backup (eq. 30): `out[i] = max_a Q(i, a)`.
    ///
    /// # Errors
    /// As [`TabularMdp::q_values`], and `out` not of length `n_states()`.
    pub fn backup(&self, gamma: f64, values: &[f64], out: &mut [f64]) -> Result<(), FviError> {
        self.check_backup_input(gamma, values)?;
        if out.len() != self.n_states() {
            return Err(FviError::SizeMismatch {
                what: "output length vs states",
                expected: self.n_states(),
                found: out.len(),
            });
        }
        let mut actions = vec![0; self.n_states()];
        self.backup_unchecked(gamma, values, out, &mut actions);
        Ok(())
    }

    /// The greedy action `argmax_a Q(i, a)` of every state, ties broken by
    /// the lowest action index.
    ///
    /// # Errors
    /// As [`TabularMdp::q_values`].
    pub fn greedy_actions(&self, gamma: f64, values: &[f64]) -> Result<Vec<usize>, FviError> {
        self.check_backup_input(gamma, values)?;
        let mut out = vec![0.0; self.n_states()];
        let mut actions = vec![0; self.n_states()];
        self.backup_unchecked(gamma, values, &mut out, &mut actions);
        Ok(actions)
    }

    /// Parallel backup writing the maximum and the (lowest) maximising
    /// action of every state; returns the residual `max_i |out[i] − values[i]|`.
    pub(crate) fn backup_unchecked(
        &self,
        gamma: f64,
        values: &[f64],
        out: &mut [f64],
        actions: &mut [usize],
    ) -> f64 {
        out.par_chunks_mut(MIN_STATES_PER_TASK)
            .zip(actions.par_chunks_mut(MIN_STATES_PER_TASK))
            .enumerate()
            .map(|(c, (out, actions))| {
                let first = c * MIN_STATES_PER_TASK;
                let mut residual = 0.0f64;
                for (k, (v, act)) in out.iter_mut().zip(actions).enumerate() {
                    let i = first + k;
                    let mut best = (f64::NEG_INFINITY, 0);
                    for a in 0..self.n_actions() {
                        let q = self.q_value(i, a, gamma, values);
                        if q > best.0 {
                            best = (q, a);
                        }
                    }
                    (*v, *act) = best;
                    residual = residual.max((best.0 - values[i]).abs());
                }
                residual
            })
            .reduce(|| 0.0, f64::max)
    }

    fn check_backup_input(&self, gamma: f64, values: &[f64]) -> Result<(), FviError> {
        check_gamma(gamma)?;
        check_values(values, self.n_states())
    }
}

/// Checks that a discount is in [0, 1].
pub(crate) fn check_gamma(gamma: f64) -> Result<(), FviError> {
    if (0.0..=1.0).contains(&gamma) {
        Ok(())
    } else {
        Err(FviError::Discount(gamma))
    }
}
