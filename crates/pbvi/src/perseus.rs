//! Perseus (Spaan & Vlassis 2005, "Perseus: randomized point-based value
//! iteration for POMDPs", JAIR 24) with a sawtooth upper bound, anytime.
//!
//! Each iteration:
//! 1. one upper-bound trial from b₀ (as in HSVI, Smith & Simmons 2004): it
//!    follows the action of best upper value and the observation of largest
//!    weighted gap, while the gap exceeds `ε γ^{−t}` with
//!    `ε = max(target gap, κ gap(b₀))`, then backs the upper bound up along
//!    the path in reverse. κ = [`TRIAL_FRACTION`]. The beliefs visited
//!    become upper points (the sawtooth's) and join the lower bound's set;
//! 2. one Perseus stage over the belief set: points still not improved are
//!    backed up in batches drawn at random, until every point's value is at
//!    least its old one (b₀ is always in the first batch).
//!
//! Backups within a batch run in parallel with rayon;
//! their results are combined in index order and the random draws come from
//! one seeded ChaCha8 stream, so a run is bit-identical whatever the thread
//! count. Stopping on the iteration cap (the default) or on a gap target is
//! deterministic; a time limit makes the result depend on the machine's
//! speed and load.

use std::time::{Duration, Instant};

use belief_filter::{CollectParams, Controller, collect_episodes};
use pomdp_model::Pomdp;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::alpha::{AlphaPolicy, AlphaVectors, Belief};
use crate::backup::{
    ByState, Scratch, lower_backup, lower_backup_pair, lower_lookahead, successors, upper_backup,
};
use crate::beliefs::{BeliefPoints, collect};
use crate::bounds::fast_informed_q;
use crate::episode::bellman_step;
use crate::sawtooth::SawtoothBound;
use crate::{BoundsParams, PbviError, ends_episode};

/// κ of the trial's depth rule: a trial aims at a gap of κ·gap(b₀) at b₀.
pub const TRIAL_FRACTION: f64 = 0.5;

/// Perseus parameters. Build with `PerseusParams::default()` and the fields.
#[derive(Debug, Clone, PartialEq)]
pub struct PerseusParams {
    /// Steps of random exploration that collect the belief set (default 1,000).
    pub belief_steps: usize,
    /// Beliefs added to the set after b₀ and the random ones (default none),
    /// e.g. those a heuristic controller meets, where random exploration
    /// seldom goes. Each must be a distribution over the model's states.
    pub extra_beliefs: Vec<Vec<f64>>,
    /// Episodes of other controllers (default none): each the beliefs it
    /// met, in order, filtered exactly on this model. They join the belief
    /// set, and before iteration 1 both bounds are backed up along every
    /// episode in reverse, `trajectory_sweeps` times: a good controller's
    /// episodes carry its values back to b₀ in one pass, where a Perseus
    /// stage lengthens the plans by one step (with γ = 1 a plan of a
    /// hundred steps would need a hundred stages). Each must be a
    /// distribution over the model's states.
    pub trajectories: Vec<Vec<Vec<f64>>>,
    /// Reverse passes along `trajectories` before iteration 1 (default 2).
    pub trajectory_sweeps: usize,
    /// Whether the reverse passes along `trajectories` also back the upper
    /// bound up (their beliefs becoming sawtooth points; default true).
    pub trajectory_upper: bool,
    /// Seed of the ChaCha8 stream for exploration and backup order (default 0).
    pub seed: u64,
    /// Iteration cap (default 100): the deterministic stop.
    pub max_iterations: usize,
    /// Stop once UB(b₀) − LB(b₀) is at most this (default none).
    pub target_gap: Option<f64>,
    /// Stop after the first iteration that ends past this wall-clock
    /// budget (default none). Results then depend on the machine's speed.
    pub time_limit: Option<Duration>,
    /// Backups drawn and run in parallel at once in a Perseus stage
    /// (default 8). Part of the algorithm, not of the machine: results
    /// depend on it, not on the thread count.
    pub batch: usize,
    /// Longest upper-bound trial (default 200 steps).
    pub max_depth: usize,
    /// Tolerance and cap of the fast informed bound and the blind policies.
    pub bounds: BoundsParams,
    /// How an upper-bound trial picks the next observation (default
    /// [`TrialRule::Largest`], HSVI's rule).
    pub trial_rule: TrialRule,
    /// Every this many iterations (default 0: never) the belief set grows by
    /// the beliefs met by the current lower bound's policy: `expand_steps`
    /// steps from b₀, ε-greedy with `expand_epsilon`, episodes restarting at
    /// an episode end (a reset) and after `max_depth` steps. Random
    /// exploration seldom goes where a good policy goes on long episodic
    /// problems (the Wean corridor); this does.
    pub expand_every: usize,
    /// Steps of each expansion (default 1,000).
    pub expand_steps: usize,
    /// Probability of a uniformly random action in an expansion (default 0.1).
    pub expand_epsilon: f64,
    /// Whether each trial also backs the lower bound up along its path in
    /// reverse, as HSVI does (default false: Perseus's stage alone). With
    /// γ = 1 a Perseus stage lengthens the plans by one step, so a plan of
    /// a hundred steps needs a hundred iterations; a trial's reverse pass
    /// carries values back along its whole path at once.
    pub trial_lower_backups: bool,
    /// A trial also ends at a node whose weighted gap γ^t P(z₁..z_t) gap(b_t)
    /// is below this fraction of gap(b₀) (default 0: HSVI's rule alone).
    /// With γ = 1 HSVI's depth rule `gap(b_t) ≤ ε γ^{−t}` does not tighten
    /// with depth, so without this every trial runs to `max_depth`
    /// (docs/wean.md, "Why Perseus did not converge").
    pub trial_cutoff: f64,
    /// How the alpha vectors are stored (default [`AlphaStorage::Auto`]).
    pub alpha_storage: AlphaStorage,
    /// Steps of the sparse vectors' domain (default 1): a backup at b is
    /// computed on supp b and the states within this many steps of it under
    /// any action. Ignored by dense vectors. A reach at least the model's
    /// diameter stores every reachable state, and then the results are the
    /// dense ones (tested to equality).
    pub sparse_reach: usize,
    /// Memory budget of the alpha vectors in bytes (default none). Checked
    /// before anything is allocated for them (the planned size for the
    /// belief set collected, [`PbviError::MemoryBudget`] if over) and after
    /// every iteration (the run stops with [`StopReason::MemoryLimit`]
    /// before a stage could pass it).
    pub max_memory: Option<usize>,
}

/// Dense or sparse alpha vectors ([`AlphaVectors`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum AlphaStorage {
    /// Sparse when |S| > [`SPARSE_ABOVE`] or when the dense plan exceeds
    /// `max_memory`; dense otherwise.
    #[default]
    Auto,
    /// |S| values per vector.
    Dense,
    /// Values on the states within `sparse_reach` steps of the backed-up
    /// belief's support, and elsewhere a floor proven below the plan's value
    /// (`backup::sparse_lower_backup`), with γ < 1 and with γ = 1.
    Sparse,
}

/// Above this many states [`AlphaStorage::Auto`] stores vectors sparsely
/// (a dense vector is then 160 KB or more; a backup's sparse domain is
/// usually a small part of the states on models this large, as on the
/// people problem's 678,780 product states).
pub const SPARSE_ABOVE: usize = 20_000;

/// How an upper-bound trial chooses the observation to follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum TrialRule {
    /// The successor of largest weighted excess gap (HSVI). Deterministic:
    /// with γ = 1 the excess threshold does not grow with depth, so while
    /// the lower bound stays loose every trial can follow the same path to
    /// `max_depth`, and off-path successors keep the fast informed bound.
    #[default]
    Largest,
    /// A successor drawn with probability proportional to its positive
    /// weighted excess gap (from the run's seeded stream), so successive
    /// trials spread over the belief tree.
    Sampled,
}

impl Default for PerseusParams {
    fn default() -> Self {
        Self {
            belief_steps: 1000,
            extra_beliefs: Vec::new(),
            trajectories: Vec::new(),
            trajectory_sweeps: 2,
            trajectory_upper: true,
            seed: 0,
            max_iterations: 100,
            target_gap: None,
            time_limit: None,
            batch: 8,
            max_depth: 200,
            bounds: BoundsParams::default(),
            trial_rule: TrialRule::Largest,
            expand_every: 0,
            expand_steps: 1000,
            expand_epsilon: 0.1,
            trial_lower_backups: false,
            trial_cutoff: 0.0,
            alpha_storage: AlphaStorage::Auto,
            sparse_reach: 1,
            max_memory: None,
        }
    }
}

impl PerseusParams {
    /// Returns the parameters if every one is in range.
    ///
    /// # Errors
    /// [`PbviError::InvalidParameter`] naming the first field out of range.
    pub fn check(self) -> Result<Self, PbviError> {
        let bad = |name, reason: String| Err(PbviError::InvalidParameter { name, reason });
        if self.max_iterations == 0 {
            return bad("max_iterations", "at least one iteration is needed".into());
        }
        if self.batch == 0 {
            return bad("batch", "at least one backup per batch is needed".into());
        }
        if let Some(g) = self.target_gap
            && !(g.is_finite() && g >= 0.0)
        {
            return bad(
                "target_gap",
                format!("must be a finite number >= 0 (got {g})"),
            );
        }
        if !(self.trial_cutoff.is_finite() && self.trial_cutoff >= 0.0) {
            return bad(
                "trial_cutoff",
                format!("must be a finite number >= 0 (got {})", self.trial_cutoff),
            );
        }
        if !(0.0..=1.0).contains(&self.expand_epsilon) {
            return bad(
                "expand_epsilon",
                format!(
                    "must be a probability in [0, 1] (got {})",
                    self.expand_epsilon
                ),
            );
        }
        self.bounds.check()?;
        Ok(self)
    }
}

/// Why [`solve`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum StopReason {
    /// UB(b₀) − LB(b₀) reached the target gap.
    GapReached,
    /// The iteration cap was reached.
    IterationLimit,
    /// The time limit passed.
    TimeLimit,
    /// The next stage could pass the memory budget (`max_memory`).
    MemoryLimit,
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::GapReached => "gap target reached",
            Self::IterationLimit => "iteration limit",
            Self::TimeLimit => "time limit",
            Self::MemoryLimit => "memory limit",
        })
    }
}

/// The bounds at b₀ after one iteration (iteration 0: the initial bounds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterationRecord {
    /// Iteration number.
    pub iteration: usize,
    /// Wall-clock seconds since the start (bound computation included).
    pub seconds: f64,
    /// Alpha-vector backups so far.
    pub lower_backups: usize,
    /// Upper-bound backups so far.
    pub upper_backups: usize,
    /// Alpha vectors in the lower bound.
    pub n_alpha: usize,
    /// Belief points of the lower bound.
    pub n_beliefs: usize,
    /// Points of the sawtooth upper bound.
    pub n_upper_points: usize,
    /// LB(b₀).
    pub lower: f64,
    /// UB(b₀).
    pub upper: f64,
}

impl IterationRecord {
    /// UB(b₀) − LB(b₀).
    pub fn gap(&self) -> f64 {
        self.upper - self.lower
    }
}

/// What [`solve`] reports beside the solution.
#[derive(Debug, Clone, PartialEq)]
pub struct PerseusInfo {
    /// One record per iteration, iteration 0 first.
    pub history: Vec<IterationRecord>,
    /// Why it stopped.
    pub stop: StopReason,
}

impl PerseusInfo {
    /// The last record.
    ///
    /// # Panics
    /// Never for an info that [`solve`] returned (its history always holds
    /// iteration 0); only for one built by hand with an empty history.
    pub fn last(&self) -> &IterationRecord {
        self.history.last().expect("the history has iteration 0")
    }
}

/// Both bounds of the optimal value function.
#[derive(Debug, Clone, PartialEq)]
pub struct PerseusSolution {
    /// The lower bound (and policy).
    pub lower: AlphaVectors,
    /// The upper bound.
    pub upper: SawtoothBound,
}

impl PerseusSolution {
    /// LB(b) = max_k α_k · b.
    pub fn lower_bound(&self, belief: &[f64]) -> f64 {
        self.lower.value(belief)
    }
    /// UB(b), the sawtooth bound.
    pub fn upper_bound(&self, belief: &[f64]) -> f64 {
        self.upper.value(&Belief::new(belief.to_vec()))
    }
    /// The lower bound's greedy policy, a `belief_filter::Controller`.
    pub fn policy(&self) -> AlphaPolicy {
        self.lower.policy()
    }

    /// The one-step lookahead on the lower bound,
    /// `argmax_a [R(b,a) + γ Σ_z p(z|b,a) LB(τ(b,a,z))]`, a
    /// `belief_filter::Controller` on `pomdp` (the model solved).
    ///
    /// The greedy policy ([`PerseusSolution::policy`]) takes the first
    /// action of the best vector's plan, but the next step's best vector
    /// need not continue that plan: Perseus keeps only vectors that are best
    /// at some belief point, so the plan's continuation may be gone. With
    /// γ = 1 the greedy policy can then put off ending the episode for ever
    /// (measured on the Wean corridor: docs/wean.md). The lookahead
    /// compares the actions by the bound itself, at the cost of |A| filter
    /// predictions and |A|·|Z| bound evaluations per step.
    pub fn lookahead_policy<'a>(&self, pomdp: &'a Pomdp) -> LookaheadPolicy<'a> {
        LookaheadPolicy {
            pomdp,
            by_state: std::sync::Arc::new(ByState::new(pomdp, &self.lower)),
            scratch: Scratch::default(),
        }
    }
}

/// The one-step lookahead on Perseus's lower bound
/// ([`PerseusSolution::lookahead_policy`]).
#[derive(Debug, Clone)]
pub struct LookaheadPolicy<'a> {
    pomdp: &'a Pomdp,
    by_state: std::sync::Arc<ByState>,
    scratch: Scratch,
}

impl Controller<()> for LookaheadPolicy<'_> {
    fn act(&mut self, _: &(), belief: &[f64], _: &mut dyn rand::RngCore) -> usize {
        let b = Belief::new(belief.to_vec());
        lower_lookahead(self.pomdp, &self.by_state, &b, &mut self.scratch).1
    }
}

/// Runs Perseus on `pomdp`.
///
/// # Errors
/// As [`solve_with_progress`].
pub fn solve(
    pomdp: &Pomdp,
    params: &PerseusParams,
) -> Result<(PerseusSolution, PerseusInfo), PbviError> {
    solve_with_progress(pomdp, params, |_| {})
}

/// [`solve`], calling `progress` after every iteration (iteration 0 too),
/// e.g. to print an anytime table.
///
/// # Errors
/// [`PbviError::InvalidParameter`] for parameters out of range (an extra
/// belief that is not a distribution included), the errors of the fast
/// informed bound ([`crate::bounds::fast_informed_q`]) and of belief
/// collection, and [`PbviError::NoInitialLowerBound`] when no blind policy
/// gives a finite lower bound.
pub fn solve_with_progress(
    pomdp: &Pomdp,
    params: &PerseusParams,
    mut progress: impl FnMut(&IterationRecord),
) -> Result<(PerseusSolution, PerseusInfo), PbviError> {
    let params = params.clone().check()?;
    let start = Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(params.seed);
    let (fib, _) = fast_informed_q(pomdp, &params.bounds)?;
    let mut beliefs = collect(pomdp, params.belief_steps, &mut rng)?;
    let check = |what: &'static str, k: usize, b: &[f64]| {
        let total: f64 = b.iter().sum();
        if b.len() != pomdp.n_states()
            || b.iter().any(|p| !(p.is_finite() && *p >= 0.0))
            || (total - 1.0).abs() > 1e-6
        {
            return Err(PbviError::InvalidParameter {
                name: what,
                reason: format!(
                    "belief {k} is not a distribution over the {} states (length {}, sum {total})",
                    pomdp.n_states(),
                    b.len()
                ),
            });
        }
        Ok(())
    };
    for (k, b) in params.extra_beliefs.iter().enumerate() {
        check("extra_beliefs", k, b)?;
        beliefs.insert(Belief::new(b.clone()));
    }
    // Each trajectory as indices into the belief set.
    let mut trajectories = Vec::with_capacity(params.trajectories.len());
    let mut k = 0;
    for episode in &params.trajectories {
        let mut path = Vec::with_capacity(episode.len());
        for b in episode {
            check("trajectories", k, b)?;
            k += 1;
            path.push(beliefs.insert(Belief::new(b.clone())).0);
        }
        trajectories.push(path);
    }
    let sparse = plan_storage(pomdp, &params, &beliefs)?;
    let blind = blind_lower_bound(pomdp, &params.bounds)?;
    let lower = if sparse {
        let mut lower = AlphaVectors::new_sparse(pomdp.n_states());
        for k in 0..blind.len() {
            lower.push(&blind.vector(k), blind.action(k));
        }
        lower
    } else {
        blind
    };
    let mut state = State {
        pomdp,
        lower,
        upper: SawtoothBound::new(fib),
        beliefs,
        upper_points: BeliefPoints::default(),
        lower_backups: 0,
        upper_backups: 0,
    };
    let b0 = state.beliefs.get(0).clone();
    state.add_upper_point(b0);

    for _ in 0..params.trajectory_sweeps {
        for path in &trajectories {
            state.sweep_back(path, &params);
        }
    }

    let mut history = vec![state.record(0, start)];
    progress(&history[0]);
    let mut stop = StopReason::IterationLimit;
    for iteration in 1..=params.max_iterations {
        state.trial(&params, &mut rng);
        state.perseus_stage(&params, &mut rng);
        if params.expand_every > 0 && iteration % params.expand_every == 0 {
            state.expand(&params, &mut rng)?;
        }
        let record = state.record(iteration, start);
        progress(&record);
        history.push(record);
        if params.target_gap.is_some_and(|g| record.gap() <= g) {
            stop = StopReason::GapReached;
            break;
        }
        if params
            .time_limit
            .is_some_and(|limit| start.elapsed() >= limit)
        {
            stop = StopReason::TimeLimit;
            break;
        }
        // A stage holds the old vectors, their by-state copy and the new ones.
        if params
            .max_memory
            .is_some_and(|budget| 3 * state.lower.bytes() > budget)
        {
            stop = StopReason::MemoryLimit;
            break;
        }
    }
    Ok((
        PerseusSolution {
            lower: state.lower,
            upper: state.upper,
        },
        PerseusInfo { history, stop },
    ))
}

/// The solver's working state.
struct State<'a> {
    pomdp: &'a Pomdp,
    lower: AlphaVectors,
    upper: SawtoothBound,
    beliefs: BeliefPoints,
    upper_points: BeliefPoints,
    lower_backups: usize,
    upper_backups: usize,
}

impl State<'_> {
    fn record(&self, iteration: usize, start: Instant) -> IterationRecord {
        let b0 = self.beliefs.get(0);
        IterationRecord {
            iteration,
            seconds: start.elapsed().as_secs_f64(),
            lower_backups: self.lower_backups,
            upper_backups: self.upper_backups,
            n_alpha: self.lower.len(),
            n_beliefs: self.beliefs.len(),
            n_upper_points: self.upper_points.len(),
            lower: self.lower_value(b0),
            upper: self.upper.value(b0),
        }
    }

    fn lower_value(&self, belief: &Belief) -> f64 {
        self.lower
            .best(belief)
            .map_or(f64::NEG_INFINITY, |(_, v)| v)
    }

    /// Adds an upper point (valued by the current bound) unless present.
    fn add_upper_point(&mut self, belief: Belief) -> usize {
        let (i, new) = self.upper_points.insert(belief);
        if new {
            let b = self.upper_points.get(i).clone();
            let v = self.upper.value(&b);
            self.upper.set(i, &b, v);
        }
        i
    }

    /// Backs the upper bound up at point `i`, keeping the smaller value.
    fn upper_update(&mut self, i: usize) -> usize {
        let b = self.upper_points.get(i).clone();
        let (v, a) = upper_backup(self.pomdp, &self.upper, &b);
        self.upper_backups += 1;
        let v = v.min(self.upper.point_value(i));
        self.upper.set(i, &b, v);
        a
    }

    /// Step 1: the upper-bound trial from b₀.
    fn trial(&mut self, params: &PerseusParams, rng: &mut ChaCha8Rng) {
        let gamma = self.pomdp.discount();
        let b0 = self.upper_points.get(0).clone();
        let gap0 = self.upper.value(&b0) - self.lower_value(&b0);
        let epsilon = params.target_gap.unwrap_or(0.0).max(gap0 * TRIAL_FRACTION);
        let mut path = vec![0usize];
        let mut threshold = epsilon;
        // γ^t times the probability of the path's observations so far: the
        // weight of the node's gap in gap(b₀).
        let mut weight = 1.0;
        for _ in 0..params.max_depth {
            let i = *path.last().expect("the path starts at b0");
            let action = self.upper_update(i);
            let b = self.upper_points.get(i).clone();
            let gap = self.upper.value(&b) - self.lower_value(&b);
            if gap <= threshold || weight * gap < params.trial_cutoff * gap0 {
                break;
            }
            // The trial follows the successor of largest weighted excess gap
            // p(z|b,a) (gap(τ) − ε γ^{−(t+1)}), HSVI's rule, and ends where
            // no successor has a positive excess.
            let next_threshold = if gamma > 0.0 {
                threshold / gamma
            } else {
                f64::INFINITY
            };
            let candidates: Vec<(f64, Belief)> = successors(self.pomdp, &b, action)
                .into_iter()
                .map(|(_, u)| {
                    let mass = u.mass();
                    let excess =
                        self.upper.value(&u) - self.lower_value(&u) - mass * next_threshold;
                    (excess, u)
                })
                .filter(|(excess, _)| *excess > 0.0)
                .collect();
            let Some((mass, u)) = pick_successor(candidates, params.trial_rule, rng) else {
                break;
            };
            weight *= gamma * mass;
            let j = self.add_upper_point(u);
            self.beliefs.insert(self.upper_points.get(j).clone());
            path.push(j);
            threshold = next_threshold;
        }
        for &i in path.iter().rev() {
            self.upper_update(i);
            if params.trial_lower_backups {
                let b = self.upper_points.get(i).clone();
                self.lower_update(&b, params.sparse_reach);
            }
        }
    }

    /// Backs both bounds up along `path` (indices into the belief set) in
    /// reverse: the lower bound always, the upper bound (each belief an
    /// upper point) if `params.trajectory_upper`. A new vector is kept where
    /// it raises LB at its belief; with dense vectors the pass keeps its own
    /// vectors apart ([`lower_backup_pair`]), so the by-state copy of the
    /// whole set is built once per pass.
    fn sweep_back(&mut self, path: &[usize], params: &PerseusParams) {
        let dense = !self.lower.is_sparse();
        let base_by_state = dense.then(|| ByState::new(self.pomdp, &self.lower));
        let mut recent = self.lower.empty_like();
        for &i in path.iter().rev() {
            let b = self.beliefs.get(i).clone();
            if params.trajectory_upper {
                let j = self.add_upper_point(b.clone());
                self.upper_update(j);
            }
            match &base_by_state {
                Some(base_by_state) => {
                    let recent_by_state = ByState::new(self.pomdp, &recent);
                    let backup = lower_backup_pair(
                        self.pomdp,
                        (&self.lower, base_by_state),
                        (&recent, &recent_by_state),
                        &b,
                    );
                    self.lower_backups += 1;
                    let current = self
                        .lower_value(&b)
                        .max(recent.best(&b).map_or(f64::NEG_INFINITY, |(_, v)| v));
                    if backup.value > current {
                        backup.push_to(&mut recent);
                    }
                }
                None => self.lower_update(&b, params.sparse_reach),
            }
        }
        for k in 0..recent.len() {
            self.lower.push_from(&recent, k);
        }
    }

    /// Backs the lower bound up at `belief` and keeps the new vector if it
    /// raises LB(belief) (HSVI's lower update along a trial).
    fn lower_update(&mut self, belief: &Belief, reach: usize) {
        let by_state = ByState::new(self.pomdp, &self.lower);
        let backup = lower_backup(self.pomdp, &self.lower, &by_state, belief, reach);
        self.lower_backups += 1;
        if backup.value > self.lower_value(belief) {
            backup.push_to(&mut self.lower);
        }
    }

    /// Step 3 (every `expand_every` iterations): the beliefs of the lower
    /// bound's ε-greedy policy join the belief set.
    fn expand(&mut self, params: &PerseusParams, rng: &mut ChaCha8Rng) -> Result<(), PbviError> {
        let mut controller = EpsilonGreedy {
            policy: self.lower.policy(),
            epsilon: params.expand_epsilon,
            n_actions: self.pomdp.n_actions(),
        };
        let collect = CollectParams::new(params.expand_steps).horizon(params.max_depth.max(1));
        let (set, _) = collect_episodes(self.pomdp, &mut controller, &collect, rng)?;
        for j in 0..set.len() {
            self.beliefs.insert(Belief::new(set.belief(j).to_vec()));
        }
        Ok(())
    }

    /// Step 2: one Perseus stage (Spaan & Vlassis 2005, section 3).
    fn perseus_stage(&mut self, params: &PerseusParams, rng: &mut ChaCha8Rng) {
        let points = self.beliefs.as_slice();
        let lower = &self.lower;
        let old: Vec<(usize, f64)> = points
            .par_iter()
            .map(|b| lower.best(b).expect("the lower bound is never empty"))
            .collect();
        let by_state = ByState::new(self.pomdp, lower);
        let mut next = lower.empty_like();
        let mut kept_old = vec![false; lower.len()];
        let mut values = vec![f64::NEG_INFINITY; points.len()];
        let mut pending: Vec<usize> = (0..points.len()).collect();
        let mut first = true;
        while !pending.is_empty() {
            let mut picked = Vec::with_capacity(params.batch);
            if first {
                // b₀ (index 0) leads the first batch.
                picked.push(pending.remove(0));
                first = false;
            }
            while picked.len() < params.batch && !pending.is_empty() {
                let k = rng.random_range(0..pending.len());
                picked.push(pending.swap_remove(k));
            }
            let backed: Vec<_> = picked
                .par_iter()
                .map(|&i| {
                    lower_backup(
                        self.pomdp,
                        lower,
                        &by_state,
                        &points[i],
                        params.sparse_reach,
                    )
                })
                .collect();
            self.lower_backups += picked.len();
            let added_from = next.len();
            for (&i, backup) in picked.iter().zip(backed) {
                if backup.value >= old[i].1 {
                    backup.push_to(&mut next);
                } else if !kept_old[old[i].0] {
                    kept_old[old[i].0] = true;
                    next.push_from(lower, old[i].0);
                }
            }
            let fresh: Vec<f64> = pending
                .par_iter()
                .map(|&j| {
                    (added_from..next.len())
                        .map(|k| next.dot(k, &points[j]))
                        .fold(values[j], f64::max)
                })
                .collect();
            for (&j, v) in pending.iter().zip(fresh) {
                values[j] = v;
            }
            pending.retain(|&j| values[j] < old[j].1);
        }
        self.lower = next;
    }
}

/// Bytes the alpha vectors of one stage are planned to take: as many
/// vectors as belief points, held three times (the old set, its by-state
/// copy, the new set); a sparse vector holds the mean domain of the points.
pub fn planned_bytes(n_states: usize, n_points: usize, mean_domain: Option<f64>) -> usize {
    let per_vector = match mean_domain {
        None => n_states as f64 * 8.0,
        Some(d) => d * 12.0 + 8.0,
    };
    (3.0 * n_points as f64 * (per_vector + 8.0)).ceil() as usize
}

/// Whether to store vectors sparsely, checked against the memory budget
/// before any vector is allocated.
fn plan_storage(
    pomdp: &Pomdp,
    params: &PerseusParams,
    beliefs: &BeliefPoints,
) -> Result<bool, PbviError> {
    let ns = pomdp.n_states();
    let dense = planned_bytes(ns, beliefs.len(), None);
    let over = |bytes: usize| params.max_memory.is_some_and(|b| bytes > b);
    let sparse = match params.alpha_storage {
        AlphaStorage::Dense => false,
        AlphaStorage::Sparse => true,
        AlphaStorage::Auto => ns > SPARSE_ABOVE || over(dense),
    };
    let planned = if sparse {
        let total: usize = beliefs
            .as_slice()
            .iter()
            .map(|b| crate::backup::domain(pomdp, b, params.sparse_reach).len())
            .sum();
        planned_bytes(ns, beliefs.len(), Some(total as f64 / beliefs.len() as f64))
    } else {
        dense
    };
    if let Some(budget) = params.max_memory
        && planned > budget
    {
        return Err(PbviError::MemoryBudget {
            planned,
            budget,
            sparse,
        });
    }
    Ok(sparse)
}

/// The next belief of a trial among `(weighted excess, successor)` pairs of
/// positive excess, as `rule` says; the successor comes back normalised,
/// after its probability p(z|b,a).
fn pick_successor(
    candidates: Vec<(f64, Belief)>,
    rule: TrialRule,
    rng: &mut ChaCha8Rng,
) -> Option<(f64, Belief)> {
    if candidates.is_empty() {
        return None;
    }
    let k = match rule {
        TrialRule::Largest => {
            let mut best = 0;
            for (k, (excess, _)) in candidates.iter().enumerate() {
                if *excess > candidates[best].0 {
                    best = k;
                }
            }
            best
        }
        TrialRule::Sampled => {
            let total: f64 = candidates.iter().map(|(e, _)| e).sum();
            let mut draw = rng.random::<f64>() * total;
            let mut pick = candidates.len() - 1;
            for (k, (excess, _)) in candidates.iter().enumerate() {
                if draw < *excess {
                    pick = k;
                    break;
                }
                draw -= excess;
            }
            pick
        }
    };
    candidates
        .into_iter()
        .nth(k)
        .map(|(_, u)| (u.mass(), u.normalised()))
}

/// The lower bound's policy with a uniformly random action with probability ε.
struct EpsilonGreedy {
    policy: AlphaPolicy,
    epsilon: f64,
    n_actions: usize,
}

impl Controller<()> for EpsilonGreedy {
    fn act(&mut self, visible: &(), belief: &[f64], rng: &mut dyn rand::RngCore) -> usize {
        if rng.random::<f64>() < self.epsilon {
            rng.random_range(0..self.n_actions)
        } else {
            self.policy.act(visible, belief, rng)
        }
    }
}

/// The initial lower bound: one alpha vector per blind policy (one action
/// forever), `α_a = R(·,a) + γ T_a α_a` with no future after an episode's
/// end, iterated from 0. With γ < 1 the iterate, lowered by the contraction
/// slack `γ/(1−γ)·residual`, is a lower bound whether or not it converged;
/// with γ = 1 an action is kept only if an episode end is reachable under it
/// from every state (then the chain ends with probability 1 and the value
/// is finite) and its values converge.
fn blind_lower_bound(pomdp: &Pomdp, params: &BoundsParams) -> Result<AlphaVectors, PbviError> {
    let (ns, na) = (pomdp.n_states(), pomdp.n_actions());
    let gamma = pomdp.discount();
    let blind: Vec<Option<Vec<f64>>> = (0..na)
        .into_par_iter()
        .map(|a| {
            if gamma >= 1.0 && !always_ends(pomdp, a) {
                return None;
            }
            let mut alpha = vec![0.0; ns];
            let mut residual = f64::INFINITY;
            for _ in 0..params.max_iterations {
                let next = bellman_step(pomdp, a, &alpha);
                residual = alpha
                    .iter()
                    .zip(&next)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                alpha = next;
                if !residual.is_finite() {
                    return None;
                }
                if residual <= params.tolerance {
                    break;
                }
            }
            if gamma < 1.0 {
                let slack = gamma / (1.0 - gamma) * residual;
                alpha.iter_mut().for_each(|v| *v -= slack);
                Some(alpha)
            } else {
                (residual <= params.tolerance).then_some(alpha)
            }
        })
        .collect();
    let mut alphas = AlphaVectors::new(ns);
    for (a, alpha) in blind.into_iter().enumerate() {
        if let Some(alpha) = alpha {
            alphas.push(&alpha, a);
        }
    }
    if alphas.is_empty() {
        return Err(PbviError::NoInitialLowerBound);
    }
    Ok(alphas)
}

/// Whether, repeating `action`, an episode end is reachable from every state.
fn always_ends(pomdp: &Pomdp, action: usize) -> bool {
    let ns = pomdp.n_states();
    let predecessors = pomdp.transition(action).transpose();
    let mut reaches: Vec<bool> = (0..ns).map(|s| ends_episode(pomdp, s, action)).collect();
    let mut stack: Vec<usize> = (0..ns).filter(|&s| reaches[s]).collect();
    while let Some(s) = stack.pop() {
        for &p in predecessors.row(s).0 {
            if !reaches[p as usize] {
                reaches[p as usize] = true;
                stack.push(p as usize);
            }
        }
    }
    reaches.into_iter().all(|r| r)
}
