//! The distributed build (Table 2 steps 2-3) and evaluation against one
//! process, bit for bit. Run it under MPI (`.ci/run` does, with 2 and 4
//! ranks):
//!
//! ```sh
//! cargo test --release -p belief-mdp --features mpi --test mpi --no-run   # prints the binary
//! mpirun --oversubscribe --allow-run-as-root -np 4 target/release/deps/mpi-<hash>
//! ```
//!
//! Started without `mpirun` it is one rank (an MPI singleton). Every rank
//! computes each case alone too and compares; rank 0 prints one line per
//! case and `N passed, M failed` over all ranks.

mod common;

use mpi::traits::{Communicator, CommunicatorCollectives};

fn main() {
    let universe = mpi::initialize().expect("MPI initialises once");
    let world = universe.world();
    let (rank, ranks) = (world.rank() as usize, world.size() as usize);
    let cases = common::split::cases(&world);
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
    if rank == 0 {
        let total = (cases.len() * ranks) as u64;
        println!(
            "belief-mdp mpi ({ranks} ranks): {} passed, {failed} failed",
            total - failed
        );
    }
    drop(universe);
    if failed > 0 {
        std::process::exit(1);
    }
}
