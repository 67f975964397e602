//! The map reader against the six shared CARMEN files (skipped when absent),
//! every malformed-file error class, the text format and resampling.

use std::io::Write;
use std::path::PathBuf;

use scenarios::maps::{
    CellClass, CellIndex, CellSelection, MapError, OccupancyMap, PlaceKind, ResampleParams,
    parse_carmen, parse_carmen_with, parse_text_map, read_carmen, read_map, resample, to_text_map,
};

fn shared_maps() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/maps");
    if dir.join("thickwean.map").exists() {
        Some(dir)
    } else {
        eprintln!(
            "skipped: {} not found (the shared CARMEN maps)",
            dir.display()
        );
        None
    }
}

#[test]
fn the_six_shared_maps_have_the_sizes_of_sources_md() {
    let Some(dir) = shared_maps() else { return };
    // (file, gzip, size_x, size_y, place names)
    let expected: [(&str, bool, usize, usize, &[&str]); 6] = [
        ("thickwean.map", false, 477, 170, &[]),
        ("longwood.map", false, 536, 379, &[]),
        (
            "longwood.walls.map",
            true,
            536,
            379,
            &["Front Desk", "Ballroom", "Cafeteria"],
        ),
        ("wean5300.map", true, 657, 326, &[]),
        ("nsh_level_3.map", false, 677, 469, &[]),
        ("freiburg.map", false, 300, 300, &[]),
    ];
    for (file, gzip, w, h, names) in expected {
        let path = dir.join(file);
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(
            bytes.starts_with(&[0x1f, 0x8b]),
            gzip,
            "{file}: compression"
        );
        let map = read_carmen(&path).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!((map.width(), map.height()), (w, h), "{file}: grid size");
        assert_eq!(map.resolution(), 0.1, "{file}: resolution");
        let (free, occupied, unknown) = map.class_counts();
        assert!(
            free > 0 && occupied > 0,
            "{file}: {free} free, {occupied} occupied"
        );
        assert_eq!(free + occupied + unknown, w * h);
        if !names.is_empty() {
            let got: Vec<&str> = map.places().iter().map(|p| p.name.as_str()).collect();
            assert_eq!(got, names, "{file}: places");
        }
    }
    // thickwean has six named poses; SOURCES.md: 59,416 of its 81,090 cells are unknown.
    let wean = read_carmen(dir.join("thickwean.map")).unwrap();
    assert_eq!(wean.places().len(), 6);
    assert_eq!(wean.class_counts().2, 59_416);
    for p in wean.places() {
        assert!(!p.name.is_empty() && !p.name.ends_with(' '));
        assert!(
            wean.cell_at(p.x, p.y).is_some(),
            "{} lies on the map",
            p.name
        );
    }
}

#[test]
fn a_gzip_map_reads_the_same_as_its_plain_bytes() {
    let Some(dir) = shared_maps() else { return };
    let plain = std::fs::read(dir.join("thickwean.map")).unwrap();
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(&plain).unwrap();
    let zipped = gz.finish().unwrap();
    assert_eq!(
        parse_carmen(&zipped).unwrap(),
        parse_carmen(&plain).unwrap()
    );
    // And the other way: the gzip file longwood.walls.map decompressed parses as plain.
    let walls = std::fs::read(dir.join("longwood.walls.map")).unwrap();
    let mut unzipped = Vec::new();
    std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(&walls[..]), &mut unzipped)
        .unwrap();
    assert_eq!(
        parse_carmen(&unzipped).unwrap(),
        parse_carmen(&walls).unwrap()
    );
}

#[test]
fn thickwean_resamples_to_the_papers_state_counts() {
    let Some(dir) = shared_maps() else { return };
    let map = read_map(dir.join("thickwean.map")).unwrap();
    let coarse = resample(&map, &ResampleParams::new(1.0)).unwrap();
    assert_eq!(coarse.n_cells(), 799);
    assert_eq!(
        CellIndex::new(&coarse, CellSelection::Whole).unwrap().len(),
        799
    );
    let fine = resample(&map, &ResampleParams::new(0.2)).unwrap();
    assert_eq!((fine.width(), fine.height()), (238, 85));
    assert_eq!(fine.n_cells(), 20_230);
    let free = CellIndex::new(&coarse, CellSelection::FreeOnly).unwrap();
    assert!(
        free.len() < 799 && free.len() > 50,
        "{} free cells",
        free.len()
    );
}

// ---- synthetic files: one test per error class --------------------------

/// A CARMEN file: a comment, the label, then the given chunks.
fn file(chunks: &[Vec<u8>]) -> Vec<u8> {
    let mut f = b"# a comment\n#another\n".to_vec();
    f.extend_from_slice(b"CARMENMAPFILEv020");
    for c in chunks {
        f.extend_from_slice(c);
    }
    f
}

const HEADER: usize = 21 + 17; // comments + label

/// A chunk of `kind` with `data`, its size field counting description + data.
fn chunk(kind: u8, description: &str, data: &[u8]) -> Vec<u8> {
    let mut c = vec![kind];
    c.extend_from_slice(&((10 + data.len()) as i32).to_le_bytes());
    c.extend_from_slice(format!("{description:<10}").as_bytes());
    c.extend_from_slice(data);
    c
}

fn grid_data(nx: i32, ny: i32, res: f32, values: &[f32]) -> Vec<u8> {
    let mut d = Vec::new();
    d.extend_from_slice(&nx.to_le_bytes());
    d.extend_from_slice(&ny.to_le_bytes());
    d.extend_from_slice(&res.to_le_bytes());
    for v in values {
        d.extend_from_slice(&v.to_le_bytes());
    }
    d
}

fn places_data(places: &[(i32, &str, &[f32])]) -> Vec<u8> {
    let mut d = (places.len() as i32).to_le_bytes().to_vec();
    for (kind, name, values) in places {
        d.extend_from_slice(&kind.to_le_bytes());
        d.extend_from_slice(format!("{name:<20}").as_bytes());
        for v in *values {
            d.extend_from_slice(&v.to_le_bytes());
        }
    }
    d
}

/// A 3 × 2 grid: column-major values 0..6 mapped to a mix of classes.
fn small_grid() -> Vec<u8> {
    chunk(
        1,
        "GRIDMAP",
        &grid_data(3, 2, 0.5, &[0.0, 1.0, -1.0, 0.2, 0.7, 0.0]),
    )
}

#[test]
fn a_well_formed_synthetic_file_is_read_column_major_with_places_and_skipped_chunks() {
    let creator = chunk(32, "CREATOR", &[b'x'; 174]);
    let mut named = chunk(0x80 | 2, "OFFLIMITS", b"zone\0");
    named.extend_from_slice(&[0u8; 12]);
    let size: i32 = 10 + 5 + 12;
    named[1..5].copy_from_slice(&size.to_le_bytes());
    let places = chunk(
        4,
        "PLACES",
        &places_data(&[
            (0, "door", &[1.0, 0.5]),
            (1, "lab", &[1.25, 0.75, 3.0]),
            (2, "start", &[0.5, 0.5, 0.0, 0.1, 0.2, 0.3]),
        ]),
    );
    let mut bytes = file(&[creator, named, small_grid(), places]);
    bytes.push(b'\n');
    let map = parse_carmen(&bytes).unwrap();
    assert_eq!((map.width(), map.height(), map.resolution()), (3, 2, 0.5));
    // cell (x, y) is value x*size_y + y
    assert_eq!(map.occupancy(0, 0), Some(0.0));
    assert_eq!(map.occupancy(0, 1), Some(1.0));
    assert_eq!(map.class(1, 0), CellClass::Unknown);
    assert_eq!(map.occupancy(1, 1), Some(0.2));
    assert_eq!(map.class(2, 0), CellClass::Occupied);
    assert_eq!(map.class(2, 1), CellClass::Free);
    let names: Vec<_> = map.places().iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["door", "lab", "start"]);
    assert_eq!(map.places()[1].kind, PlaceKind::Pose { theta: 3.0 });
    match map.places()[2].kind {
        PlaceKind::LocalisationInit { sigma, .. } => assert!((sigma[2] - 0.3).abs() < 1e-6),
        other => panic!("{other:?}"),
    }
}

fn error_of(bytes: &[u8]) -> MapError {
    parse_carmen(bytes).expect_err("malformed input must be an error")
}

#[test]
fn a_bad_label_names_its_offset() {
    let mut bytes = file(&[small_grid()]);
    bytes[HEADER - 1] = b'1';
    match error_of(&bytes) {
        MapError::BadLabel { offset, found } => {
            assert_eq!(offset, 21);
            assert_eq!(found, "CARMENMAPFILEv021");
        }
        e => panic!("{e}"),
    }
    assert!(matches!(
        error_of(b"#only a comment\n"),
        MapError::BadLabel { offset: 16, .. }
    ));
    assert!(matches!(
        error_of(b""),
        MapError::BadLabel { offset: 0, .. }
    ));
}

#[test]
fn a_truncated_chunk_names_its_offset() {
    let full = file(&[small_grid()]);
    for cut in [HEADER + 1, HEADER + 3, HEADER + 20, full.len() - 1] {
        match error_of(&full[..cut]) {
            MapError::Truncated { offset, .. } => {
                assert!(
                    offset as usize >= HEADER && offset as usize <= cut,
                    "cut {cut}: {offset}"
                )
            }
            e => panic!("cut {cut}: {e}"),
        }
    }
    // A chunk whose size points past the end of the file.
    let mut big = file(&[chunk(32, "CREATOR", &[0; 8])]);
    big[HEADER + 1..HEADER + 5].copy_from_slice(&1_000_000i32.to_le_bytes());
    match error_of(&big) {
        MapError::Truncated { offset, needed, .. } => {
            assert_eq!(offset, HEADER as u64 + 5);
            assert_eq!(needed, 1_000_000);
        }
        e => panic!("{e}"),
    }
    // A comment without its newline.
    assert!(matches!(
        error_of(b"# no newline"),
        MapError::Truncated { offset: 0, .. }
    ));
    // A named chunk without a NUL in its name.
    let named = chunk(0x80 | 32, "CREATOR", b"name");
    assert!(matches!(
        error_of(&file(&[named])),
        MapError::Truncated { .. }
    ));
}

#[test]
fn a_negative_or_tiny_chunk_size_names_its_offset() {
    let mut bytes = file(&[small_grid()]);
    bytes[HEADER + 1..HEADER + 5].copy_from_slice(&(-5i32).to_le_bytes());
    assert!(matches!(
        error_of(&bytes),
        MapError::BadChunkSize { offset, size: -5 } if offset == HEADER as u64 + 1
    ));
    bytes[HEADER + 1..HEADER + 5].copy_from_slice(&3i32.to_le_bytes());
    assert!(matches!(
        error_of(&bytes),
        MapError::BadChunkSize { size: 3, .. }
    ));
}

#[test]
fn a_grid_size_that_overflows_or_is_not_positive_is_an_error_without_allocating() {
    let data_at = HEADER as u64 + 15;
    for (nx, ny) in [(i32::MAX, i32::MAX), (0, 5), (-3, 2), (65_536, 65_536)] {
        let bytes = file(&[chunk(1, "GRIDMAP", &grid_data(nx, ny, 0.1, &[0.0; 4]))]);
        match error_of(&bytes) {
            MapError::SizeOverflow { offset, .. } | MapError::GridSizeMismatch { offset, .. } => {
                assert_eq!(offset, data_at, "{nx} x {ny}")
            }
            e => panic!("{nx} x {ny}: {e}"),
        }
    }
    let bytes = file(&[chunk(1, "GRIDMAP", &grid_data(-1, 2, 0.1, &[]))]);
    assert!(matches!(
        error_of(&bytes),
        MapError::SizeOverflow { size_x: -1, .. }
    ));
}

#[test]
fn a_grid_whose_size_disagrees_with_its_chunk_is_an_error() {
    let bytes = file(&[chunk(1, "GRIDMAP", &grid_data(3, 3, 0.1, &[0.0; 6]))]);
    match error_of(&bytes) {
        MapError::GridSizeMismatch {
            offset,
            expected,
            actual,
            ..
        } => {
            assert_eq!(offset, HEADER as u64 + 15);
            assert_eq!((expected, actual), (12 + 36, 12 + 24));
        }
        e => panic!("{e}"),
    }
}

#[test]
fn a_nan_cell_or_a_bad_resolution_names_its_offset() {
    let mut values = [0.0f32; 6];
    values[4] = f32::NAN;
    let bytes = file(&[chunk(1, "GRIDMAP", &grid_data(3, 2, 0.1, &values))]);
    match error_of(&bytes) {
        MapError::NotFinite { offset, what, .. } => {
            assert_eq!(offset, HEADER as u64 + 15 + 12 + 16);
            assert_eq!(what, "cell occupancy");
        }
        e => panic!("{e}"),
    }
    let bytes = file(&[chunk(
        1,
        "GRIDMAP",
        &grid_data(3, 2, f32::INFINITY, &[0.0; 6]),
    )]);
    assert!(matches!(
        error_of(&bytes),
        MapError::NotFinite {
            what: "resolution",
            ..
        }
    ));
    let bytes = file(&[chunk(1, "GRIDMAP", &grid_data(3, 2, 0.0, &[0.0; 6]))]);
    assert!(matches!(
        error_of(&bytes),
        MapError::BadResolution { offset, .. } if offset == HEADER as u64 + 15 + 8
    ));
}

#[test]
fn bad_places_are_errors_naming_their_offset() {
    let places_at = HEADER as u64 + small_grid().len() as u64 + 15;
    let wrong_type = chunk(4, "PLACES", &places_data(&[(7, "x", &[0.0, 0.0])]));
    assert!(matches!(
        error_of(&file(&[small_grid(), wrong_type])),
        MapError::BadPlace { offset, .. } if offset == places_at + 4
    ));
    let mut huge = places_data(&[(0, "x", &[0.0, 0.0])]);
    huge[..4].copy_from_slice(&i32::MAX.to_le_bytes());
    assert!(matches!(
        error_of(&file(&[small_grid(), chunk(4, "PLACES", &huge)])),
        MapError::BadPlace { offset, .. } if offset == places_at
    ));
    let short_pose = chunk(4, "PLACES", &places_data(&[(1, "x", &[0.0, 0.0])]));
    assert!(matches!(
        error_of(&file(&[small_grid(), short_pose])),
        MapError::Truncated {
            what: "place theta",
            ..
        }
    ));
    let nan_place = chunk(4, "PLACES", &places_data(&[(0, "x", &[f32::NAN, 0.0])]));
    assert!(matches!(
        error_of(&file(&[small_grid(), nan_place])),
        MapError::NotFinite {
            what: "place x",
            ..
        }
    ));
}

#[test]
fn a_missing_or_second_grid_is_an_error() {
    assert!(matches!(
        error_of(&file(&[chunk(32, "CREATOR", &[0; 4])])),
        MapError::MissingGrid
    ));
    let second_at = HEADER as u64 + small_grid().len() as u64;
    assert!(matches!(
        error_of(&file(&[small_grid(), small_grid()])),
        MapError::DuplicateGrid { offset } if offset == second_at
    ));
}

#[test]
fn a_corrupt_gzip_stream_is_an_error() {
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(&file(&[small_grid()])).unwrap();
    let mut zipped = gz.finish().unwrap();
    let n = zipped.len();
    zipped.truncate(n - 6);
    assert!(matches!(error_of(&zipped), MapError::Gzip { .. }));
    assert!(matches!(
        error_of(&[0x1f, 0x8b, 0, 0]),
        MapError::Gzip { .. }
    ));
}

#[test]
fn a_gzip_stream_inflating_past_the_cap_is_too_large_and_the_cap_is_exact() {
    // A valid map followed by 64 KiB of trailing blanks (allowed): 65,619
    // bytes inflated from a few hundred.
    let mut plain = file(&[small_grid()]);
    plain.extend(std::iter::repeat_n(b' ', 64 << 10));
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    gz.write_all(&plain).unwrap();
    let zipped = gz.finish().unwrap();
    assert!(zipped.len() < 1000, "{} bytes", zipped.len());
    let n = plain.len() as u64;
    assert!(matches!(
        parse_carmen_with(&zipped, n - 1),
        Err(MapError::TooLarge { limit }) if limit == n - 1
    ));
    let map = parse_carmen_with(&zipped, n).unwrap();
    assert_eq!((map.width(), map.height()), (3, 2));
    // The plain bytes are parsed in place: the cap is for inflating only.
    assert_eq!(parse_carmen_with(&plain, 1).unwrap().cells(), map.cells());
}

// ---- the text format and resampling -------------------------------------

#[test]
fn the_text_format_round_trips_and_draws_the_top_row_first() {
    let text = "beliefcomp-map 1\n# comment\nresolution 0.5\nsize 4 2\nplace door 1.5 0.5 2.5\nplace lab 0.25 0.75\ngrid\n#..?\n....\n";
    let map = parse_text_map(text).unwrap();
    assert_eq!((map.width(), map.height()), (4, 2));
    assert_eq!(map.class(0, 1), CellClass::Occupied);
    assert_eq!(map.class(3, 1), CellClass::Unknown);
    assert_eq!(map.class(0, 0), CellClass::Free);
    assert_eq!(
        map.place("door").unwrap().kind,
        PlaceKind::Pose { theta: 2.5 }
    );
    assert_eq!(map.place("lab").unwrap().kind, PlaceKind::Position);
    assert_eq!(parse_text_map(&to_text_map(&map)).unwrap(), map);
}

#[test]
fn malformed_text_maps_name_the_line() {
    let line_of = |text: &str| match parse_text_map(text) {
        Err(MapError::Text { line, .. }) => line,
        other => panic!("{other:?}"),
    };
    assert_eq!(line_of("not a map\n"), 1);
    assert_eq!(line_of("beliefcomp-map 1\nresolution x\n"), 2);
    assert_eq!(
        line_of("beliefcomp-map 1\nresolution 1\nsize 2 1\ngrid\n.\n"),
        5
    );
    assert_eq!(
        line_of("beliefcomp-map 1\nresolution 1\nsize 2 1\ngrid\n.x\n"),
        5
    );
    assert_eq!(
        line_of("beliefcomp-map 1\nresolution 1\nsize 2 2\ngrid\n..\n"),
        6
    );
    assert_eq!(
        line_of("beliefcomp-map 1\nresolution 1\nsize 9999999 9999999\ngrid\n"),
        4
    );
    assert_eq!(
        line_of("beliefcomp-map 1\nresolution 1\nsize 1 1\ngrid\n.\nextra\n"),
        6
    );
    assert_eq!(
        line_of("beliefcomp-map 1\nresolution -1\nsize 1 1\ngrid\n.\n"),
        4
    );
    assert_eq!(line_of("beliefcomp-map 1\nfoo 1\n"), 2);
}

#[test]
fn resampling_follows_the_documented_rule() {
    // 4 x 2 fine cells at 0.5 m -> 2 x 1 at 1 m; an extra column (x = 4) is dropped.
    // Block 0: 2 free, 1 occupied, 1 unknown -> free (half free).
    // Block 1: 1 free, 0 occupied, 3 unknown -> unknown.
    let text = "beliefcomp-map 1\nresolution 0.5\nsize 5 2\ngrid\n.???#\n.#.?#\n";
    let map = parse_text_map(text).unwrap();
    let coarse = resample(&map, &ResampleParams::new(1.0)).unwrap();
    assert_eq!(
        (coarse.width(), coarse.height(), coarse.resolution()),
        (2, 1, 1.0)
    );
    assert_eq!(coarse.class(0, 0), CellClass::Free);
    assert_eq!(coarse.class(1, 0), CellClass::Unknown);
    // Block with 1 free of 4 and one wall -> occupied.
    let walls =
        parse_text_map("beliefcomp-map 1\nresolution 0.5\nsize 2 2\ngrid\n#?\n.?\n").unwrap();
    let c = resample(&walls, &ResampleParams::new(1.0)).unwrap();
    assert_eq!(c.class(0, 0), CellClass::Occupied);
    // A stricter rule turns the first block unfree.
    let strict = ResampleParams {
        resolution: 1.0,
        min_free_fraction: 0.75,
    };
    assert_eq!(
        resample(&map, &strict).unwrap().class(0, 0),
        CellClass::Occupied
    );
    // Invalid parameters are errors naming the parameter.
    for bad in [ResampleParams::new(0.75), ResampleParams::new(10.0)] {
        assert!(matches!(
            resample(&map, &bad),
            Err(MapError::InvalidParameter {
                name: "resolution",
                ..
            })
        ));
    }
    let zero = ResampleParams {
        resolution: 1.0,
        min_free_fraction: 0.0,
    };
    assert!(matches!(
        resample(&map, &zero),
        Err(MapError::InvalidParameter {
            name: "min_free_fraction",
            ..
        })
    ));
}

#[test]
fn a_cell_index_numbers_whole_or_free_cells() {
    let map = OccupancyMap::new(3, 2, 1.0, vec![0.0, 1.0, 0.0, -1.0, 0.0, 0.9]).unwrap();
    let whole = CellIndex::new(&map, CellSelection::Whole).unwrap();
    assert_eq!(whole.len(), 6);
    assert_eq!(whole.number_of(2, 1), Some(5));
    let free = CellIndex::new(&map, CellSelection::FreeOnly).unwrap();
    assert_eq!(free.cells(), &[(0, 0), (2, 0), (1, 1)]);
    assert_eq!(free.number_of(1, 1), Some(2));
    assert_eq!(free.number_of(1, 0), None);
    assert_eq!(free.number_of(7, 0), None);
}
