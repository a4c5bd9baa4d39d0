//! The study's spreading exponents, W(t) - W(t0) ~ (t - t0)^m up to (t - t0)/T = 16 and ~ ^n
//! after (t0 = 5 T): Table 3.1 (against Gamma on the lambda = 1 plate) and Table 3.2 (against
//! the plate's bumpiness lambda at Gamma 1.10), from the embedded copy of
//! `validation/reference/study.ron` (docs/study.md). The figures set them beside a run's fits;
//! `validate` reads the file itself, with its tolerances.

use serde::{Deserialize, Serialize};

/// One row of the study's Table 3.1: the exponents at Gamma = a w^2 / g on the lambda = 1 plate.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct ExponentRow {
    pub gamma: f64,
    pub m: f64,
    pub n: f64,
}

/// One row of the study's Table 3.2: the exponents at Gamma 1.10 on the plate of bumpiness
/// lambda (bump diameter / mean grain diameter; 0 is the smooth plate).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct PlateRow {
    pub lambda: f64,
    pub m: f64,
    pub n: f64,
}

/// The two tables of `validation/reference/study.ron` (its other fields are left out here).
#[derive(Debug, Clone, Default, Deserialize)]
struct Tables {
    exponents_lambda_1: Vec<ExponentRow>,
    #[serde(default)]
    exponents_gamma_1_10: Vec<PlateRow>,
}

const STUDY_RON: &str = include_str!("../../validation/reference/study.ron");

/// Gamma of a run and of a table row are the same to within this (the tables give two decimals).
pub const GAMMA_MATCH: f64 = 0.015;

fn tables() -> Tables {
    ron::from_str(STUDY_RON).unwrap_or_default()
}

/// Table 3.1, in the study's order of Gamma.
pub fn lambda_1() -> Vec<ExponentRow> {
    tables().exponents_lambda_1
}

/// Table 3.2, in the study's order of lambda.
pub fn gamma_1_10() -> Vec<PlateRow> {
    tables().exponents_gamma_1_10
}

/// The row of `rows` (Table 3.1) for a run at `gamma` on plate `lambda`, where the study has
/// one: lambda = 1 and Gamma within [`GAMMA_MATCH`] of one of its values.
pub fn at_lambda_1(rows: &[ExponentRow], gamma: f64, lambda: f64) -> Option<ExponentRow> {
    rows.iter()
        .find(|e| (e.gamma - gamma).abs() < GAMMA_MATCH && (lambda - 1.0).abs() < 1e-9)
        .copied()
}

/// The study's (m, n) for a run at `gamma` on plate `lambda`, from either table, with the
/// table's name; None where the study has no such run.
pub fn at(gamma: f64, lambda: f64) -> Option<(f64, f64, &'static str)> {
    let t = tables();
    at_in(
        &t.exponents_lambda_1,
        &t.exponents_gamma_1_10,
        gamma,
        lambda,
    )
}

/// As [`at`], from the tables `lambda_1` (3.1) and `gamma_1_10` (3.2) given (a reference file
/// the caller loaded).
pub fn at_in(
    lambda_1: &[ExponentRow],
    gamma_1_10: &[PlateRow],
    gamma: f64,
    lambda: f64,
) -> Option<(f64, f64, &'static str)> {
    if let Some(e) = at_lambda_1(lambda_1, gamma, lambda) {
        return Some((e.m, e.n, "Table 3.1"));
    }
    gamma_1_10
        .iter()
        .find(|p| (gamma - 1.10).abs() < GAMMA_MATCH && (p.lambda - lambda).abs() < 1e-9)
        .map(|p| (p.m, p.n, "Table 3.2"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_tables_parse_from_the_embedded_reference() {
        assert_eq!(lambda_1().len(), 9);
        assert_eq!(gamma_1_10().len(), 4);
        assert_eq!(at(1.1025, 1.0), Some((0.82, 0.46, "Table 3.1")));
        assert_eq!(at(2.47, 1.0), Some((0.71, 0.48, "Table 3.1")));
        assert_eq!(at(1.10, 0.25), Some((0.85, 0.50, "Table 3.2")));
        assert_eq!(at(1.10, 0.0), Some((0.81, 0.47, "Table 3.2")));
        assert_eq!(at(2.47, 0.5), None);
        assert_eq!(at(1.30, 1.0), None);
    }
}
