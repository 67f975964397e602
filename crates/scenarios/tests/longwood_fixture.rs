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

mod common;

use common::{Drawing, stored_fixture};
use scenarios::maps::OccupancyMap;

fn draw() -> OccupancyMap {
    let mut d = Drawing::new(536, 379);
    d.room(5, 390, 135, 285); // the west hall
    d.room(140, 530, 20, 135); // the south lobby
    d.room(390, 470, 135, 250); // the east passage
    d.room(180, 270, 285, 330); // the north wing
    d.room(250, 270, 330, 370); // its corridor north
    // Partitions (walls inside the halls).
    d.fill(240, 250, 20, 60, 1.0);
    d.fill(340, 400, 50, 60, 1.0);
    d.fill(300, 310, 200, 260, 1.0);
    d.fill(60, 160, 190, 200, 1.0);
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
        d.fill(x, x + 10, y, y + 10, 1.0);
    }
    d.into_map()
}

#[test]
fn the_fixture_map_is_the_documented_drawing() {
    let stored = stored_fixture("longwood-like.map", &draw());
    assert!((stored.extent().0 - 53.6).abs() < 1e-9 && (stored.extent().1 - 37.9).abs() < 1e-9);
}
