//! A memo of a deterministic controller's steps, shared by a prototype and
//! all its clones (one trial set; docs/people.md, "Speed").
//!
//! Until the person is found every observation is `not seen`, so the belief
//! depends on the robot's path only, and a controller that decides from the
//! belief alone (every compressed controller here: its random generator is
//! never used) drives the same path in every trial until that trial's
//! person is found. The memo is a trie over steps: a node is keyed by its
//! parent node and the exact bits of the step's inputs (pose and belief),
//! and stores the action taken and the controller as it was after the step
//! (its warm start). A step found in the memo restores that controller, so
//! it gives bit for bit what recomputing it would: results do not depend on
//! the memo, on which thread filled it, or on the thread count.

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use belief_filter::Controller;
use rand::RngCore;

/// The most bytes of keys one memo holds; past this, new steps are computed
/// and not stored (the outcomes are the same either way).
const MEMO_BYTES: usize = 256 << 20;

/// No node: the root's parent, and the state after a step the memo did not store.
const NONE: usize = usize::MAX;

/// The root: no step taken since the reset.
const ROOT: usize = usize::MAX - 1;

struct Trie<K> {
    children: HashMap<(usize, Box<[u64]>), usize>,
    nodes: Vec<(usize, K)>,
    bytes: usize,
}

/// A controller that reports how many things failed in its last step.
pub trait StepFailures {
    /// Failures in the last `act`.
    fn step_failures(&self) -> usize;
}

/// `inner` with a shared memo of its steps. `inner` must not draw from the
/// random generator it is given and must decide from its inputs and its own
/// state only (its state after `reset` being always the same).
pub struct Memoized<K> {
    inner: K,
    /// The node of the last step (`ROOT` after a reset; `NONE` once a step
    /// was not stored, after which nothing is looked up until the next reset).
    node: usize,
    trie: Arc<Mutex<Trie<K>>>,
    /// Failures of the steps stored, and of every step computed once the
    /// memo is full ([`StepFailures`]).
    failures: Arc<AtomicUsize>,
}

impl<K: Clone> Clone for Memoized<K> {
    fn clone(&self) -> Self {
        Self {
            inner: self.inner.clone(),
            node: self.node,
            trie: Arc::clone(&self.trie),
            failures: Arc::clone(&self.failures),
        }
    }
}

impl<K: Controller<usize> + Clone + StepFailures> Memoized<K> {
    /// `inner` with an empty memo.
    pub fn new(inner: K) -> Self {
        Self {
            inner,
            node: ROOT,
            trie: Arc::new(Mutex::new(Trie {
                children: HashMap::new(),
                nodes: Vec::new(),
                bytes: 0,
            })),
            failures: Arc::default(),
        }
    }

    /// The controller inside.
    pub fn inner(&self) -> &K {
        &self.inner
    }

    /// Failures counted once per distinct step: a step answered from the
    /// memo, or computed by a second clone while the first stored it, adds
    /// nothing (every distinct step is counted once while the memo has room).
    pub fn failures(&self) -> usize {
        self.failures.load(Ordering::Relaxed)
    }

    /// Steps stored.
    pub fn stored(&self) -> usize {
        self.lock().nodes.len()
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Trie<K>> {
        self.trie.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl<K: Controller<usize> + Clone + StepFailures> Controller<usize> for Memoized<K> {
    fn act(&mut self, pose: &usize, belief: &[f64], rng: &mut dyn RngCore) -> usize {
        if self.node == NONE {
            let action = self.inner.act(pose, belief, rng);
            self.failures
                .fetch_add(self.inner.step_failures(), Ordering::Relaxed);
            return action;
        }
        let key: Box<[u64]> = std::iter::once(*pose as u64)
            .chain(belief.iter().map(|v| v.to_bits()))
            .collect();
        let parent = self.node;
        let found = {
            let trie = self.lock();
            trie.children
                .get(&(parent, key.clone()))
                .map(|&n| (n, trie.nodes[n].clone()))
        };
        if let Some((n, (action, k))) = found {
            self.inner = k;
            self.node = n;
            return action;
        }
        let action = self.inner.act(pose, belief, rng);
        let shared = Arc::clone(&self.trie);
        let mut trie = shared.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(&n) = trie.children.get(&(parent, key.clone())) {
            // Another clone stored the same step meanwhile (the same outcome).
            self.node = n;
        } else if trie.bytes + 8 * key.len() <= MEMO_BYTES {
            trie.bytes += 8 * key.len();
            let n = trie.nodes.len();
            trie.nodes.push((action, self.inner.clone()));
            trie.children.insert((parent, key), n);
            self.node = n;
            self.failures
                .fetch_add(self.inner.step_failures(), Ordering::Relaxed);
        } else {
            self.node = NONE;
            self.failures
                .fetch_add(self.inner.step_failures(), Ordering::Relaxed);
        }
        action
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.node = ROOT;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Counts its own steps: the action is the step count mod 3.
    #[derive(Clone, Default)]
    struct Counter {
        steps: usize,
        calls: Arc<std::sync::atomic::AtomicUsize>,
    }

    impl Controller<usize> for Counter {
        fn act(&mut self, _: &usize, belief: &[f64], _: &mut dyn RngCore) -> usize {
            self.calls
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            self.steps += 1;
            (self.steps + (belief[0] > 0.5) as usize) % 3
        }
        fn reset(&mut self) {
            self.steps = 0;
        }
    }

    impl StepFailures for Counter {
        fn step_failures(&self) -> usize {
            0
        }
    }

    #[test]
    fn a_repeated_path_is_answered_from_the_memo_with_the_same_actions() {
        let counter = Counter::default();
        let calls = Arc::clone(&counter.calls);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let proto = Memoized::new(counter);
        let path = [[0.2, 0.8], [0.7, 0.3], [0.7, 0.3], [0.1, 0.9]];
        let run = |k: &mut Memoized<Counter>, rng: &mut rand_chacha::ChaCha8Rng| {
            k.reset();
            path.iter().map(|b| k.act(&3, b, rng)).collect::<Vec<_>>()
        };
        let first = run(&mut proto.clone(), &mut rng);
        assert_eq!(calls.load(std::sync::atomic::Ordering::Relaxed), 4);
        let second = run(&mut proto.clone(), &mut rng);
        assert_eq!(first, second);
        assert_eq!(first, vec![1, 0, 1, 1]);
        assert_eq!(calls.load(std::sync::atomic::Ordering::Relaxed), 4);
        // A path that leaves the stored one is computed from the restored state.
        let mut k = proto.clone();
        k.reset();
        k.act(&3, &path[0], &mut rng);
        assert_eq!(k.act(&3, &[0.9, 0.1], &mut rng), 0);
        assert_eq!(calls.load(std::sync::atomic::Ordering::Relaxed), 5);
        assert_eq!(proto.stored(), 5);
    }
}
