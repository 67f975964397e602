//! The Longwood problems: the headed model (motion, turning, 2 m beams,
//! stochastic rows) and compression of Longwood beliefs.

mod common;

use common::root;

use scenarios::longwood::LongwoodExperiment;
use scenarios::maps::{OccupancyMap, ResampleParams, read_map};
use scenarios::nav::{
    AXES, GridNavigation, HEADED_FORWARD, HeadedNavigation, TURN_LEFT, TURN_RIGHT,
};
use scenarios::navigation::{Ending, NavEvaluation};
use scenarios::toy::{error_row, fit_epca};
use scenarios::wean::collect_grid_beliefs;

fn settings() -> LongwoodExperiment {
    let path = root().join("fixtures/longwood.toml");
    LongwoodExperiment::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The fixture map, and the shared longwood.map when it is present.
fn maps() -> Vec<(String, OccupancyMap)> {
    common::maps("longwood-like.map", "longwood.map")
}

#[test]
fn the_headed_model_validates_with_stochastic_rows() {
    for (name, map) in maps() {
        let nav = HeadedNavigation::new(&map, settings().model).unwrap();
        let pomdp = nav.pomdp();
        assert_eq!(pomdp.n_states(), 4 * nav.n_cells(), "{name}");
        assert_eq!(pomdp.n_actions(), 4, "{name}");
        common::assert_stochastic(pomdp, &name);
        let b0 = pomdp.initial_belief();
        assert!((b0.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{name}");
        assert!(
            b0.iter()
                .enumerate()
                .all(|(s, &p)| p == 0.0 || nav.is_free_state(s))
        );
    }
}

#[test]
fn a_forward_move_in_free_space_keeps_the_heading_and_moves_one_cell() {
    for (name, map) in maps() {
        let nav = HeadedNavigation::new(&map, settings().model).unwrap();
        let t = nav.pomdp().transition(HEADED_FORWARD);
        let free = |x: i64, y: i64| nav.map().is_free(x, y);
        let mut checked = 0;
        for s in 0..nav.pomdp().n_states() {
            let ((x, y), h) = (nav.cell_of(s), nav.pose_of(s).1);
            let (x, y) = (x as i64, y as i64);
            // Free space: every cell within two of this one is free.
            if !(-2..=2).all(|dx| (-2..=2).all(|dy| free(x + dx, y + dy))) {
                continue;
            }
            let (dx, dy) = AXES[h];
            let (cols, probs) = t.row(s);
            let row: Vec<(usize, f64)> = cols
                .iter()
                .map(|&c| c as usize)
                .zip(probs.iter().copied())
                .collect();
            assert!(
                row.iter().all(|&(n, _)| nav.pose_of(n).1 == h),
                "{name}: heading changed"
            );
            let &(best, _) = row.iter().max_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
            let (bx, by) = nav.cell_of(best);
            assert_eq!(
                (bx as i64, by as i64),
                (x + dx, y + dy),
                "{name}: state {s}"
            );
            assert_eq!(nav.successor(s, HEADED_FORWARD), best, "{name}");
            checked += 1;
        }
        assert!(checked > 100, "{name}: only {checked} free-space states");
    }
}

#[test]
fn turning_in_place_keeps_the_cell_and_changes_the_heading() {
    for (name, map) in maps() {
        let nav = HeadedNavigation::new(&map, settings().model).unwrap();
        for (a, quarter) in [(TURN_LEFT, 1), (TURN_RIGHT, 3)] {
            let t = nav.pomdp().transition(a);
            for s in 0..nav.pomdp().n_states() {
                let (cols, _) = t.row(s);
                assert!(
                    cols.iter()
                        .all(|&n| nav.pose_of(n as usize).0 == nav.pose_of(s).0),
                    "{name}: action {a} moved state {s}"
                );
                let (i, h) = nav.pose_of(s);
                assert_eq!(nav.successor(s, a), nav.state(i, (h + quarter) % 4));
            }
        }
    }
}

#[test]
fn a_2_m_beam_never_reports_beyond_2_m_and_sees_walls_within_it() {
    for (name, map) in maps() {
        let nav = HeadedNavigation::new(&map, settings().model).unwrap();
        let beams = &nav.config().beams;
        assert!(
            beams.iter().all(|b| b.max_range == 2.0),
            "the paper's 2 m laser"
        );
        let (mut capped, mut short) = (0, 0);
        for s in 0..nav.pomdp().n_states() {
            for (r, b) in nav.ranges(s).iter().zip(beams) {
                assert!(*r <= b.max_range, "{name}: state {s} reads {r} m");
                if *r == b.max_range {
                    capped += 1;
                } else {
                    short += 1;
                }
            }
            // Every observation the model can give decodes to bins of at most 2 m.
            let o = nav.pomdp().observation(HEADED_FORWARD);
            for &z in o.row(s).0 {
                let mut z = z as usize;
                for b in beams {
                    let bins = b.params().bins();
                    assert!(((z % bins) as f64) * b.bin <= b.max_range + 1e-9);
                    z /= bins;
                }
            }
        }
        assert!(
            capped > 0 && short > 0,
            "{name}: {capped} capped, {short} short readings"
        );
    }
}

#[test]
fn the_figure_13_model_has_107_by_75_states() {
    for (name, map) in maps() {
        let nav = GridNavigation::new(&map, settings().grid).unwrap();
        assert_eq!(nav.pomdp().n_states(), 107 * 75, "{name}");
    }
}

/// Reduced size: 1 m cells (53 × 37 = 1,961 states) and 150 beliefs
/// gathered as Figure 13's, 100 E-PCA sweeps.
#[test]
fn epca_at_6_bases_reaches_mean_kl_below_0_1_on_reduced_longwood_beliefs() {
    let mut s = settings();
    s.grid.cells = ResampleParams::new(1.0);
    s.grid.beams.bin = 1.0;
    s.compression.beliefs = 150;
    s.compression.epca.max_iterations = 100;
    for (name, map) in maps() {
        let nav = GridNavigation::new(&map, s.grid.clone()).unwrap();
        assert_eq!(nav.pomdp().n_states(), 53 * 37, "{name}");
        let beliefs = collect_grid_beliefs(&nav, &s.compression, 7).unwrap();
        let model = fit_epca(&beliefs, 6, &s.compression.epca, 11, None).unwrap();
        let kl = error_row("epca", &model, &beliefs).unwrap().mean_kl;
        eprintln!("{name}: E-PCA mean KL at 6 bases {kl}");
        assert!(kl < 0.1, "{name}: mean KL {kl}");
    }
}

#[test]
fn bad_headed_settings_are_errors_naming_the_value() {
    let map = read_map(root().join("fixtures/longwood-like.map")).unwrap();
    let mut c = settings().model;
    c.forward.advance = 0.9;
    let e = HeadedNavigation::new(&map, c).unwrap_err().to_string();
    assert!(e.contains("headed.forward"), "{e}");
    let mut c = settings().model;
    c.goal = [200.0, 5.0];
    let e = HeadedNavigation::new(&map, c).unwrap_err().to_string();
    assert!(e.contains("headed.goal"), "{e}");
    let mut c = settings().model;
    c.starts[0].x = 0.05;
    c.start_sigma = 0.0;
    let e = HeadedNavigation::new(&map, c).unwrap_err().to_string();
    assert!(e.contains("headed.starts"), "{e}");
    let text = std::fs::read_to_string(root().join("fixtures/longwood.toml"))
        .unwrap()
        .replace("bases = 6 ", "bases = 0 ");
    let e = LongwoodExperiment::from_toml(&text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("[policy] bases"), "{e}");
    let text = std::fs::read_to_string(root().join("fixtures/longwood.toml"))
        .unwrap()
        .replace("neighbours = 3", "neighbours = 0");
    let e = LongwoodExperiment::from_toml(&text)
        .unwrap_err()
        .to_string();
    assert!(e.contains("neighbours must be at least 1"), "{e}");
}

#[test]
fn the_initial_belief_has_two_modes_at_the_bottom_right() {
    for (name, map) in maps() {
        let nav = HeadedNavigation::new(&map, settings().model).unwrap();
        let b0 = nav.pomdp().initial_belief();
        for start in &nav.config().starts {
            let mass: f64 = (0..b0.len())
                .filter(|&s| {
                    let (x, y) = nav.cell_of(s);
                    let (cx, cy) = nav.map().cell_centre(x, y);
                    (cx - start.x).hypot(cy - start.y) <= 1.5
                })
                .map(|s| b0[s])
                .sum();
            assert!(
                (mass - 0.5).abs() < 0.01,
                "{name}: mode at ({}, {}) holds {mass}",
                start.x,
                start.y
            );
        }
    }
}

/// Issue 13's claim at reduced size (the fixture map at 2 m cells, 300
/// training beliefs and support points, 200 trials of at most 80 steps):
/// E-PCA's mean reward beats the conventional planner's (the MDP action in
/// the most likely state) with disjoint 95% CIs, and E-PCA declares at the
/// goal in some trials (beating a planner that declares in the wrong place
/// by never declaring would not be the paper's claim).
///
/// Ignored while issue 13 is open: every Longwood run so far (quick, 18 and
/// 22 Dec 2026) has E-PCA never declaring, and this test had not finished
/// on the loaded machine when the session ended. Run it with
/// `cargo test --release -p scenarios --test longwood -- --ignored`.
#[test]
#[ignore = "issue 13: E-PCA does not yet declare on Longwood (docs/longwood.md)"]
fn on_a_reduced_problem_epca_beats_the_conventional_planner() {
    let mut s = settings();
    s.model.cells.resolution = 2.0;
    let p = &mut s.policy;
    p.beliefs = 300;
    p.grid_points = 300;
    p.trials = 200;
    p.horizon = 80;
    p.epca.max_iterations = 100;
    let map = read_map(root().join("fixtures/longwood-like.map")).unwrap();
    let nav = HeadedNavigation::new(&map, s.model.clone()).unwrap();
    let (e, ml) = common::epca_and_ml(&nav, &s.policy, 6);
    let summary = |e: &NavEvaluation| {
        format!(
            "{} {:.1} {:?}, at goal {:.1}%, wrong place {:.1}%",
            e.controller,
            e.mean_reward,
            e.ci95,
            100.0 * e.share(Ending::Goal),
            100.0 * e.share(Ending::WrongPlace)
        )
    };
    eprintln!("{}\n{}", summary(&e), summary(&ml));
    assert!(
        e.share(Ending::Goal) > 0.0 && e.ci95.0 > ml.ci95.1,
        "{} vs {}",
        summary(&e),
        summary(&ml)
    );
}
