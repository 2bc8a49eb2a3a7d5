//! A* on a 200×160 map of smooth random occupancies (the khepera-maze size
//! at 5 mm cells) in [0.05, 0.95], as in a fused map where no cell is
//! certain, between opposite corners, with 4 and 8 neighbours; Dijkstra for
//! comparison; then the same map made mostly free (most μ near 0.05).

use criterion::{criterion_group, criterion_main, Criterion};
use irmodel::planning::astar::{astar, dijkstra_with, Connectivity, PlanOptions};
use irmodel::world::geometry::Vec2;
use irmodel::world::grid::{Grid, GridSpec, ProbabilityGrid};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

/// Uniform noise box-blurred three times, stretched to [0.05, 0.95].
fn smooth_map(width: usize, height: usize, seed: u64) -> ProbabilityGrid {
    let spec = GridSpec {
        width,
        height,
        resolution: 0.005,
        origin: Vec2::new(0.0, 0.0),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut v: Vec<f64> = (0..spec.len()).map(|_| rng.random::<f64>()).collect();
    let r = 4isize;
    for _ in 0..3 {
        let mut out = vec![0.0; v.len()];
        for row in 0..height as isize {
            for col in 0..width as isize {
                let (mut sum, mut n) = (0.0, 0.0);
                for dr in -r..=r {
                    for dc in -r..=r {
                        let (c, rr) = (col + dc, row + dr);
                        if c >= 0 && rr >= 0 && c < width as isize && rr < height as isize {
                            sum += v[rr as usize * width + c as usize];
                            n += 1.0;
                        }
                    }
                }
                out[row as usize * width + col as usize] = sum / n;
            }
        }
        v = out;
    }
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    Grid {
        spec,
        data: v
            .into_iter()
            .map(|x| 0.05 + 0.9 * (x - lo) / (hi - lo))
            .collect(),
    }
}

fn bench(c: &mut Criterion) {
    let smooth = smooth_map(200, 160, 2002);
    // Mostly free: μ = 0.05 + 0.9·x⁴ keeps most cells near 0.05, as in a
    // mapped arena, so the heuristic d·μmin is close to the true cost.
    let mut sparse = smooth.clone();
    for m in &mut sparse.data {
        let x = (*m - 0.05) / 0.9;
        *m = 0.05 + 0.9 * x.powi(4);
    }
    let (start, goal) = ((0, 0), (199, 159));
    for (name, map) in [("smooth", &smooth), ("sparse", &sparse)] {
        for conn in [Connectivity::Four, Connectivity::Eight] {
            c.bench_function(&format!("astar_{name}_200x160_{conn}conn"), |b| {
                b.iter(|| astar(black_box(map), start, goal, conn).unwrap())
            });
            c.bench_function(&format!("dijkstra_{name}_200x160_{conn}conn"), |b| {
                b.iter(|| {
                    dijkstra_with(black_box(map), start, goal, &PlanOptions::connected(conn))
                        .unwrap()
                })
            });
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
