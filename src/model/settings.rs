//! The settings of both learners: the paper's online training
//! ([`super::training`]) and the reference learner ([`super::reference`]),
//! each checked field by field.

use super::features::{InputScaling, LocalMapSpec};
use super::network::N_HIDDEN;
use crate::support::error::{Error, Result};
use burn::lr_scheduler::constant::ConstantLr;
use burn::lr_scheduler::linear::LinearLrSchedulerConfig;
use burn::lr_scheduler::module_lr_scheduler::ModuleLrScheduler;
use serde::{Deserialize, Serialize};

/// Samples in each block-MSE measurement of the reference learner.
pub(super) const REFERENCE_BLOCK: usize = 20_000;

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
        crate::support::limits::current().check(
            crate::support::limits::Quantity::Block,
            "`block`",
            self.block,
        )?;
        if !(self.target_mse.is_finite() && self.target_mse >= 0.0) {
            return bad("target_mse", "must be ≥ 0", self.target_mse.to_string());
        }
        if self.max_steps == 0 {
            return bad("max_steps", "must be at least 1", "0".into());
        }
        crate::support::limits::current().check_field(
            crate::support::limits::Quantity::TrainingSamples,
            "max_steps",
            "(one sample per step): ",
            self.max_steps,
        )?;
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
    pub(super) fn schedule(&self) -> Result<ModuleLrScheduler> {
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
        crate::support::limits::current().check_field(
            crate::support::limits::Quantity::TrainingSamples,
            "steps",
            &format!("{} × batch {}: ", self.steps, self.batch),
            crate::support::limits::Size::product(&[self.steps as u64, self.batch as u64]),
        )?;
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
    pub(super) fn as_train_config(&self) -> TrainConfig {
        TrainConfig {
            spec: self.spec,
            hidden: self.hidden[0],
            scaling: self.scaling,
            learning_rate: self.learning_rate,
            momentum: 0.0,
            block: REFERENCE_BLOCK,
            target_mse: 0.0,
            max_steps: self.steps,
            seed: self.seed,
            validation_fraction: self.validation_fraction,
            ..TrainConfig::default()
        }
    }
}
