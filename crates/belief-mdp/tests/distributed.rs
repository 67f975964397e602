//! The distributed build and evaluation with 1 to 5 ranks as threads of
//! one test, bit for bit against one process (tests/mpi.rs runs the same
//! cases under mpirun).

mod common;

use std::sync::{Barrier, Mutex};

use belief_mdp::BeliefMdpError;
use belief_mdp::distributed::Ranks;

/// What the rank threads share: one slot per rank and a barrier.
struct Shared {
    size: usize,
    barrier: Barrier,
    words: Mutex<Vec<Vec<u64>>>,
    numbers: Mutex<Vec<Vec<f64>>>,
}

/// Rank `rank` of the threads sharing `shared`.
struct ThreadRank<'a> {
    rank: usize,
    shared: &'a Shared,
}

impl ThreadRank<'_> {
    fn all<T: Clone>(&self, slots: &Mutex<Vec<Vec<T>>>, local: &[T]) -> Vec<Vec<T>> {
        slots.lock().unwrap()[self.rank] = local.to_vec();
        self.shared.barrier.wait();
        let out = slots.lock().unwrap().clone();
        self.shared.barrier.wait();
        out
    }
}

impl Ranks for ThreadRank<'_> {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.shared.size
    }
    fn all_gather_u64(&self, local: &[u64]) -> Result<Vec<Vec<u64>>, BeliefMdpError> {
        Ok(self.all(&self.shared.words, local))
    }
    fn all_gather_f64(&self, local: &[f64]) -> Result<Vec<Vec<f64>>, BeliefMdpError> {
        Ok(self.all(&self.shared.numbers, local))
    }
}

#[test]
fn one_process_is_its_own_reference() {
    for (name, outcome) in common::split::cases(&epca::SingleProcess) {
        assert!(outcome.is_ok(), "{name}: {outcome:?}");
    }
}

#[test]
fn two_to_five_ranks_give_the_one_process_build_and_evaluation_bit_for_bit() {
    for size in 2..=5 {
        let shared = Shared {
            size,
            barrier: Barrier::new(size),
            words: Mutex::new(vec![Vec::new(); size]),
            numbers: Mutex::new(vec![Vec::new(); size]),
        };
        let outcomes: Vec<_> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..size)
                .map(|rank| {
                    let shared = &shared;
                    scope.spawn(move || common::split::cases(&ThreadRank { rank, shared }))
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (rank, cases) in outcomes.iter().enumerate() {
            assert!(cases.len() >= 4, "rank {rank} ran {} cases", cases.len());
            for (name, outcome) in cases {
                assert!(
                    outcome.is_ok(),
                    "{size} ranks, rank {rank}, {name}: {outcome:?}"
                );
            }
        }
    }
}
