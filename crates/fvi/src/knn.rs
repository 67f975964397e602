//! k-nearest-neighbour averagers over an arbitrary point set.

use crate::FviError;
use crate::averager::{Averager, check_point};
use crate::kdtree::KdTree;

/// How a [`KnnAverager`] shares the weight among the `k` nearest support points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum KnnWeighting {
    /// `w = 1/k` on each of the `k` nearest points, as in section 6 (after eq. 35).
    #[default]
    Uniform,
    /// `w_i ∝ 1/d_i` (Euclidean distance), normalised to sum to one. Computed
    /// as `d_min/d_i` so that nothing overflows; when some neighbours
    /// coincide with the query (`d = 0`), they share the weight equally and
    /// the others get none.
    InverseDistance,
}

/// k-nearest-neighbour averager: the weight of `x` sits on its `k` nearest
/// support points (Euclidean distance, ties to the lowest index). With
/// `k = 1` this is the paper's variable-resolution 1-nearest-neighbour
/// discretisation of `B̃*` (eq. 29).
///
/// Queries go through a [`KdTree`], so they stay fast at tens of thousands
/// of points in low dimension (the benchmark in `benches/` measures it).
///
/// Serializable (serde) as its points, `k` and weighting; loading rechecks
/// the points and rebuilds the tree.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(into = "KnnSpec", try_from = "KnnSpec")]
pub struct KnnAverager {
    dim: usize,
    k: usize,
    weighting: KnnWeighting,
    points: Vec<f64>,
    tree: KdTree,
}

impl KnnAverager {
    /// An averager over `points` (each `dim` long).
    ///
    /// # Errors
    /// An empty set, points of zero or differing length, a non-finite
    /// coordinate, `k = 0` or `k` above the number of points.
    pub fn new<P: AsRef<[f64]>>(
        points: &[P],
        k: usize,
        weighting: KnnWeighting,
    ) -> Result<Self, FviError> {
        let first = points.first().ok_or(FviError::EmptyPointSet)?;
        let dim = first.as_ref().len();
        if dim == 0 {
            return Err(FviError::ZeroDimension);
        }
        let mut flat = Vec::with_capacity(points.len() * dim);
        for (i, p) in points.iter().enumerate() {
            check_point(p.as_ref(), dim, || format!("support point {i}"))?;
            flat.extend_from_slice(p.as_ref());
        }
        Self::from_flat(dim, flat, k, weighting)
    }

    /// The paper's 1-nearest-neighbour averager (`k = 1`).
    ///
    /// # Errors
    /// As [`KnnAverager::new`].
    pub fn nearest_neighbour<P: AsRef<[f64]>>(points: &[P]) -> Result<Self, FviError> {
        Self::new(points, 1, KnnWeighting::Uniform)
    }

    /// An averager over points stored flat, `dim` coordinates each.
    ///
    /// # Errors
    /// As [`KnnAverager::new`], and a length that is not a multiple of `dim`.
    pub fn from_flat(
        dim: usize,
        points: Vec<f64>,
        k: usize,
        weighting: KnnWeighting,
    ) -> Result<Self, FviError> {
        let tree = KdTree::new(dim, &points)?;
        if k == 0 {
            return Err(FviError::ZeroNeighbours);
        }
        if k > tree.len() {
            return Err(FviError::TooManyNeighbours {
                k,
                n_points: tree.len(),
            });
        }
        Ok(Self {
            dim,
            k,
            weighting,
            points,
            tree,
        })
    }

    /// The number of neighbours sharing the weight.
    pub fn k(&self) -> usize {
        self.k
    }

    /// The weighting rule.
    pub fn weighting(&self) -> KnnWeighting {
        self.weighting
    }

    /// The spatial index, for neighbour queries of other kinds.
    pub fn tree(&self) -> &KdTree {
        &self.tree
    }
}

/// What a [`KnnAverager`] is saved as.
#[derive(serde::Serialize, serde::Deserialize)]
struct KnnSpec {
    dim: usize,
    points: Vec<f64>,
    k: usize,
    weighting: KnnWeighting,
}

impl From<KnnAverager> for KnnSpec {
    fn from(a: KnnAverager) -> Self {
        Self {
            dim: a.dim,
            points: a.points,
            k: a.k,
            weighting: a.weighting,
        }
    }
}

impl TryFrom<KnnSpec> for KnnAverager {
    type Error = FviError;

    fn try_from(s: KnnSpec) -> Result<Self, FviError> {
        Self::from_flat(s.dim, s.points, s.k, s.weighting)
    }
}

impl Averager for KnnAverager {
    fn n_points(&self) -> usize {
        self.tree.len()
    }

    fn dim(&self) -> usize {
        self.dim
    }

    fn point(&self, i: usize) -> &[f64] {
        &self.points[i * self.dim..(i + 1) * self.dim]
    }

    /// The `k` nearest support points with [`KnnWeighting`] weights, in
    /// order of increasing distance.
    fn weights(&self, x: &[f64], out: &mut Vec<(usize, f64)>) {
        // `out` first holds (index, squared distance), then the weights.
        self.tree.k_nearest(x, self.k, out);
        match self.weighting {
            KnnWeighting::Uniform => {
                let w = 1.0 / self.k as f64;
                out.iter_mut().for_each(|e| e.1 = w);
            }
            KnnWeighting::InverseDistance => {
                let d2_min = out[0].1;
                if d2_min == 0.0 {
                    out.retain(|e| e.1 == 0.0);
                    out.iter_mut().for_each(|e| e.1 = 1.0);
                } else {
                    out.iter_mut().for_each(|e| e.1 = (d2_min / e.1).sqrt());
                }
                let total: f64 = out.iter().map(|e| e.1).sum();
                out.iter_mut().for_each(|e| e.1 /= total);
            }
        }
    }

    fn nearest_point(&self, x: &[f64]) -> usize {
        self.tree.nearest(x)
    }
}
