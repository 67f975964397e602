//! The people-finding model: the stencil, the sensor's view, the filter's
//! extinguishing and leaking, and the configuration's errors.

use belief_filter::{FilterModel, GenerativeModel, filter};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use scenarios::maps::{OccupancyMap, ResampleParams};
use scenarios::people::{NOT_SEEN, PeopleConfig, PeopleFinding, SEEN, line_of_sight};

/// A 40 × 12 map of 0.2 m cells: a corridor (rows 1-3) with a room above
/// it (x 10..=20, y 5..=10) behind a door at x = 15, a pillar in the room.
fn small_map() -> OccupancyMap {
    let (w, h) = (40, 12);
    let mut cells = vec![1.0f32; w * h];
    let mut free = |x: usize, y: usize| cells[y * w + x] = 0.0;
    for x in 1..39 {
        for y in 1..4 {
            free(x, y);
        }
    }
    for x in 10..=20 {
        for y in 5..=10 {
            if !(14..=15).contains(&x) || y != 8 {
                free(x, y);
            }
        }
    }
    free(15, 4);
    OccupancyMap::new(w, h, 0.2, cells).unwrap()
}

fn config(robot: f64) -> PeopleConfig {
    PeopleConfig {
        person_cells: ResampleParams::new(0.2),
        robot_cells: ResampleParams::new(robot),
        start: [7.7, 0.7],
        person_substeps: 2,
        person_move_probability: 0.8,
        sensor_range: 1.0,
        false_negative: 0.01,
    }
}

fn model(robot: f64) -> PeopleFinding {
    PeopleFinding::new(&small_map(), config(robot)).unwrap()
}

fn map_for(root: &std::path::Path) -> OccupancyMap {
    let path = root.join("../shared/data/maps/thickwean.map");
    let path = if path.exists() {
        path
    } else {
        root.join("fixtures/wean-like.map")
    };
    scenarios::maps::read_map(&path).unwrap()
}

#[test]
fn the_fixture_parses_and_builds_on_the_shared_map() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let text = std::fs::read_to_string(root.join("fixtures/people.toml")).unwrap();
    let settings = scenarios::people::PeopleExperiment::from_toml(&text).unwrap();
    let config = settings.problem.clone();
    assert!(PeopleFinding::new(&map_for(&root), settings.quick().problem).is_ok());
    let m = PeopleFinding::new(&map_for(&root), config).unwrap();
    assert!(m.n_cells() > 1000, "{} person cells", m.n_cells());
    assert!(m.layout().nodes().len() > 50);
    let unseen = (0..m.n_cells())
        .filter(|&s| m.layout().seen_from(s).is_empty())
        .count();
    assert!(unseen * 50 < m.n_cells(), "{unseen} cells no pose sees");
}

#[test]
fn stencil_rows_are_distributions_over_neighbouring_cells() {
    let m = model(0.4);
    for s in 0..m.n_cells() {
        let row = m.motion(s);
        let total: f64 = row.iter().map(|&(_, p)| p).sum();
        assert!((total - 1.0).abs() < 1e-12, "row {s} sums to {total}");
        assert!(row.len() <= 13, "row {s}: {} entries", row.len());
        assert!(row.windows(2).all(|w| w[0].0 < w[1].0), "row {s} unsorted");
        let (x, y) = m.layout().cell(s);
        for &(t, p) in row {
            let (tx, ty) = m.layout().cell(t as usize);
            assert!(p > 0.0);
            assert!(x.abs_diff(tx) + y.abs_diff(ty) <= 2, "{s} -> {t} too far");
        }
    }
    // Cells behind the pillar or the walls are never entered.
    assert_eq!(m.layout().number_of(14, 8), None);
    assert_eq!(m.layout().number_of(0, 2), None);
}

#[test]
fn visibility_is_symmetric_between_poses_and_blocked_by_walls() {
    // Robot poses on every person cell: u sees v's cell iff v sees u's.
    let m = model(0.2);
    let layout = m.layout();
    let nodes = layout.nodes();
    assert_eq!(nodes.len(), m.n_cells());
    let mut pairs = 0;
    for (u, a) in nodes.iter().enumerate() {
        for (v, b) in nodes.iter().enumerate() {
            let (uv, vu) = (layout.sees(u, b.cell), layout.sees(v, a.cell));
            assert_eq!(uv, vu, "poses {u} and {v}");
            pairs += usize::from(uv);
        }
    }
    assert!(pairs > nodes.len());
    // Through the wall between the corridor and the room: no line of sight.
    let grid = layout.grid();
    assert!(!line_of_sight(grid, (12, 3), (12, 5)));
    assert!(line_of_sight(grid, (15, 3), (15, 6)));
    assert!(line_of_sight(grid, (2, 2), (5, 3)) && line_of_sight(grid, (5, 3), (2, 2)));
}

#[test]
fn out_of_view_the_person_is_never_seen() {
    let m = model(0.4);
    let start = m.layout().start();
    let far: Vec<usize> = (0..m.n_cells())
        .filter(|&s| {
            let (x, _) = m.layout().cell(s);
            x < 25
        })
        .collect();
    // The filter: a belief on far cells moves no mass to `found`.
    let mut b = vec![0.0; m.n_hidden()];
    far.iter().for_each(|&s| b[s] = 1.0 / far.len() as f64);
    for a in 0..m.n_actions() {
        let p = filter::predict(&m, &start, &b, a).unwrap();
        assert_eq!(p[m.found()], 0.0, "action {a}");
    }
    // The simulator: thousands of steps from far cells, never seen.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for &s in &far {
        for a in 0..m.n_actions() {
            let o = m.step(&start, s, a, &mut rng);
            if !m.layout().sees(o.visible, o.hidden.min(m.n_cells() - 1)) {
                assert_ne!(o.observation, SEEN);
            }
            assert_eq!(o.hidden == m.found(), o.observation == SEEN);
        }
    }
}

#[test]
fn the_simulated_person_follows_the_stencil() {
    let m = model(0.4);
    let s = m.layout().number_of(5, 2).unwrap();
    let far_pose = m.layout().start(); // x = 7.7 m, far from cell (5, 2) at 1.1 m
    assert!(!m.layout().sees(far_pose, s));
    let mut counts = vec![0usize; m.n_cells()];
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let n = 40_000;
    for _ in 0..n {
        let o = m.step(&far_pose, s, 0, &mut rng);
        counts[o.hidden] += 1;
    }
    for &(t, p) in m.motion(s) {
        let f = counts[t as usize] as f64 / n as f64;
        let sd = (p * (1.0 - p) / n as f64).sqrt();
        assert!((f - p).abs() < 5.0 * sd + 1e-9, "cell {t}: {f} vs {p}");
    }
}

#[test]
fn the_view_is_extinguished_and_mass_leaks_back_after_the_robot_leaves() {
    let m = model(0.4);
    let layout = m.layout();
    let mut pose = layout.start();
    let mut b = m.uniform();
    let view: Vec<u32> = layout.visible(pose).to_vec();
    let in_view = |b: &[f64]| view.iter().map(|&s| b[s as usize]).sum::<f64>();
    let share = view.len() as f64 / m.n_cells() as f64;
    assert!((in_view(&b) - share).abs() < 1e-12);
    // Push against the corridor's east end (east is blocked) for a few
    // steps: the view empties.
    let east = 0;
    assert_eq!(layout.next(pose, east), pose);
    for _ in 0..4 {
        (pose, b) = filter::step(&m, &pose, &b, east, NOT_SEEN).unwrap();
    }
    let emptied = in_view(&b);
    assert!(emptied < 0.2 * share, "{emptied} left of {share}");
    // Leave westward: the view refills from the cells around it.
    let west = 2;
    let (mut first, mut last) = (None, 0.0);
    for step in 0..12 {
        (pose, b) = filter::step(&m, &pose, &b, west, NOT_SEEN).unwrap();
        if !view.iter().any(|&s| layout.sees(pose, s as usize)) {
            let now = in_view(&b);
            if first.is_some() {
                assert!(now > last, "step {step}: {now} <= {last}");
            }
            first.get_or_insert(now);
            last = now;
        }
    }
    let first = first.expect("the robot left the view");
    assert!(last > 1.5 * first, "{last} vs {first}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// After any action sequence, each not-seen update keeps exactly the
    /// false-negative share of the in-view mass relative to out of view.
    #[test]
    fn not_seen_scales_the_view_by_the_false_negative_rate(
        actions in proptest::collection::vec(0usize..4, 1..25)
    ) {
        let m = model(0.4);
        let (mut pose, mut b) = m.initial();
        let mut motion = vec![0.0; m.n_hidden()];
        for a in actions {
            m.predict_motion(&b, &mut motion);
            let (next, post) = filter::step(&m, &pose, &b, a, NOT_SEEN).unwrap();
            prop_assert_eq!(post[m.found()], 0.0);
            let z: f64 = post.iter().sum();
            prop_assert!((z - 1.0).abs() < 1e-9);
            // post = c · motion · (0.01 in view, 1 out of view) for one c.
            let c = (0..m.n_cells())
                .filter(|&s| !m.layout().sees(next, s) && motion[s] > 1e-12)
                .map(|s| post[s] / motion[s])
                .next();
            if let Some(c) = c {
                for s in 0..m.n_cells() {
                    let f = if m.layout().sees(next, s) { 0.01 } else { 1.0 };
                    prop_assert!((post[s] - c * f * motion[s]).abs() <= 1e-12 + 1e-9 * post[s]);
                }
            }
            pose = next;
            b = post;
        }
    }
}

#[test]
fn bad_configurations_name_the_value() {
    let base = config(0.4);
    let cases: Vec<(PeopleConfig, &str)> = vec![
        (
            PeopleConfig {
                false_negative: 1.0,
                ..base.clone()
            },
            "false_negative",
        ),
        (
            PeopleConfig {
                sensor_range: -1.0,
                ..base.clone()
            },
            "sensor_range",
        ),
        (
            PeopleConfig {
                person_substeps: 0,
                ..base.clone()
            },
            "person_substeps",
        ),
        (
            PeopleConfig {
                person_move_probability: 1.5,
                ..base.clone()
            },
            "person_move_probability",
        ),
        (
            PeopleConfig {
                robot_cells: ResampleParams::new(0.3),
                ..base.clone()
            },
            "robot_cells",
        ),
        (
            PeopleConfig {
                start: [0.1, 0.1],
                ..base.clone()
            },
            "start",
        ),
        (
            PeopleConfig {
                start: [99.0, 0.1],
                ..base.clone()
            },
            "start",
        ),
    ];
    for (c, name) in cases {
        let e = PeopleFinding::new(&small_map(), c).unwrap_err().to_string();
        assert!(e.contains(name), "{name}: {e}");
    }
    let e = PeopleConfig::from_toml("sensor_range = 3.0\nbogus = 1").unwrap_err();
    assert!(
        e.to_string().contains("bogus") || e.to_string().contains("missing"),
        "{e}"
    );
}
