//! The distributed fit against the single-process fit, bit for bit. Run it
//! under MPI (`.ci/run` does, with 2 and 4 ranks):
//!
//! ```sh
//! cargo test --release -p epca --features mpi --test mpi --no-run   # prints the binary
//! mpirun --oversubscribe --allow-run-as-root -np 4 target/release/deps/mpi-<hash>
//! ```
//!
//! Started without `mpirun` it is one rank (an MPI singleton). Every rank
//! fits the whole data alone too (the reference) and compares; rank 0
//! prints one line per case and `N passed, M failed` over all ranks.

use epca::{Epca, EpcaModel, Family, Gaussian, Shard, SparseDistributions, grid_blobs};
use mpi::topology::SimpleCommunicator;
use mpi::traits::{Communicator, CommunicatorCollectives, Root};

/// Every number of the two models and their fit infos has the same bits.
fn same_bits<F: Family>(a: &EpcaModel<F>, b: &EpcaModel<F>) -> Result<(), String> {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (ia, ib) = (a.info(), b.info());
    let checks = [
        ("basis", bits(a.basis()) == bits(b.basis())),
        (
            "coordinates",
            bits(a.coordinates()) == bits(b.coordinates()),
        ),
        ("offsets", bits(a.offsets()) == bits(b.offsets())),
        (
            "objective history",
            bits(&ia.objective_history) == bits(&ib.objective_history),
        ),
        (
            "objective",
            ia.objective.to_bits() == ib.objective.to_bits(),
        ),
        (
            "divergence",
            ia.divergence.to_bits() == ib.divergence.to_bits(),
        ),
        (
            "restart objectives",
            bits(&ia.restart_objectives) == bits(&ib.restart_objectives),
        ),
        (
            "iterations, stop, best restart",
            (ia.iterations, ia.stop, ia.best_restart) == (ib.iterations, ib.stop, ib.best_restart),
        ),
    ];
    match checks.iter().find(|c| !c.1) {
        Some((what, _)) => Err(format!("{what} differ")),
        None => Ok(()),
    }
}

/// One case: `params` fitted to `data` in one process (the reference, with
/// streamed means, or stored when `stored`) and across the ranks.
fn case<F: Family>(
    world: &SimpleCommunicator,
    params: epca::EpcaParams<F>,
    data: &SparseDistributions,
    shard: &Shard,
    stored: bool,
) -> Result<(), String> {
    let mut expected = 0;
    let reference = if stored {
        let dense = data.to_dense();
        let dist = epca::Distributions::new(&dense, data.n_rows()).map_err(|e| e.to_string())?;
        params
            .clone()
            .check()
            .and_then(|p| p.fit_with_observer(dist, |_| expected += 1))
    } else {
        params
            .clone()
            .max_stored_means(0)
            .check()
            .and_then(|p| p.fit_sparse(data, |_| expected += 1))
    }
    .map_err(|e| e.to_string())?;
    let mut reports = 0;
    let distributed = params
        .check()
        .and_then(|p| p.fit_distributed(shard, world, |_| reports += 1))
        .map_err(|e| e.to_string())?;
    if reports != expected {
        return Err(format!(
            "{reports} observer reports, {expected} in one process"
        ));
    }
    same_bits(&reference, &distributed)
}

fn main() {
    let universe = mpi::initialize().expect("MPI initialises once");
    let world = universe.world();
    let (rank, ranks) = (world.rank() as usize, world.size() as usize);
    // 1,250 states (10 row blocks of the U step) and 150 beliefs (5 column
    // blocks of the B̃ step), so every rank of 4 owns blocks of both.
    let data = grid_blobs(50, 25, 150, 3).expect("a non-empty grid");
    let shard = Shard::from_sparse(&data, rank, ranks).expect("rank < ranks");
    // The same data through the sharded files, written by rank 0.
    let mut pid = std::process::id();
    world.process_at_rank(0).broadcast_into(&mut pid);
    let dir = std::env::temp_dir().join(format!("epca-mpi-test-{pid}"));
    if rank == 0 {
        Shard::write_dir(&data, &dir, 40).expect("the temporary directory is writable");
    }
    world.barrier();
    let from_files = Shard::read(&dir, rank, ranks);
    let base = || Epca::params(4).max_iterations(15).seed(7);
    let cases: Vec<(&str, Result<(), String>)> = vec![
        (
            "exponential link, streamed reference",
            case(&world, base(), &data, &shard, false),
        ),
        (
            "exponential link, stored-means reference",
            case(&world, base(), &data, &shard, true),
        ),
        (
            "normalised link (footnote 5)",
            case(&world, base().normalized(true), &data, &shard, false),
        ),
        (
            "two restarts, tolerance stop",
            case(
                &world,
                base().restarts(2).max_iterations(60).tolerance(1e-4),
                &data,
                &shard,
                false,
            ),
        ),
        (
            "Gaussian family",
            case(
                &world,
                Epca::with_family::<Gaussian>(3).max_iterations(10).seed(2),
                &data,
                &shard,
                false,
            ),
        ),
        (
            "shard read from the sharded directory",
            from_files
                .map_err(|e| e.to_string())
                .and_then(|s| case(&world, base(), &data, &s, false)),
        ),
        (
            "a shard of another rank is refused",
            Shard::from_sparse(&data, (rank + 1) % (ranks + 1), ranks + 1)
                .map_err(|e| e.to_string())
                .and_then(
                    |s| match base().check().unwrap().fit_distributed(&s, &world, |_| {}) {
                        Err(epca::EpcaError::InvalidParameter { name: "shard", .. }) => Ok(()),
                        other => Err(format!("expected a refusal, got {:?}", other.map(|_| ()))),
                    },
                ),
        ),
    ];
    let mut failed_here = 0u64;
    for (name, result) in &cases {
        if let Err(why) = result {
            failed_here += 1;
            eprintln!("rank {rank}: FAILED {name}: {why}");
        } else if rank == 0 {
            println!("ok: {name} ({ranks} ranks)");
        }
    }
    let mut failed = 0u64;
    world.all_reduce_into(
        &failed_here,
        &mut failed,
        mpi::collective::SystemOperation::sum(),
    );
    world.barrier();
    if rank == 0 {
        std::fs::remove_dir_all(&dir).ok();
        let total = (cases.len() * ranks) as u64;
        println!(
            "mpi ({ranks} ranks): {} passed, {failed} failed",
            total - failed
        );
    }
    drop(universe);
    if failed > 0 {
        std::process::exit(1);
    }
}
