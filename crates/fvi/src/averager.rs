//! Averagers (Gordon 1995): V at any point as a convex combination of V at
//! a finite set of support points.

use crate::FviError;

/// A function approximator whose value at `x` is `Σ_i w_i(x) V_i` with
/// `w_i(x) ≥ 0` and `Σ_i w_i(x) = 1`, hence a non-expansion in max-norm.
///
/// In the paper's notation the support points are the sample beliefs
/// `B̃*` of eq. 29 and `w_i(x)` is `w(b̃*_i, b̃')` of eq. 36.
pub trait Averager: Sync {
    /// Number of support points the weights refer to.
    fn n_points(&self) -> usize;

    /// Number of coordinates of a point.
    fn dim(&self) -> usize;

    /// The support points, one slice of `dim()` coordinates each.
    fn point(&self, i: usize) -> &[f64];

    /// Clears `out` and writes the non-zero weights of `x` as
    /// `(support point, weight)` pairs.
    ///
    /// # Panics
    /// The averagers of this crate panic when `x` does not have `dim()`
    /// finite coordinates (a broken caller contract);
    /// [`try_weights`](Averager::try_weights) checks first and returns an
    /// error instead.
    fn weights(&self, x: &[f64], out: &mut Vec<(usize, f64)>);

    /// `Σ_i w_i(x) values[i]`.
    fn interpolate(&self, x: &[f64], values: &[f64]) -> f64 {
        let mut w = Vec::new();
        self.weights(x, &mut w);
        w.iter().map(|&(i, wi)| wi * values[i]).sum()
    }

    /// [`weights`](Averager::weights) after checking that `x` has `dim()`
    /// finite coordinates.
    ///
    /// # Errors
    /// [`FviError::DimensionMismatch`] or [`FviError::NonFiniteCoordinate`] for a bad query
    /// point.
    fn try_weights(&self, x: &[f64], out: &mut Vec<(usize, f64)>) -> Result<(), FviError> {
        check_query(x, self.dim())?;
        self.weights(x, out);
        Ok(())
    }

    /// [`interpolate`](Averager::interpolate) after checking `x` and that
    /// `values` has one entry per support point.
    ///
    /// # Errors
    /// As [`Averager::try_weights`], and [`FviError::SizeMismatch`] or
    /// [`FviError::NonFiniteValue`] for `values` not one finite number per support point.
    fn try_interpolate(&self, x: &[f64], values: &[f64]) -> Result<f64, FviError> {
        check_values(values, self.n_points())?;
        check_query(x, self.dim())?;
        Ok(self.interpolate(x, values))
    }

    /// The support point closest to `x` in Euclidean distance, ties to the
    /// lowest index. The default scans all points; the averagers of this
    /// crate answer from their own structure (grid arithmetic, kd-tree).
    ///
    /// # Panics
    /// As [`weights`](Averager::weights), on a point of the wrong length.
    fn nearest_point(&self, x: &[f64]) -> usize {
        assert_eq!(x.len(), self.dim(), "query point of the wrong length");
        let mut best = (f64::INFINITY, 0);
        for i in 0..self.n_points() {
            let d2 = squared_distance(self.point(i), x);
            if d2 < best.0 {
                best = (d2, i);
            }
        }
        best.1
    }
}

/// Squared Euclidean distance, summed in coordinate order.
pub(crate) fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| {
            let d = p - q;
            d * d
        })
        .sum()
}

/// Checks that a query point has `dim` finite coordinates.
pub(crate) fn check_query(x: &[f64], dim: usize) -> Result<(), FviError> {
    check_point(x, dim, || "the query point".to_string())
}

/// Checks that a point has `dim` finite coordinates; `what` names it in the error.
pub(crate) fn check_point(
    x: &[f64],
    dim: usize,
    what: impl Fn() -> String,
) -> Result<(), FviError> {
    if x.len() != dim {
        return Err(FviError::DimensionMismatch {
            what: what(),
            expected: dim,
            found: x.len(),
        });
    }
    if let Some((coordinate, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(FviError::NonFiniteCoordinate {
            what: what(),
            coordinate,
            value,
        });
    }
    Ok(())
}

/// Checks that a value vector has one entry per support point and no NaN or infinity.
pub(crate) fn check_values(values: &[f64], n_points: usize) -> Result<(), FviError> {
    if values.len() != n_points {
        return Err(FviError::SizeMismatch {
            what: "values vs support points",
            expected: n_points,
            found: values.len(),
        });
    }
    if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(FviError::NonFiniteValue { index, value });
    }
    Ok(())
}

/// Panics with a message naming the checked alternative when `x` is not a
/// valid query (the contract of [`Averager::weights`]).
pub(crate) fn assert_query(x: &[f64], dim: usize) {
    if let Err(e) = check_query(x, dim) {
        panic!("{e} (use Averager::try_weights for a checked call)");
    }
}
