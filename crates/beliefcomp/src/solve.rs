//! `beliefcomp solve`: collect beliefs, compress, build the belief MDP,
//! solve it and evaluate the policy by simulation on the real model.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use belief_filter::{BeliefSet, CollectInfo, CollectParams};
use belief_mdp::refine::refine;
use belief_mdp::support::{self, SupportKind};
use belief_mdp::{
    BeliefDistance, BeliefKnn, BeliefLookahead, BeliefMdp, CapRule, Checked, CompressedController,
    CompressedModelController, ControllerFailures, Evaluation, EvaluationParams,
    IdentityCompressor, PlanParams, RefineParams, SupportAverager, absorbing_states,
    collect_covering_observed, default_collect_horizon, estimated_bytes, evaluate,
    solve_capped_with, solve_observed, support_averager,
};
use epca::{Compressor, Distributions, Epca, Pca};

use crate::bases;
use crate::checks::{Bounds, Health, PlanAgreement, ValueCheck};
use crate::progress::{Progress, TrialTicker};
use crate::saved_plan::{self, SaveCompressor, SavedAverager, SavedPlan};
use fvi::{Averager, GridMode};
use pomdp_model::Pomdp;

/// How beliefs are compressed before planning.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompressorKind {
    /// E-PCA with the normalised exponential link of footnote 5,
    /// b ≈ e^{U b̃}/Σ e^{U b̃}: the loss is the KL divergence of the belief
    /// itself, so l = |S| − 1 bases represent every belief.
    Epca,
    /// E-PCA with the unnormalised exponential link of Table 1 (eq. 6-8):
    /// the fit also spends coordinates on the scale of e^{U b̃}, which the
    /// normalised reconstruction (eq. 28) then discards; with few bases the
    /// beliefs' reconstructions can all collapse towards one belief.
    EpcaUnnormalised,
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

/// Which online controller the evaluation runs.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerChoice {
    /// One-step lookahead on V from the exact belief: exact reward and exact
    /// posteriors, each valued through the averager (with the belief metric,
    /// from the posterior's nearest support beliefs directly, no projection).
    /// The default: compression error enters only through V.
    Lookahead,
    /// The paper's Table-2 policy: compress the belief, then act greedily on
    /// the low-dimensional model at b̃ (reward and successors of the
    /// reconstruction): what the compressed representation alone achieves.
    Table2,
}

/// How the k nearest support points of a successor are measured.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Metric {
    /// Between the reconstructed beliefs (eq. 28): the nearest support point
    /// is the one the full-belief plan would choose.
    Belief,
    /// The cross-entropy −Σ_s b(s) log r_i(s) of the reconstructed support
    /// belief r_i relative to the successor b (KL(b ‖ r_i) up to b's
    /// entropy): a successor goes to a support belief that covers it, not
    /// to a more certain one.
    Kl,
    /// Between the compressed coordinates (the paper's averager; for E-PCA
    /// these are log-probabilities, dominated by near-impossible states).
    Coordinates,
}

/// How a capped posterior value is formed (`--cap-rule`).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CapChoice {
    /// min(V(nn(b')), U(b')): the nearest support belief's value, capped.
    Min,
    /// min(U(b') + V(r) − U(r), U(b')) for r = nn(b'): the bound at the
    /// posterior less the neighbour's residual below the bound.
    Residual,
}

impl CapChoice {
    /// The plan's and controller's rule.
    pub fn rule(self) -> CapRule {
        match self {
            Self::Min => CapRule::Min,
            Self::Residual => CapRule::Residual,
        }
    }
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
    /// Default: the smallest l ≤ min(|S| − 1, 8) whose held-out
    /// reconstruction KL is within 0.001 nats of the best (every fifth belief
    /// held out).
    #[arg(long)]
    pub bases: Option<usize>,
    /// Support-point budget |B̃*| (grid nodes; at most this many training points).
    #[arg(long, default_value_t = 500)]
    pub points: usize,
    /// Where the support points come from.
    #[arg(long, value_enum, default_value = "training")]
    pub support: SupportChoice,
    /// Distance of the k-nearest-neighbour averager (training / both
    /// supports). Each support point holds its reconstructed belief of |S|
    /// entries; a posterior is compared over its non-zeros only. (The
    /// default was between coordinates above 1,000 states until
    /// RockSample(5,7), 3,201 states, scored exactly 0 with them: see
    /// docs/solve-audit.md, point 13.)
    #[arg(long, value_enum, default_value = "belief")]
    pub metric: Metric,
    /// The E-PCA ridge λ (eq. 26/27); it also pulls projections towards the
    /// origin, i.e. reconstructions towards less certain beliefs.
    #[arg(long, default_value_t = 1e-8)]
    pub ridge: f64,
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
    /// The evaluation trials.
    #[command(flatten)]
    pub trial: crate::trials::TrialArgs,
    /// Master seed (belief collection, compression and evaluation).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Rounds of support refinement by transition disagreement (the paper's
    /// "Refined E-PCA"; turns the support into a k-NN point set).
    #[arg(long, default_value_t = 0)]
    pub refine: usize,
    /// Refuse settings whose estimated memory exceeds this many GiB.
    #[arg(long, default_value_t = crate::memory::DEFAULT_MAX_MEMORY_GB)]
    pub max_memory_gb: f64,
    /// End every episode at a reset instead of going on as the file says
    /// (through the reset row to b₀, observing): the model's resets are sent to an
    /// added absorbing zero-reward state (`episode-end`), for planning and
    /// evaluation alike. With γ = 1 episodes end at a reset anyway.
    #[arg(long)]
    pub episodic: bool,
    /// Write the plan (compressor, support, averager, values) to this file
    /// for `beliefcomp evaluate`.
    #[arg(long)]
    pub save_plan: Option<PathBuf>,
    /// Whether each posterior's value is capped by the fast informed bound
    /// there, min(V(b'), FIB(b')), in the plan's value iteration and in the
    /// lookahead controller alike (with `--metric belief` or `kl` and γ < 1;
    /// other controllers and metrics ignore it): an upper bound on V* is
    /// nearer to V*(b') than a support value above it. On by default
    /// (`--cap false` turns it off), a choice made after seeing tiger-grid's
    /// return (docs/benchmarks.md, docs/solve-audit.md point 12).
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub cap: bool,
    /// With the cap, what a posterior b' takes from its nearest support
    /// belief r: its value, min(V(r), U(b')), or its residual below the
    /// bound, min(U(b') + V(r) − U(r), U(b')), so that the bound at b' says
    /// where b' is and the neighbour only how loose the bound is there
    /// (docs/solve-audit.md, point 14). The default is the residual rule,
    /// chosen after seeing Hallway's and Tag's returns at seeds 0 and 2.
    #[arg(long, value_enum, default_value = "residual")]
    pub cap_rule: CapChoice,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// No progress bars (they are drawn on stderr only when it is a terminal).
    #[arg(long)]
    pub quiet: bool,
    /// The planner.
    #[arg(long, value_enum, default_value = "compression")]
    pub solver: crate::perseus::Solver,
    /// Options of `--solver perseus`.
    #[command(flatten)]
    pub perseus: crate::perseus::PerseusArgs,
}

/// Runs `beliefcomp solve`.
pub fn run(args: &SolveArgs) -> anyhow::Result<()> {
    crate::memory::limits(args.max_memory_gb)?;
    if let Some(n) = args.threads {
        if n == 0 {
            bail!("--threads must be at least 1");
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("cannot set up the thread pool")?;
    }
    if args.solver == crate::perseus::Solver::Perseus {
        return crate::perseus::run(args);
    }
    let model = crate::memory::load(&args.file, args.max_memory_gb)?;
    let model = if args.episodic && model.discount() < 1.0 {
        pbvi::absorbing_form(&model, model.discount())?
    } else {
        model
    };
    if model.n_states() < 2 {
        bail!(
            "{} has one state: every belief is the same point mass, so there is nothing to \
             compress or plan",
            args.file.display()
        );
    }
    // Before collecting: the sizes that do not depend on the bases chosen
    // (the grid's weights are counted for one basis, a lower bound).
    let known_bases = match args.compressor {
        CompressorKind::None => Some(model.n_states() - 1),
        _ => args.bases,
    };
    check_settings(args, &model, known_bases)?;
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
    let (l, selection) = match (args.compressor, args.bases) {
        (CompressorKind::None, _) => (model.n_states() - 1, None),
        (_, Some(l)) => (l, None),
        (kind, None) => {
            let family = match kind {
                CompressorKind::Pca => bases::Family::Pca,
                _ => bases::Family::Epca {
                    normalised: kind == CompressorKind::Epca,
                    ridge: args.ridge,
                },
            };
            let choice = bases::choose_bases(&beliefs, family, args.seed)?;
            (choice.bases, Some(choice))
        }
    };
    check_settings(args, &model, Some(l))?;
    let selection_seconds = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let setup = Setup {
        collected,
        selection,
        selection_seconds,
    };
    match args.compressor {
        CompressorKind::None => {
            let c = IdentityCompressor::new(model.n_states())?;
            pipeline(args, &model, &setup, &c, 0.0)
        }
        CompressorKind::Pca => {
            let c = Pca::params(l).fit(data(&beliefs)?)?;
            let fit = start.elapsed().as_secs_f64();
            pipeline(args, &model, &setup, &c, fit)
        }
        CompressorKind::Epca | CompressorKind::EpcaUnnormalised => {
            let normalised = args.compressor == CompressorKind::Epca;
            let c = Epca::params(l)
                .normalized(normalised)
                .ridge(args.ridge)
                .seed(args.seed)
                .fit(data(&beliefs)?)?;
            let fit = start.elapsed().as_secs_f64();
            pipeline(args, &model, &setup, &c, fit)
        }
    }
}

/// What happened before the compressor was fitted.
struct Setup<'a> {
    collected: Collected<'a>,
    selection: Option<bases::BasesChoice>,
    selection_seconds: f64,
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
    let bar = Progress::new(args.quiet).bar("collect", args.samples);
    let collected =
        collect_covering_observed(model, &params, args.explore, args.seed, &mut || bar.inc(1))?;
    bar.finish_and_clear();
    Ok(collected)
}

fn averager_name(averager: &SupportAverager) -> &'static str {
    match averager {
        SupportAverager::Grid(_) => "grid",
        SupportAverager::Knn(_) => "knn (coordinates)",
        SupportAverager::Belief(b) => match b.distance() {
            BeliefDistance::Euclidean => "knn (beliefs)",
            BeliefDistance::CrossEntropy => "knn (beliefs, cross-entropy)",
        },
    }
}

fn data(beliefs: &BeliefSet) -> anyhow::Result<Distributions<'_>> {
    Ok(Distributions::new(
        beliefs.as_column_major(),
        beliefs.n_states(),
    )?)
}

/// Checks the number of bases: at least 1, at most |S| − 1 (with the
/// normalised link, |S| − 1 bases already represent every belief).
fn check_bases(args: &SolveArgs, model: &Pomdp, l: usize) -> anyhow::Result<()> {
    if l == 0 {
        bail!(
            "planning needs at least one coordinate: use --bases 1 or more (a model with one state needs no planning)"
        );
    }
    if args.compressor != CompressorKind::None && l >= model.n_states() {
        bail!(
            "--bases {l} is not below the {} states of the model: use at most {} bases or --compressor none",
            model.n_states(),
            model.n_states() - 1
        );
    }
    Ok(())
}

/// Checks what can be checked before anything large is allocated; `l`,
/// the number of bases, is `None` while it is still to be chosen (the grid
/// is then counted with one basis).
fn check_settings(args: &SolveArgs, model: &Pomdp, l: Option<usize>) -> anyhow::Result<()> {
    if args.samples == 0 || args.trial.trials == 0 || args.points == 0 {
        bail!("--samples, --trials and --points must be at least 1");
    }
    if args.trial.horizon == Some(0) {
        bail!("--horizon must be at least 1");
    }
    if let Some(l) = l {
        check_bases(args, model, l)?;
    }
    let l = l.unwrap_or(1);
    // Refuses a horizon whose simulation would not end in our lifetime.
    let horizon = args.trial.horizon(model);
    args.trial.params(model, args.seed)?;
    if args.refine > 0 {
        RefineParams::new(args.refine, horizon, args.seed).check()?;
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
    // Saturating: `--points 18446744073709551615` wrapped to 0 and skipped
    // the memory estimate.
    let n_points = match args.support {
        SupportChoice::Both => args.points.saturating_mul(2).saturating_add(1),
        _ => args.points.saturating_add(1),
    };
    let bytes = estimated_bytes(
        model.n_states(),
        model.n_actions(),
        model.n_observations(),
        n_points,
        weights,
        args.samples,
    );
    let limit = crate::memory::max_bytes(args.max_memory_gb)?;
    if bytes > u128::from(limit) {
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

fn pipeline<C: Compressor + Clone + SaveCompressor + 'static>(
    args: &SolveArgs,
    model: &Pomdp,
    setup: &Setup<'_>,
    compressor: &C,
    fit_seconds: f64,
) -> anyhow::Result<()> {
    let collected = &setup.collected;
    let beliefs = collected.beliefs;
    let mdp = BeliefMdp::new(model, compressor)?.with_absorbing(absorbing_states(model))?;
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
    let mut averager = support_averager(&training, mdp.initial_coordinates(), &settings)?;
    if let SupportAverager::Knn(knn) = &averager {
        let distance = match args.metric {
            Metric::Belief => Some(BeliefDistance::Euclidean),
            Metric::Kl => Some(BeliefDistance::CrossEntropy),
            Metric::Coordinates => None,
        };
        if let Some(distance) = distance {
            let points = averager.points();
            let k = knn.k();
            averager = SupportAverager::Belief(
                BeliefKnn::new(compressor, points, k)?.with_distance(distance),
            );
        }
    }
    if let SupportAverager::Grid(grid) = &averager
        && grid.n_points() < args.points
    {
        eprintln!(
            "notice: the grid uses {} nodes ({:?} per axis) of the --points {} budget: \
             a regular grid in {} dimensions cannot use more without exceeding it",
            grid.n_points(),
            grid.counts(),
            args.points,
            compressor.n_bases()
        );
    }
    let bounds = Bounds::of(model);
    let cap = cap_bound(
        args.cap,
        args.trial.controller,
        &averager,
        bounds.as_ref(),
        model.discount(),
    );
    if cap.is_some() && args.refine > 0 {
        bail!(
            "--refine re-solves the plan without the cap by the fast informed bound: \
             use --cap false with --refine"
        );
    }
    let progress = Progress::new(args.quiet);
    let bar = progress.bar("build", averager.n_points() * model.n_actions());
    let mut plan = match (cap, averager) {
        (Some(q), SupportAverager::Belief(knn)) => {
            solve_capped_with(&mdp, knn, q, args.cap_rule.rule(), &settings, &|| {
                bar.inc(1)
            })?
        }
        (_, averager) => solve_observed(&mdp, averager, &settings, &|| bar.inc(1))?,
    };
    bar.finish_and_clear();
    let horizon = args.trial.horizon(model);
    let start = Instant::now();
    let mut rounds = Vec::new();
    if args.refine > 0 && !plan.is_unbounded() {
        let refine_settings = RefineParams::new(args.refine, horizon, args.seed).check()?;
        (plan, rounds) = refine(&mdp, plan, &settings, &refine_settings)?;
    }
    let refine_seconds = start.elapsed().as_secs_f64();
    if plan.is_unbounded() {
        bail!(
            "the belief MDP's values grow without bound (γ = 1 and a cycle that never ends): {}; \
             the model needs terminal outcomes that every policy reaches, or γ < 1",
            plan.solution.info.stop
        );
    }
    let value_initial = plan.value_at(mdp.initial_coordinates())?;
    let values = plan.values();
    let start = Instant::now();
    let eval_params = args.trial.params(model, args.seed)?;
    if let Some(path) = &args.save_plan {
        SavedPlan {
            format: saved_plan::FORMAT.into(),
            version: saved_plan::VERSION,
            compressor: format!("{:?}", args.compressor).to_lowercase(),
            compressor_bytes: compressor.to_bytes()?,
            states: model.n_states(),
            episodic: args.episodic,
            averager: SavedAverager::of(&plan.averager),
            values: values.to_vec(),
            value_initial,
            cap: cap.is_some(),
            residual: cap.is_some() && args.cap_rule == CapChoice::Residual,
        }
        .save(path)?;
    }
    let (eval, failures) = evaluate_plan(
        &mdp,
        &plan.averager,
        values,
        args.trial.controller,
        cap.map(|q| (q, args.cap_rule.rule())),
        &eval_params,
        progress,
    )?;
    let evaluate_seconds = start.elapsed().as_secs_f64();
    let health = Health::of_evaluation(&eval, failures, value_initial, values);
    let check = bounds
        .as_ref()
        .map(|b| ValueCheck::new(value_initial, eval.ci95, b.fib));
    let agreement = PlanAgreement {
        planned: value_initial,
        ci95: eval.ci95,
    };
    let vi = &plan.solution.info;
    let info = &collected.info;
    let collect_seconds = collected.seconds;
    if args.json {
        let bound = |f: fn(&Bounds) -> f64| bounds.as_ref().map(f);
        let fields = serde_json::json!({
            "episodic": args.episodic,
            "compressor": format!("{:?}", args.compressor).to_lowercase(),
            "bases": compressor.n_bases(),
            "bases_selection": setup.selection.as_ref().map(|c| c.held_out_kl.iter()
                .map(|&(l, kl)| serde_json::json!({"bases": l, "held_out_kl": kl}))
                .collect::<Vec<_>>()),
            "selection_seconds": setup.selection_seconds,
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
            "vi_stop": vi.stop.to_string(),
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
            "value_initial": finite_or_null(value_initial),
            "mdp_bound": bound(|b| b.mdp),
            "qmdp_bound": bound(|b| b.qmdp),
            "fib_bound": bound(|b| b.fib),
            "planned_above_bound": check.as_ref().map(|c| c.planned_above),
            "achieved_above_bound": check.as_ref().map(|c| c.achieved_above),
            "planned_above_achieved": agreement.planned_above(),
            "planned_below_achieved": agreement.planned_below(),
            "cap": cap.is_some(),
            "cap_rule": cap.map(|_| format!("{:?}", args.cap_rule).to_lowercase()),
            "seed": args.seed,
        });
        let evaluation = crate::trials::evaluation_json(&eval, &health, &args.trial, horizon);
        let fields = crate::trials::merged(fields, evaluation);
        let out = crate::trials::with_model(&args.file, model, fields);
        println!("{out}");
    } else {
        crate::trials::print_model(&args.file, model);
        println!(
            "beliefs      {} collected ({} distinct) in {} episodes ({} resets, {} absorbed, {} at the horizon), {collect_seconds:.3} s",
            beliefs.len(),
            collected.distinct,
            info.episodes,
            info.resets,
            info.absorbing_restarts,
            info.horizon_restarts
        );
        if let Some(choice) = &setup.selection {
            let table: Vec<String> = choice
                .held_out_kl
                .iter()
                .map(|(l, kl)| format!("{l}: {kl:.4}"))
                .collect();
            println!(
                "bases        {} chosen by held-out KL ({}), {:.3} s",
                choice.bases,
                table.join(", "),
                setup.selection_seconds
            );
        }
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
        match &bounds {
            Some(b) => println!(
                "bounds       upper bounds at b0: MDP {:.4}, QMDP {:.4}, FIB {:.4}",
                b.mdp, b.qmdp, b.fib
            ),
            None => println!("bounds       not available (the bound iterations did not converge)"),
        }
        if cap.is_some() {
            println!(
                "cap          posterior values capped by the fast informed bound ({:?} rule)",
                args.cap_rule
            );
        }
        crate::checks::print_evaluation(
            &eval,
            horizon,
            evaluate_seconds,
            args.trial.controller,
            &health,
        );
    }
    if let Some(check) = &check {
        for line in check.explanations() {
            eprintln!("{line}");
        }
    }
    if let Some(line) = agreement.explanation() {
        eprintln!("{line}");
    }
    health.enforce(args.trial.strict)
}

/// The fast informed bound's Q when `--cap` applies: asked for, the
/// lookahead controller on a belief-metric support, γ < 1 (the capped
/// value iteration needs a contraction) and the bound available.
pub fn cap_bound<'b>(
    cap: bool,
    controller: ControllerChoice,
    averager: &SupportAverager,
    bounds: Option<&'b Bounds>,
    discount: f64,
) -> Option<&'b pbvi::QFunction> {
    let applies = cap
        && controller == ControllerChoice::Lookahead
        && discount < 1.0
        && matches!(averager, SupportAverager::Belief(_));
    bounds.filter(|_| applies).map(|b| &b.fib_q)
}

/// Runs `controller` on the plan (`values` at the support points of
/// `averager`) over the seeded trials, with a progress bar; returns the
/// evaluation and the controller's failure counts. `cap`: the upper bound
/// the belief-metric lookahead caps posterior values with ([`cap_bound`])
/// and the rule it forms them by (ignored by the other controllers).
pub fn evaluate_plan<C: Compressor>(
    mdp: &BeliefMdp<'_, Pomdp, C>,
    averager: &SupportAverager,
    values: &[f64],
    controller: ControllerChoice,
    cap: Option<(&pbvi::QFunction, CapRule)>,
    params: &Checked<EvaluationParams>,
    progress: Progress,
) -> anyhow::Result<(Evaluation, ControllerFailures)> {
    let model = mdp.model();
    let bar = progress.bar("evaluate", params.trials);
    let result = match (controller, averager) {
        (ControllerChoice::Lookahead, SupportAverager::Belief(knn)) => {
            let mut prototype = BeliefLookahead::new(mdp, knn, values)?;
            if let Some((q, rule)) = cap {
                prototype = prototype.with_upper_bound(q.clone())?;
                if rule == CapRule::Residual {
                    prototype = prototype.with_residual()?;
                }
            }
            let eval = evaluate(model, || TrialTicker::new(prototype.clone(), &bar), params)?;
            (eval, prototype.failures())
        }
        (ControllerChoice::Lookahead, _) => {
            let prototype = CompressedController::new(mdp, averager, values)?;
            let eval = evaluate(model, || TrialTicker::new(prototype.clone(), &bar), params)?;
            (eval, prototype.failures())
        }
        (ControllerChoice::Table2, _) => {
            let prototype = CompressedModelController::new(mdp, averager, values)?;
            let eval = evaluate(model, || TrialTicker::new(prototype.clone(), &bar), params)?;
            (eval, prototype.failures())
        }
    };
    bar.finish_and_clear();
    Ok(result)
}

/// `x`, or JSON null when it is not finite.
pub fn finite_or_null(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use std::sync::Arc;
    use std::sync::atomic::{AtomicUsize, Ordering};

    #[derive(Debug)]
    struct Broken;

    impl std::fmt::Display for Broken {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("the compressor broke")
        }
    }

    impl std::error::Error for Broken {}

    impl SaveCompressor for Flaky {
        fn to_bytes(&self) -> anyhow::Result<Vec<u8>> {
            Ok(Vec::new())
        }
    }

    /// The identity compressor, which fails every projection after the
    /// first `limit`.
    #[derive(Clone)]
    struct Flaky {
        inner: IdentityCompressor,
        calls: Arc<AtomicUsize>,
        limit: usize,
    }

    impl Compressor for Flaky {
        type Error = Broken;
        fn n_bases(&self) -> usize {
            self.inner.n_bases()
        }
        fn dim(&self) -> usize {
            self.inner.dim()
        }
        fn project(&self, b: &[f64], warm: Option<&[f64]>) -> Result<Vec<f64>, Broken> {
            if self.calls.fetch_add(1, Ordering::Relaxed) >= self.limit {
                return Err(Broken);
            }
            self.inner.project(b, warm).map_err(|_| Broken)
        }
        fn reconstruct(&self, x: &[f64]) -> Result<Vec<f64>, Broken> {
            self.inner.reconstruct(x).map_err(|_| Broken)
        }
    }

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        solve: SolveArgs,
    }

    /// Runs the pipeline on one thread (so that the number of projections
    /// is the same every run: the controllers' shared memo makes it depend
    /// on the interleaving otherwise) with a compressor that fails after
    /// `limit` projections; returns the result and the projections asked.
    fn run_with(strict: bool, limit: usize) -> (anyhow::Result<()>, usize) {
        let tiger = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/tiger.pomdp");
        // Coordinates: the lookahead then compresses every posterior.
        let mut argv = vec![
            "solve",
            tiger,
            "--compressor",
            "none",
            "--metric",
            "coordinates",
            "--trials",
            "50",
        ];
        if strict {
            argv.push("--strict");
        }
        let args = Cli::parse_from(argv).solve;
        let calls = Arc::new(AtomicUsize::new(0));
        let flaky = Flaky {
            inner: IdentityCompressor::new(2).unwrap(),
            calls: Arc::clone(&calls),
            limit,
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let result = pool.install(|| -> anyhow::Result<()> {
            let model = pomdp_model::load(&args.file)?;
            let (beliefs, info) = collect(&args, &model)?;
            let setup = Setup {
                collected: Collected {
                    distinct: beliefs.distinct(),
                    beliefs: &beliefs,
                    info,
                    seconds: 0.0,
                },
                selection: None,
                selection_seconds: 0.0,
            };
            pipeline(&args, &model, &setup, &flaky, 0.0)
        });
        (result, calls.load(Ordering::Relaxed))
    }

    #[test]
    fn a_failing_compressor_is_an_error_with_strict_and_a_notice_without() {
        let (result, total) = run_with(true, usize::MAX);
        assert!(result.is_ok(), "a compressor that never fails: {result:?}");
        // Only the last projection fails: it belongs to the evaluation, the
        // last stage, so planning succeeds and one controller step fails.
        let (result, _) = run_with(true, total - 1);
        let err = result.expect_err("--strict must fail");
        assert!(err.to_string().contains("--strict"), "{err}");
        let (result, _) = run_with(false, total - 1);
        assert!(result.is_ok(), "without --strict: {result:?}");
    }
}
