//! `report.md` of the people-finding reproduction: every claim of section 7
//! and 8 beside the number this run measured.

use std::fmt::Write;

use super::Measured;

/// The report.
pub fn render(m: &Measured) -> String {
    let mut r = String::new();
    let s = &m.settings;
    let _ = writeln!(
        r,
        "# Finding people (section 7, Figures 19-22; section 8, Figure 23)\n"
    );
    let _ = writeln!(
        r,
        "Map: {} ({})\n",
        m.map_choice.path.display(),
        m.map_choice.source
    );
    let _ = writeln!(
        r,
        "{}Seed {}. Person grid {} m: {} person cells (+1 `found` state); {} robot poses at {} m; \
         {} sample beliefs ({} distinct). The problem and every constant: docs/people.md.\n",
        if m.quick {
            "**Quick run (CI size): the numbers below are not the full experiment.** "
        } else {
            ""
        },
        m.seed,
        s.problem.person_cells.resolution,
        m.model.n_cells(),
        m.model.layout().nodes().len(),
        s.problem.robot_cells.resolution,
        m.beliefs.len(),
        m.beliefs.distinct(),
    );

    let kl = |method: &str, bases: usize| {
        m.compression
            .iter()
            .find(|e| e.method == method && e.bases == bases)
            .map(|e| e.mean_kl)
    };
    let c = &s.compression;
    let _ = writeln!(r, "## Figure 19: representing the beliefs\n");
    match (
        kl("epca", c.epca_controller_bases),
        kl("pca", c.pca_controller_bases),
    ) {
        (Some(e), Some(p)) => {
            let _ = writeln!(
                r,
                "Paper: E-PCA with 6 bases represents these beliefs qualitatively well, PCA with 40 does not. \
                 Measured mean KL(b ‖ r) over the sample beliefs: E-PCA {} bases **{e:.4}**, PCA {} bases **{p:.4}** \
                 (PCA shifted non-negative and renormalised, footnote 4). {}\n",
                c.epca_controller_bases,
                c.pca_controller_bases,
                if e < p {
                    "E-PCA is the better representation here, as in the paper."
                } else {
                    "Here PCA's KL is not worse than E-PCA's: this run does not reproduce the paper's claim."
                }
            );
        }
        _ => {
            let _ = writeln!(
                r,
                "The controllers' numbers of bases are not both in compression.csv.\n"
            );
        }
    }
    let _ = writeln!(
        r,
        "`compression.csv` (all rows), fig19 shows belief {} and both reconstructions as particles.\n",
        m.example.0
    );
    let _ = writeln!(
        r,
        "| method | bases | mean KL | std KL |\n|---|---|---|---|"
    );
    for e in &m.compression {
        let _ = writeln!(
            r,
            "| {} | {} | {:.4} | {:.4} |",
            e.method, e.bases, e.mean_kl, e.std_kl
        );
    }

    let _ = writeln!(r, "\n## Figure 22: time to find\n");
    let _ = writeln!(
        r,
        "{} seeded trials per controller, the same person paths for all (common random numbers), at most {} steps; \
         a trial not found counts {} steps (the mean is then a lower bound).\n",
        s.policy.trials, s.policy.horizon, s.policy.horizon
    );
    let _ = writeln!(
        r,
        "| controller | bases | mean steps | 95% CI | found |\n|---|---|---|---|---|"
    );
    for p in &m.policy {
        let _ = writeln!(
            r,
            "| {} | {} | {:.1} | [{:.1}, {:.1}] | {:.1}% |",
            p.controller,
            p.bases,
            p.mean_time,
            p.ci95.0,
            p.ci95.1,
            100.0 * p.found_rate
        );
    }
    let row = |name: &str| m.policy.iter().find(|p| p.controller == name);
    if let (Some(bound), Some(e), Some(pca), Some(mdp)) =
        (row("fully observable"), row("epca"), row("pca"), row("mdp"))
    {
        let _ = writeln!(
            r,
            "\n- Paper: the best E-PCA controller is close to the fully observable bound. Measured: E-PCA {:.1} vs bound {:.1} ({:.2}×).",
            e.mean_time,
            bound.mean_time,
            e.mean_time / bound.mean_time
        );
        let _ = writeln!(
            r,
            "- Paper: PCA is about 6× worse than the best E-PCA. Measured: PCA {:.1} vs E-PCA {:.1} ({:.2}×).",
            pca.mean_time,
            e.mean_time,
            pca.mean_time / e.mean_time
        );
        let _ = writeln!(
            r,
            "- E-PCA vs the MDP heuristic: {:.1} vs {:.1}; the CIs {}.",
            e.mean_time,
            mdp.mean_time,
            if e.ci95.1 < mdp.ci95.0 {
                "are disjoint, E-PCA better"
            } else if mdp.ci95.1 < e.ci95.0 {
                "are disjoint, the MDP heuristic better"
            } else {
                "overlap"
            }
        );
        let _ = writeln!(
            r,
            "- Compressed controllers' failures (compressions or action models that failed, fallbacks): PCA {}, E-PCA {}.",
            pca.failures, e.failures
        );
    }
    if let (Some(e), Some(refined), Some(mdp)) = (row("epca"), row("refined epca"), row("mdp")) {
        let _ = writeln!(
            r,
            "- Paper: refinement improves on the fixed discretisation substantially. Measured: Refined E-PCA {:.1} [{:.1}, {:.1}] \
             vs E-PCA {:.1} [{:.1}, {:.1}] ({}); vs the MDP heuristic {:.1}: the CIs {}. Refined E-PCA's failures: {}.",
            refined.mean_time,
            refined.ci95.0,
            refined.ci95.1,
            e.mean_time,
            e.ci95.0,
            e.ci95.1,
            if refined.ci95.1 < e.ci95.0 {
                "disjoint CIs, refinement better"
            } else if e.ci95.1 < refined.ci95.0 {
                "disjoint CIs, refinement worse"
            } else {
                "the CIs overlap"
            },
            mdp.mean_time,
            if refined.ci95.1 < mdp.ci95.0 {
                "are disjoint, Refined E-PCA better"
            } else if mdp.ci95.1 < refined.ci95.0 {
                "are disjoint, the MDP heuristic better"
            } else {
                "overlap"
            },
            refined.failures
        );
    }
    if let (Some(e), Some(t2)) = (row("epca"), row(super::PAPER_ROW)) {
        let _ = writeln!(
            r,
            "- Ours beside the paper's: `epca` keeps the exact belief at each support point and acts by lookahead on the \
             exact belief; `{}` is Table 2 as written (the belief of a support point recovered from its coordinates, eq. 28; \
             the action greedy on the model at b̃), on the same support and the same trials: {:.1} [{:.1}, {:.1}], {:.1}% \
             found, against {:.1} [{:.1}, {:.1}] for ours (failures: {}). Figure 22 shows both rows.",
            super::PAPER_ROW,
            t2.mean_time,
            t2.ci95.0,
            t2.ci95.1,
            100.0 * t2.found_rate,
            e.mean_time,
            e.ci95.0,
            e.ci95.1,
            t2.failures
        );
        let _ = writeln!(
            r,
            "- Choices made after seeing results (quick runs; docs/people.md, \"Planning\"): refinement episodes without \
             exploration, 50 per round; nearest neighbours by distance between coordinates, not between reconstructions \
             (`search.by_reconstruction` off); only the beliefs whose next point T̃* mispredicts are added \
             (`refine.every_visit` off); the beliefs of the policy's own `not seen` path added every round \
             (`refine.path_points` {}); successor disagreement (`refine.successor_points` {}); a lookahead of {} steps \
             (`policy.lookahead`).",
            if s.policy.refine.path_points {
                "on"
            } else {
                "off"
            },
            s.policy.refine.successor_points,
            s.policy.lookahead
        );
    }
    let _ = writeln!(
        r,
        "- Point-based baseline (Perseus, issue 15): as a flat POMDP this problem has {} × {} = {} product \
         states (person cells and `found`, times robot poses); what Perseus reached on it within its budget is \
         the paragraph after the plans' table below.",
        m.model.n_cells() + 1,
        m.model.layout().nodes().len(),
        (m.model.n_cells() + 1) * m.model.layout().nodes().len()
    );
    let rf = &s.policy.refine;
    let _ = writeln!(
        r,
        "\nRefinement (`scenarios::people::refine_exact`): per round {} episodes of at most {} steps with the current \
         policy and random moves with probability {}; a (support point, action) pair with at least {} visits whose simulated \
         next-point distribution differs from T̃* by more than {} (total variation) is split (of the beliefs seen in it, the \
         one nearest their mean joins its pose, with its exact belief); at most {} new points per round, at most {} rounds, \
         each followed by a rebuild; {}.\n",
        rf.episodes,
        rf.horizon,
        rf.explore_probability,
        rf.min_visits,
        rf.threshold,
        rf.max_new_points,
        rf.rounds,
        if rf.path_points {
            "every round also adds every belief of the current policy's `not seen` path at its pose"
        } else {
            "the policy's own path is not added"
        }
    );
    let _ = writeln!(
        r,
        "| round | points before | judged pairs | largest disagreement | added | V(b̃₀) after |\n|---|---|---|---|---|---|"
    );
    for (i, (before, judged, tv, added, v0)) in m.refine_rounds.iter().enumerate() {
        let _ = writeln!(
            r,
            "| {} | {before} | {judged} | {tv:.3} | {added} | {v0:.1} |",
            i + 1
        );
    }
    let _ = writeln!(r);
    let q = &s.policy.search;
    let _ = writeln!(
        r,
        "Planning (docs/people.md): the support points are the beliefs of {} search paths per collector (the MDP heuristic, \
         Densest, Closest; random moves with probability {}; at most {} steps; `not seen` at every step), each compressed and put \
         at the pose where it was seen: at most {} per pose for E-PCA, {} for PCA (the paper's PCA controller had \"500 grid \
         points\"), plus b̃₀ at every pose; 1-nearest-neighbour within the pose. A support point keeps the belief it was \
         compressed from: its row of T̃* filters that exact belief (Table 2 filters the reconstruction instead, which refills the \
         area just seen: see docs/people.md), and the controllers act by a {}-step lookahead on the exact belief (the exact filter \
         along every sequence of moves), each belief at the leaves compressed and valued at its nearest support point. Value \
         iteration runs at most {} backups (the finite-horizon value). The paper does not say how the robot pose entered its \
         support sets, so these are ours.\n",
        q.episodes,
        q.explore_probability,
        q.horizon,
        q.per_pose,
        q.pca_per_pose,
        s.policy.lookahead,
        s.policy.backups
    );
    let _ = writeln!(
        r,
        "| controller | support points | build (s) | successors at the parent's belief | successors at b̃₀ | V range |\n|---|---|---|---|---|---|"
    );
    for (name, points, secs, st) in &m.plans {
        let _ = writeln!(
            r,
            "| {name} | {points} | {secs:.1} | {:.1}% | {:.1}% | [{:.1}, {:.1}] |",
            100.0 * st.same_belief,
            100.0 * st.to_initial,
            st.value_range.0,
            st.value_range.1
        );
    }

    super::baseline::report(&mut r, &m.perseus);

    let _ = writeln!(r, "\n## Figures 20 and 21: one trajectory each\n");
    let _ = writeln!(
        r,
        "Trial 0 of the evaluation (the same person path): the MDP heuristic took {} steps, the E-PCA controller {} steps \
         (the last frame is the step the person was found, if found). The paper chose the worst-case start for each planner; \
         we show the first trial, not chosen.\n",
        m.trajectories.0.len().saturating_sub(1),
        m.trajectories.1.len().saturating_sub(1)
    );

    let _ = writeln!(r, "## Figure 23: fit time (section 8)\n");
    let _ = writeln!(
        r,
        "The sample beliefs laid on the whole person grid (every cell, walls included, as the paper's 20,230) and summed over \
         k × k blocks; each discretisation fitted once. Section 8 says one E-PCA iteration is O(|B| n l² + |B| l³ + n l³): \
         linear in n for fixed |B| and l.\n"
    );
    let _ = writeln!(
        r,
        "| method | states | bases | seconds |\n|---|---|---|---|"
    );
    for f in &m.fit_times {
        let _ = writeln!(
            r,
            "| {} | {} | {} | {:.2} |",
            f.method, f.states, f.bases, f.seconds
        );
    }
    let epca: Vec<_> = m.fit_times.iter().filter(|f| f.method == "epca").collect();
    if let (Some(small), Some(large)) = (
        epca.iter().min_by_key(|f| f.states),
        epca.iter().max_by_key(|f| f.states),
    ) && large.states > small.states
    {
        let _ = writeln!(
            r,
            "\nE-PCA: {:.1}× the states took {:.1}× the time (linear growth would be {:.1}×; the fits' iteration counts differ, \
             and timings are wall-clock under whatever load the machine had).",
            large.states as f64 / small.states as f64,
            large.seconds / small.seconds.max(1e-9),
            large.states as f64 / small.states as f64
        );
    }

    let _ = writeln!(
        r,
        "\nWall-clock seconds per stage are in `timings.csv`, not here, so that two runs \
         with one seed write the same report."
    );
    r
}
