//! `beliefcomp solve`: collect beliefs, compress, build the belief MDP,
//! solve it and evaluate the policy by simulation on the real model.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use belief_filter::{BeliefSet, CollectInfo, CollectParams};
use belief_mdp::refine::refine;
use belief_mdp::support::{self, SupportKind};
use belief_mdp::{
    BeliefMdp, CompressedController, EvaluationParams, IdentityCompressor, PlanParams,
    RefineParams, SupportAverager, absorbing_states, collect_covering, default_collect_horizon,
    estimated_bytes, evaluate, solve, support_averager,
};
use epca::{Compressor, Distributions, Epca, Pca};
use fvi::{Averager, GridMode};
use pomdp_model::Pomdp;

/// How beliefs are compressed before planning.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompressorKind {
    /// E-PCA with the exponential link (Table 1).
    Epca,
    /// Plain (uncentred) PCA, footnote-4 reconstructions.
    Pca,
    /// No compression: the belief's first |S| − 1 entries (tiny |S| only).
    None,
}

/// Where the support points B̃* come from.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SupportChoice {
    /// A regular multilinear grid over the bounding box of the compressed beliefs.
    Grid,
    /// The compressed training beliefs (k-nearest-neighbour averager).
    Training,
    /// Grid nodes and training beliefs together (k-nearest-neighbour averager).
    Both,
}

/// Arguments of `beliefcomp solve`.
///
/// Beliefs are collected by the default explorer: with probability
/// `--explore` a uniformly random action, otherwise the fully observable
/// MDP's greedy action at the belief's most likely state. An episode
/// restarts from the initial belief at every reset, when the true state
/// enters an absorbing state (a closed set of zero-reward states, found from
/// the model) and after `--collect-horizon` steps.
#[derive(clap::Args, Debug)]
pub struct SolveArgs {
    /// The model: a .pomdp or .pomdp.gz file, or a saved model.
    pub file: PathBuf,
    /// The compressor.
    #[arg(long, value_enum, default_value = "epca")]
    pub compressor: CompressorKind,
    /// Number of bases l (ignored by `--compressor none`, which uses |S| − 1).
    #[arg(long, default_value_t = 3)]
    pub bases: usize,
    /// Support-point budget |B̃*| (grid nodes; at most this many training points).
    #[arg(long, default_value_t = 500)]
    pub points: usize,
    /// Where the support points come from.
    #[arg(long, value_enum, default_value = "grid")]
    pub support: SupportChoice,
    /// k of the k-nearest-neighbour averager (training / both supports).
    #[arg(long, default_value_t = 1)]
    pub neighbours: usize,
    /// Number of sample beliefs to collect.
    #[arg(long, default_value_t = 500)]
    pub samples: usize,
    /// Steps per collection episode at most (default: the first H with
    /// γ^H ≤ 0.01, 90 for γ = 0.95; 200 when γ = 1).
    #[arg(long)]
    pub collect_horizon: Option<usize>,
    /// Probability of a random action while collecting beliefs.
    #[arg(long, default_value_t = 0.5)]
    pub explore: f64,
    /// Number of evaluation trials.
    #[arg(long, default_value_t = 1000)]
    pub trials: usize,
    /// Steps per trial at most (default: the first H with γ^H ≤ 1e-4 when
    /// γ < 1, 1,000 when γ = 1).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// Master seed (belief collection, compression and evaluation).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Rounds of support refinement by transition disagreement (the paper's
    /// "Refined E-PCA"; turns the support into a k-NN point set).
    #[arg(long, default_value_t = 0)]
    pub refine: usize,
    /// Refuse settings whose estimated memory exceeds this many GiB.
    #[arg(long, default_value_t = 4.0)]
    pub max_memory_gb: f64,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// The planner.
    #[arg(long, value_enum, default_value = "compression")]
    pub solver: crate::perseus::Solver,
    /// Options of `--solver perseus`.
    #[command(flatten)]
    pub perseus: crate::perseus::PerseusArgs,
}

/// Runs `beliefcomp solve`.
pub fn run(args: &SolveArgs) -> anyhow::Result<()> {
    if args.solver == crate::perseus::Solver::Perseus {
        return crate::perseus::run(args);
    }
    let model = pomdp_model::load(&args.file)
        .with_context(|| format!("cannot load {}", args.file.display()))?;
    let l = match args.compressor {
        CompressorKind::None => model.n_states() - 1,
        _ => args.bases,
    };
    check_settings(args, &model, l)?;
    let start = Instant::now();
    let (beliefs, collect_info) = collect(args, &model)?;
    let collect_seconds = start.elapsed().as_secs_f64();
    let distinct = beliefs.distinct();
    if distinct * 10 < args.samples {
        eprintln!(
            "warning: only {distinct} distinct beliefs among the {} collected ({} episodes); \
             the reachable belief set may be that small, or collection is stuck: \
             try a shorter --collect-horizon or a larger --explore",
            beliefs.len(),
            collect_info.episodes
        );
    }
    let collected = Collected {
        beliefs: &beliefs,
        info: collect_info,
        distinct,
        seconds: collect_seconds,
    };
    let start = Instant::now();
    match args.compressor {
        CompressorKind::None => {
            let c = IdentityCompressor::new(model.n_states())?;
            pipeline(args, &model, &collected, &c, 0.0)
        }
        CompressorKind::Pca => {
            let c = Pca::params(l).fit(data(&beliefs)?)?;
            let fit = start.elapsed().as_secs_f64();
            pipeline(args, &model, &collected, &c, fit)
        }
        CompressorKind::Epca => {
            let c = Epca::params(l).seed(args.seed).fit(data(&beliefs)?)?;
            let fit = start.elapsed().as_secs_f64();
            pipeline(args, &model, &collected, &c, fit)
        }
    }
}

/// The collected beliefs and how collection went.
struct Collected<'a> {
    beliefs: &'a BeliefSet,
    info: CollectInfo,
    distinct: usize,
    seconds: f64,
}

/// Collects the training beliefs with the default explorer.
fn collect(args: &SolveArgs, model: &Pomdp) -> anyhow::Result<(BeliefSet, CollectInfo)> {
    let horizon = args
        .collect_horizon
        .unwrap_or_else(|| default_collect_horizon(model.discount()));
    let params = CollectParams::new(args.samples)
        .horizon(horizon)
        .absorbing(absorbing_states(model));
    Ok(collect_covering(model, &params, args.explore, args.seed)?)
}

fn averager_name(averager: &SupportAverager) -> &'static str {
    match averager {
        SupportAverager::Grid(_) => "grid",
        SupportAverager::Knn(_) => "knn",
    }
}

fn data(beliefs: &BeliefSet) -> anyhow::Result<Distributions<'_>> {
    Ok(Distributions::new(
        beliefs.as_column_major(),
        beliefs.n_states(),
    )?)
}

/// Checks what can be checked before anything large is allocated.
fn check_settings(args: &SolveArgs, model: &Pomdp, l: usize) -> anyhow::Result<()> {
    if args.samples == 0 || args.trials == 0 || args.points == 0 {
        bail!("--samples, --trials and --points must be at least 1");
    }
    if args.horizon == Some(0) {
        bail!("--horizon must be at least 1");
    }
    if l == 0 {
        bail!(
            "planning needs at least one coordinate: use --bases 1 or more (a model with one state needs no planning)"
        );
    }
    if args.compressor != CompressorKind::None && l > model.n_states() {
        bail!(
            "--bases {l} exceeds the {} states of the model: use fewer bases or --compressor none",
            model.n_states()
        );
    }
    let weights = match args.support {
        SupportChoice::Grid => {
            support::grid_points_per_axis(args.points, l)?;
            1usize.checked_shl(l as u32).unwrap_or(usize::MAX)
        }
        SupportChoice::Both => {
            support::grid_points_per_axis(args.points, l)?;
            args.neighbours
        }
        SupportChoice::Training => args.neighbours,
    };
    let n_points = match args.support {
        SupportChoice::Both => 2 * args.points + 1,
        _ => args.points + 1,
    };
    let bytes = estimated_bytes(
        model.n_states(),
        model.n_actions(),
        model.n_observations(),
        n_points,
        weights,
        args.samples,
    );
    let limit = args.max_memory_gb * (1u64 << 30) as f64;
    if bytes as f64 > limit {
        bail!(
            "this model is too large for these settings: the belief MDP would take about {:.1} GiB \
             ({n_points} support points x {} actions x {} observations x {weights} averager weights, \
             plus {} beliefs of {} states), above --max-memory-gb {}; use fewer --points or --samples, \
             fewer --bases with a grid, or raise --max-memory-gb",
            bytes as f64 / (1u64 << 30) as f64,
            model.n_actions(),
            model.n_observations(),
            args.samples,
            model.n_states(),
            args.max_memory_gb
        );
    }
    Ok(())
}

fn pipeline<C: Compressor>(
    args: &SolveArgs,
    model: &Pomdp,
    collected: &Collected<'_>,
    compressor: &C,
    fit_seconds: f64,
) -> anyhow::Result<()> {
    let beliefs = collected.beliefs;
    let collect_seconds = collected.seconds;
    let info = &collected.info;
    let mdp = BeliefMdp::new(model, compressor)?;
    let training = support::compress_beliefs(compressor, beliefs)?;
    let mut settings = PlanParams::new(
        match args.support {
            SupportChoice::Grid => SupportKind::Grid,
            SupportChoice::Training => SupportKind::Training,
            SupportChoice::Both => SupportKind::Both,
        },
        args.points,
    );
    settings.grid_mode = GridMode::Multilinear;
    settings.neighbours = args.neighbours;
    let settings = settings.check()?;
    let averager = support_averager(&training, mdp.initial_coordinates(), &settings)?;
    let mut plan = solve(&mdp, averager, &settings)?;
    let horizon = args
        .horizon
        .unwrap_or_else(|| EvaluationParams::default_horizon(model.discount()));
    let start = Instant::now();
    let mut rounds = Vec::new();
    if args.refine > 0 && !plan.is_unbounded() {
        let refine_settings = RefineParams::new(args.refine, horizon, args.seed).check()?;
        (plan, rounds) = refine(&mdp, plan, &settings, &refine_settings)?;
    }
    let refine_seconds = start.elapsed().as_secs_f64();
    if plan.is_unbounded() {
        bail!(
            "the belief MDP's values grow without bound (γ = 1 and a cycle that never ends): {:?}; \
             the model needs terminal outcomes that every policy reaches, or γ < 1",
            plan.solution.info.stop
        );
    }
    let value_initial = plan.value_at(mdp.initial_coordinates())?;
    let values = plan.values();
    let start = Instant::now();
    let prototype = CompressedController::new(&mdp, &plan.averager, values)?;
    let eval = evaluate(
        model,
        || prototype.clone(),
        &EvaluationParams {
            trials: args.trials,
            horizon,
            seed: args.seed,
        }
        .check()?,
    )?;
    let evaluate_seconds = start.elapsed().as_secs_f64();
    let vi = &plan.solution.info;
    if args.json {
        let out = serde_json::json!({
            "file": args.file.display().to_string(),
            "states": model.n_states(),
            "actions": model.n_actions(),
            "observations": model.n_observations(),
            "discount": model.discount(),
            "compressor": format!("{:?}", args.compressor).to_lowercase(),
            "bases": compressor.n_bases(),
            "support": format!("{:?}", args.support).to_lowercase(),
            "averager": averager_name(&plan.averager),
            "support_points": plan.averager.n_points(),
            "samples": beliefs.len(),
            "distinct_beliefs": collected.distinct,
            "collect_episodes": info.episodes,
            "collect_resets": info.resets,
            "collect_absorbing_restarts": info.absorbing_restarts,
            "collect_horizon_restarts": info.horizon_restarts,
            "tabular_nnz": plan.tabular.nnz(),
            "vi_iterations": vi.iterations,
            "vi_residual": vi.residual,
            "vi_stop": format!("{:?}", vi.stop),
            "collect_seconds": collect_seconds,
            "fit_seconds": fit_seconds,
            "build_seconds": plan.build_seconds,
            "solve_seconds": plan.solve_seconds,
            "refine_seconds": refine_seconds,
            "refine_rounds": rounds.iter().map(|r| serde_json::json!({
                "points_before": r.points_before,
                "judged": r.judged,
                "max_disagreement": r.max_disagreement,
                "added": r.added,
                "value_initial": r.value_initial,
            })).collect::<Vec<_>>(),
            "evaluate_seconds": evaluate_seconds,
            "value_initial": value_initial,
            "mean_reward": eval.mean,
            "std_reward": eval.std_dev,
            "ci95_low": eval.ci95.0,
            "ci95_high": eval.ci95.1,
            "trials": eval.trials.len(),
            "horizon": horizon,
            "mean_steps": eval.mean_steps,
            "seed": args.seed,
        });
        println!("{out}");
    } else {
        println!(
            "model        {}: {} states, {} actions, {} observations, discount {}",
            args.file.display(),
            model.n_states(),
            model.n_actions(),
            model.n_observations(),
            model.discount()
        );
        println!(
            "beliefs      {} collected ({} distinct) in {} episodes ({} resets, {} absorbed, {} at the horizon), {collect_seconds:.3} s",
            beliefs.len(),
            collected.distinct,
            info.episodes,
            info.resets,
            info.absorbing_restarts,
            info.horizon_restarts
        );
        println!(
            "compressor   {:?} with {} coordinates (fit {fit_seconds:.3} s)",
            args.compressor,
            compressor.n_bases()
        );
        println!(
            "belief MDP   {} support points ({}), {} transition entries, built in {:.3} s",
            plan.averager.n_points(),
            averager_name(&plan.averager),
            plan.tabular.nnz(),
            plan.build_seconds
        );
        println!(
            "solve        {} iterations, residual {:.2e}, {:?}, {:.3} s",
            vi.iterations, vi.residual, vi.stop, plan.solve_seconds
        );
        for (k, r) in rounds.iter().enumerate() {
            println!(
                "refine {:>2}    {} points, {} (cell, action) pairs judged, max disagreement {:.3}, {} added, V(b0) = {:.4}",
                k + 1,
                r.points_before,
                r.judged,
                r.max_disagreement,
                r.added,
                r.value_initial
            );
        }
        println!("value        V(b0) = {value_initial:.4}");
        println!(
            "evaluation   mean reward {:.4} ± {:.4} (95% CI [{:.4}, {:.4}]) over {} trials of at most {horizon} steps ({evaluate_seconds:.2} s)",
            eval.mean,
            (eval.ci95.1 - eval.ci95.0) / 2.0,
            eval.ci95.0,
            eval.ci95.1,
            eval.trials.len()
        );
    }
    Ok(())
}
