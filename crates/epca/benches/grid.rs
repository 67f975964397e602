//! The benchmark data: sparse blobs on the people problem's 238 × 85 grid.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Grid width (cells).
pub const WIDTH: usize = 238;
/// Grid height (cells).
pub const HEIGHT: usize = 85;

/// `n` distributions over the 20,230 cells, each one or two Gaussian blobs
/// (σ of 1.5-6 cells) cut at 3σ, so most entries are exactly 0.
pub fn blobs(n: usize, seed: u64) -> Vec<f64> {
    let d = WIDTH * HEIGHT;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = vec![0.0; d * n];
    for col in out.chunks_exact_mut(d) {
        let modes = rng.random_range(1..=2);
        for _ in 0..modes {
            let (cx, cy) = (
                rng.random_range(0.0..WIDTH as f64),
                rng.random_range(0.0..HEIGHT as f64),
            );
            let sigma: f64 = rng.random_range(1.5..6.0);
            let weight: f64 = rng.random_range(0.3..1.0);
            let r = (3.0 * sigma).ceil() as i64;
            for y in (cy as i64 - r).max(0)..=(cy as i64 + r).min(HEIGHT as i64 - 1) {
                for x in (cx as i64 - r).max(0)..=(cx as i64 + r).min(WIDTH as i64 - 1) {
                    let (dx, dy) = ((x as f64 - cx) / sigma, (y as f64 - cy) / sigma);
                    let q = dx * dx + dy * dy;
                    if q <= 9.0 {
                        col[y as usize * WIDTH + x as usize] += weight * (-0.5 * q).exp();
                    }
                }
            }
        }
        let s: f64 = col.iter().sum();
        col.iter_mut().for_each(|v| *v /= s);
    }
    out
}
