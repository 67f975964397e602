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

mod common;

use common::{Drawing, stored_fixture};
use scenarios::maps::{OccupancyMap, Place, PlaceKind};

fn draw() -> OccupancyMap {
    let mut d = Drawing::new(477, 170);
    d.room(20, 458, 30, 50); // the corridor
    d.room(264, 324, 56, 150); // the lab
    d.room(290, 302, 50, 56); // the lab door, through both walls
    for x in [92, 195, 212, 330, 410] {
        d.room(x, x + 10, 24, 30); // office doors, south wall
    }
    for x in [60, 140, 380] {
        d.room(x, x + 10, 50, 56); // office doors, north wall
    }
    let pose = |name: &str, x: f64, y: f64, theta: f64| Place {
        name: name.to_string(),
        x,
        y,
        kind: PlaceKind::Pose { theta },
    };
    let half_pi = std::f64::consts::FRAC_PI_2;
    d.into_map().with_places(vec![
        pose("Lab_door", 29.6, 5.3, half_pi),
        pose("Learning_Lab", 29.4, 10.0, half_pi),
        pose("Corridor_end", 45.0, 4.0, 0.0),
        pose("West_end", 2.5, 4.0, std::f64::consts::PI),
    ])
}

#[test]
fn the_fixture_map_is_the_documented_drawing() {
    let stored = stored_fixture("wean-like.map", &draw());
    assert_eq!(stored.extent(), (47.7, 17.0));
}
