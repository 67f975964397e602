//! The sparse tabular MDP (T̃*, R̃*) over the support points (section 6).

use std::ops::Range;

use crate::FviError;
use crate::grid::check_point_count;

/// How far a row's probabilities plus its terminal probability may be from 1.
pub const ROW_TOLERANCE: f64 = 1e-9;

/// How far a loaded row's total may be from 1 (looser than [`ROW_TOLERANCE`]
/// because [`BuildParams::tolerance`](crate::BuildParams) may have been loosened).
pub const LOAD_TOLERANCE: f64 = 1e-6;

/// One `(state, action)` row given to [`TabularMdp::new`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TabularRow {
    /// R̃*(b̃*_i, a), eq. 31-32.
    pub reward: f64,
    /// `(j, T̃*(b̃*_i, a, b̃*_j))` pairs (eq. 36 summed over observations);
    /// duplicate `j` are added together.
    pub transitions: Vec<(usize, f64)>,
    /// Probability that the episode ends (value zero afterwards).
    pub terminal_probability: f64,
}

/// A finite MDP stored sparsely: for every state `i` and action `a` a
/// reward R̃*(i, a), a sparse row T̃*(i, a, ·) and a terminal probability,
/// with `Σ_j T̃*(i, a, j) + terminal = 1`.
///
/// Rows are numbered `i * n_actions + a`; within a row the columns are
/// increasing and distinct.
///
/// Serializable (serde); loading checks the structure again (sizes, column
/// order and range, probabilities, rewards) and that every row sums to 1
/// within [`LOAD_TOLERANCE`], so a damaged file is an error, not a wrong MDP.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "TabularParts")]
pub struct TabularMdp(TabularParts);

impl TabularMdp {
    /// Builds a tabular MDP from `n_states * n_actions` rows, in the order
    /// `(state 0, action 0), (state 0, action 1), …`.
    ///
    /// # Errors
    /// No states or actions, a wrong number of rows, a column out of range,
    /// a negative or non-finite probability or reward, a terminal
    /// probability outside [0, 1], or a row whose total is not 1 within
    /// [`ROW_TOLERANCE`].
    pub fn new(n_states: usize, n_actions: usize, rows: Vec<TabularRow>) -> Result<Self, FviError> {
        check_point_count(n_states, "the tabular MDP")?;
        if n_actions == 0 {
            return Err(FviError::NoActions);
        }
        if Some(rows.len()) != n_states.checked_mul(n_actions) {
            return Err(FviError::SizeMismatch {
                what: "rows vs states x actions (one per pair)",
                expected: n_states.saturating_mul(n_actions),
                found: rows.len(),
            });
        }
        let mut assembler = RowAssembler::with_capacity(rows.len(), 0);
        for (r, mut row) in rows.into_iter().enumerate() {
            let location = || format!("state {}, action {}", r / n_actions, r % n_actions);
            check_reward(row.reward, &location)?;
            check_terminal(row.terminal_probability, &location)?;
            let mut total = row.terminal_probability;
            for &(j, p) in &row.transitions {
                if j >= n_states {
                    return Err(FviError::InvalidTransition {
                        location: location(),
                        reason: format!("column {j} is out of range for {n_states} states"),
                    });
                }
                check_probability(p, &location)?;
                total += p;
            }
            check_total(total, ROW_TOLERANCE, &location)?;
            assembler.push(row.reward, &mut row.transitions, row.terminal_probability);
        }
        Ok(assembler.finish(n_states, n_actions))
    }

    /// Number of states (support points).
    pub fn n_states(&self) -> usize {
        self.0.n_states
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.0.n_actions
    }

    /// Number of stored transition entries.
    pub fn nnz(&self) -> usize {
        self.0.probs.len()
    }

    /// R̃*(i, a).
    pub fn reward(&self, state: usize, action: usize) -> f64 {
        self.0.rewards[self.row(state, action)]
    }

    /// The probability that the episode ends after `action` in `state`.
    pub fn terminal_probability(&self, state: usize, action: usize) -> f64 {
        self.0.terminal[self.row(state, action)]
    }

    /// The non-zero entries `(j, T̃*(i, a, j))` of a row, by increasing `j`.
    pub fn transitions(
        &self,
        state: usize,
        action: usize,
    ) -> impl Iterator<Item = (usize, f64)> + '_ {
        let r = self.row(state, action);
        let range = self.0.row_ptr[r]..self.0.row_ptr[r + 1];
        self.0.cols[range.clone()]
            .iter()
            .zip(&self.0.probs[range])
            .map(|(&j, &p)| (j as usize, p))
    }

    /// `max_{i,a} |R̃*(i, a)|`.
    pub fn max_abs_reward(&self) -> f64 {
        self.0.rewards.iter().fold(0.0, |m, r| m.max(r.abs()))
    }

    /// `Σ_j T̃*(i, a, j) V(j)` over the row's entries in column order.
    pub(crate) fn expected_next(&self, row: usize, values: &[f64]) -> f64 {
        let range = self.0.row_ptr[row]..self.0.row_ptr[row + 1];
        self.0.cols[range.clone()]
            .iter()
            .zip(&self.0.probs[range])
            .map(|(&j, &p)| p * values[j as usize])
            .sum()
    }

    /// Row index of `(state, action)`, panicking with a clear message when out of range.
    pub(crate) fn row(&self, state: usize, action: usize) -> usize {
        assert!(
            state < self.0.n_states && action < self.0.n_actions,
            "(state {state}, action {action}) is outside {} states × {} actions",
            self.0.n_states,
            self.0.n_actions
        );
        state * self.0.n_actions + action
    }

    /// The columns of a row.
    pub(crate) fn row_columns(&self, row: usize) -> &[u32] {
        &self.0.cols[self.0.row_ptr[row]..self.0.row_ptr[row + 1]]
    }

    /// The rewards, by row.
    pub(crate) fn rewards(&self) -> &[f64] {
        &self.0.rewards
    }

    /// The terminal probabilities, by row.
    pub(crate) fn terminals(&self) -> &[f64] {
        &self.0.terminal
    }
}

/// The rows of a contiguous range of support points, in the tabular MDP's
/// compressed-row form: what [`build_tabular_part`](crate::build_tabular_part)
/// returns and [`TabularMdp::from_parts`] joins (one process's share of a
/// build split across processes).
///
/// Rows are numbered as in [`TabularMdp`]: point-major, then action; a
/// row's columns are increasing and distinct.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TabularPart {
    /// The support points whose rows these are.
    pub points: Range<usize>,
    /// R̃*(i, a) by row (eq. 31-32).
    pub rewards: Vec<f64>,
    /// The terminal probability by row.
    pub terminal: Vec<f64>,
    /// The number of entries of each row.
    pub row_lengths: Vec<usize>,
    /// The columns j of the entries, row after row.
    pub columns: Vec<u32>,
    /// T̃*(i, a, j) of the entries (eq. 36), row after row.
    pub probabilities: Vec<f64>,
}

impl TabularMdp {
    /// Joins parts covering the support points `0..n_states` in order into
    /// the tabular MDP: the parts of [`build_tabular_part`](crate::build_tabular_part)
    /// give the [`build_tabular`](crate::build_tabular) result bit for bit.
    ///
    /// The structure is checked (sizes, columns increasing and in range,
    /// probabilities and rewards finite, terminal probabilities in [0, 1]);
    /// the row totals are not checked again, since the builder checked each
    /// action model against its own tolerance.
    ///
    /// # Errors
    /// No states or actions, too many states, parts that do not cover
    /// `0..n_states` in order or whose arrays have the wrong lengths
    /// ([`FviError::SizeMismatch`]), or an invalid entry.
    pub fn from_parts(
        n_states: usize,
        n_actions: usize,
        parts: Vec<TabularPart>,
    ) -> Result<Self, FviError> {
        check_point_count(n_states, "the tabular MDP")?;
        if n_actions == 0 {
            return Err(FviError::NoActions);
        }
        let mut all = RowAssembler::with_capacity(n_states * n_actions, 0);
        let mut next = 0;
        for part in parts {
            if part.points.start != next || part.points.end < part.points.start {
                return Err(FviError::SizeMismatch {
                    what: "first support point of a part vs the end of the part before",
                    expected: next,
                    found: part.points.start,
                });
            }
            let rows = part.points.len() * n_actions;
            let entries = part.columns.len();
            for (what, found, expected) in [
                ("a part's rewards vs its rows", part.rewards.len(), rows),
                (
                    "a part's terminal probabilities vs its rows",
                    part.terminal.len(),
                    rows,
                ),
                (
                    "a part's row lengths vs its rows",
                    part.row_lengths.len(),
                    rows,
                ),
                (
                    "a part's entries vs its row lengths",
                    part.row_lengths.iter().sum(),
                    entries,
                ),
                (
                    "a part's probabilities vs its columns",
                    part.probabilities.len(),
                    entries,
                ),
            ] {
                if found != expected {
                    return Err(FviError::SizeMismatch {
                        what,
                        expected,
                        found,
                    });
                }
            }
            let mut at = 0;
            for (r, &len) in part.row_lengths.iter().enumerate() {
                let state = part.points.start + r / n_actions;
                let location = || format!("state {state}, action {}", r % n_actions);
                check_reward(part.rewards[r], &location)?;
                check_terminal(part.terminal[r], &location)?;
                let cols = &part.columns[at..at + len];
                if cols.windows(2).any(|w| w[0] >= w[1])
                    || cols.iter().any(|&j| j as usize >= n_states)
                {
                    return Err(FviError::InvalidTransition {
                        location: location(),
                        reason: "columns are not increasing and within range".to_string(),
                    });
                }
                for &q in &part.probabilities[at..at + len] {
                    check_probability(q, &location)?;
                }
                at += len;
            }
            next = part.points.end;
            all.append(RowAssembler::from_part(part));
        }
        if next != n_states {
            return Err(FviError::SizeMismatch {
                what: "support points covered by the parts vs states",
                expected: n_states,
                found: next,
            });
        }
        Ok(all.finish(n_states, n_actions))
    }
}

/// Accumulates rows into the CSR arrays of a [`TabularMdp`].
pub(crate) struct RowAssembler {
    rewards: Vec<f64>,
    terminal: Vec<f64>,
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    probs: Vec<f64>,
}

impl RowAssembler {
    pub(crate) fn with_capacity(rows: usize, nnz: usize) -> Self {
        let mut row_ptr = Vec::with_capacity(rows + 1);
        row_ptr.push(0);
        Self {
            rewards: Vec::with_capacity(rows),
            terminal: Vec::with_capacity(rows),
            row_ptr,
            cols: Vec::with_capacity(nnz),
            probs: Vec::with_capacity(nnz),
        }
    }

    /// Appends a row: sorts `entries` by column (stably, so equal columns
    /// are added in the order given), merges duplicates, drops zeros.
    pub(crate) fn push(&mut self, reward: f64, entries: &mut [(usize, f64)], terminal: f64) {
        entries.sort_by_key(|e| e.0);
        let mut k = 0;
        while k < entries.len() {
            let j = entries[k].0;
            let mut p = 0.0;
            while k < entries.len() && entries[k].0 == j {
                p += entries[k].1;
                k += 1;
            }
            if p > 0.0 {
                self.cols.push(j as u32);
                self.probs.push(p);
            }
        }
        self.rewards.push(reward);
        self.terminal.push(terminal);
        self.row_ptr.push(self.cols.len());
    }

    /// Appends rows already in CSR form (another assembler's output).
    pub(crate) fn append(&mut self, other: RowAssembler) {
        let base = self.cols.len();
        self.rewards.extend(other.rewards);
        self.terminal.extend(other.terminal);
        self.row_ptr
            .extend(other.row_ptr[1..].iter().map(|&p| p + base));
        self.cols.extend(other.cols);
        self.probs.extend(other.probs);
    }

    /// These rows as the part of the support points `points`.
    pub(crate) fn into_part(self, points: Range<usize>) -> TabularPart {
        TabularPart {
            points,
            rewards: self.rewards,
            terminal: self.terminal,
            row_lengths: self.row_ptr.windows(2).map(|w| w[1] - w[0]).collect(),
            columns: self.cols,
            probabilities: self.probs,
        }
    }

    /// A part's rows (already checked) as an assembler.
    fn from_part(part: TabularPart) -> Self {
        let mut row_ptr = Vec::with_capacity(part.row_lengths.len() + 1);
        row_ptr.push(0);
        row_ptr.extend(part.row_lengths.iter().scan(0, |at, &len| {
            *at += len;
            Some(*at)
        }));
        Self {
            rewards: part.rewards,
            terminal: part.terminal,
            row_ptr,
            cols: part.columns,
            probs: part.probabilities,
        }
    }

    pub(crate) fn finish(self, n_states: usize, n_actions: usize) -> TabularMdp {
        debug_assert_eq!(self.rewards.len(), n_states * n_actions);
        TabularMdp(TabularParts {
            n_states,
            n_actions,
            rewards: self.rewards,
            terminal: self.terminal,
            row_ptr: self.row_ptr,
            cols: self.cols,
            probs: self.probs,
        })
    }
}

/// `Ok` if `ok`, else [`FviError::InvalidTransition`] at `location` with `reason`.
fn require(
    ok: bool,
    location: &impl Fn() -> String,
    reason: impl FnOnce() -> String,
) -> Result<(), FviError> {
    if ok {
        Ok(())
    } else {
        Err(FviError::InvalidTransition {
            location: location(),
            reason: reason(),
        })
    }
}

pub(crate) fn check_reward(reward: f64, location: &impl Fn() -> String) -> Result<(), FviError> {
    require(reward.is_finite(), location, || {
        format!("reward {reward} is not a finite number")
    })
}

pub(crate) fn check_terminal(p: f64, location: &impl Fn() -> String) -> Result<(), FviError> {
    require((0.0..=1.0).contains(&p), location, || {
        format!("terminal probability {p} is outside [0, 1]")
    })
}

pub(crate) fn check_probability(p: f64, location: &impl Fn() -> String) -> Result<(), FviError> {
    require(p.is_finite() && p >= 0.0, location, || {
        format!("transition probability {p} is negative or not finite")
    })
}

pub(crate) fn check_total(
    total: f64,
    tolerance: f64,
    location: &impl Fn() -> String,
) -> Result<(), FviError> {
    require((total - 1.0).abs() <= tolerance, location, || {
        format!(
            "probabilities plus terminal probability sum to {total}, not 1 (tolerance {tolerance})"
        )
    })
}

/// The fields of a [`TabularMdp`], as serialized (a newtype struct
/// serializes as its field, so the format is these fields); checked before
/// use when loaded.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct TabularParts {
    n_states: usize,
    n_actions: usize,
    rewards: Vec<f64>,
    terminal: Vec<f64>,
    row_ptr: Vec<usize>,
    cols: Vec<u32>,
    probs: Vec<f64>,
}

impl TryFrom<TabularParts> for TabularMdp {
    type Error = FviError;

    fn try_from(p: TabularParts) -> Result<Self, FviError> {
        let rows = p.n_states.checked_mul(p.n_actions);
        let sizes_ok = p.n_states > 0
            && p.n_actions > 0
            && rows == Some(p.rewards.len())
            && p.terminal.len() == p.rewards.len()
            && p.row_ptr.len() == p.rewards.len() + 1
            && p.row_ptr.first() == Some(&0)
            && p.row_ptr.windows(2).all(|w| w[0] <= w[1])
            && p.row_ptr.last() == Some(&p.cols.len())
            && p.cols.len() == p.probs.len();
        if !sizes_ok {
            return Err(FviError::DamagedTable);
        }
        for r in 0..p.rewards.len() {
            let location = || {
                format!(
                    "saved tabular MDP, state {}, action {}",
                    r / p.n_actions,
                    r % p.n_actions
                )
            };
            check_reward(p.rewards[r], &location)?;
            check_terminal(p.terminal[r], &location)?;
            let range = p.row_ptr[r]..p.row_ptr[r + 1];
            let cols = &p.cols[range.clone()];
            if cols.windows(2).any(|w| w[0] >= w[1])
                || cols.iter().any(|&j| j as usize >= p.n_states)
            {
                return Err(FviError::InvalidTransition {
                    location: location(),
                    reason: "columns are not increasing and within range".to_string(),
                });
            }
            let mut total = p.terminal[r];
            for &q in &p.probs[range] {
                check_probability(q, &location)?;
                total += q;
            }
            check_total(total, LOAD_TOLERANCE, &location)?;
        }
        Ok(Self(p))
    }
}
