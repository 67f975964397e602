//! Occupancy maps, usable on their own: the CARMEN `.map` reader, the
//! project's text format for fixtures, resampling to coarser cells and the
//! numbering of cells as states.
//!
//! ```no_run
//! use scenarios::maps::{read_map, resample, ResampleParams};
//! let map = read_map("../shared/data/maps/thickwean.map")?;
//! let coarse = resample(&map, &ResampleParams::new(1.0))?;
//! assert_eq!((coarse.width(), coarse.height()), (47, 17));
//! # Ok::<(), scenarios::maps::MapError>(())
//! ```

mod carmen;
mod error;
mod grid;
mod resample;
mod text;

use std::path::Path;

pub use carmen::{MAX_MAP_BYTES, parse_carmen, parse_carmen_with, read_carmen};
pub use error::MapError;
pub use grid::{CellClass, OCCUPIED_THRESHOLD, OccupancyMap, Place, PlaceKind};
pub use resample::{CellIndex, CellSelection, ResampleParams, resample};
pub use text::{parse_text_map, read_text_map, to_text_map};

/// Reads a map in either format: the text format when the file starts with
/// `beliefcomp-map`, otherwise CARMEN (gzip or plain).
pub fn read_map(path: impl AsRef<Path>) -> Result<OccupancyMap, MapError> {
    let bytes = read_file(path.as_ref())?;
    if bytes.starts_with(b"beliefcomp-map") {
        parse_text_map(&utf8(bytes)?)
    } else {
        parse_carmen(&bytes)
    }
}

/// The bytes of the file at `path`; a failure is [`MapError::Io`] naming it.
fn read_file(path: &Path) -> Result<Vec<u8>, MapError> {
    std::fs::read(path).map_err(|source| MapError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The bytes as text; bytes that are not UTF-8 are a [`MapError::Text`] at line 0.
fn utf8(bytes: Vec<u8>) -> Result<String, MapError> {
    String::from_utf8(bytes).map_err(|e| MapError::Text {
        line: 0,
        what: format!("not UTF-8: {e}"),
    })
}
