//! A certificate that undiscounted (γ = 1) value iteration diverges.
//!
//! Let `W = V^{t0}` and `V^t = T^p W` (`p = t − t0` backups of eq. 30).
//!
//! * **Towards +∞.** Let `E` be a set of states such that every action that
//!   was greedy at some state of `E` during those `p` backups keeps all its
//!   mass in `E` (no terminal probability, no column outside `E`), and
//!   `V^t − W ≥ δ > 0` on `E`. The composition `L` of the `p` greedy policy
//!   operators maps vectors on `E` to vectors on `E`, is monotone and
//!   commutes with adding a constant, and `V^t|_E = L(W|_E) ≥ W|_E + δ`.
//!   Since the optimal operator dominates every policy operator,
//!   `V^{t0 + n p}|_E ≥ L^n(W|_E) ≥ W|_E + n δ`: the values grow without
//!   bound (a positive-reward cycle that never has to end).
//! * **Towards −∞.** Let `E` be closed under *every* action (no terminal
//!   probability, no column outside `E`) with `V^t − W ≤ −δ < 0` on `E`.
//!   Then `T` restricted to `E` is a monotone self-map commuting with
//!   constants, and `V^{t0 + n p}|_E ≤ W|_E − n δ` (for example, a cost
//!   every step and no way to reach a terminal outcome).
//!
//! Both are exact in real arithmetic. In floating point the margin `δ` must
//! exceed `p · max(tolerance, 64 ε (‖V^t‖∞ + ‖W‖∞ + max|R|))`: the values
//! must move on average by more than the convergence tolerance per backup,
//! far above rounding. The largest such `E` is found by starting from all
//! states that moved enough in the right direction and removing, until
//! nothing changes, every state with a leaving or terminating action.
//!
//! For finite MDPs `V^t − t g*` stays bounded (`g*` the optimal gain), so if
//! some state has `g* ≠ 0` beyond the tolerance the certificate is found
//! once the window `p` is long enough; value iteration checks at
//! iterations 16, 32, 64, … with the window since the previous check.

use crate::tabular::TabularMdp;

/// Which way the values run off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Divergence {
    /// Values grow without bound: a reward cycle that never has to end.
    PlusInfinity,
    /// Values fall without bound: every choice keeps paying a cost forever.
    MinusInfinity,
}

/// State-level predecessor lists: `preds(j)` are the states with some
/// action whose row has column `j` (duplicates possible).
pub(crate) struct Predecessors {
    ptr: Vec<usize>,
    states: Vec<u32>,
}

impl Predecessors {
    pub(crate) fn new(mdp: &TabularMdp) -> Self {
        let n = mdp.n_states();
        let rows = n * mdp.n_actions();
        let mut count = vec![0usize; n + 1];
        for r in 0..rows {
            for &j in mdp.row_columns(r) {
                count[j as usize + 1] += 1;
            }
        }
        for j in 0..n {
            count[j + 1] += count[j];
        }
        let mut fill = count.clone();
        let mut states = vec![0u32; count[n]];
        for r in 0..rows {
            let i = (r / mdp.n_actions()) as u32;
            for &j in mdp.row_columns(r) {
                states[fill[j as usize]] = i;
                fill[j as usize] += 1;
            }
        }
        Self { ptr: count, states }
    }

    fn of(&self, j: usize) -> &[u32] {
        &self.states[self.ptr[j]..self.ptr[j + 1]]
    }
}

/// What value iteration did over one window of backups.
pub(crate) struct Window<'a> {
    /// `W`, the values at the start of the window.
    pub(crate) start: &'a [f64],
    /// `V^t`, the values after `length` backups.
    pub(crate) end: &'a [f64],
    /// `greedy[i * n_actions + a]`: action `a` was greedy at state `i` in some backup.
    pub(crate) greedy: &'a [bool],
    /// The number of backups `p`.
    pub(crate) length: usize,
}

/// The states certified divergent in `direction`, sorted, or an empty list;
/// `tolerance` is the convergence tolerance per backup.
pub(crate) fn certify(
    mdp: &TabularMdp,
    preds: &Predecessors,
    window: &Window<'_>,
    tolerance: f64,
    direction: Divergence,
) -> Vec<usize> {
    let (start, end, greedy) = (window.start, window.end, window.greedy);
    let norm = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let scale = norm(start) + norm(end) + mdp.max_abs_reward();
    let margin = window.length as f64 * tolerance.max(64.0 * f64::EPSILON * scale);
    let sign = match direction {
        Divergence::PlusInfinity => 1.0,
        Divergence::MinusInfinity => -1.0,
    };
    let n_actions = mdp.n_actions();
    let mut inside: Vec<bool> = start
        .iter()
        .zip(end)
        .map(|(w, v)| sign * (v - w) > margin)
        .collect();
    let closed = |i: usize, inside: &[bool]| {
        (0..n_actions).all(|a| {
            let r = i * n_actions + a;
            let used = direction == Divergence::MinusInfinity || greedy[r];
            !used
                || (mdp.terminals()[r] == 0.0
                    && mdp.row_columns(r).iter().all(|&j| inside[j as usize]))
        })
    };
    let mut work: Vec<usize> = (0..inside.len()).filter(|&i| inside[i]).collect();
    while let Some(i) = work.pop() {
        if inside[i] && !closed(i, &inside) {
            inside[i] = false;
            work.extend(
                preds
                    .of(i)
                    .iter()
                    .map(|&p| p as usize)
                    .filter(|&p| inside[p]),
            );
        }
    }
    (0..inside.len()).filter(|&i| inside[i]).collect()
}
