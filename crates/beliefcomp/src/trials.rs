//! What `solve` and `evaluate` share: the options of the evaluation trials,
//! the model's summary line and the JSON fields of the model and of an
//! evaluation.

use std::path::Path;

use belief_mdp::{Checked, Evaluation, EvaluationParams};
use pomdp_model::Pomdp;
use serde_json::Value;

use crate::checks::Health;
use crate::solve::{ControllerChoice, finite_or_null};

/// The options of the seeded evaluation trials.
#[derive(clap::Args, Debug)]
pub struct TrialArgs {
    /// Number of evaluation trials.
    #[arg(long, default_value_t = 1000)]
    pub trials: usize,
    /// Steps per trial at most (default: the first H with γ^H ≤ 1e-4 when
    /// γ < 1, 1,000 when γ = 1).
    #[arg(long)]
    pub horizon: Option<usize>,
    /// The online controller evaluated.
    #[arg(long, value_enum, default_value = "lookahead")]
    pub controller: ControllerChoice,
    /// Make controller failures, fallback steps and non-finite values an
    /// error (exit status 1) instead of a notice on stderr.
    #[arg(long)]
    pub strict: bool,
}

impl TrialArgs {
    /// The horizon given, or the default for the model's discount.
    pub fn horizon(&self, model: &Pomdp) -> usize {
        self.horizon
            .unwrap_or_else(|| EvaluationParams::default_horizon(model.discount()))
    }

    /// The checked evaluation parameters for `model`, trials seeded by `seed`.
    ///
    /// # Errors
    /// The rule of [`EvaluationParams::check`] that the options break.
    pub fn params(&self, model: &Pomdp, seed: u64) -> anyhow::Result<Checked<EvaluationParams>> {
        let params = EvaluationParams {
            trials: self.trials,
            horizon: self.horizon(model),
            seed,
        };
        Ok(params.check()?)
    }
}

/// Prints the model's line of the text report: file, sizes and discount.
pub fn print_model(file: &Path, model: &Pomdp) {
    println!(
        "model        {}: {} states, {} actions, {} observations, discount {}",
        file.display(),
        model.n_states(),
        model.n_actions(),
        model.n_observations(),
        model.discount()
    );
}

/// The JSON object `fields` with the model's own fields added: file,
/// sizes and discount.
pub fn with_model(file: &Path, model: &Pomdp, fields: Value) -> Value {
    let model = serde_json::json!({
        "file": file.display().to_string(),
        "states": model.n_states(),
        "actions": model.n_actions(),
        "observations": model.n_observations(),
        "discount": model.discount(),
    });
    merged(model, fields)
}

/// The JSON fields of an evaluation: returns, steps and its health.
pub fn evaluation_json(
    eval: &Evaluation,
    health: &Health,
    trial: &TrialArgs,
    horizon: usize,
) -> Value {
    serde_json::json!({
        "mean_reward": finite_or_null(eval.mean),
        "std_reward": finite_or_null(eval.std_dev),
        "ci95_low": finite_or_null(eval.ci95.0),
        "ci95_high": finite_or_null(eval.ci95.1),
        "controller": format!("{:?}", trial.controller).to_lowercase(),
        "trials": eval.trials.len(),
        "horizon": horizon,
        "mean_steps": eval.mean_steps,
        "controller_failures": health.failures,
        "fallback_steps": health.fallbacks,
        "fallback_share": health.fallback_share(),
        "non_finite": health.non_finite,
    })
}

/// The fields of two JSON objects in one (`b`'s win a clash).
pub fn merged(mut a: Value, b: Value) -> Value {
    if let (Some(a), Value::Object(b)) = (a.as_object_mut(), b) {
        a.extend(b);
    }
    a
}
