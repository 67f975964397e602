//! Saving and loading models: round trips, and every kind of bad file is an error.

mod common;

use epca::{
    Compressor, Distributions, Epca, EpcaError, EpcaModel, Exponential, Gaussian, Pca, PcaModel,
};

fn data() -> (Vec<f64>, usize) {
    (common::blobs(3, 25, 12), 25)
}

#[test]
fn epca_and_pca_models_round_trip() {
    let (v, d) = data();
    let dist = Distributions::new(&v, d).unwrap();
    for normalized in [false, true] {
        let m = Epca::params(3)
            .normalized(normalized)
            .max_iterations(30)
            .fit(dist)
            .unwrap();
        let mut bytes = Vec::new();
        m.save(&mut bytes).unwrap();
        assert_eq!(&bytes[..8], epca::MAGIC);
        let back = EpcaModel::<Exponential>::load(bytes.as_slice()).unwrap();
        assert_eq!(back.basis(), m.basis());
        assert_eq!(back.coordinates(), m.coordinates());
        assert_eq!(back.info(), m.info());
        assert_eq!(back.is_normalized(), normalized);
        let b = dist.column(4);
        assert_eq!(back.project(b, None).unwrap(), m.project(b, None).unwrap());
    }
    let p = Pca::params(2).centered(true).fit(dist).unwrap();
    let dir = std::env::temp_dir().join(format!("epca-io-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("pca.model");
    p.save_file(&path).unwrap();
    let q = PcaModel::load_file(&path).unwrap();
    assert_eq!(q.basis(), p.basis());
    assert_eq!(q.mean(), p.mean());
    assert!(q.is_centered());
    // Saved through a temporary sibling and renamed: overwriting leaves
    // only the model in the folder.
    p.save_file(&path).unwrap();
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, [std::ffi::OsString::from("pca.model")]);
    // A folder that does not exist: the error names the file.
    let missing = dir.join("no-such-folder").join("pca.model");
    match p.save_file(&missing) {
        Err(EpcaError::Io(e)) => {
            assert!(
                e.to_string().contains(&missing.display().to_string()),
                "{e}"
            )
        }
        other => panic!("expected an I/O error, got {other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn truncated_foreign_and_mismatched_files_are_errors() {
    let (v, d) = data();
    let dist = Distributions::new(&v, d).unwrap();
    let m = Epca::params(2).max_iterations(5).fit(dist).unwrap();
    let mut bytes = Vec::new();
    m.save(&mut bytes).unwrap();
    let format_err = |r: Result<EpcaModel<Exponential>, EpcaError>| match r {
        Err(EpcaError::Format(msg)) => msg,
        other => panic!("expected a format error, got {other:?}"),
    };
    // Truncated anywhere: in the header or in the body.
    for cut in [0, 5, 10, 14, bytes.len() / 2, bytes.len() - 1] {
        format_err(EpcaModel::<Exponential>::load(&bytes[..cut]));
    }
    // Foreign bytes.
    assert!(
        format_err(EpcaModel::<Exponential>::load(&b"method,bases\n1,2\n"[..])).contains("magic")
    );
    // Another format version.
    let mut v2 = bytes.clone();
    v2[8] = 99;
    assert!(format_err(EpcaModel::<Exponential>::load(v2.as_slice())).contains("version"));
    // Another family or kind.
    assert!(
        matches!(EpcaModel::<Gaussian>::load(bytes.as_slice()), Err(EpcaError::Format(m)) if m.contains("epca-exponential"))
    );
    assert!(matches!(
        PcaModel::load(bytes.as_slice()),
        Err(EpcaError::Format(_))
    ));
    let mut pca_bytes = Vec::new();
    Pca::params(1)
        .fit(dist)
        .unwrap()
        .save(&mut pca_bytes)
        .unwrap();
    assert!(format_err(EpcaModel::<Exponential>::load(pca_bytes.as_slice())).contains("pca"));
    // A missing file is an I/O error.
    assert!(matches!(
        EpcaModel::<Exponential>::load_file("/nonexistent/model"),
        Err(EpcaError::Io(_))
    ));
}

#[test]
fn damaged_lengths_anywhere_are_format_errors_not_aborts() {
    // Issue 16 found saved POMDP models aborting on a damaged length; the
    // same damage here: every byte after the magic set to every varint
    // prefix (0xFB..=0xFE announce 2-, 4-, 8- and 16-byte integers) or to
    // 0xFF loads or fails with a format error; none panics or aborts.
    let (v, d) = data();
    let dist = Distributions::new(&v, d).unwrap();
    let m = Epca::params(2).max_iterations(3).fit(dist).unwrap();
    let mut bytes = Vec::new();
    m.save(&mut bytes).unwrap();
    let mut pca_bytes = Vec::new();
    Pca::params(2)
        .fit(dist)
        .unwrap()
        .save(&mut pca_bytes)
        .unwrap();
    let mut refused = 0;
    for at in 8..bytes.len().max(pca_bytes.len()) {
        for prefix in [0xFB, 0xFC, 0xFD, 0xFE, 0xFF] {
            if at < bytes.len() {
                let mut damaged = bytes.clone();
                damaged[at] = prefix;
                match EpcaModel::<Exponential>::load(damaged.as_slice()) {
                    Ok(_) => {}
                    Err(EpcaError::Format(_)) => refused += 1,
                    Err(other) => panic!("byte {at} = {prefix:#x}: {other:?}"),
                }
            }
            if at < pca_bytes.len() {
                let mut damaged = pca_bytes.clone();
                damaged[at] = prefix;
                match PcaModel::load(damaged.as_slice()) {
                    Ok(_) => {}
                    Err(EpcaError::Format(_)) => refused += 1,
                    Err(other) => panic!("pca byte {at} = {prefix:#x}: {other:?}"),
                }
            }
        }
    }
    assert!(refused > 0);
}

#[test]
fn fuzz_regression_pca_size_product_overflow() {
    // Found by the epca_model fuzz target (fuzz/artifacts crash-0a545155…):
    // a PCA model file whose dim x n_bases overflows usize. It panicked
    // ("attempt to multiply with overflow") in builds with overflow checks
    // (debug, fuzz); in release the product wrapped. Now a format error.
    let bytes = b"\x45\x50\x43\x41\x4d\x4f\x44\x4c\x01\x00\x00\x00\x03\x70\x63\x61\xfa\xfd\xff\x00\xff\xff\xc8\x1d\x00\x2c\x00\x00\x00\x00\x00\x00\x00\x00\x00";
    assert!(matches!(
        PcaModel::load(&bytes[..]),
        Err(EpcaError::Format(_))
    ));
    assert!(matches!(
        EpcaModel::<Exponential>::load(&bytes[..]),
        Err(EpcaError::Format(_))
    ));
}

#[test]
fn a_dimension_whose_product_wraps_to_the_stored_basis_is_refused() {
    // dim = 2^63 with 2 bases: dim x n_bases wraps to 0, which matched an
    // emptied basis, so the model was accepted and building its projection
    // table panicked (an out-of-range slice, in release too). The sizes are
    // now multiplied with overflow checks, and n_bases <= dim.
    let (v, d) = data();
    let dist = Distributions::new(&v, d).unwrap();
    let m = Epca::params(2).max_iterations(3).fit(dist).unwrap();
    let mut bytes = Vec::new();
    m.save(&mut bytes).unwrap();
    let header = 8 + 4 + 1 + bytes[12] as usize;
    let body = &bytes[header..];
    // dim, n_bases, normalized, ridge (8 bytes), then the basis length.
    assert_eq!(
        (body[0], body[1], body[11]),
        (25, 2, 50),
        "layout as written"
    );
    let mut damaged = bytes[..header].to_vec();
    damaged.push(0xFD);
    damaged.extend_from_slice(&(1u64 << 63).to_le_bytes());
    damaged.extend_from_slice(&body[1..11]);
    damaged.push(0);
    damaged.extend_from_slice(&body[12 + 50 * 8..]);
    match EpcaModel::<Exponential>::load(damaged.as_slice()) {
        Err(EpcaError::Format(msg)) => assert!(msg.contains("inconsistent"), "{msg}"),
        other => panic!(
            "expected a format error, got {:?}",
            other.map(|_| "a model")
        ),
    }
}

#[test]
fn fuzz_regression_pca_model_with_a_nan_is_refused() {
    // Found by the epca_model fuzz target (crash-537d2c8d…): a PCA model
    // file with a NaN in its basis loaded, and would have spread NaN into
    // every projection. Now a format error.
    let bytes = b"\x45\x50\x43\x41\x4d\x4f\x44\x4c\x01\x00\x00\x00\x03\x70\x63\x61\x06\x02\x00\x06\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x00\x0c\xa4\x7b\x96\xfe\xff\xff\xff\xff\xff\xff\xff\x66\xdf\xf4\xdc\x3f\xd9\x50\x77\x88\x1a\x36\xd9\x3f\x71\xb7\x53\x63\xfc\xd2\xd5\x3f\xa7\x99\xaa\x5f\x85\x2e\xd3\x3f\x97\xb5\xb5\x94\x32\xc9\xda\x3f\x0b\xd7\xf2\xe5\x00\x72\xcf\xbf\xf6\x33\x36\xfe\x17\xac\xda\x3f\x4d\xd1\x26\x47\x43\x78\xe2\x3f\xc1\x45\x79\x47\x90\x41\xbd\x3f\xb4\xf1\xfa\xc5\xdd\xd3\xdc\xbf\xd2\xc5\x1d\x22\x0f\xce\xdd\xbf\x12\x91\xab\x9d\x7f\xed\x0a\xd8\x3f\x7c\x44\xa6\x83\xc1\xe6\xbf\xbf\x93\x7c\x84\x11\x10\x61\xda\x3f\x23\xc3\x0f\xd9\x87\xb3\xc6\xbf\xdb\xc2\xdd\x83\x0a\x7b\xda\x3f\x66\x1a\x9a\x6e\x7c\x32\xca\xbf\xc5\xde\x22\x88\xb2\x4f\xdb\x3f\xa9\x24\x09\xb3\x6d\x73\xa8\xbf\x56\x6f\x4f\xd4\xab\x8e\xdb\x3f\xab\xda\x43\x49\xef\x96\xab\xbf\x09\x16\x6a\x91\xbf\x1e\xdb\x3f\xc2\xe7\x7f\x24\x73\x57\xbf\x3f\xa9\xc5\x8c\xa8\x93\x54\xdb\x3f\x27\x82\x66\x49\xef\x41\xc2\x3f\x1d\x25\x24\x58\xdf\xfa\xd9\x3f\x36\x9c\x7d\x77\x29\xc3\xc3\x3f\x01\x79\x1b\xe6\x92\x03\xda\x3f\x02\x0d\xa6\x9f\xee\xe5\xc6\x3f\x02\x0e\x4d\x34\xdd\xb7\xdd\xf3\x3f\xa0\x26\x16\xbf\x63\x8b\xdb\x3f";
    match PcaModel::load(&bytes[..]) {
        Err(EpcaError::Format(msg)) => assert!(msg.contains("not a finite number"), "{msg}"),
        other => panic!(
            "expected a format error, got {:?}",
            other.map(|_| "a model")
        ),
    }
}
