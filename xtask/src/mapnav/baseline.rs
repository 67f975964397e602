//! The point-based baseline of issue 15 on a map scenario's policy problem:
//! Perseus (crate `pbvi`) on the same model, its policy run over the same
//! seeded trials as every other controller. With γ = 1, `at_goal` resets
//! the model and Perseus ends the episode there (`pbvi::ends_episode`),
//! exactly as a trial ends at `at_goal`, so its bounds at b₀ and the
//! achieved mean reward measure the same thing.
//!
//! Perseus's value depends on its belief set. Besides b₀, random steps and
//! E-PCA's training beliefs, it is seeded with the episodes of two good
//! controllers on the same model, filtered exactly, on a seed of their own
//! (not the evaluation trials'): the conventional planner (`ml`, the MDP's
//! action in the most likely state) and the E-PCA controller (the same fit
//! and plan as its row, refitted from the same seed), [`ROLLOUTS`] episodes
//! each. Before iteration 1 both bounds are backed up along every episode
//! in reverse (`PerseusParams::trajectories`), so the good controllers'
//! values reach b₀ at once instead of one step per Perseus stage.
//!
//! Then Perseus runs with four options of `pbvi` that the corridor needs
//! (docs/wean.md, "Why Perseus did not converge"): a trial ends where its
//! node's weighted gap is below 0.1% of gap(b₀) (`trial_cutoff`), each
//! upper-bound trial also backs the lower bound up along its path
//! (`trial_lower_backups`), a trial draws its observations
//! (`TrialRule::Sampled`), and every 5 iterations the beliefs of the lower
//! bound's ε-greedy policy join the set (`expand_every`, `belief_steps`
//! steps). The trials act by the one-step lookahead on the lower bound
//! (`PerseusSolution::lookahead_policy`): the greedy argmax-α policy can
//! put off `at_goal` for ever at γ = 1.

use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use belief_filter::mdp::{Resets, mdp_q};
use belief_filter::{BeliefSet, Controller, GenerativeModel, filter};
use belief_mdp::support::{SupportKind, compress_beliefs};
use belief_mdp::{
    BeliefKnn, BeliefLookahead, BeliefMdp, CapRule, PlanParams, SupportAverager, solve,
    solve_capped_with, support_averager, trial_rng,
};
use epca::Compressor;
use pbvi::{PerseusParams, TrialRule};
use scenarios::heuristics::MlController;
use scenarios::mdp::ValueIteration;
use scenarios::nav::NavProblem;
use scenarios::navigation::{
    Baseline, NavEvaluation, NavPolicy, TrialParams, ValueCap, nav_mdp, run_trials,
};

/// Iterations between two expansions of the belief set by the lower
/// bound's policy.
pub const EXPAND_EVERY: usize = 5;

/// `PerseusParams::trial_cutoff`: a trial ends where its node's weighted
/// gap falls below this fraction of gap(b₀) (with γ = 1 HSVI's depth rule
/// alone runs every trial to `max_depth`).
pub const TRIAL_CUTOFF: f64 = 1e-3;

/// Episodes of each seeding controller (`ml` and `epca`).
pub const ROLLOUTS: usize = 30;

/// The seeding episodes' master seed, derived from Perseus's own seed
/// (trial i on stream i; the evaluation trials use another seed).
pub fn rollout_seed(perseus_seed: u64) -> u64 {
    perseus_seed ^ 0x05ee_d0f1_0110_u64
}

/// The beliefs of `episodes` episodes of `controller` on `nav`, filtered
/// exactly: episode i on stream i of `seed`, from b₀ until `at_goal` (not
/// included: the episode ends there) or `horizon` steps.
fn rollouts<P: NavProblem + ?Sized, K: Controller<()>>(
    nav: &P,
    controller: &mut K,
    episodes: usize,
    horizon: usize,
    seed: u64,
) -> Result<Vec<Vec<Vec<f64>>>> {
    let pomdp = nav.pomdp();
    let mut out = Vec::with_capacity(episodes);
    for i in 0..episodes {
        let mut rng = trial_rng(seed, i);
        let ((), mut state) = pomdp.sample_initial(&mut rng);
        let mut belief = pomdp.initial_belief().to_vec();
        controller.reset();
        let mut path = Vec::new();
        for _ in 0..horizon {
            path.push(belief.clone());
            let action = controller.act(&(), &belief, &mut rng);
            if action == nav.at_goal() {
                break;
            }
            let outcome = pomdp.step(&(), state, action, &mut rng);
            belief = filter::step(pomdp, &(), &belief, action, outcome.observation)?.1;
            state = outcome.hidden;
        }
        out.push(path);
    }
    Ok(out)
}

/// The E-PCA controller of the `epca` row (the lookahead on the belief
/// metric's plan, as `scenarios::navigation::evaluate_compressed` builds
/// it), run for [`ROLLOUTS`] episodes.
fn epca_rollouts<P: NavProblem + ?Sized, C: Compressor + Clone + 'static>(
    nav: &P,
    compressor: &C,
    training: &BeliefSet,
    settings: &NavPolicy,
    seed: u64,
) -> Result<Vec<Vec<Vec<f64>>>> {
    let mut mdp = BeliefMdp::new(nav.pomdp(), compressor)?
        .with_observation_floor(settings.observation_floor)?;
    let resets = if settings.declare_ends_episode {
        mdp = mdp.with_ending_actions(&[nav.at_goal()])?;
        Resets::EndEpisode
    } else {
        Resets::Continue
    };
    let coordinates = compress_beliefs(compressor, training)?;
    let plan_params = PlanParams::new(SupportKind::Training, settings.grid_points).check()?;
    let averager = support_averager(&coordinates, mdp.initial_coordinates(), &plan_params)?;
    let knn = BeliefKnn::new(compressor, averager.points(), settings.neighbours)?;
    let cap = match settings.cap {
        ValueCap::None => None,
        ValueCap::Min => Some(CapRule::Min),
        ValueCap::Residual => Some(CapRule::Residual),
    };
    let upper = match cap {
        Some(_) => Some(
            mdp_q(
                nav.pomdp(),
                nav.pomdp().discount(),
                resets,
                &ValueIteration::default(),
            )?
            .0,
        ),
        None => None,
    };
    let plan = match (&upper, cap) {
        (Some(q), Some(rule)) => solve_capped_with(&mdp, knn, q, rule, &plan_params, &|| {})?,
        _ => solve(&mdp, SupportAverager::Belief(knn), &plan_params)?,
    };
    let SupportAverager::Belief(knn) = &plan.averager else {
        bail!("the E-PCA plan lost its belief-metric averager");
    };
    let mut controller = BeliefLookahead::new(&mdp, knn, plan.values())?;
    if let Some(q) = &upper {
        controller = controller.with_upper_bound(q.clone())?;
        if cap == Some(CapRule::Residual) {
            controller = controller.with_residual()?;
        }
    }
    rollouts(nav, &mut controller, ROLLOUTS, settings.horizon, seed)
}

/// The seeding episodes: [`ROLLOUTS`] of `ml`, then [`ROLLOUTS`] of the
/// E-PCA controller fitted by `fit_epca` (the `epca` row's fit).
fn seeding<P: NavProblem + ?Sized, C: Compressor + Clone + 'static>(
    nav: &P,
    epca_fit: &C,
    training: &BeliefSet,
    settings: &NavPolicy,
    seed: u64,
) -> Result<Vec<Vec<Vec<f64>>>> {
    let mut ml = MlController::new(nav_mdp(nav)?);
    let mut out = rollouts(nav, &mut ml, ROLLOUTS, settings.horizon, seed)?;
    out.extend(epca_rollouts(
        nav,
        epca_fit,
        training,
        settings,
        seed.wrapping_add(1),
    )?);
    Ok(out)
}

/// Solves `nav` with Perseus within the budget of `settings` (belief set:
/// b₀, `belief_steps` random steps from stream `seed`, `training` when
/// `settings.training_beliefs`, and the seeding episodes of `ml` and of
/// the E-PCA controller `epca_fit`), then runs the seeded `trials`. The row
/// is named `perseus`; `planned_value` holds LB(b₀), `upper_bound` UB(b₀)
/// and `note` the iterations, stop and size.
pub fn perseus<P: NavProblem + ?Sized, C: Compressor + Clone + 'static>(
    nav: &P,
    settings: &Baseline,
    training: &BeliefSet,
    policy: &NavPolicy,
    epca_fit: &C,
    seed: u64,
    trials: TrialParams,
) -> Result<NavEvaluation> {
    let start = Instant::now();
    let extra_beliefs = if settings.training_beliefs {
        (0..training.len())
            .map(|j| training.belief(j).to_vec())
            .collect()
    } else {
        Vec::new()
    };
    let trajectories = seeding(nav, epca_fit, training, policy, rollout_seed(seed))?;
    let params = PerseusParams {
        belief_steps: settings.belief_steps,
        extra_beliefs,
        trajectories,
        seed,
        max_iterations: settings.max_iterations,
        time_limit: Some(Duration::from_secs_f64(settings.time_limit)),
        trial_rule: TrialRule::Sampled,
        trial_lower_backups: true,
        expand_every: EXPAND_EVERY,
        expand_steps: settings.belief_steps,
        trial_cutoff: TRIAL_CUTOFF,
        ..Default::default()
    };
    let (solution, info) = pbvi::solve(nav.pomdp(), &params)?;
    let plan_seconds = start.elapsed().as_secs_f64();
    let policy = solution.lookahead_policy(nav.pomdp());
    let runs = run_trials(nav, || policy.clone(), trials)?;
    let mut e = NavEvaluation::new("perseus", None, runs);
    let first = info.history[0];
    let last = info.last();
    e.planned_value = Some(last.lower);
    e.upper_bound = Some(last.upper);
    e.note = Some(format!(
        "{} iterations ({}), {} alpha vectors, {} belief points; after the reverse passes \
         along the seeding episodes, before iteration 1: LB {:.1}, UB {:.1}",
        last.iteration, info.stop, last.n_alpha, last.n_beliefs, first.lower, first.upper
    ));
    e.seconds = Some((plan_seconds, start.elapsed().as_secs_f64() - plan_seconds));
    Ok(e)
}
