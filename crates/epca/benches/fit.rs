//! `fit`: 500 distributions of 20,230 states (sparse blobs on a 238 × 85
//! grid), l = 6, a fixed number of sweeps; batched path for 1, 5 and 50
//! sweeps and both paths for 5 sweeps, so the cost of one sweep can be read
//! off ((5 sweeps − 1 sweep) / 4).
//!
//! `floor`: the least one Newton sweep can cost here — the two GEMMs a
//! sweep needs at their shapes (Kᵀ M, q × |S| by |S| × n, and M K_b,
//! |S| × n by n × q, q = l(l+1)/2 + l + 1 = 28), either on faer's own
//! parallel kernels or blocked as the sweep runs them, plus one vectorised
//! exp per entry of the |S| × n matrix, on the same rayon threads. The
//! smaller of the two is the floor.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use epca::{Distributions, Epca};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

mod grid;

const BASES: usize = 6;

fn bench_fit(c: &mut Criterion) {
    let data = grid::blobs(500, 1);
    let d = grid::WIDTH * grid::HEIGHT;
    let dist = Distributions::new(&data, d).expect("valid blobs");
    let params = |sweeps| {
        Epca::params(BASES)
            .max_iterations(sweeps)
            .tolerance(0.0)
            .refine_steps(0)
            .seed(3)
            .check()
            .expect("valid parameters")
    };
    let mut group = c.benchmark_group("fit");
    group.sample_size(10).warm_up_time(Duration::from_secs(1));
    for sweeps in [1, 5] {
        let p = params(sweeps);
        group.measurement_time(Duration::from_secs(5));
        group.bench_function(format!("batched_{sweeps}_sweeps"), |b| {
            b.iter(|| p.fit(dist).expect("fit"))
        });
    }
    let p50 = params(50);
    group.measurement_time(Duration::from_secs(40));
    group.bench_function("batched_50_sweeps", |b| {
        b.iter(|| p50.fit(dist).expect("fit"))
    });
    let p5 = params(5);
    group.measurement_time(Duration::from_secs(60));
    group.bench_function("straightforward_5_sweeps", |b| {
        b.iter(|| p5.fit_unbatched(dist, |_| {}).expect("fit"))
    });
    group.finish();
}

/// One sweep's GEMMs (on faer's parallel kernels, or as the sweep runs them:
/// sequential GEMMs on 32-column and 128-row blocks spread over rayon)
/// plus one exp per entry of the |S| × n matrix.
fn floor_sweep(k: &[f64], kb: &[f64], means: &mut [f64], d: usize, q: usize, blocked: bool) {
    let n = means.len() / d;
    let mref = MatRef::from_column_major_slice(means, d, n);
    let kref = MatRef::from_column_major_slice(k, d, q);
    let kbref = MatRef::from_column_major_slice(kb, n, q);
    if blocked {
        (0..n.div_ceil(32)).into_par_iter().for_each(|blk| {
            let cols = 32.min(n - blk * 32);
            let mut out = vec![0.0; q * cols];
            let dst = MatMut::from_column_major_slice_mut(&mut out, q, cols);
            let m = mref.subcols(blk * 32, cols);
            matmul(dst, Accum::Replace, kref.transpose(), m, 1.0, Par::Seq);
        });
        (0..d.div_ceil(128)).into_par_iter().for_each(|blk| {
            let rows = 128.min(d - blk * 128);
            let mut out = vec![0.0; rows * q];
            let dst = MatMut::from_column_major_slice_mut(&mut out, rows, q);
            let m = mref.subrows(blk * 128, rows);
            matmul(dst, Accum::Replace, m, kbref, 1.0, Par::Seq);
        });
    } else {
        let mut gh = vec![0.0; q * n];
        let mut gu = vec![0.0; d * q];
        let dst = MatMut::from_column_major_slice_mut(&mut gh, q, n);
        matmul(
            dst,
            Accum::Replace,
            kref.transpose(),
            mref,
            1.0,
            Par::rayon(0),
        );
        let dst = MatMut::from_column_major_slice_mut(&mut gu, d, q);
        matmul(dst, Accum::Replace, mref, kbref, 1.0, Par::rayon(0));
    }
    // exp of every entry in place. Repeated, the values saturate at the
    // kernel's clamp (e^708, never subnormal); neither kernel's cost
    // depends on the values.
    means.par_chunks_mut(d).for_each(|col| {
        epca::exp_in_place(col);
    });
}

fn bench_floor(c: &mut Criterion) {
    let data = grid::blobs(500, 1);
    let d = grid::WIDTH * grid::HEIGHT;
    let n = data.len() / d;
    let q = BASES * (BASES + 1) / 2 + BASES + 1;
    let k: Vec<f64> = (0..d * q)
        .map(|i| ((i % 97) as f64 - 48.0) * 1e-2)
        .collect();
    let kb: Vec<f64> = (0..n * q)
        .map(|i| ((i % 89) as f64 - 44.0) * 1e-2)
        .collect();
    let mut means = data;
    let mut group = c.benchmark_group("floor");
    group.sample_size(20);
    for (name, blocked) in [("blocked", true), ("faer_parallel", false)] {
        group.bench_function(format!("one_sweep_500x20230_l6_{name}"), |b| {
            b.iter(|| floor_sweep(&k, &kb, &mut means, d, q, blocked))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_floor, bench_fit);
criterion_main!(benches);
