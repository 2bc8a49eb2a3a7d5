//! The neural inverse sensor model of the paper's Sec. 4: a 12-10-1 MLP
//! (burn) that maps the 8 IR readings and a cell's local coordinates to
//! P(cell occupied).
//!
//! Data flows one way: [`local`] (cells and features) → [`network`] (the
//! burn module) → [`fast`] (its weights in plain arrays, fast batched
//! forward pass) → [`evaluate`] (scores of local maps) → [`training`]
//! (online SGD, saving a model folder) and [`reference`] (a wider network
//! trained in mini-batches, for comparison only) → [`inference`] (loading
//! a folder, batched prediction).
//!
//! A model folder holds `model.bpk` (burn's burnpack file), `metadata.json`
//! ([`ModelMetadata`]) and `curve.csv` (step,block_mse); the `train`
//! command adds `curve.png` and `timing.json` (wall-clock time, kept out of
//! the metadata so that a retrained model's folder is byte-identical).

pub mod evaluate;
pub mod fast;
pub mod inference;
pub mod local;
pub mod network;
pub mod reference;
pub mod samples;
pub mod training;

pub use evaluate::{Evaluator, Report};
pub use inference::InverseSensorModel;
pub use local::{features, FeatureLayout, InputScaling, LocalMapSpec};
pub use training::{read_curve, save, train, train_arenas, TrainConfig, TrainOutcome};

use crate::dataset::{ArenaPart, Dataset};
use crate::khepera::RobotParams;
use serde::{Deserialize, Serialize};

/// File names inside a model folder.
pub const MODEL_FILE: &str = "model.bpk";
pub const METADATA_FILE: &str = "metadata.json";
pub const CURVE_CSV: &str = "curve.csv";
pub const CURVE_PNG: &str = "curve.png";

/// Version of `metadata.json` (2: hidden layers, input scaling, evaluation scores).
pub const METADATA_VERSION: u32 = 2;

/// What a model was trained on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DatasetInfo {
    /// [`Dataset::hash`] of the training set.
    pub hash: String,
    /// The arena as the manifest names it (built-in name or file), and its name.
    pub arena: String,
    pub arena_name: String,
    /// Every arena of the set and its points (one entry for a single-arena set).
    pub arenas: Vec<ArenaPart>,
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
            arenas: d.manifest.parts(),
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
    /// Units of each hidden layer (`[10]`: the paper's 12-10-1); checked
    /// against the architecture and the model file's weights on load.
    pub hidden_layers: Vec<usize>,
    /// A reference learner ([`reference`]): for comparison only, never for mapping.
    #[serde(default)]
    pub reference: bool,
    /// The reference run's own settings (batch, Adam steps, …).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_training: Option<reference::ReferenceConfig>,
    /// The inputs (names, scalings, R, cell size); checked on load.
    pub layout: FeatureLayout,
    pub model_file: String,
    /// SHA-256 of `model_file`; checked on load.
    pub model_sha256: String,
    /// [`layout_sha256`] of `model_sha256`, `layout` and `hidden_layers`:
    /// ties the inputs (R, cell size, input scaling) and the architecture to
    /// the weights, so a layout edited after training (say, R) is refused.
    pub layout_sha256: String,
    /// The training settings (learning rate, momentum, block D, target, seed, …;
    /// for a reference, those its run shares with online training).
    #[serde(flatten)]
    pub training: TrainConfig,
    pub steps: usize,
    pub final_block_mse: f64,
    pub reached_target: bool,
    /// Validation MSE (= Brier score), None when nothing was held out.
    pub validation_mse: Option<f64>,
    /// Scores on the held-out points ([`evaluate`]).
    pub validation: Option<Report>,
    pub validation_points: Vec<usize>,
    pub dataset: DatasetInfo,
}

impl ModelMetadata {
    /// The metadata of a finished run whose model file hashes to `model_sha256`.
    pub fn new(o: &TrainOutcome, model_sha256: String) -> Self {
        ModelMetadata {
            format_version: METADATA_VERSION,
            architecture: network::architecture(&o.hidden_layers),
            hidden_layers: o.hidden_layers.clone(),
            reference: o.reference.is_some(),
            reference_training: o.reference.clone(),
            layout: FeatureLayout::for_spec(&o.config.spec, o.config.scaling),
            layout_sha256: layout_sha256(
                &model_sha256,
                &FeatureLayout::for_spec(&o.config.spec, o.config.scaling),
                &o.hidden_layers,
            ),
            model_file: MODEL_FILE.into(),
            model_sha256,
            training: o.config.clone(),
            steps: o.steps,
            final_block_mse: o.final_block_mse,
            reached_target: o.reached_target,
            validation_mse: o.validation.as_ref().map(|v| v.overall.mse),
            validation: o.validation.clone(),
            validation_points: o.validation_points.clone(),
            dataset: o.dataset.clone(),
        }
    }

    /// Units of each hidden layer.
    pub fn hidden_layers(&self) -> Vec<usize> {
        self.hidden_layers.clone()
    }

    /// Checks that the metadata is self-consistent and that this build
    /// computes its inputs; the message names the first problem.
    pub fn check(&self) -> std::result::Result<(), String> {
        self.layout.check()?;
        if self.layout.spec() != self.training.spec {
            return Err("`layout` and `spec` give different local maps (R or cell size)".into());
        }
        if self.layout.scaling != self.training.scaling {
            return Err(format!(
                "`layout.scaling` is {:?} but `scaling` is {:?}",
                self.layout.scaling, self.training.scaling
            ));
        }
        let h = &self.hidden_layers;
        if h.is_empty() || h.len() > 8 || h.iter().any(|n| *n == 0 || *n > training::MAX_HIDDEN) {
            return Err(format!(
                "`hidden_layers` {h:?}: expected 1 to 8 layers of 1..={} units",
                training::MAX_HIDDEN
            ));
        }
        if !self.reference && h != &[self.training.hidden] {
            return Err(format!(
                "`hidden_layers` {h:?} disagrees with `hidden` = {}",
                self.training.hidden
            ));
        }
        if self.architecture != network::architecture(h) {
            return Err(format!(
                "`architecture` is `{}`, but `hidden_layers` {h:?} make `{}`",
                self.architecture,
                network::architecture(h)
            ));
        }
        Ok(())
    }
}

/// SHA-256 of the weights' hash, the layout's JSON (which includes the
/// input scaling) and the hidden layers' sizes, one per line: what
/// `metadata.json` records as `layout_sha256`.
pub fn layout_sha256(
    model_sha256: &str,
    layout: &FeatureLayout,
    hidden_layers: &[usize],
) -> String {
    let json = serde_json::to_string(layout).unwrap_or_default();
    let hidden = serde_json::to_string(hidden_layers).unwrap_or_default();
    crate::io::sha256_hex(format!("{model_sha256}\n{json}\n{hidden}").as_bytes())
}
