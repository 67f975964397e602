//! Tiger end to end (Table 2): read the model, collect beliefs with the
//! default explorer, compress them (the identity compressor: |S| = 2), put a
//! grid of support points over them, build and solve the belief MDP, and
//! evaluate the online controller by simulation.
//!
//! ```text
//! cargo run --release -p belief-mdp --example tiger -- fixtures/tiger.pomdp
//! ```

use std::error::Error;

use belief_mdp::support::{SupportKind, compress_beliefs};
use belief_mdp::{
    BeliefMdp, CompressedController, EvaluationParams, IdentityCompressor, PlanParams,
    collect_default, evaluate, solve, support_averager,
};

fn main() -> Result<(), Box<dyn Error>> {
    let path = std::env::args()
        .nth(1)
        .ok_or("usage: tiger <tiger.pomdp>")?;
    let model = pomdp_model::load(&path)?;
    let beliefs = collect_default(&model, 500, 0.5, 0)?;
    let compressor = IdentityCompressor::new(model.n_states())?;
    let mdp = BeliefMdp::new(&model, &compressor)?;
    let training = compress_beliefs(&compressor, &beliefs)?;
    let params = PlanParams::new(SupportKind::Grid, 200).check()?;
    let averager = support_averager(&training, mdp.initial_coordinates(), &params)?;
    let plan = solve(&mdp, averager, &params)?;
    let info = &plan.solution.info;
    println!(
        "{path}: {} beliefs, {} support points, value iteration {:?} after {} backups",
        beliefs.len(),
        plan.values().len(),
        info.stop,
        info.iterations
    );
    println!("V(b0) = {:.4}", plan.value_at(mdp.initial_coordinates())?);

    let controller = CompressedController::new(&mdp, &plan.averager, plan.values())?;
    let trials = EvaluationParams {
        trials: 1000,
        horizon: EvaluationParams::default_horizon(model.discount()),
        seed: 0,
    }
    .check()?;
    let eval = evaluate(&model, || controller.clone(), &trials)?;
    println!(
        "mean discounted reward {:.4} (95% CI [{:.4}, {:.4}]) over {} trials of at most {} steps",
        eval.mean,
        eval.ci95.0,
        eval.ci95.1,
        eval.trials.len(),
        trials.horizon
    );
    Ok(())
}
