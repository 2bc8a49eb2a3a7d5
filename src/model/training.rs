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

use super::evaluate::Report;
use super::fast::FastNet;
use super::local::{InputScaling, LocalMapSpec, N_INPUTS};
use super::network::{training_device, InverseSensorNet, N_HIDDEN};
use super::samples::{block_mse, held_out_report, split, Samples};
use super::{DatasetInfo, ModelMetadata, CURVE_CSV, METADATA_FILE, MODEL_FILE};
use crate::arena::Arena;
use crate::dataset::Dataset;
use crate::error::{Error, Result};
use crate::io;
use crate::progress::Progress;
use crate::rng::{rng_for, stream};
use burn::lr_scheduler::constant::ConstantLr;
use burn::lr_scheduler::linear::LinearLrSchedulerConfig;
use burn::lr_scheduler::module_lr_scheduler::ModuleLrScheduler;
use burn::optim::momentum::MomentumConfig;
use burn::optim::{GradientsParams, SgdConfig};
use burn::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Training settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// The local map (R, cell size).
    pub spec: LocalMapSpec,
    /// Hidden units of the 12-H-1 network. Default 10 (the paper's).
    #[serde(default = "paper_hidden")]
    pub hidden: usize,
    /// How the readings are scaled into inputs.
    #[serde(default)]
    pub scaling: InputScaling,
    /// SGD learning rate of the first step (per sample, on the squared
    /// error (T − O)²). Default 0.2.
    pub learning_rate: f64,
    /// The learning rate falls linearly from `learning_rate` to
    /// `final_learning_rate` over the first `lr_decay_steps` steps, then
    /// stays there (burn's linear scheduler; equal rates: constant).
    /// Default 0.02 over 400 000 steps: with the constant 0.2, seeds 11–20
    /// needed up to 500k steps to reach the target, with the decay 320k.
    pub final_learning_rate: f64,
    pub lr_decay_steps: usize,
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

fn paper_hidden() -> usize {
    N_HIDDEN
}

impl Default for TrainConfig {
    fn default() -> Self {
        TrainConfig {
            spec: LocalMapSpec::default(),
            hidden: N_HIDDEN,
            scaling: InputScaling::Linear,
            learning_rate: 0.2,
            final_learning_rate: 0.02,
            lr_decay_steps: 400_000,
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
        if self.final_learning_rate != self.learning_rate {
            let f = self.final_learning_rate;
            if !(f.is_finite() && f >= 0.0 && f < self.learning_rate && self.learning_rate <= 1.0) {
                return bad(
                    "final_learning_rate",
                    "must be in [0, learning_rate] (a falling rate needs learning_rate ≤ 1)",
                    f.to_string(),
                );
            }
            if self.lr_decay_steps == 0 {
                return bad(
                    "lr_decay_steps",
                    "must be at least 1 when final_learning_rate differs from learning_rate",
                    "0".into(),
                );
            }
        }
        if self.hidden == 0 || self.hidden > MAX_HIDDEN {
            return bad(
                "hidden",
                &format!("must be in 1..={MAX_HIDDEN}"),
                self.hidden.to_string(),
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

    /// The learning rate of each step: falling linearly to
    /// `final_learning_rate` over `lr_decay_steps` (burn's linear
    /// scheduler), or constant when the two rates are equal.
    fn schedule(&self) -> Result<ModuleLrScheduler> {
        if self.final_learning_rate == self.learning_rate {
            return Ok(ModuleLrScheduler::new(ConstantLr::from(self.learning_rate)));
        }
        LinearLrSchedulerConfig::new(
            self.learning_rate,
            self.final_learning_rate,
            self.lr_decay_steps,
        )
        .init()
        .map_err(|e| Error::invalid(format!("learning-rate schedule: {e}")))
    }
}

/// Largest accepted hidden layer.
pub const MAX_HIDDEN: usize = 4096;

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
    /// Scores on every cell of every held-out pose; None when no point was held out.
    pub validation: Option<Report>,
    /// Ids of the held-out points.
    pub validation_points: Vec<usize>,
    pub config: TrainConfig,
    /// Units of each hidden layer (`[config.hidden]` for online training).
    pub hidden_layers: Vec<usize>,
    /// Set for a reference run ([`super::reference`]).
    pub reference: Option<super::reference::ReferenceConfig>,
    pub dataset: DatasetInfo,
}

impl TrainOutcome {
    /// A few lines describing the run.
    pub fn summary(&self) -> String {
        let mut s = match &self.reference {
            Some(r) => format!(
                "reference {}: {} Adam steps of {} samples in {:.1} s; final block MSE {:.4}\n",
                super::network::architecture(&self.hidden_layers),
                self.steps,
                r.batch,
                self.seconds,
                self.final_block_mse
            ),
            None => format!(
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
            ),
        };
        if let Some(v) = &self.validation {
            // The table `irmodel evaluate` prints, for this one model.
            let arch = super::network::architecture(&self.hidden_layers);
            let label = arch.split_whitespace().next().unwrap_or(&arch);
            s.push_str(&format!(
                "validation on the {} held-out points:\n{}",
                self.validation_points.len(),
                super::evaluate::side_by_side(&[(label, v)])
            ));
        }
        s
    }
}

/// Trains the network on a single-arena `dataset` whose true local maps
/// come from `arena`, reporting steps and block MSEs to `progress`.
pub fn train(
    dataset: &Dataset,
    arena: &Arena,
    config: &TrainConfig,
    progress: &dyn Progress,
) -> Result<TrainOutcome> {
    train_arenas(dataset, std::slice::from_ref(arena), config, progress)
}

/// Trains the network on `dataset`, each sample's true local map from its
/// own arena (`arenas`: one per arena of the manifest, in its order).
pub fn train_arenas(
    dataset: &Dataset,
    arenas: &[Arena],
    config: &TrainConfig,
    progress: &dyn Progress,
) -> Result<TrainOutcome> {
    config.validate()?;
    let spec = config.spec;
    let data = Samples::new(dataset, arenas, &spec, config.scaling)?;
    let (train_pool, val_pool, val_points) =
        split(dataset, config.seed, config.validation_fraction);
    if train_pool.is_empty() {
        return Err(Error::invalid("the dataset has no samples to train on"));
    }

    let device = training_device();
    let mut model = InverseSensorNet::init(&device, config.seed, &[config.hidden]);
    let momentum = (config.momentum > 0.0).then(|| {
        MomentumConfig::new()
            .with_momentum(config.momentum)
            .with_dampening(0.0)
    });
    let mut optim = SgdConfig::new().with_momentum(momentum).init();
    let mut schedule = config.schedule()?;
    let mut step_rng = rng_for(config.seed, stream::TRAIN_STEPS);
    let mut block_rng = rng_for(config.seed, stream::TRAIN_BLOCKS);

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
        model = optim.step(schedule.step(), model, grads);
        steps += 1;
        if steps % 1000 == 0 {
            progress.advance(1000);
        }
        if steps % config.block == 0 || steps == config.max_steps {
            let fast = FastNet::from_net(&model.valid());
            let mse = block_mse(&fast, &data, &train_pool, config.block, &mut block_rng);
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
    let validation = held_out_report(&data, &model, spec, config.scaling, &val_pool);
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
        hidden_layers: vec![config.hidden],
        reference: None,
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
