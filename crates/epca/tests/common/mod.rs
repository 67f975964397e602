//! Shared generators for the integration tests.
#![allow(dead_code)] // each test binary uses a different subset

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// n columns normalise(exp(U* b̃*)) with U* (d × r) and b̃* (r × n) ~ N(0,1)-ish.
pub fn low_rank_exp(seed: u64, d: usize, n: usize, r: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let u: Vec<f64> = (0..d * r).map(|_| rng.random_range(-1.5..1.5)).collect();
    let mut out = vec![0.0; d * n];
    for col in out.chunks_exact_mut(d) {
        let b: Vec<f64> = (0..r).map(|_| rng.random_range(-1.5..1.5)).collect();
        for (i, v) in col.iter_mut().enumerate() {
            *v = (0..r).map(|a| u[a * d + i] * b[a]).sum::<f64>().exp();
        }
        let s: f64 = col.iter().sum();
        col.iter_mut().for_each(|v| *v /= s);
    }
    out
}

/// n columns B = U* B̃* (non-negative, rank r) plus tiny noise.
pub fn low_rank_linear(seed: u64, d: usize, n: usize, r: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let u: Vec<f64> = (0..d * r).map(|_| rng.random::<f64>()).collect();
    let mut out = vec![0.0; d * n];
    for col in out.chunks_exact_mut(d) {
        let b: Vec<f64> = (0..r).map(|_| rng.random::<f64>()).collect();
        for (i, v) in col.iter_mut().enumerate() {
            *v = (0..r).map(|a| u[a * d + i] * b[a]).sum::<f64>() + 1e-6 * rng.random::<f64>();
        }
    }
    out
}

/// Gaussian-ish blobs on a line of d cells, many exact zeros.
pub fn blobs(seed: u64, d: usize, n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = vec![0.0; d * n];
    for col in out.chunks_exact_mut(d) {
        let centre = rng.random_range(0.0..d as f64);
        let width = rng.random_range(1.0..4.0);
        for (i, v) in col.iter_mut().enumerate() {
            let z = (i as f64 - centre) / width;
            if z.abs() < 3.0 {
                *v = (-0.5 * z * z).exp();
            }
        }
        let s: f64 = col.iter().sum();
        if s == 0.0 {
            col[0] = 1.0;
        } else {
            col.iter_mut().for_each(|v| *v /= s);
        }
    }
    out
}
