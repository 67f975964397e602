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
/// whose domain holds it and their values there, and each vector's floor.
#[derive(Debug)]
pub(crate) struct ByState {
    n_vectors: usize,
    layout: Layout,
    /// `min_s R(s,a)` per action (for the floors of sparse backups).
    min_rewards: Vec<f64>,
}

#[derive(Debug)]
enum Layout {
    Dense(Vec<f64>),
    Sparse {
        floors: Vec<f64>,
        /// State s's entries at `offsets[s]..offsets[s + 1]`.
        offsets: Vec<usize>,
        vectors: Vec<u32>,
        values: Vec<f64>,
    },
}

impl ByState {
    pub(crate) fn new(pomdp: &Pomdp, alphas: &AlphaVectors) -> Self {
        let (ns, k) = (alphas.n_states(), alphas.len());
        let layout = if alphas.is_sparse() {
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
            let mut values = vec![0.0; total];
            for j in 0..k {
                let (domain, vals) = alphas.entries(j);
                for (&s, &v) in domain.unwrap_or(&[]).iter().zip(vals) {
                    let at = fill[s as usize];
                    vectors[at] = j as u32;
                    values[at] = v;
                    fill[s as usize] += 1;
                }
            }
            Layout::Sparse {
                floors: (0..k).map(|j| alphas.floor(j)).collect(),
                offsets,
                vectors,
                values,
            }
        } else {
            let mut data = vec![0.0; ns * k];
            for j in 0..k {
                for (s, &v) in alphas.entries(j).1.iter().enumerate() {
                    data[s * k + j] = v;
                }
            }
            Layout::Dense(data)
        };
        let min_rewards = (0..pomdp.n_actions())
            .map(|a| {
                (0..ns)
                    .map(|s| pomdp.reward(s, a))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        Self {
            n_vectors: k,
            layout,
            min_rewards,
        }
    }

    /// The index of the vector maximising `α · u` (the first on ties);
    /// `scratch` is left holding every vector's value at u. A sparse
    /// vector whose domain holds supp u gets the dense sum, bit for bit.
    pub(crate) fn best(&self, u: &Belief, scratch: &mut Scratch) -> usize {
        let k = self.n_vectors;
        scratch.values.clear();
        scratch.values.resize(k, 0.0);
        match &self.layout {
            Layout::Dense(data) => {
                for (s, p) in u.iter() {
                    let row = &data[s * k..(s + 1) * k];
                    for (acc, &v) in scratch.values.iter_mut().zip(row) {
                        *acc += p * v;
                    }
                }
            }
            Layout::Sparse {
                floors,
                offsets,
                vectors,
                values,
            } => {
                scratch.covered.clear();
                scratch.covered.resize(k, 0.0);
                for (s, p) in u.iter() {
                    let r = offsets[s]..offsets[s + 1];
                    for (&j, &v) in vectors[r.clone()].iter().zip(&values[r]) {
                        scratch.values[j as usize] += p * v;
                        scratch.covered[j as usize] += p;
                    }
                }
                let mass = u.mass();
                for ((acc, &covered), &floor) in
                    scratch.values.iter_mut().zip(&scratch.covered).zip(floors)
                {
                    let outside = mass - covered;
                    if outside > 0.0 {
                        *acc += outside * floor;
                    }
                }
            }
        }
        belief_filter::mdp::argmax(&scratch.values)
    }
}

/// Work space of [`ByState::best`].
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    /// Every vector's value at the last belief.
    pub(crate) values: Vec<f64>,
    covered: Vec<f64>,
}

/// A backed-up alpha vector: its domain (`None`: every state), its values
/// there, its floor elsewhere, its action and its value at the belief.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Backup {
    pub(crate) domain: Option<Vec<u32>>,
    pub(crate) values: Vec<f64>,
    pub(crate) floor: f64,
    pub(crate) action: usize,
    pub(crate) value: f64,
}

impl Backup {
    /// Adds the vector to `set`.
    pub(crate) fn push_to(&self, set: &mut AlphaVectors) {
        match &self.domain {
            Some(domain) => set.push_on(domain, &self.values, self.floor, self.action),
            None => set.push(&self.values, self.action),
        }
    }
}

/// A new alpha vector from the backup of `alphas` at `belief`
/// (Spaan & Vlassis 2005, eq. 9-11): for every action, each observation's
/// successor picks its best vector g_az, and
/// `α_a(s) = R(s,a) + γ Σ_s' T(s'|s,a) Σ_z O(z|s',a) g_az(s')`; the action
/// whose α_a is largest at `belief` wins. `alphas` must not be empty.
///
/// Sparse vectors are computed on [`domain`]`(belief, reach)` only, with
/// each g_az's floor outside its own domain; see [`sparse_lower_backup`].
pub(crate) fn lower_backup(
    pomdp: &Pomdp,
    alphas: &AlphaVectors,
    by_state: &ByState,
    belief: &Belief,
    reach: usize,
) -> Backup {
    if alphas.is_sparse() {
        return sparse_lower_backup(pomdp, alphas, by_state, belief, reach);
    }
    let mut best: Option<(Vec<f64>, usize, f64)> = None;
    let mut h = vec![0.0; pomdp.n_states()];
    let mut scratch = Scratch::default();
    for a in 0..pomdp.n_actions() {
        let chosen = choose(pomdp, by_state, belief, a, &mut scratch);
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
    let (values, action, value) = best.expect("a validated model has at least one action");
    Backup {
        domain: None,
        values,
        floor: f64::NEG_INFINITY,
        action,
        value,
    }
}

/// [`lower_backup`] of the dense union `base ∪ recent` (`base_by_state`
/// and `recent_by_state` their by-state copies): the same vector as a
/// backup of one set holding both, without rebuilding the larger set's
/// copy after every new vector (a reverse pass along an episode adds one
/// per step). On ties the vector of `base` wins.
pub(crate) fn lower_backup_pair(
    pomdp: &Pomdp,
    base: (&AlphaVectors, &ByState),
    recent: (&AlphaVectors, &ByState),
    belief: &Belief,
) -> Backup {
    debug_assert!(!base.0.is_sparse() && !recent.0.is_sparse());
    let mut best: Option<(Vec<f64>, usize, f64)> = None;
    let mut h = vec![0.0; pomdp.n_states()];
    let mut scratch = Scratch::default();
    for a in 0..pomdp.n_actions() {
        h.fill(0.0);
        let by_z = pomdp.observation_by_z(a);
        // As `choose`: base vector 0 where z is impossible (every z's term
        // is needed at the states the belief does not reach).
        let mut chosen: Vec<&[f64]> = vec![base.0.entries(0).1; pomdp.n_observations()];
        for (z, u) in successors(pomdp, belief, a) {
            let k = base.1.best(&u, &mut scratch);
            chosen[z] = base.0.entries(k).1;
            if !recent.0.is_empty() {
                let v = scratch.values[k];
                let j = recent.1.best(&u, &mut scratch);
                if scratch.values[j] > v {
                    chosen[z] = recent.0.entries(j).1;
                }
            }
        }
        for (z, g) in chosen.into_iter().enumerate() {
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
    let (values, action, value) = best.expect("a validated model has at least one action");
    Backup {
        domain: None,
        values,
        floor: f64::NEG_INFINITY,
        action,
        value,
    }
}

/// g_az for every z: the best vector at u_az (vector 0 where z is impossible).
fn choose(
    pomdp: &Pomdp,
    by_state: &ByState,
    belief: &Belief,
    action: usize,
    scratch: &mut Scratch,
) -> Vec<usize> {
    let mut chosen = vec![0usize; pomdp.n_observations()];
    for (z, u) in successors(pomdp, belief, action) {
        chosen[z] = by_state.best(&u, scratch);
    }
    chosen
}

/// The domain of a sparse backup at `belief`: its support and the states
/// within `reach` steps of it under any action, increasing.
pub(crate) fn domain(pomdp: &Pomdp, belief: &Belief, reach: usize) -> Vec<u32> {
    let mut out: Vec<u32> = belief.support().to_vec();
    let mut frontier = out.clone();
    let mut member = std::collections::HashSet::<u32>::new();
    member.extend(out.iter().copied());
    for _ in 0..reach {
        let mut next = Vec::new();
        for a in 0..pomdp.n_actions() {
            let t = pomdp.transition(a);
            for &s in &frontier {
                for &s2 in t.row(s as usize).0 {
                    if member.insert(s2) {
                        next.push(s2);
                    }
                }
            }
        }
        if next.is_empty() {
            break;
        }
        out.extend_from_slice(&next);
        frontier = next;
    }
    out.sort_unstable();
    out
}

/// The sparse backup. α_a is computed on the domain D only, from h on the
/// successors of D, where g_az is read on its domain and as its floor
/// `f_g` elsewhere; outside D the new vector takes the floor
/// `f = min_s R(s,a) + γ min(0, min_z f_{g_az})`. Every entry of g is at
/// least f_g and at most the value of g's plan, so every α_a(s) on D is at
/// least f and at most the value of the plan "a, then g_az's plan after z";
/// so is f at every other state (an episode end only drops the future
/// term, which `min(0, ·)` covers). Induction from the blind policies
/// (every state stored, floor their least entry) makes every sparse vector
/// a lower bound of its plan's value, with γ < 1 and γ = 1 alike.
///
/// When D holds every state the arithmetic is the dense backup's, in the
/// same order, so the results are equal.
pub(crate) fn sparse_lower_backup(
    pomdp: &Pomdp,
    alphas: &AlphaVectors,
    by_state: &ByState,
    belief: &Belief,
    reach: usize,
) -> Backup {
    let gamma = pomdp.discount();
    let domain = domain(pomdp, belief, reach);
    let mut scratch = Scratch::default();
    let mut best: Option<(Vec<f64>, f64, usize, f64)> = None;
    for a in 0..pomdp.n_actions() {
        let chosen = choose(pomdp, by_state, belief, a, &mut scratch);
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
                let mut total = 0.0;
                for (&z, &o) in zs.iter().zip(likelihoods) {
                    total += o * alphas.get(chosen[z as usize], s2 as usize);
                }
                total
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
        let r_min = by_state.min_rewards[a];
        let g_floor = chosen
            .iter()
            .map(|&k| alphas.floor(k))
            .fold(0.0_f64, f64::min);
        let floor = r_min + gamma * g_floor;
        // The value at b over its support (which the domain holds), in the
        // support's order as the dense `Belief::dot`.
        let value: f64 = belief
            .iter()
            .map(|(s, p)| {
                let i = domain
                    .binary_search(&(s as u32))
                    .expect("the support is in the domain");
                alpha[i] * p
            })
            .sum();
        if best.as_ref().is_none_or(|(_, _, _, v)| value > *v) {
            best = Some((alpha, floor, a, value));
        }
    }
    let (values, floor, action, value) = best.expect("a validated model has at least one action");
    Backup {
        domain: Some(domain),
        values,
        floor,
        action,
        value,
    }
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
    scratch: &mut Scratch,
) -> (f64, usize) {
    let gamma = pomdp.discount();
    let mut best = (f64::NEG_INFINITY, 0);
    for a in 0..pomdp.n_actions() {
        let future: f64 = successors(pomdp, belief, a)
            .iter()
            .map(|(_, u)| {
                let k = by_state.best(u, scratch);
                scratch.values[k]
            })
            .sum();
        let value = expected_reward(pomdp, belief, a) + gamma * future;
        if value > best.0 {
            best = (value, a);
        }
    }
    best
}
