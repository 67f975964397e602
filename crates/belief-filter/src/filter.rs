//! The exact Bayes filter: predict (eq. 34), observation likelihoods
//! (eq. 36) and update (eq. 35).

use crate::{FilterError, FilterModel};

/// Eq. 34: the belief after `action`, before the observation.
///
/// # Errors
/// [`FilterError::BeliefLength`] or [`FilterError::OutOfRange`] for a belief or action that
/// does not fit the model.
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
///
/// # Errors
/// As [`predict`].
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
///
/// # Errors
/// As [`predict`], [`FilterError::OutOfRange`] for an observation the model does not have, and
/// [`FilterError::ImpossibleObservation`] when p(z|b_a) = 0.
pub fn update<M: FilterModel>(
    model: &M,
    next_visible: &M::Visible,
    predicted: &[f64],
    action: usize,
    observation: usize,
) -> Result<Vec<f64>, FilterError> {
    check_sizes(model, predicted, action)?;
    if observation >= model.n_observations() {
        return Err(FilterError::OutOfRange {
            what: "observation",
            index: observation,
            count: model.n_observations(),
        });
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
    // Divide rather than multiply by 1/total: for a subnormal total the
    // reciprocal overflows to infinity and would turn the belief into NaN.
    out.iter_mut().for_each(|p| *p /= total);
    Ok(out)
}

/// One full filter step: predict under `action`, then update on `observation`.
/// Returns the visible part reached and the posterior belief.
///
/// # Errors
/// As [`predict`] and [`update`].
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
        return Err(FilterError::BeliefLength {
            expected: model.n_hidden(),
            found: belief.len(),
        });
    }
    if action >= model.n_actions() {
        return Err(FilterError::OutOfRange {
            what: "action",
            index: action,
            count: model.n_actions(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use pomdp_model::{CsrMatrix, Pomdp, Space};

    use super::*;

    /// An observation whose probability is subnormal (≈ 1e-310): its
    /// reciprocal overflows, yet the posterior must still be a distribution.
    #[test]
    fn a_subnormal_observation_probability_still_gives_a_distribution() {
        let tiny = 1e-310;
        let model = Pomdp::builder(Space::numbered(2), Space::numbered(1), Space::numbered(2))
            .observation(
                0,
                CsrMatrix::from_triplets(
                    2,
                    2,
                    [(0, 0, tiny), (0, 1, 1.0), (1, 0, 2.0 * tiny), (1, 1, 1.0)],
                )
                .unwrap(),
            )
            .build()
            .unwrap();
        let posterior = update(&model, &(), &[0.5, 0.5], 0, 0).unwrap();
        assert!(posterior.iter().all(|p| p.is_finite()));
        assert!((posterior[0] - 1.0 / 3.0).abs() < 1e-12);
        assert!((posterior[1] - 2.0 / 3.0).abs() < 1e-12);
    }
}
