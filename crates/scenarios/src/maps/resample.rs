//! Resampling a map to coarser cells, and choosing which cells are states.

use serde::{Deserialize, Serialize};

use super::{CellClass, MapError, OccupancyMap, Place};

/// How [`resample`] turns a block of fine cells into one coarse cell.
///
/// The coarse resolution must be an integer multiple k of the map's. The
/// coarse grid is `⌊width / k⌋ × ⌊height / k⌋`: a partial block at the right
/// or top edge is dropped (so 477 × 170 cells of 0.1 m give 47 × 17 at 1 m
/// and 238 × 85 at 0.2 m, the paper's 799 and 20,230 states). Each coarse
/// cell covers k × k fine cells and is
/// - **free** when at least `min_free_fraction` of them are free,
/// - otherwise **occupied** when any of them is occupied,
/// - otherwise **unknown** (no fine cell was observed free enough or occupied).
///
/// Free wins at ½ so that a corridor two coarse cells wide whose walls cut
/// through its border cells stays passable; one occupied fine cell makes
/// an otherwise unfree block a wall, so walls stay closed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResampleParams {
    /// The coarse cell side in metres.
    pub resolution: f64,
    /// The share of free fine cells that makes a coarse cell free, in (0, 1].
    pub min_free_fraction: f64,
}

impl ResampleParams {
    /// Coarse cells of `resolution` metres, free at half free fine cells.
    pub fn new(resolution: f64) -> Self {
        Self {
            resolution,
            min_free_fraction: 0.5,
        }
    }

    /// Checks the parameters against a map; returns the block side k.
    pub fn check(&self, map: &OccupancyMap) -> Result<usize, MapError> {
        if !(self.min_free_fraction > 0.0 && self.min_free_fraction <= 1.0) {
            return Err(MapError::InvalidParameter {
                name: "min_free_fraction",
                reason: format!("{} must lie in (0, 1]", self.min_free_fraction),
            });
        }
        let ratio = self.resolution / map.resolution();
        let k = ratio.round();
        if !(ratio.is_finite() && k >= 1.0 && (ratio - k).abs() <= 1e-6 * k) {
            return Err(MapError::InvalidParameter {
                name: "resolution",
                reason: format!(
                    "{} m is not a whole multiple of the map's {} m cells",
                    self.resolution,
                    map.resolution()
                ),
            });
        }
        let k = k as usize;
        if k > map.width() || k > map.height() {
            return Err(MapError::InvalidParameter {
                name: "resolution",
                reason: format!(
                    "{} m cells are larger than the {} x {} m map",
                    self.resolution,
                    map.extent().0,
                    map.extent().1
                ),
            });
        }
        Ok(k)
    }
}

/// The map at a coarser resolution by the rule of [`ResampleParams`]; cell
/// values become 0 (free), 1 (occupied) or −1 (unknown). Places are kept.
pub fn resample(map: &OccupancyMap, params: &ResampleParams) -> Result<OccupancyMap, MapError> {
    let k = params.check(map)?;
    let (w, h) = (map.width() / k, map.height() / k);
    let need_free = (params.min_free_fraction * (k * k) as f64).ceil() as usize;
    let mut cells = Vec::with_capacity(w * h);
    for cy in 0..h {
        for cx in 0..w {
            let (mut free, mut occupied) = (0, 0);
            for y in cy * k..(cy + 1) * k {
                for x in cx * k..(cx + 1) * k {
                    match map.class(x as i64, y as i64) {
                        CellClass::Free => free += 1,
                        CellClass::Occupied => occupied += 1,
                        CellClass::Unknown => {}
                    }
                }
            }
            let class = if free >= need_free.max(1) {
                CellClass::Free
            } else if occupied > 0 {
                CellClass::Occupied
            } else {
                CellClass::Unknown
            };
            cells.push(class.occupancy());
        }
    }
    let places: Vec<Place> = map.places().to_vec();
    Ok(OccupancyMap::new(w, h, params.resolution, cells)?.with_places(places))
}

/// Which cells of a map become states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellSelection {
    /// Every cell, inside the map or not (the paper's 799 = 47 × 17).
    Whole,
    /// Only the free cells.
    FreeOnly,
}

/// A numbering of selected cells: state i is cell `cells()[i]`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CellIndex {
    width: usize,
    cells: Vec<(usize, usize)>,
    /// Per map cell (`y * width + x`), its number, or `u32::MAX` when not selected.
    number: Vec<u32>,
}

impl CellIndex {
    /// Numbers the selected cells of `map` in row-major order from the bottom row.
    pub fn new(map: &OccupancyMap, selection: CellSelection) -> Result<Self, MapError> {
        if map.n_cells() >= u32::MAX as usize {
            return Err(MapError::Invalid(format!(
                "{} cells are too many to number",
                map.n_cells()
            )));
        }
        let mut cells = Vec::new();
        let mut number = vec![u32::MAX; map.n_cells()];
        for y in 0..map.height() {
            for x in 0..map.width() {
                if selection == CellSelection::Whole || map.is_free(x as i64, y as i64) {
                    number[y * map.width() + x] = cells.len() as u32;
                    cells.push((x, y));
                }
            }
        }
        if cells.is_empty() {
            return Err(MapError::Invalid("the map has no free cell".to_string()));
        }
        Ok(Self {
            width: map.width(),
            cells,
            number,
        })
    }

    /// Number of selected cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether no cell is selected (never true for an index that was built).
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The selected cells, `(x, y)` per number.
    pub fn cells(&self) -> &[(usize, usize)] {
        &self.cells
    }

    /// The number of cell (x, y), if it is selected and inside the map.
    pub fn number_of(&self, x: usize, y: usize) -> Option<usize> {
        if x >= self.width {
            return None;
        }
        self.number
            .get(y * self.width + x)
            .filter(|&&n| n != u32::MAX)
            .map(|&n| n as usize)
    }
}
