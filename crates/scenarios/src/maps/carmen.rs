//! The CARMEN `.map` reader (format v020; `../shared/data/maps/SOURCES.md`).
//!
//! Layout: optional gzip (recognised by its magic bytes `1f 8b`, not by the
//! file name), `#` comment lines, the 17-byte label `CARMENMAPFILEv020`, then
//! chunks until the end (trailing whitespace is allowed). A chunk is a type
//! byte (bit 7: named), an `int32` size counting everything after it, a
//! 10-byte description, a NUL-terminated name when named, and its data.
//! GRIDMAP (type 1) and PLACES (type 4) are read; every other chunk is
//! skipped by its size. All numbers are little-endian.
//!
//! Nothing is allocated from a size field before that size has been checked
//! against the bytes actually present.

use std::io::Read;
use std::path::Path;

use super::{CellClass, MapError, OccupancyMap, Place, PlaceKind};

/// The largest decompressed map accepted (a guard against gzip bombs): 1 GiB.
pub const MAX_MAP_BYTES: u64 = 1 << 30;

const LABEL: &[u8] = b"CARMENMAPFILEv020";
const GZIP_MAGIC: [u8; 2] = [0x1f, 0x8b];
const DESCRIPTION_BYTES: usize = 10;
const GRIDMAP: u8 = 1;
const PLACES: u8 = 4;
const NAMED: u8 = 0x80;
const PLACE_NAME_BYTES: usize = 20;

/// Reads a CARMEN map file, gzip or plain.
pub fn read_carmen(path: impl AsRef<Path>) -> Result<OccupancyMap, MapError> {
    parse_carmen(&super::read_file(path.as_ref())?)
}

/// Parses the bytes of a CARMEN map file, gzip or plain (a gzip stream
/// inflating to at most [`MAX_MAP_BYTES`]).
pub fn parse_carmen(bytes: &[u8]) -> Result<OccupancyMap, MapError> {
    parse_carmen_with(bytes, MAX_MAP_BYTES)
}

/// [`parse_carmen`] with another cap on the decompressed size of a gzip
/// stream (a plain file is parsed in place, whatever its size); a stream
/// that inflates past `max_bytes` is [`MapError::TooLarge`], and no more
/// than `max_bytes + 1` bytes are inflated to find out.
pub fn parse_carmen_with(bytes: &[u8], max_bytes: u64) -> Result<OccupancyMap, MapError> {
    if bytes.starts_with(&GZIP_MAGIC) {
        parse_plain(&gunzip(bytes, max_bytes)?)
    } else {
        parse_plain(bytes)
    }
}

/// Decompresses a gzip stream, at most `max_bytes`.
fn gunzip(bytes: &[u8], max_bytes: u64) -> Result<Vec<u8>, MapError> {
    let mut out = Vec::new();
    let mut decoder = flate2::read::MultiGzDecoder::new(bytes).take(max_bytes.saturating_add(1));
    decoder
        .read_to_end(&mut out)
        .map_err(|source| MapError::Gzip {
            decompressed: out.len() as u64,
            source,
        })?;
    if out.len() as u64 > max_bytes {
        return Err(MapError::TooLarge { limit: max_bytes });
    }
    Ok(out)
}

/// A bounds-checked little-endian reader over `bytes[pos..end]`.
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
    end: usize,
}

impl<'a> Cursor<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Self {
            bytes,
            pos: 0,
            end: bytes.len(),
        }
    }

    fn offset(&self) -> u64 {
        self.pos as u64
    }

    fn remaining(&self) -> usize {
        self.end - self.pos
    }

    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], MapError> {
        if n > self.remaining() {
            return Err(MapError::Truncated {
                offset: self.offset(),
                what,
                needed: n as u64,
                available: self.remaining() as u64,
            });
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn i32(&mut self, what: &'static str) -> Result<i32, MapError> {
        let b = self.take(4, what)?;
        Ok(i32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn f32(&mut self, what: &'static str) -> Result<f32, MapError> {
        let offset = self.offset();
        let b = self.take(4, what)?;
        let value = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
        if !value.is_finite() {
            return Err(MapError::NotFinite {
                offset,
                what,
                value,
            });
        }
        Ok(value)
    }

    /// A sub-cursor over the next `n` bytes, which this cursor skips.
    fn sub(&mut self, n: usize, what: &'static str) -> Result<Cursor<'a>, MapError> {
        let start = self.pos;
        self.take(n, what)?;
        Ok(Cursor {
            bytes: self.bytes,
            pos: start,
            end: start + n,
        })
    }
}

fn parse_plain(bytes: &[u8]) -> Result<OccupancyMap, MapError> {
    let mut c = Cursor::new(bytes);
    skip_comments(&mut c)?;
    let label_at = c.offset();
    let label = &bytes[c.pos..(c.pos + LABEL.len()).min(c.end)];
    if label != LABEL {
        return Err(MapError::BadLabel {
            offset: label_at,
            found: String::from_utf8_lossy(label).into_owned(),
        });
    }
    c.pos += LABEL.len();

    let mut grid: Option<OccupancyMap> = None;
    let mut places = Vec::new();
    while !bytes[c.pos..].iter().all(u8::is_ascii_whitespace) {
        let chunk_at = c.offset();
        let kind = c.take(1, "chunk type")?[0];
        let size_at = c.offset();
        let size = c.i32("chunk size")?;
        if size < DESCRIPTION_BYTES as i32 {
            return Err(MapError::BadChunkSize {
                offset: size_at,
                size: size.into(),
            });
        }
        let mut chunk = c.sub(size as usize, "chunk")?;
        chunk.take(DESCRIPTION_BYTES, "chunk description")?;
        if kind & NAMED != 0 {
            skip_name(&mut chunk)?;
        }
        match kind & !NAMED {
            GRIDMAP => {
                if grid.is_some() {
                    return Err(MapError::DuplicateGrid { offset: chunk_at });
                }
                grid = Some(read_grid(&mut chunk)?);
            }
            PLACES => places.extend(read_places(&mut chunk)?),
            _ => {}
        }
    }
    grid.map(|g| g.with_places(places))
        .ok_or(MapError::MissingGrid)
}

/// Skips lines starting with `#`.
fn skip_comments(c: &mut Cursor<'_>) -> Result<(), MapError> {
    while c.remaining() > 0 && c.bytes[c.pos] == b'#' {
        match c.bytes[c.pos..c.end].iter().position(|&b| b == b'\n') {
            Some(n) => c.pos += n + 1,
            None => {
                return Err(MapError::Truncated {
                    offset: c.offset(),
                    what: "comment line (no newline before the end)",
                    needed: 1,
                    available: 0,
                });
            }
        }
    }
    Ok(())
}

/// Skips a NUL-terminated chunk name.
fn skip_name(c: &mut Cursor<'_>) -> Result<(), MapError> {
    match c.bytes[c.pos..c.end].iter().position(|&b| b == 0) {
        Some(n) => {
            c.pos += n + 1;
            Ok(())
        }
        None => Err(MapError::Truncated {
            offset: c.offset(),
            what: "chunk name (no NUL before the chunk's end)",
            needed: c.remaining() as u64 + 1,
            available: c.remaining() as u64,
        }),
    }
}

/// GRIDMAP: `size_x`, `size_y`, resolution, then `size_x` columns of
/// `size_y` floats (cell (x, y) at `x * size_y + y`).
fn read_grid(c: &mut Cursor<'_>) -> Result<OccupancyMap, MapError> {
    let data_at = c.offset();
    let data_len = c.remaining() as u64;
    let size_x = c.i32("grid size_x")?;
    let size_y = c.i32("grid size_y")?;
    let overflow = || MapError::SizeOverflow {
        offset: data_at,
        size_x: size_x.into(),
        size_y: size_y.into(),
    };
    if size_x <= 0 || size_y <= 0 {
        return Err(overflow());
    }
    let (nx, ny) = (size_x as usize, size_y as usize);
    let expected = nx
        .checked_mul(ny)
        .and_then(|n| n.checked_mul(4))
        .and_then(|n| n.checked_add(12))
        .ok_or_else(overflow)? as u64;
    if expected != data_len {
        return Err(MapError::GridSizeMismatch {
            offset: data_at,
            size_x: nx,
            size_y: ny,
            expected,
            actual: data_len,
        });
    }
    let resolution_at = c.offset();
    let resolution = c.f32("resolution")?;
    if resolution <= 0.0 {
        return Err(MapError::BadResolution {
            offset: resolution_at,
            value: resolution,
        });
    }
    // The chunk holds exactly nx·ny floats (checked above), so this allocation is bounded by the file.
    let mut cells = vec![0.0f32; nx * ny];
    for x in 0..nx {
        for y in 0..ny {
            let v = c.f32("cell occupancy")?;
            // Values below 0 are unknown, 0-1 probabilities; ≥ 1 (CARMEN's
            // off-limits marks) count as occupied.
            cells[y * nx + x] = if v < 0.0 {
                CellClass::Unknown.occupancy()
            } else {
                v.min(1.0)
            };
        }
    }
    // The shortest decimal that round-trips the f32 (0.1, not 0.100000001).
    let resolution: f64 = resolution
        .to_string()
        .parse()
        .unwrap_or(f64::from(resolution));
    OccupancyMap::new(nx, ny, resolution, cells)
}

/// PLACES: `n`, then per place `type`, a 20-byte name and 2, 3 or 6 floats.
fn read_places(c: &mut Cursor<'_>) -> Result<Vec<Place>, MapError> {
    let count_at = c.offset();
    let n = c.i32("place count")?;
    // The smallest place is 4 + 20 + 8 bytes: check the count against the chunk before reserving.
    let smallest = 4 + PLACE_NAME_BYTES + 8;
    if n < 0 || (n as usize).saturating_mul(smallest) > c.remaining() {
        return Err(MapError::BadPlace {
            offset: count_at,
            what: format!(
                "place count {n} does not fit the {} bytes left in the chunk",
                c.remaining()
            ),
        });
    }
    let mut places = Vec::with_capacity(n as usize);
    for _ in 0..n {
        let type_at = c.offset();
        let kind = c.i32("place type")?;
        let name_bytes = c.take(PLACE_NAME_BYTES, "place name")?;
        let name = String::from_utf8_lossy(name_bytes)
            .trim_end_matches(['\0', ' '])
            .to_string();
        let x = f64::from(c.f32("place x")?);
        let y = f64::from(c.f32("place y")?);
        let kind = match kind {
            0 => PlaceKind::Position,
            1 => PlaceKind::Pose {
                theta: f64::from(c.f32("place theta")?),
            },
            2 => {
                let theta = f64::from(c.f32("place theta")?);
                let mut sigma = [0.0; 3];
                for s in &mut sigma {
                    *s = f64::from(c.f32("place standard deviation")?);
                }
                PlaceKind::LocalisationInit { theta, sigma }
            }
            other => {
                return Err(MapError::BadPlace {
                    offset: type_at,
                    what: format!("place type {other} is not 0, 1 or 2"),
                });
            }
        };
        places.push(Place { name, x, y, kind });
    }
    Ok(places)
}
