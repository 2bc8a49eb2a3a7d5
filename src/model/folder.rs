//! A model folder on disk: `model.bpk` (burn's burnpack file),
//! `metadata.json` ([`super::metadata::ModelMetadata`]) and `curve.csv`
//! (step,block_mse). Loading is [`super::inference::InverseSensorModel::load`].

use super::metadata::{ModelMetadata, CURVE_CSV, METADATA_FILE, MODEL_FILE};
use super::outcome::TrainOutcome;
use crate::support::error::{Error, Result};
use crate::support::io;
use burn::module::Module;
use std::path::Path;

/// Writes a model folder: `model.bpk` (burn), `curve.csv` and, last,
/// `metadata.json` (so a folder with metadata is complete). Every file is
/// written to a temporary name and renamed.
pub fn save(outcome: &TrainOutcome, dir: &Path) -> Result<ModelMetadata> {
    let model_path = dir.join(MODEL_FILE);
    let bytes = outcome
        .model
        .clone()
        .with_stable_ids()
        .into_record()
        .into_bytes()
        .map_err(|e| Error::format(&model_path, format!("cannot save the model: {e}")))?;
    io::write_atomic(&model_path, &bytes)?;

    let mut csv = String::from("step,block_mse\n");
    for (s, m) in &outcome.curve {
        csv.push_str(&format!("{s},{m:.6}\n"));
    }
    io::write_string(&dir.join(CURVE_CSV), &csv)?;

    let metadata = ModelMetadata::new(outcome, io::sha256_hex(&bytes));
    io::write_json(&dir.join(METADATA_FILE), &metadata)?;
    Ok(metadata)
}

/// Reads the `(step, block MSE)` curve of a model folder's `curve.csv`.
pub fn read_curve(dir: &Path) -> Result<Vec<(usize, f64)>> {
    let csv_path = dir.join(CURVE_CSV);
    let text = io::read_string(&csv_path)?;
    let mut curve = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let bad = || {
            Error::format(
                &csv_path,
                format!("line {}: expected step,block_mse, got `{line}`", i + 1),
            )
        };
        let (s, m) = line.split_once(',').ok_or_else(bad)?;
        let step: usize = s.trim().parse().map_err(|_| bad())?;
        let mse: f64 = m.trim().parse().map_err(|_| bad())?;
        if !(mse.is_finite() && mse >= 0.0) {
            return Err(Error::format(
                &csv_path,
                format!(
                    "line {}: block_mse must be a finite number >= 0, got `{}`",
                    i + 1,
                    m.trim()
                ),
            ));
        }
        if curve.last().is_some_and(|&(prev, _)| step <= prev) {
            return Err(Error::format(
                &csv_path,
                format!(
                    "line {}: step {step} does not follow the previous line's",
                    i + 1
                ),
            ));
        }
        curve.push((step, mse));
    }
    if curve.is_empty() {
        return Err(Error::format(
            &csv_path,
            "no rows after the header (training writes at least one step,block_mse row)",
        ));
    }
    Ok(curve)
}
