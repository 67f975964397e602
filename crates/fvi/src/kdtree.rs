//! A kd-tree for exact k-nearest-neighbour queries in Euclidean distance.

use crate::FviError;
use crate::averager::{assert_query, check_point, squared_distance};
use crate::grid::check_point_count;

/// Points per leaf: below this a linear scan beats further splitting.
const LEAF_SIZE: usize = 16;

/// Coordinates kept on the stack during a query up to this dimension.
const STACK_DIM: usize = 32;

#[derive(Debug, Clone, PartialEq)]
enum Node {
    /// Points `start..end` of the tree's permuted order.
    Leaf { start: usize, end: usize },
    /// Points of `left` have `x[axis] ≤ value`, points of `right` have `x[axis] ≥ value`.
    Split {
        axis: usize,
        value: f64,
        left: usize,
        right: usize,
    },
}

/// A static kd-tree over a point set, answering exact k-nearest-neighbour
/// queries (Euclidean distance, ties broken by the lowest point index, so
/// the answer equals a brute-force scan sorted by `(distance, index)`).
///
/// Built by median splits along the dimension of widest spread, with the
/// incremental cell-distance bound of Arya and Mount for pruning.
#[derive(Debug, Clone, PartialEq)]
pub struct KdTree {
    dim: usize,
    /// `order[j]` is the original index of the `j`-th point in tree order.
    order: Vec<usize>,
    /// Coordinates in tree order, `dim` per point.
    coords: Vec<f64>,
    nodes: Vec<Node>,
}

impl KdTree {
    /// Builds the tree over `points` (`dim` coordinates each, in order).
    ///
    /// # Errors
    /// `dim = 0`, a length that is not a multiple of `dim`, an empty set,
    /// a non-finite coordinate, or more than [`MAX_POINTS`](crate::MAX_POINTS) points.
    pub fn new(dim: usize, points: &[f64]) -> Result<Self, FviError> {
        if dim == 0 {
            return Err(FviError::ZeroDimension);
        }
        if !points.len().is_multiple_of(dim) {
            return Err(FviError::DimensionMismatch {
                what: format!(
                    "a flat list of {} numbers (its length modulo the dimension)",
                    points.len()
                ),
                expected: 0,
                found: points.len() % dim,
            });
        }
        let n = points.len() / dim;
        check_point_count(n, "the kd-tree")?;
        for (i, p) in points.chunks_exact(dim).enumerate() {
            check_point(p, dim, || format!("support point {i}"))?;
        }
        let mut order: Vec<usize> = (0..n).collect();
        let mut nodes = Vec::with_capacity(2 * n / LEAF_SIZE + 1);
        build(dim, points, &mut order, 0, &mut nodes);
        let coords = order
            .iter()
            .flat_map(|&i| points[i * dim..(i + 1) * dim].iter().copied())
            .collect();
        Ok(Self {
            dim,
            order,
            coords,
            nodes,
        })
    }

    /// Number of coordinates per point.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Always `false`: a tree has at least one point.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// The index of the point nearest to `x` (lowest index on ties).
    ///
    /// # Panics
    /// If `x` does not have `dim()` finite coordinates.
    pub fn nearest(&self, x: &[f64]) -> usize {
        let mut out = Vec::with_capacity(1);
        self.k_nearest(x, 1, &mut out);
        out[0].0
    }

    /// Clears `out` and writes the `min(k, len())` nearest points of `x` as
    /// `(index, squared distance)`, sorted by `(squared distance, index)`.
    ///
    /// # Panics
    /// If `x` does not have `dim()` finite coordinates.
    pub fn k_nearest(&self, x: &[f64], k: usize, out: &mut Vec<(usize, f64)>) {
        assert_query(x, self.dim);
        out.clear();
        let k = k.min(self.len());
        if k == 0 {
            return;
        }
        let mut stack = [0.0; STACK_DIM];
        let mut heap = Vec::new();
        let off: &mut [f64] = if self.dim <= STACK_DIM {
            &mut stack[..self.dim]
        } else {
            heap.resize(self.dim, 0.0);
            &mut heap
        };
        let mut search = Search {
            tree: self,
            x,
            k,
            out,
        };
        search.visit(0, 0.0, off);
    }
}

/// Builds the subtree over `order` (whose first element is at tree position
/// `offset`), appending its nodes, and returns the subtree's root.
fn build(
    dim: usize,
    points: &[f64],
    order: &mut [usize],
    offset: usize,
    nodes: &mut Vec<Node>,
) -> usize {
    let id = nodes.len();
    if order.len() <= LEAF_SIZE {
        nodes.push(Node::Leaf {
            start: offset,
            end: offset + order.len(),
        });
        return id;
    }
    let (axis, spread) = widest_axis(dim, points, order);
    if spread == 0.0 {
        // All points coincide: no split separates them.
        nodes.push(Node::Leaf {
            start: offset,
            end: offset + order.len(),
        });
        return id;
    }
    let coord = |i: usize| points[i * dim + axis];
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| coord(a).total_cmp(&coord(b)).then(a.cmp(&b)));
    let value = coord(order[mid]);
    nodes.push(Node::Leaf { start: 0, end: 0 });
    let (lo, hi) = order.split_at_mut(mid);
    let left = build(dim, points, lo, offset, nodes);
    let right = build(dim, points, hi, offset + mid, nodes);
    nodes[id] = Node::Split {
        axis,
        value,
        left,
        right,
    };
    id
}

fn widest_spread(dim: usize, points: &[f64], order: &[usize], axis: usize) -> f64 {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &i in order {
        let c = points[i * dim + axis];
        lo = lo.min(c);
        hi = hi.max(c);
    }
    hi - lo
}

/// The axis of widest spread over `order`, and that spread.
fn widest_axis(dim: usize, points: &[f64], order: &[usize]) -> (usize, f64) {
    let mut best = (0, f64::NEG_INFINITY);
    for axis in 0..dim {
        let spread = widest_spread(dim, points, order, axis);
        if spread > best.1 {
            best = (axis, spread);
        }
    }
    best
}

/// One query's state: the sorted candidate list lives in `out`.
struct Search<'a> {
    tree: &'a KdTree,
    x: &'a [f64],
    k: usize,
    out: &'a mut Vec<(usize, f64)>,
}

impl Search<'_> {
    /// The squared distance a candidate must beat (∞ until `k` are held).
    fn bound(&self) -> f64 {
        if self.out.len() < self.k {
            f64::INFINITY
        } else {
            self.out[self.k - 1].1
        }
    }

    fn offer(&mut self, index: usize, d2: f64) {
        let full = self.out.len() == self.k;
        if full {
            let (wi, wd) = self.out[self.k - 1];
            if !(d2 < wd || (d2 == wd && index < wi)) {
                return;
            }
        }
        let pos = self
            .out
            .partition_point(|&(i, d)| d < d2 || (d == d2 && i < index));
        if full {
            self.out.pop();
        }
        self.out.insert(pos, (index, d2));
    }

    /// Visits `node`, whose cell is at squared distance `rd` from `x`;
    /// `off[d]` is the per-axis part of that distance.
    fn visit(&mut self, node: usize, rd: f64, off: &mut [f64]) {
        match self.tree.nodes[node] {
            Node::Leaf { start, end } => {
                let dim = self.tree.dim;
                let mut bound = self.bound();
                for j in start..end {
                    let p = &self.tree.coords[j * dim..(j + 1) * dim];
                    let d2 = squared_distance(p, self.x);
                    if d2 <= bound {
                        self.offer(self.tree.order[j], d2);
                        bound = self.bound();
                    }
                }
            }
            Node::Split {
                axis,
                value,
                left,
                right,
            } => {
                let diff = self.x[axis] - value;
                let (near, far) = if diff < 0.0 {
                    (left, right)
                } else {
                    (right, left)
                };
                self.visit(near, rd, off);
                let old = off[axis];
                let far_rd = rd - old * old + diff * diff;
                // Equal bounds are visited (the far side may hold a tie of
                // lower index), with a relative slack far above rounding.
                if far_rd * (1.0 - 1e-9) <= self.bound() {
                    off[axis] = diff;
                    self.visit(far, far_rd, off);
                    off[axis] = old;
                }
            }
        }
    }
}
