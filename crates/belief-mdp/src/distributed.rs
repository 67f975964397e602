//! Table 2 steps 2-3 and the evaluation across the processes of an MPI job
//! (issue 17, docs/distributed.md).
//!
//! Every row (b̃*_i, a) of the tabular MDP (eq. 31-32 and 36) depends on its
//! support point only, and every trial of [`crate::evaluate`] on its own
//! random stream ([`crate::trial_rng`]) only. So rank r of K computes the
//! support points, or trials, ⌊n·r/K⌋ .. ⌊n·(r+1)/K⌋ ([`share`]) on its
//! rayon pool, and the parts are all-gathered in rank order, which is
//! index order: every rank ends with the one-process tabular MDP and
//! evaluation, bit for bit, whatever K (and the number of threads).
//!
//! The ranks talk through [`Ranks`]: [`epca::SingleProcess`] is one
//! process; with the `mpi` feature an MPI communicator
//! (`mpi::topology::SimpleCommunicator`, the world of `mpi::initialize`)
//! is one too. Every rank must call the functions of this module in the
//! same order with the same arguments.

use std::ops::Range;

use belief_filter::{Controller, GenerativeModel};
use epca::Compressor;
use fvi::{Averager, BuildParams, ContinuousMdp, TabularMdp, TabularPart, build_tabular_part};
use rayon::prelude::*;

use crate::evaluate::{Evaluation, Trial, run_trial};
use crate::params::{Checked, EvaluationParams, PlanParams};
use crate::plan::{Plan, SupportAverager, TabularBuilder, solve_with};
use crate::{BeliefMdp, BeliefMdpError};

/// The processes sharing a build or an evaluation, and the one collective
/// operation they need.
pub trait Ranks {
    /// This process's rank, from 0.
    fn rank(&self) -> usize;
    /// The number of ranks.
    fn size(&self) -> usize;
    /// Every rank's `local`, in rank order (an all-gather of messages of
    /// any lengths); every rank gets the same result.
    ///
    /// # Errors
    /// A message too large for the transport
    /// ([`BeliefMdpError::MessageTooLarge`]), on every rank alike.
    fn all_gather_u64(&self, local: &[u64]) -> Result<Vec<Vec<u64>>, BeliefMdpError>;
    /// [`Ranks::all_gather_u64`] for numbers.
    ///
    /// # Errors
    /// As [`Ranks::all_gather_u64`].
    fn all_gather_f64(&self, local: &[f64]) -> Result<Vec<Vec<f64>>, BeliefMdpError>;
}

impl Ranks for epca::SingleProcess {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_gather_u64(&self, local: &[u64]) -> Result<Vec<Vec<u64>>, BeliefMdpError> {
        Ok(vec![local.to_vec()])
    }
    fn all_gather_f64(&self, local: &[f64]) -> Result<Vec<Vec<f64>>, BeliefMdpError> {
        Ok(vec![local.to_vec()])
    }
}

/// Rank `rank` of `size`'s items of `0..n`: ⌊n·r/K⌋ .. ⌊n·(r+1)/K⌋
/// (contiguous, in rank order, covering `0..n` once; empty for some ranks
/// when K > n).
pub fn share(n: usize, rank: usize, size: usize) -> Range<usize> {
    let at = |r: usize| (n as u128 * r as u128 / size.max(1) as u128) as usize;
    at(rank)..at(rank + 1)
}

/// Makes every rank return the same outcome: when some rank failed, the
/// lowest such rank (the one holding the lowest failing point or trial)
/// returns its own error and every other rank
/// [`BeliefMdpError::OnAnotherRank`] with its text.
fn agree<T, R: Ranks + ?Sized>(
    ranks: &R,
    local: Result<T, BeliefMdpError>,
) -> Result<T, BeliefMdpError> {
    let message: Vec<u64> = match &local {
        Ok(_) => Vec::new(),
        // 1 first, so an empty message still says "failed".
        Err(e) => std::iter::once(1)
            .chain(e.to_string().bytes().map(u64::from))
            .collect(),
    };
    let all = ranks.all_gather_u64(&message)?;
    match all.iter().position(|m| !m.is_empty()) {
        None => local,
        Some(first) if first == ranks.rank() => local,
        Some(first) => Err(BeliefMdpError::OnAnotherRank {
            rank: first,
            message: String::from_utf8_lossy(
                &all[first][1..].iter().map(|&b| b as u8).collect::<Vec<_>>(),
            )
            .into_owned(),
        }),
    }
}

/// [`fvi::build_tabular`] across `ranks`: each rank builds the rows of its
/// [`share`] of the support points (Table 2 steps 2-3, eq. 31-32 and 36),
/// then the parts are all-gathered and joined in point order
/// ([`TabularMdp::from_parts`]). Every rank returns the tabular MDP of
/// the one-process build, bit for bit.
///
/// Exchanged: per support point and action one reward, one terminal
/// probability and one row length, and 12 bytes per stored entry.
///
/// # Errors
/// As [`fvi::build_tabular`] (on the rank holding the lowest failing
/// point; [`BeliefMdpError::OnAnotherRank`] on the others), or a part too
/// large for one message.
pub fn build_tabular_distributed<M, A, R>(
    mdp: &M,
    averager: &A,
    params: &BuildParams,
    ranks: &R,
) -> Result<TabularMdp, BeliefMdpError>
where
    M: ContinuousMdp + ?Sized,
    A: Averager + ?Sized,
    R: Ranks + ?Sized,
{
    let (rank, size) = (ranks.rank(), ranks.size());
    let n_points = averager.n_points();
    let n_actions = mdp.n_actions();
    let mine = share(n_points, rank, size);
    let part = build_tabular_part(mdp, averager, params, mine, &|_| {}).map_err(Into::into);
    let part = agree(ranks, part)?;
    let words: Vec<u64> = part
        .row_lengths
        .iter()
        .map(|&len| len as u64)
        .chain(part.columns.iter().map(|&j| u64::from(j)))
        .collect();
    let numbers: Vec<f64> = [&part.rewards, &part.terminal, &part.probabilities]
        .into_iter()
        .flatten()
        .copied()
        .collect();
    let words = ranks.all_gather_u64(&words)?;
    let numbers = ranks.all_gather_f64(&numbers)?;
    let parts = words
        .into_iter()
        .zip(numbers)
        .enumerate()
        .map(|(r, (w, x))| unpack_part(share(n_points, r, size), n_actions, &w, &x))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(TabularMdp::from_parts(n_points, n_actions, parts)?)
}

/// Rank r's part from its two messages (row lengths then columns; rewards,
/// terminal probabilities, then probabilities).
fn unpack_part(
    points: Range<usize>,
    n_actions: usize,
    words: &[u64],
    numbers: &[f64],
) -> Result<TabularPart, BeliefMdpError> {
    let rows = points.len() * n_actions;
    let mismatch = |what, expected, found| BeliefMdpError::SizeMismatch {
        what,
        expected,
        found,
    };
    if words.len() < rows || numbers.len() < 2 * rows {
        return Err(mismatch(
            "numbers received for a part vs its rows",
            2 * rows,
            numbers.len().min(words.len() * 2),
        ));
    }
    let (lengths, columns) = words.split_at(rows);
    let (rewards, rest) = numbers.split_at(rows);
    let (terminal, probabilities) = rest.split_at(rows);
    let columns = columns
        .iter()
        .map(|&j| u32::try_from(j))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|_| mismatch("a received column vs u32", u32::MAX as usize, usize::MAX))?;
    Ok(TabularPart {
        points,
        rewards: rewards.to_vec(),
        terminal: terminal.to_vec(),
        row_lengths: lengths.iter().map(|&l| l as usize).collect(),
        columns,
        probabilities: probabilities.to_vec(),
    })
}

/// The tabular MDP built across ranks, for [`solve_with`].
struct AcrossRanks<'r, R: ?Sized>(&'r R);

impl<R: Ranks + ?Sized> TabularBuilder for AcrossRanks<'_, R> {
    fn build<M, A>(&self, mdp: &M, averager: &A) -> Result<TabularMdp, BeliefMdpError>
    where
        M: ContinuousMdp + ?Sized,
        A: Averager + ?Sized,
    {
        build_tabular_distributed(mdp, averager, &BuildParams::default(), self.0)
    }
}

/// [`crate::solve`] with the tabular MDP built across `ranks`
/// ([`build_tabular_distributed`]); value iteration (eq. 30) then runs on
/// every rank, so every rank returns the one-process plan, bit for bit
/// (`build_seconds` and `solve_seconds` are this rank's clock).
///
/// # Errors
/// As [`crate::solve`] and [`build_tabular_distributed`].
pub fn solve_distributed<M, C, R>(
    mdp: &BeliefMdp<'_, M, C>,
    averager: SupportAverager,
    params: &Checked<PlanParams>,
    ranks: &R,
) -> Result<Plan, BeliefMdpError>
where
    M: GenerativeModel<Visible = ()>,
    C: Compressor,
    R: Ranks + ?Sized,
{
    solve_with(mdp, averager, params, &|| {}, &AcrossRanks(ranks))
}

/// [`crate::evaluate`] across `ranks`: each rank runs its [`share`] of the
/// trials (each on its own stream, [`crate::trial_rng`]) in parallel, the
/// trials are all-gathered in trial order and summarised on every rank:
/// the one-process evaluation, bit for bit.
///
/// Exchanged: per trial its return, its step count and whether it ended.
///
/// # Errors
/// As [`crate::evaluate`] (the first failing trial in trial order, on its
/// rank; [`BeliefMdpError::OnAnotherRank`] on the others).
pub fn evaluate_distributed<M, K, F, R>(
    model: &M,
    factory: F,
    params: &Checked<EvaluationParams>,
    ranks: &R,
) -> Result<Evaluation, BeliefMdpError>
where
    M: GenerativeModel,
    K: Controller<M::Visible>,
    F: Fn() -> K + Sync,
    R: Ranks + ?Sized,
{
    let size = ranks.size();
    let outcomes: Vec<Result<Trial, BeliefMdpError>> = share(params.trials, ranks.rank(), size)
        .into_par_iter()
        .map(|i| {
            let mut controller = factory();
            run_trial(model, &mut controller, params, i)
        })
        .collect();
    let mine = agree(ranks, outcomes.into_iter().collect::<Result<Vec<_>, _>>())?;
    let rewards: Vec<f64> = mine.iter().map(|t| t.reward).collect();
    let counts: Vec<u64> = mine
        .iter()
        .flat_map(|t| [t.steps as u64, u64::from(t.ended)])
        .collect();
    let rewards = ranks.all_gather_f64(&rewards)?;
    let counts = ranks.all_gather_u64(&counts)?;
    let mut trials = Vec::with_capacity(params.trials);
    for (r, (x, c)) in rewards.iter().zip(&counts).enumerate() {
        let expected = share(params.trials, r, size).len();
        if x.len() != expected || c.len() != 2 * expected {
            return Err(BeliefMdpError::SizeMismatch {
                what: "trials received from a rank vs its share",
                expected,
                found: x.len(),
            });
        }
        trials.extend(x.iter().zip(c.chunks_exact(2)).map(|(&reward, c)| Trial {
            reward,
            steps: c[0] as usize,
            ended: c[1] != 0,
        }));
    }
    Ok(Evaluation::from_trials(trials))
}

#[cfg(feature = "mpi")]
mod over_mpi {
    use mpi::datatype::PartitionMut;
    use mpi::topology::SimpleCommunicator;
    use mpi::traits::{Communicator, CommunicatorCollectives, Equivalence};

    use super::Ranks;
    use crate::BeliefMdpError;

    /// Every rank's `local` in rank order: the lengths first (an
    /// all-gather), then the messages (an all-gather of varying counts).
    fn gather<T: Equivalence + Default + Clone>(
        comm: &SimpleCommunicator,
        local: &[T],
    ) -> Result<Vec<Vec<T>>, BeliefMdpError> {
        let size = Communicator::size(comm) as usize;
        let mut lengths = vec![0u64; size];
        comm.all_gather_into(&(local.len() as u64), &mut lengths[..]);
        let limit = mpi::Count::MAX as u64;
        // Every rank sees the same lengths, so every rank refuses alike.
        let total: u64 = lengths.iter().sum();
        if total > limit {
            return Err(BeliefMdpError::MessageTooLarge {
                numbers: total,
                limit,
            });
        }
        let counts: Vec<mpi::Count> = lengths.iter().map(|&l| l as mpi::Count).collect();
        let displs: Vec<mpi::Count> = counts
            .iter()
            .scan(0, |at, &c| {
                let here = *at;
                *at += c;
                Some(here)
            })
            .collect();
        let mut buf = vec![T::default(); total as usize];
        {
            let mut into = PartitionMut::new(&mut buf[..], &counts[..], &displs[..]);
            comm.all_gather_varcount_into(local, &mut into);
        }
        let mut out = Vec::with_capacity(size);
        let mut rest = &buf[..];
        for &len in &lengths {
            let (head, tail) = rest.split_at(len as usize);
            out.push(head.to_vec());
            rest = tail;
        }
        Ok(out)
    }

    impl Ranks for SimpleCommunicator {
        fn rank(&self) -> usize {
            Communicator::rank(self) as usize
        }
        fn size(&self) -> usize {
            Communicator::size(self) as usize
        }
        fn all_gather_u64(&self, local: &[u64]) -> Result<Vec<Vec<u64>>, BeliefMdpError> {
            gather(self, local)
        }
        fn all_gather_f64(&self, local: &[f64]) -> Result<Vec<Vec<f64>>, BeliefMdpError> {
            gather(self, local)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::share;

    #[test]
    fn shares_cover_the_items_once_in_order() {
        for n in [0, 1, 5, 64, 1001] {
            for size in 1..=6 {
                let mut next = 0;
                for r in 0..size {
                    let s = share(n, r, size);
                    assert_eq!(s.start, next, "n {n}, {size} ranks");
                    next = s.end;
                }
                assert_eq!(next, n);
            }
        }
    }
}
