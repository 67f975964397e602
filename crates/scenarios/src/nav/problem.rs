//! What the map scenarios' experiments need of a navigation POMDP, whatever
//! its state layout: the Wean corridor (path position × two headings) and
//! the Longwood headed problem (free cell × four headings) both number
//! their states `h·N + i`, place i of N with heading h.

use pomdp_model::Pomdp;

use super::corridor::{AT_GOAL, BACKWARD, CorridorNavigation, FORWARD};
use super::headed::{
    HEADED_AT_GOAL, HEADED_FORWARD, HeadedGeometry, HeadedNavigation, TURN_LEFT, TURN_RIGHT,
};
use crate::maps::OccupancyMap;

/// A navigation POMDP on a map with a goal declared by an `at_goal` action
/// that ends the trial. States are `h·N + i`: place `i` (a cell of
/// [`NavProblem::map`]) with heading `h`.
pub trait NavProblem: Sync {
    /// The POMDP.
    fn pomdp(&self) -> &Pomdp;
    /// The (resampled) map the places are cells of.
    fn map(&self) -> &OccupancyMap;
    /// N, the places.
    fn n_places(&self) -> usize;
    /// The map cell (x, y) of place `i`.
    fn place_cell(&self, i: usize) -> (usize, usize);
    /// Whether `at_goal` at place `i` collects the goal reward.
    fn is_goal_place(&self, i: usize) -> bool;
    /// The goal point (metres).
    fn goal_point(&self) -> [f64; 2];
    /// The index of `at_goal`.
    fn at_goal(&self) -> usize;
    /// The motions (every action but `at_goal`), in the order a collector
    /// draws them and breaks ties between them (the last of equal ones wins).
    fn motions(&self) -> &'static [usize];

    /// The place of state `s`.
    fn place_of(&self, s: usize) -> usize {
        s % self.n_places()
    }

    /// The heading of state `s`.
    fn heading_of(&self, s: usize) -> usize {
        s / self.n_places()
    }

    /// Whether `at_goal` in state `s` collects the goal reward.
    fn is_goal_state(&self, s: usize) -> bool {
        self.is_goal_place(self.place_of(s))
    }
}

impl NavProblem for CorridorNavigation {
    fn pomdp(&self) -> &Pomdp {
        CorridorNavigation::pomdp(self)
    }
    fn map(&self) -> &OccupancyMap {
        CorridorNavigation::map(self)
    }
    fn n_places(&self) -> usize {
        self.n_positions()
    }
    fn place_cell(&self, i: usize) -> (usize, usize) {
        self.positions()[i]
    }
    fn is_goal_place(&self, i: usize) -> bool {
        self.is_goal_position(i)
    }
    fn goal_point(&self) -> [f64; 2] {
        self.config().goal
    }
    fn at_goal(&self) -> usize {
        AT_GOAL
    }
    /// Backward first: a collector's coin (`random_range(0..2)`, the top
    /// bit of one draw) picks forward on a 1, and QMDP ties go to forward.
    fn motions(&self) -> &'static [usize] {
        &[BACKWARD, FORWARD]
    }
}

impl NavProblem for HeadedNavigation {
    fn pomdp(&self) -> &Pomdp {
        HeadedNavigation::pomdp(self)
    }
    fn map(&self) -> &OccupancyMap {
        HeadedGeometry::map(self)
    }
    fn n_places(&self) -> usize {
        self.n_cells()
    }
    fn place_cell(&self, i: usize) -> (usize, usize) {
        self.cells().cells()[i]
    }
    fn is_goal_place(&self, i: usize) -> bool {
        HeadedGeometry::is_goal_state(self, i)
    }
    fn goal_point(&self) -> [f64; 2] {
        self.config().goal
    }
    fn at_goal(&self) -> usize {
        HEADED_AT_GOAL
    }
    fn motions(&self) -> &'static [usize] {
        &[HEADED_FORWARD, TURN_LEFT, TURN_RIGHT]
    }
}

/// Distances on a navigation problem's map, in metres, per place.
#[derive(Debug, Clone)]
pub struct Distances {
    /// Centre to the centre of the nearest cell that is not free (off-map
    /// counts as a wall), less half a cell (to its face).
    pub wall: Vec<f64>,
    /// Centre to the goal point.
    pub goal: Vec<f64>,
}

impl Distances {
    /// Computes both for every place of `nav`.
    pub fn new<P: NavProblem + ?Sized>(nav: &P) -> Self {
        let map = nav.map();
        let res = map.resolution();
        let (w, h) = (map.width() as i64, map.height() as i64);
        let blocked: Vec<(i64, i64)> = (-1..=h)
            .flat_map(|y| (-1..=w).map(move |x| (x, y)))
            .filter(|&(x, y)| !map.is_free(x, y))
            .collect();
        let [gx, gy] = nav.goal_point();
        let (wall, goal) = (0..nav.n_places())
            .map(|i| {
                let (x, y) = nav.place_cell(i);
                let (xi, yi) = (x as i64, y as i64);
                let nearest = blocked
                    .iter()
                    .map(|&(bx, by)| (((bx - xi).pow(2) + (by - yi).pow(2)) as f64).sqrt())
                    .fold(f64::INFINITY, f64::min);
                let (cx, cy) = map.cell_centre(x, y);
                (((nearest - 0.5) * res).max(0.0), (cx - gx).hypot(cy - gy))
            })
            .unzip();
        Self { wall, goal }
    }
}
