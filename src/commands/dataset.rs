//! `irmodel dataset`: generates and saves the training set.

use crate::dataset::{Dataset, DatasetConfig};
use crate::error::Result;
use crate::khepera::ir::IrSensors;
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub struct DatasetArgs {
    /// Arena (built-in name or file).
    #[arg(long, default_value = "l-obstacle")]
    pub arena: String,
    /// Number of training points.
    #[arg(long, default_value_t = DatasetConfig::default().points)]
    pub points: usize,
    /// Headings per point (72 = 5° steps).
    #[arg(long, default_value_t = DatasetConfig::default().rotations)]
    pub rotations: usize,
    /// Seed of the point choice and the sensor noise.
    #[arg(long, default_value_t = DatasetConfig::default().seed)]
    pub seed: u64,
    /// Output folder (receives poses.csv and manifest.json).
    #[arg(long, default_value = super::DEFAULT_DATASET_DIR)]
    pub out: PathBuf,
    /// Record the noise-free mean response instead of noisy readings.
    #[arg(long)]
    pub no_noise: bool,
}

pub fn run(a: &DatasetArgs) -> Result<()> {
    let config = DatasetConfig {
        arena: a.arena.clone(),
        points: a.points,
        rotations: a.rotations,
        seed: a.seed,
        noise: !a.no_noise,
    };
    generate(&config, &a.out)
        .map(|_| ())
        .map_err(|e| e.for_flags(&[("points", "--points"), ("rotations", "--rotations")]))
}

/// Generates the set of `config`, saves it to `out` and says so.
pub fn generate(config: &DatasetConfig, out: &Path) -> Result<Dataset> {
    let d = Dataset::generate(config, &IrSensors::default())?;
    d.save(out)?;
    eprintln!(
        "wrote {} poses ({} points × {} rotations) to {}",
        d.samples.len(),
        config.points,
        config.rotations,
        out.display()
    );
    Ok(d)
}
