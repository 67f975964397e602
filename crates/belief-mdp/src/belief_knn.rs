//! Nearest neighbours measured between beliefs rather than between
//! coordinates: the averager that makes a full-rank compression plan like
//! the full belief.

use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

use belief_filter::mdp::QFunction;
use belief_filter::{Controller, GenerativeModel};
use epca::Compressor;
use fvi::Averager;
use rand::RngCore;

use crate::{BeliefMdp, BeliefMdpError, ControllerFailures};

/// Reconstructed entries below this are dropped from a query
/// ([`BeliefKnn::weights`]): an E-PCA reconstruction is positive everywhere,
/// mostly with masses far below any that matter.
const QUERY_FLOOR: f64 = 1e-12;

/// Support masses below this count as this in [`BeliefDistance::CrossEntropy`]
/// (log 10⁻³⁰⁰ ≈ −691: a support belief that misses a state of the query
/// is far from it, yet finitely so).
const LOG_FLOOR: f64 = 1e-300;

/// How [`BeliefKnn`] measures a query belief b against a support belief r_i.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BeliefDistance {
    /// The Euclidean distance ‖b − r_i‖₂.
    #[default]
    Euclidean,
    /// The cross-entropy −Σ_s b(s) log r_i(s), i.e. KL(b ‖ r_i) up to b's own
    /// entropy (the loss of the normalised E-PCA fit, footnote 5). It is
    /// asymmetric: a support belief more certain than b (little mass where b
    /// has some) is far, one less certain is near, so a posterior takes the
    /// value of a support belief that covers it rather than of a more
    /// certain one (whose value, V being convex, tends to be higher).
    CrossEntropy,
}

/// Support-belief entries of magnitude below this are left out of the
/// inverted index of [`BeliefKnn::nearest`]; what they could add to a dot
/// product is bounded and checked, so the search stays exact.
const INDEX_FLOOR: f64 = 1e-7;

/// Below this many support points the inverted index is not built (the
/// plain scan is as fast).
const INDEX_MIN_POINTS: usize = 64;

type Reconstruct = dyn Fn(&[f64]) -> Result<Vec<f64>, BeliefMdpError> + Send + Sync;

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
    /// log max(r_i(s), [`LOG_FLOOR`]), for [`BeliefDistance::CrossEntropy`] only.
    logs: Vec<Vec<f64>>,
    /// Per state s, the support points i with |r_i(s)| ≥ [`INDEX_FLOOR`]
    /// and that entry (empty below [`INDEX_MIN_POINTS`] points).
    index: Arc<Vec<Vec<(u32, f64)>>>,
    /// Per support point, the largest |r_i(s)| left out of `index`.
    dropped: Arc<Vec<f64>>,
    distance: BeliefDistance,
    k: usize,
    reconstruct: Arc<Reconstruct>,
}

impl fmt::Debug for BeliefKnn {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BeliefKnn")
            .field("dim", &self.dim)
            .field("n_points", &self.points.len())
            .field("k", &self.k)
            .field("distance", &self.distance)
            .finish()
    }
}

impl PartialEq for BeliefKnn {
    fn eq(&self, other: &Self) -> bool {
        self.k == other.k
            && self.distance == other.distance
            && self.points == other.points
            && self.beliefs == other.beliefs
    }
}

impl BeliefKnn {
    /// The averager over `points` (coordinates of `compressor`) with `k`
    /// neighbours (at least 1, at most the number of points).
    ///
    /// # Errors
    /// [`BeliefMdpError::NoPoints`] for no points,
    /// [`BeliefMdpError::InvalidParameter`] (`neighbours`) for `k` out of
    /// range, [`BeliefMdpError::SizeMismatch`] for a point of another
    /// dimension, and [`BeliefMdpError::Compression`] when a point does not
    /// reconstruct.
    pub fn new<C: Compressor + Clone + 'static>(
        compressor: &C,
        points: Vec<Vec<f64>>,
        k: usize,
    ) -> Result<Self, BeliefMdpError> {
        let owned = compressor.clone();
        let reconstruct: Arc<Reconstruct> =
            Arc::new(move |x| owned.reconstruct(x).map_err(BeliefMdpError::compression));
        Self::over(compressor.n_bases(), points, k, reconstruct)
    }

    /// The same metric (the same compressor's reconstructions) over other
    /// support points, with `k` neighbours: what refinement rebuilds on.
    ///
    /// # Errors
    /// As [`BeliefKnn::new`].
    pub fn with_points(&self, points: Vec<Vec<f64>>, k: usize) -> Result<Self, BeliefMdpError> {
        Ok(
            Self::over(self.dim, points, k, Arc::clone(&self.reconstruct))?
                .with_distance(self.distance),
        )
    }

    /// The same averager measuring with `distance` (default Euclidean).
    pub fn with_distance(mut self, distance: BeliefDistance) -> Self {
        self.logs = match distance {
            BeliefDistance::Euclidean => Vec::new(),
            BeliefDistance::CrossEntropy => self
                .beliefs
                .iter()
                .map(|b| b.iter().map(|&p| p.max(LOG_FLOOR).ln()).collect())
                .collect(),
        };
        self.distance = distance;
        self
    }

    /// How distances are measured.
    pub fn distance(&self) -> BeliefDistance {
        self.distance
    }

    fn over(
        dim: usize,
        points: Vec<Vec<f64>>,
        k: usize,
        reconstruct: Arc<Reconstruct>,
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
        let mut beliefs = Vec::with_capacity(points.len());
        for p in &points {
            if p.len() != dim {
                return Err(BeliefMdpError::SizeMismatch {
                    what: "coordinates of a support point",
                    expected: dim,
                    found: p.len(),
                });
            }
            beliefs.push(reconstruct(p)?);
        }
        let norms = beliefs.iter().map(|b| dot(b, b)).collect();
        let (index, dropped) = inverted_index(&beliefs);
        Ok(Self {
            dim,
            points,
            beliefs,
            norms,
            logs: Vec::new(),
            index: Arc::new(index),
            dropped: Arc::new(dropped),
            distance: BeliefDistance::Euclidean,
            k,
            reconstruct,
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

    /// `Σ_i w_i V_i` over the k support points nearest to `belief` itself
    /// (no compression).
    pub fn value_of_belief(&self, belief: &[f64], values: &[f64]) -> f64 {
        let near = self.nearest(belief);
        near.iter().map(|&i| values[i]).sum::<f64>() / near.len() as f64
    }

    /// The reconstruction of `x` as a query: entries below [`QUERY_FLOOR`]
    /// are set to zero, so that the sparse distance of
    /// [`BeliefKnn::nearest`] skips them. Dropping an entry q changes a
    /// squared distance by at most 2q, so every distance moves by at most
    /// 2·10⁻¹²·|S| in all: only near-exact ties can change.
    fn reconstructed_query(&self, x: &[f64]) -> Vec<f64> {
        let mut belief = (self.reconstruct)(x).expect("reconstruction of finite coordinates");
        belief
            .iter_mut()
            .filter(|q| q.abs() < QUERY_FLOOR)
            .for_each(|q| *q = 0.0);
        belief
    }

    /// The k nearest support points to `belief`, nearest first.
    pub(crate) fn nearest(&self, belief: &[f64]) -> Vec<usize> {
        // Posteriors are sparse: the dot products run over their non-zeros only.
        let support: Vec<(usize, f64)> = belief
            .iter()
            .enumerate()
            .filter(|(_, p)| **p != 0.0)
            .map(|(s, &p)| (s, p))
            .collect();
        let mut scored: Vec<(f64, usize)> = match self.distance {
            BeliefDistance::Euclidean if !self.index.is_empty() => {
                self.euclidean_candidates(belief, &support)
            }
            BeliefDistance::Euclidean => {
                let own = dot(belief, belief);
                self.beliefs
                    .iter()
                    .zip(&self.norms)
                    .enumerate()
                    .map(|(i, (b, &n))| (own + n - 2.0 * sparse_dot(&support, b), i))
                    .collect()
            }
            BeliefDistance::CrossEntropy => self
                .logs
                .iter()
                .enumerate()
                .map(|(i, logs)| (-sparse_dot(&support, logs), i))
                .collect(),
        };
        let order = |a: &(f64, usize), b: &(f64, usize)| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1));
        if self.k < scored.len() {
            scored.select_nth_unstable_by(self.k - 1, order);
            scored.truncate(self.k);
        }
        scored.sort_by(order);
        scored.into_iter().map(|(_, i)| i).collect()
    }
}

impl BeliefKnn {
    /// The Euclidean scores `‖b‖² + ‖r_i‖² − 2 b·r_i` of the support points
    /// that can be among the k nearest, each computed exactly as the plain
    /// scan does: a first pass over the inverted index gives every point's
    /// dot product without its entries below [`INDEX_FLOOR`], which moves
    /// it by at most `dropped_i · Σ_s |b(s)|`; a point whose lower bound
    /// exceeds the k-th smallest upper bound cannot be among the k nearest
    /// and is left out. The k nearest of what is returned are therefore
    /// the plain scan's, ties and all.
    fn euclidean_candidates(&self, belief: &[f64], support: &[(usize, f64)]) -> Vec<(f64, usize)> {
        let n = self.beliefs.len();
        let own = dot(belief, belief);
        let mut partial = vec![0.0; n];
        for &(s, p) in support {
            for &(i, r) in &self.index[s] {
                partial[i as usize] += p * r;
            }
        }
        let mass: f64 = support.iter().map(|&(_, p)| p.abs()).sum();
        // Rounding: the two sums add the same terms in another order.
        let slack = 1e-9 * (own + self.norms.iter().copied().fold(0.0, f64::max) + 1.0);
        let bounds: Vec<(f64, f64)> = (0..n)
            .map(|i| {
                let mid = own + self.norms[i] - 2.0 * partial[i];
                let spread = 2.0 * self.dropped[i] * mass + slack;
                (mid - spread, mid + spread)
            })
            .collect();
        let mut uppers: Vec<f64> = bounds.iter().map(|b| b.1).collect();
        let kth = if self.k < n {
            *uppers.select_nth_unstable_by(self.k - 1, f64::total_cmp).1
        } else {
            f64::INFINITY
        };
        bounds
            .iter()
            .enumerate()
            .filter(|(_, b)| b.0 <= kth)
            .map(|(i, _)| {
                let b = &self.beliefs[i];
                (own + self.norms[i] - 2.0 * sparse_dot(support, b), i)
            })
            .collect()
    }
}

/// The inverted index of support beliefs and each one's largest left-out
/// entry (see [`BeliefKnn::euclidean_candidates`]).
fn inverted_index(beliefs: &[Vec<f64>]) -> (Vec<Vec<(u32, f64)>>, Vec<f64>) {
    if beliefs.len() < INDEX_MIN_POINTS || beliefs.len() > u32::MAX as usize {
        return (Vec::new(), Vec::new());
    }
    let mut index = vec![Vec::new(); beliefs[0].len()];
    let mut dropped = vec![0.0f64; beliefs.len()];
    for (i, b) in beliefs.iter().enumerate() {
        for (s, &r) in b.iter().enumerate() {
            if r.abs() >= INDEX_FLOOR {
                index[s].push((i as u32, r));
            } else {
                dropped[i] = dropped[i].max(r.abs());
            }
        }
    }
    (index, dropped)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `a · b` for `a` given by its non-zero entries `(index, value)`.
fn sparse_dot(a: &[(usize, f64)], b: &[f64]) -> f64 {
    a.iter().map(|&(s, x)| x * b[s]).sum()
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
        let belief = self.reconstructed_query(x);
        let w = 1.0 / self.k as f64;
        out.extend(self.nearest(&belief).into_iter().map(|i| (i, w)));
    }

    fn nearest_point(&self, x: &[f64]) -> usize {
        let belief = self.reconstructed_query(x);
        self.nearest(&belief)[0]
    }
}

/// The support of a [`BeliefKnn`] seen in belief space: its points are the
/// reconstructed support beliefs (|S| coordinates) and a query is a belief,
/// matched with its k nearest support beliefs directly (no compression).
/// What the plan is built on (see [`crate::solve`]).
pub(crate) struct BeliefSpace<'a>(pub(crate) &'a BeliefKnn);

impl Averager for BeliefSpace<'_> {
    fn n_points(&self) -> usize {
        self.0.points.len()
    }

    fn dim(&self) -> usize {
        self.0.beliefs[0].len()
    }

    fn point(&self, i: usize) -> &[f64] {
        &self.0.beliefs[i]
    }

    fn weights(&self, x: &[f64], out: &mut Vec<(usize, f64)>) {
        out.clear();
        let w = 1.0 / self.0.k as f64;
        out.extend(self.0.nearest(x).into_iter().map(|i| (i, w)));
    }

    fn nearest_point(&self, x: &[f64]) -> usize {
        self.0.nearest(x)[0]
    }
}

/// One-step lookahead on V from the exact belief, valuing each exact
/// posterior through [`BeliefKnn::value_of_belief`]:
///
/// `a* = argmax_a  R(b,a) + γ Σ_z p(z|b_a) V(b'_{a,z})`  (+ the reset term),
///
/// the lookahead of [`crate::CompressedController`] with the posterior's
/// nearest support beliefs found from the posterior itself rather than from
/// the reconstruction of its compression (the same up to the compression's
/// error, and no projection per successor: several times faster). Ties go
/// to the lowest action; an action whose model fails is skipped and
/// counted; if all fail, action 0 is taken (counted as a fallback).
///
/// With [`BeliefLookahead::with_upper_bound`] each posterior's value is
/// capped by an upper bound U on V*, `min(V(b'), U(b'))`: where the nearest
/// support belief is more certain than b' and promises more than any policy
/// can get from b', the bound is nearer to V*(b') than the promise. With
/// [`BeliefLookahead::with_residual`] as well, the posterior's value is
/// `min(U(b') + V_nn − U(r_nn), U(b'))` ([`crate::CapRule::Residual`]):
/// the neighbour lends its residual below the bound, not its value.
pub struct BeliefLookahead<'a, 'm, M: GenerativeModel, C> {
    mdp: &'a BeliefMdp<'m, M, C>,
    averager: &'a BeliefKnn,
    values: &'a [f64],
    upper: Option<Arc<QFunction>>,
    /// `V_j − U(r_j)` at each support point, under the residual rule.
    residuals: Option<Arc<[f64]>>,
    /// A lower bound on V* every posterior's value is raised to.
    floor: f64,
    counts: Arc<[AtomicUsize; 2]>,
}

impl<M: GenerativeModel, C> Clone for BeliefLookahead<'_, '_, M, C> {
    fn clone(&self) -> Self {
        Self {
            mdp: self.mdp,
            averager: self.averager,
            values: self.values,
            upper: self.upper.clone(),
            residuals: self.residuals.clone(),
            floor: self.floor,
            counts: Arc::clone(&self.counts),
        }
    }
}

impl<'a, 'm, M: GenerativeModel<Visible = ()>, C: Compressor> BeliefLookahead<'a, 'm, M, C> {
    /// A controller greedy on `values` (one per support point of `averager`).
    ///
    /// # Errors
    /// [`BeliefMdpError::SizeMismatch`] when `values` is not one per support
    /// point, or the support beliefs are not over the model's hidden states.
    pub fn new(
        mdp: &'a BeliefMdp<'m, M, C>,
        averager: &'a BeliefKnn,
        values: &'a [f64],
    ) -> Result<Self, BeliefMdpError> {
        BeliefMdpError::check_values(values, averager.n_points())?;
        if averager.beliefs[0].len() != mdp.model().n_hidden() {
            return Err(BeliefMdpError::SizeMismatch {
                what: "support beliefs vs the model's hidden states",
                expected: mdp.model().n_hidden(),
                found: averager.beliefs[0].len(),
            });
        }
        Ok(Self {
            mdp,
            averager,
            values,
            upper: None,
            residuals: None,
            floor: f64::NEG_INFINITY,
            counts: Arc::default(),
        })
    }

    /// Caps every posterior's value by `max_a Σ_s b'(s) Q(s,a)` for `q` an
    /// upper bound on V* (the fast informed bound's Q: QMDP-like cost,
    /// |S|·|A| per posterior).
    ///
    /// # Errors
    /// [`BeliefMdpError::SizeMismatch`] when `q` is not over the model's states.
    pub fn with_upper_bound(mut self, q: QFunction) -> Result<Self, BeliefMdpError> {
        if q.n_states() != self.mdp.model().n_hidden() {
            return Err(BeliefMdpError::SizeMismatch {
                what: "upper bound's states vs the model's hidden states",
                expected: self.mdp.model().n_hidden(),
                found: q.n_states(),
            });
        }
        self.upper = Some(Arc::new(q));
        Ok(self)
    }

    /// Values posteriors by [`crate::CapRule::Residual`]: the bound at the
    /// posterior plus the nearest support points' residuals `V_j − U(r_j)`,
    /// capped by the bound (as [`crate::solve_capped_with`] plans).
    ///
    /// # Errors
    /// [`BeliefMdpError::InvalidParameter`] without an upper bound
    /// ([`BeliefLookahead::with_upper_bound`] first).
    pub fn with_residual(mut self) -> Result<Self, BeliefMdpError> {
        let Some(q) = &self.upper else {
            return Err(BeliefMdpError::InvalidParameter {
                name: "residual",
                reason: "the residual rule needs an upper bound (with_upper_bound first)".into(),
            });
        };
        let residuals: Vec<f64> = self
            .values
            .iter()
            .enumerate()
            .map(|(j, v)| v - q.value(self.averager.belief(j)))
            .collect();
        self.residuals = Some(residuals.into());
        Ok(self)
    }

    /// Raises every posterior's value to at least `floor`, a lower bound
    /// on V* (as [`crate::solve_capped_floored`] plans).
    ///
    /// # Errors
    /// [`BeliefMdpError::InvalidParameter`] for a NaN `floor`.
    pub fn with_floor(mut self, floor: f64) -> Result<Self, BeliefMdpError> {
        if floor.is_nan() {
            return Err(BeliefMdpError::InvalidParameter {
                name: "floor",
                reason: "the value floor is NaN".into(),
            });
        }
        self.floor = floor;
        Ok(self)
    }

    /// V at posterior `b`: the support value capped by the upper bound, or
    /// under the residual rule the bound less the neighbours' residual,
    /// raised to the floor.
    fn posterior_value(&self, b: &[f64]) -> f64 {
        self.capped_value(b).max(self.floor)
    }

    fn capped_value(&self, b: &[f64]) -> f64 {
        match (&self.upper, &self.residuals) {
            (Some(q), Some(d)) => {
                let u = q.value(b);
                (u + self.averager.value_of_belief(b, d)).min(u)
            }
            (Some(q), None) => self
                .averager
                .value_of_belief(b, self.values)
                .min(q.value(b)),
            (None, _) => self.averager.value_of_belief(b, self.values),
        }
    }

    /// Failures and fallbacks so far, over this controller and its clones.
    pub fn failures(&self) -> ControllerFailures {
        ControllerFailures {
            failures: self.counts[0].load(Ordering::Relaxed),
            fallbacks: self.counts[1].load(Ordering::Relaxed),
        }
    }
}

impl<M: GenerativeModel<Visible = ()>, C: Compressor> Controller<()>
    for BeliefLookahead<'_, '_, M, C>
{
    fn act(&mut self, _visible: &(), belief: &[f64], _rng: &mut dyn RngCore) -> usize {
        let gamma = self.mdp.model().discount();
        let mut best: Option<(usize, f64)> = None;
        for a in 0..self.mdp.model().n_actions() {
            match self.mdp.exact_transition(&(), belief, a) {
                Ok(t) => {
                    let future: f64 = t
                        .successors
                        .iter()
                        .map(|s| s.probability * self.posterior_value(&s.coordinates))
                        .sum();
                    let q = t.reward + gamma * future;
                    if q.is_finite() && best.is_none_or(|(_, b)| q > b) {
                        best = Some((a, q));
                    } else if !q.is_finite() {
                        self.counts[0].fetch_add(1, Ordering::Relaxed);
                    }
                }
                Err(_) => {
                    self.counts[0].fetch_add(1, Ordering::Relaxed);
                }
            }
        }
        best.map_or_else(
            || {
                self.counts[1].fetch_add(1, Ordering::Relaxed);
                0
            },
            |(a, _)| a,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A peaked, everywhere-positive belief over `n` states (as an E-PCA
    /// reconstruction is), centred at `c` with width `w`.
    fn peaked(n: usize, c: f64, w: f64) -> Vec<f64> {
        let b: Vec<f64> = (0..n)
            .map(|s| (-((s as f64 - c) / w).powi(2)).exp() + 1e-12)
            .collect();
        let t: f64 = b.iter().sum();
        b.iter().map(|v| v / t).collect()
    }

    /// The plain scan: every support point scored, the k nearest by (score, index).
    fn brute(knn: &BeliefKnn, belief: &[f64]) -> Vec<usize> {
        let own = dot(belief, belief);
        let support: Vec<(usize, f64)> = belief
            .iter()
            .enumerate()
            .filter(|(_, p)| **p != 0.0)
            .map(|(s, &p)| (s, p))
            .collect();
        let mut scored: Vec<(f64, usize)> = knn
            .beliefs
            .iter()
            .zip(&knn.norms)
            .enumerate()
            .map(|(i, (b, &n))| (own + n - 2.0 * sparse_dot(&support, b), i))
            .collect();
        scored.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        scored.into_iter().take(knn.k).map(|(_, i)| i).collect()
    }

    #[test]
    fn the_indexed_search_finds_the_plain_scans_neighbours_ties_included() {
        let n = 300;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut points: Vec<Vec<f64>> = (0..150)
            .map(|_| {
                peaked(
                    n,
                    rng.random_range(0.0..n as f64),
                    rng.random_range(0.5..40.0),
                )
            })
            .collect();
        // Exact duplicates: ties must go to the lower index, as the scan's.
        points.push(points[3].clone());
        points.push(points[77].clone());
        for k in [1, 3] {
            let identity: Arc<Reconstruct> = Arc::new(|x: &[f64]| Ok(x.to_vec()));
            let knn = BeliefKnn::over(n, points.clone(), k, identity).unwrap();
            assert!(!knn.index.is_empty(), "the index is built for 152 points");
            let mut queries: Vec<Vec<f64>> = (0..200)
                .map(|_| {
                    let mut b = peaked(
                        n,
                        rng.random_range(0.0..n as f64),
                        rng.random_range(0.3..60.0),
                    );
                    // Sparse like an exact posterior: most entries exactly zero.
                    b.iter_mut().filter(|p| **p < 1e-4).for_each(|p| *p = 0.0);
                    b
                })
                .collect();
            queries.push(points[3].clone());
            queries.push(points[77].clone());
            for q in &queries {
                assert_eq!(knn.nearest(q), brute(&knn, q));
            }
        }
    }
}
