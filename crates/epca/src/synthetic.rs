//! Synthetic beliefs for benchmarks and scale runs: sparse Gaussian blobs
//! on a grid, as a robot's position beliefs look (most cells exactly 0).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{EpcaError, SparseDistributions};

/// `n` distributions over the `width × height` cells of a grid (cell
/// (x, y) is row `y · width + x`), each one or two Gaussian blobs with σ of
/// 1.5-6 cells, weights 0.3-1, cut at 3σ and normalised; seeded ChaCha8,
/// so a seed gives the same beliefs on every machine.
///
/// # Errors
/// [`EpcaError::Empty`] when the grid or `n` is empty.
pub fn grid_blobs(
    width: usize,
    height: usize,
    n: usize,
    seed: u64,
) -> Result<SparseDistributions, EpcaError> {
    if width == 0 || height == 0 || n == 0 {
        return Err(EpcaError::Empty);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    // One dense row band at a time: a blob touches at most 37 rows of cells.
    let mut col = vec![0.0; width * height];
    let columns: Vec<Vec<(usize, f64)>> = (0..n)
        .map(|_| {
            let (mut y_lo, mut y_hi) = (height, 0);
            for _ in 0..rng.random_range(1..=2) {
                let (cx, cy) = (
                    rng.random_range(0.0..width as f64),
                    rng.random_range(0.0..height as f64),
                );
                let sigma: f64 = rng.random_range(1.5..6.0);
                let weight: f64 = rng.random_range(0.3..1.0);
                let r = (3.0 * sigma).ceil() as i64;
                let ys = (cy as i64 - r).max(0)..=(cy as i64 + r).min(height as i64 - 1);
                y_lo = y_lo.min(*ys.start() as usize);
                y_hi = y_hi.max(*ys.end() as usize + 1);
                for y in ys {
                    for x in (cx as i64 - r).max(0)..=(cx as i64 + r).min(width as i64 - 1) {
                        let (dx, dy) = ((x as f64 - cx) / sigma, (y as f64 - cy) / sigma);
                        let q = dx * dx + dy * dy;
                        if q <= 9.0 {
                            col[y as usize * width + x as usize] += weight * (-0.5 * q).exp();
                        }
                    }
                }
            }
            let band = &mut col[y_lo * width..y_hi * width];
            let s: f64 = band.iter().sum();
            let entries = band
                .iter()
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(i, &v)| (y_lo * width + i, v / s))
                .collect();
            band.fill(0.0);
            entries
        })
        .collect();
    SparseDistributions::from_columns(width * height, columns)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blobs_are_sparse_normalised_and_seeded() {
        let a = grid_blobs(40, 30, 25, 7).unwrap();
        assert_eq!((a.n_rows(), a.n_cols()), (1200, 25));
        assert!(a.nnz() < 1200 * 25 / 2);
        for j in 0..25 {
            let (rows, values) = a.column(j);
            assert!(!rows.is_empty());
            assert!((values.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        assert_eq!(a, grid_blobs(40, 30, 25, 7).unwrap());
        assert_ne!(a, grid_blobs(40, 30, 25, 8).unwrap());
        assert!(matches!(grid_blobs(0, 30, 5, 1), Err(EpcaError::Empty)));
        assert!(matches!(grid_blobs(4, 3, 0, 1), Err(EpcaError::Empty)));
    }
}
