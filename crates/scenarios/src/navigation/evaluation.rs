//! Every trial of one controller and its summary: a row of `policy.csv`.

use serde::{Deserialize, Serialize};

use super::trials::{Ending, NavTrial};

/// Every trial of one controller and its summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NavEvaluation {
    /// `epca`, `epca-table2`, `pca`, `pca-table2`, a heuristic's name or `perseus`.
    pub controller: String,
    /// Bases of a compressed controller.
    pub bases: Option<usize>,
    /// The trials, in trial order.
    pub trials: Vec<NavTrial>,
    /// Mean reward.
    pub mean_reward: f64,
    /// Sample standard deviation of the reward.
    pub std_reward: f64,
    /// 95% confidence interval of the mean (mean ± 1.96 σ/√n).
    pub ci95: (f64, f64),
    /// Support points of the belief MDP (compressed controllers only).
    pub support_points: Option<usize>,
    /// Compressions that failed during the trials (compressed controllers only).
    pub compression_failures: Option<usize>,
    /// The planned value at b₀: V(b̃₀) for the compressed controllers; for
    /// the point-based baseline, its lower bound at b₀.
    #[serde(default)]
    pub planned_value: Option<f64>,
    /// The point-based baseline's upper bound at b₀.
    #[serde(default)]
    pub upper_bound: Option<f64>,
    /// How the plan was made, in words (the baseline's budget and stop).
    #[serde(default)]
    pub note: Option<String>,
    /// Wall-clock seconds of planning and of the trials.
    #[serde(default)]
    pub seconds: Option<(f64, f64)>,
}

impl NavEvaluation {
    /// The summary of `trials` (mean, sample standard deviation, 95% CI).
    pub fn new(controller: &str, bases: Option<usize>, trials: Vec<NavTrial>) -> Self {
        let n = trials.len() as f64;
        let mean = trials.iter().map(|t| t.reward).sum::<f64>() / n;
        let var = trials
            .iter()
            .map(|t| (t.reward - mean).powi(2))
            .sum::<f64>()
            / (n - 1.0).max(1.0);
        let half = 1.96 * var.sqrt() / n.sqrt();
        Self {
            controller: controller.to_string(),
            bases,
            trials,
            mean_reward: mean,
            std_reward: var.sqrt(),
            ci95: (mean - half, mean + half),
            support_points: None,
            compression_failures: None,
            planned_value: None,
            upper_bound: None,
            note: None,
            seconds: None,
        }
    }

    /// The share of trials that ended this way.
    pub fn share(&self, ending: Ending) -> f64 {
        self.trials.iter().filter(|t| t.ending == ending).count() as f64 / self.trials.len() as f64
    }

    fn mean(&self, f: impl Fn(&NavTrial) -> f64) -> f64 {
        self.trials.iter().map(f).sum::<f64>() / self.trials.len() as f64
    }

    /// Mean number of motions per trial (the declaration is not one).
    pub fn mean_motions(&self) -> f64 {
        self.mean(|t| t.motions() as f64)
    }

    /// Mean distance (m) from the final true place to the goal.
    pub fn mean_goal_distance(&self) -> f64 {
        self.mean(|t| t.goal_distance)
    }

    /// Mean over trials of the mean distance (m) to the nearest wall along the path.
    pub fn mean_wall_distance(&self) -> f64 {
        self.mean(|t| t.wall_distance)
    }

    /// The `policy.csv` header: the toy's columns, then the map problems'.
    pub const CSV_HEADER: &'static str = "controller,bases,trials,mean_reward,std_reward,ci95_low,ci95_high,\
         goal_rate,wrong_place_rate,undeclared_rate,mean_motions,mean_goal_distance,mean_wall_distance";

    /// One `policy.csv` line (no newline).
    pub fn to_csv_line(&self) -> String {
        format!(
            "{},{},{},{:e},{:e},{:e},{:e},{},{},{},{},{},{}",
            self.controller,
            self.bases.map(|b| b.to_string()).unwrap_or_default(),
            self.trials.len(),
            self.mean_reward,
            self.std_reward,
            self.ci95.0,
            self.ci95.1,
            self.share(Ending::Goal),
            self.share(Ending::WrongPlace),
            self.share(Ending::Undeclared),
            self.mean_motions(),
            self.mean_goal_distance(),
            self.mean_wall_distance()
        )
    }
}
