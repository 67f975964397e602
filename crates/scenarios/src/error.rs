//! The error type of this crate.

/// What can go wrong building a scenario, solving a heuristic or running an experiment.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// A configuration value that cannot describe a valid problem.
    #[error("invalid configuration: {0}")]
    Config(String),
    /// A configuration file that is not valid TOML for this scenario.
    #[error("cannot parse the configuration: {0}")]
    Parse(String),
    /// A map file could not be read or resampled.
    #[error(transparent)]
    Map(#[from] crate::maps::MapError),
    /// The assembled POMDP failed validation.
    #[error(transparent)]
    Model(#[from] pomdp_model::ModelError),
    /// The Bayes filter failed (an impossible observation or a size mismatch).
    #[error(transparent)]
    Filter(#[from] belief_filter::FilterError),
    /// A PCA or E-PCA fit, projection or reconstruction failed.
    #[error(transparent)]
    Epca(#[from] epca::EpcaError),
    /// Planning on or evaluating a compressed belief MDP failed.
    #[error(transparent)]
    BeliefMdp(#[from] belief_mdp::BeliefMdpError),
    /// Value iteration on the augmented MDP stopped other than by
    /// converging (its cap, or certified divergence with γ = 1).
    #[error(
        "value iteration on the augmented MDP stopped by {} after {} backups; {}",
        info.stop, info.iterations, info.not_converged_hint()
    )]
    AmdpNotSolved {
        /// How value iteration went.
        info: fvi::ViInfo,
    },
    /// Building or solving a tabular MDP failed.
    #[error(transparent)]
    Fvi(#[from] fvi::FviError),
}

/// Parses TOML text into a configuration and checks it: a misfit is
/// [`ScenarioError::Parse`], a value `check` refuses its error.
pub(crate) fn parse_checked<T: serde::de::DeserializeOwned>(
    text: &str,
    check: impl FnOnce(&T) -> Result<(), ScenarioError>,
) -> Result<T, ScenarioError> {
    let value = toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
    check(&value)?;
    Ok(value)
}

/// `Ok` when `value` is a probability; else [`ScenarioError::Config`] naming `name`.
pub(crate) fn check_probability(name: &str, value: f64) -> Result<(), ScenarioError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(ScenarioError::Config(format!(
            "{name} = {value} must lie in [0, 1]"
        )))
    }
}
