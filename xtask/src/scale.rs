//! `cargo xtask scale --states N --beliefs B --bases L --sweeps K [--json]`:
//! E-PCA (exponential link, eq. 6-8) on B sparse blob beliefs over a square
//! grid of N cells (`epca::grid_blobs`, the generator of the fit bench),
//! fitted through `fit_sparse`, so no dense |S| × B matrix exists when the
//! means matrix exceeds `epca::DEFAULT_MAX_STORED_MEANS`; prints the fit's
//! seconds, the process's peak resident memory, the sweeps and the final
//! mean KL(b ‖ r) (eq. 3).
//!
//! With `--blocks 1,2,4 --out DIR` the same beliefs are also summed over
//! k × k blocks of cells for each k (one map at several resolutions, as in
//! section 8) and fitted at each: Figure 23's curve, fit time vs number of
//! states, as `DIR/fit-time-scale.csv` and `DIR/fig23-scale.{png,svg}`
//! ([`fit_time_curve`] does the work for any beliefs on a grid).
//!
//! With `--ranks K` (the `mpi` feature, under `mpirun -np K`) the fit runs
//! across K processes (`epca`'s `fit_distributed`, docs/distributed.md) and
//! rank 0 prints the same report, whose `mean_kl` equals the one-process
//! run's bit for bit.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use epca::{
    Compressor, Epca, EpcaModel, EpcaValidParams, Exponential, FittedModel, SparseDistributions,
};
use serde::Serialize;

use crate::files::write_csv;
use crate::plot::{Figure, Panel, Series};

/// Options of `scale`.
#[derive(Debug, clap::Args)]
pub struct ScaleArgs {
    /// Number of states N, a square number (a √N × √N grid).
    #[arg(long, default_value_t = 1_000_000)]
    states: usize,
    /// Number of beliefs B.
    #[arg(long, default_value_t = 500)]
    beliefs: usize,
    /// Number of bases L.
    #[arg(long, default_value_t = 6)]
    bases: usize,
    /// Number of sweeps K (the fit runs exactly K).
    #[arg(long, default_value_t = 10)]
    sweeps: usize,
    /// Seed of the beliefs and of the fit's start.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Also fit the beliefs summed over k × k blocks for each k given
    /// (Figure 23's curve); needs --out.
    #[arg(long, value_delimiter = ',')]
    blocks: Vec<usize>,
    /// Folder for the curve's CSV and plot.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Fit across this many MPI ranks (build with `--features mpi` and run
    /// under `mpirun -np K`; K must be the number of ranks started).
    #[arg(long, default_value_t = 1)]
    ranks: usize,
}

/// One timed fit.
#[derive(Debug, Clone, Serialize)]
pub struct ScaleRun {
    /// Number of states |S|.
    pub states: usize,
    /// Number of beliefs.
    pub beliefs: usize,
    /// Number of bases.
    pub bases: usize,
    /// Sweeps run.
    pub sweeps: usize,
    /// Processes the fit ran across (1 without `--ranks`).
    pub ranks: usize,
    /// Wall time of the fit (data already in memory), seconds.
    pub seconds: f64,
    /// Peak resident memory of this process so far (VmHWM), bytes.
    pub peak_rss_bytes: Option<u64>,
    /// Mean over the beliefs of KL(b ‖ r), r the normalised reconstruction (eq. 3, 28).
    pub mean_kl: f64,
}

/// Runs `cargo xtask scale`.
pub fn run(args: &ScaleArgs) -> Result<()> {
    let side = args.states.isqrt();
    if side * side != args.states || side == 0 {
        bail!(
            "--states must be a positive square number (a √N × √N grid); {} is not (nearest: {} and {})",
            args.states,
            side * side,
            (side + 1) * (side + 1)
        );
    }
    if !args.blocks.is_empty() && args.out.is_none() {
        bail!("--blocks writes a CSV and a plot: give --out DIR");
    }
    if args.ranks == 0 || (args.ranks > 1 && !args.blocks.is_empty()) {
        bail!("--ranks must be at least 1, and --blocks runs in one process only");
    }
    let t = Instant::now();
    let data = epca::grid_blobs(side, side, args.beliefs, args.seed)?;
    let generated = t.elapsed().as_secs_f64();
    if args.blocks.is_empty() {
        let r = if args.ranks == 1 {
            fit_timed(&data, args.bases, args.sweeps, args.seed)?
        } else {
            match distributed(&data, args)? {
                Some(r) => r,
                // Only rank 0 reports.
                None => return Ok(()),
            }
        };
        if args.json {
            println!("{}", serde_json::to_string(&r)?);
        } else {
            println!(
                "{} states ({side} × {side}), {} beliefs ({} non-zero entries, made in {generated:.1} s), {} bases, {} sweeps, {} rank(s): fit {:.2} s, peak RSS {}, mean KL {:.6}",
                r.states,
                r.beliefs,
                data.nnz(),
                r.bases,
                r.sweeps,
                r.ranks,
                r.seconds,
                r.peak_rss_bytes.map_or("unknown".into(), |b| format!(
                    "{:.2} GiB",
                    b as f64 / (1u64 << 30) as f64
                )),
                r.mean_kl
            );
        }
        return Ok(());
    }
    let rows = fit_time_curve(
        &data,
        side,
        &args.blocks,
        args.bases,
        args.sweeps,
        args.seed,
    )?;
    let out = args.out.as_deref().context("--out checked above")?;
    write_curve(out, &rows)?;
    if args.json {
        println!("{}", serde_json::to_string(&rows)?);
    }
    Ok(())
}

/// The fit of a scale run: exactly `sweeps` sweeps, no polishing.
fn scale_params(bases: usize, sweeps: usize, seed: u64) -> Result<EpcaValidParams<Exponential>> {
    Ok(Epca::params(bases)
        .max_iterations(sweeps)
        .tolerance(0.0)
        .refine_steps(0)
        .seed(seed)
        .check()?)
}

/// The report of a fit that took `seconds` on `ranks` processes.
fn report(
    model: &EpcaModel<Exponential>,
    data: &SparseDistributions,
    seconds: f64,
    ranks: usize,
) -> Result<ScaleRun> {
    Ok(ScaleRun {
        states: data.n_rows(),
        beliefs: data.n_cols(),
        bases: model.n_bases(),
        sweeps: model.info().iterations,
        ranks,
        seconds,
        peak_rss_bytes: peak_rss_bytes(),
        mean_kl: mean_kl(model, data)?,
    })
}

/// Fits E-PCA with `bases` bases for exactly `sweeps` sweeps and measures it.
///
/// # Errors
/// From the fit (e.g. more bases than states).
pub fn fit_timed(
    data: &SparseDistributions,
    bases: usize,
    sweeps: usize,
    seed: u64,
) -> Result<ScaleRun> {
    let params = scale_params(bases, sweeps, seed)?;
    let t = Instant::now();
    let model = params.fit_sparse(data, |_| {})?;
    report(&model, data, t.elapsed().as_secs_f64(), 1)
}

/// The fit across `args.ranks` MPI ranks, each keeping its own columns of
/// `data` (every rank generates the same seeded beliefs); `Some` report on
/// rank 0, `None` on the others. The time runs from a barrier after the
/// data is cut to the end of the fit on rank 0.
#[cfg(feature = "mpi")]
fn distributed(data: &SparseDistributions, args: &ScaleArgs) -> Result<Option<ScaleRun>> {
    use mpi::traits::{Communicator, CommunicatorCollectives};
    let universe = mpi::initialize().context("MPI could not be initialised")?;
    let world = universe.world();
    let (rank, size) = (world.rank() as usize, world.size() as usize);
    if size != args.ranks {
        bail!(
            "--ranks {} but this run has {size} MPI ranks: start it with mpirun -np {}",
            args.ranks,
            args.ranks
        );
    }
    let shard = epca::Shard::from_sparse(data, rank, size)?;
    let params = scale_params(args.bases, args.sweeps, args.seed)?;
    world.barrier();
    let t = Instant::now();
    let model = params.fit_distributed(&shard, &world, |_| {})?;
    let seconds = t.elapsed().as_secs_f64();
    if rank != 0 {
        return Ok(None);
    }
    report(&model, data, seconds, size).map(Some)
}

/// Without the `mpi` feature there is no other rank to fit with.
#[cfg(not(feature = "mpi"))]
fn distributed(_data: &SparseDistributions, args: &ScaleArgs) -> Result<Option<ScaleRun>> {
    bail!(
        "--ranks {} needs the mpi feature: cargo build --release -p xtask --features mpi, then \
         mpirun -np {} target/release/xtask scale --ranks {} (docs/distributed.md)",
        args.ranks,
        args.ranks,
        args.ranks
    )
}

/// Figure 23's curve: `data` (beliefs on a `width`-wide grid) summed over
/// k × k blocks of cells for each k in `blocks` (cells beyond a whole block
/// at the right or bottom edge are dropped, each belief renormalised),
/// then fitted and timed by [`fit_timed`].
///
/// # Errors
/// A block size of 0 or larger than the grid, or a fit error.
pub fn fit_time_curve(
    data: &SparseDistributions,
    width: usize,
    blocks: &[usize],
    bases: usize,
    sweeps: usize,
    seed: u64,
) -> Result<Vec<ScaleRun>> {
    blocks
        .iter()
        .map(|&k| {
            let coarse = coarsen(data, width, k)?;
            fit_timed(&coarse, bases, sweeps, seed)
        })
        .collect()
}

/// Sums each belief over k × k blocks of a `width`-wide grid.
fn coarsen(data: &SparseDistributions, width: usize, k: usize) -> Result<SparseDistributions> {
    let height = data.n_rows() / width.max(1);
    if k == 0 || k > width || k > height {
        bail!("block size {k} must be between 1 and the grid's sides ({width} × {height})");
    }
    let (w, h) = (width / k, height / k);
    let columns = (0..data.n_cols()).map(|j| {
        let (rows, values) = data.column(j);
        let mut cells: BTreeMap<usize, f64> = BTreeMap::new();
        for (&i, &v) in rows.iter().zip(values) {
            let (x, y) = (i % width / k, i / width / k);
            if x < w && y < h {
                *cells.entry(y * w + x).or_insert(0.0) += v;
            }
        }
        let total: f64 = cells.values().sum();
        cells
            .into_iter()
            .map(move |(i, v)| (i, v / total))
            .collect::<Vec<_>>()
    });
    SparseDistributions::from_columns(w * h, columns)
        .with_context(|| format!("beliefs summed over {k} × {k} blocks"))
}

/// Mean over the columns of KL(p ‖ r), p = b / Σb and r the model's
/// normalised reconstruction, in log space (eq. 3 with eq. 28); only the
/// non-zero entries of p contribute.
fn mean_kl(model: &EpcaModel<Exponential>, data: &SparseDistributions) -> Result<f64> {
    let coords = model.coordinates();
    let bases = coords.len() / data.n_cols();
    let mut total = 0.0;
    for j in 0..data.n_cols() {
        let (rows, values) = data.column(j);
        let mass: f64 = values.iter().sum();
        let log_x = model.log_reconstruction(&coords[j * bases..(j + 1) * bases], mass)?;
        let top = log_x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let lse = top + log_x.iter().map(|v| (v - top).exp()).sum::<f64>().ln();
        total += rows
            .iter()
            .zip(values)
            .map(|(&i, &v)| {
                let p = v / mass;
                p * (p.ln() - (log_x[i] - lse))
            })
            .sum::<f64>()
            .max(0.0);
    }
    Ok(total / data.n_cols() as f64)
}

/// The process's peak resident set (VmHWM in /proc/self/status), when known.
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Writes the curve as `fit-time-scale.csv` and `fig23-scale.{png,svg}` in `out`.
///
/// # Errors
/// Creating the folder or writing the files.
pub fn write_curve(out: &Path, rows: &[ScaleRun]) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    write_csv(
        &out.join("fit-time-scale.csv"),
        "states,beliefs,bases,sweeps,seconds,peak_rss_bytes,mean_kl",
        rows.iter().map(|r| {
            format!(
                "{},{},{},{},{},{},{}",
                r.states,
                r.beliefs,
                r.bases,
                r.sweeps,
                r.seconds,
                r.peak_rss_bytes.map_or(String::new(), |b| b.to_string()),
                r.mean_kl
            )
        }),
    )?;
    let (beliefs, bases, sweeps) = rows
        .first()
        .map_or((0, 0, 0), |r| (r.beliefs, r.bases, r.sweeps));
    Figure::new(
        format!(
            "Figure 23: E-PCA fit time vs number of states ({beliefs} beliefs, {sweeps} sweeps)"
        ),
        1,
    )
    .panel(
        Panel::new("fit time", "log10(number of states)", "seconds")
            .series(Series::line_with_points(
                format!("E-PCA, {bases} bases"),
                rows.iter().map(|r| (r.states as f64).log10()).collect(),
                rows.iter().map(|r| r.seconds.max(1e-6)).collect(),
            ))
            .log_y(),
    )
    .save(&out.join("fig23-scale"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coarsening_sums_blocks_and_keeps_distributions() {
        let data = epca::grid_blobs(12, 12, 5, 3).unwrap();
        let c = coarsen(&data, 12, 4).unwrap();
        assert_eq!((c.n_rows(), c.n_cols()), (9, 5));
        for j in 0..5 {
            assert!((c.column(j).1.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        assert_eq!(coarsen(&data, 12, 1).unwrap().to_dense().len(), 144 * 5);
        assert!(coarsen(&data, 12, 0).is_err());
        assert!(coarsen(&data, 12, 13).is_err());
    }

    #[test]
    fn a_small_run_reports_every_key() {
        let data = epca::grid_blobs(30, 30, 20, 2).unwrap();
        let r = fit_timed(&data, 2, 3, 1).unwrap();
        assert_eq!((r.states, r.beliefs, r.bases, r.sweeps), (900, 20, 2, 3));
        assert!(r.seconds >= 0.0 && r.mean_kl.is_finite() && r.mean_kl >= 0.0);
        let json = serde_json::to_value(&r).unwrap();
        for key in ["seconds", "peak_rss_bytes", "sweeps", "mean_kl"] {
            assert!(json.get(key).is_some(), "{key}");
        }
    }
}
