//! The fit bench's workloads as one-shot commands, for instruction-count
//! profiles (`valgrind --tool=callgrind`) on a shared machine where wall
//! times say more about the other users than about the code:
//!
//! ```text
//! sweep_profile fit K        # K sweeps at 500 × 20,230, l = 6 (the fit bench)
//! sweep_profile floor        # the floor bench's blocked GEMMs + one exp pass
//! sweep_profile project N [MODEL]  # N cold and N warm projections (the project
//!                            # bench), with this thread's CPU time per projection;
//!                            # MODEL caches the fitted model (read if it exists)
//! ```
//!
//! The per-sweep cost is (fit K₂ − fit K₁) / (K₂ − K₁): the data, the start
//! and the initial evaluation are the same in both.

use std::error::Error;
use std::hint::black_box;

use epca::{Compressor, Distributions, Epca};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

const WIDTH: usize = 238;
const HEIGHT: usize = 85;
const BASES: usize = 6;

fn blobs(n: usize, seed: u64) -> Result<Vec<f64>, Box<dyn Error>> {
    Ok(epca::grid_blobs(WIDTH, HEIGHT, n, seed)?.to_dense())
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let count = |i: usize| -> Result<usize, Box<dyn Error>> {
        Ok(args.get(i).ok_or("missing count")?.parse()?)
    };
    let d = WIDTH * HEIGHT;
    match args.first().map(String::as_str) {
        Some("fit") => {
            let sweeps = count(1)?;
            let data = blobs(500, 1)?;
            let dist = Distributions::new(&data, d)?;
            let model = Epca::params(BASES)
                .max_iterations(sweeps)
                .tolerance(0.0)
                .refine_steps(0)
                .seed(3)
                .check()?
                .fit(dist)?;
            println!("objective {}", model.info().objective);
        }
        Some("floor") => {
            let mut means = blobs(500, 1)?;
            let n = means.len() / d;
            let q = BASES * (BASES + 1) / 2 + BASES + 1;
            let k: Vec<f64> = (0..d * q)
                .map(|i| ((i % 97) as f64 - 48.0) * 1e-2)
                .collect();
            let kb: Vec<f64> = (0..n * q)
                .map(|i| ((i % 89) as f64 - 44.0) * 1e-2)
                .collect();
            floor_gemms(&k, &kb, &means, d, q);
            floor_exp(&mut means, d);
        }
        Some("project") => {
            let times = count(1)?;
            let model = project_model(d, args.get(2))?;
            let fresh = blobs(1, 99)?;
            let warm = model.project(&fresh, None)?;
            let t0 = cpu_ns();
            for _ in 0..times {
                black_box(project_cold(&model, &fresh)?);
            }
            let t1 = cpu_ns();
            for _ in 0..times {
                black_box(model.project(black_box(&fresh), Some(&warm))?);
            }
            let t2 = cpu_ns();
            if let (Some(t0), Some(t1), Some(t2)) = (t0, t1, t2) {
                let per = |a: u64, b: u64| (b - a) as f64 / times as f64 / 1e6;
                println!(
                    "CPU time of this thread per projection: cold {:.4} ms, warm {:.4} ms ({times} each)",
                    per(t0, t1),
                    per(t1, t2)
                );
            }
        }
        _ => return Err("usage: sweep_profile fit K | floor | project N [MODEL]".into()),
    }
    Ok(())
}

/// The project bench's model; with `cache`, read from that file if it
/// exists, else fitted and written there (so a profile of the projections
/// need not run the fit under valgrind).
fn project_model(
    d: usize,
    cache: Option<&String>,
) -> Result<epca::EpcaModel<epca::Exponential>, Box<dyn Error>> {
    if let Some(path) = cache
        && std::path::Path::new(path).exists()
    {
        return Ok(epca::EpcaModel::load_file(path)?);
    }
    let data = blobs(500, 1)?;
    let dist = Distributions::new(&data, d)?;
    let model = Epca::params(BASES).max_iterations(30).seed(3).fit(dist)?;
    if let Some(path) = cache {
        model.save_file(path)?;
    }
    Ok(model)
}

#[inline(never)]
fn project_cold(
    model: &epca::EpcaModel<epca::Exponential>,
    b: &[f64],
) -> Result<Vec<f64>, Box<dyn Error>> {
    Ok(model.project(black_box(b), None)?)
}

/// CPU time this thread has run, in ns (the first field of
/// /proc/thread-self/schedstat): on a shared machine it leaves out the time
/// the thread waited for a core, which wall time does not.
fn cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// The floor bench's blocked GEMMs (32-column and 128-row blocks).
#[inline(never)]
fn floor_gemms(k: &[f64], kb: &[f64], means: &[f64], d: usize, q: usize) {
    let n = means.len() / d;
    let mref = MatRef::from_column_major_slice(means, d, n);
    let kref = MatRef::from_column_major_slice(k, d, q);
    let kbref = MatRef::from_column_major_slice(kb, n, q);
    (0..n.div_ceil(32)).into_par_iter().for_each(|blk| {
        let cols = 32.min(n - blk * 32);
        let mut out = vec![0.0; q * cols];
        let dst = MatMut::from_column_major_slice_mut(&mut out, q, cols);
        matmul(
            dst,
            Accum::Replace,
            kref.transpose(),
            mref.subcols(blk * 32, cols),
            1.0,
            Par::Seq,
        );
        black_box(&out);
    });
    (0..d.div_ceil(128)).into_par_iter().for_each(|blk| {
        let rows = 128.min(d - blk * 128);
        let mut out = vec![0.0; rows * q];
        let dst = MatMut::from_column_major_slice_mut(&mut out, rows, q);
        matmul(
            dst,
            Accum::Replace,
            mref.subrows(blk * 128, rows),
            kbref,
            1.0,
            Par::Seq,
        );
        black_box(&out);
    });
}

/// One exp per entry of the |S| × n matrix.
#[inline(never)]
fn floor_exp(means: &mut [f64], d: usize) {
    means.par_chunks_mut(d).for_each(|col| {
        epca::exp_in_place(col);
    });
}
