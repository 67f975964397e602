//! The project's own plain-text map format, for fixtures that a fresh clone
//! can read without the CARMEN files.
//!
//! ```text
//! beliefcomp-map 1
//! resolution 0.1
//! size 6 3
//! place door 0.25 0.15 0.0      # name x y [theta], metres and radians
//! grid
//! ######
//! #....?
//! ######
//! ```
//!
//! After `grid` come `height` lines of exactly `width` characters, the top
//! row (y = height − 1) first, as the map is drawn: `.` free (0), `#`
//! occupied (1), `?` unknown (−1). Blank lines and `#` comments are allowed
//! before `grid` (a comment needs a space after `#`, or is a whole line).

use std::fmt::Write as _;
use std::path::Path;

use super::{CellClass, MapError, OccupancyMap, Place, PlaceKind};

const MAGIC: &str = "beliefcomp-map 1";

/// Reads a map in the text format (bytes that are not UTF-8: [`MapError::Text`]).
pub fn read_text_map(path: impl AsRef<Path>) -> Result<OccupancyMap, MapError> {
    parse_text_map(&super::utf8(super::read_file(path.as_ref())?)?)
}

fn text_error(line: usize, what: impl Into<String>) -> MapError {
    MapError::Text {
        line,
        what: what.into(),
    }
}

fn number(line: usize, field: &str, s: Option<&str>) -> Result<f64, MapError> {
    let s = s.ok_or_else(|| text_error(line, format!("missing {field}")))?;
    let v: f64 = s
        .parse()
        .map_err(|_| text_error(line, format!("{field} {s:?} is not a number")))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(text_error(line, format!("{field} {s:?} is not finite")))
    }
}

fn count(line: usize, field: &str, s: Option<&str>) -> Result<usize, MapError> {
    let s = s.ok_or_else(|| text_error(line, format!("missing {field}")))?;
    s.parse()
        .map_err(|_| text_error(line, format!("{field} {s:?} is not a whole number")))
}

/// Parses a map in the text format.
pub fn parse_text_map(text: &str) -> Result<OccupancyMap, MapError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    match lines.next() {
        Some((_, l)) if l.trim_end() == MAGIC => {}
        _ => return Err(text_error(1, format!("the first line must be {MAGIC:?}"))),
    }
    let (mut resolution, mut size) = (None, None);
    let mut places = Vec::new();
    let mut grid_line = None;
    for (n, raw) in lines.by_ref() {
        let line = raw.split(" #").next().unwrap_or("").trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut words = line.split_whitespace();
        match words.next() {
            Some("resolution") => resolution = Some(number(n, "resolution", words.next())?),
            Some("size") => {
                let w = count(n, "width", words.next())?;
                let h = count(n, "height", words.next())?;
                size = Some((w, h));
            }
            Some("place") => {
                let name = words
                    .next()
                    .ok_or_else(|| text_error(n, "missing place name"))?
                    .to_string();
                let x = number(n, "place x", words.next())?;
                let y = number(n, "place y", words.next())?;
                let kind = match words.next() {
                    Some(t) => PlaceKind::Pose {
                        theta: number(n, "place theta", Some(t))?,
                    },
                    None => PlaceKind::Position,
                };
                places.push(Place { name, x, y, kind });
            }
            Some("grid") => {
                grid_line = Some(n);
                break;
            }
            Some(other) => return Err(text_error(n, format!("unknown keyword {other:?}"))),
            None => {}
        }
        if let Some(extra) = words.next() {
            return Err(text_error(n, format!("unexpected {extra:?}")));
        }
    }
    let grid_line = grid_line.ok_or_else(|| text_error(0, "no `grid` line"))?;
    let resolution = resolution.ok_or_else(|| text_error(grid_line, "no `resolution` line"))?;
    let (w, h) = size.ok_or_else(|| text_error(grid_line, "no `size` line"))?;
    if w == 0 || h == 0 || w.checked_mul(h).is_none_or(|c| c > text.len()) {
        return Err(text_error(
            grid_line,
            format!("size {w} x {h} does not fit the file"),
        ));
    }
    let mut cells = vec![0.0f32; w * h];
    for row in 0..h {
        let (n, l) = lines
            .next()
            .ok_or_else(|| text_error(grid_line + row + 1, format!("missing grid row {row}")))?;
        let chars: Vec<char> = l.trim_end_matches('\r').chars().collect();
        if chars.len() != w {
            return Err(text_error(
                n,
                format!("grid row has {} cells, expected {w}", chars.len()),
            ));
        }
        let y = h - 1 - row;
        for (x, c) in chars.into_iter().enumerate() {
            let class = match c {
                '.' => CellClass::Free,
                '#' => CellClass::Occupied,
                '?' => CellClass::Unknown,
                other => return Err(text_error(n, format!("cell {other:?} is not . # or ?"))),
            };
            cells[y * w + x] = class.occupancy();
        }
    }
    if let Some((n, l)) = lines.find(|(_, l)| !l.trim().is_empty()) {
        return Err(text_error(n, format!("text after the grid: {l:?}")));
    }
    let map = OccupancyMap::new(w, h, resolution, cells)
        .map_err(|e| text_error(grid_line, e.to_string()))?;
    Ok(map.with_places(places))
}

/// The map in the text format (cells classified by [`CellClass::of`];
/// localisation starts are written as poses).
pub fn to_text_map(map: &OccupancyMap) -> String {
    let mut s = String::with_capacity(map.n_cells() + map.height() + 256);
    let _ = writeln!(s, "{MAGIC}");
    let _ = writeln!(s, "resolution {}", map.resolution());
    let _ = writeln!(s, "size {} {}", map.width(), map.height());
    for p in map.places() {
        let name = p.name.replace(char::is_whitespace, "_");
        let _ = match p.kind {
            PlaceKind::Position => writeln!(s, "place {name} {} {}", p.x, p.y),
            PlaceKind::Pose { theta } | PlaceKind::LocalisationInit { theta, .. } => {
                writeln!(s, "place {name} {} {} {theta}", p.x, p.y)
            }
        };
    }
    s.push_str("grid\n");
    for y in (0..map.height()).rev() {
        for x in 0..map.width() {
            s.push(match map.class(x as i64, y as i64) {
                CellClass::Free => '.',
                CellClass::Occupied => '#',
                CellClass::Unknown => '?',
            });
        }
        s.push('\n');
    }
    s
}
