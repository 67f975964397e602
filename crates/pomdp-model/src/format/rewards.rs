//! `R:` statements and their reduction to R(s,a).
//!
//! The format gives rewards r(a, s, s', o) with wildcards, and the value for
//! a combination comes from the **last** statement matching it. The model
//! keeps the expected immediate reward
//! `R(s,a) = Σ_{s'} T(s'|s,a) Σ_o O(o|s',a) r(a,s,s',o)` (the quantity of the
//! paper's eq. 31-32), computed here once T and O are known. Only the
//! reachable (s', o) pairs are visited. When the latest statement for (s, a)
//! covers every outcome with one value (the usual `R: a : s : * : * v`) the
//! cost is a few lookups; otherwise each reachable (s', o) looks at the
//! statements indexed under its (a, s, s') patterns, latest first.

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

/// An action or state position of a statement: `Some(i)`, or `None` for `*`.
type Key = Option<usize>;

fn key(p: Pattern) -> Key {
    match p {
        Pattern::All => None,
        Pattern::One(i) => Some(i),
    }
}

/// The statements sharing one (action, state) pattern, by next-state pattern.
/// Ids are in file order, so the latest statement is last in each list.
#[derive(Debug, Default)]
struct Group {
    any_next: Vec<u32>,
    by_next: HashMap<usize, Vec<u32>>,
    latest: u32,
}

/// The `R:` statements of a file, indexed by their (action, state) and then
/// next-state patterns, so finding the statement that decides r(a, s, s', o)
/// looks at a handful of short lists whatever the number of statements.
#[derive(Debug, Default)]
pub(crate) struct RewardStatements {
    statements: Vec<RewardStatement>,
    groups: HashMap<(Key, Key), Group>,
}

impl RewardStatements {
    /// Appends a statement (later statements take precedence).
    pub(crate) fn push(&mut self, statement: RewardStatement) {
        let id = self.statements.len() as u32;
        let group = self
            .groups
            .entry((key(statement.action), key(statement.state)))
            .or_default();
        match statement.next_state {
            Pattern::All => group.any_next.push(id),
            Pattern::One(n) => group.by_next.entry(n).or_default().push(id),
        }
        group.latest = id;
        self.statements.push(statement);
    }

    /// R(s,a) at `s * |A| + a`, from the final transition and observation matrices.
    ///
    /// When the latest statement matching (a, s) decides r for every (s', o)
    /// with one value, R(s,a) is that value exactly (Σ T·O = 1 for a valid
    /// model); otherwise it is the sum Σ T·O·r over the reachable (s', o).
    ///
    /// `Err(terms)` when the sums would take more than `max_terms` terms
    /// (one per reachable (s, a, s', o)): counted first, in O(nnz T).
    pub(crate) fn expected(
        &self,
        transitions: &[CsrMatrix],
        observations: &[CsrMatrix],
        max_terms: u64,
    ) -> Result<Vec<f64>, u64> {
        let na = transitions.len();
        let ns = transitions.first().map_or(0, CsrMatrix::n_rows);
        let mut rewards = vec![0.0; ns * na];
        if self.statements.is_empty() {
            return Ok(rewards);
        }
        let mut terms = 0u64;
        self.each_pair(ns, na, |s, a, _, latest| {
            if !latest.covers_all_outcomes() {
                let (next_states, _) = transitions[a].row(s);
                terms += next_states
                    .iter()
                    .map(|&n| observations[a].row(n as usize).0.len() as u64)
                    .sum::<u64>();
            }
        });
        if terms > max_terms {
            return Err(terms);
        }
        self.each_pair(ns, na, |s, a, groups, latest| {
            rewards[s * na + a] = if latest.covers_all_outcomes() {
                latest.value(s, 0, 0)
            } else {
                self.reduce(s, groups, &transitions[a], &observations[a])
            };
        });
        Ok(rewards)
    }

    /// Calls `f(s, a, groups, latest)` for every (s, a) some statement
    /// matches: the groups of statements that can match it and the latest of them.
    fn each_pair(
        &self,
        ns: usize,
        na: usize,
        mut f: impl FnMut(usize, usize, &[&Group], &RewardStatement),
    ) {
        let mut groups: Vec<&Group> = Vec::with_capacity(4);
        for s in 0..ns {
            for a in 0..na {
                groups.clear();
                groups.extend(
                    [
                        (Some(a), Some(s)),
                        (Some(a), None),
                        (None, Some(s)),
                        (None, None),
                    ]
                    .iter()
                    .filter_map(|k| self.groups.get(k)),
                );
                let Some(latest) = groups.iter().map(|g| g.latest).max() else {
                    continue;
                };
                f(s, a, &groups, &self.statements[latest as usize]);
            }
        }
    }

    /// The latest statement among `groups` matching next state `next` and observation `z`.
    fn decide(&self, groups: &[&Group], next: usize, z: usize) -> Option<&RewardStatement> {
        let mut best: Option<u32> = None;
        for g in groups {
            for list in [Some(&g.any_next), g.by_next.get(&next)]
                .into_iter()
                .flatten()
            {
                let found = list
                    .iter()
                    .rev()
                    .take_while(|&&id| best.is_none_or(|b| id > b))
                    .find(|&&id| self.statements[id as usize].observation.matches(z));
                if let Some(&id) = found {
                    best = Some(id);
                }
            }
        }
        best.map(|id| &self.statements[id as usize])
    }

    /// Σ_{s'} T(s'|s,a) Σ_o O(o|s',a) r(a,s,s',o), r from the deciding statement
    /// (0 where none matches); exactly r when r is the same everywhere.
    fn reduce(&self, s: usize, groups: &[&Group], t: &CsrMatrix, o: &CsrMatrix) -> f64 {
        let mut total = 0.0;
        let mut first: Option<f64> = None;
        let mut constant = true;
        let (next_states, t_probs) = t.row(s);
        for (&next, &pt) in next_states.iter().zip(t_probs) {
            let next = next as usize;
            let (zs, o_probs) = o.row(next);
            for (&z, &po) in zs.iter().zip(o_probs) {
                let z = z as usize;
                let r = self
                    .decide(groups, next, z)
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
