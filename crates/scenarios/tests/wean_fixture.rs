//! The project's own Wean-like map, `fixtures/wean-like.map`, is drawn by
//! [`draw`] below; this test checks the file is exactly that drawing.
//! Regenerate with `BELIEFCOMP_WRITE_FIXTURES=1 cargo test -p scenarios --test wean_fixture`.
//!
//! The drawing imitates the shape of CARMEN's `thickwean.map` (not its
//! cells): a 47.7 m × 17 m grid at 0.1 m, unknown outside the building; an
//! east-west corridor 2 m wide (y 3-5 m, x 2-45.8 m) with 0.1 m walls; a
//! 6 m × 9.4 m lab north of the corridor (x 26.4-32.4 m) entered by a 1.2 m
//! lab door at x 29-30.2 m; and 1 m office doors (0.6 m deep recesses)
//! along both walls, placed irregularly so that no stretch of the corridor
//! looks like its mirror image.

use std::path::PathBuf;

use scenarios::maps::{OccupancyMap, Place, PlaceKind, read_map, to_text_map};

const W: usize = 477;
const H: usize = 170;

/// Free, then wall, fills in 0.1 m cells (x0..x1, y0..y1 half-open).
fn fill(cells: &mut [f32], x0: usize, x1: usize, y0: usize, y1: usize, v: f32) {
    for y in y0..y1 {
        for x in x0..x1 {
            cells[y * W + x] = v;
        }
    }
}

/// A free rectangle with a one-cell wall around it (walls never overwrite free cells).
fn room(cells: &mut [f32], x0: usize, x1: usize, y0: usize, y1: usize) {
    for y in y0 - 1..=y1 {
        for x in x0 - 1..=x1 {
            if cells[y * W + x] != 0.0 {
                cells[y * W + x] = 1.0;
            }
        }
    }
    fill(cells, x0, x1, y0, y1, 0.0);
}

fn draw() -> OccupancyMap {
    let mut cells = vec![-1.0f32; W * H];
    room(&mut cells, 20, 458, 30, 50); // the corridor
    room(&mut cells, 264, 324, 56, 150); // the lab
    room(&mut cells, 290, 302, 50, 56); // the lab door, through both walls
    for x in [92, 195, 212, 330, 410] {
        room(&mut cells, x, x + 10, 24, 30); // office doors, south wall
    }
    for x in [60, 140, 380] {
        room(&mut cells, x, x + 10, 50, 56); // office doors, north wall
    }
    let pose = |name: &str, x: f64, y: f64, theta: f64| Place {
        name: name.to_string(),
        x,
        y,
        kind: PlaceKind::Pose { theta },
    };
    let half_pi = std::f64::consts::FRAC_PI_2;
    OccupancyMap::new(W, H, 0.1, cells)
        .expect("a valid drawing")
        .with_places(vec![
            pose("Lab_door", 29.6, 5.3, half_pi),
            pose("Learning_Lab", 29.4, 10.0, half_pi),
            pose("Corridor_end", 45.0, 4.0, 0.0),
            pose("West_end", 2.5, 4.0, std::f64::consts::PI),
        ])
}

#[test]
fn the_fixture_map_is_the_documented_drawing() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/wean-like.map");
    let drawn = draw();
    if std::env::var_os("BELIEFCOMP_WRITE_FIXTURES").is_some() {
        std::fs::write(&path, to_text_map(&drawn)).unwrap();
    }
    let stored = read_map(&path).unwrap();
    assert_eq!(stored, drawn, "regenerate with BELIEFCOMP_WRITE_FIXTURES=1");
    assert_eq!(stored.extent(), (47.7, 17.0));
}
