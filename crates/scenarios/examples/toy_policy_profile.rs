//! The `toy_policy` bench's workload as a one-shot command, for
//! instruction-count profiles (`valgrind --tool=callgrind
//! --toggle-collect='*evaluate*'`) and CPU times on a shared machine:
//!
//! ```text
//! toy_policy_profile lookahead|paper TRIALS [BASES BELIEF_SEED FIT_SEED TRIAL_SEED]
//! ```
//!
//! Plans the toy-40 E-PCA controller exactly as the bench does (4 bases,
//! 2,000 training beliefs as the support, seed 2005), then runs TRIALS
//! trials and prints the mean reward and the CPU time of the process
//! (user + system, all threads) for the setup and for the trials. The
//! optional arguments replace the bench's bases and seeds, e.g.
//! `3 2007 2008 2009` is the `epca-03` stage of `xtask reproduce toy`
//! (master seed 2005: beliefs + 2, fit + 3, reported trials + 4).

use std::error::Error;
use std::hint::black_box;

use belief_mdp::support::{SupportKind, compress_beliefs};
use belief_mdp::{
    BeliefMdp, CompressedController, CompressedModelController, EvaluationParams, PlanParams,
    evaluate, solve, support_averager,
};
use scenarios::toy::{collect_toy_beliefs, fit_epca};
use scenarios::{Toy, ToyExperiment};

const BASES: usize = 4;
const SEED: u64 = 2005;
const USAGE: &str =
    "usage: toy_policy_profile lookahead|paper TRIALS [BASES BELIEF_SEED FIT_SEED TRIAL_SEED]";

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let rule = args.first().map(String::as_str).unwrap_or("lookahead");
    let trials: usize = args.get(1).map_or(Ok(10_000), |s| s.parse())?;
    let number = |i: usize, default: u64| -> Result<u64, Box<dyn Error>> {
        Ok(args.get(i).map_or(Ok(default), |s| s.parse())?)
    };
    let bases = number(2, BASES as u64)? as usize;
    let (belief_seed, fit_seed, trial_seed) =
        (number(3, SEED)?, number(4, SEED + 1)?, number(5, SEED + 4)?);
    if args.len() > 6 {
        return Err(USAGE.into());
    }
    let t0 = cpu_seconds();
    let settings = ToyExperiment::from_toml(include_str!("../../../fixtures/toy.toml"))?;
    let p = &settings.policy;
    let toy = Toy::new(p.model.clone())?;
    let training = collect_toy_beliefs(&toy, &p.collection, belief_seed)?;
    let model = fit_epca(&training, bases, &p.epca, fit_seed, None)?;
    let mdp = BeliefMdp::new(toy.pomdp(), &model)?;
    let coordinates = compress_beliefs(&model, &training)?;
    let plan_params = PlanParams::new(SupportKind::Training, p.grid_points).check()?;
    let averager = support_averager(&coordinates, mdp.initial_coordinates(), &plan_params)?;
    let plan = solve(&mdp, averager, &plan_params)?;
    let params = EvaluationParams {
        trials,
        horizon: p.horizon,
        seed: trial_seed,
    }
    .check()?;
    let t1 = cpu_seconds();
    let result = match rule {
        "lookahead" => {
            let controller = CompressedController::new(&mdp, &plan.averager, plan.values())?;
            black_box(evaluate(toy.pomdp(), || controller.clone(), &params)?)
        }
        "paper" => {
            let controller = CompressedModelController::new(&mdp, &plan.averager, plan.values())?;
            black_box(evaluate(toy.pomdp(), || controller.clone(), &params)?)
        }
        _ => return Err(USAGE.into()),
    };
    let t2 = cpu_seconds();
    println!(
        "{rule}, {bases} bases, {trials} trials: mean reward {:.6}, mean steps {:.2}; CPU seconds: setup {:.2}, trials {:.2}",
        result.mean,
        result.mean_steps,
        t1 - t0,
        t2 - t1
    );
    Ok(())
}

/// User + system CPU seconds of this process so far (/proc/self/stat).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map_or("", |(_, rest)| rest)
        .split_whitespace()
        .collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    // Fields 14 and 15 of stat (utime, stime), counted after the ")".
    (ticks(11) + ticks(12)) / 100.0
}
