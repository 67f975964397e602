//! Value iteration on the tabular MDP (eq. 30, Table 2 step 4).

use crate::FviError;
use crate::averager::check_values;
use crate::bellman::check_gamma;
use crate::tabular::TabularMdp;
use crate::unbounded::{Divergence, Predecessors, Window, certify};

/// The first iteration at which γ = 1 runs look for divergence; later checks
/// come at twice the previous one.
const FIRST_DIVERGENCE_CHECK: usize = 16;

/// Settings of [`value_iteration`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ViParams {
    /// The discount γ ∈ [0, 1]; the paper's problems use γ = 1.
    pub gamma: f64,
    /// Stop when the max-norm Bellman residual `‖V^t − V^{t−1}‖∞` is at most
    /// this (default 1e-9). Table 2 stops when nothing changes, i.e. 0.
    pub tolerance: f64,
    /// Stop after this many backups (default 100,000).
    pub max_iterations: usize,
}

impl ViParams {
    /// Parameters with discount `gamma` and the default tolerance and cap.
    pub fn new(gamma: f64) -> Self {
        Self {
            gamma,
            tolerance: 1e-9,
            max_iterations: 100_000,
        }
    }

    /// Sets [`ViParams::tolerance`].
    pub fn tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// Sets [`ViParams::max_iterations`].
    pub fn max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }

    fn check(&self) -> Result<(), FviError> {
        check_gamma(self.gamma)?;
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(FviError::InvalidParameter {
                name: "tolerance",
                value: self.tolerance.to_string(),
                reason: "must be a finite number >= 0",
            });
        }
        if self.max_iterations == 0 {
            return Err(FviError::InvalidParameter {
                name: "max_iterations",
                value: "0".to_string(),
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// Why value iteration stopped.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum StopReason {
    /// The Bellman residual reached the tolerance.
    Converged,
    /// The iteration cap was reached first (slow convergence, or values that
    /// oscillate without diverging).
    MaxIterations,
    /// γ = 1 and the values provably run off to ±∞ on `states` (see the
    /// certificate in the crate documentation); the returned values are the
    /// last iterate and mean nothing.
    Unbounded {
        /// Which way they run off.
        direction: Divergence,
        /// The certified states, sorted.
        states: Vec<usize>,
    },
}

/// How many certified states [`StopReason`]'s `Display` names before it
/// only counts the rest (a message must stay short on 10⁴ states).
const SHOWN_STATES: usize = 8;

impl std::fmt::Display for StopReason {
    /// One line: `converged`, `the iteration cap`, or the divergence with
    /// the number of certified states and the first few of them.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Converged => f.write_str("converged"),
            Self::MaxIterations => f.write_str("the iteration cap"),
            Self::Unbounded { direction, states } => {
                let way = match direction {
                    Divergence::PlusInfinity => "+∞",
                    Divergence::MinusInfinity => "-∞",
                };
                let shown: Vec<String> = states
                    .iter()
                    .take(SHOWN_STATES)
                    .map(usize::to_string)
                    .collect();
                let more = if states.len() > SHOWN_STATES {
                    ", …"
                } else {
                    ""
                };
                write!(
                    f,
                    "values running off to {way} on {} states ({}{more})",
                    states.len(),
                    shown.join(", ")
                )
            }
        }
    }
}

/// What value iteration did.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ViInfo {
    /// Backups performed.
    pub iterations: usize,
    /// The last max-norm Bellman residual `‖V^t − V^{t−1}‖∞`.
    pub residual: f64,
    /// Why it stopped.
    pub stop: StopReason,
    /// For γ < 1, `γ/(1 − γ) · residual`, a bound on `‖V^t − V*‖∞` where V*
    /// is the tabular MDP's optimal value; `None` for γ = 1.
    pub error_bound: Option<f64>,
}

impl ViInfo {
    /// What to try when a run that had to converge did not, for error
    /// messages: with γ = 1 ([`Self::error_bound`] `None`) every policy must
    /// reach a terminal outcome; with γ < 1 the run only needs more
    /// iterations or a looser tolerance.
    pub fn not_converged_hint(&self) -> &'static str {
        match (&self.stop, self.error_bound) {
            (StopReason::Unbounded { .. }, _) | (_, None) => {
                "with discount 1 every policy must reach a reset or terminal state, \
                 so check that the goal is reachable"
            }
            (_, Some(_)) => {
                "with a discount below 1 value iteration converges at rate γ: \
                 raise the iteration cap or loosen the tolerance"
            }
        }
    }
}

/// Values at the support points and what it took to get them.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ViSolution {
    /// V(b̃*_i), one per state.
    pub values: Vec<f64>,
    /// How the run went.
    pub info: ViInfo,
}

/// Value iteration (eq. 30) from `V^0 = 0`, as in Table 2 step 4.
///
/// # Errors
/// See [`value_iteration_from`].
pub fn value_iteration(mdp: &TabularMdp, params: &ViParams) -> Result<ViSolution, FviError> {
    value_iteration_from(mdp, params, vec![0.0; mdp.n_states()], |_, _| {})
}

/// Value iteration (eq. 30) from `initial`, calling `observer(t, residual)`
/// after every backup `t`.
///
/// Each backup is synchronous (`V^t` from `V^{t−1}` only, as in eq. 30),
/// computed in parallel over states; every value is computed by one thread
/// in a fixed order and the residual is a maximum, so results are the same
/// bit for bit whatever the number of threads.
///
/// With γ = 1 the run also checks, at iterations 16, 32, 64, …, for a
/// certificate that the values diverge (module `unbounded` in the sources,
/// summarised in the crate documentation) and stops with
/// [`StopReason::Unbounded`] when it finds one.
///
/// # Errors
/// γ outside [0, 1], a negative or non-finite tolerance, `max_iterations = 0`,
/// or `initial` not one finite number per state.
pub fn value_iteration_from(
    mdp: &TabularMdp,
    params: &ViParams,
    initial: Vec<f64>,
    mut observer: impl FnMut(usize, f64),
) -> Result<ViSolution, FviError> {
    params.check()?;
    check_values(&initial, mdp.n_states())?;
    let gamma = params.gamma;
    let n = mdp.n_states();
    let n_actions = mdp.n_actions();
    let undiscounted = gamma == 1.0;
    let mut values = initial;
    let mut next = vec![0.0; n];
    let mut actions = vec![0; n];
    let mut window_start = values.clone();
    let mut window_begin = 0;
    let mut greedy = vec![false; if undiscounted { n * n_actions } else { 0 }];
    let mut preds = None;
    let mut next_check = FIRST_DIVERGENCE_CHECK;
    let mut residual = f64::INFINITY;
    let finish = |values, iterations, residual, stop| {
        let error_bound = (gamma < 1.0).then(|| gamma / (1.0 - gamma) * residual);
        Ok(ViSolution {
            values,
            info: ViInfo {
                iterations,
                residual,
                stop,
                error_bound,
            },
        })
    };
    for t in 1..=params.max_iterations {
        residual = mdp.backup_unchecked(gamma, &values, &mut next, &mut actions);
        std::mem::swap(&mut values, &mut next);
        observer(t, residual);
        if residual <= params.tolerance {
            return finish(values, t, residual, StopReason::Converged);
        }
        if !undiscounted {
            continue;
        }
        for (i, &a) in actions.iter().enumerate() {
            greedy[i * n_actions + a] = true;
        }
        if t == next_check {
            let preds = preds.get_or_insert_with(|| Predecessors::new(mdp));
            let window = Window {
                start: &window_start,
                end: &values,
                greedy: &greedy,
                length: t - window_begin,
            };
            for direction in [Divergence::PlusInfinity, Divergence::MinusInfinity] {
                let states = certify(mdp, preds, &window, params.tolerance, direction);
                if !states.is_empty() {
                    let stop = StopReason::Unbounded { direction, states };
                    return finish(values, t, residual, stop);
                }
            }
            window_start.copy_from_slice(&values);
            window_begin = t;
            greedy.iter_mut().for_each(|g| *g = false);
            next_check *= 2;
        }
    }
    finish(
        values,
        params.max_iterations,
        residual,
        StopReason::MaxIterations,
    )
}
