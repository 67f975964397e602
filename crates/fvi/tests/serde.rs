//! Saved averagers and tabular MDPs load back identical, and damaged data is an error.

mod common;

use fvi::{Averager, GridAverager, KnnAverager, KnnWeighting, TabularMdp};

#[test]
fn averagers_round_trip() {
    let grid = GridAverager::multilinear(&[0.0, -1.0], &[1.0, 1.0], &[3, 4]).unwrap();
    let back: GridAverager = serde_json::from_str(&serde_json::to_string(&grid).unwrap()).unwrap();
    assert_eq!(back, grid);
    let knn = KnnAverager::new(
        &[vec![0.0, 1.0], vec![2.0, 3.0], vec![4.0, 5.0]],
        2,
        KnnWeighting::InverseDistance,
    )
    .unwrap();
    let back: KnnAverager = serde_json::from_str(&serde_json::to_string(&knn).unwrap()).unwrap();
    assert_eq!(back, knn);
    assert_eq!(back.nearest_point(&[3.9, 5.0]), 2);
    // A saved grid with a broken count is refused with the grid's own error.
    let bad = r#"{"lower":[0.0],"upper":[1.0],"counts":[0],"mode":"Cell"}"#;
    let err = serde_json::from_str::<GridAverager>(bad).unwrap_err();
    assert!(err.to_string().contains("count of 0"), "{err}");
    let bad = r#"{"dim":2,"points":[0.0,1.0,2.0],"k":1,"weighting":"Uniform"}"#;
    assert!(serde_json::from_str::<KnnAverager>(bad).is_err());
}

#[test]
fn tabular_mdp_round_trips_and_damage_is_detected() {
    let mdp = common::random_mdp(11, 6, 2, 0.2);
    // bincode keeps every bit (serde_json may round the last digit).
    let config = bincode::config::standard();
    let bytes = bincode::serde::encode_to_vec(&mdp, config).unwrap();
    let (back, _): (TabularMdp, usize) = bincode::serde::decode_from_slice(&bytes, config).unwrap();
    assert_eq!(back, mdp);
    let text = serde_json::to_string(&mdp).unwrap();
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    value["cols"][0] = serde_json::json!(99);
    let err = serde_json::from_value::<TabularMdp>(value).unwrap_err();
    assert!(err.to_string().contains("columns"), "{err}");
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    value["probs"][0] = serde_json::json!(5.0);
    assert!(serde_json::from_value::<TabularMdp>(value).is_err());
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    value["rewards"].as_array_mut().unwrap().pop();
    let err = serde_json::from_value::<TabularMdp>(value).unwrap_err();
    assert!(err.to_string().contains("sizes"), "{err}");
}
