//! The compression experiment (Figures 8-11): sample beliefs, PCA and E-PCA
//! fits, and their reconstruction errors.

use std::sync::Arc;

use belief_filter::{BeliefSet, collect_beliefs};
use epca::{
    Distributions, Epca, EpcaModel, ErrorRow, Exponential, FittedModel, Pca, PcaModel,
    reconstruction_errors,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::heuristics::ExplorationController;
use crate::mdp::{ValueIteration, solve_mdp};
use crate::toy::{CollectionSettings, EpcaSettings, LEFT, RIGHT, SENSE};
use crate::{ScenarioError, Toy};

/// Gathers sample beliefs as section 3 describes: one run of the
/// [`ExplorationController`] (exploration actions left, right and
/// sense_corridor; otherwise the MDP action of the most likely state), exact
/// filtering, restarting from b₀ at every declare_goal. The first belief is b₀.
pub fn collect_toy_beliefs(
    toy: &Toy,
    settings: &CollectionSettings,
    seed: u64,
) -> Result<BeliefSet, ScenarioError> {
    let mdp = Arc::new(solve_mdp(toy.pomdp(), ValueIteration::default())?);
    let mut controller =
        ExplorationController::new(mdp, settings.explore_probability, vec![LEFT, RIGHT, SENSE])?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    Ok(collect_beliefs(
        toy.pomdp(),
        &mut controller,
        settings.beliefs,
        &mut rng,
    )?)
}

/// The beliefs as E-PCA's data matrix B (|S| × n).
pub fn distributions(beliefs: &BeliefSet) -> Result<Distributions<'_>, ScenarioError> {
    Ok(Distributions::new(
        beliefs.as_column_major(),
        beliefs.n_states(),
    )?)
}

/// Uncentred PCA with `bases` bases (eq. 1-2), the paper's Figure 9.
pub fn fit_pca(beliefs: &BeliefSet, bases: usize) -> Result<PcaModel, ScenarioError> {
    Ok(Pca::params(bases).fit(distributions(beliefs)?)?)
}

/// E-PCA with the exponential link (eq. 6-8) and `bases` bases, fitted by
/// Gordon's alternating Newton steps (eq. 26-27), `settings.restarts`
/// starts, the lowest penalised objective kept. With `previous` (the fit
/// with `bases − 1` to the same beliefs) the first start extends it
/// ([`epca::EpcaValidParams::fit_extending`]).
pub fn fit_epca(
    beliefs: &BeliefSet,
    bases: usize,
    settings: &EpcaSettings,
    seed: u64,
    previous: Option<&EpcaModel<Exponential>>,
) -> Result<EpcaModel<Exponential>, ScenarioError> {
    let params = Epca::params(bases)
        .max_iterations(settings.max_iterations)
        .tolerance(settings.tolerance)
        .restarts(settings.restarts)
        .seed(seed)
        .check()?;
    let data = distributions(beliefs)?;
    Ok(match previous {
        Some(previous) => params.fit_extending(data, previous)?,
        None => params.fit(data)?,
    })
}

/// The reconstruction errors of a fitted model on its training beliefs, as
/// one `compression.csv` row: mean and standard deviation of KL(b ‖ r)
/// (eq. 3, r normalised; PCA shifted non-negative and renormalised, footnote
/// 4, floored at 1e-12) and of the squared L2 error (PCA: on the raw linear
/// reconstruction U·b̃, which PCA minimises; E-PCA: on eq. 28).
pub fn error_row<M: FittedModel>(
    method: &str,
    model: &M,
    beliefs: &BeliefSet,
) -> Result<ErrorRow, ScenarioError> {
    let errors = reconstruction_errors(
        model,
        distributions(beliefs)?,
        Some(model.training_coordinates()),
    )?;
    Ok(ErrorRow::new(method, model.n_bases(), &errors))
}

/// The full table of Figures 9 and 11(a): PCA then E-PCA, bases 1..=`max_bases`
/// (E-PCA warm-started from the previous fit when `settings.warm_start`).
pub fn compression_table(
    beliefs: &BeliefSet,
    max_bases: usize,
    settings: &EpcaSettings,
    seed: u64,
) -> Result<Vec<ErrorRow>, ScenarioError> {
    let mut rows = Vec::with_capacity(2 * max_bases);
    for l in 1..=max_bases {
        rows.push(error_row("pca", &fit_pca(beliefs, l)?, beliefs)?);
    }
    let mut previous = None;
    for l in 1..=max_bases {
        let warm = previous.as_ref().filter(|_| settings.warm_start);
        let model = fit_epca(beliefs, l, settings, seed, warm)?;
        rows.push(error_row("epca", &model, beliefs)?);
        previous = Some(model);
    }
    Ok(rows)
}
