//! Averagers (Gordon 1995): V at any point as a convex combination of V at
//! a finite set of support points.

/// A function approximator whose value at `x` is `Σ_i w_i(x) V_i` with
/// `w_i(x) ≥ 0` and `Σ_i w_i(x) = 1`, hence a non-expansion in max-norm.
pub trait Averager: Sync {
    /// Number of support points the weights refer to.
    fn n_points(&self) -> usize;

    /// Number of coordinates of a point.
    fn dim(&self) -> usize;

    /// The support points, one slice of `dim()` coordinates each.
    fn point(&self, i: usize) -> &[f64];

    /// Clears `out` and writes the non-zero weights of `x` as
    /// `(support point, weight)` pairs.
    fn weights(&self, x: &[f64], out: &mut Vec<(usize, f64)>);

    /// `Σ_i w_i(x) values[i]`.
    fn interpolate(&self, x: &[f64], values: &[f64]) -> f64 {
        let mut w = Vec::new();
        self.weights(x, &mut w);
        w.iter().map(|&(i, wi)| wi * values[i]).sum()
    }
}
