//! A memo of a compressed controller's decisions, shared by a prototype and
//! all its clones (one trial set).
//!
//! A compressed controller's step is a pure function of the exact belief
//! and of the coordinates it kept from the previous step (the warm start of
//! eq. 26): the projection, every action's value and the argmax are
//! deterministic, and the random generator is not used. Trials of one set
//! start from the same b₀ and share their first steps whenever they draw
//! the same observations, so the same step recurs many times. The memo
//! keys a step by the exact bits of both inputs and stores the whole
//! outcome, failures included, so a step answered from the memo gives
//! bit for bit what recomputing it would: results do not depend on the
//! memo, on which thread filled it, or on the thread count.

use std::collections::HashMap;
use std::sync::Mutex;

/// The most bytes of keys and coordinates one memo holds; past this it only
/// answers what it already has (the outcomes are the same either way).
const MEMO_BYTES: usize = 64 << 20;

/// One step of a compressed controller: the coordinates it keeps, the
/// action it takes, and what failed on the way.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Decision {
    /// The coordinates kept for the next step's warm start (`None` while
    /// no compression has succeeded in the episode).
    pub(crate) coordinates: Option<Vec<f64>>,
    /// The action taken.
    pub(crate) action: usize,
    /// Failed compressions and action values ([`crate::ControllerFailures`]).
    pub(crate) failures: usize,
    /// Whether every action failed and action 0 was taken.
    pub(crate) fallback: bool,
}

/// The decisions of one trial set, keyed by the exact inputs of a step.
#[derive(Debug, Default)]
pub(crate) struct DecisionMemo {
    inner: Mutex<Inner>,
}

#[derive(Debug, Default)]
struct Inner {
    decisions: HashMap<Box<[u64]>, Decision>,
    bytes: usize,
}

/// The bits of a step's inputs: the belief's entries, then the previous
/// coordinates when there are any (the lengths are fixed per controller,
/// so `None` and `Some` never give the same key). `extra` is prepended
/// (the visible part of a model that has one).
pub(crate) fn step_key(extra: &[u64], belief: &[f64], previous: Option<&[f64]>) -> Box<[u64]> {
    extra
        .iter()
        .copied()
        .chain(belief.iter().map(|v| v.to_bits()))
        .chain(previous.into_iter().flatten().map(|v| v.to_bits()))
        .collect()
}

impl DecisionMemo {
    /// The decision stored under `key`, if any.
    pub(crate) fn get(&self, key: &[u64]) -> Option<Decision> {
        self.lock().decisions.get(key).cloned()
    }

    /// Stores `decision` under `key` unless the memo is full.
    pub(crate) fn insert(&self, key: Box<[u64]>, decision: &Decision) {
        let size = 8 * (key.len() + decision.coordinates.as_ref().map_or(0, Vec::len));
        let mut inner = self.lock();
        if inner.bytes + size <= MEMO_BYTES && !inner.decisions.contains_key(&key) {
            inner.bytes += size;
            inner.decisions.insert(key, decision.clone());
        }
    }

    /// The map, also after a panic elsewhere (every stored entry is whole:
    /// inserting is the only mutation).
    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        self.inner
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_tell_a_missing_warm_start_from_a_zero_one() {
        let b = [0.5, 0.5];
        assert_ne!(step_key(&[], &b, None), step_key(&[], &b, Some(&[0.0])));
        assert_ne!(
            step_key(&[], &b, Some(&[0.0])),
            step_key(&[], &b, Some(&[-0.0]))
        );
        assert_ne!(step_key(&[1], &b, None), step_key(&[2], &b, None));
    }

    #[test]
    fn a_stored_decision_is_returned_and_never_overwritten() {
        let memo = DecisionMemo::default();
        let key = step_key(&[], &[1.0], None);
        let first = Decision {
            coordinates: Some(vec![0.25]),
            action: 2,
            failures: 1,
            fallback: false,
        };
        assert_eq!(memo.get(&key), None);
        memo.insert(key.clone(), &first);
        memo.insert(
            key.clone(),
            &Decision {
                action: 0,
                ..first.clone()
            },
        );
        assert_eq!(memo.get(&key), Some(first));
    }
}
