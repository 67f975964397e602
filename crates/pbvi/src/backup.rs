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

/// Alpha vectors laid out state by state, so that the values of all K
/// vectors at a sparse belief accumulate over contiguous memory: dense
/// (`|S| × K`) for dense vectors; for sparse ones, per state the vectors
/// whose domain holds it and their excess over the floor.
#[derive(Debug)]
pub(crate) struct ByState {
    n_vectors: usize,
    layout: Layout,
}

#[derive(Debug)]
enum Layout {
    Dense(Vec<f64>),
    Sparse {
        floor: f64,
        /// State s's entries at `offsets[s]..offsets[s + 1]`.
        offsets: Vec<usize>,
        vectors: Vec<u32>,
        excess: Vec<f64>,
    },
}

impl ByState {
    pub(crate) fn new(alphas: &AlphaVectors) -> Self {
        let (ns, k) = (alphas.n_states(), alphas.len());
        let layout = match alphas.floor() {
            None => {
                let mut data = vec![0.0; ns * k];
                for j in 0..k {
                    for (s, &v) in alphas.entries(j).1.iter().enumerate() {
                        data[s * k + j] = v;
                    }
                }
                Layout::Dense(data)
            }
            Some(floor) => {
                let mut counts = vec![0usize; ns + 1];
                for j in 0..k {
                    for &s in alphas.entries(j).0.unwrap_or(&[]) {
                        counts[s as usize + 1] += 1;
                    }
                }
                for s in 0..ns {
                    counts[s + 1] += counts[s];
                }
                let offsets = counts.clone();
                let mut fill = counts;
                let total = offsets[ns];
                let mut vectors = vec![0u32; total];
                let mut excess = vec![0.0; total];
                for j in 0..k {
                    let (domain, vals) = alphas.entries(j);
                    for (&s, &v) in domain.unwrap_or(&[]).iter().zip(vals) {
                        let at = fill[s as usize];
                        vectors[at] = j as u32;
                        excess[at] = v - floor;
                        fill[s as usize] += 1;
                    }
                }
                Layout::Sparse {
                    floor,
                    offsets,
                    vectors,
                    excess,
                }
            }
        };
        Self {
            n_vectors: k,
            layout,
        }
    }

    /// The index of the vector maximising `α · u` (the first on ties);
    /// `scratch` (K long) is left holding every vector's value at u.
    pub(crate) fn best(&self, u: &Belief, scratch: &mut [f64]) -> usize {
        let k = self.n_vectors;
        match &self.layout {
            Layout::Dense(data) => {
                scratch.fill(0.0);
                for (s, p) in u.iter() {
                    let row = &data[s * k..(s + 1) * k];
                    for (acc, &v) in scratch.iter_mut().zip(row) {
                        *acc += p * v;
                    }
                }
            }
            Layout::Sparse {
                floor,
                offsets,
                vectors,
                excess,
            } => {
                scratch.fill(floor * u.mass());
                for (s, p) in u.iter() {
                    let r = offsets[s]..offsets[s + 1];
                    for (&j, &e) in vectors[r.clone()].iter().zip(&excess[r]) {
                        scratch[j as usize] += p * e;
                    }
                }
            }
        }
        belief_filter::mdp::argmax(scratch)
    }
}

/// A new alpha vector from the backup of `alphas` at `belief`
/// (Spaan & Vlassis 2005, eq. 9-11): for every action, each observation's
/// successor picks its best vector g_az, and
/// `α_a(s) = R(s,a) + γ Σ_s' T(s'|s,a) Σ_z O(z|s',a) g_az(s')`; the action
/// whose α_a is largest at `belief` wins. Returns the vector (its domain,
/// `None` for every state, and its values there), its action and its value
/// at `belief`. `alphas` must not be empty.
///
/// Sparse vectors are computed on the domain `supp b` and its one-step
/// successors under every action (`domain`), with the floor for g outside
/// its own domain: every entry stays below its plan's value.
pub(crate) fn lower_backup(
    pomdp: &Pomdp,
    alphas: &AlphaVectors,
    by_state: &ByState,
    belief: &Belief,
) -> (Option<Vec<u32>>, Vec<f64>, usize, f64) {
    if alphas.is_sparse() {
        return sparse_lower_backup(pomdp, alphas, by_state, belief);
    }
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
            let g = alphas.entries(k).1;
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
    let (alpha, a, v) = best.expect("a validated model has at least one action");
    (None, alpha, a, v)
}

/// The domain of a sparse backup at `belief`: its support and the states
/// one step away under any action, increasing.
pub(crate) fn domain(pomdp: &Pomdp, belief: &Belief) -> Vec<u32> {
    let mut out: Vec<u32> = belief.support().to_vec();
    for a in 0..pomdp.n_actions() {
        let t = pomdp.transition(a);
        for (s, _) in belief.iter() {
            out.extend_from_slice(t.row(s).0);
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn sparse_lower_backup(
    pomdp: &Pomdp,
    alphas: &AlphaVectors,
    by_state: &ByState,
    belief: &Belief,
) -> (Option<Vec<u32>>, Vec<f64>, usize, f64) {
    let gamma = pomdp.discount();
    let domain = domain(pomdp, belief);
    let mut scratch = vec![0.0; alphas.len()];
    let mut best: Option<(Vec<f64>, usize, f64)> = None;
    for a in 0..pomdp.n_actions() {
        let mut chosen = vec![0usize; pomdp.n_observations()];
        for (z, u) in successors(pomdp, belief, a) {
            chosen[z] = by_state.best(&u, &mut scratch);
        }
        // h on the successors of the domain, then α_a on the domain.
        let t = pomdp.transition(a);
        let mut next: Vec<u32> = domain
            .iter()
            .flat_map(|&s| t.row(s as usize).0.iter().copied())
            .collect();
        next.sort_unstable();
        next.dedup();
        let observe = pomdp.observation(a);
        let h: Vec<f64> = next
            .iter()
            .map(|&s2| {
                let (zs, likelihoods) = observe.row(s2 as usize);
                zs.iter()
                    .zip(likelihoods)
                    .map(|(&z, &o)| o * alphas.get(chosen[z as usize], s2 as usize))
                    .sum()
            })
            .collect();
        let alpha: Vec<f64> = domain
            .iter()
            .map(|&s| {
                let s = s as usize;
                let future = if ends_episode(pomdp, s, a) {
                    0.0
                } else {
                    let (succ, probs) = t.row(s);
                    succ.iter()
                        .zip(probs)
                        .map(|(s2, &q)| {
                            let i = next.binary_search(s2).expect("a successor of the domain");
                            q * h[i]
                        })
                        .sum()
                };
                pomdp.reward(s, a) + gamma * future
            })
            .collect();
        // The value at b over its support (which the domain holds).
        let value: f64 = belief
            .iter()
            .map(|(s, p)| {
                let i = domain.binary_search(&(s as u32)).expect("the support is in the domain");
                p * alpha[i]
            })
            .sum();
        if best.as_ref().is_none_or(|(_, _, v)| value > *v) {
            best = Some((alpha, a, value));
        }
    }
    let (alpha, a, v) = best.expect("a validated model has at least one action");
    (Some(domain), alpha, a, v)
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

/// `max_a [Σ_s b(s) R(s,a) + γ Σ_z LB(u_az)]` and its action (the first on
/// ties): the one-step lookahead on the lower bound (`LB(u) = max_k α_k·u`
/// is positively homogeneous, so the unnormalised successors serve).
pub(crate) fn lower_lookahead(
    pomdp: &Pomdp,
    by_state: &ByState,
    belief: &Belief,
    scratch: &mut Vec<f64>,
) -> (f64, usize) {
    scratch.resize(by_state.n_vectors, 0.0);
    let gamma = pomdp.discount();
    let mut best = (f64::NEG_INFINITY, 0);
    for a in 0..pomdp.n_actions() {
        let future: f64 = successors(pomdp, belief, a)
            .iter()
            .map(|(_, u)| {
                let k = by_state.best(u, scratch);
                scratch[k]
            })
            .sum();
        let value = expected_reward(pomdp, belief, a) + gamma * future;
        if value > best.0 {
            best = (value, a);
        }
    }
    best
}
