//! What the map scenarios' tests share: the workspace root, the maps a test
//! runs on (the project's fixture and, when present, the shared CARMEN
//! map), and the drawing primitives and stored-file check of the fixtures.

// Each test file includes this module and uses a part of it.
#![allow(dead_code)]

use std::path::PathBuf;

use scenarios::maps::{OccupancyMap, read_map, to_text_map};

/// The workspace root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `fixtures/{fixture}`, and `../shared/data/maps/{shared}` when present.
pub fn maps(fixture: &str, shared: &str) -> Vec<(String, OccupancyMap)> {
    let mut maps = vec![(
        fixture.to_string(),
        read_map(root().join("fixtures").join(fixture)).unwrap(),
    )];
    let path = root().join("../shared/data/maps").join(shared);
    if path.exists() {
        maps.push((shared.to_string(), read_map(path).unwrap()));
    } else {
        eprintln!("{shared} not found: testing the fixture map only");
    }
    maps
}

/// A drawing of 0.1 m cells, unknown (−1) until filled.
pub struct Drawing {
    w: usize,
    h: usize,
    cells: Vec<f32>,
}

impl Drawing {
    /// `w` × `h` unknown cells.
    pub fn new(w: usize, h: usize) -> Self {
        Self {
            w,
            h,
            cells: vec![-1.0; w * h],
        }
    }

    /// Sets cells (x0..x1, y0..y1 half-open) to `v` (0 free, 1 wall).
    pub fn fill(&mut self, x0: usize, x1: usize, y0: usize, y1: usize, v: f32) {
        for y in y0..y1 {
            for x in x0..x1 {
                self.cells[y * self.w + x] = v;
            }
        }
    }

    /// A free rectangle with a one-cell wall around it (walls never overwrite free cells).
    pub fn room(&mut self, x0: usize, x1: usize, y0: usize, y1: usize) {
        for y in y0 - 1..=y1 {
            for x in x0 - 1..=x1 {
                if self.cells[y * self.w + x] != 0.0 {
                    self.cells[y * self.w + x] = 1.0;
                }
            }
        }
        self.fill(x0, x1, y0, y1, 0.0);
    }

    /// The map at 0.1 m.
    pub fn into_map(self) -> OccupancyMap {
        OccupancyMap::new(self.w, self.h, 0.1, self.cells).expect("a valid drawing")
    }
}

/// Checks that `fixtures/{name}` is `drawn` (writing it first when
/// `BELIEFCOMP_WRITE_FIXTURES` is set) and returns the stored map.
pub fn stored_fixture(name: &str, drawn: &OccupancyMap) -> OccupancyMap {
    let path = root().join("fixtures").join(name);
    if std::env::var_os("BELIEFCOMP_WRITE_FIXTURES").is_some() {
        std::fs::write(&path, to_text_map(drawn)).unwrap();
    }
    let stored = read_map(&path).unwrap();
    assert_eq!(
        &stored, drawn,
        "regenerate with BELIEFCOMP_WRITE_FIXTURES=1"
    );
    stored
}
