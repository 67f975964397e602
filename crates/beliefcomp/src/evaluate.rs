//! `beliefcomp evaluate FILE --plan PLAN`: the evaluation of `solve`, on a
//! plan saved by `solve --save-plan`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use belief_mdp::{BeliefMdp, EvaluationParams, absorbing_states};
use epca::Compressor;
use fvi::Averager;
use pomdp_model::Pomdp;

use crate::checks::{Bounds, Health};
use crate::saved_plan::{LoadedCompressor, SavedPlan};
use crate::solve::{ControllerChoice, ControllerSetup, cap_bound, evaluate_plan, finite_or_null};

/// Arguments of `beliefcomp evaluate`.
#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// The model the plan was made for.
    pub file: PathBuf,
    /// The plan file written by `solve --save-plan`.
    #[arg(long)]
    pub plan: PathBuf,
    /// Number of evaluation trials.
    #[arg(long, default_value_t = 1000)]
    pub trials: usize,
    /// Steps per trial at most (default as `solve`).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// Master seed of the trials (the same seed gives `solve`'s numbers).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The online controller evaluated.
    #[arg(long, value_enum, default_value = "lookahead")]
    pub controller: ControllerChoice,
    /// Make controller failures and non-finite values an error.
    #[arg(long)]
    pub strict: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// No progress bar (it is drawn on stderr only when it is a terminal).
    #[arg(long)]
    pub quiet: bool,
    /// Refuse a model file that would need more than this many GiB.
    #[arg(long, default_value_t = crate::memory::DEFAULT_MAX_MEMORY_GB)]
    pub max_memory_gb: f64,
}

/// Runs `beliefcomp evaluate`.
pub fn run(args: &EvaluateArgs) -> anyhow::Result<()> {
    crate::memory::limits(args.max_memory_gb)?;
    let plan = SavedPlan::load(&args.plan)?;
    let model = crate::memory::load(&args.file, args.max_memory_gb)?;
    let model = if plan.episodic && model.discount() < 1.0 {
        pbvi::absorbing_form(&model, model.discount())?
    } else {
        model
    };
    if model.n_states() != plan.states {
        bail!(
            "the plan was made for a model of {} states, {} has {}",
            plan.states,
            args.file.display(),
            model.n_states()
        );
    }
    match plan.compressor()? {
        LoadedCompressor::Epca(c) => evaluate_with(args, &model, &plan, &c),
        LoadedCompressor::Pca(c) => evaluate_with(args, &model, &plan, &c),
        LoadedCompressor::None(c) => evaluate_with(args, &model, &plan, &c),
    }
}

fn evaluate_with<C: Compressor + Clone + 'static>(
    args: &EvaluateArgs,
    model: &Pomdp,
    plan: &SavedPlan,
    compressor: &C,
) -> anyhow::Result<()> {
    let mdp = BeliefMdp::new(model, compressor)?.with_absorbing(absorbing_states(model))?;
    let averager = plan.averager.rebuild(compressor)?;
    if averager.n_points() != plan.values.len() {
        bail!(
            "the plan has {} values for {} support points",
            plan.values.len(),
            averager.n_points()
        );
    }
    let horizon = args
        .horizon
        .unwrap_or_else(|| EvaluationParams::default_horizon(model.discount()));
    let params = EvaluationParams {
        trials: args.trials,
        horizon,
        seed: args.seed,
    }
    .check()?;
    let bounds = if plan.cap { Bounds::of(model) } else { None };
    let cap = cap_bound(plan.cap, args.controller, &averager, bounds.as_ref());
    if plan.cap && cap.is_none() && args.controller == ControllerChoice::Lookahead {
        bail!("the plan caps values by the fast informed bound, which did not converge");
    }
    let start = Instant::now();
    let (eval, failures) = evaluate_plan(
        model,
        &mdp,
        &averager,
        &plan.values,
        ControllerSetup {
            choice: args.controller,
            cap,
        },
        &params,
        crate::progress::Progress::new(args.quiet),
    )?;
    let seconds = start.elapsed().as_secs_f64();
    let steps: usize = eval.trials.iter().map(|t| t.steps).sum();
    let health = Health::new(
        failures.failures,
        failures.fallbacks,
        steps,
        &[
            ("mean return", eval.mean),
            ("return standard deviation", eval.std_dev),
        ],
        &plan.values,
    );
    if args.json {
        let out = serde_json::json!({
            "file": args.file.display().to_string(),
            "plan": args.plan.display().to_string(),
            "value_initial": finite_or_null(plan.value_initial),
            "support_points": averager.n_points(),
            "controller": format!("{:?}", args.controller).to_lowercase(),
            "cap": cap.is_some(),
            "mean_reward": finite_or_null(eval.mean),
            "std_reward": finite_or_null(eval.std_dev),
            "ci95_low": finite_or_null(eval.ci95.0),
            "ci95_high": finite_or_null(eval.ci95.1),
            "trials": eval.trials.len(),
            "horizon": horizon,
            "mean_steps": eval.mean_steps,
            "controller_failures": health.failures,
            "fallback_steps": health.fallbacks,
            "fallback_share": health.fallback_share(),
            "non_finite": health.non_finite,
            "evaluate_seconds": seconds,
            "seed": args.seed,
        });
        println!("{out}");
    } else {
        println!(
            "plan         {}: {} support points, planned V(b0) = {:.4}",
            args.plan.display(),
            averager.n_points(),
            plan.value_initial
        );
        crate::checks::print_evaluation(&eval, horizon, seconds, args.controller, &health);
    }
    health.enforce(args.strict)
}
