//! What the oracle tests share: repository paths, JSON vectors, and the entry-by-entry
//! comparison at 1e-9 relative to the oracle's largest entry.
#![allow(dead_code)]

use serde_json::Value;

pub const TOL: f64 = 1e-9;

pub fn repo(p: &str) -> String {
    format!("{}/../../{p}", env!("CARGO_MANIFEST_DIR"))
}

pub fn vec1(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `ours` against `theirs` (from `oracle`), entry by entry, at [`TOL`] times the larger of 1
/// and the oracle's largest magnitude.
pub fn close_to(oracle: &str, what: &str, case: &str, k: usize, ours: &[f64], theirs: &[f64]) {
    assert_eq!(ours.len(), theirs.len(), "{case} state {k} {what}: sizes");
    let scale = theirs.iter().fold(1.0f64, |a, x| a.max(x.abs()));
    for (i, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (a - b).abs() <= TOL * scale,
            "{case} state {k} {what}[{i}]: ours {a} vs {oracle} {b} (scale {scale})"
        );
    }
}
