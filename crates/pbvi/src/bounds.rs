//! Upper bounds on the optimal POMDP value from state-action values:
//! the fully observed MDP value, QMDP and the fast informed bound
//! (Hauskrecht 2000, "Value-function approximations for partially
//! observable Markov decision processes", JAIR 13, section 4.2).
//!
//! Every bound is a [`QFunction`] Q(s,a) computed by Jacobi iteration from
//! Q₀ = 0 over the sparse T and O (nothing |S| × |S| is dense), in parallel
//! over states and bit-identical whatever the thread count:
//!
//! - MDP: `Q(s,a) = R(s,a) + γ Σ_s' T(s'|s,a) max_a' Q(s',a')`; the fully
//!   observed value of a belief is `V_MDP(b) = Σ_s b(s) max_a Q(s,a)`.
//! - QMDP: the same Q, maximised after averaging:
//!   `V_QMDP(b) = max_a Σ_s b(s) Q(s,a)`.
//! - FIB: `Q(s,a) = R(s,a) + γ Σ_z max_a' Σ_s' T(s'|s,a) O(z|s',a) Q(s',a')`,
//!   valued like QMDP.
//!
//! For every belief, `V* ≤ V_FIB ≤ V_QMDP ≤ V_MDP`.
//!
//! Resets follow [`crate::ends_episode`]: with γ = 1 the future after a
//! reset is 0.
//!
//! **Tolerance.** Iteration stops when no Q changes by more than
//! [`BoundsParams::tolerance`] in a sweep. With γ < 1 each operator is a
//! γ-contraction, so the fixed point lies within `γ/(1−γ)·residual` of the
//! last iterate; that slack is added to every Q, and the result is a
//! certified upper bound, not only an approximation of one. With γ = 1 no
//! such bound exists: the values are the episodic values to the tolerance
//! (accurate, not certified), and a problem whose episodes need not end is
//! [`FilterError::NotConverged`](belief_filter::FilterError::NotConverged).
//! The iteration is belief-filter's ([`belief_filter::mdp`]), the one the
//! heuristic controllers' MDP solver runs too.

use belief_filter::mdp::{self, QInfo, QParams, Resets, max_of, q_iteration};
use pomdp_model::Pomdp;

pub use belief_filter::mdp::QFunction;

use crate::{PbviError, ends_episode};

/// Limits of the bound iterations (belief-filter's, shared with the
/// heuristics' MDP solver).
pub type BoundsParams = QParams;

/// How a bound iteration ended.
pub type BoundsInfo = QInfo;

/// The MDP, QMDP and fast informed bounds of one model.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// The fully observed MDP's Q (also QMDP's).
    pub mdp: QFunction,
    /// How the MDP iteration ended.
    pub mdp_info: BoundsInfo,
    /// The fast informed bound's Q.
    pub fib: QFunction,
    /// How the FIB iteration ended.
    pub fib_info: BoundsInfo,
}

impl Bounds {
    /// `V_MDP(b) = Σ_s b(s) max_a Q_MDP(s,a)`.
    pub fn mdp_value(&self, belief: &[f64]) -> f64 {
        self.mdp.fully_observed_value(belief)
    }
    /// `V_QMDP(b) = max_a Σ_s b(s) Q_MDP(s,a)`.
    pub fn qmdp_value(&self, belief: &[f64]) -> f64 {
        self.mdp.value(belief)
    }
    /// `V_FIB(b) = max_a Σ_s b(s) Q_FIB(s,a)`, the tightest of the three.
    pub fn fib_value(&self, belief: &[f64]) -> f64 {
        self.fib.value(belief)
    }
}

/// Computes all three bounds of `pomdp`.
///
/// # Errors
/// As [`mdp_q`] and [`fast_informed_q`].
pub fn upper_bounds(pomdp: &Pomdp, params: &BoundsParams) -> Result<Bounds, PbviError> {
    let (mdp, mdp_info) = mdp_q(pomdp, params)?;
    let (fib, fib_info) = fast_informed_q(pomdp, params)?;
    Ok(Bounds {
        mdp,
        mdp_info,
        fib,
        fib_info,
    })
}

/// The fully observed MDP's optimal Q (the MDP and QMDP bounds):
/// belief-filter's [`mdp_q`](belief_filter::mdp::mdp_q) with the model's
/// discount and the resets of [`crate::ends_episode`].
///
/// # Errors
/// [`PbviError::Filter`] with
/// [`FilterError::InvalidParameter`](belief_filter::FilterError::InvalidParameter)
/// for limits out of range,
/// [`FilterError::NotConverged`](belief_filter::FilterError::NotConverged)
/// when the iteration does not converge.
pub fn mdp_q(pomdp: &Pomdp, params: &BoundsParams) -> Result<(QFunction, BoundsInfo), PbviError> {
    let gamma = pomdp.discount();
    Ok(mdp::mdp_q(
        pomdp,
        gamma,
        Resets::for_discount(gamma),
        params,
    )?)
}

/// The fast informed bound's Q (Hauskrecht 2000, eq. 4.6 there), by
/// belief-filter's [`q_iteration`].
///
/// # Errors
/// As [`mdp_q`].
pub fn fast_informed_q(
    pomdp: &Pomdp,
    params: &BoundsParams,
) -> Result<(QFunction, BoundsInfo), PbviError> {
    let (ns, na, nz) = (pomdp.n_states(), pomdp.n_actions(), pomdp.n_observations());
    let gamma = pomdp.discount();
    let fib = q_iteration(
        ns,
        na,
        gamma,
        params,
        "the fast informed bound",
        |q, s, out| {
            // acc[z * |A| + a'] = Σ_s' T(s'|s,a) O(z|s',a) Q(s',a'), over the
            // observations touched only.
            let mut acc = vec![0.0; nz * na];
            let mut seen = vec![false; nz];
            let mut touched: Vec<usize> = Vec::new();
            for (a, slot) in out.iter_mut().enumerate() {
                let mut future = 0.0;
                if !ends_episode(pomdp, s, a) {
                    let (next, probs) = pomdp.transition(a).row(s);
                    for (&s2, &t) in next.iter().zip(probs) {
                        let s2 = s2 as usize;
                        let (zs, os) = pomdp.observation(a).row(s2);
                        for (&z, &o) in zs.iter().zip(os) {
                            let z = z as usize;
                            let cell = &mut acc[z * na..(z + 1) * na];
                            if !seen[z] {
                                seen[z] = true;
                                touched.push(z);
                            }
                            let w = t * o;
                            for (c, &qv) in cell.iter_mut().zip(&q[s2 * na..(s2 + 1) * na]) {
                                *c += w * qv;
                            }
                        }
                    }
                    touched.sort_unstable();
                    for &z in &touched {
                        let cell = &mut acc[z * na..(z + 1) * na];
                        future += max_of(cell);
                        cell.fill(0.0);
                        seen[z] = false;
                    }
                    touched.clear();
                }
                *slot = pomdp.reward(s, a) + gamma * future;
            }
        },
    )?;
    Ok(fib)
}

#[cfg(test)]
mod tests {
    use super::*;
    use belief_filter::FilterError;
    use pomdp_model::{CsrMatrix, Space};

    /// Tiger (Kaelbling, Littman & Cassandra 1998) with γ = 0.95, from
    /// `fixtures/tiger.pomdp`: states tiger-left, tiger-right; actions
    /// listen, open-left, open-right.
    pub(crate) fn tiger() -> Pomdp {
        let text = include_str!("../../../fixtures/tiger.pomdp");
        pomdp_model::format::read_pomdp_str(text).expect("the fixture parses")
    }

    #[test]
    fn tiger_mdp_values_by_hand() {
        // Fully observed, the best is to open the other door every step:
        // V(s) = 10 / (1 − 0.95) = 200. Listening is worth −1 + 0.95·200 = 189,
        // the wrong door −100 + 190 = 90.
        let (q, info) = mdp_q(&tiger(), &BoundsParams::default()).unwrap();
        let tol = 1e-6;
        assert!(
            (q.state_value(0) - 200.0).abs() < tol,
            "{}",
            q.state_value(0)
        );
        assert!((q.q(0, 0) - 189.0).abs() < tol);
        assert!((q.q(0, 1) - 90.0).abs() < tol);
        assert!((q.q(0, 2) - 200.0).abs() < tol);
        assert!(info.slack >= 0.0 && info.slack < 1e-6);
        // QMDP at b0 = (0.5, 0.5): listen 189, either door (90 + 200)/2 = 145.
        let b0 = [0.5, 0.5];
        assert!((q.value(&b0) - 189.0).abs() < tol);
        assert!((q.fully_observed_value(&b0) - 200.0).abs() < tol);
        // Certified: never below the fixed point.
        assert!(q.state_value(0) >= 200.0);
    }

    #[test]
    fn tiger_fast_informed_bound_by_hand() {
        // FIB for Tiger: let L = Q(tl, listen) = Q(tr, listen) (by symmetry)
        // and D = max door value at a corner. Listening: each observation's
        // max over a' of Σ_s' T O Q(s',a'): from tl, hearing "left" (0.85)
        // weighs state tl, "right" (0.15) too; the max over a' picks the
        // same action for both terms of a one-state sum, so
        // L = −1 + 0.95 (0.85 max_a' Q(tl,a') + 0.15 max_a' Q(tl,a'))
        //   = −1 + 0.95 V(tl). Opening resets to (0.5, 0.5) with an
        // uninformative observation: Q(tl, open-right) = 10 + 0.95 W where
        // W = max_a' (Q(tl,a') + Q(tr,a'))/2 = max(L, (10 − 100)/2 + 0.95 W).
        // With V(tl) = max(L, 10 + 0.95 W): the fixed point has W = L and
        // V = 10 + 0.95 L, L = −1 + 0.95 (10 + 0.95 L) ⇒ L = 8.5 / 0.0975.
        let (q, _) = fast_informed_q(&tiger(), &BoundsParams::default()).unwrap();
        let l = 8.5 / (1.0 - 0.95 * 0.95);
        let tol = 1e-6;
        assert!((q.q(0, 0) - l).abs() < tol, "{} vs {l}", q.q(0, 0));
        assert!((q.q(0, 2) - (10.0 + 0.95 * l)).abs() < tol);
        assert!((q.value(&[0.5, 0.5]) - l).abs() < tol);
    }

    #[test]
    fn fib_below_qmdp_below_mdp_on_tiger_beliefs() {
        let b = upper_bounds(&tiger(), &BoundsParams::default()).unwrap();
        for i in 0..=20 {
            let p = i as f64 / 20.0;
            let belief = [p, 1.0 - p];
            let (f, q, m) = (
                b.fib_value(&belief),
                b.qmdp_value(&belief),
                b.mdp_value(&belief),
            );
            assert!(f <= q + 1e-9 && q <= m + 1e-9, "{p}: {f} {q} {m}");
        }
        // At b0 the bounds differ, so the test above can fail.
        assert!(b.fib_value(&[0.5, 0.5]) < b.qmdp_value(&[0.5, 0.5]) - 1.0);
    }

    /// A chain 0 → 1 → 2, γ = 1: "go" moves right at cost 1, "stop" resets
    /// (ends the episode) with reward 10 at state 2 and 0 elsewhere. One
    /// observation, so FIB = QMDP here.
    #[test]
    fn episodic_values_count_the_steps_to_the_goal() {
        let go = CsrMatrix::from_triplets(3, 3, [(0, 1, 1.0), (1, 2, 1.0), (2, 2, 1.0)]).unwrap();
        let stop = CsrMatrix::from_triplets(3, 3, (0..3).map(|s| (s, 0, 1.0))).unwrap();
        let m = Pomdp::builder(Space::numbered(3), Space::numbered(2), Space::numbered(1))
            .transition(0, go)
            .transition(1, stop)
            .rewards(vec![-1.0, 0.0, -1.0, 0.0, -1.0, 10.0])
            .initial_belief(vec![1.0, 0.0, 0.0])
            .build()
            .unwrap();
        let b = upper_bounds(&m, &BoundsParams::default()).unwrap();
        for (s, v) in [8.0, 9.0, 10.0].into_iter().enumerate() {
            assert_eq!(b.mdp.state_value(s), v);
            assert_eq!(b.fib.state_value(s), v);
        }
        assert_eq!(b.mdp_info.slack, 0.0);
        // Not knowing whether it is at 0 or 2: stopping pays 5, going on
        // 0.5·8 + 0.5·9 = 8.5 under QMDP.
        assert_eq!(b.qmdp_value(&[0.5, 0.0, 0.5]), 8.5);
    }

    #[test]
    fn bad_parameters_are_named() {
        let err = mdp_q(
            &tiger(),
            &BoundsParams {
                tolerance: 0.0,
                ..Default::default()
            },
        )
        .unwrap_err();
        assert!(matches!(
            err,
            PbviError::Filter(FilterError::InvalidParameter {
                name: "tolerance",
                ..
            })
        ));
    }

    #[test]
    fn an_undiscounted_problem_that_never_ends_is_an_error() {
        let m = Pomdp::builder(Space::numbered(2), Space::numbered(1), Space::numbered(1))
            .rewards(vec![1.0, 1.0])
            .initial_belief(vec![0.5, 0.5])
            .build()
            .unwrap();
        let params = BoundsParams {
            max_iterations: 50,
            ..Default::default()
        };
        assert!(matches!(
            fast_informed_q(&m, &params),
            Err(PbviError::Filter(FilterError::NotConverged {
                iterations: 50,
                ..
            }))
        ));
    }
}
