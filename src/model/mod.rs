//! The neural inverse sensor model of the paper's Sec. 4: a 12-10-1 MLP
//! (burn) that maps the 8 IR readings and a cell's local coordinates to
//! P(cell occupied).
//!
//! Data flows one way: [`local`] (cells and features) → [`network`] (the
//! burn module) → [`training`] (online SGD, saving a model folder) →
//! [`inference`] (loading a folder, batched prediction).
//!
//! A model folder holds `model.bpk` (burn's burnpack file), `metadata.json`
//! ([`ModelMetadata`]) and `curve.csv` (step,block_mse); the `train`
//! command adds `curve.png` and `timing.json` (wall-clock time, kept out of
//! the metadata so that a retrained model's folder is byte-identical).

pub mod inference;
pub mod local;
pub mod network;
pub mod training;

pub use inference::InverseSensorModel;
pub use local::{features, FeatureLayout, LocalMapSpec};
pub use training::{read_curve, save, train, TrainConfig, TrainOutcome, ValidationMetrics};

use crate::dataset::Dataset;
use crate::khepera::RobotParams;
use serde::{Deserialize, Serialize};

/// File names inside a model folder.
pub const MODEL_FILE: &str = "model.bpk";
pub const METADATA_FILE: &str = "metadata.json";
pub const CURVE_CSV: &str = "curve.csv";
pub const CURVE_PNG: &str = "curve.png";

/// Version of `metadata.json`.
pub const METADATA_VERSION: u32 = 1;

/// What a model was trained on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DatasetInfo {
    /// [`Dataset::hash`] of the training set.
    pub hash: String,
    /// The arena as the manifest names it (built-in name or file), and its name.
    pub arena: String,
    pub arena_name: String,
    pub rows: usize,
    pub noise: bool,
    /// The robot and IR model the readings were simulated with.
    pub robot: RobotParams,
    /// Position (x, y) of every dataset point, by point id.
    pub points: Vec<[f64; 2]>,
    /// Simulated or imported readings (from the manifest).
    #[serde(default)]
    pub source: crate::dataset::Source,
    /// SHA-256 of the IR profile the readings were simulated with (from the manifest).
    #[serde(default)]
    pub ir_profile_sha256: Option<String>,
}

impl DatasetInfo {
    pub fn of(d: &Dataset) -> Self {
        let n = d.samples.iter().map(|s| s.point + 1).max().unwrap_or(0);
        let mut points = vec![[f64::NAN; 2]; n];
        for s in &d.samples {
            points[s.point] = [s.pose.x, s.pose.y];
        }
        // JSON has no NaN: ids without samples (none in generated sets) keep (0, 0).
        for p in &mut points {
            if p[0].is_nan() {
                *p = [0.0, 0.0];
            }
        }
        DatasetInfo {
            hash: d.hash(),
            arena: d.manifest.arena.clone(),
            arena_name: d.manifest.arena_name.clone(),
            rows: d.samples.len(),
            noise: d.manifest.noise,
            robot: d.manifest.robot.clone(),
            points,
            source: d.manifest.source,
            ir_profile_sha256: d.manifest.ir_profile_sha256.clone(),
        }
    }
}

/// `metadata.json` of a model folder.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelMetadata {
    pub format_version: u32,
    pub architecture: String,
    /// The inputs (names, scalings, R, cell size); checked on load.
    pub layout: FeatureLayout,
    pub model_file: String,
    /// SHA-256 of `model_file`; checked on load.
    pub model_sha256: String,
    /// [`layout_sha256`] of `model_sha256` and `layout`: ties the inputs
    /// to the weights, so a layout edited after training (say, R) is refused.
    pub layout_sha256: String,
    /// The training settings (learning rate, momentum, block D, target, seed, …).
    #[serde(flatten)]
    pub training: TrainConfig,
    pub steps: usize,
    pub final_block_mse: f64,
    pub reached_target: bool,
    /// Validation MSE (= Brier score), None when nothing was held out.
    pub validation_mse: Option<f64>,
    pub validation: Option<ValidationMetrics>,
    pub validation_points: Vec<usize>,
    pub dataset: DatasetInfo,
}

impl ModelMetadata {
    /// The metadata of a finished run whose model file hashes to `model_sha256`.
    pub fn new(o: &TrainOutcome, model_sha256: String) -> Self {
        ModelMetadata {
            format_version: METADATA_VERSION,
            architecture: network::ARCHITECTURE.into(),
            layout: FeatureLayout::for_spec(&o.config.spec),
            layout_sha256: layout_sha256(&model_sha256, &FeatureLayout::for_spec(&o.config.spec)),
            model_file: MODEL_FILE.into(),
            model_sha256,
            training: o.config.clone(),
            steps: o.steps,
            final_block_mse: o.final_block_mse,
            reached_target: o.reached_target,
            validation_mse: o.validation.as_ref().map(|v| v.mse),
            validation: o.validation.clone(),
            validation_points: o.validation_points.clone(),
            dataset: o.dataset.clone(),
        }
    }
}

/// SHA-256 of the weights' hash followed by the layout's JSON: what
/// `metadata.json` records as `layout_sha256`.
pub fn layout_sha256(model_sha256: &str, layout: &FeatureLayout) -> String {
    let json = serde_json::to_string(layout).unwrap_or_default();
    crate::io::sha256_hex(format!("{model_sha256}\n{json}").as_bytes())
}
