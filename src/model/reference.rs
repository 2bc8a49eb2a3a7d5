//! The reference learner: a wider sigmoid MLP (default 12-64-64-1) trained
//! with Adam on mini-batches of the same (sample, cell) pairs as the
//! paper's online 12-10-1, until its learning rate has annealed to 0. It
//! shows what the data allows, and so what the paper's small network and
//! online training cost. For comparison only: it is never used for mapping.
//!
//! Same seed ⇒ the same held-out points as [`super::training`] (the split
//! uses the same stream), so the two validation scores are comparable.
//! Random streams ([`crate::rng::stream`]): `TRAIN_SPLIT` for the split,
//! `TRAIN_STEPS` for the batches, `TRAIN_BLOCKS` for the MSE blocks; `device.seed(seed)`
//! for the initial weights.

#![allow(deprecated)] // burn 0.22 deprecates the NdArray device, the backend this crate enables.

use super::fast::FastNet;
use super::local::{InputScaling, LocalMapSpec, N_INPUTS};
use super::network::{training_device, InverseSensorNet};
use super::samples::{block_mse, held_out_report, split, Samples};
use super::training::{TrainConfig, TrainOutcome, MAX_HIDDEN};
use super::DatasetInfo;
use crate::arena::Arena;
use crate::dataset::Dataset;
use crate::error::{Error, Result};
use crate::progress::Progress;
use crate::rng::{rng_for, stream};
use burn::lr_scheduler::cosine::CosineAnnealingLrSchedulerConfig;
use burn::optim::{AdamConfig, GradientsParams};
use burn::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// Settings of a reference run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReferenceConfig {
    pub spec: LocalMapSpec,
    /// Units of each hidden layer. Default [64, 64].
    pub hidden: Vec<usize>,
    pub scaling: InputScaling,
    /// Samples per Adam step. Default 256.
    pub batch: usize,
    /// Adam steps; the learning rate follows a cosine from `learning_rate`
    /// to 0 over them (burn's cosine-annealing scheduler). Default 180 000:
    /// on the L set the block MSE has levelled off by then (0.0206 at 72k
    /// steps, 0.0201 at 180k), while 20 000 steps left the validation MSE
    /// at 0.043 instead of 0.030.
    pub steps: usize,
    /// Initial Adam learning rate, in (0, 1]. Default 0.003.
    pub learning_rate: f64,
    /// Steps between two block-MSE measurements (blocks of 20 000 samples).
    pub measure_every: usize,
    pub seed: u64,
    pub validation_fraction: f64,
}

impl Default for ReferenceConfig {
    fn default() -> Self {
        let online = TrainConfig::default();
        ReferenceConfig {
            spec: online.spec,
            hidden: vec![64, 64],
            scaling: online.scaling,
            batch: 256,
            steps: 180_000,
            learning_rate: 0.003,
            measure_every: 1000,
            seed: online.seed,
            validation_fraction: online.validation_fraction,
        }
    }
}

/// Samples in each block-MSE measurement.
const BLOCK: usize = 20_000;

impl ReferenceConfig {
    /// Checks every setting's range; messages name the field.
    pub fn validate(&self) -> Result<()> {
        self.spec.validate()?;
        let bad = |m: String| Err(Error::invalid(format!("reference: {m}")));
        if self.hidden.is_empty()
            || self.hidden.len() > 8
            || self.hidden.iter().any(|h| *h == 0 || *h > MAX_HIDDEN)
        {
            return bad(format!(
                "hidden {:?}: expected 1 to 8 layers of 1..={MAX_HIDDEN} units",
                self.hidden
            ));
        }
        if self.batch == 0 || self.batch > 65_536 {
            return bad(format!("batch {} must be in 1..=65536", self.batch));
        }
        if self.steps == 0 || self.measure_every == 0 {
            return bad("steps and measure_every must be at least 1".into());
        }
        if !(self.learning_rate > 0.0 && self.learning_rate <= 1.0) {
            return bad(format!(
                "learning_rate {} must be in (0, 1]",
                self.learning_rate
            ));
        }
        if !(0.0..1.0).contains(&self.validation_fraction) {
            return bad(format!(
                "validation_fraction {} must be in [0, 1)",
                self.validation_fraction
            ));
        }
        Ok(())
    }

    /// The online settings this run shares (local map, first layer,
    /// scaling, seed, split), as recorded in the model's metadata.
    fn as_train_config(&self) -> TrainConfig {
        TrainConfig {
            spec: self.spec,
            hidden: self.hidden[0],
            scaling: self.scaling,
            learning_rate: self.learning_rate,
            momentum: 0.0,
            block: BLOCK,
            target_mse: 0.0,
            max_steps: self.steps,
            seed: self.seed,
            validation_fraction: self.validation_fraction,
            ..TrainConfig::default()
        }
    }
}

/// Trains the reference network on `dataset` (`arenas`: one per arena of
/// the manifest), reporting steps to `progress`. The curve's x is samples
/// seen (steps × batch).
pub fn train_reference(
    dataset: &Dataset,
    arenas: &[Arena],
    config: &ReferenceConfig,
    progress: &dyn Progress,
) -> Result<TrainOutcome> {
    config.validate()?;
    let data = Samples::new(dataset, arenas, &config.spec, config.scaling)?;
    let (train_pool, val_pool, val_points) =
        split(dataset, config.seed, config.validation_fraction);
    if train_pool.is_empty() {
        return Err(Error::invalid("the dataset has no samples to train on"));
    }
    let device = training_device();
    let mut model = InverseSensorNet::init(&device, config.seed, &config.hidden);
    let mut optim = AdamConfig::new().init();
    let mut schedule = CosineAnnealingLrSchedulerConfig::new(config.learning_rate, config.steps)
        .init()
        .map_err(|e| Error::invalid(format!("reference: learning-rate schedule: {e}")))?;
    let mut step_rng = rng_for(config.seed, stream::TRAIN_STEPS);
    let mut block_rng = rng_for(config.seed, stream::TRAIN_BLOCKS);
    progress.start(config.steps as u64, "reference");
    let start = Instant::now();
    let mut curve = Vec::new();
    let mut rows = Vec::with_capacity(config.batch * N_INPUTS);
    let mut targets = Vec::with_capacity(config.batch);
    for step in 1..=config.steps {
        rows.clear();
        targets.clear();
        for _ in 0..config.batch {
            let (s, c) = data.draw(&train_pool, &mut step_rng);
            targets.push(data.push(s, c, &mut rows));
        }
        let x = Tensor::<2>::from_data(
            TensorData::new(rows.clone(), [config.batch, N_INPUTS]),
            &device,
        );
        let t =
            Tensor::<2>::from_data(TensorData::new(targets.clone(), [config.batch, 1]), &device);
        let loss = (model.forward(x) - t).powi_scalar(2).mean();
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        model = optim.step(schedule.step(), model, grads);
        progress.advance(1);
        if step % config.measure_every == 0 || step == config.steps {
            let fast = FastNet::from_net(&model.valid());
            let mse = block_mse(&fast, &data, &train_pool, BLOCK, &mut block_rng);
            curve.push((step * config.batch, mse));
            progress.message(&format!("block MSE {mse:.4}"));
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    progress.finish();
    let model = model.valid();
    let validation = held_out_report(&data, &model, config.spec, config.scaling, &val_pool);
    Ok(TrainOutcome {
        model,
        final_block_mse: curve.last().map_or(f64::NAN, |c| c.1),
        curve,
        steps: config.steps,
        reached_target: true,
        seconds,
        steps_per_second: config.steps as f64 / seconds.max(1e-9),
        validation,
        validation_points: val_points,
        config: config.as_train_config(),
        hidden_layers: config.hidden.clone(),
        reference: Some(config.clone()),
        dataset: DatasetInfo::of(dataset),
    })
}
