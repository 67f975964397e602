//! Regular grids over a box: the paper's cell-representative grid and
//! multilinear interpolation between grid nodes.

use crate::FviError;
use crate::averager::{Averager, assert_query};

/// The largest number of support points of any averager in this crate (the
/// tabular MDP stores column indices as `u32`).
pub const MAX_POINTS: usize = u32::MAX as usize;

/// [`FviError::EmptyPointSet`] for no points, [`FviError::TooManyPoints`]
/// (naming `what`) for more than [`MAX_POINTS`].
pub(crate) fn check_point_count(n: usize, what: &str) -> Result<(), FviError> {
    if n == 0 {
        return Err(FviError::EmptyPointSet);
    }
    if n > MAX_POINTS {
        return Err(FviError::TooManyPoints {
            what: what.to_string(),
            limit: MAX_POINTS,
        });
    }
    Ok(())
}

/// How a [`GridAverager`] places its nodes and weighs a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum GridMode {
    /// The box is cut into `counts[d]` equal cells per dimension; the
    /// support points are the cell centres and a point gets weight 1 on the
    /// centre of the cell that contains it (section 6: "replacing b̃' by a
    /// prototypical b̃*_j which shares its grid cell"). Cells are half-open,
    /// `[lo + k w, lo + (k + 1) w)`, except that the upper bound belongs to
    /// the last cell.
    Cell,
    /// The support points are `counts[d]` evenly spaced nodes per dimension
    /// including both bounds (one node at the centre when `counts[d] = 1`);
    /// a point gets the multilinear interpolation weights of the corners of
    /// the grid cell that contains it (at most `2^dim` non-zero weights).
    Multilinear,
}

/// One axis of the grid: nodes at `origin + k * step`, `k < count`.
#[derive(Debug, Clone, PartialEq)]
struct Axis {
    lower: f64,
    upper: f64,
    count: usize,
    step: f64,
    stride: usize,
    nodes: Vec<f64>,
}

/// A regular grid averager over the box `[lower, upper]` (an averager in
/// the sense of section 6: weights non-negative and summing to one).
///
/// Support points are numbered in row-major order: the last coordinate
/// varies fastest. Points outside the box are first projected onto it
/// (each coordinate clamped to its bounds), so they take the weights of the
/// nearest point of the box.
///
/// Serializable (serde) as its bounds, counts and mode; loading rebuilds and
/// rechecks the grid.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(into = "GridSpec", try_from = "GridSpec")]
pub struct GridAverager {
    mode: GridMode,
    axes: Vec<Axis>,
    points: Vec<f64>,
}

impl GridAverager {
    /// A grid over `[lower, upper]` with `counts[d]` nodes (or cells) along
    /// dimension `d`.
    ///
    /// # Errors
    /// Empty or mismatched `lower`/`upper`/`counts`, non-finite bounds,
    /// `lower > upper`, a count of 0, a count above 1 on a dimension of zero
    /// width (it would repeat support points), or more than [`MAX_POINTS`]
    /// nodes in total.
    pub fn new(
        lower: &[f64],
        upper: &[f64],
        counts: &[usize],
        mode: GridMode,
    ) -> Result<Self, FviError> {
        let dim = lower.len();
        if dim == 0 {
            return Err(FviError::ZeroDimension);
        }
        for (what, found) in [
            ("the upper bound", upper.len()),
            ("the count list", counts.len()),
        ] {
            if found != dim {
                return Err(FviError::DimensionMismatch {
                    what: what.to_string(),
                    expected: dim,
                    found,
                });
            }
        }
        let mut total: usize = 1;
        for (d, &count) in counts.iter().enumerate() {
            total = total
                .checked_mul(count)
                .filter(|&t| t <= MAX_POINTS)
                .ok_or_else(|| FviError::TooManyPoints {
                    what: format!("a grid of {counts:?} nodes"),
                    limit: MAX_POINTS,
                })?;
            check_axis(d, lower[d], upper[d], count)?;
        }
        let mut axes = Vec::with_capacity(dim);
        let mut stride = total;
        for d in 0..dim {
            let (lo, hi, count) = (lower[d], upper[d], counts[d]);
            stride /= count;
            let (origin, step) = match mode {
                GridMode::Cell => {
                    let w = (hi - lo) / count as f64;
                    (lo + 0.5 * w, w)
                }
                GridMode::Multilinear if count == 1 => (0.5 * (lo + hi), 0.0),
                GridMode::Multilinear => (lo, (hi - lo) / (count - 1) as f64),
            };
            let nodes = (0..count)
                .map(|k| match mode {
                    GridMode::Multilinear if count > 1 && k + 1 == count => hi,
                    _ => origin + k as f64 * step,
                })
                .collect();
            axes.push(Axis {
                lower: lo,
                upper: hi,
                count,
                step,
                stride,
                nodes,
            });
        }
        let too_large = || FviError::TooManyPoints {
            what: format!("a grid of {counts:?} nodes (memory for its coordinates)"),
            limit: MAX_POINTS,
        };
        let mut points = Vec::new();
        points
            .try_reserve_exact(total.checked_mul(dim).ok_or_else(too_large)?)
            .map_err(|_| too_large())?;
        for i in 0..total {
            for axis in &axes {
                let k = (i / axis.stride) % axis.count;
                points.push(axis.nodes[k]);
            }
        }
        Ok(Self { mode, axes, points })
    }

    /// [`GridAverager::new`] with [`GridMode::Cell`], the paper's grid.
    ///
    /// # Errors
    /// As [`GridAverager::new`].
    pub fn cells(lower: &[f64], upper: &[f64], counts: &[usize]) -> Result<Self, FviError> {
        Self::new(lower, upper, counts, GridMode::Cell)
    }

    /// [`GridAverager::new`] with [`GridMode::Multilinear`].
    ///
    /// # Errors
    /// As [`GridAverager::new`].
    pub fn multilinear(lower: &[f64], upper: &[f64], counts: &[usize]) -> Result<Self, FviError> {
        Self::new(lower, upper, counts, GridMode::Multilinear)
    }

    /// The weighting rule.
    pub fn mode(&self) -> GridMode {
        self.mode
    }

    /// Nodes (or cells) per dimension.
    pub fn counts(&self) -> Vec<usize> {
        self.axes.iter().map(|a| a.count).collect()
    }

    /// The lower corner of the box.
    pub fn lower(&self) -> Vec<f64> {
        self.axes.iter().map(|a| a.lower).collect()
    }

    /// The upper corner of the box.
    pub fn upper(&self) -> Vec<f64> {
        self.axes.iter().map(|a| a.upper).collect()
    }
}

/// What a [`GridAverager`] is saved as.
#[derive(serde::Serialize, serde::Deserialize)]
struct GridSpec {
    lower: Vec<f64>,
    upper: Vec<f64>,
    counts: Vec<usize>,
    mode: GridMode,
}

impl From<GridAverager> for GridSpec {
    fn from(g: GridAverager) -> Self {
        Self {
            lower: g.lower(),
            upper: g.upper(),
            counts: g.counts(),
            mode: g.mode,
        }
    }
}

impl TryFrom<GridSpec> for GridAverager {
    type Error = FviError;

    fn try_from(s: GridSpec) -> Result<Self, FviError> {
        Self::new(&s.lower, &s.upper, &s.counts, s.mode)
    }
}

fn check_axis(d: usize, lo: f64, hi: f64, count: usize) -> Result<(), FviError> {
    let invalid = |reason: String| FviError::InvalidGrid {
        dimension: d,
        reason,
    };
    if !lo.is_finite() || !hi.is_finite() {
        return Err(invalid(format!("bounds [{lo}, {hi}] must be finite")));
    }
    if lo > hi {
        return Err(invalid(format!(
            "lower bound {lo} exceeds upper bound {hi}"
        )));
    }
    if count == 0 {
        return Err(invalid("a count of 0 nodes; use at least 1".to_string()));
    }
    if lo == hi && count > 1 {
        return Err(invalid(format!(
            "{count} nodes on a dimension of zero width would repeat support points; use 1"
        )));
    }
    Ok(())
}

impl Axis {
    /// The cell (Cell mode) or nearest node (Multilinear mode) of `x`.
    fn nearest(&self, x: f64, mode: GridMode) -> usize {
        if self.count == 1 || self.step == 0.0 {
            return 0;
        }
        let x = x.clamp(self.lower, self.upper);
        let s = match mode {
            GridMode::Cell => ((x - self.lower) / self.step).floor(),
            GridMode::Multilinear => ((x - self.lower) / self.step).round(),
        };
        (s.max(0.0) as usize).min(self.count - 1)
    }

    /// The two nodes around `x` and their linear weights `(k, 1 - t)`, `(k + 1, t)`.
    fn bracket(&self, x: f64) -> (usize, f64) {
        let x = x.clamp(self.lower, self.upper);
        let s = (x - self.lower) / self.step;
        let k = (s.floor().max(0.0) as usize).min(self.count - 2);
        let t = (s - k as f64).clamp(0.0, 1.0);
        (k, t)
    }
}

impl Averager for GridAverager {
    fn n_points(&self) -> usize {
        self.points.len() / self.axes.len()
    }

    fn dim(&self) -> usize {
        self.axes.len()
    }

    fn point(&self, i: usize) -> &[f64] {
        let d = self.axes.len();
        &self.points[i * d..(i + 1) * d]
    }

    /// Cell mode: weight 1 on the representative of the cell holding `x`.
    /// Multilinear mode: `Π_d (1 − t_d)` or `Π_d t_d` on the corners of the
    /// cell holding `x`, zero factors omitted.
    fn weights(&self, x: &[f64], out: &mut Vec<(usize, f64)>) {
        assert_query(x, self.dim());
        out.clear();
        match self.mode {
            GridMode::Cell => out.push((self.nearest_point(x), 1.0)),
            GridMode::Multilinear => {
                out.push((0, 1.0));
                for (axis, &xd) in self.axes.iter().zip(x) {
                    if axis.count == 1 {
                        continue;
                    }
                    let (k, t) = axis.bracket(xd);
                    let (lo, hi) = (k * axis.stride, (k + 1) * axis.stride);
                    if t == 0.0 || t == 1.0 {
                        let shift = if t == 0.0 { lo } else { hi };
                        out.iter_mut().for_each(|e| e.0 += shift);
                    } else {
                        let n = out.len();
                        for j in 0..n {
                            let (i, w) = out[j];
                            out[j] = (i + lo, w * (1.0 - t));
                            out.push((i + hi, w * t));
                        }
                    }
                }
            }
        }
    }

    fn nearest_point(&self, x: &[f64]) -> usize {
        assert_query(x, self.dim());
        self.axes
            .iter()
            .zip(x)
            .map(|(axis, &xd)| axis.nearest(xd, self.mode) * axis.stride)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_count_is_at_least_one_and_at_most_max_points() {
        assert!(check_point_count(1, "x").is_ok());
        assert!(check_point_count(MAX_POINTS, "x").is_ok());
        assert!(matches!(
            check_point_count(0, "x"),
            Err(FviError::EmptyPointSet)
        ));
        match check_point_count(MAX_POINTS + 1, "the kd-tree") {
            Err(FviError::TooManyPoints { what, limit }) => {
                assert_eq!((what.as_str(), limit), ("the kd-tree", MAX_POINTS));
            }
            other => panic!("expected TooManyPoints, got {other:?}"),
        }
    }
}
