//! `beliefcomp evaluate FILE --plan PLAN`: the evaluation of `solve`, on a
//! plan saved by `solve --save-plan`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::bail;
use belief_mdp::{BeliefMdp, absorbing_states};
use epca::Compressor;
use fvi::Averager;
use pomdp_model::Pomdp;

use crate::checks::{Bounds, Health};
use crate::saved_plan::{LoadedCompressor, SavedPlan};
use crate::solve::{ControllerChoice, cap_bound, evaluate_plan, finite_or_null};

/// Arguments of `beliefcomp evaluate`.
#[derive(clap::Args, Debug)]
pub struct EvaluateArgs {
    /// The model the plan was made for.
    pub file: PathBuf,
    /// The plan file written by `solve --save-plan`.
    #[arg(long)]
    pub plan: PathBuf,
    /// The evaluation trials.
    #[command(flatten)]
    pub trial: crate::trials::TrialArgs,
    /// Master seed of the trials (the same seed gives `solve`'s numbers).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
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
    let params = args.trial.params(model, args.seed)?;
    let horizon = params.horizon;
    let bounds = if plan.cap { Bounds::of(model) } else { None };
    let cap = cap_bound(
        plan.cap,
        args.trial.controller,
        &averager,
        bounds.as_ref(),
        model.discount(),
    );
    if plan.cap && cap.is_none() && args.trial.controller == ControllerChoice::Lookahead {
        bail!("the plan caps values by the fast informed bound, which did not converge");
    }
    let start = Instant::now();
    let (eval, failures) = evaluate_plan(
        &mdp,
        &averager,
        &plan.values,
        args.trial.controller,
        cap.map(|q| {
            let rule = if plan.residual {
                belief_mdp::CapRule::Residual
            } else {
                belief_mdp::CapRule::Min
            };
            (q, rule)
        }),
        &params,
        crate::progress::Progress::new(args.quiet),
    )?;
    let seconds = start.elapsed().as_secs_f64();
    let health = Health::of_evaluation(&eval, failures, plan.value_initial, &plan.values);
    if args.json {
        let out = serde_json::json!({
            "file": args.file.display().to_string(),
            "plan": args.plan.display().to_string(),
            "value_initial": finite_or_null(plan.value_initial),
            "support_points": averager.n_points(),
            "cap": cap.is_some(),
            "evaluate_seconds": seconds,
            "seed": args.seed,
        });
        let evaluation = crate::trials::evaluation_json(&eval, &health, &args.trial, horizon);
        println!("{}", crate::trials::merged(out, evaluation));
    } else {
        println!(
            "plan         {}: {} support points, planned V(b0) = {:.4}",
            args.plan.display(),
            averager.n_points(),
            plan.value_initial
        );
        crate::checks::print_evaluation(&eval, horizon, seconds, args.trial.controller, &health);
    }
    health.enforce(args.trial.strict)
}
