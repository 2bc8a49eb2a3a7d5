//! Sonar mapping throughput: readings per second from a robot pose to a fused
//! cell update on the Table 1 grid (lab-15x20 at 10 cm, 152 × 202 cells).
//! Each iteration is one sensing pose: 8 readings simulated (fan of rays,
//! specular misses, noise), turned into local updates by the sensor model
//! (eqs. 20–25) and fused (eq. 33 + Bayes, or all seven Table 1 maps).
//!
//! `cargo bench --bench sonar -- --measurement-time 3 --warm-up-time 1`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use irmodel::fusion::dempster::DempsterGrid;
use irmodel::fusion::fuzzy::{FuzzyGrid, FuzzyUnion};
use irmodel::fusion::{EvidenceGrid, Rule};
use irmodel::robot::khepera::sim::rng_for;
use irmodel::robot::sonar::{random_pose, ModelConfig, SensorModel, SonarConfig, SonarRing};
use irmodel::world::arena::Arena;

fn bench(c: &mut Criterion) {
    let arena = Arena::load("lab-15x20").unwrap();
    let spec = arena.grid_spec(0.1, 1);
    let config = SonarConfig::default();
    let ring = SonarRing::new(config).unwrap();
    let model = SensorModel::new(ModelConfig::default());
    let mut rng = rng_for(1, 100);
    let poses: Vec<_> = (0..512)
        .map(|_| random_pose(&arena, config.robot_radius_m + 0.05, &mut rng).unwrap())
        .collect();
    let mut noise = rng_for(1, 101);
    let mut update = Vec::new();
    let mut k = 0usize;

    let mut g = c.benchmark_group("sonar");
    g.throughput(Throughput::Elements(config.sensors as u64));
    g.bench_function("simulate", |b| {
        b.iter(|| {
            k = (k + 1) % poses.len();
            black_box(ring.read_all(&arena, &poses[k], &mut noise))
        })
    });
    g.bench_function("simulate+model", |b| {
        b.iter(|| {
            k = (k + 1) % poses.len();
            for r in ring.read_all(&arena, &poses[k], &mut noise) {
                model.local_update(&spec, &r, &mut update);
                black_box(update.len());
            }
        })
    });
    let mut bayes = EvidenceGrid::new(Rule::Bayes { prior: 0.5 }, spec.len(), None);
    g.bench_function("simulate+model+fuse/bayes", |b| {
        b.iter(|| {
            k = (k + 1) % poses.len();
            for r in ring.read_all(&arena, &poses[k], &mut noise) {
                model.local_update(&spec, &r, &mut update);
                for e in &update {
                    bayes.fuse(e.index, e.probability());
                }
            }
        })
    });
    let max_model = SensorModel::new(ModelConfig::default().with_k(1.0));
    let mut max_update = Vec::new();
    let mut fmax = FuzzyGrid::new(FuzzyUnion::Max, spec.len());
    let mut dombi = FuzzyGrid::new(FuzzyUnion::Dombi { lambda: 1.0 }, spec.len());
    let mut ds = DempsterGrid::new(spec.len());
    let mut rules: Vec<EvidenceGrid> = [Rule::Bayes { prior: 0.5 }, Rule::J2, Rule::J5, Rule::J6]
        .into_iter()
        .map(|r| EvidenceGrid::new(r, spec.len(), None))
        .collect();
    g.bench_function("simulate+model+fuse/all-seven", |b| {
        b.iter(|| {
            k = (k + 1) % poses.len();
            for r in ring.read_all(&arena, &poses[k], &mut noise) {
                model.local_update(&spec, &r, &mut update);
                max_model.local_update(&spec, &r, &mut max_update);
                for e in &max_update {
                    fmax.fuse(e.index, e.m_o, e.m_e);
                }
                for e in &update {
                    dombi.fuse(e.index, e.m_o, e.m_e);
                    ds.fuse(e.index, e.m_o, e.m_e);
                    let p = e.probability();
                    for g in rules.iter_mut() {
                        g.fuse(e.index, p);
                    }
                }
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
