//! The exact Bayes filter: predict (eq. 34), observation likelihoods
//! (eq. 36) and update (eq. 35).

use crate::{FilterError, FilterModel};

/// Eq. 34: the belief after `action`, before the observation.
pub fn predict<M: FilterModel>(
    model: &M,
    visible: &M::Visible,
    belief: &[f64],
    action: usize,
) -> Result<Vec<f64>, FilterError> {
    check_sizes(model, belief, action)?;
    let mut out = vec![0.0; model.n_hidden()];
    model.predict(visible, belief, action, &mut out);
    Ok(out)
}

/// Eq. 36: `p(z|b_a)` for every observation z at once, given the predicted
/// belief and the visible part reached.
pub fn observation_likelihoods<M: FilterModel>(
    model: &M,
    next_visible: &M::Visible,
    predicted: &[f64],
    action: usize,
) -> Result<Vec<f64>, FilterError> {
    check_sizes(model, predicted, action)?;
    let mut out = vec![0.0; model.n_observations()];
    model.observation_likelihoods(next_visible, predicted, action, &mut out);
    Ok(out)
}

/// Eq. 35: conditions the predicted belief on observation `z` and normalises.
///
/// An observation of probability zero is [`FilterError::ImpossibleObservation`],
/// never a NaN belief.
pub fn update<M: FilterModel>(
    model: &M,
    next_visible: &M::Visible,
    predicted: &[f64],
    action: usize,
    observation: usize,
) -> Result<Vec<f64>, FilterError> {
    check_sizes(model, predicted, action)?;
    if observation >= model.n_observations() {
        return Err(FilterError::Size(format!(
            "observation {observation} out of range (the model has {})",
            model.n_observations()
        )));
    }
    let mut out = vec![0.0; model.n_hidden()];
    model.condition(next_visible, predicted, action, observation, &mut out);
    let total: f64 = out.iter().sum();
    if !(total > 0.0 && total.is_finite()) {
        return Err(FilterError::ImpossibleObservation {
            action,
            observation,
        });
    }
    let inv = 1.0 / total;
    out.iter_mut().for_each(|p| *p *= inv);
    Ok(out)
}

/// One full filter step: predict under `action`, then update on `observation`.
/// Returns the visible part reached and the posterior belief.
pub fn step<M: FilterModel>(
    model: &M,
    visible: &M::Visible,
    belief: &[f64],
    action: usize,
    observation: usize,
) -> Result<(M::Visible, Vec<f64>), FilterError> {
    let predicted = predict(model, visible, belief, action)?;
    let next_visible = model.next_visible(visible, action);
    let posterior = update(model, &next_visible, &predicted, action, observation)?;
    Ok((next_visible, posterior))
}

fn check_sizes<M: FilterModel>(
    model: &M,
    belief: &[f64],
    action: usize,
) -> Result<(), FilterError> {
    if belief.len() != model.n_hidden() {
        return Err(FilterError::Size(format!(
            "belief has {} entries, the model has {} hidden states",
            belief.len(),
            model.n_hidden()
        )));
    }
    if action >= model.n_actions() {
        return Err(FilterError::Size(format!(
            "action {action} out of range (the model has {})",
            model.n_actions()
        )));
    }
    Ok(())
}
