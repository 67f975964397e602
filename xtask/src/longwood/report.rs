//! `report.md`: every claim of the paper about Figures 2, 4, 13 and 18
//! beside the number this run measured.

use std::fmt::Write as _;

use scenarios::navigation::{Ending, Method, NavEvaluation, NavHeuristic, PARTICLE_EVERY};

use crate::longwood::Measured;
use crate::mapnav::report::{coverage_and_cost, fmt_opt, header, perseus, policy_table, run_time};

fn find<'a>(m: &'a Measured, name: &str) -> Option<&'a NavEvaluation> {
    m.find(name)
}

/// The report text.
pub fn render(m: &Measured) -> String {
    let mut s = String::new();
    let w = &mut s;
    header(
        w,
        m,
        "Longwood: Figures 2, 4, 13 and 18",
        "CARMEN's longwood.map, the paper's 53.6 m x 37.9 m map",
    );
    figure13(w, m);
    figure4(w, m);
    figure18(w, m);
    after_seeing(w, m);
    run_time(w, m);
    s
}

fn figure13(w: &mut String, m: &Measured) {
    let c = &m.settings.compression;
    let free = (0..m.grid.pomdp().n_states())
        .filter(|&s| m.grid.is_free_state(s))
        .count();
    let _ = writeln!(w, "## Figure 13: compressing Longwood beliefs\n");
    let _ = writeln!(
        w,
        "{} states ({} x {} cells at {} m, the whole grid; {free} of them free; the state is \
         the cell, without heading, as the paper's count), {} beliefs from the wandering \
         controller (episodes of {} steps from a uniform belief over the free cells, four \
         world-aligned 2 m beams), PCA and E-PCA for 1..{} bases (E-PCA: {} sweeps).\n",
        m.grid.pomdp().n_states(),
        m.grid.map().width(),
        m.grid.map().height(),
        m.grid.map().resolution(),
        m.beliefs.len(),
        c.episode_steps,
        c.max_bases,
        c.epca.max_iterations
    );
    let _ = writeln!(w, "| bases | PCA mean KL | E-PCA mean KL |\n|---|---|---|");
    for l in 1..=c.max_bases {
        let _ = writeln!(
            w,
            "| {l} | {} | {} |",
            fmt_opt(m.kl_at("pca", l)),
            fmt_opt(m.kl_at("epca", l))
        );
    }
    let (e6, e_last) = (m.kl_at("epca", 6), m.kl_at("epca", c.max_bases));
    let _ = writeln!(
        w,
        "\n| paper's claim | measured |\n|---|---|\n\
         | E-PCA's KL falls very close to 0 around 6 bases | {} at 6 bases |\n\
         | minimal improvement thereafter | {} at {} bases |\n",
        fmt_opt(e6),
        fmt_opt(e_last),
        c.max_bases
    );
}

fn figure4(w: &mut String, m: &Measured) {
    let f = &m.extra;
    let _ = writeln!(w, "## Figure 4: compact vs spread beliefs\n");
    let _ = writeln!(
        w,
        "(a) is sample belief {} ({:.0}% of its mass within 1.5 m of its most likely cell; \
         the median-entropy belief among those with at least 90%); (b) is drawn, not \
         collected: {} Gaussians of sigma {} m at random cells of the whole grid. Both are \
         projected onto the {}-basis E-PCA model of Figure 13 and reconstructed.\n",
        f.compact_index,
        100.0 * f.compact_mass_near_mode,
        f.spread_modes,
        f.spread_sigma,
        f.bases
    );
    let _ = writeln!(
        w,
        "| paper's claim | measured |\n|---|---|\n\
         | real beliefs are compact and E-PCA represents them well | KL(a) = {:.4} |\n\
         | an implausible spread belief need not be represented | KL(b) = {:.4} |\n",
        f.compact_kl, f.spread_kl
    );
}

fn figure18(w: &mut String, m: &Measured) {
    let h = &m.model;
    let p = &m.settings.policy;
    let _ = writeln!(w, "## Figures 2 and 18: navigation with a 2 m laser\n");
    let _ = writeln!(
        w,
        "{} states ({} free cells of {} m x 4 headings), actions forward, turn_left, \
         turn_right, at_goal; {} beams of at most 2 m relative to the heading; goal ({}, {}) \
         within {} m; b0 two modes at the bottom right. E-PCA with {} bases fitted to {} \
         training beliefs (mean KL on them {:.4}), at most {} support points; {} trials per \
         controller (the Table-2 controller: the first {}), horizon {}, the same seeded trials \
         for all.\n",
        h.pomdp().n_states(),
        h.n_cells(),
        h.map().resolution(),
        h.config().beams.len(),
        h.config().goal[0],
        h.config().goal[1],
        h.config().goal_tolerance,
        p.bases,
        p.beliefs,
        m.training_kl(Method::Epca).unwrap_or(f64::NAN),
        p.grid_points,
        p.trials,
        p.table2_trials,
        p.horizon
    );
    policy_table(w, m);
    perseus(w, m);
    coverage_and_cost(w, m);
    let num = |name: &str, f: &dyn Fn(&NavEvaluation) -> f64| {
        find(m, name).map_or("not run".to_string(), |e| format!("{:.2}", f(e)))
    };
    let goal_rate = |e: &NavEvaluation| 100.0 * e.share(Ending::Goal);
    // Whether `a`'s statistic is below (`less`) or above `b`'s in this run.
    let verdict = |a: &str, b: &str, f: &dyn Fn(&NavEvaluation) -> f64, less: bool| match (
        find(m, a),
        find(m, b),
    ) {
        (Some(x), Some(y)) if (f(x) < f(y)) == less && f(x) != f(y) => "holds here",
        (Some(_), Some(_)) => "**does not hold here**",
        _ => "not run",
    };
    let disjoint = match (find(m, "epca"), find(m, "ml")) {
        (Some(x), Some(y)) if x.ci95.0 > y.ci95.1 => "holds here (disjoint CIs)",
        (Some(x), Some(y)) if x.mean_reward > y.mean_reward => "higher mean, **CIs overlap**",
        (Some(_), Some(_)) => "**does not hold here**",
        _ => "not run",
    };
    let _ = writeln!(
        w,
        "\n| paper's claim | measured | verdict |\n|---|---|---|\n\
         | E-PCA follows a \"coastal\" trajectory (nearer walls than the conventional planner) \
         | mean distance to the nearest wall: E-PCA {} m, conventional (ml) {} m, AMDP {} m, entropy {} m | {} |\n\
         | E-PCA reaches the goal more accurately than the AMDP | final distance to the goal: \
         E-PCA {} m, AMDP {} m | {} |\n\
         | the conventional planner fails more often | at the goal: E-PCA {}%, conventional (ml) {}% | {} |\n\
         | E-PCA beats the conventional planner | mean reward: E-PCA {}, conventional (ml) {} | {} |\n",
        num("epca", &|e| e.mean_wall_distance()),
        num("ml", &|e| e.mean_wall_distance()),
        num("amdp", &|e| e.mean_wall_distance()),
        num("entropy", &|e| e.mean_wall_distance()),
        verdict("epca", "ml", &|e| e.mean_wall_distance(), true),
        num("epca", &|e| e.mean_goal_distance()),
        num("amdp", &|e| e.mean_goal_distance()),
        verdict("epca", "amdp", &|e| e.mean_goal_distance(), true),
        num("epca", &goal_rate),
        num("ml", &goal_rate),
        verdict("epca", "ml", &goal_rate, false),
        num("epca", &|e| e.mean_reward),
        num("ml", &|e| e.mean_reward),
        disjoint,
    );
    if let Some(e) = find(m, "epca") {
        let _ = writeln!(
            w,
            "E-PCA declared at the goal in {:.1}% of its trials: the path comparisons above \
             mean something only for a policy that gets there (one that stays near its start \
             can be \"near walls\" and \"closer\" than another failure).\n",
            100.0 * e.share(Ending::Goal)
        );
    }
    let _ = writeln!(
        w,
        "The paper's first claim about Figure 18(c), that the E-PCA policy first turns \
         toward the nearest wall, is to be judged on `fig18` (trial 0 with particles every \
         {} steps); `fig02` sets the conventional planner's trial 0 beside it.",
        PARTICLE_EVERY
    );
}

/// The settings chosen after seeing results, said as the issue asks.
fn after_seeing(w: &mut String, m: &Measured) {
    let p = &m.settings.policy;
    let bins: Vec<String> = m
        .settings
        .policy
        .heuristics
        .iter()
        .filter_map(|h| match h {
            NavHeuristic::Amdp { entropy_bins, .. } => Some(entropy_bins.to_string()),
            _ => None,
        })
        .collect();
    let _ = writeln!(
        w,
        "\n## Choices made after seeing results\n\n\
         - γ = {} for the headed problem, not the paper's 1: with γ = 1 the first quick run's \
         nearest-neighbour belief MDP had self-loops worth −∞ and the plan declared at once.\n\
         - the AMDP's entropy bins: {}; 12 bins did not finish in 10 minutes at the quick size.\n\
         - `--quick` runs the headed problem at {} m cells ({} states here), after a 1 m quick \
         run took 12 minutes.\n\
         - the training beliefs and the E-PCA controller, chosen after earlier runs \
         (docs/longwood.md gives those runs): {} training beliefs (random motion \
         {}, else the collector's `{}` motion), posterior values capped by the MDP bound \
         (`{}`), `at_goal` ending the plan's episode: {}, the mean over the {} nearest support \
         beliefs.\n\
         docs/longwood.md gives each reason in full.",
        m.model.pomdp().discount(),
        if bins.is_empty() {
            "no AMDP in this run".to_string()
        } else {
            bins.join(", ")
        },
        m.settings
            .quick
            .resolution
            .map_or("unchanged".to_string(), |r| r.to_string()),
        if m.quick {
            m.model.pomdp().n_states().to_string()
        } else {
            "not this run".to_string()
        },
        p.beliefs,
        p.explore_probability,
        serde_name(&p.collector_motion),
        serde_name(&p.cap),
        p.declare_ends_episode,
        p.neighbours
    );
}

/// A setting's name as the config file spells it (`ml`, `residual`, …).
fn serde_name<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_value(value)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_else(|| "?".to_string())
}
