//! `report.md`: every claim of the paper about Figures 2, 4, 13 and 18
//! beside the number this run measured.

use std::fmt::Write as _;

use scenarios::longwood::HeadedEvaluation;
use scenarios::wean::Ending;

use crate::longwood::Measured;

fn kl_at(m: &Measured, method: &str, bases: usize) -> Option<f64> {
    m.compression
        .iter()
        .find(|r| r.method == method && r.bases == bases)
        .map(|r| r.mean_kl)
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map_or("not fitted".to_string(), |v| format!("{v:.4}"))
}

fn find<'a>(m: &'a Measured, name: &str) -> Option<&'a HeadedEvaluation> {
    m.policy.iter().find(|e| e.controller == name)
}

/// The report text.
pub fn render(m: &Measured) -> String {
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(w, "# Longwood: Figures 2, 4, 13 and 18\n");
    let _ = writeln!(
        w,
        "Map: `{}` ({}). Seed {}{}.\n",
        m.map_choice.path.display(),
        match m.map_choice.source {
            "--map" => "given by --map",
            "shared" => "CARMEN's longwood.map, the paper's 53.6 m x 37.9 m map",
            _ => "the project's own Longwood-like drawing; the shared CARMEN map was not found",
        },
        m.seed,
        if m.quick {
            "; **--quick run: CI-sized, numbers are not the full experiment's**"
        } else {
            ""
        }
    );
    figure13(w, m);
    figure4(w, m);
    figure18(w, m);
    let _ = writeln!(
        w,
        "\nWall-clock seconds per stage are in `timings.csv`, not here, so that two runs \
         with one seed write the same report."
    );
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
            fmt_opt(kl_at(m, "pca", l)),
            fmt_opt(kl_at(m, "epca", l))
        );
    }
    let (e6, e_last) = (kl_at(m, "epca", 6), kl_at(m, "epca", c.max_bases));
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
    let f = &m.figure4;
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
    let h = &m.headed;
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
        m.policy_kl,
        p.grid_points,
        p.trials,
        p.table2_trials,
        p.horizon
    );
    let _ = writeln!(
        w,
        "| controller | trials | mean reward | 95% CI | at goal | wrong place | never declared \
         | actions | final distance to goal (m) | mean distance to wall (m) |\n\
         |---|---|---|---|---|---|---|---|---|---|"
    );
    for e in &m.policy {
        let _ = writeln!(
            w,
            "| {}{} | {} | {:.1} | [{:.1}, {:.1}] | {:.1}% | {:.1}% | {:.1}% | {:.1} | {:.2} | {:.2} |",
            e.controller,
            e.bases.map(|b| format!(" ({b} bases)")).unwrap_or_default(),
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
    let num = |name: &str, f: &dyn Fn(&HeadedEvaluation) -> f64| {
        find(m, name).map_or("not run".to_string(), |e| format!("{:.2}", f(e)))
    };
    let goal_rate = |e: &HeadedEvaluation| 100.0 * e.share(Ending::Goal);
    // Whether `a`'s statistic is below (`less`) or above `b`'s in this run.
    let verdict = |a: &str, b: &str, f: &dyn Fn(&HeadedEvaluation) -> f64, less: bool| match (
        find(m, a),
        find(m, b),
    ) {
        (Some(x), Some(y)) if (f(x) < f(y)) == less && f(x) != f(y) => "holds here",
        (Some(_), Some(_)) => "**does not hold here**",
        _ => "not run",
    };
    let disjoint = match (find(m, "epca"), find(m, "mdp")) {
        (Some(x), Some(y)) if x.ci95.0 > y.ci95.1 => "holds here (disjoint CIs)",
        (Some(x), Some(y)) if x.mean_reward > y.mean_reward => "higher mean, **CIs overlap**",
        (Some(_), Some(_)) => "**does not hold here**",
        _ => "not run",
    };
    let _ = writeln!(
        w,
        "\n| paper's claim | measured | verdict |\n|---|---|---|\n\
         | E-PCA follows a \"coastal\" trajectory (nearer walls than the conventional planner) \
         | mean distance to the nearest wall: E-PCA {} m, MDP {} m, AMDP {} m, entropy {} m | {} |\n\
         | E-PCA reaches the goal more accurately than the AMDP | final distance to the goal: \
         E-PCA {} m, AMDP {} m | {} |\n\
         | the conventional planner fails more often | at the goal: E-PCA {}%, MDP {}% | {} |\n\
         | E-PCA beats the conventional planner | mean reward: E-PCA {}, MDP {} | {} |\n",
        num("epca", &|e| e.mean_wall_distance()),
        num("mdp", &|e| e.mean_wall_distance()),
        num("amdp", &|e| e.mean_wall_distance()),
        num("entropy", &|e| e.mean_wall_distance()),
        verdict("epca", "mdp", &|e| e.mean_wall_distance(), true),
        num("epca", &|e| e.mean_goal_distance()),
        num("amdp", &|e| e.mean_goal_distance()),
        verdict("epca", "amdp", &|e| e.mean_goal_distance(), true),
        num("epca", &goal_rate),
        num("mdp", &goal_rate),
        verdict("epca", "mdp", &goal_rate, false),
        num("epca", &|e| e.mean_reward),
        num("mdp", &|e| e.mean_reward),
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
        scenarios::longwood::PARTICLE_EVERY
    );
}
