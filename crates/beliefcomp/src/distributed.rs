//! `beliefcomp shard` (a CSV of distributions → the sharded directory of
//! docs/distributed.md) and `beliefcomp compress --distributed` (E-PCA
//! across the ranks of `mpirun`, each reading only its own shard files;
//! the `mpi` feature).

use std::path::PathBuf;

use anyhow::Context;

use crate::compress::CompressArgs;
use crate::table::{read_table, to_matrix};
use epca::{Distributions, Shard, SparseDistributions};

/// Arguments of `beliefcomp shard`.
#[derive(clap::Args, Debug)]
pub struct ShardArgs {
    /// CSV file of distributions, read as `compress` reads it.
    #[arg(long)]
    pub input: PathBuf,
    /// Folder of the sharded data (created): manifest.txt and one file per
    /// block of columns.
    #[arg(long)]
    pub out: PathBuf,
    /// Read one distribution per row instead of per column.
    #[arg(long)]
    pub rows: bool,
    /// Distributions per shard file.
    #[arg(long, default_value_t = 256)]
    pub columns_per_file: usize,
}

/// Runs `beliefcomp shard`.
pub fn shard(args: &ShardArgs) -> anyhow::Result<()> {
    let table = read_table(&args.input)?;
    let (data, dim) = to_matrix(&table, args.rows, &args.input.display().to_string())?;
    let sparse = SparseDistributions::from_dense(Distributions::new(&data, dim)?);
    Shard::write_dir(&sparse, &args.out, args.columns_per_file)
        .with_context(|| format!("writing shards to {}", args.out.display()))?;
    println!(
        "wrote {} distributions over {dim} states ({} non-zero entries) to {} in {} file(s)",
        sparse.n_cols(),
        sparse.nnz(),
        args.out.display(),
        sparse.n_cols().div_ceil(args.columns_per_file)
    );
    Ok(())
}

/// Runs `beliefcomp compress --distributed`: `args.input` is a sharded
/// folder; every rank fits, rank 0 writes bases.csv and coordinates.csv
/// (the same numbers as `compress` without `--distributed` for `--method
/// epca`). The error table needs every belief in one process, so it is
/// not computed here.
#[cfg(feature = "mpi")]
pub fn compress(args: &CompressArgs) -> anyhow::Result<()> {
    use crate::compress::{Method, write_model_csvs};
    use anyhow::bail;
    use epca::Epca;
    use mpi::traits::Communicator;

    let normalized = match args.method {
        Method::Epca => false,
        Method::EpcaNormalized => true,
        Method::Pca => bail!("--distributed fits E-PCA only: --method epca or epca-normalized"),
    };
    if args.max_bases.is_some_and(|m| m != args.bases) {
        bail!("--distributed fits one model: --max-bases must be absent or equal to --bases");
    }
    if !args.input.is_dir() {
        bail!(
            "--distributed reads a folder written by `beliefcomp shard`; {} is not a folder",
            args.input.display()
        );
    }
    let universe = mpi::initialize().context("MPI could not be initialised")?;
    let world = universe.world();
    let (rank, ranks) = (world.rank() as usize, world.size() as usize);
    let shard = Shard::read(&args.input, rank, ranks)
        .with_context(|| format!("rank {rank}: reading its shard of {}", args.input.display()))?;
    let model = Epca::params(args.bases)
        .normalized(normalized)
        .seed(args.seed)
        .check()?
        .fit_distributed(&shard, &world, |_| {})
        .with_context(|| format!("fitting {} bases across {ranks} ranks", args.bases))?;
    if rank != 0 {
        return Ok(());
    }
    let info = model.info();
    println!(
        "{} distributions over {} states, method {:?}, {ranks} ranks: {} sweeps ({:?}), objective {:.6e}, divergence {:.6e}",
        shard.n_cols(),
        shard.n_rows(),
        args.method,
        info.iterations,
        info.stop,
        info.objective,
        info.divergence
    );
    write_model_csvs(
        &args.out,
        model.basis(),
        model.coordinates(),
        shard.n_rows(),
        args.bases,
    )?;
    println!(
        "errors.csv is not written with --distributed: the errors need every belief in one process"
    );
    Ok(())
}

/// Without the `mpi` feature there are no ranks.
#[cfg(not(feature = "mpi"))]
pub fn compress(_args: &CompressArgs) -> anyhow::Result<()> {
    anyhow::bail!(
        "--distributed needs the mpi feature: cargo build --release -p beliefcomp --features mpi, \
         then mpirun -np K target/release/beliefcomp compress --distributed ... (docs/distributed.md)"
    )
}
