//! The parts of `report.md` every map scenario writes alike: the header,
//! the policy table, the Perseus baseline's paragraph and the stage times.

use std::fmt::Write as _;

use scenarios::nav::NavProblem;
use scenarios::navigation::{Ending, NavEvaluation};

use super::{Measured, Scenario};

/// A KL or "not fitted".
pub fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("not fitted".to_string(), |v| format!("{v:.4}"))
}

/// The title, the map used (`shared` describes the shared CARMEN map) and the seed.
pub fn header<S: Scenario>(w: &mut String, m: &Measured<S>, title: &str, shared: &str) {
    let _ = writeln!(w, "# {title}\n");
    let _ = writeln!(
        w,
        "Map: `{}` ({}), {} x {} cells of {} m. Seed {}{}.\n",
        m.map_choice.path.display(),
        match m.map_choice.source {
            "--map" => "given by --map".to_string(),
            "shared" => shared.to_string(),
            _ => format!(
                "the project's own drawing `fixtures/{}`; the shared CARMEN map was not found",
                S::FIXTURE_MAP
            ),
        },
        m.map.width(),
        m.map.height(),
        m.map.resolution(),
        m.seed,
        if m.quick {
            "; **--quick run: CI-sized, numbers are not the full experiment's**"
        } else {
            ""
        }
    );
}

/// The policy table: one row per controller of `policy.csv`.
pub fn policy_table<S: Scenario>(w: &mut String, m: &Measured<S>) {
    let _ = writeln!(
        w,
        "| controller | bases | trials | mean reward | 95% CI | at goal | wrong place | never \
         declared | mean motions | final distance to goal (m) | mean distance to wall (m) | \
         value at b₀ (planned; Perseus: bounds) |\n|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for e in &m.policy {
        row(w, e);
    }
}

fn row(w: &mut String, e: &NavEvaluation) {
    let value = match (e.planned_value, e.upper_bound) {
        (Some(lb), Some(ub)) => format!("LB {lb:.1}, UB {ub:.1}"),
        (Some(v), None) => format!("{v:.1}"),
        _ => String::new(),
    };
    let _ = writeln!(
        w,
        "| {} | {} | {} | {:.1} | [{:.1}, {:.1}] | {:.1}% | {:.1}% | {:.1}% | {:.1} | {:.2} | \
         {:.2} | {value} |",
        e.controller,
        e.bases.map(|b| b.to_string()).unwrap_or_default(),
        e.trials.len(),
        e.mean_reward,
        e.ci95.0,
        e.ci95.1,
        100.0 * e.share(Ending::Goal),
        100.0 * e.share(Ending::WrongPlace),
        100.0 * e.share(Ending::Undeclared),
        e.mean_motions(),
        e.mean_goal_distance(),
        e.mean_wall_distance()
    );
}

/// The Perseus row explained: its budget, where it stopped, and E-PCA's
/// planned value and achieved reward beside its bounds.
pub fn perseus<S: Scenario>(w: &mut String, m: &Measured<S>) {
    let Some(b) = m.find("perseus") else {
        return;
    };
    let s = &m.settings.baseline;
    let _ = writeln!(
        w,
        "\nPoint-based baseline (Perseus, issue 15) on the same model and trials: {}; \
         budget {} iterations or {:.0} s, belief set of b₀, {} random steps{}, the beliefs of \
         {} episodes each of `ml` and of the E-PCA controller (on a seed of their own, not the \
         trials'), along which both bounds are backed up in reverse {} times before iteration 1 \
         (a good controller's values reach b₀ at once), grown every {} \
         iterations by {} steps of the lower bound's ε-greedy policy (ε = {}); each upper-bound \
         trial draws its observations, ends where its weighted gap is below {} of gap(b₀), and \
         backs both bounds up along its path; the trials act by \
         the one-step lookahead on the lower bound (docs/wean.md says why). With γ = 1 \
         `at_goal` ends the episode for Perseus as it ends a trial, so its bounds and the \
         achieved rewards measure the same return; with γ < 1 (this run: γ = {}) the bounds \
         are discounted values that also count the episodes after `at_goal` resets, while a \
         trial ends there, so they bound a different return than the rewards (its planning and \
         trial seconds: `timings.csv`).",
        b.note.as_deref().unwrap_or(""),
        s.max_iterations,
        s.time_limit,
        s.belief_steps,
        if s.training_beliefs {
            " and E-PCA's training beliefs"
        } else {
            ""
        },
        super::baseline::ROLLOUTS,
        pbvi::PerseusParams::default().trajectory_sweeps,
        super::baseline::EXPAND_EVERY,
        s.belief_steps,
        pbvi::PerseusParams::default().expand_epsilon,
        super::baseline::TRIAL_CUTOFF,
        m.model.pomdp().discount(),
    );
    if let (Some(e), Some(lb), Some(ub)) = (m.find("epca"), b.planned_value, b.upper_bound) {
        let _ = writeln!(
            w,
            "\nE-PCA beside it: planned V(b̃₀) {}, achieved {:.1} [{:.1}, {:.1}]; Perseus's \
             bounds at b₀ [{lb:.1}, {ub:.1}] (gap {:.1}), achieved {:.1} [{:.1}, {:.1}].",
            e.planned_value
                .map_or("not planned".to_string(), |v| format!("{v:.1}")),
            e.mean_reward,
            e.ci95.0,
            e.ci95.1,
            ub - lb,
            b.mean_reward,
            b.ci95.0,
            b.ci95.1,
        );
    }
}

/// How many training beliefs are confident of the goal (the support
/// points a plan can declare from), and what the compressed controllers'
/// planning and trials cost.
pub fn coverage_and_cost<S: Scenario>(w: &mut String, m: &Measured<S>) {
    let mass = &m.training_goal_mass;
    let count = |t: f64| mass.iter().filter(|&&p| p >= t).count();
    let _ = writeln!(
        w,
        "\nTraining beliefs confident of the goal: {} of {} have P(at the goal) ≥ 0.5, {} \
         have ≥ 0.8; the highest is {:.3}. A plan values `at_goal` only through support \
         points: without confident ones, declaring is worth about the wrong place's reward \
         and the plan never declares.",
        count(0.5),
        mass.len(),
        count(0.8),
        mass.iter().copied().fold(0.0, f64::max)
    );
    for e in m.policy.iter().filter(|e| e.bases.is_some()) {
        let steps: usize = e.trials.iter().map(|t| t.motions() + 1).sum();
        let _ = writeln!(
            w,
            "\n`{}`: {} trials, {steps} controller steps in all (divide its trial seconds in \
             `timings.csv` by this for the cost of a step).",
            e.controller,
            e.trials.len(),
        );
    }
}

/// Where the stage times are: `timings.csv`, not the report, so that two
/// runs with one seed write the same report (issue 16).
pub fn run_time<S: Scenario>(w: &mut String, _m: &Measured<S>) {
    let _ = writeln!(
        w,
        "\nWall-clock seconds per stage are in `timings.csv`, not here, so that two runs \
         with one seed write the same report."
    );
}
