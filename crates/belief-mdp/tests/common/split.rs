//! The cases of the distributed build and evaluation: each computed in one
//! process and across `ranks`, compared bit for bit (tests/distributed.rs
//! with ranks as threads, tests/mpi.rs under mpirun).

use belief_filter::Controller;
use belief_mdp::distributed::{Ranks, evaluate_distributed, solve_distributed};
use belief_mdp::support::{self, SupportKind};
use belief_mdp::{
    BeliefKnn, BeliefMdp, BeliefMdpError, CompressedController, Evaluation, EvaluationParams,
    IdentityCompressor, Plan, PlanParams, SupportAverager, collect_default, evaluate, solve,
    support_averager,
};
use epca::{Compressor, Distributions, Epca};
use pomdp_model::Pomdp;

use super::{tiger, training};

/// `Ok` when every number of the two plans has the same bits.
fn same_plan(a: &Plan, b: &Plan) -> Result<(), String> {
    let (ta, tb) = (&a.tabular, &b.tabular);
    if (ta.n_states(), ta.n_actions(), ta.nnz()) != (tb.n_states(), tb.n_actions(), tb.nnz()) {
        return Err("the tabular MDPs differ in size".into());
    }
    for i in 0..ta.n_states() {
        for k in 0..ta.n_actions() {
            let row = |t: &fvi::TabularMdp| {
                let entries: Vec<(usize, u64)> =
                    t.transitions(i, k).map(|(j, p)| (j, p.to_bits())).collect();
                (
                    t.reward(i, k).to_bits(),
                    t.terminal_probability(i, k).to_bits(),
                    entries,
                )
            };
            if row(ta) != row(tb) {
                return Err(format!("row ({i}, {k}) differs"));
            }
        }
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    if bits(a.values()) != bits(b.values()) {
        return Err("the values differ".into());
    }
    if a.solution.info != b.solution.info {
        return Err("value iteration went differently".into());
    }
    Ok(())
}

/// `Ok` when every trial and summary of the two evaluations has the same bits.
fn same_evaluation(a: &Evaluation, b: &Evaluation) -> Result<(), String> {
    let trial = |e: &Evaluation| {
        e.trials
            .iter()
            .map(|t| (t.reward.to_bits(), t.steps, t.ended))
            .collect::<Vec<_>>()
    };
    let summary =
        |e: &Evaluation| [e.mean, e.std_dev, e.ci95.0, e.ci95.1, e.mean_steps].map(f64::to_bits);
    if trial(a) != trial(b) {
        return Err("the trials differ".into());
    }
    if summary(a) != summary(b) {
        return Err("the summaries differ".into());
    }
    Ok(())
}

/// `mdp` planned on `averager` in one process and across `ranks`.
fn plan_case<C: Compressor, R: Ranks>(
    mdp: &BeliefMdp<'_, Pomdp, C>,
    averager: SupportAverager,
    settings: &belief_mdp::Checked<PlanParams>,
    ranks: &R,
) -> Result<Plan, String> {
    let one = solve(mdp, averager.clone(), settings).map_err(|e| e.to_string())?;
    let across = solve_distributed(mdp, averager, settings, ranks).map_err(|e| e.to_string())?;
    same_plan(&one, &across)?;
    Ok(one)
}

/// A controller that always picks an action the model does not have.
struct Wrong;

impl Controller<()> for Wrong {
    fn act(&mut self, _: &(), _: &[f64], _: &mut dyn rand::RngCore) -> usize {
        99
    }
}

/// Tiger: a grid support (fine: more points than any rank count) and a
/// training support, the plan's evaluation over an uneven trial count,
/// and a failing evaluation.
fn tiger_cases<R: Ranks>(ranks: &R) -> Vec<(&'static str, Result<(), String>)> {
    let model = tiger(0.95);
    let c = IdentityCompressor::new(2).unwrap();
    let mdp = BeliefMdp::new(&model, &c).unwrap();
    let mut out = Vec::new();
    let grid = PlanParams::new(SupportKind::Grid, 200).check().unwrap();
    let averager = support_averager(&training(&model), mdp.initial_coordinates(), &grid).unwrap();
    let plan = plan_case(&mdp, averager, &grid, ranks);
    out.push((
        "tiger, grid support",
        plan.as_ref().map(|_| ()).map_err(Clone::clone),
    ));
    let knn = PlanParams::new(SupportKind::Training, 3).check().unwrap();
    let averager = support_averager(&training(&model), mdp.initial_coordinates(), &knn).unwrap();
    out.push((
        "tiger, k-NN over 4 training points (with 5 ranks one owns none)",
        plan_case(&mdp, averager, &knn, ranks).map(|_| ()),
    ));
    let evaluated = plan.and_then(|plan| {
        let params = EvaluationParams {
            trials: 401,
            horizon: EvaluationParams::default_horizon(0.95),
            seed: 11,
        }
        .check()
        .unwrap();
        let factory = || CompressedController::new(&mdp, &plan.averager, plan.values()).unwrap();
        let one = evaluate(&model, factory, &params).map_err(|e| e.to_string())?;
        let across =
            evaluate_distributed(&model, factory, &params, ranks).map_err(|e| e.to_string())?;
        same_evaluation(&one, &across)
    });
    out.push(("tiger, evaluation of 401 trials", evaluated));
    let params = EvaluationParams {
        trials: 50,
        horizon: 10,
        seed: 1,
    }
    .check()
    .unwrap();
    let failing = match evaluate_distributed(&model, || Wrong, &params, ranks) {
        Err(BeliefMdpError::ActionOutOfRange { action: 99, .. }) if ranks.rank() == 0 => Ok(()),
        Err(BeliefMdpError::OnAnotherRank { rank: 0, message }) if ranks.rank() > 0 => {
            if message.contains("action 99") {
                Ok(())
            } else {
                Err(format!("rank 0's error reads {message:?}"))
            }
        }
        other => Err(format!(
            "expected trial 0's error, got {:?}",
            other.map(|_| ())
        )),
    };
    out.push((
        "a failing trial: its error on its rank, its text on the others",
        failing,
    ));
    out
}

/// 4x3 (shared data, when present) compressed by E-PCA: k-NN between
/// reconstructed beliefs, and k-NN in the coordinates (every row then
/// projects its successors, eq. 26).
fn epca_cases<R: Ranks>(ranks: &R) -> Vec<(&'static str, Result<(), String>)> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../../shared/data/pomdp/4x3.95.POMDP"
    );
    let Ok(model) = pomdp_model::load(path) else {
        if ranks.rank() == 0 {
            println!("skipped: the E-PCA cases ({path} is not available)");
        }
        return Vec::new();
    };
    let n = model.n_states();
    let beliefs = collect_default(&model, 300, 0.5, 0).unwrap();
    let data = Distributions::new(beliefs.as_column_major(), n).unwrap();
    let epca = Epca::normalized(3).ridge(1e-8).seed(1).fit(data).unwrap();
    let mdp = BeliefMdp::new(&model, &epca).unwrap();
    let training = support::compress_beliefs(&epca, &beliefs).unwrap();
    let settings = PlanParams::new(SupportKind::Training, 120).check().unwrap();
    let knn = support_averager(&training, mdp.initial_coordinates(), &settings).unwrap();
    let belief = BeliefKnn::new(&epca, knn.points(), 2)
        .map(SupportAverager::Belief)
        .map_err(|e| e.to_string());
    vec![
        (
            "4x3, E-PCA (3 bases), k-NN in coordinates",
            plan_case(&mdp, knn, &settings, ranks).map(|_| ()),
        ),
        (
            "4x3, E-PCA (3 bases), k-NN between beliefs",
            belief.and_then(|a| plan_case(&mdp, a, &settings, ranks).map(|_| ())),
        ),
    ]
}

/// Every case, named, with its outcome on this rank.
pub fn cases<R: Ranks>(ranks: &R) -> Vec<(&'static str, Result<(), String>)> {
    let mut out = tiger_cases(ranks);
    out.extend(epca_cases(ranks));
    out
}
