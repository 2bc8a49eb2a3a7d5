//! `irmodel train`: online SGD (batch 1) of the inverse sensor model until
//! the block MSE reaches the target; writes the model folder and its
//! training curve.

use super::{dataset_or_default, wrote, Bar};
use crate::error::Result;
use crate::model::{TrainConfig, TrainOutcome, CURVE_PNG};
use crate::staged::StagedDir;
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct TrainArgs {
    /// Training set folder [default: the built-in datasets/khepera-l, generated if missing].
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// Output model folder.
    #[arg(long, default_value = super::DEFAULT_MODEL_DIR)]
    pub out: PathBuf,
    /// Seed of the initial weights, the validation split and the sample order.
    #[arg(long, default_value_t = TrainConfig::default().seed)]
    pub seed: u64,
    /// Stop when the MSE of a block of D fresh samples is at most this.
    #[arg(long, allow_negative_numbers = true, default_value_t = TrainConfig::default().target_mse)]
    pub target_mse: f64,
    /// SGD learning rate.
    #[arg(long, allow_negative_numbers = true, default_value_t = TrainConfig::default().learning_rate)]
    pub lr: f64,
    /// SGD momentum (0 = plain SGD).
    #[arg(long, allow_negative_numbers = true, default_value_t = TrainConfig::default().momentum)]
    pub momentum: f64,
    /// D: steps between MSE measurements and the size of each measured block.
    #[arg(long, default_value_t = TrainConfig::default().block)]
    pub block: usize,
    /// Give up after this many steps (saying so).
    #[arg(long, default_value_t = TrainConfig::default().max_steps)]
    pub max_steps: usize,
}

/// Flag of each [`TrainConfig`] field, for error messages.
const FLAGS: [(&str, &str); 5] = [
    ("learning_rate", "--lr"),
    ("momentum", "--momentum"),
    ("block", "--block"),
    ("target_mse", "--target-mse"),
    ("max_steps", "--max-steps"),
];

pub fn run(a: &TrainArgs) -> Result<()> {
    let config = TrainConfig {
        seed: a.seed,
        target_mse: a.target_mse,
        learning_rate: a.lr,
        momentum: a.momentum,
        block: a.block,
        max_steps: a.max_steps,
        ..Default::default()
    };
    train_and_save(a.dataset.as_deref(), &a.out, &config)
        .map(|_| ())
        .map_err(|e| e.for_flags(&FLAGS))
}

/// Trains on the dataset in `dataset` (the built-in default when `None`)
/// and saves the model folder `out` with its `curve.png`.
pub fn train_and_save(
    dataset: Option<&Path>,
    out: &Path,
    config: &TrainConfig,
) -> Result<TrainOutcome> {
    config.validate()?;
    let data = dataset_or_default(dataset)?;
    let dir = dataset.unwrap_or(Path::new(super::DEFAULT_DATASET_DIR));
    let arena = data.arena(dir)?;
    let staged = StagedDir::new(out)?;
    let outcome = crate::model::train(&data, &arena, config, &Bar::new())?;
    crate::model::save(&outcome, staged.path())?;
    crate::plot::training::plot_training_curve(
        &outcome.curve,
        config.target_mse,
        &staged.path().join(CURVE_PNG),
    )?;
    super::write_timing(
        staged.path(),
        &serde_json::json!({
            "seconds": outcome.seconds,
            "steps_per_second": outcome.steps_per_second,
        }),
    )?;
    staged.commit()?;
    eprint!("{}", outcome.summary());
    wrote(out);
    Ok(outcome)
}
