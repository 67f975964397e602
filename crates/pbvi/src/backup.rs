//! Point-based Bellman backups of both bounds at one belief.
//!
//! For action a and observation z the unnormalised successor is
//! `u_az(s') = O(z|s',a) Σ_{s: episode goes on} T(s'|s,a) b(s)` (eq. 34-35
//! without the normalisation; its mass is p(z|b,a), eq. 36). Mass in states
//! where the episode ends ([`crate::ends_episode`]) has no future.

use pomdp_model::Pomdp;

use crate::alpha::{AlphaVectors, Belief};
use crate::ends_episode;
use crate::episode::bellman_step;
use crate::sawtooth::SawtoothBound;

/// The successors of `belief` under `action`: `(z, u_az)` for every z of
/// positive probability, in increasing z.
pub(crate) fn successors(pomdp: &Pomdp, belief: &Belief, action: usize) -> Vec<(usize, Belief)> {
    let ns = pomdp.n_states();
    let mut predicted = vec![0.0; ns];
    let t = pomdp.transition(action);
    for (s, p) in belief.iter() {
        if ends_episode(pomdp, s, action) {
            continue;
        }
        let (next, probs) = t.row(s);
        for (&s2, &q) in next.iter().zip(probs) {
            predicted[s2 as usize] += p * q;
        }
    }
    let by_z = pomdp.observation_by_z(action);
    let mut out = Vec::new();
    for z in 0..pomdp.n_observations() {
        let (states, likelihoods) = by_z.row(z);
        let mut support = Vec::new();
        let mut values = Vec::new();
        for (&s2, &o) in states.iter().zip(likelihoods) {
            let v = o * predicted[s2 as usize];
            if v > 0.0 {
                support.push(s2);
                values.push(v);
            }
        }
        if !support.is_empty() {
            out.push((z, Belief::from_sparse(ns, support, values)));
        }
    }
    out
}

/// `Σ_s b(s) R(s,a)`.
fn expected_reward(pomdp: &Pomdp, belief: &Belief, action: usize) -> f64 {
    belief
        .iter()
        .map(|(s, p)| p * pomdp.reward(s, action))
        .sum()
}

/// Alpha vectors laid out state by state (`|S| × K`), so that the values of
/// all K vectors at a sparse belief accumulate over contiguous memory.
pub(crate) struct ByState {
    n_vectors: usize,
    data: Vec<f64>,
}

impl ByState {
    pub(crate) fn new(alphas: &AlphaVectors) -> Self {
        let (ns, k) = (alphas.n_states(), alphas.len());
        let mut data = vec![0.0; ns * k];
        for j in 0..k {
            for (s, &v) in alphas.vector(j).iter().enumerate() {
                data[s * k + j] = v;
            }
        }
        Self { n_vectors: k, data }
    }

    /// The index of the vector maximising `α · u` (the first on ties).
    fn best(&self, u: &Belief, scratch: &mut [f64]) -> usize {
        let k = self.n_vectors;
        scratch.fill(0.0);
        for (s, p) in u.iter() {
            let row = &self.data[s * k..(s + 1) * k];
            for (acc, &v) in scratch.iter_mut().zip(row) {
                *acc += p * v;
            }
        }
        belief_filter::mdp::argmax(scratch)
    }
}

/// A new alpha vector from the backup of `alphas` at `belief`
/// (Spaan & Vlassis 2005, eq. 9-11): for every action, each observation's
/// successor picks its best vector g_az, and
/// `α_a(s) = R(s,a) + γ Σ_s' T(s'|s,a) Σ_z O(z|s',a) g_az(s')`; the action
/// whose α_a is largest at `belief` wins. Returns the vector, its action and
/// its value at `belief`. `alphas` must not be empty.
pub(crate) fn lower_backup(
    pomdp: &Pomdp,
    alphas: &AlphaVectors,
    by_state: &ByState,
    belief: &Belief,
) -> (Vec<f64>, usize, f64) {
    let mut best: Option<(Vec<f64>, usize, f64)> = None;
    let mut h = vec![0.0; pomdp.n_states()];
    let mut scratch = vec![0.0; alphas.len()];
    for a in 0..pomdp.n_actions() {
        // g_az for every z: the best vector at u_az (vector 0 where z is impossible).
        let mut chosen = vec![0usize; pomdp.n_observations()];
        for (z, u) in successors(pomdp, belief, a) {
            chosen[z] = by_state.best(&u, &mut scratch);
        }
        // h(s') = Σ_z O(z|s',a) g_az(s').
        h.fill(0.0);
        let by_z = pomdp.observation_by_z(a);
        for (z, &k) in chosen.iter().enumerate() {
            let g = alphas.vector(k);
            let (states, likelihoods) = by_z.row(z);
            for (&s2, &o) in states.iter().zip(likelihoods) {
                h[s2 as usize] += o * g[s2 as usize];
            }
        }
        let alpha = bellman_step(pomdp, a, &h);
        let value = belief.dot(&alpha);
        if best.as_ref().is_none_or(|(_, _, v)| value > *v) {
            best = Some((alpha, a, value));
        }
    }
    best.expect("a validated model has at least one action")
}

/// The upper bound's backup at `belief`:
/// `max_a [Σ_s b(s) R(s,a) + γ Σ_z UB(u_az)]` (UB is positively
/// homogeneous, so `UB(u_az) = p(z|b,a) UB(τ(b,a,z))`). Returns the value
/// and the maximising action.
pub(crate) fn upper_backup(pomdp: &Pomdp, upper: &SawtoothBound, belief: &Belief) -> (f64, usize) {
    let gamma = pomdp.discount();
    let mut best = (f64::NEG_INFINITY, 0);
    for a in 0..pomdp.n_actions() {
        let future: f64 = successors(pomdp, belief, a)
            .iter()
            .map(|(_, u)| upper.value(u))
            .sum();
        let value = expected_reward(pomdp, belief, a) + gamma * future;
        if value > best.0 {
            best = (value, a);
        }
    }
    best
}
