//! The study's reference data (`validation/reference/study.ron`) loads, and its two exponent
//! tables agree where they overlap (lambda 1 at Gamma 1.10).

use grainspread::validation::reference::load_reference;
use std::path::Path;

#[test]
fn the_study_tables_load_and_agree_at_lambda_1_gamma_1_10() {
    let r = load_reference(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/validation/reference/study.ron"
    )))
    .unwrap();
    assert_eq!(r.exponents_lambda_1.len(), 9);
    assert_eq!(r.exponents_gamma_1_10.len(), 4);
    let t31 = r
        .exponents_lambda_1
        .iter()
        .find(|e| (e.gamma - 1.10).abs() < 1e-9)
        .unwrap();
    let t32 = r
        .exponents_gamma_1_10
        .iter()
        .find(|e| (e.lambda - 1.0).abs() < 1e-9)
        .unwrap();
    assert_eq!((t31.m, t31.n), (t32.m, t32.n));
    let lambdas: Vec<f64> = r.exponents_gamma_1_10.iter().map(|e| e.lambda).collect();
    assert_eq!(lambdas, [0.0, 0.25, 0.5, 1.0]);
}
