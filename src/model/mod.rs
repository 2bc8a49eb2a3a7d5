//! The neural inverse sensor model of the paper's Sec. 4: a 12-10-1 MLP
//! (burn) that maps the 8 IR readings and a cell's local coordinates to
//! P(cell occupied).
//!
//! Data flows one way: [`features`] (cells and inputs) → [`network`] (the
//! burn module) → [`plain`] (its weights in plain arrays, fast batched
//! forward pass) → [`evaluate`] (scores of local maps) → [`samples`]
//! ((sample, cell) pairs, the split, dataset and sweep evaluation) →
//! [`settings`] (of both learners) → [`outcome`] (what a run yields) →
//! [`metadata`] and [`folder`] (a model folder on disk) → [`training`]
//! (online SGD, the paper's) and [`reference`] (a wider network trained in
//! mini-batches) → [`inference`] (loading a folder, batched prediction).
//!
//! Files in dependency order: [`features`] → [`network`] → [`plain`] →
//! [`evaluate`] → [`samples`] → [`settings`] → [`outcome`] → [`metadata`]
//! → [`folder`] → [`training`] → [`reference`] → [`inference`].
//!
//! A model folder holds `model.bpk` (burn's burnpack file), `metadata.json`
//! ([`ModelMetadata`]) and `curve.csv` (step,block_mse); the `train`
//! command adds `curve.png` and `timing.json` (wall-clock time, kept out of
//! the metadata so that a retrained model's folder is byte-identical).

pub mod evaluate;
pub mod features;
pub mod folder;
pub mod inference;
pub mod metadata;
pub mod network;
pub mod outcome;
pub mod plain;
pub mod reference;
pub mod samples;
pub mod settings;
pub mod training;

pub use evaluate::{Evaluator, Report};
pub use features::{features, FeatureLayout, InputScaling, LocalMapSpec};
pub use folder::{read_curve, save};
pub use inference::InverseSensorModel;
pub use metadata::{
    ModelMetadata, CURVE_CSV, CURVE_PNG, METADATA_FILE, METADATA_VERSION, MODEL_FILE,
};
pub use outcome::{DatasetInfo, TrainOutcome};
pub use settings::{ReferenceConfig, TrainConfig};
pub use training::{train, train_arenas};
