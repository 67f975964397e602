//! The project's own Longwood-like map, `fixtures/longwood-like.map`, is
//! drawn by [`draw`] below; this test checks the file is exactly that drawing.
//! Regenerate with `BELIEFCOMP_WRITE_FIXTURES=1 cargo test -p scenarios --test longwood_fixture`.
//!
//! The drawing imitates the layout of CARMEN's `longwood.map` (not its
//! cells): a 53.6 m × 37.9 m grid at 0.1 m, unknown outside the building;
//! a west hall (x 0.5-39 m, y 13.5-28.5 m) open to a south lobby
//! (x 14-53 m, y 2-13.5 m), an east passage (x 39-47 m, y 13.5-25 m) and a
//! north wing (x 18-27 m, y 28.5-33 m) with a corridor going on north
//! (x 25-27 m); 0.1 m walls, a few interior partitions and 1 m pillars,
//! placed irregularly. The halls are large and open: with a 2 m range
//! sensor the robot sees nothing in their middle, which is the point of
//! Figures 2 and 18.

use std::path::PathBuf;

use scenarios::maps::{OccupancyMap, read_map, to_text_map};

const W: usize = 536;
const H: usize = 379;

/// Sets cells (x0..x1, y0..y1 half-open, 0.1 m cells) to `v`.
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
    room(&mut cells, 5, 390, 135, 285); // the west hall
    room(&mut cells, 140, 530, 20, 135); // the south lobby
    room(&mut cells, 390, 470, 135, 250); // the east passage
    room(&mut cells, 180, 270, 285, 330); // the north wing
    room(&mut cells, 250, 270, 330, 370); // its corridor north
    // Partitions (walls inside the halls).
    fill(&mut cells, 240, 250, 20, 60, 1.0);
    fill(&mut cells, 340, 400, 50, 60, 1.0);
    fill(&mut cells, 300, 310, 200, 260, 1.0);
    fill(&mut cells, 60, 160, 190, 200, 1.0);
    // Pillars, 1 m square.
    for (x, y) in [
        (170, 100),
        (210, 160),
        (260, 150),
        (330, 90),
        (450, 60),
        (120, 240),
        (350, 180),
        (420, 200),
    ] {
        fill(&mut cells, x, x + 10, y, y + 10, 1.0);
    }
    OccupancyMap::new(W, H, 0.1, cells).expect("a valid drawing")
}

#[test]
fn the_fixture_map_is_the_documented_drawing() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/longwood-like.map");
    let drawn = draw();
    if std::env::var_os("BELIEFCOMP_WRITE_FIXTURES").is_some() {
        std::fs::write(&path, to_text_map(&drawn)).unwrap();
    }
    let stored = read_map(&path).unwrap();
    assert_eq!(stored, drawn, "regenerate with BELIEFCOMP_WRITE_FIXTURES=1");
    assert!((stored.extent().0 - 53.6).abs() < 1e-9 && (stored.extent().1 - 37.9).abs() < 1e-9);
}
