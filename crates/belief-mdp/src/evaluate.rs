//! Honest evaluation by simulation on the real model.

use belief_filter::{Controller, FilterError, GenerativeModel, filter};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::BeliefMdpError;
use crate::params::{Checked, EvaluationParams};

/// One simulated trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trial {
    /// Σ_t γ^t r_t (the plain sum when γ = 1).
    pub reward: f64,
    /// Steps taken.
    pub steps: usize,
    /// Whether the trial ended at a reset (γ = 1 only) rather than the horizon.
    pub ended: bool,
}

/// The outcome of [`evaluate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Every trial, in trial order.
    pub trials: Vec<Trial>,
    /// Mean return.
    pub mean: f64,
    /// Sample standard deviation of the returns (n − 1 in the denominator;
    /// zero for a single trial).
    pub std_dev: f64,
    /// The 95% confidence interval of the mean, `mean ± 1.96 σ/√n`.
    pub ci95: (f64, f64),
    /// Mean number of steps per trial.
    pub mean_steps: f64,
}

impl Evaluation {
    /// Summarises trials (at least one).
    pub fn from_trials(trials: Vec<Trial>) -> Self {
        let n = trials.len() as f64;
        let mean = trials.iter().map(|t| t.reward).sum::<f64>() / n;
        let var = if trials.len() > 1 {
            trials
                .iter()
                .map(|t| (t.reward - mean).powi(2))
                .sum::<f64>()
                / (n - 1.0)
        } else {
            0.0
        };
        let std_dev = var.sqrt();
        let half = 1.96 * std_dev / n.sqrt();
        let mean_steps = trials.iter().map(|t| t.steps as f64).sum::<f64>() / n;
        Self {
            trials,
            mean,
            std_dev,
            ci95: (mean - half, mean + half),
            mean_steps,
        }
    }
}

/// The seed of trial `trial`: a ChaCha8 generator seeded with the master
/// seed, on stream `trial`. Independent of thread count and of how many
/// trials are run.
pub fn trial_rng(master: u64, trial: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(master);
    rng.set_stream(trial as u64);
    rng
}

/// Runs `params.trials` independent trials in parallel, each with a fresh
/// controller from `factory` and its own random stream ([`trial_rng`]).
///
/// A trial draws the true state from the initial belief, then for at most
/// `horizon` steps: the controller acts on the exact belief, the model is
/// simulated, the reward is added (discounted by γ^t), and the belief is
/// filtered exactly on the simulated observation. At a reset the trial ends
/// when γ = 1; when γ < 1 it goes on from a fresh initial state and belief
/// (the controller is told by `reset()`). Results are collected in trial
/// order, so they do not depend on the number of threads.
///
/// An observation the filter gives probability zero is
/// [`BeliefMdpError::ImpossibleObservation`], never a panic.
///
/// # Errors
/// As [`run_trial`], for the first failing trial in trial order.
pub fn evaluate<M, K, F>(
    model: &M,
    factory: F,
    params: &Checked<EvaluationParams>,
) -> Result<Evaluation, BeliefMdpError>
where
    M: GenerativeModel,
    K: Controller<M::Visible>,
    F: Fn() -> K + Sync,
{
    let trials = (0..params.trials)
        .into_par_iter()
        .map(|i| {
            let mut controller = factory();
            run_trial(model, &mut controller, params, i)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Evaluation::from_trials(trials))
}

/// One trial of [`evaluate`].
///
/// # Errors
/// [`BeliefMdpError::ActionOutOfRange`] for an action the model does not have,
/// [`BeliefMdpError::ImpossibleObservation`] when the filter cannot follow the simulation,
/// other filter errors as [`BeliefMdpError::Filter`].
pub fn run_trial<M, K>(
    model: &M,
    controller: &mut K,
    params: &Checked<EvaluationParams>,
    trial: usize,
) -> Result<Trial, BeliefMdpError>
where
    M: GenerativeModel,
    K: Controller<M::Visible> + ?Sized,
{
    let mut rng = trial_rng(params.seed, trial);
    let gamma = model.discount();
    let (mut visible, mut hidden) = model.sample_initial(&mut rng);
    let mut belief = model.initial().1;
    controller.reset();
    let mut reward = 0.0;
    let mut weight = 1.0;
    for step in 0..params.horizon {
        let action = controller.act(&visible, &belief, &mut rng);
        if action >= model.n_actions() {
            return Err(BeliefMdpError::ActionOutOfRange {
                action,
                n_actions: model.n_actions(),
            });
        }
        let outcome = model.step(&visible, hidden, action, &mut rng);
        reward += weight * outcome.reward;
        weight *= gamma;
        if outcome.reset {
            if gamma >= 1.0 {
                return Ok(Trial {
                    reward,
                    steps: step + 1,
                    ended: true,
                });
            }
            (visible, hidden) = model.sample_initial(&mut rng);
            belief = model.initial().1;
            controller.reset();
            continue;
        }
        match filter::step(model, &visible, &belief, action, outcome.observation) {
            Ok((v, b)) => {
                visible = v;
                belief = b;
                hidden = outcome.hidden;
            }
            Err(FilterError::ImpossibleObservation {
                action,
                observation,
            }) => {
                return Err(BeliefMdpError::ImpossibleObservation {
                    trial,
                    step,
                    action,
                    observation,
                });
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok(Trial {
        reward,
        steps: params.horizon,
        ended: false,
    })
}
