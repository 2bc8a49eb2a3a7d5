//! Online training of the inverse sensor model (paper Sec. 4).
//!
//! Each step is one backpropagation update on one sample (batch size 1):
//! a random pose of a training point and a random cell of its local map,
//! with target 1 if the arena is occupied at that cell's world position and
//! 0 otherwise. Every `block` steps the mean squared error
//! (1/D)·Σ(Tᵢ − Oᵢ)² over a fresh random block of D = `block` samples is
//! measured (forward only, no gradients); training stops once it is
//! ≤ `target_mse` (the paper: 0.03) or after `max_steps`.
//!
//! Some dataset points (all their rotations) are held out: the validation
//! metrics are computed on every cell of every held-out pose.
//!
//! Random streams (all seeded from `seed`, see [`crate::rng::stream`]):
//! `TRAIN_SPLIT` picks the held-out points, `TRAIN_STEPS` the training
//! samples, `TRAIN_BLOCKS` the MSE blocks; `device.seed(seed)` draws the
//! initial weights. Same seed and dataset ⇒ the same weights.

#![allow(deprecated)] // burn 0.22 deprecates the NdArray device, the backend this crate enables.

use super::local::{position_features, reading_features, LocalMapSpec, N_INPUTS};
use super::network::{predict_rows, training_device, InverseSensorNet};
use super::{DatasetInfo, ModelMetadata, CURVE_CSV, METADATA_FILE, MODEL_FILE};
use crate::arena::Arena;
use crate::dataset::Dataset;
use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::io;
use crate::khepera::N_SENSORS;
use crate::progress::Progress;
use crate::rng::{rng_for, stream};
use burn::optim::momentum::MomentumConfig;
use burn::optim::{GradientsParams, SgdConfig};
use burn::prelude::*;
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Training settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// The local map (R, cell size).
    pub spec: LocalMapSpec,
    /// SGD learning rate (per sample, on the squared error (T − O)²). Default 0.2.
    pub learning_rate: f64,
    /// Classical momentum (no dampening); 0 turns it off. Default 0.5.
    pub momentum: f64,
    /// D: steps between MSE measurements, and the size of each measured block. Default
    /// 20 000: a block of 5000 samples measures the MSE with a standard error near
    /// 0.002, so training tended to stop at the first lucky block (validation MSE
    /// 0.039 vs 0.037 with 20 000, for 55k vs 240k steps).
    pub block: usize,
    /// Stop once a block's MSE is ≤ this. Default 0.03 (the paper's criterion).
    pub target_mse: f64,
    /// Stop after this many steps even if the target is not reached. Default 3 000 000.
    pub max_steps: usize,
    /// Seed of the initial weights, the split and the sample order. Default 1.
    pub seed: u64,
    /// Fraction of dataset points held out for validation. Default 0.13 (10 of 78).
    pub validation_fraction: f64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            spec: LocalMapSpec::default(),
            learning_rate: 0.2,
            momentum: 0.5,
            block: 20_000,
            target_mse: 0.03,
            max_steps: 3_000_000,
            seed: 1,
            validation_fraction: 0.13,
        }
    }
}

impl TrainConfig {
    /// Checks every setting's range; errors name the field.
    pub fn validate(&self) -> Result<()> {
        self.spec.validate()?;
        let bad = |field: &str, what: &str, v: String| {
            Err(Error::field(field, format!("{what}, got {v}")))
        };
        if !(self.learning_rate.is_finite() && self.learning_rate > 0.0) {
            return bad(
                "learning_rate",
                "must be a positive number",
                self.learning_rate.to_string(),
            );
        }
        if !(self.momentum.is_finite() && (0.0..1.0).contains(&self.momentum)) {
            return bad("momentum", "must be in [0, 1)", self.momentum.to_string());
        }
        if self.block == 0 {
            return bad("block", "must be at least 1", "0".into());
        }
        crate::limits::current().check(crate::limits::Quantity::Block, "`block`", self.block)?;
        if !(self.target_mse.is_finite() && self.target_mse >= 0.0) {
            return bad("target_mse", "must be ≥ 0", self.target_mse.to_string());
        }
        if self.max_steps == 0 {
            return bad("max_steps", "must be at least 1", "0".into());
        }
        if !(0.0..1.0).contains(&self.validation_fraction) {
            return bad(
                "validation_fraction",
                "must be in [0, 1)",
                self.validation_fraction.to_string(),
            );
        }
        Ok(())
    }
}

/// Metrics on every cell of every held-out pose.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValidationMetrics {
    /// Held-out dataset points (all rotations of each).
    pub points: usize,
    /// Cells evaluated (poses × local-map cells).
    pub cells: usize,
    /// Mean (T − O)². For 0/1 targets this is also the Brier score.
    pub mse: f64,
    /// Brier score over the occupied cells only, and over the free cells only.
    pub brier_occupied: f64,
    pub brier_free: f64,
    /// Mean binary cross-entropy −[T ln O + (1 − T) ln(1 − O)] (nats; O clamped to [1e-7, 1 − 1e-7]).
    pub cross_entropy: f64,
    /// Fraction of cells with (O ≥ 0.5) = T.
    pub accuracy: f64,
    /// Fraction of occupied cells.
    pub occupied_fraction: f64,
}

/// The result of a training run.
#[derive(Debug)]
pub struct TrainOutcome {
    /// The trained network (plain device, ready for inference).
    pub model: InverseSensorNet,
    /// (step, block MSE) after every block.
    pub curve: Vec<(usize, f64)>,
    pub final_block_mse: f64,
    pub steps: usize,
    pub reached_target: bool,
    pub seconds: f64,
    pub steps_per_second: f64,
    /// None when no point was held out.
    pub validation: Option<ValidationMetrics>,
    /// Ids of the held-out points.
    pub validation_points: Vec<usize>,
    pub config: TrainConfig,
    pub dataset: DatasetInfo,
}

impl TrainOutcome {
    /// A few lines describing the run.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "{} steps in {:.1} s ({:.0} steps/s); final block MSE {:.4} ({} the target {})\n",
            self.steps,
            self.seconds,
            self.steps_per_second,
            self.final_block_mse,
            if self.reached_target {
                "reached"
            } else {
                "did NOT reach"
            },
            self.config.target_mse
        );
        if let Some(v) = &self.validation {
            s.push_str(&format!(
                "validation ({} points, {} cells): MSE = Brier {:.4} (occupied {:.4}, free {:.4}), cross-entropy {:.4}, accuracy {:.3}\n",
                v.points, v.cells, v.mse, v.brier_occupied, v.brier_free, v.cross_entropy, v.accuracy
            ));
        }
        s
    }
}

/// The training data: per-sample reading features, per-cell position
/// features, and the world positions that give the targets.
struct Samples<'a> {
    arena: &'a Arena,
    dataset: &'a Dataset,
    readings: Vec<[f32; N_SENSORS]>,
    cells: Vec<Vec2>,
    cell_features: Vec<[f32; 4]>,
}

impl Samples<'_> {
    /// Appends the 12 inputs of (sample `s`, cell `c`) to `row`; returns the target.
    fn push(&self, s: usize, c: usize, row: &mut Vec<f32>) -> f32 {
        row.extend_from_slice(&self.readings[s]);
        row.extend_from_slice(&self.cell_features[c]);
        let world = self.dataset.samples[s].pose.to_world(self.cells[c]);
        if self.arena.is_occupied(world) {
            1.0
        } else {
            0.0
        }
    }

    /// A random (sample of `pool`, cell) pair.
    fn draw(&self, pool: &[usize], rng: &mut ChaCha8Rng) -> (usize, usize) {
        (
            pool[rng.random_range(0..pool.len())],
            rng.random_range(0..self.cells.len()),
        )
    }
}

/// Splits the dataset's points: returns (training sample indices,
/// validation sample indices, validation point ids).
fn split(dataset: &Dataset, config: &TrainConfig) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mut points: Vec<usize> = dataset.samples.iter().map(|s| s.point).collect();
    points.sort_unstable();
    points.dedup();
    let n = points.len();
    let mut n_val = (config.validation_fraction * n as f64).round() as usize;
    if config.validation_fraction > 0.0 && n > 1 {
        n_val = n_val.max(1);
    }
    n_val = n_val.min(n.saturating_sub(1));
    points.shuffle(&mut rng_for(config.seed, stream::TRAIN_SPLIT));
    let mut held: Vec<usize> = points[..n_val].to_vec();
    held.sort_unstable();
    let (mut train, mut val) = (Vec::new(), Vec::new());
    for (i, s) in dataset.samples.iter().enumerate() {
        if held.binary_search(&s.point).is_ok() {
            val.push(i);
        } else {
            train.push(i);
        }
    }
    (train, val, held)
}

/// MSE of `model` over `block` fresh random samples (one batched forward pass).
fn block_mse(
    model: &InverseSensorNet,
    data: &Samples,
    pool: &[usize],
    block: usize,
    rng: &mut ChaCha8Rng,
    device: &Device,
) -> f64 {
    let mut rows = Vec::with_capacity(block * N_INPUTS);
    let mut targets = Vec::with_capacity(block);
    for _ in 0..block {
        let (s, c) = data.draw(pool, rng);
        targets.push(data.push(s, c, &mut rows));
    }
    let out = predict_rows(model, rows, device);
    out.iter()
        .zip(&targets)
        .map(|(o, t)| f64::from(o - t).powi(2))
        .sum::<f64>()
        / block as f64
}

/// Validation metrics over every cell of every sample in `pool`.
fn validation_metrics(
    model: &InverseSensorNet,
    data: &Samples,
    pool: &[usize],
    points: usize,
    device: &Device,
) -> ValidationMetrics {
    let (mut n, mut se, mut ce, mut correct) = (0usize, 0f64, 0f64, 0usize);
    let (mut n_occ, mut se_occ, mut se_free) = (0usize, 0f64, 0f64);
    let chunk_samples = (8192 / data.cells.len()).max(1);
    for chunk in pool.chunks(chunk_samples) {
        let mut rows = Vec::with_capacity(chunk.len() * data.cells.len() * N_INPUTS);
        let mut targets = Vec::with_capacity(chunk.len() * data.cells.len());
        for &s in chunk {
            for c in 0..data.cells.len() {
                targets.push(data.push(s, c, &mut rows));
            }
        }
        let out = predict_rows(model, rows, device);
        for (o, t) in out.iter().zip(&targets) {
            let (o, t) = (f64::from(*o), f64::from(*t));
            let e = (t - o).powi(2);
            let oc = o.clamp(1e-7, 1.0 - 1e-7);
            n += 1;
            se += e;
            ce -= t * oc.ln() + (1.0 - t) * (1.0 - oc).ln();
            correct += usize::from((o >= 0.5) == (t >= 0.5));
            if t >= 0.5 {
                n_occ += 1;
                se_occ += e;
            } else {
                se_free += e;
            }
        }
    }
    let div = |a: f64, b: usize| if b == 0 { 0.0 } else { a / b as f64 };
    ValidationMetrics {
        points,
        cells: n,
        mse: div(se, n),
        brier_occupied: div(se_occ, n_occ),
        brier_free: div(se_free, n - n_occ),
        cross_entropy: div(ce, n),
        accuracy: div(correct as f64, n),
        occupied_fraction: div(n_occ as f64, n),
    }
}

/// Trains the network on `dataset` (whose true local maps come from
/// `arena`), reporting steps and block MSEs to `progress`.
pub fn train(
    dataset: &Dataset,
    arena: &Arena,
    config: &TrainConfig,
    progress: &dyn Progress,
) -> Result<TrainOutcome> {
    config.validate()?;
    let spec = config.spec;
    let cells = spec.cells();
    let data = Samples {
        arena,
        dataset,
        readings: dataset
            .samples
            .iter()
            .map(|s| reading_features(&s.ir))
            .collect(),
        cell_features: cells.iter().map(|c| position_features(*c, &spec)).collect(),
        cells,
    };
    let (train_pool, val_pool, val_points) = split(dataset, config);
    if train_pool.is_empty() {
        return Err(Error::invalid("the dataset has no samples to train on"));
    }

    let device = training_device();
    let mut model = InverseSensorNet::init(&device, config.seed);
    let momentum = (config.momentum > 0.0).then(|| {
        MomentumConfig::new()
            .with_momentum(config.momentum)
            .with_dampening(0.0)
    });
    let mut optim = SgdConfig::new().with_momentum(momentum).init();
    let mut step_rng = rng_for(config.seed, stream::TRAIN_STEPS);
    let mut block_rng = rng_for(config.seed, stream::TRAIN_BLOCKS);
    let plain = super::network::inference_device();

    progress.start(config.max_steps as u64, "training");
    let start = Instant::now();
    let mut curve = Vec::new();
    let mut row = Vec::with_capacity(N_INPUTS);
    let mut steps = 0;
    let mut reached = false;
    while steps < config.max_steps {
        let (s, c) = data.draw(&train_pool, &mut step_rng);
        row.clear();
        let target = data.push(s, c, &mut row);
        let x = Tensor::<2>::from_data(TensorData::new(row.clone(), [1, N_INPUTS]), &device);
        let t = Tensor::<2>::from_data(TensorData::new(vec![target], [1, 1]), &device);
        let loss = (model.forward(x) - t).powi_scalar(2); // [1, 1]: one sample
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(config.learning_rate, model, grads);
        steps += 1;
        if steps % 1000 == 0 {
            progress.advance(1000);
        }
        if steps % config.block == 0 || steps == config.max_steps {
            let mse = block_mse(
                &model.valid(),
                &data,
                &train_pool,
                config.block,
                &mut block_rng,
                &plain,
            );
            curve.push((steps, mse));
            progress.message(&format!("block MSE {mse:.4}"));
            if mse <= config.target_mse {
                reached = true;
                break;
            }
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    progress.finish();

    let model = model.valid();
    let validation = (!val_pool.is_empty())
        .then(|| validation_metrics(&model, &data, &val_pool, val_points.len(), &plain));
    Ok(TrainOutcome {
        model,
        final_block_mse: curve.last().map_or(f64::NAN, |c| c.1),
        curve,
        steps,
        reached_target: reached,
        seconds,
        steps_per_second: steps as f64 / seconds.max(1e-9),
        validation,
        validation_points: val_points,
        config: config.clone(),
        dataset: DatasetInfo::of(dataset),
    })
}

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
        curve.push((
            s.trim().parse().map_err(|_| bad())?,
            m.trim().parse().map_err(|_| bad())?,
        ));
    }
    Ok(curve)
}
