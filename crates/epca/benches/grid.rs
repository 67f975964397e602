//! The benchmark data: sparse blobs on the people problem's 238 × 85 grid
//! ([`epca::grid_blobs`], the generator of `cargo xtask scale`).

/// Grid width (cells).
pub const WIDTH: usize = 238;
/// Grid height (cells).
pub const HEIGHT: usize = 85;

/// `n` distributions over the 20,230 cells, dense column-major.
pub fn blobs(n: usize, seed: u64) -> Vec<f64> {
    epca::grid_blobs(WIDTH, HEIGHT, n, seed)
        .expect("a non-empty grid")
        .to_dense()
}
