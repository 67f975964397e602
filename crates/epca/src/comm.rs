//! The seam between one fit and the processes that share it.
//!
//! A fit runs on one or more *ranks*. Each rank owns a contiguous range of
//! the column blocks of the B̃ step and of the row blocks of the U step
//! ([`Layout`]); the blocks themselves are fixed by the data (32 columns,
//! 128 rows), never by the number of ranks. After each half-step the ranks
//! exchange the small factor they updated ([`Ops::gather`]: B̃ and the
//! offsets after the B̃ step, U after the U step), and every sum that the
//! single-process sweep forms block by block is formed in the same order
//! across ranks ([`Ops::chain`]), so the result does not depend on how many
//! ranks there are. One process is the one-rank case ([`SingleProcess`]);
//! with the `mpi` feature an MPI communicator is a [`Collective`] too.

use std::ops::Range;

use crate::EpcaError;
use crate::batched::{COL_BLOCK, ROW_BLOCK};

/// Something the ranks of a distributed fit talk through: [`SingleProcess`]
/// or, with the `mpi` feature, `mpi::topology::SimpleCommunicator` (the
/// world of `mpi::initialize`). Sealed: its operations are the crate's.
pub trait Collective: private::Ops {}

/// One process holding all the data: the ordinary fit.
#[derive(Debug, Clone, Copy, Default)]
pub struct SingleProcess;

pub(crate) mod private {
    /// The collective operations a fit needs; every rank calls each of them
    /// in the same order.
    pub trait Ops {
        /// This rank, from 0.
        fn rank(&self) -> usize;
        /// Number of ranks.
        fn size(&self) -> usize;
        /// Every rank's `local` concatenated in rank order (an allgatherv);
        /// `counts[r]` is the length of rank r's part.
        fn gather(&self, local: &[f64], counts: &[usize]) -> Vec<f64>;
        /// A fold in rank order: rank 0 applies `f` to `carry`, hands the
        /// result to rank 1, which applies its `f`, and so on; every rank
        /// ends with the last rank's result. With each rank's `f` adding its
        /// own blocks in block order, this is the single-process sum, bit
        /// for bit.
        fn chain(&self, carry: &mut [f64], f: &mut dyn FnMut(&mut [f64]));
        /// Σ over ranks of `x` (an exact integer all-reduce).
        fn sum(&self, x: u64) -> u64;
        /// An all-to-all: `send[r]` goes to rank r; returns what every rank
        /// sent to this one, in rank order.
        fn exchange_indices(&self, send: Vec<Vec<u64>>) -> Vec<Vec<u64>>;
        /// [`Ops::exchange_indices`] for numbers.
        fn exchange_values(&self, send: Vec<Vec<f64>>) -> Vec<Vec<f64>>;
    }
}

impl Collective for SingleProcess {}

impl private::Ops for SingleProcess {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn gather(&self, local: &[f64], _counts: &[usize]) -> Vec<f64> {
        local.to_vec()
    }
    fn chain(&self, carry: &mut [f64], f: &mut dyn FnMut(&mut [f64])) {
        f(carry);
    }
    fn sum(&self, x: u64) -> u64 {
        x
    }
    fn exchange_indices(&self, send: Vec<Vec<u64>>) -> Vec<Vec<u64>> {
        send
    }
    fn exchange_values(&self, send: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
        send
    }
}

#[cfg(feature = "mpi")]
mod over_mpi {
    use mpi::datatype::PartitionMut;
    use mpi::topology::SimpleCommunicator;
    use mpi::traits::{
        Communicator, CommunicatorCollectives, Destination, Equivalence, Root, Source,
    };
    use mpi::{Count, collective::SystemOperation};

    /// MPI counts are `int`; the fit checks its sizes against this first.
    fn counts_and_displacements(counts: &[usize]) -> (Vec<Count>, Vec<Count>) {
        let counts: Vec<Count> = counts
            .iter()
            .map(|&c| Count::try_from(c).expect("message sizes are checked by the fit"))
            .collect();
        let displs = counts
            .iter()
            .scan(0, |acc, &c| {
                let at = *acc;
                *acc += c;
                Some(at)
            })
            .collect();
        (counts, displs)
    }

    fn exchange<T: Equivalence + Default + Clone>(
        comm: &SimpleCommunicator,
        send: Vec<Vec<T>>,
    ) -> Vec<Vec<T>> {
        let sizes: Vec<u64> = send.iter().map(|v| v.len() as u64).collect();
        let mut incoming = vec![0u64; sizes.len()];
        comm.all_to_all_into(&sizes[..], &mut incoming[..]);
        let sent: Vec<usize> = sizes.iter().map(|&s| s as usize).collect();
        let received: Vec<usize> = incoming.iter().map(|&s| s as usize).collect();
        let flat: Vec<T> = send.into_iter().flatten().collect();
        let (sc, sd) = counts_and_displacements(&sent);
        let (rc, rd) = counts_and_displacements(&received);
        let mut buf = vec![T::default(); received.iter().sum()];
        {
            let partition = mpi::datatype::Partition::new(&flat[..], sc, &sd[..]);
            let mut into = PartitionMut::new(&mut buf[..], rc, &rd[..]);
            comm.all_to_all_varcount_into(&partition, &mut into);
        }
        let mut out = Vec::with_capacity(received.len());
        let mut rest = &buf[..];
        for &len in &received {
            let (head, tail) = rest.split_at(len);
            out.push(head.to_vec());
            rest = tail;
        }
        out
    }

    impl super::Collective for SimpleCommunicator {}

    impl super::private::Ops for SimpleCommunicator {
        fn rank(&self) -> usize {
            Communicator::rank(self) as usize
        }
        fn size(&self) -> usize {
            Communicator::size(self) as usize
        }
        fn gather(&self, local: &[f64], counts: &[usize]) -> Vec<f64> {
            let mut out = vec![0.0; counts.iter().sum()];
            let (c, d) = counts_and_displacements(counts);
            let mut into = PartitionMut::new(&mut out[..], c, &d[..]);
            self.all_gather_varcount_into(local, &mut into);
            out
        }
        fn chain(&self, carry: &mut [f64], f: &mut dyn FnMut(&mut [f64])) {
            let (rank, size) = (Communicator::rank(self), Communicator::size(self));
            if rank > 0 {
                self.process_at_rank(rank - 1).receive_into(carry);
            }
            f(carry);
            if rank + 1 < size {
                self.process_at_rank(rank + 1).send(&carry[..]);
            }
            self.process_at_rank(size - 1).broadcast_into(carry);
        }
        fn sum(&self, x: u64) -> u64 {
            let mut total = 0u64;
            self.all_reduce_into(&x, &mut total, SystemOperation::sum());
            total
        }
        fn exchange_indices(&self, send: Vec<Vec<u64>>) -> Vec<Vec<u64>> {
            exchange(self, send)
        }
        fn exchange_values(&self, send: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
            exchange(self, send)
        }
    }
}

/// The blocks one rank owns: a contiguous range of columns (beliefs) for
/// the B̃ step and of rows (states) for the U step, both whole blocks of
/// the single-process sweep.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Layout {
    pub cols: Range<usize>,
    pub rows: Range<usize>,
}

/// Rank `rank` of `size`'s share of `items` cut into blocks of `block`:
/// blocks ⌊nb·r/K⌋ .. ⌊nb·(r+1)/K⌋.
fn share(items: usize, block: usize, rank: usize, size: usize) -> Range<usize> {
    let blocks = items.div_ceil(block);
    let at = |r: usize| (blocks * r / size * block).min(items);
    at(rank)..at(rank + 1)
}

impl Layout {
    /// Rank `rank` of `size` for a d × n problem.
    pub fn of(d: usize, n: usize, rank: usize, size: usize) -> Self {
        Self {
            cols: share(n, COL_BLOCK, rank, size),
            rows: share(d, ROW_BLOCK, rank, size),
        }
    }

    /// Every rank's layout, in rank order.
    pub fn all(d: usize, n: usize, size: usize) -> Vec<Self> {
        (0..size).map(|r| Self::of(d, n, r, size)).collect()
    }
}

/// Refuses a fit whose largest exchanged message would not fit an MPI count.
pub(crate) fn check_message_sizes(d: usize, n: usize, l: usize) -> Result<(), EpcaError> {
    let largest = (d.max(n) as u128) * (l as u128 + 1);
    if largest > i32::MAX as u128 {
        return Err(EpcaError::InvalidParameter {
            name: "ranks",
            reason: format!(
                "a distributed fit exchanges up to {largest} numbers in one message, above the \
                 {} an MPI count holds",
                i32::MAX
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::sync::{Barrier, Condvar, Mutex};

    use super::*;
    use crate::{Epca, Shard};

    #[test]
    fn shares_cover_the_blocks_once_in_order() {
        for (d, n) in [(1, 1), (130, 33), (2500, 45), (10_000, 700)] {
            for size in 1..=6 {
                let all = Layout::all(d, n, size);
                assert_eq!(all[0].cols.start, 0);
                assert_eq!(all[size - 1].cols.end, n);
                assert_eq!(all[size - 1].rows.end, d);
                for w in all.windows(2) {
                    assert_eq!(w[0].cols.end, w[1].cols.start);
                    assert_eq!(w[0].rows.end, w[1].rows.start);
                }
                for l in &all {
                    assert!(l.cols.start % COL_BLOCK == 0 || l.cols.start == n);
                    assert!(l.rows.start % ROW_BLOCK == 0 || l.rows.start == d);
                }
            }
        }
    }

    /// What the threads of [`ThreadRanks`] share.
    struct Shared {
        size: usize,
        barrier: Barrier,
        slots: Mutex<Vec<Vec<f64>>>,
        mail: Mutex<Vec<Vec<Vec<u64>>>>,
        mail_values: Mutex<Vec<Vec<Vec<f64>>>>,
        turn: Mutex<usize>,
        turn_changed: Condvar,
    }

    /// Ranks as threads of one test, so the multi-rank paths run without
    /// MPI (tests/mpi.rs runs them under mpirun).
    struct ThreadRanks<'a> {
        rank: usize,
        shared: &'a Shared,
    }

    impl ThreadRanks<'_> {
        /// Every rank's `mine`, in rank order.
        fn all<T: Clone>(&self, slots: &Mutex<Vec<T>>, mine: T) -> Vec<T> {
            slots.lock().unwrap()[self.rank] = mine;
            self.shared.barrier.wait();
            let out = slots.lock().unwrap().clone();
            self.shared.barrier.wait();
            out
        }
    }

    impl Collective for ThreadRanks<'_> {}

    impl private::Ops for ThreadRanks<'_> {
        fn rank(&self) -> usize {
            self.rank
        }
        fn size(&self) -> usize {
            self.shared.size
        }
        fn gather(&self, local: &[f64], _counts: &[usize]) -> Vec<f64> {
            self.all(&self.shared.slots, local.to_vec()).concat()
        }
        fn chain(&self, carry: &mut [f64], f: &mut dyn FnMut(&mut [f64])) {
            let sh = self.shared;
            let mut turn = sh.turn.lock().unwrap();
            while *turn != self.rank {
                turn = sh.turn_changed.wait(turn).unwrap();
            }
            if self.rank > 0 {
                carry.copy_from_slice(&sh.slots.lock().unwrap()[0]);
            }
            f(carry);
            sh.slots.lock().unwrap()[0] = carry.to_vec();
            *turn = (self.rank + 1) % sh.size;
            sh.turn_changed.notify_all();
            drop(turn);
            sh.barrier.wait();
            carry.copy_from_slice(&sh.slots.lock().unwrap()[0]);
            sh.barrier.wait();
        }
        fn sum(&self, x: u64) -> u64 {
            self.gather(&[x as f64], &[])
                .iter()
                .map(|&v| v as u64)
                .sum()
        }
        fn exchange_indices(&self, send: Vec<Vec<u64>>) -> Vec<Vec<u64>> {
            let all = self.all(&self.shared.mail, send);
            all.into_iter()
                .map(|mut s| s.swap_remove(self.rank))
                .collect()
        }
        fn exchange_values(&self, send: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
            let all = self.all(&self.shared.mail_values, send);
            all.into_iter()
                .map(|mut s| s.swap_remove(self.rank))
                .collect()
        }
    }

    #[test]
    fn two_three_and_four_ranks_give_the_one_process_fit_bit_for_bit() {
        // 8 row blocks, 3 column blocks: with 4 ranks one owns no columns.
        let data = crate::grid_blobs(32, 32, 70, 6).unwrap();
        for normalized in [false, true] {
            let params = Epca::params(3)
                .normalized(normalized)
                .max_iterations(5)
                .seed(3)
                .max_stored_means(0)
                .check()
                .unwrap();
            let one = params.fit_sparse(&data, |_| {}).unwrap();
            for size in 2..=4 {
                let shared = Shared {
                    size,
                    barrier: Barrier::new(size),
                    slots: Mutex::new(vec![Vec::new(); size]),
                    mail: Mutex::new(vec![Vec::new(); size]),
                    mail_values: Mutex::new(vec![Vec::new(); size]),
                    turn: Mutex::new(0),
                    turn_changed: Condvar::new(),
                };
                let models: Vec<_> = std::thread::scope(|scope| {
                    let handles: Vec<_> = (0..size)
                        .map(|rank| {
                            let (shared, data, params) = (&shared, &data, &params);
                            scope.spawn(move || {
                                let shard = Shard::from_sparse(data, rank, size).unwrap();
                                let comm = ThreadRanks { rank, shared };
                                params.fit_distributed(&shard, &comm, |_| {}).unwrap()
                            })
                        })
                        .collect();
                    handles.into_iter().map(|h| h.join().unwrap()).collect()
                });
                for m in &models {
                    assert!(
                        m.basis() == one.basis(),
                        "{size} ranks, normalised {normalized}"
                    );
                    assert!(m.coordinates() == one.coordinates());
                    assert!(m.offsets() == one.offsets());
                    assert_eq!(m.info(), one.info());
                }
            }
        }
    }
}
