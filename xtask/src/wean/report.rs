//! `report.md`: every claim of the paper about Figures 12, 16 and 17 beside
//! the number this run measured.

use std::fmt::Write as _;

use scenarios::navigation::{Ending, Method};

use crate::mapnav::report::{coverage_and_cost, fmt_opt, header, perseus, policy_table, run_time};
use crate::wean::Measured;
use crate::wean::figures::shown_trial;

/// The report text.
pub fn render(m: &Measured) -> String {
    let mut s = String::new();
    let w = &mut s;
    header(
        w,
        m,
        "Wean Hall: Figures 12, 16 and 17",
        "CARMEN's thickwean.map, the paper's 47.7 m x 17 m map",
    );
    figure12(w, m);
    figures16_17(w, m);
    run_time(w, m);
    s
}

fn figure12(w: &mut String, m: &Measured) {
    let c = &m.settings.compression;
    let free = (0..m.grid.pomdp().n_states())
        .filter(|&s| m.grid.is_free_state(s))
        .count();
    let _ = writeln!(w, "## Figure 12: compressing 799-state beliefs\n");
    let _ = writeln!(
        w,
        "{} states ({} x {} cells at {} m, the whole grid; {free} of them free), {} beliefs \
         from the wandering controller (episodes of {} steps from a uniform belief over the \
         free cells), PCA and E-PCA fitted for 1..{} bases (E-PCA: {} sweeps).\n",
        m.grid.pomdp().n_states(),
        m.grid.map().width(),
        m.grid.map().height(),
        m.grid.map().resolution(),
        m.beliefs.len(),
        c.episode_steps,
        c.max_bases,
        c.epca.max_iterations
    );
    let epca5 = m.kl_at("epca", 5);
    let pca9 = m.kl_at("pca", 9.min(c.max_bases));
    let pca5 = m.kl_at("pca", 5);
    let outside: f64 = (0..m.example.epca.len())
        .filter(|&s| !m.grid.is_free_state(s))
        .map(|s| m.example.epca[s])
        .sum();
    let _ = writeln!(w, "| the paper says | measured |\n|---|---|");
    let _ = writeln!(
        w,
        "| E-PCA's mean KL falls to about 0.02 at 5 bases | {} |",
        fmt_opt(epca5)
    );
    let _ = writeln!(
        w,
        "| PCA is much worse, even at 9 bases | PCA at 5 bases: {}; at {} bases: {} |",
        fmt_opt(pca5),
        9.min(c.max_bases),
        fmt_opt(pca9)
    );
    let pca_rows: Vec<f64> = m
        .compression
        .iter()
        .filter(|r| r.method == "pca")
        .map(|r| r.mean_kl)
        .collect();
    let _ = writeln!(
        w,
        "| PCA improves slowly | PCA's KL over 1..{} bases: {} |",
        pca_rows.len(),
        pca_rows
            .iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        w,
        "| cells outside the map get no mass and E-PCA copes without removing them | {} of the \
         799 states are not free; the 5-basis E-PCA reconstruction of the sample belief puts \
         {outside:.2e} of its mass on them |\n",
        799 - free.min(799)
    );
    let _ = writeln!(
        w,
        "`compression.csv` has every row; `fig12` shows sample belief {} with its 5-basis \
         E-PCA and PCA reconstructions, `fig12c` the KL against bases (the paper draws all \
         three in one figure; ours are two files because the map and the curve use two \
         renderers).\n",
        m.example.index
    );
}

fn figures16_17(w: &mut String, m: &Measured) {
    let nav = &m.model;
    let p = &m.settings.policy;
    let _ = writeln!(w, "## Figures 16 and 17: the corridor\n");
    let _ = writeln!(
        w,
        "{} states: {} positions along the corridor at {} m times 2 headings (the paper: \
         500). Goal at position {}; rewards +{} / {} for `at_goal` at / away from the goal \
         cell, {} per motion, as the paper. Training: {} beliefs; E-PCA and PCA with {} bases \
         (mean KL on the training beliefs {:.4} and {:.4}); at most {} support points; {} \
         trials per controller, horizon {}, the same seeded trials for all.\n",
        nav.pomdp().n_states(),
        nav.n_positions(),
        nav.map().resolution(),
        nav.goal(),
        nav.config().goal_reward,
        nav.config().wrong_goal_reward,
        nav.config().move_reward,
        p.beliefs,
        p.bases,
        m.training_kl(Method::Epca).unwrap_or(f64::NAN),
        m.training_kl(Method::Pca).unwrap_or(f64::NAN),
        p.grid_points,
        p.trials,
        p.horizon
    );
    policy_table(w, m);
    perseus(w, m);
    coverage_and_cost(w, m);
    let find = |name: &str| m.find(name);
    let _ = writeln!(w, "\n| the paper says | measured |\n|---|---|");
    if let Some(ml) = find("ml") {
        let _ = writeln!(
            w,
            "| ML declares the goal in the wrong place about 50% of the time | {:.1}% |",
            100.0 * ml.share(Ending::WrongPlace)
        );
    }
    if let Some(pca) = find("pca") {
        let _ = writeln!(
            w,
            "| PCA rarely declares wrongly, but fails to detect the goal and wastes motion | \
             wrong place {:.1}%, never declared {:.1}%, {:.1} motions per trial |",
            100.0 * pca.share(Ending::WrongPlace),
            100.0 * pca.share(Ending::Undeclared),
            pca.mean_motions()
        );
    }
    if let Some(epca) = find("epca") {
        let top = m
            .policy
            .iter()
            .map(|e| e.mean_reward)
            .fold(f64::NEG_INFINITY, f64::max);
        let best: Vec<&str> = m
            .policy
            .iter()
            .filter(|e| e.mean_reward == top)
            .map(|e| e.controller.as_str())
            .collect();
        let _ = writeln!(
            w,
            "| E-PCA is best | E-PCA {:.1}; the highest mean, {top:.1}, is {} |",
            epca.mean_reward,
            best.join(", ")
        );
        let margin = 5;
        let end = nav.n_positions() - 1;
        let passed = epca
            .trials
            .iter()
            .filter(|t| t.passed_goal(nav.goal(), margin))
            .count();
        let to_end = epca
            .trials
            .iter()
            .filter(|t| {
                let start = t.positions[0] as usize;
                let far_end = if start <= nav.goal() { end } else { 0 };
                t.reached_after_passing(nav.goal(), margin, far_end, 5)
            })
            .count();
        let [dx, dy] = p.landmark.unwrap_or(nav.config().goal);
        let door = nav.nearest_position(dx, dy);
        let to_door = epca
            .trials
            .iter()
            .filter(|t| t.reached_after_passing(nav.goal(), margin, door, 5))
            .count();
        let returned = epca
            .trials
            .iter()
            .filter(|t| {
                t.ending == Ending::Goal && t.reached_after_passing(nav.goal(), margin, door, 5)
            })
            .count();
        let n = epca.trials.len() as f64;
        let _ = writeln!(
            w,
            "| the E-PCA robot drives past the goal (to the lab door) to learn its orientation \
             before returning | {:.1}% of E-PCA trials pass the goal by at least 1 m; {:.1}% \
             pass it and come within 1 m of the lab door (position {door}); {:.1}% do that and \
             then declare at the goal; {:.1}% pass it and reach within 1 m of the corridor's \
             far end |",
            100.0 * passed as f64 / n,
            100.0 * to_door as f64 / n,
            100.0 * returned as f64 / n,
            100.0 * to_end as f64 / n
        );
        let k = shown_trial(nav, epca);
        let _ = writeln!(
            w,
            "\n`fig16` draws E-PCA trial {k} (the first that started at the first start); \
             `fig17` the mean reward with its 95% CI per controller."
        );
        if let Some(ml) = find("ml") {
            let disjoint = epca.ci95.0 > ml.ci95.1;
            let _ = writeln!(
                w,
                "E-PCA's interval {} ML's.",
                if disjoint {
                    "lies entirely above"
                } else {
                    "does not lie entirely above"
                }
            );
        }
    }
}
