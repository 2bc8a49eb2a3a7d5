//! The inverse sensor model: online training steps (batch 1, burn autodiff
//! on NdArray; criterion's rate is steps/s), inference of one reading's
//! local map (613 cells given as robot-frame positions, the mapping loop's
//! per-iteration call) and of local maps in batch (the default lattice's
//! inputs computed once, as `evaluate` does) by the fast path, in cells/s,
//! beside burn's batched forward pass on the same cells.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use irmodel::data::dataset::Dataset;
use irmodel::data::generate::DatasetConfig;
use irmodel::model::network::{inference_device, predict_rows};
use irmodel::model::{self, features, InverseSensorModel, LocalMapSpec, TrainConfig};
use irmodel::robot::khepera::ir::IrSensors;
use irmodel::world::arena::Arena;
use std::hint::black_box;

/// The same allocator as the `irmodel` binary (burn allocates on every op).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn bench(c: &mut Criterion) {
    let d = Dataset::generate(&DatasetConfig::default(), &IrSensors::default()).unwrap();
    let arena = Arena::load(&d.manifest.arena).unwrap();
    // No held-out points, and one block at the end: the time is the steps'.
    let steps = 10_000;
    let config = TrainConfig {
        max_steps: steps,
        block: steps,
        target_mse: 0.0,
        validation_fraction: 0.0,
        ..TrainConfig::default()
    };

    let mut g = c.benchmark_group("model");
    g.sample_size(10);
    g.throughput(Throughput::Elements(steps as u64));
    g.bench_function("train 10000 batch-1 steps", |b| {
        b.iter(|| {
            black_box(
                model::train(&d, &arena, &config, &irmodel::support::progress::Silent)
                    .unwrap()
                    .steps,
            )
        })
    });

    let dir = tempfile::tempdir().unwrap();
    let o = model::train(&d, &arena, &config, &irmodel::support::progress::Silent).unwrap();
    model::folder::save(&o, dir.path()).unwrap();
    let m = InverseSensorModel::load(dir.path()).unwrap();
    // 613 cells: the R = 70 mm, 5 mm lattice (the default R = 60 mm has 441).
    let cells = LocalMapSpec {
        radius_m: 0.07,
        cell_m: 0.005,
    }
    .cells();
    let ir = d.samples[100].ir;
    g.sample_size(50);
    g.throughput(Throughput::Elements(cells.len() as u64));
    g.bench_function("predict 613 cells", |b| {
        b.iter(|| black_box(m.predict(black_box(&ir), &cells)))
    });
    // Local maps in batch, as `evaluate` scores them: the default lattice
    // (441 cells), its position inputs computed once, 100 readings.
    let fast = m.fast();
    let lattice = fast.spec.cells();
    let positions = fast.positions(&lattice);
    let readings: Vec<_> = d
        .samples
        .iter()
        .step_by(50)
        .take(100)
        .map(|s| s.ir)
        .collect();
    g.throughput(Throughput::Elements(
        (lattice.len() * readings.len()) as u64,
    ));
    g.bench_function("local maps in batch, 100 readings x 441 cells", |b| {
        b.iter(|| {
            for ir in &readings {
                black_box(fast.predict_positions(black_box(ir), &positions));
            }
        })
    });
    g.throughput(Throughput::Elements(cells.len() as u64));
    // The same cells through burn's forward pass (the reference).
    let device = inference_device();
    let scaling = m.fast().scaling;
    g.bench_function("predict 613 cells, burn forward", |b| {
        b.iter(|| {
            let rows: Vec<f32> = cells
                .iter()
                .flat_map(|c| features(black_box(&ir), *c, &m.spec(), scaling))
                .collect();
            black_box(predict_rows(m.network(), rows, &device))
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
