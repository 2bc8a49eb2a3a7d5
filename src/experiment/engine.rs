//! One sweep engine for the Khepera experiments (Table 2, the frontier, the
//! regimes, persistence and navigation): every experiment is a [`Plan`]
//! over the same axes.
//!
//! - A **regime** is one combination of `calibrate_every × iterations ×
//!   slip_scale × pose × explore`; a **unit** is one regime and one seed:
//!   one robot run.
//! - Every rule is fused online on the unit's readings under every prior
//!   (paired: only the rule and the prior differ). Every map is scored,
//!   and planned on by every planner (the paper's once per base cost λ);
//!   each (unit, prior, rule, planner) gives one [`UnitRow`], with its
//!   routes judged in the true arena and driven ([`crate::evaluation::routes`],
//!   [`crate::evaluation::drive`]).
//! - Units run in parallel (rayon, one task per unit) and are collected by
//!   index, so the rows do not depend on the thread count. A shard runs the
//!   units with `index mod N = I − 1` ([`super::shard`]); merged shards
//!   equal the unsharded run row for row.

use super::pairs::PairsConfig;
use super::row::{CoverageCurve, Metric, Metrics, Regime, ResultRow, UnitRow};
use super::shard::Shard;
use crate::evaluation::diagnostics::{diagnose, CoverageTrack};
use crate::evaluation::drive::{drive_route, DriveConfig, DriveEnd};
use crate::evaluation::metrics::{perimeter_distances, route_totals, score_map};
use crate::evaluation::routes::{judge_routes, oracle_lengths, PairPoints, ROBOT_RADIUS_M};
use crate::evaluation::stats::mean;
use crate::fusion::{CellCounters, OnlineFusion, Prior, PriorChoice, Rule};
use crate::mapping::config::{ExplorePolicy, MapConfig, PoseSource};
use crate::mapping::forward::{forward_map, Reading};
use crate::mapping::method::{self, Method};
use crate::mapping::survey::{survey_online, Record};
use crate::mapping::InverseModel;
use crate::planning::astar::{Connectivity, PlanOptions};
use crate::planning::costmap::CostmapConfig;
use crate::planning::routes::{plan_routes, Pair, Planner, PlannerKind, Route};
use crate::robot::khepera::ir::IrSensors;
use crate::robot::khepera::Pose;
use crate::support::error::{Error, Result};
use crate::support::limits::{self, Quantity, Size};
use crate::support::progress::Progress;
use crate::world::arena::Arena;
use crate::world::geometry::Vec2;
use crate::world::grid::{Grid, GridSpec, ProbabilityGrid};
use crate::world::ideal::CellClass;
use serde::{Deserialize, Serialize};

/// The axes of a sweep (besides the rules, priors, planners and seeds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Axes {
    /// Re-calibration periods K (0 = never).
    pub calibrate_every: Vec<usize>,
    /// Sensing iterations per run.
    pub iterations: Vec<usize>,
    /// Odometry slip relative to the published figure.
    pub slip_scale: Vec<f64>,
    /// The poses local maps are placed with (`odometry`, `truth`).
    pub pose: Vec<PoseSource>,
    /// The exploration policies (`braitenberg`, `frontier`).
    pub explore: Vec<ExplorePolicy>,
    /// Base costs λ of the paper planner's route cost Σ (λ + μ) (0 = eq. 27).
    pub base_cost: Vec<f64>,
}

impl Axes {
    /// One regime taken from a map config, planned with every λ of `base_cost`.
    pub fn single(map: &MapConfig, base_cost: Vec<f64>) -> Axes {
        Axes {
            calibrate_every: vec![map.calibrate_every],
            iterations: vec![map.iterations],
            slip_scale: vec![map.robot.slip_scale],
            pose: vec![map.pose],
            explore: vec![map.explore],
            base_cost,
        }
    }

    /// Checks every axis; errors name the field.
    fn validate(&self) -> Result<()> {
        for (name, empty) in [
            ("calibrate_every", self.calibrate_every.is_empty()),
            ("iterations", self.iterations.is_empty()),
            ("slip_scale", self.slip_scale.is_empty()),
            ("pose", self.pose.is_empty()),
            ("explore", self.explore.is_empty()),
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

/// One robot run of the sweep: a regime and a seed, numbered in sweep order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub index: usize,
    pub regime: Regime,
    pub seed: u64,
}

/// The units of `axes` × `seeds`, regime-major (calibration, then
/// iterations, slip, pose and exploration), then seed. With
/// `checkpoints`, the iterations are checkpoints of one run per unit: its
/// iterations are their largest.
pub fn units(axes: &Axes, seeds: &[u64], checkpoints: bool) -> Vec<Unit> {
    let runs: Vec<usize> = if checkpoints {
        axes.iterations.iter().max().copied().into_iter().collect()
    } else {
        axes.iterations.clone()
    };
    let mut out = Vec::new();
    for &calibrate_every in &axes.calibrate_every {
        for &iterations in &runs {
            for &slip_scale in &axes.slip_scale {
                for &pose in &axes.pose {
                    for &explore in &axes.explore {
                        for &seed in seeds {
                            let regime = Regime {
                                calibrate_every,
                                iterations,
                                slip_scale,
                                pose,
                                explore,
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
        }
    }
    out
}

/// Which maps a sweep keeps, for its outputs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keep {
    None,
    /// Every map with its routes, and the first unit's path (for its plots).
    All,
}

/// A map kept for the outputs to save or draw.
#[derive(Clone, Debug)]
pub struct KeptMap {
    pub unit: usize,
    pub regime: Regime,
    pub seed: u64,
    pub method: String,
    /// The prior's label (`paper`, `model`, or the number).
    pub prior: String,
    pub map: ProbabilityGrid,
    /// Readings per cell (the same for every inverse rule and prior of a
    /// unit; a forward map's own, [`crate::mapping::forward::ForwardMap::reach`]).
    pub observed: Grid<u32>,
    /// Per planner (its row label): the waypoints of every pair's route
    /// (empty where none was found), the pair's index first.
    pub routes: Vec<(String, Vec<PairPoints>)>,
    /// The route cells of the first planner, for the plots.
    pub route_cells: Vec<Vec<(usize, usize)>>,
    /// The robot's true path (unit 0 only; empty otherwise).
    pub path: Vec<Pose>,
}

/// The sweep's output: rows in unit order, the kept maps, the units'
/// coverage curves (when sampled), and the base rate of the model that
/// ran (the `model` prior's π).
#[derive(Clone, Debug, Default)]
pub struct SweepOutput {
    pub rows: Vec<UnitRow>,
    pub maps: Vec<KeptMap>,
    pub coverage: Vec<CoverageCurve>,
    pub base_rate: Option<f64>,
}

/// What an experiment sweeps, as its config states it (unchecked).
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Built-in arena name or arena file.
    pub arena: String,
    /// The map settings every unit starts from (its regime and seed replace
    /// `calibrate_every`, `iterations`, `drive.slip_scale`, `pose`,
    /// `explore` and `seed`).
    pub map: MapConfig,
    /// The methods compared: inverse rules, and `forward`.
    pub rules: Vec<Method>,
    /// The priors every rule fuses under (`paper`, `model`, a number).
    pub priors: Vec<PriorChoice>,
    /// The planners every map is planned on.
    pub planners: Vec<PlannerKind>,
    /// The costmap planner's settings.
    pub costmap: CostmapConfig,
    /// How a route is driven.
    pub drive: DriveConfig,
    pub axes: Axes,
    pub pairs: PairsConfig,
    pub connectivity: Connectivity,
    /// The floor under μ when A* reads a map (the same for every rule).
    pub mu_floor: f64,
    pub keep: Keep,
    /// Plan, judge and drive the routes (off: the route metrics stay empty).
    pub routes: bool,
    /// The iterations axis lists checkpoints of one run per unit (rows at
    /// each) instead of runs of their own.
    pub checkpoints: bool,
    /// Sample every unit's coverage every this many iterations (0: never).
    pub coverage_every: usize,
}

/// A checked sweep, ready to run: its arena loaded once, its grid, the
/// true map's classes and distances, its start/goal pairs and their oracle
/// routes. Built only by [`Plan::new`], which checks every setting, so a
/// `Plan` is valid.
#[derive(Clone, Debug)]
pub struct Plan {
    settings: Settings,
    arena: Arena,
    spec: GridSpec,
    ideal: Grid<CellClass>,
    dist: Grid<f64>,
    pairs: Vec<Pair>,
    oracle: Vec<Option<f64>>,
    sensors: IrSensors,
}

/// The stream the Khepera experiments draw their start/goal pairs from.
const PAIRS_STREAM: u64 = crate::support::rng::stream::TABLE2_PAIRS;

impl Plan {
    /// Checks `settings` (errors name the field), loads the arena and the
    /// IR profile, checks the grid's size, draws (or reads) the pairs and
    /// plans their oracle routes.
    pub fn new(settings: Settings) -> Result<Plan> {
        super::check_unique("rules", &settings.rules, Method::name)?;
        super::check_unique("priors", &settings.priors, PriorChoice::label)?;
        if settings.routes {
            super::check_unique("planners", &settings.planners, |p| p.name().to_string())?;
        }
        super::check_own_priors(&method::rules(&settings.rules), &settings.priors)?;
        settings.axes.validate()?;
        super::check_mu_floor(settings.mu_floor)?;
        settings
            .costmap
            .validate()
            .map_err(|e| e.within("costmap"))?;
        settings.drive.validate().map_err(|e| e.within("drive"))?;
        settings.pairs.validate()?;
        let arena = Arena::load(&settings.arena)?;
        let spec = settings.map.grid_spec(&arena)?;
        let ideal = arena.ideal_map(spec);
        crate::evaluation::metrics::check_scorable(&ideal)?;
        let dist = perimeter_distances(&ideal);
        let pairs = settings.pairs.pairs(&arena, spec, PAIRS_STREAM)?;
        let oracle = if settings.routes {
            oracle_lengths(&ideal, &arena, &pairs, ROBOT_RADIUS_M)
        } else {
            Vec::new()
        };
        let sensors = IrSensors::new(settings.map.profile()?);
        if settings.rules.contains(&Method::Forward) {
            crate::mapping::forward::check_setup(&sensors, &settings.map.forward)
                .map_err(|e| Error::field("rules", format!("`forward`: {e}")))?;
        }
        Ok(Plan {
            settings,
            arena,
            spec,
            ideal,
            dist,
            pairs,
            oracle,
            sensors,
        })
    }

    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    pub fn arena(&self) -> &Arena {
        &self.arena
    }

    pub fn spec(&self) -> GridSpec {
        self.spec
    }

    pub fn ideal(&self) -> &Grid<CellClass> {
        &self.ideal
    }

    pub fn pairs(&self) -> &[Pair] {
        &self.pairs
    }

    /// Every planner a map is planned on, with its row label and base cost
    /// λ: the paper's once per λ, the costmap once (λ = 0).
    pub fn planners(&self) -> Vec<(Planner, PlannerKind, f64)> {
        let s = &self.settings;
        let mut out = Vec::new();
        for &kind in &s.planners {
            match kind {
                PlannerKind::Paper => {
                    for &base_cost in &s.axes.base_cost {
                        let opts = PlanOptions {
                            conn: s.connectivity,
                            base_cost,
                            mu_floor: s.mu_floor,
                            ..PlanOptions::default()
                        };
                        out.push((Planner::Paper(opts), kind, base_cost));
                    }
                }
                PlannerKind::Costmap => out.push((Planner::Costmap(s.costmap), kind, 0.0)),
            }
        }
        out
    }

    /// Rows per unit: one per prior, rule and planner (at every checkpoint).
    pub fn rows_per_unit(&self) -> usize {
        let s = &self.settings;
        let checkpoints = if s.checkpoints {
            s.axes.iterations.len()
        } else {
            1
        };
        let planners = if s.routes { self.planners().len() } else { 1 };
        s.priors.len() * s.rules.len() * planners * checkpoints
    }

    /// Every (method, prior) a unit maps with, prior-major, with the
    /// prior's label: the priors resolved against the model's base rate.
    pub fn schemes(&self, base_rate: Option<f64>) -> Result<Vec<(Method, Prior, String)>> {
        let mut out = Vec::new();
        for choice in &self.settings.priors {
            let prior = choice
                .resolve(base_rate)
                .map_err(|e| Error::field("priors", format!("`{}`: {e}", choice.label())))?;
            for &rule in &self.settings.rules {
                out.push((rule, prior, choice.label()));
            }
        }
        Ok(out)
    }

    /// The units of this plan for `seeds`.
    pub fn units(&self, seeds: &[u64]) -> Vec<Unit> {
        units(&self.settings.axes, seeds, self.settings.checkpoints)
    }

    /// Checks the work of `seeds` before any model is loaded: every
    /// iteration of every unit updates at least one cell, within the
    /// update limit ([`crate::support::limits`]). `what` names the seeds
    /// (the flag that set them).
    pub fn check_work(&self, seeds: &[u64], what: &str) -> Result<()> {
        let axes = &self.settings.axes;
        let regimes = axes.calibrate_every.len()
            * axes.slip_scale.len()
            * axes.pose.len()
            * axes.explore.len();
        let per_seed = if self.settings.checkpoints {
            axes.iterations.iter().max().map(|&i| i as u64)
        } else {
            axes.iterations
                .iter()
                .try_fold(0u64, |acc, &i| acc.checked_add(i as u64))
        };
        let runs = if self.settings.checkpoints {
            1
        } else {
            axes.iterations.len()
        };
        let total = per_seed
            .and_then(|n| n.checked_mul(regimes as u64))
            .and_then(|n| n.checked_mul(seeds.len() as u64));
        let label = format!(
            "{what} {} × {} regime(s): {} robot runs' iterations",
            seeds.len(),
            regimes * runs,
            total.map_or("too many".to_string(), |n| n.to_string())
        );
        limits::current()
            .check(
                Quantity::Updates,
                &label,
                total.map_or(Size(None), Size::from),
            )
            .map(|_| ())
    }

    /// Checks the bytes `units` units hold at once, before any model is
    /// loaded: for each unit running concurrently (`threads`, or all
    /// cores, but not more than there are units), the layers of every
    /// (method, prior) it maps with, and the forward map's start
    /// ([`super::check_layers`]).
    pub fn check_memory(&self, units: usize, threads: Option<usize>) -> Result<()> {
        let forward = usize::from(self.settings.rules.contains(&Method::Forward));
        let schemes = self.settings.priors.len() * self.settings.rules.len() + forward;
        let concurrent = threads
            .unwrap_or_else(rayon::current_num_threads)
            .min(units)
            .max(1);
        super::check_layers(self.spec, schemes, concurrent)
    }
}

/// Runs the units of `units` that `shard` owns (all if `None`), on
/// `threads` threads (`None`: all cores). Rows come back in unit order,
/// whatever the thread count.
pub fn run<M: InverseModel + Sync>(
    plan: &Plan,
    model: &M,
    units: &[Unit],
    shard: Option<Shard>,
    threads: Option<usize>,
    progress: &(dyn Progress + Sync),
) -> Result<SweepOutput> {
    let mine: Vec<Unit> = units
        .iter()
        .filter(|u| shard.is_none_or(|s| s.owns(u.index)))
        .copied()
        .collect();
    let schemes = plan.schemes(model.base_rate())?;
    plan.check_memory(mine.len(), threads)?;
    let total: usize = mine.iter().map(|u| u.regime.iterations).sum();
    progress.start(total as u64, "sweep");
    let work = || -> Vec<Result<SweepOutput>> {
        use rayon::prelude::*;
        mine.par_iter()
            .map(|u| run_unit(plan, &schemes, model.base_rate(), model, u, progress))
            .collect()
    };
    // `collect` keeps the units' order, whatever thread ran which unit.
    let parts: Vec<SweepOutput> = super::on_threads(threads, work)?
        .into_iter()
        .collect::<Result<_>>()?;
    progress.finish();
    let mut out = SweepOutput {
        base_rate: model.base_rate(),
        ..SweepOutput::default()
    };
    for p in parts {
        out.rows.extend(p.rows);
        out.maps.extend(p.maps);
        out.coverage.extend(p.coverage);
    }
    Ok(out)
}

/// Where a unit's maps come from: its online fusion's layers (every
/// inverse method under every prior, and the forward map's start).
struct Layout {
    fused: Vec<(Rule, Prior)>,
    /// Per scheme, the layer of an inverse method (`None`: the forward map).
    layer: Vec<Option<usize>>,
    /// The layer the forward map starts from, if a scheme is the forward
    /// map: Bayes under the model's base rate (the corrected inverse map),
    /// or under 1/2 without one.
    start: Option<usize>,
}

impl Layout {
    fn new(schemes: &[(Method, Prior, String)], base_rate: Option<f64>) -> Layout {
        let mut fused = Vec::new();
        let layer = schemes
            .iter()
            .map(|(m, p, _)| {
                m.rule().map(|r| {
                    fused.push((r, *p));
                    fused.len() - 1
                })
            })
            .collect();
        let forward = schemes.iter().any(|(m, _, _)| *m == Method::Forward);
        let start = forward.then(|| {
            let first = crate::mapping::forward::start_scheme(base_rate);
            fused.iter().position(|f| *f == first).unwrap_or_else(|| {
                fused.push(first);
                fused.len() - 1
            })
        });
        Layout {
            fused,
            layer,
            start,
        }
    }
}

/// One robot run mapped by every method under every prior; at every
/// checkpoint (the unit's iterations, or each of the checkpoints) one row
/// per prior, method and planner.
fn run_unit<M: InverseModel>(
    plan: &Plan,
    schemes: &[(Method, Prior, String)],
    base_rate: Option<f64>,
    model: &M,
    unit: &Unit,
    progress: &(dyn Progress + Sync),
) -> Result<SweepOutput> {
    let s = &plan.settings;
    let mut cfg = s.map.clone();
    cfg.seed = unit.seed;
    cfg.calibrate_every = unit.regime.calibrate_every;
    cfg.iterations = unit.regime.iterations;
    cfg.robot.slip_scale = unit.regime.slip_scale;
    cfg.pose = unit.regime.pose;
    cfg.explore = unit.regime.explore;
    let keep = s.keep == Keep::All;
    let checkpoints: Vec<usize> = if s.checkpoints {
        s.axes.iterations.clone()
    } else {
        vec![unit.regime.iterations]
    };
    let layout = Layout::new(schemes, base_rate);
    let mut out = SweepOutput::default();
    let mut failed: Option<Error> = None;
    let at = |it: usize, fusion: &OnlineFusion, readings: &[Reading], out: &mut SweepOutput| {
        let regime = Regime {
            iterations: it,
            ..unit.regime
        };
        let fused = Fused {
            layout: &layout,
            fusion,
            readings,
        };
        checkpoint_rows(plan, schemes, unit, regime, &fused, keep, out)
    };
    let track = (s.coverage_every > 0).then(|| CoverageTrack::new(&plan.ideal));
    let mut coverage = Vec::new();
    let run = survey_online(
        &plan.arena,
        model,
        &cfg,
        &layout.fused,
        Record {
            path: keep && unit.index == 0,
            readings: layout.start.is_some(),
        },
        |it, fusion, readings| {
            progress.advance(1);
            if let Some(t) = track.as_ref().filter(|_| it % s.coverage_every == 0) {
                coverage.push((it, t.share(fusion.counters())));
            }
            if failed.is_none() && checkpoints.contains(&it) {
                if let Err(e) = at(it, fusion, readings, &mut out) {
                    failed = Some(e);
                }
            }
        },
    )?;
    if let Some(e) = failed {
        return Err(e);
    }
    // A run that frontier exploration ended early holds its map from then on.
    for &it in checkpoints.iter().filter(|&&it| it > run.iterations) {
        at(it, &run.fusion, &run.readings, &mut out)?;
    }
    for m in &mut out.maps {
        m.path = run.true_path.clone();
    }
    if let Some(t) = &track {
        // A run that frontier exploration ended early closes its curve there.
        if coverage.last().is_none_or(|&(it, _)| it < run.iterations) {
            coverage.push((run.iterations, t.share(run.fusion.counters())));
        }
        out.coverage.push(CoverageCurve {
            unit: unit.index,
            regime: unit.regime,
            seed: unit.seed,
            points: coverage,
        });
    }
    Ok(out)
}

/// A unit's fusion so far, with its layout and the readings kept.
struct Fused<'a> {
    layout: &'a Layout,
    fusion: &'a OnlineFusion,
    readings: &'a [Reading],
}

impl Fused<'_> {
    /// The map of scheme `k` (under `prior`) with its per-cell counters:
    /// an inverse method's layer, or the forward map of the readings so far.
    fn map(
        &self,
        plan: &Plan,
        k: usize,
        prior: &Prior,
    ) -> Result<(ProbabilityGrid, std::borrow::Cow<'_, CellCounters>)> {
        if let Some(j) = self.layout.layer[k] {
            let map = Grid {
                spec: plan.spec,
                data: self.fusion.probabilities(j),
            };
            return Ok((map, std::borrow::Cow::Borrowed(self.fusion.counters())));
        }
        let start = self
            .layout
            .start
            .expect("a forward scheme has a start layer");
        let start = crate::mapping::forward::start_map(&self.fusion.probabilities(start));
        let f = forward_map(
            plan.spec,
            &plan.sensors,
            self.readings,
            &start,
            prior.initial,
            &plan.settings.map.forward,
            |_, _| {},
        )?;
        let counters = f.counters();
        Ok((f.map, std::borrow::Cow::Owned(counters)))
    }
}

/// The rows of every scheme's map as `fused` holds it, at `regime`: the
/// map's scores and diagnostics, and per planner its routes judged in the
/// true arena and driven. With `keep`, the maps and their routes too.
fn checkpoint_rows(
    plan: &Plan,
    schemes: &[(Method, Prior, String)],
    unit: &Unit,
    regime: Regime,
    fused: &Fused<'_>,
    keep: bool,
    out: &mut SweepOutput,
) -> Result<()> {
    let s = &plan.settings;
    let planners = if s.routes {
        plan.planners()
    } else {
        Vec::new()
    };
    let unknown_of =
        |c: &CellCounters| -> Vec<bool> { (0..c.len()).map(|i| !c.observed(i)).collect() };
    // The inverse methods share the fusion's counters, so their unknown cells too.
    let shared_unknown = unknown_of(fused.fusion.counters());
    for (k, (method, p, prior)) in schemes.iter().enumerate() {
        let (map, counts) = fused.map(plan, k, p)?;
        let own_unknown;
        let unknown = match &counts {
            std::borrow::Cow::Borrowed(_) => &shared_unknown,
            std::borrow::Cow::Owned(c) => {
                own_unknown = unknown_of(c);
                &own_unknown
            }
        };
        let counts = counts.as_ref();
        let scores = score_map(&map, &plan.ideal)?;
        let mut kept_routes = Vec::new();
        let mut route_cells = Vec::new();
        let mut push = |planner: &str, base_cost: f64, metrics: Metrics| {
            out.rows.push(UnitRow {
                unit: unit.index,
                regime,
                base_cost,
                row: ResultRow {
                    method: method.name(),
                    prior: prior.clone(),
                    planner: planner.to_string(),
                    seed: unit.seed,
                    metrics,
                },
            });
        };
        if planners.is_empty() {
            let d = diagnose(&map, &plan.ideal, counts, &[])?;
            push("none", 0.0, Metrics::of_map(None, &scores, &d));
        }
        for (pi, (planner, kind, base_cost)) in planners.iter().enumerate() {
            let source = match &s.pairs.file {
                Some(f) => format!("pairs.file {}", f.display()),
                None => "the start/goal pairs".to_string(),
            };
            let routes = plan_routes(&map, unknown, &plan.pairs, planner, &source)?;
            let found: Vec<Vec<(usize, usize)>> = routes.iter().flatten().cloned().collect();
            let totals = route_totals(&found, &plan.dist);
            let d = diagnose(&map, &plan.ideal, counts, &found)?;
            let mut metrics = Metrics::of_map(Some(totals), &scores, &d);
            let label = kind.name();
            let judged = judge(plan, unit, k * 16 + pi, &routes, &mut metrics);
            push(label, *base_cost, metrics);
            if keep {
                if pi == 0 {
                    route_cells = found.clone();
                }
                kept_routes.push((
                    format!("{label}{}", lambda_suffix(plan, *kind, *base_cost)),
                    judged,
                ));
            }
        }
        if keep {
            out.maps.push(KeptMap {
                unit: unit.index,
                regime,
                seed: unit.seed,
                method: method.name(),
                prior: prior.clone(),
                map,
                observed: Grid {
                    spec: plan.spec,
                    data: (0..counts.len()).map(|i| counts.updates(i)).collect(),
                },
                routes: kept_routes,
                route_cells,
                path: Vec::new(),
            });
        }
    }
    Ok(())
}

/// `-l<λ>` for the paper planner's rows when a sweep has several λ.
fn lambda_suffix(plan: &Plan, kind: PlannerKind, base_cost: f64) -> String {
    if kind == PlannerKind::Paper && plan.settings.axes.base_cost.len() > 1 {
        format!("-l{base_cost}")
    } else {
        String::new()
    }
}

/// Judges every route of a map in the true arena and drives it: fills the
/// route metrics and returns every found route's waypoints by pair index.
/// `salt` tells the maps of a unit apart in the drives' random seeds.
fn judge(
    plan: &Plan,
    unit: &Unit,
    salt: usize,
    routes: &[Option<Route>],
    m: &mut Metrics,
) -> Vec<(usize, Vec<Vec2>)> {
    let s = &plan.settings;
    let judged = judge_routes(
        &plan.arena,
        &plan.spec,
        &plan.pairs,
        routes,
        &plan.oracle,
        ROBOT_RADIUS_M,
    );
    let (mut arrived, mut drive_collided, mut timed_out) = (0usize, 0usize, 0usize);
    let mut seconds = Vec::new();
    for (j, points) in &judged.points {
        let seed = drive_seed(unit.seed, unit.index, salt, *j);
        let d = drive_route(
            &plan.arena,
            points,
            &plan.sensors,
            s.map.robot,
            unit.regime.calibrate_every,
            &s.drive,
            seed,
        );
        match d.end {
            DriveEnd::Arrived => {
                arrived += 1;
                seconds.push(d.seconds);
            }
            DriveEnd::Collided => drive_collided += 1,
            DriveEnd::TimedOut => timed_out += 1,
            DriveEnd::Missed => {}
        }
    }
    m.set_judgement(routes.len(), &judged);
    m.set(Metric::Arrived, Some(arrived as f64));
    m.set(Metric::DriveCollided, Some(drive_collided as f64));
    m.set(Metric::TimedOut, Some(timed_out as f64));
    m.set(Metric::DriveSeconds, mean(&seconds));
    judged.points
}

/// The seed of one drive: the unit's seed, the unit, the map and the pair.
fn drive_seed(seed: u64, unit: usize, salt: usize, pair: usize) -> u64 {
    let mut h = seed ^ 0x9e37_79b9_7f4a_7c15;
    for v in [unit as u64, salt as u64, pair as u64] {
        h = (h ^ v).wrapping_mul(0x100_0000_01b3).rotate_left(29);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::row::Metric;
    use crate::robot::khepera::IrReading;
    use crate::support::progress::Silent;
    use crate::world::geometry::Vec2;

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

    fn plan() -> Plan {
        let map = MapConfig {
            iterations: 60,
            resolution: 0.01,
            ..MapConfig::default()
        };
        Plan::new(Settings {
            arena: "khepera-maze".into(),
            map,
            rules: vec![
                Rule::Bayes { prior: 0.5 }.into(),
                Rule::J2.into(),
                Rule::Pow(0.3).into(),
                Rule::TBayes(0.5).into(),
            ],
            priors: vec![PriorChoice::Paper, PriorChoice::Value(0.2)],
            planners: vec![PlannerKind::Paper],
            costmap: CostmapConfig::default(),
            drive: DriveConfig::default(),
            axes: Axes {
                calibrate_every: vec![20, 0],
                iterations: vec![40, 60],
                slip_scale: vec![1.0],
                pose: vec![PoseSource::Odometry],
                explore: vec![ExplorePolicy::Braitenberg],
                base_cost: vec![0.0, 0.05],
            },
            pairs: PairsConfig {
                count: 3,
                seed: 1,
                clearance_m: 0.035,
                min_separation: 0.4,
                min_detour: 1.0,
                file: None,
            },
            connectivity: Connectivity::Eight,
            mu_floor: 0.0,
            keep: Keep::None,
            routes: true,
            checkpoints: false,
            coverage_every: 0,
        })
        .unwrap()
    }

    fn setup_run(plan: &Plan, shard: Option<Shard>, threads: Option<usize>) -> SweepOutput {
        let us = plan.units(&[1, 2, 3]);
        assert_eq!(us.len(), 12);
        run(plan, &Toy, &us, shard, threads, &Silent).unwrap()
    }

    #[test]
    fn one_thread_equals_many_and_shards_cover_the_whole() {
        let plan = plan();
        let whole = setup_run(&plan, None, Some(1));
        assert_eq!(whole.rows.len(), 12 * 2 * 4 * 2);
        let many = setup_run(&plan, None, Some(3));
        // (Debug strings: a share over an empty set is NaN, which is not == itself)
        let text = |rows: &[UnitRow]| format!("{rows:?}");
        assert_eq!(text(&whole.rows), text(&many.rows));
        let mut parts = Vec::new();
        for i in 1..=3 {
            let part = setup_run(&plan, Some(Shard { index: i, count: 3 }), Some(2));
            assert!(part.rows.iter().all(|r| r.unit % 3 == i - 1));
            parts.push(part.rows);
        }
        let merged = crate::experiment::shard::merge_rows(parts, 12, 16).unwrap();
        assert_eq!(text(&merged), text(&whole.rows));
        // the rules and the priors differ on the same readings
        let fit = |m: &str, prior: &str| {
            whole
                .rows
                .iter()
                .find(|r| r.row.method == m && r.row.prior == prior)
                .unwrap()
                .row
                .get(Metric::Fitness)
        };
        assert_ne!(fit("bayes", "paper"), fit("j2", "paper"));
        assert_ne!(fit("bayes", "paper"), fit("bayes", "0.2"));
    }

    #[test]
    fn the_forward_map_is_a_row_of_its_own_on_the_same_readings() {
        let mut settings = plan().settings().clone();
        settings.rules = vec![Rule::J2.into(), Method::Forward];
        settings.axes.calibrate_every = vec![20];
        settings.axes.iterations = vec![60];
        settings.axes.base_cost = vec![0.0];
        let plan = Plan::new(settings.clone()).unwrap();
        let us = plan.units(&[1]);
        let one = run(&plan, &Toy, &us, None, Some(1), &Silent).unwrap();
        let two = run(&plan, &Toy, &us, None, Some(2), &Silent).unwrap();
        assert_eq!(format!("{:?}", one.rows), format!("{:?}", two.rows));
        // per prior: j2, forward
        let methods: Vec<&str> = one.rows.iter().map(|r| r.row.method.as_str()).collect();
        assert_eq!(methods, ["j2", "forward", "j2", "forward"]);
        let get = |i: usize, m: Metric| one.rows[i].row.get(m);
        assert!(get(1, Metric::Fitness).is_some_and(|f| f > 0.0 && f <= 1.0));
        // The forward map observes the cells its readings see, not the local maps'.
        assert!(get(1, Metric::Coverage).is_some_and(|c| c > 0.0));
        assert_ne!(get(0, Metric::Coverage), get(1, Metric::Coverage));
        assert_eq!(get(0, Metric::Coverage), get(2, Metric::Coverage));
        assert_ne!(get(1, Metric::Fitness), get(3, Metric::Fitness));
        // A profile without a noise model is refused when the plan is made.
        let dir = tempfile::tempdir().unwrap();
        let quiet = dir.path().join("quiet.toml");
        let profile = crate::robot::khepera::profile::IrProfile {
            noise_rel: 0.0,
            background_sd: 0.0,
            ..Default::default()
        };
        std::fs::write(&quiet, profile.to_toml("no noise")).unwrap();
        settings.map.ir_profile = Some(quiet.display().to_string());
        let e = Plan::new(settings).unwrap_err().to_string();
        assert!(e.contains("forward") && e.contains("noise model"), "{e}");
    }

    #[test]
    fn settings_are_checked_and_the_work_bounded() {
        let base = plan().settings().clone();
        let mut bad = base.clone();
        bad.rules.push(Rule::J2.into());
        let e = Plan::new(bad).unwrap_err().to_string();
        assert!(e.contains("rules") && e.contains("twice"), "{e}");
        let mut bad = base.clone();
        bad.priors.push(PriorChoice::Paper);
        assert!(Plan::new(bad).unwrap_err().to_string().contains("priors"));
        // the paper's prior needs no base rate; `model` does
        assert!(plan().schemes(None).is_ok());
        let mut model_prior = base.clone();
        model_prior.priors = vec![PriorChoice::Model];
        let p = Plan::new(model_prior).unwrap();
        let e = p.schemes(None).unwrap_err().to_string();
        assert!(e.contains("priors") && e.contains("base rate"), "{e}");
        assert_eq!(p.schemes(Some(0.1)).unwrap()[0].1.evidence, 0.1);
        let mut bad = base.clone();
        bad.axes.iterations = vec![];
        assert!(Plan::new(bad)
            .unwrap_err()
            .to_string()
            .contains("iterations"));
        let mut huge = base.clone();
        huge.axes.iterations = vec![1 << 40];
        let e = Plan::new(huge)
            .unwrap()
            .check_work(&[1, 2, 3], "--seeds")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("--seeds") && e.contains("IRMODEL_MAX_UPDATES"),
            "{e}"
        );
    }
}
