//! The E-PCA and PCA model-file readers on arbitrary bytes (seeds: small
//! models fitted at run time). A model that loads saves back to bytes that
//! load again with the same basis.
#![no_main]

use epca::{EpcaModel, Exponential, Gaussian, PcaModel};

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(m) = EpcaModel::<Exponential>::load(data) {
        let mut bytes = Vec::new();
        m.save(&mut bytes).expect("saving to memory");
        let back = EpcaModel::<Exponential>::load(bytes.as_slice()).expect("loads again");
        assert_eq!(back.basis(), m.basis());
    }
    let _ = EpcaModel::<Gaussian>::load(data);
    if let Ok(m) = PcaModel::load(data) {
        let mut bytes = Vec::new();
        m.save(&mut bytes).expect("saving to memory");
        let back = PcaModel::load(bytes.as_slice()).expect("loads again");
        assert_eq!(back.basis(), m.basis());
    }
});
