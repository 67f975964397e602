//! `R:` statements and their reduction to R(s,a).
//!
//! The format gives rewards r(a, s, s', o) with wildcards, and the value for
//! a combination comes from the **last** statement matching it. The model
//! keeps the expected immediate reward
//! `R(s,a) = Σ_{s'} T(s'|s,a) Σ_o O(o|s',a) r(a,s,s',o)` (the quantity of the
//! paper's eq. 31-32), computed here once T and O are known. Only the
//! reachable (s', o) pairs are visited. Statements are indexed by their
//! (action, state) patterns; when the latest statement for (s, a) covers
//! every outcome with one value (the usual `R: a : s : * : * v`) the cost is
//! constant, otherwise each reachable (s', o) scans the statements matching
//! (a, s), latest first, so files that give many next-state-specific rewards
//! for the same (a, s) pay in proportion to their number.

use std::collections::HashMap;

use crate::CsrMatrix;

/// A position in a statement: one element or `*`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Pattern {
    All,
    One(usize),
}

impl Pattern {
    fn matches(self, i: usize) -> bool {
        match self {
            Pattern::All => true,
            Pattern::One(j) => i == j,
        }
    }

    /// The elements the pattern covers among `0..len`.
    pub(crate) fn range(self, len: usize) -> std::ops::Range<usize> {
        match self {
            Pattern::All => 0..len,
            Pattern::One(j) => j..j + 1,
        }
    }
}

/// One `R:` statement: four patterns and a table of values indexed by
/// `s·s_stride + s'·next_stride + o·obs_stride` (all strides zero for a
/// single value).
#[derive(Debug, Clone)]
pub(crate) struct RewardStatement {
    pub(crate) action: Pattern,
    pub(crate) state: Pattern,
    pub(crate) next_state: Pattern,
    pub(crate) observation: Pattern,
    pub(crate) values: Vec<f64>,
    pub(crate) s_stride: usize,
    pub(crate) next_stride: usize,
    pub(crate) obs_stride: usize,
}

impl RewardStatement {
    /// A single value for every combination the patterns match.
    pub(crate) fn single(
        action: Pattern,
        state: Pattern,
        next_state: Pattern,
        observation: Pattern,
        value: f64,
    ) -> Self {
        Self {
            action,
            state,
            next_state,
            observation,
            values: vec![value],
            s_stride: 0,
            next_stride: 0,
            obs_stride: 0,
        }
    }

    fn value(&self, s: usize, next: usize, o: usize) -> f64 {
        self.values[s * self.s_stride + next * self.next_stride + o * self.obs_stride]
    }

    /// Whether the value does not depend on (s', o) and every (s', o) matches.
    fn covers_all_outcomes(&self) -> bool {
        self.next_state == Pattern::All
            && self.observation == Pattern::All
            && self.next_stride == 0
            && self.obs_stride == 0
    }
}

/// The `R:` statements of a file, indexed by their (action, state) patterns.
#[derive(Debug, Default)]
pub(crate) struct RewardStatements {
    statements: Vec<RewardStatement>,
    by_action_state: HashMap<(usize, usize), Vec<u32>>,
    by_action: HashMap<usize, Vec<u32>>,
    by_state: HashMap<usize, Vec<u32>>,
    by_neither: Vec<u32>,
}

impl RewardStatements {
    /// Appends a statement (later statements take precedence).
    pub(crate) fn push(&mut self, statement: RewardStatement) {
        let id = self.statements.len() as u32;
        let list = match (statement.action, statement.state) {
            (Pattern::One(a), Pattern::One(s)) => self.by_action_state.entry((a, s)).or_default(),
            (Pattern::One(a), Pattern::All) => self.by_action.entry(a).or_default(),
            (Pattern::All, Pattern::One(s)) => self.by_state.entry(s).or_default(),
            (Pattern::All, Pattern::All) => &mut self.by_neither,
        };
        list.push(id);
        self.statements.push(statement);
    }

    /// R(s,a) at `s * |A| + a`, from the final transition and observation matrices.
    ///
    /// When one statement decides r for every reachable (s', o) of (s, a), and its
    /// value does not depend on them, R(s,a) is that value exactly (Σ T·O = 1 for
    /// a valid model); otherwise it is the sum Σ T·O·r.
    pub(crate) fn expected(
        &self,
        transitions: &[CsrMatrix],
        observations: &[CsrMatrix],
    ) -> Vec<f64> {
        let na = transitions.len();
        let ns = transitions.first().map_or(0, CsrMatrix::n_rows);
        let mut rewards = vec![0.0; ns * na];
        let empty = Vec::new();
        let mut candidates: Vec<u32> = Vec::new();
        for s in 0..ns {
            for a in 0..na {
                candidates.clear();
                for list in [
                    self.by_action_state.get(&(a, s)).unwrap_or(&empty),
                    self.by_action.get(&a).unwrap_or(&empty),
                    self.by_state.get(&s).unwrap_or(&empty),
                    &self.by_neither,
                ] {
                    candidates.extend_from_slice(list);
                }
                if candidates.is_empty() {
                    continue;
                }
                candidates.sort_unstable_by(|x, y| y.cmp(x));
                rewards[s * na + a] =
                    self.reduce(s, &candidates, &transitions[a], &observations[a]);
            }
        }
        rewards
    }

    /// Σ_{s'} T(s'|s,a) Σ_o O(o|s',a) r(a,s,s',o), where r comes from the first
    /// matching statement of `candidates` (latest first).
    fn reduce(&self, s: usize, candidates: &[u32], t: &CsrMatrix, o: &CsrMatrix) -> f64 {
        let latest = &self.statements[candidates[0] as usize];
        if latest.covers_all_outcomes() {
            return latest.value(s, 0, 0);
        }
        let mut total = 0.0;
        let mut first: Option<f64> = None;
        let mut constant = true;
        let (next_states, t_probs) = t.row(s);
        for (&next, &pt) in next_states.iter().zip(t_probs) {
            let next = next as usize;
            let (zs, o_probs) = o.row(next);
            for (&z, &po) in zs.iter().zip(o_probs) {
                let z = z as usize;
                let r = candidates
                    .iter()
                    .map(|&id| &self.statements[id as usize])
                    .find(|st| st.next_state.matches(next) && st.observation.matches(z))
                    .map_or(0.0, |st| st.value(s, next, z));
                match first {
                    None => first = Some(r),
                    Some(f) if f != r => constant = false,
                    Some(_) => {}
                }
                total += pt * po * r;
            }
        }
        match first {
            Some(r) if constant => r,
            _ => total,
        }
    }
}
