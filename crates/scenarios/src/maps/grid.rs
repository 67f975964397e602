//! The occupancy grid and its named places.

use serde::{Deserialize, Serialize};

use super::MapError;

/// Occupancy values at or above this are occupied; values in `[0, 0.5)` are
/// free; negative values (CARMEN's −1) are unknown.
pub const OCCUPIED_THRESHOLD: f32 = 0.5;

/// The three kinds of cell the navigation models distinguish.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum CellClass {
    /// Observed and probably empty (occupancy in `[0, 0.5)`).
    Free,
    /// Observed and probably an obstacle (occupancy ≥ 0.5).
    Occupied,
    /// Never observed (occupancy < 0, CARMEN's −1).
    Unknown,
}

impl CellClass {
    /// The class of an occupancy value (see [`OCCUPIED_THRESHOLD`]).
    pub fn of(occupancy: f32) -> Self {
        if occupancy < 0.0 {
            Self::Unknown
        } else if occupancy < OCCUPIED_THRESHOLD {
            Self::Free
        } else {
            Self::Occupied
        }
    }

    /// The occupancy value written for this class by resampling and the text format.
    pub fn occupancy(self) -> f32 {
        match self {
            Self::Free => 0.0,
            Self::Occupied => 1.0,
            Self::Unknown => -1.0,
        }
    }
}

/// What a CARMEN PLACES entry says about a named place.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PlaceKind {
    /// Type 0: a position only.
    Position,
    /// Type 1: a position and a heading θ (radians).
    Pose {
        /// Heading in radians.
        theta: f64,
    },
    /// Type 2: a localisation start: pose and its standard deviations.
    LocalisationInit {
        /// Heading in radians.
        theta: f64,
        /// Standard deviations of x, y (metres) and θ (radians).
        sigma: [f64; 3],
    },
}

/// A named place of a map, in metres from the map's lower-left corner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Place {
    /// The name, trailing padding removed.
    pub name: String,
    /// x in metres.
    pub x: f64,
    /// y in metres.
    pub y: f64,
    /// Position, pose or localisation start.
    pub kind: PlaceKind,
}

/// An occupancy grid: `width × height` square cells of `resolution` metres,
/// cell (0, 0) at the lower-left corner, y upward (CARMEN's convention).
/// Each cell holds the probability that it is occupied, or −1 when unknown.
#[derive(Debug, Clone, PartialEq)]
pub struct OccupancyMap {
    width: usize,
    height: usize,
    resolution: f64,
    /// Row-major from the bottom row: cell (x, y) at `y * width + x`.
    cells: Vec<f32>,
    places: Vec<Place>,
}

impl OccupancyMap {
    /// A map from its cells in row-major order from the bottom row
    /// (`cells[y * width + x]`). Fails on a zero size, a non-positive or
    /// non-finite resolution, a wrong cell count or a non-finite cell.
    pub fn new(
        width: usize,
        height: usize,
        resolution: f64,
        cells: Vec<f32>,
    ) -> Result<Self, MapError> {
        if width == 0 || height == 0 {
            return Err(MapError::Invalid(format!(
                "a {width} x {height} grid has no cells"
            )));
        }
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(MapError::Invalid(format!(
                "resolution {resolution} m must be a positive number"
            )));
        }
        if width.checked_mul(height) != Some(cells.len()) {
            return Err(MapError::Invalid(format!(
                "a {width} x {height} grid needs {} cells, got {}",
                width.saturating_mul(height),
                cells.len()
            )));
        }
        if let Some(i) = cells.iter().position(|v| !v.is_finite()) {
            return Err(MapError::Invalid(format!(
                "cell ({}, {}) is {}, not a finite number",
                i % width,
                i / width,
                cells[i]
            )));
        }
        Ok(Self {
            width,
            height,
            resolution,
            cells,
            places: Vec::new(),
        })
    }

    /// The same map with these named places.
    pub fn with_places(mut self, places: Vec<Place>) -> Self {
        self.places = places;
        self
    }

    /// Cells along x.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Cells along y.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Number of cells, `width · height`.
    pub fn n_cells(&self) -> usize {
        self.cells.len()
    }

    /// Metres per cell side.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Extent in metres, (width · resolution, height · resolution).
    pub fn extent(&self) -> (f64, f64) {
        (
            self.width as f64 * self.resolution,
            self.height as f64 * self.resolution,
        )
    }

    /// The named places (empty when the file had no PLACES chunk).
    pub fn places(&self) -> &[Place] {
        &self.places
    }

    /// The place called `name`, if any.
    pub fn place(&self, name: &str) -> Option<&Place> {
        self.places.iter().find(|p| p.name == name)
    }

    /// The cells, `cells()[y * width + x]`.
    pub fn cells(&self) -> &[f32] {
        &self.cells
    }

    /// The linear index `y * width + x` of cell (x, y); `None` outside the grid.
    pub fn index(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height)
            .then(|| y as usize * self.width + x as usize)
    }

    /// The occupancy value of cell (x, y); `None` outside the grid.
    pub fn occupancy(&self, x: i64, y: i64) -> Option<f32> {
        self.index(x, y).map(|i| self.cells[i])
    }

    /// The class of cell (x, y); cells outside the grid are [`CellClass::Unknown`].
    pub fn class(&self, x: i64, y: i64) -> CellClass {
        self.occupancy(x, y)
            .map_or(CellClass::Unknown, CellClass::of)
    }

    /// Whether cell (x, y) is free (inside the grid and occupancy < 0.5, ≥ 0).
    pub fn is_free(&self, x: i64, y: i64) -> bool {
        self.class(x, y) == CellClass::Free
    }

    /// The cell containing the point (x, y) in metres; `None` outside the grid.
    pub fn cell_at(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let (cx, cy) = ((x / self.resolution).floor(), (y / self.resolution).floor());
        (cx.is_finite() && cy.is_finite())
            .then_some(())
            .and_then(|()| self.index(cx as i64, cy as i64))
            .map(|i| (i % self.width, i / self.width))
    }

    /// The centre of cell (x, y) in metres.
    pub fn cell_centre(&self, x: usize, y: usize) -> (f64, f64) {
        (
            (x as f64 + 0.5) * self.resolution,
            (y as f64 + 0.5) * self.resolution,
        )
    }

    /// How many cells of each class: (free, occupied, unknown).
    pub fn class_counts(&self) -> (usize, usize, usize) {
        self.cells
            .iter()
            .fold((0, 0, 0), |(f, o, u), &v| match CellClass::of(v) {
                CellClass::Free => (f + 1, o, u),
                CellClass::Occupied => (f, o + 1, u),
                CellClass::Unknown => (f, o, u + 1),
            })
    }
}
