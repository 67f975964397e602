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
