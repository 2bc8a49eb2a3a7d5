//! The (sample, cell) pairs the inverse sensor model learns from and is
//! scored on: each dataset sample's reading features, each local-map cell's
//! position features, and the label of a pair — whether the cell's world
//! position is occupied in the sample's own arena. Also the split of the
//! dataset's points into training and held-out ones (stream `TRAIN_SPLIT`:
//! online and reference training with the same seed hold out the same
//! points), and the block MSE of the paper's stopping criterion.

use super::evaluate::Evaluator;
use super::fast::{FastModel, FastNet};
use super::local::{position_features, reading_features, InputScaling, LocalMapSpec, N_INPUTS};
use super::ModelMetadata;
use crate::arena::Arena;
use crate::dataset::Dataset;
use crate::error::{Error, Result};
use crate::geometry::Vec2;
use crate::khepera::{BODY_RADIUS, N_SENSORS};
use crate::rng::{rng_for, stream};
use rand::seq::SliceRandom;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The training data: per-sample reading features and arena, per-cell
/// position features, and the world positions that give the targets.
pub(crate) struct Samples<'a> {
    arenas: &'a [Arena],
    /// Index into `arenas` of each sample's arena.
    arena_of: Vec<usize>,
    dataset: &'a Dataset,
    readings: Vec<[f32; N_SENSORS]>,
    pub(crate) cells: Vec<Vec2>,
    cell_features: Vec<[f32; 4]>,
}

impl<'a> Samples<'a> {
    /// The samples of `dataset`, labelled by `arenas` (one per arena of the
    /// dataset, in the manifest's order).
    pub(crate) fn new(
        dataset: &'a Dataset,
        arenas: &'a [Arena],
        spec: &LocalMapSpec,
        scaling: InputScaling,
    ) -> Result<Self> {
        let parts = dataset.manifest.parts();
        if arenas.len() != parts.len() {
            return Err(Error::invalid(format!(
                "the dataset was made in {} arena(s) ({}), but {} were given",
                parts.len(),
                parts
                    .iter()
                    .map(|p| p.arena.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                arenas.len()
            )));
        }
        let cells = spec.cells();
        Ok(Samples {
            arenas,
            arena_of: dataset.arena_indices()?,
            dataset,
            readings: dataset
                .samples
                .iter()
                .map(|s| reading_features(&s.ir, scaling))
                .collect(),
            cell_features: cells.iter().map(|c| position_features(*c, spec)).collect(),
            cells,
        })
    }

    /// Whether cell `c` of sample `s`'s local map is occupied in its arena.
    pub(crate) fn label(&self, s: usize, c: usize) -> bool {
        let world = self.dataset.samples[s].pose.to_world(self.cells[c]);
        self.arenas[self.arena_of[s]].is_occupied(world)
    }

    /// Appends the 12 inputs of (sample `s`, cell `c`) to `row`; returns the target.
    pub(crate) fn push(&self, s: usize, c: usize, row: &mut Vec<f32>) -> f32 {
        row.extend_from_slice(&self.readings[s]);
        row.extend_from_slice(&self.cell_features[c]);
        f32::from(u8::from(self.label(s, c)))
    }

    /// A random (sample of `pool`, cell) pair.
    pub(crate) fn draw(&self, pool: &[usize], rng: &mut ChaCha8Rng) -> (usize, usize) {
        (
            pool[rng.random_range(0..pool.len())],
            rng.random_range(0..self.cells.len()),
        )
    }

    /// Scores of `model` on every cell of every sample in `pool`.
    pub(crate) fn evaluate(&self, model: &FastModel, pool: &[usize]) -> Evaluator {
        let mut e = Evaluator::new(&self.cells, BODY_RADIUS);
        let mut labels = Vec::with_capacity(self.cells.len());
        for &s in pool {
            labels.clear();
            labels.extend((0..self.cells.len()).map(|c| self.label(s, c)));
            let p = model.predict_positions(&self.dataset.samples[s].ir, &self.cell_features);
            e.add_map(&p, &labels);
        }
        e
    }
}

/// Splits the dataset's points: returns (training sample indices,
/// validation sample indices, validation point ids).
pub(crate) fn split(
    dataset: &Dataset,
    seed: u64,
    validation_fraction: f64,
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mut points: Vec<usize> = dataset.samples.iter().map(|s| s.point).collect();
    points.sort_unstable();
    points.dedup();
    let n = points.len();
    let mut n_val = (validation_fraction * n as f64).round() as usize;
    if validation_fraction > 0.0 && n > 1 {
        n_val = n_val.max(1);
    }
    n_val = n_val.min(n.saturating_sub(1));
    points.shuffle(&mut rng_for(seed, stream::TRAIN_SPLIT));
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

/// MSE of `model` over `block` fresh random samples (all cells, as the paper).
pub(crate) fn block_mse(
    model: &FastNet,
    data: &Samples,
    pool: &[usize],
    block: usize,
    rng: &mut ChaCha8Rng,
) -> f64 {
    let mut rows = Vec::with_capacity(block * N_INPUTS);
    let mut targets = Vec::with_capacity(block);
    for _ in 0..block {
        let (s, c) = data.draw(pool, rng);
        targets.push(data.push(s, c, &mut rows));
    }
    let out = model.predict_rows(&rows);
    out.iter()
        .zip(&targets)
        .map(|(o, t)| f64::from(o - t).powi(2))
        .sum::<f64>()
        / block as f64
}

/// Which samples of a dataset [`evaluate_dataset`] scored.
#[derive(Clone, Debug, PartialEq)]
pub enum Subset {
    /// The dataset is the model's training set: only its held-out points.
    HeldOut { points: usize },
    /// Another dataset: every sample.
    All,
}

/// Scores a model (its fast path and metadata) on `dataset`, each
/// sample's true local map from its own arena (`arenas`, in the manifest's
/// order). When the dataset is the one the model was trained on (same
/// hash), only the model's held-out points are scored.
pub fn evaluate_dataset(
    model: &FastModel,
    metadata: &ModelMetadata,
    dataset: &Dataset,
    arenas: &[Arena],
) -> Result<(Evaluator, Subset)> {
    let data = Samples::new(dataset, arenas, &model.spec, model.scaling)?;
    let (pool, subset) = if dataset.hash() == metadata.dataset.hash {
        let mut held = metadata.validation_points.clone();
        held.sort_unstable();
        if held.is_empty() {
            return Err(Error::invalid(
                "the dataset is the model's training set and the model held no points out: evaluate on another dataset",
            ));
        }
        let pool: Vec<usize> = (0..dataset.samples.len())
            .filter(|&i| held.binary_search(&dataset.samples[i].point).is_ok())
            .collect();
        (pool, Subset::HeldOut { points: held.len() })
    } else {
        ((0..dataset.samples.len()).collect(), Subset::All)
    };
    Ok((data.evaluate(model, &pool), subset))
}
