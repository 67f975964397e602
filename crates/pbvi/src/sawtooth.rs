//! The upper bound: sawtooth interpolation (Hauskrecht 2000, section 4.4)
//! between the fast informed bound's corner values and upper values stored
//! at belief points, capped by the fast informed bound itself.
//!
//! With corner values c(s) and a point b_i of value v_i,
//! `UB(b) = min(FIB(b), b·c + min_i φ_i(b) (v_i − b_i·c))`, where
//! `φ_i(b) = min_{s ∈ supp b_i} b(s) / b_i(s)`. Every term is positively
//! homogeneous, so `UB(p·b) = p·UB(b)`: the backups use unnormalised
//! successor beliefs directly.

use crate::QFunction;
use crate::alpha::Belief;

/// One stored point: its support, values there, and `v − b·c` (< 0 when it
/// improves on the corners).
#[derive(Debug, Clone, PartialEq)]
struct Point {
    support: Vec<u32>,
    /// 1 / b_i(s) over the support.
    inverse: Vec<f64>,
    /// The state of largest b_i(s) and 1 / b_i there: φ_i(b) ≤ b(s)/b_i(s)
    /// bounds a point's term cheaply.
    peak: (u32, f64),
    value: f64,
    excess: f64,
}

/// The sawtooth upper bound.
#[derive(Debug, Clone, PartialEq)]
pub struct SawtoothBound {
    fib: QFunction,
    corners: Vec<f64>,
    points: Vec<Point>,
}

impl SawtoothBound {
    /// The bound with no points: the fast informed bound, whose corner
    /// values `max_a Q(s,a)` anchor the interpolation.
    pub fn new(fib: QFunction) -> Self {
        let corners = (0..fib.n_states()).map(|s| fib.state_value(s)).collect();
        Self {
            fib,
            corners,
            points: Vec::new(),
        }
    }

    /// Number of stored points.
    pub fn n_points(&self) -> usize {
        self.points.len()
    }

    /// The stored value of point `i` (as given to [`SawtoothBound::set`]).
    pub fn point_value(&self, i: usize) -> f64 {
        self.points[i].value
    }

    /// Stores point `i` (`i == n_points()` appends) with upper value `value`.
    pub fn set(&mut self, i: usize, belief: &Belief, value: f64) {
        let support = belief.support().to_vec();
        let inverse: Vec<f64> = belief.values().iter().map(|p| 1.0 / p).collect();
        let peak = support
            .iter()
            .zip(&inverse)
            .fold((0, f64::INFINITY), |best, (&s, &inv)| {
                if inv < best.1 { (s, inv) } else { best }
            });
        let excess = value - belief.dot(&self.corners);
        let point = Point {
            support,
            inverse,
            peak,
            value,
            excess,
        };
        if i == self.points.len() {
            self.points.push(point);
        } else {
            self.points[i] = point;
        }
    }

    /// UB at a (possibly unnormalised) belief.
    pub fn value(&self, belief: &Belief) -> f64 {
        let dense = belief.to_dense();
        let mut best_excess = 0.0_f64;
        for p in self.points.iter().filter(|p| p.excess < 0.0) {
            // φ ≤ b(peak)/b_i(peak) and the excess is negative, so the term is
            // at least this: skip the point when that cannot beat the best.
            if dense[p.peak.0 as usize] * p.peak.1 * p.excess >= best_excess {
                continue;
            }
            best_excess = best_excess.min(ratio(p, &dense) * p.excess);
        }
        let sawtooth = belief.dot(&self.corners) + best_excess;
        let fib = (0..self.fib.n_actions())
            .map(|a| {
                belief
                    .iter()
                    .map(|(s, q)| q * self.fib.q(s, a))
                    .sum::<f64>()
            })
            .fold(f64::NEG_INFINITY, f64::max);
        sawtooth.min(fib)
    }
}

/// `φ(b) = min_{s ∈ supp p} b(s) / p(s)` with b dense (0 as soon as b
/// misses a state of p's support).
fn ratio(point: &Point, dense: &[f64]) -> f64 {
    let mut ratio = f64::INFINITY;
    for (&s, &inv) in point.support.iter().zip(&point.inverse) {
        ratio = ratio.min(dense[s as usize] * inv);
        if ratio == 0.0 {
            break;
        }
    }
    ratio
}
