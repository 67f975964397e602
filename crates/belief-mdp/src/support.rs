//! The support points B̃* of eq. 29: compressed training beliefs, a regular
//! grid over their bounding box, or both.

use belief_filter::BeliefSet;
use epca::Compressor;
use rayon::prelude::*;

use crate::BeliefMdpError;

/// Where the support points B̃* come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SupportKind {
    /// The compressed training beliefs (duplicates removed): a
    /// variable-resolution set that follows where beliefs actually go.
    Training,
    /// A regular grid over the bounding box of the compressed training beliefs.
    Grid,
    /// Both of the above.
    Both,
}

/// An axis-aligned box in coordinate space.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundingBox {
    /// Lowest coordinate on each axis.
    pub lower: Vec<f64>,
    /// Highest coordinate on each axis.
    pub upper: Vec<f64>,
}

impl BoundingBox {
    /// The smallest box holding every point (at least one point, all of one dimension).
    ///
    /// # Errors
    /// [`BeliefMdpError::NoPoints`] for no points, [`BeliefMdpError::SizeMismatch`] for points
    /// of different lengths, [`BeliefMdpError::NonFiniteCoordinates`] for a point that is not
    /// finite.
    pub fn of_points(points: &[Vec<f64>]) -> Result<Self, BeliefMdpError> {
        let first = points.first().ok_or(BeliefMdpError::NoPoints)?;
        let mut lower = first.clone();
        let mut upper = first.clone();
        for p in points {
            if p.len() != lower.len() {
                return Err(BeliefMdpError::SizeMismatch {
                    what: "coordinates of a point vs the first point's",
                    expected: lower.len(),
                    found: p.len(),
                });
            }
            if p.iter().any(|x| !x.is_finite()) {
                return Err(BeliefMdpError::NonFiniteCoordinates(p.clone()));
            }
            for (k, &x) in p.iter().enumerate() {
                lower[k] = lower[k].min(x);
                upper[k] = upper[k].max(x);
            }
        }
        Ok(Self { lower, upper })
    }

    /// Number of axes.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }
}

/// Compresses every belief of `beliefs` (in parallel, in order).
///
/// # Errors
/// [`BeliefMdpError::SizeMismatch`] when the beliefs are not over the compressor's states;
/// [`BeliefMdpError::Compression`] for the first belief (in order) that fails.
pub fn compress_beliefs<C: Compressor>(
    compressor: &C,
    beliefs: &BeliefSet,
) -> Result<Vec<Vec<f64>>, BeliefMdpError> {
    if beliefs.n_states() != compressor.dim() {
        return Err(BeliefMdpError::SizeMismatch {
            what: "the beliefs' states vs the compressor's distribution length",
            expected: compressor.dim(),
            found: beliefs.n_states(),
        });
    }
    (0..beliefs.len())
        .into_par_iter()
        .map(|j| {
            compressor
                .project(beliefs.belief(j), None)
                .map_err(BeliefMdpError::compression)
        })
        .collect()
}

/// The points with exact duplicates removed, in lexicographic order.
pub fn deduplicate(mut points: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    points.sort_by(|a, b| {
        a.iter()
            .zip(b)
            .map(|(x, y)| x.total_cmp(y))
            .find(|o| o.is_ne())
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    points.dedup();
    points
}

/// Points per axis of the largest regular grid with at most `n_points`
/// points in `dim` dimensions (`⌊n^(1/dim)⌋`), at least 2.
///
/// # Errors
/// [`BeliefMdpError::InvalidParameter`] for `dim = 0` (`dim`) or fewer than 2^dim points
/// (`n_points`).
pub fn grid_points_per_axis(n_points: usize, dim: usize) -> Result<usize, BeliefMdpError> {
    if dim == 0 {
        return Err(BeliefMdpError::InvalidParameter {
            name: "dim",
            reason: "a grid needs at least one coordinate axis".into(),
        });
    }
    let mut k = (n_points as f64).powf(1.0 / dim as f64).floor() as usize;
    // Correct floating-point error in the root both ways.
    while k > 0 && k.checked_pow(dim as u32).is_none_or(|p| p > n_points) {
        k -= 1;
    }
    // `k + 1` is checked: with n_points = usize::MAX and one axis, k is
    // already usize::MAX and a wrapping increment looped for 2^64 steps.
    while let Some(next) = k.checked_add(1)
        && next.checked_pow(dim as u32).is_some_and(|p| p <= n_points)
    {
        k = next;
    }
    if k < 2 {
        return Err(BeliefMdpError::InvalidParameter {
            name: "n_points",
            reason: format!(
                "{n_points} points cannot make a grid in {dim} dimensions (it needs at least \
                 2^{dim}); use more points, fewer bases, or training-belief support points"
            ),
        });
    }
    Ok(k)
}

/// Nodes per axis of a regular grid over `bounds` with at most `n_points`
/// nodes: one node on each axis of zero width, and
/// [`grid_points_per_axis`] over the others.
///
/// # Errors
/// As [`grid_points_per_axis`].
pub fn grid_counts(bounds: &BoundingBox, n_points: usize) -> Result<Vec<usize>, BeliefMdpError> {
    let wide = (0..bounds.dim())
        .filter(|&k| bounds.upper[k] > bounds.lower[k])
        .count();
    let per_axis = if wide == 0 {
        1
    } else {
        grid_points_per_axis(n_points, wide)?
    };
    Ok((0..bounds.dim())
        .map(|k| {
            if bounds.upper[k] > bounds.lower[k] {
                per_axis
            } else {
                1
            }
        })
        .collect())
}

/// The nodes of a regular grid with `counts[k]` evenly spaced nodes on axis
/// `k` of `bounds` (both ends included; a count of 1 puts the node at the
/// lower end), first axis fastest.
pub fn grid_points(bounds: &BoundingBox, counts: &[usize]) -> Vec<Vec<f64>> {
    let total: usize = counts.iter().product();
    (0..total)
        .map(|mut index| {
            counts
                .iter()
                .enumerate()
                .map(|(k, &count)| {
                    let i = index % count;
                    index /= count;
                    let (lo, hi) = (bounds.lower[k], bounds.upper[k]);
                    if count == 1 {
                        lo
                    } else {
                        lo + (hi - lo) * i as f64 / (count - 1) as f64
                    }
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_sizes() {
        assert_eq!(grid_points_per_axis(200, 1).unwrap(), 200);
        assert_eq!(grid_points_per_axis(1000, 3).unwrap(), 10);
        assert_eq!(grid_points_per_axis(999, 3).unwrap(), 9);
        assert!(grid_points_per_axis(3, 2).is_err());
        assert!(grid_points_per_axis(10, 0).is_err());
    }

    #[test]
    fn the_largest_budget_returns_at_once() {
        // Issue 16: `--points 18446744073709551615` looped (k + 1 wrapped).
        assert_eq!(grid_points_per_axis(usize::MAX, 1).unwrap(), usize::MAX);
        assert_eq!(grid_points_per_axis(usize::MAX, 2).unwrap(), 4_294_967_295);
        assert_eq!(grid_points_per_axis(usize::MAX, 63).unwrap(), 2);
        assert!(grid_points_per_axis(usize::MAX, 64).is_err());
    }

    #[test]
    fn grid_covers_the_box() {
        let b = BoundingBox {
            lower: vec![0.0, -1.0],
            upper: vec![1.0, 1.0],
        };
        assert_eq!(grid_counts(&b, 10).unwrap(), vec![3, 3]);
        let g = grid_points(&b, &[3, 3]);
        assert_eq!(g.len(), 9);
        assert_eq!(g[0], vec![0.0, -1.0]);
        assert_eq!(g[1], vec![0.5, -1.0]);
        assert_eq!(g[8], vec![1.0, 1.0]);
    }

    #[test]
    fn bounding_box_and_dedup() {
        let pts = vec![vec![0.5, 2.0], vec![0.1, 3.0], vec![0.5, 2.0]];
        let b = BoundingBox::of_points(&pts).unwrap();
        assert_eq!(b.lower, vec![0.1, 2.0]);
        assert_eq!(b.upper, vec![0.5, 3.0]);
        assert_eq!(grid_counts(&b, 5).unwrap(), vec![2, 2]);
        let flat = BoundingBox {
            lower: vec![0.0, 1.0],
            upper: vec![1.0, 1.0],
        };
        assert_eq!(grid_counts(&flat, 7).unwrap(), vec![7, 1]);
        assert_eq!(deduplicate(pts).len(), 2);
        assert!(BoundingBox::of_points(&[]).is_err());
    }
}
