//! Nearest neighbours measured between beliefs rather than between
//! coordinates: the averager that makes a full-rank compression plan like
//! the full belief.

use std::fmt;
use std::sync::Arc;

use epca::Compressor;
use fvi::Averager;

use crate::BeliefMdpError;

type Reconstruct = dyn Fn(&[f64]) -> Option<Vec<f64>> + Send + Sync;

/// k-nearest-neighbour averager over support points B̃* whose distance is
/// the Euclidean distance between the *reconstructed beliefs* (eq. 28),
/// ‖r(x) − r(x_i)‖₂, not between the coordinates x and x_i.
///
/// Why: the coordinates of E-PCA are natural parameters (logarithms of
/// probabilities up to a shift), so the Euclidean distance between them is
/// dominated by the states a belief gives almost no probability: two beliefs
/// that differ by 10⁻⁹ against 10⁻⁵ on one impossible state are far apart,
/// while two that differ by 0.3 on a likely state may be close. A successor
/// is then mapped to a support point whose belief is far from it, and the
/// plan is wrong even when the compression is exact (4x3 with |S| − 1
/// bases: 1.38 against the full belief's 1.57). Measured on beliefs, the
/// nearest support point is the one the full-belief plan would choose.
///
/// Weights are uniform over the k nearest (ties to the lowest index), as
/// the paper's k-NN averager (section 6, after eq. 35). A query is
/// reconstructed (l·|S|) and compared with every support belief
/// (n·|S|): affordable for the standard files, costlier than a kd-tree in l
/// dimensions.
#[derive(Clone)]
pub struct BeliefKnn {
    dim: usize,
    points: Vec<Vec<f64>>,
    beliefs: Vec<Vec<f64>>,
    norms: Vec<f64>,
    k: usize,
    reconstruct: Arc<Reconstruct>,
}

impl fmt::Debug for BeliefKnn {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BeliefKnn")
            .field("dim", &self.dim)
            .field("n_points", &self.points.len())
            .field("k", &self.k)
            .finish()
    }
}

impl PartialEq for BeliefKnn {
    fn eq(&self, other: &Self) -> bool {
        self.k == other.k && self.points == other.points && self.beliefs == other.beliefs
    }
}

impl BeliefKnn {
    /// The averager over `points` (coordinates of `compressor`) with `k`
    /// neighbours (at least 1, at most the number of points).
    pub fn new<C: Compressor + Clone + 'static>(
        compressor: &C,
        points: Vec<Vec<f64>>,
        k: usize,
    ) -> Result<Self, BeliefMdpError> {
        if points.is_empty() {
            return Err(BeliefMdpError::NoPoints);
        }
        if k == 0 || k > points.len() {
            return Err(BeliefMdpError::InvalidParameter {
                name: "neighbours",
                reason: format!("k = {k} neighbours for {} support points", points.len()),
            });
        }
        let dim = compressor.n_bases();
        let mut beliefs = Vec::with_capacity(points.len());
        for p in &points {
            if p.len() != dim {
                return Err(BeliefMdpError::SizeMismatch {
                    what: "coordinates of a support point",
                    expected: dim,
                    found: p.len(),
                });
            }
            beliefs.push(
                compressor
                    .reconstruct(p)
                    .map_err(BeliefMdpError::compression)?,
            );
        }
        let norms = beliefs.iter().map(|b| dot(b, b)).collect();
        let owned = compressor.clone();
        Ok(Self {
            dim,
            points,
            beliefs,
            norms,
            k,
            reconstruct: Arc::new(move |x| owned.reconstruct(x).ok()),
        })
    }

    /// The number of neighbours.
    pub fn k(&self) -> usize {
        self.k
    }

    /// The reconstructed belief of support point `i`.
    pub fn belief(&self, i: usize) -> &[f64] {
        &self.beliefs[i]
    }

    /// The k nearest support points to `belief`, nearest first.
    fn nearest(&self, belief: &[f64]) -> Vec<usize> {
        let own = dot(belief, belief);
        let mut scored: Vec<(f64, usize)> = self
            .beliefs
            .iter()
            .zip(&self.norms)
            .enumerate()
            .map(|(i, (b, &n))| (own + n - 2.0 * sparse_dot(belief, b), i))
            .collect();
        scored.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        scored.truncate(self.k);
        scored.into_iter().map(|(_, i)| i).collect()
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `a · b`, skipping the zeros of `a`.
fn sparse_dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .filter(|(x, _)| **x != 0.0)
        .map(|(x, y)| x * y)
        .sum()
}

impl Averager for BeliefKnn {
    fn n_points(&self) -> usize {
        self.points.len()
    }

    fn dim(&self) -> usize {
        self.dim
    }

    fn point(&self, i: usize) -> &[f64] {
        &self.points[i]
    }

    /// Uniform weights on the k support points whose beliefs are nearest to
    /// the reconstruction of `x`.
    fn weights(&self, x: &[f64], out: &mut Vec<(usize, f64)>) {
        out.clear();
        assert_eq!(x.len(), self.dim, "query point of the wrong length");
        let belief = (self.reconstruct)(x).expect("reconstruction of finite coordinates");
        let w = 1.0 / self.k as f64;
        out.extend(self.nearest(&belief).into_iter().map(|i| (i, w)));
    }

    fn nearest_point(&self, x: &[f64]) -> usize {
        let belief = (self.reconstruct)(x).expect("reconstruction of finite coordinates");
        self.nearest(&belief)[0]
    }
}
