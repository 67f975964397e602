//! Times the belief-MDP build (Table 2 steps 2-3) and the evaluation in one
//! process or across the ranks of `mpirun` (the `mpi` feature,
//! docs/distributed.md), and prints one JSON line whose `tabular_hash`,
//! `values_hash` and `mean` are the same bits for any number of ranks.
//!
//! ```sh
//! cargo build --release -p belief-mdp --features mpi --example distributed_plan
//! target/release/examples/distributed_plan one POMDP_FILE [BASES POINTS TRIALS]
//! mpirun -np K target/release/examples/distributed_plan mpi POMDP_FILE [BASES POINTS TRIALS]
//! ```
//!
//! Every rank collects the same 1,000 beliefs (seed 0), fits the same
//! normalised E-PCA (BASES bases, footnote 5) and places POINTS support
//! points among the compressed beliefs (k = 4 nearest neighbours); then the
//! plan is built and solved, and TRIALS trials of the compressed-model
//! controller are run.

use std::time::Instant;

use belief_mdp::distributed::{Ranks, evaluate_distributed, solve_distributed};
use belief_mdp::support::{self, SupportKind};
use belief_mdp::{
    BeliefMdp, CompressedController, EvaluationParams, PlanParams, collect_default, evaluate,
    solve, support_averager,
};
use epca::{Distributions, Epca};
use mpi::traits::CommunicatorCollectives;

/// FNV-1a over 64-bit words.
fn hash(words: impl IntoIterator<Item = u64>) -> u64 {
    words.into_iter().fold(0xcbf2_9ce4_8422_2325, |h, w| {
        (h ^ w).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: distributed_plan one|mpi POMDP_FILE [BASES POINTS TRIALS]";
    let (mode, path) = match (args.first(), args.get(1)) {
        (Some(m), Some(p)) if m == "one" || m == "mpi" => (m.as_str(), p),
        _ => return Err(usage.into()),
    };
    let number = |i: usize, default: usize| -> Result<usize, String> {
        args.get(i).map_or(Ok(default), |s| {
            s.parse().map_err(|_| format!("{usage}: {s}?"))
        })
    };
    let (bases, points, trials) = (number(2, 3)?, number(3, 300)?, number(4, 400)?);
    let universe = if mode == "mpi" {
        Some(mpi::initialize().ok_or("MPI could not be initialised")?)
    } else {
        None
    };
    let world = universe.as_ref().map(|u| u.world());
    let (rank, ranks) = match &world {
        Some(w) => (Ranks::rank(w), Ranks::size(w)),
        None => (0, 1),
    };

    let model = pomdp_model::load(path)?;
    let n = model.n_states();
    let beliefs = collect_default(&model, 1000, 0.5, 0)?;
    let data = Distributions::new(beliefs.as_column_major(), n)?;
    let epca = Epca::normalized(bases).ridge(1e-8).seed(1).fit(data)?;
    let mdp = BeliefMdp::new(&model, &epca)?;
    let training = support::compress_beliefs(&epca, &beliefs)?;
    let settings = PlanParams::new(SupportKind::Training, points).check()?;
    let averager = support_averager(&training, mdp.initial_coordinates(), &settings)?;
    let evaluation = EvaluationParams {
        trials,
        horizon: EvaluationParams::default_horizon(model.discount()),
        seed: 5,
    }
    .check()?;

    // Every rank starts each timed part together (the set-up above is
    // repeated on every rank and need not end at the same time).
    let together = || {
        if let Some(w) = &world {
            w.barrier();
        }
    };
    together();
    let start = Instant::now();
    let plan = match &world {
        Some(w) => solve_distributed(&mdp, averager, &settings, w)?,
        None => solve(&mdp, averager, &settings)?,
    };
    let plan_seconds = start.elapsed().as_secs_f64();
    let factory = || CompressedController::new(&mdp, &plan.averager, plan.values()).unwrap();
    together();
    let start = Instant::now();
    let result = match &world {
        Some(w) => evaluate_distributed(&model, factory, &evaluation, w)?,
        None => evaluate(&model, factory, &evaluation)?,
    };
    let evaluate_seconds = start.elapsed().as_secs_f64();

    if rank == 0 {
        let t = &plan.tabular;
        let tabular_hash = hash((0..t.n_states()).flat_map(|i| {
            (0..t.n_actions()).flat_map(move |a| {
                [
                    t.reward(i, a).to_bits(),
                    t.terminal_probability(i, a).to_bits(),
                ]
                .into_iter()
                .chain(
                    t.transitions(i, a)
                        .flat_map(|(j, p)| [j as u64, p.to_bits()]),
                )
            })
        }));
        let values_hash = hash(plan.values().iter().map(|v| v.to_bits()));
        println!(
            "{{\"mode\":\"{mode}\",\"ranks\":{ranks},\"states\":{n},\"bases\":{bases},\
             \"support_points\":{},\"nnz\":{},\"build_seconds\":{:.3},\"solve_seconds\":{:.3},\
             \"plan_seconds\":{plan_seconds:.3},\"trials\":{trials},\
             \"evaluate_seconds\":{evaluate_seconds:.3},\"mean\":{:?},\
             \"tabular_hash\":\"{tabular_hash:016x}\",\"values_hash\":\"{values_hash:016x}\"}}",
            t.n_states(),
            t.nnz(),
            plan.build_seconds,
            plan.solve_seconds,
            result.mean,
        );
    }
    Ok(())
}
