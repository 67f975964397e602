//! `beliefcomp solve --solver perseus`: the point-based baseline (Perseus
//! with a sawtooth upper bound, crate `pbvi`) on the same model, with its
//! policy evaluated by the same seeded trials as the compressed policy.

use std::time::{Duration, Instant};

use anyhow::bail;
use belief_mdp::evaluate;
use pbvi::{IterationRecord, PerseusParams};

use crate::solve::SolveArgs;

/// Which planner `beliefcomp solve` runs.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Solver {
    /// Belief compression: collect, compress, fitted value iteration.
    #[default]
    Compression,
    /// The near-optimal baseline: Perseus point-based value iteration with
    /// bounds (uses --samples, --seed, --trials, --horizon, --json too).
    Perseus,
}

/// Options of `--solver perseus`.
#[derive(clap::Args, Debug, Clone)]
pub struct PerseusArgs {
    /// Perseus: stop once UB(b0) − LB(b0) is at most this.
    #[arg(long)]
    pub gap: Option<f64>,
    /// Perseus: stop after the first iteration that ends past this many
    /// seconds (results then depend on the machine's speed and load).
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// Perseus: iteration cap (the deterministic stop).
    #[arg(long, default_value_t = 100)]
    pub iterations: usize,
    /// Perseus: an upper-bound trial also ends where its weighted gap is
    /// below this fraction of gap(b0) (default 0: HSVI's depth rule alone).
    /// For discount 1, where that rule never tightens and every trial runs
    /// to its maximum depth, e.g. 0.001 (crates/pbvi/README.md).
    #[arg(long, default_value_t = 0.0)]
    pub trial_cutoff: f64,
}

/// Runs Perseus on the model of `args` and evaluates its policy.
pub fn run(args: &SolveArgs) -> anyhow::Result<()> {
    let p = &args.perseus;
    let model = crate::memory::load(&args.file, args.max_memory_gb)?;
    // --episodic: the same absorbing form the compression solver plans on.
    let model = if args.episodic && model.discount() < 1.0 {
        pbvi::absorbing_form(&model, model.discount())?
    } else {
        model
    };
    if args.trial.trials == 0 || args.trial.horizon == Some(0) {
        bail!("--trials and --horizon must be at least 1");
    }
    let time_limit = match p.time_limit {
        Some(s) if !(s.is_finite() && s >= 0.0) => {
            bail!("--time-limit must be a number of seconds >= 0 (got {s})")
        }
        Some(s) => Some(Duration::from_secs_f64(s)),
        None => None,
    };
    let params = PerseusParams {
        belief_steps: args.samples,
        seed: args.seed,
        max_iterations: p.iterations,
        target_gap: p.gap,
        time_limit,
        trial_cutoff: p.trial_cutoff,
        // --max-memory-gb caps the alpha vectors too: refused before they
        // are allocated, or the run stops before a stage would pass it.
        max_memory: Some(usize::try_from(crate::memory::max_bytes(
            args.max_memory_gb,
        )?)?),
        ..Default::default()
    }
    // Refused before anything is printed or computed.
    .check()?;
    if !args.json {
        crate::trials::print_model(&args.file, &model);
        println!(
            "{:>6} {:>9} {:>10} {:>6} {:>12} {:>12} {:>12}",
            "iter", "time (s)", "backups", "#alpha", "LB(b0)", "UB(b0)", "gap"
        );
    }
    let mut shown = None;
    let print = |r: &IterationRecord| {
        println!(
            "{:>6} {:>9.3} {:>10} {:>6} {:>12.5} {:>12.5} {:>12.5}",
            r.iteration,
            r.seconds,
            r.lower_backups + r.upper_backups,
            r.n_alpha,
            r.lower,
            r.upper,
            r.gap()
        )
    };
    let (solution, info) = pbvi::solve_with_progress(&model, &params, |r| {
        // Iterations 0, 1, 2, 4, 8, ... and every 50th.
        if !args.json && (r.iteration.is_power_of_two() || r.iteration % 50 == 0) {
            print(r);
            shown = Some(r.iteration);
        }
    })?;
    let last = *info.last();
    if !args.json && shown != Some(last.iteration) {
        print(&last);
    }
    let horizon = args.trial.horizon(&model);
    let start = Instant::now();
    let policy = solution.policy();
    let bar = crate::progress::Progress::new(args.quiet).bar("evaluate", args.trial.trials);
    let eval = evaluate(
        &model,
        || crate::progress::TrialTicker::new(policy.clone(), &bar),
        &args.trial.params(&model, args.seed)?,
    )?;
    bar.finish_and_clear();
    let evaluate_seconds = start.elapsed().as_secs_f64();
    if args.json {
        let fields = serde_json::json!({
            "solver": "perseus",
            "compressor": null,
            "bases": null,
            "support": null,
            "averager": null,
            "support_points": null,
            "samples": args.samples,
            "tabular_nnz": null,
            "vi_iterations": last.iteration,
            "vi_residual": null,
            "vi_stop": info.stop.to_string(),
            "collect_seconds": null,
            "fit_seconds": null,
            "build_seconds": null,
            "solve_seconds": last.seconds,
            "refine_seconds": null,
            "refine_rounds": [],
            "evaluate_seconds": evaluate_seconds,
            "value_initial": last.lower,
            "lower_bound": last.lower,
            "upper_bound": last.upper,
            "gap": last.gap(),
            "alpha_vectors": last.n_alpha,
            "belief_points": last.n_beliefs,
            "backups": last.lower_backups + last.upper_backups,
            "mean_reward": eval.mean,
            "std_reward": eval.std_dev,
            "ci95_low": eval.ci95.0,
            "ci95_high": eval.ci95.1,
            "trials": eval.trials.len(),
            "horizon": horizon,
            "mean_steps": eval.mean_steps,
            "seed": args.seed,
        });
        let out = crate::trials::with_model(&args.file, &model, fields);
        println!("{out}");
    } else {
        println!(
            "stop         {} after {} iterations, {:.3} s",
            info.stop, last.iteration, last.seconds
        );
        println!(
            "bounds       {:.5} <= V*(b0) <= {:.5} (gap {:.5})",
            last.lower,
            last.upper,
            last.gap()
        );
        println!(
            "evaluation   mean reward {:.4} ± {:.4} (95% CI [{:.4}, {:.4}]) over {} trials of at most {horizon} steps, {:.2} steps on average ({evaluate_seconds:.2} s)",
            eval.mean,
            (eval.ci95.1 - eval.ci95.0) / 2.0,
            eval.ci95.0,
            eval.ci95.1,
            eval.trials.len(),
            eval.mean_steps
        );
    }
    Ok(())
}
