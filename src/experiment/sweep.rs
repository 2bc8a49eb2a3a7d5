//! One sweep engine for the Khepera experiments (Table 2, the frontier and
//! the regimes): every experiment is a config over the same axes.
//!
//! - A **regime** is one combination of `calibrate_every × iterations ×
//!   slip_scale`; a **unit** is one regime and one seed: one robot run.
//! - Every rule is fused online on the unit's readings (paired: only the
//!   rule differs), every map is scored and planned on once per base cost λ,
//!   and each (unit, λ, rule) gives one [`SweepRow`].
//! - Units run in parallel (rayon, one task per unit) and are collected by
//!   index, so the rows do not depend on the thread count. `--shard I/N` runs the units with
//!   `index mod N = I − 1`; [`merge_rows`] puts shards back in unit order,
//!   so merged shards equal the unsharded run row for row.

use super::{route_totals, Pair, ResultRow};
use crate::arena::{Arena, CellClass};
use crate::diagnostics::diagnose;
use crate::error::{Error, Result};
use crate::fusion::Rule;
use crate::grid::{Grid, GridSpec, ProbabilityGrid};
use crate::khepera::Pose;
use crate::mapping::{survey_online, InverseModel, MapConfig};
use crate::metrics::score_map;
use crate::planning::{astar_with, Connectivity, PlanOptions};
use crate::progress::Progress;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The axes of a sweep (besides the rules and seeds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axes {
    /// Re-calibration periods K (0 = never).
    pub calibrate_every: Vec<usize>,
    /// Sensing iterations per run.
    pub iterations: Vec<usize>,
    /// Odometry slip relative to the published figure.
    pub slip_scale: Vec<f64>,
    /// Base costs λ of the route cost Σ (λ + μ) (0 = eq. 27).
    pub base_cost: Vec<f64>,
}

impl Axes {
    /// One regime taken from a map config, planned with λ = `base_cost`.
    pub fn single(map: &MapConfig, base_cost: f64) -> Axes {
        Axes {
            calibrate_every: vec![map.calibrate_every],
            iterations: vec![map.iterations],
            slip_scale: vec![map.explore.slip_scale],
            base_cost: vec![base_cost],
        }
    }

    /// Checks every axis; errors name the field.
    pub fn validate(&self) -> Result<()> {
        for (name, empty) in [
            ("calibrate_every", self.calibrate_every.is_empty()),
            ("iterations", self.iterations.is_empty()),
            ("slip_scale", self.slip_scale.is_empty()),
            ("base_cost", self.base_cost.is_empty()),
        ] {
            if empty {
                return Err(Error::field(name, "must list at least one value"));
            }
        }
        if let Some(i) = self.iterations.iter().find(|&&i| i == 0) {
            return Err(Error::field("iterations", format!("must be >= 1, got {i}")));
        }
        if let Some(s) = self
            .slip_scale
            .iter()
            .find(|s| !(s.is_finite() && **s >= 0.0))
        {
            return Err(Error::field("slip_scale", format!("must be >= 0, got {s}")));
        }
        if let Some(l) = self
            .base_cost
            .iter()
            .find(|l| !(l.is_finite() && **l >= 0.0))
        {
            return Err(Error::field("base_cost", format!("must be >= 0, got {l}")));
        }
        Ok(())
    }
}

/// One combination of the run axes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Regime {
    pub calibrate_every: usize,
    pub iterations: usize,
    pub slip_scale: f64,
}

/// One robot run of the sweep: a regime and a seed, numbered in sweep order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub index: usize,
    pub regime: Regime,
    pub seed: u64,
}

/// The units of `axes` × `seeds`, regime-major (calibration, then
/// iterations, then slip), then seed.
pub fn units(axes: &Axes, seeds: &[u64]) -> Vec<Unit> {
    let mut out = Vec::new();
    for &calibrate_every in &axes.calibrate_every {
        for &iterations in &axes.iterations {
            for &slip_scale in &axes.slip_scale {
                for &seed in seeds {
                    let regime = Regime {
                        calibrate_every,
                        iterations,
                        slip_scale,
                    };
                    out.push(Unit {
                        index: out.len(),
                        regime,
                        seed,
                    });
                }
            }
        }
    }
    out
}

/// Shard `index` of `count` (1-based), as in `--shard I/N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = Error;
    fn from_str(s: &str) -> Result<Shard> {
        let bad = || Error::field("shard", format!("expected I/N with 1 <= I <= N, got `{s}`"));
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The folder name of the shard's output: `shard-I-of-N`.
    pub fn folder(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }

    /// Whether unit number `unit` belongs to this shard.
    pub fn owns(&self, unit: usize) -> bool {
        unit % self.count == self.index - 1
    }
}

/// One rule's map of one unit, planned with one λ: a [`ResultRow`] and where
/// in the sweep it comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    pub unit: usize,
    pub calibrate_every: usize,
    pub iterations: usize,
    pub slip_scale: f64,
    pub base_cost: f64,
    pub method: String,
    pub seed: u64,
    pub sum_len_m: f64,
    pub sum_alpha_d: f64,
    pub fitness: f64,
    pub augmented_occupancy: f64,
    pub coverage: f64,
    pub updates_median: f64,
    pub conflict_share: f64,
    pub fitness_observed: f64,
    pub cross_entropy: f64,
    pub routes_through_obstacles: usize,
    pub route_unobserved_share: f64,
}

impl SweepRow {
    /// The row of `table1.csv`/`table2.csv` layout.
    pub fn result_row(&self) -> ResultRow {
        ResultRow {
            method: self.method.clone(),
            seed: self.seed,
            sum_len_m: Some(self.sum_len_m),
            sum_alpha_d: Some(self.sum_alpha_d),
            fitness: self.fitness,
            augmented_occupancy: self.augmented_occupancy,
            coverage: self.coverage,
            updates_median: self.updates_median,
            conflict_share: self.conflict_share,
            fitness_observed: self.fitness_observed,
            cross_entropy: self.cross_entropy,
            routes_through_obstacles: Some(self.routes_through_obstacles),
            route_unobserved_share: Some(self.route_unobserved_share),
        }
    }

    pub fn regime(&self) -> Regime {
        Regime {
            calibrate_every: self.calibrate_every,
            iterations: self.iterations,
            slip_scale: self.slip_scale,
        }
    }
}

/// A map kept for the command to save or draw.
#[derive(Clone, Debug)]
pub struct KeptMap {
    pub unit: usize,
    pub seed: u64,
    pub method: String,
    pub map: ProbabilityGrid,
    /// The routes planned with the first λ.
    pub routes: Vec<Vec<(usize, usize)>>,
    /// The robot's true path (empty unless kept).
    pub path: Vec<Pose>,
}

/// What the sweep shares between units.
pub struct Setup<'a, M> {
    pub arena: &'a Arena,
    pub model: &'a M,
    /// The map settings every unit starts from (its regime and seed replace
    /// `calibrate_every`, `iterations`, `explore.slip_scale` and `seed`).
    pub map: &'a MapConfig,
    pub rules: &'a [Rule],
    pub axes: &'a Axes,
    pub pairs: &'a [Pair],
    pub connectivity: Connectivity,
    /// The floor under μ when A* reads a map (the same for every rule).
    pub mu_floor: f64,
    /// Keep every map (for `maps/<method>-seed<k>.csv`), or only unit 0's
    /// (for the map plots), or none.
    pub keep: Keep,
}

/// Which maps a sweep keeps for its command.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keep {
    None,
    FirstUnit,
    All,
}

/// The sweep's output: rows in unit order, and the kept maps.
#[derive(Clone, Debug, Default)]
pub struct SweepOutput {
    pub rows: Vec<SweepRow>,
    pub maps: Vec<KeptMap>,
}

/// Runs the units of `units` that `shard` owns (all if `None`), on
/// `threads` threads (`None`: all cores). Rows come back in unit order,
/// whatever the thread count.
pub fn run<M: InverseModel + Sync>(
    setup: &Setup<M>,
    units: &[Unit],
    shard: Option<Shard>,
    threads: Option<usize>,
    progress: &(dyn Progress + Sync),
) -> Result<SweepOutput> {
    setup.axes.validate()?;
    let mine: Vec<Unit> = units
        .iter()
        .filter(|u| shard.is_none_or(|s| s.owns(u.index)))
        .copied()
        .collect();
    let total: usize = mine.iter().map(|u| u.regime.iterations).sum();
    progress.start(total as u64, "sweep");
    let spec = setup
        .arena
        .grid_spec(setup.map.resolution, setup.map.margin_cells);
    let ideal = setup.arena.ideal_map(spec);
    let dist = crate::metrics::perimeter_distances(&ideal);
    let work = || -> Vec<Result<SweepOutput>> {
        use rayon::prelude::*;
        mine.par_iter()
            .map(|u| run_unit(setup, u, spec, &ideal, &dist, progress))
            .collect()
    };
    // `collect` keeps the units' order, whatever thread ran which unit.
    let parts: Vec<SweepOutput> = match threads {
        None => work(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n.max(1))
            .build()
            .map_err(|e| Error::invalid(format!("cannot start {n} worker threads: {e}")))?
            .install(work),
    }
    .into_iter()
    .collect::<Result<_>>()?;
    progress.finish();
    let mut out = SweepOutput::default();
    for p in parts {
        out.rows.extend(p.rows);
        out.maps.extend(p.maps);
    }
    Ok(out)
}

/// An experiment as a sweep: what every unit shares, and the axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub arena: String,
    pub map: MapConfig,
    pub rules: Vec<Rule>,
    pub axes: Axes,
    pub pairs: super::PairsConfig,
    pub connectivity: Connectivity,
    pub mu_floor: f64,
}

impl Plan {
    /// Rows per unit: one per rule and λ.
    pub fn rows_per_unit(&self) -> usize {
        self.rules.len() * self.axes.base_cost.len()
    }
}

/// Loads the arena and the pairs of `plan` and runs its units for `seeds`
/// (those of `shard`, all if `None`). Returns the output and the pairs.
pub fn execute<M: InverseModel + Sync>(
    plan: &Plan,
    model: &M,
    seeds: &[u64],
    shard: Option<Shard>,
    threads: Option<usize>,
    keep: Keep,
    progress: &(dyn Progress + Sync),
) -> Result<(SweepOutput, Vec<Pair>)> {
    if seeds.is_empty() {
        return Err(Error::field("seeds", "must be at least 1"));
    }
    super::check_unique("rules", &plan.rules, Rule::name)?;
    let arena = Arena::load(&plan.arena)?;
    let spec = plan.map.grid_spec(&arena)?;
    let pairs = plan
        .pairs
        .pairs(&arena, spec, crate::rng::stream::TABLE2_PAIRS)?;
    let setup = Setup {
        arena: &arena,
        model,
        map: &plan.map,
        rules: &plan.rules,
        axes: &plan.axes,
        pairs: &pairs,
        connectivity: plan.connectivity,
        mu_floor: plan.mu_floor,
        keep,
    };
    let all = units(&plan.axes, seeds);
    let out = run(&setup, &all, shard, threads, progress)?;
    Ok((out, pairs))
}

/// One robot run fused by every rule; one row per λ and rule.
fn run_unit<M: InverseModel>(
    setup: &Setup<M>,
    unit: &Unit,
    spec: GridSpec,
    ideal: &Grid<CellClass>,
    dist: &Grid<f64>,
    progress: &(dyn Progress + Sync),
) -> Result<SweepOutput> {
    let mut cfg = setup.map.clone();
    cfg.seed = unit.seed;
    cfg.calibrate_every = unit.regime.calibrate_every;
    cfg.iterations = unit.regime.iterations;
    cfg.explore.slip_scale = unit.regime.slip_scale;
    let keep_this = match setup.keep {
        Keep::None => false,
        Keep::FirstUnit => unit.index == 0,
        Keep::All => true,
    };
    let run = survey_online(
        setup.arena,
        setup.model,
        &cfg,
        setup.rules,
        keep_this && unit.index == 0,
        |_| progress.advance(1),
    )?;
    let mut out = SweepOutput::default();
    for (k, rule) in setup.rules.iter().enumerate() {
        let map = Grid {
            spec,
            data: run.fusion.probabilities(k),
        };
        let scores = score_map(&map, ideal)?;
        for (li, &base_cost) in setup.axes.base_cost.iter().enumerate() {
            let opts = PlanOptions {
                conn: setup.connectivity,
                base_cost,
                mu_floor: setup.mu_floor,
                ..PlanOptions::default()
            };
            let routes = plan_routes_with(&map, setup.pairs, &opts)?;
            let totals = route_totals(&routes, dist);
            let d = diagnose(&map, ideal, run.fusion.counters(), &routes)?;
            out.rows.push(SweepRow {
                unit: unit.index,
                calibrate_every: unit.regime.calibrate_every,
                iterations: unit.regime.iterations,
                slip_scale: unit.regime.slip_scale,
                base_cost,
                method: rule.name(),
                seed: unit.seed,
                sum_len_m: totals.sum_len_m,
                sum_alpha_d: totals.sum_alpha_d,
                fitness: scores.fitness,
                augmented_occupancy: scores.augmented_occupancy,
                coverage: d.coverage,
                updates_median: d.updates_median,
                conflict_share: d.conflict_share,
                fitness_observed: d.fitness_observed,
                cross_entropy: d.cross_entropy,
                routes_through_obstacles: d.routes_through_obstacles,
                route_unobserved_share: d.route_unobserved_share,
            });
            if keep_this && li == 0 {
                out.maps.push(KeptMap {
                    unit: unit.index,
                    seed: unit.seed,
                    method: rule.name(),
                    map: map.clone(),
                    routes,
                    path: run.true_path.clone(),
                });
            }
        }
    }
    Ok(out)
}

/// The A* routes of `pairs` on `map` under `opts`.
pub fn plan_routes_with(
    map: &ProbabilityGrid,
    pairs: &[Pair],
    opts: &PlanOptions,
) -> Result<Vec<Vec<(usize, usize)>>> {
    let cell = |p: [f64; 2]| {
        map.spec
            .cell_of(crate::geometry::Vec2::new(p[0], p[1]))
            .ok_or_else(|| Error::invalid(format!("point ({}, {}) is off the map", p[0], p[1])))
    };
    pairs
        .iter()
        .map(|pair| Ok(astar_with(map, cell(pair.start)?, cell(pair.goal)?, opts)?.cells))
        .collect()
}

/// Sweep rows as CSV bytes (a shard file).
pub fn rows_csv(path: &Path, rows: &[SweepRow]) -> Result<Vec<u8>> {
    super::report::rows_csv(path, rows)
}

/// Reads a shard file back.
pub fn read_rows_csv(path: &Path) -> Result<Vec<SweepRow>> {
    super::report::read_rows(path)
}

/// Puts the rows of all shards of a sweep of `n_units` units back in unit
/// order (stable within a unit), checking that every unit is there exactly
/// once, with its `rows_per_unit` rows (rules × λ).
pub fn merge_rows(
    shards: Vec<Vec<SweepRow>>,
    n_units: usize,
    rows_per_unit: usize,
) -> Result<Vec<SweepRow>> {
    let mut rows: Vec<SweepRow> = shards.into_iter().flatten().collect();
    rows.sort_by_key(|r| r.unit);
    let mut count = vec![0usize; n_units];
    for r in &rows {
        match count.get_mut(r.unit) {
            Some(c) => *c += 1,
            None => {
                return Err(Error::invalid(format!(
                    "a shard has rows of unit {} but the sweep has {n_units} units",
                    r.unit
                )))
            }
        }
    }
    if let Some(u) = count.iter().position(|&c| c != rows_per_unit) {
        return Err(Error::invalid(format!(
            "unit {u} has {} rows in the shards, expected {rows_per_unit}: run every shard I/N once before merging",
            count[u]
        )));
    }
    Ok(rows)
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Vec2;
    use crate::khepera::IrReading;
    use crate::progress::Silent;

    /// A cheap deterministic inverse model: "occupied" ahead when the front
    /// sensors see something, free elsewhere, with values down to 0 and 1.
    struct Toy;
    impl InverseModel for Toy {
        fn radius_m(&self) -> f64 {
            0.04
        }
        fn predict(&self, ir: &IrReading, cells: &[Vec2]) -> Vec<f64> {
            let front = f64::from(ir[2].max(ir[3])) / 1023.0;
            cells
                .iter()
                .map(|c| {
                    if c.x > 0.02 {
                        front
                    } else {
                        (c.norm() * 10.0).min(1.0) * 0.3
                    }
                })
                .collect()
        }
    }

    fn setup_run(shard: Option<Shard>, threads: Option<usize>) -> SweepOutput {
        let arena = Arena::load("khepera-maze").unwrap();
        let map = MapConfig {
            iterations: 60,
            resolution: 0.01,
            ..MapConfig::default()
        };
        let rules = [
            Rule::Bayes { prior: 0.5 },
            Rule::J2,
            Rule::Pow(0.3),
            Rule::TBayes(0.5),
        ];
        let axes = Axes {
            calibrate_every: vec![20, 0],
            iterations: vec![40, 60],
            slip_scale: vec![1.0],
            base_cost: vec![0.0, 0.05],
        };
        let spec = arena.grid_spec(map.resolution, map.margin_cells);
        let pairs = crate::experiment::generate_pairs(
            &arena,
            spec,
            &crate::experiment::PairRules {
                count: 3,
                clearance_m: 0.035,
                min_separation: 0.4,
                min_detour: 1.0,
            },
            &mut crate::rng::rng_for(1, 99),
        )
        .unwrap();
        let setup = Setup {
            arena: &arena,
            model: &Toy,
            map: &map,
            rules: &rules,
            axes: &axes,
            pairs: &pairs,
            connectivity: Connectivity::Eight,
            mu_floor: 0.0,
            keep: Keep::None,
        };
        let us = units(&axes, &[1, 2, 3]);
        assert_eq!(us.len(), 12);
        run(&setup, &us, shard, threads, &Silent).unwrap()
    }

    #[test]
    fn one_thread_equals_many_and_shards_merge_to_the_whole() {
        let whole = setup_run(None, Some(1));
        assert_eq!(whole.rows.len(), 12 * 4 * 2);
        let many = setup_run(None, Some(3));
        assert_eq!(whole.rows, many.rows);
        let dir = tempfile::tempdir().unwrap();
        let mut shards = Vec::new();
        for i in 1..=3 {
            let part = setup_run(Some(Shard { index: i, count: 3 }), Some(2));
            assert!(part.rows.iter().all(|r| r.unit % 3 == i - 1));
            let p = dir.path().join(format!("shard-{i}.csv"));
            crate::io::write_atomic(&p, &rows_csv(&p, &part.rows).unwrap()).unwrap();
            shards.push(read_rows_csv(&p).unwrap());
        }
        let merged = merge_rows(shards, 12, 8).unwrap();
        let p = dir.path().join("x.csv");
        assert_eq!(
            rows_csv(&p, &merged).unwrap(),
            rows_csv(&p, &whole.rows).unwrap()
        );
        assert!(merge_rows(vec![whole.rows[..8].to_vec()], 12, 8).is_err());
        // the rules differ on the same readings
        let fit = |m: &str| whole.rows.iter().find(|r| r.method == m).unwrap().fitness;
        assert_ne!(fit("bayes"), fit("j2"));
    }

    #[test]
    fn shards_parse() {
        assert_eq!(
            "2/5".parse::<Shard>().unwrap(),
            Shard { index: 2, count: 5 }
        );
        for bad in ["0/3", "4/3", "x", "1/0", "1/"] {
            let e = bad.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains("shard"), "{e}");
        }
        let s = Shard { index: 2, count: 3 };
        assert!(s.owns(1) && s.owns(4) && !s.owns(0));
    }
}
