//! Table 1 of the paper (Sec. 3.3): the ultrasonic simulation.
//!
//! A Nomad-200-like robot ([`crate::robot::sonar`]) fires its ring of 8 sonars at
//! `poses` random collision-free points of the 15 m × 20 m laboratory
//! (4500 in the paper). Every reading goes through the sensor model of
//! eqs. (20)–(25) and is fused into seven maps:
//!
//! | method            | fusion of one reading into a cell                       | paper |
//! |-------------------|---------------------------------------------------------|-------|
//! | `fuzzy-max`       | O ← max(O, m_O), E ← max(E, m_E); k_E = k_O = 1          | Fig. 8  |
//! | `fuzzy-dombi`     | Dombi union (λ = `dombi_lambda`) on O and E              | Fig. 9  |
//! | `dempster-shafer` | Dempster's rule on (m_O, m_E, 1 − m_O − m_E)             | Fig. 10 |
//! | `bayes`           | Σ logit P, P of eq. (33) per reading                     | Fig. 11 |
//! | `j2`, `j5`, `j6`  | Σ PINFO(P) (eqs. 15–19), P of eq. (33) per reading       | Figs. 12–14 |
//!
//! The fuzzy and Dempster–Shafer maps are mixed into one map by eq. (33);
//! the others are read through their rule's inverse. Every map but the Dombi
//! one (as in the paper) is planned on by A* for the same start/goal pairs;
//! each map gets Σ Len and Σ α_d over the routes (eq. 36, d_min in cells of
//! the map, see [`super::route_totals`]), fitness (eq. 34) and augmented
//! occupancy (eq. 35).
//!
//! Randomness: seed s drives the poses (`TABLE1_POSES`) and the sensor
//! noise (`TABLE1_SONAR_NOISE`); the pairs come from their own seed
//! (`TABLE1_PAIRS`) and are shared by every seed and method. Same seeds →
//! byte-identical CSV.

use super::check_unique;
use super::pairs::PairsConfig;
use super::report::{
    concordance, diagnostics_table, format_ci, format_value, markdown_table, means, ordering,
    paper_values, paper_view, prior_differences, priors, values_of, with_prior, PaperRow,
    PAPER_TABLE1,
};
use super::row::{result_csv, Metric, Metrics, ResultRow, PAPER_METRICS};
use crate::evaluation::diagnostics::diagnose;
use crate::evaluation::metrics::perimeter_distances;
use crate::evaluation::metrics::{route_totals, score_map};
use crate::evaluation::routes::{judge_routes, oracle_lengths};
use crate::fusion::dempster::DempsterGrid;
use crate::fusion::evidence::Clamp;
use crate::fusion::fuzzy::{FuzzyGrid, FuzzyUnion};
use crate::fusion::CellCounters;
use crate::fusion::{EvidenceGrid, Prior, PriorChoice, Rule};
use crate::planning::astar::{Connectivity, PlanOptions};
use crate::planning::routes::{plan_routes, Pair, Planner, Route};
use crate::plot::map::{cells_to_world, plot_map, Overlay};
use crate::robot::khepera::Pose;
use crate::robot::sonar::{
    random_pose, CellEvidence, ModelConfig, SensorModel, SonarConfig, SonarRing,
};
use crate::support::error::{Error, Result};
use crate::support::io;
use crate::support::progress::Progress;
use crate::support::rng::{rng_for, stream};
use crate::world::arena::Arena;
use crate::world::grid::{Grid, GridSpec, ProbabilityGrid};
use crate::world::ideal::ideal_probabilities;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The seven fusion methods of Table 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    FuzzyMax,
    FuzzyDombi,
    DempsterShafer,
    Bayes,
    J2,
    J5,
    J6,
}

impl Method {
    /// All methods, in the paper's order.
    pub const ALL: [Method; 7] = [
        Method::FuzzyMax,
        Method::FuzzyDombi,
        Method::DempsterShafer,
        Method::Bayes,
        Method::J2,
        Method::J5,
        Method::J6,
    ];

    /// The name used in the CSV and the config.
    pub fn name(self) -> &'static str {
        match self {
            Method::FuzzyMax => "fuzzy-max",
            Method::FuzzyDombi => "fuzzy-dombi",
            Method::DempsterShafer => "dempster-shafer",
            Method::Bayes => "bayes",
            Method::J2 => "j2",
            Method::J5 => "j5",
            Method::J6 => "j6",
        }
    }

    /// The paper's name of the method.
    pub fn title(self) -> &'static str {
        match self {
            Method::FuzzyMax => "Fuzzy (MAX)",
            Method::FuzzyDombi => "Fuzzy (Dombi)",
            Method::DempsterShafer => "Dempster–Shafer",
            Method::Bayes => "Bayesian",
            Method::J2 => "PINFO J2",
            Method::J5 => "PINFO J5",
            Method::J6 => "PINFO J6",
        }
    }

    /// The paper's figure of this method's map (Figs. 8–14).
    pub fn figure(self) -> u32 {
        8 + Method::ALL.iter().position(|m| *m == self).unwrap_or(0) as u32
    }

    /// Whether routes are planned on this map: all but Dombi's, as in the paper.
    pub fn planned(self) -> bool {
        self != Method::FuzzyDombi
    }

    /// Whether the method fuses under a prior: Bayes and the PINFO rules.
    pub fn takes_a_prior(self) -> bool {
        matches!(self, Method::Bayes | Method::J2 | Method::J5 | Method::J6)
    }

    /// The paper's Table 1 numbers (EQUATIONS.md §5), for orientation.
    pub fn paper(self) -> &'static PaperRow {
        &PAPER_TABLE1[Method::ALL.iter().position(|m| *m == self).unwrap_or(0)]
    }
}

/// Settings of the Table 1 experiment; every field has a default, so a
/// config file only lists what it changes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table1Config {
    /// A built-in arena name or an arena file.
    pub arena: String,
    /// Cell side (m): 0.1 gives the paper's 150 × 200 cells for the room
    /// (`resolution_m` in older configs).
    pub resolution: f64,
    /// Cells of wall added on every side, so the outer walls are on the map
    /// (1 → 152 × 202 cells).
    pub margin_cells: usize,
    /// Sensing points per seed (4500 in the paper).
    pub poses: usize,
    /// Extra free distance a sensing pose keeps beyond the robot radius (m).
    pub pose_clearance_m: f64,
    /// The robot and its sonars.
    pub sonar: SonarConfig,
    /// The sensor model of eqs. (20)–(23), for every method but fuzzy MAX.
    pub model: ModelConfig,
    /// k_E = k_O for the fuzzy-MAX map (the paper: 1).
    pub fuzzy_max_k: f64,
    /// λ of the Dombi union.
    pub dombi_lambda: f64,
    /// Per-update clamp [lo, hi] of the Bayes/PINFO cells, as probabilities:
    /// an **ablation**, off by default (e.g. `clamp = [0.001, 0.999]`).
    pub clamp: Option<Clamp>,
    /// A* neighbourhood, 4 or 8.
    pub connectivity: Connectivity,
    /// The start/goal pairs.
    pub pairs: PairsConfig,
    /// The maps to build, in output order.
    pub methods: Vec<Method>,
    /// The priors the Bayes and PINFO maps are fused under; for the sonar,
    /// `model` is 1/2, the paper's ([`sonar_prior`]).
    pub priors: Vec<PriorChoice>,
    /// Write one PNG per map (first seed).
    pub plots: bool,
}

impl Default for Table1Config {
    /// The paper's setting; Dombi λ = 1 makes the union add odds,
    /// O/(1 − O) ← O/(1 − O) + m_O/(1 − m_O), a middle ground between the
    /// max union (λ → ∞) and the stronger unions of λ < 1.
    fn default() -> Self {
        Table1Config {
            arena: "lab-15x20".into(),
            resolution: 0.1,
            margin_cells: 1,
            poses: 4500,
            pose_clearance_m: 0.05,
            sonar: SonarConfig::default(),
            model: ModelConfig::default(),
            fuzzy_max_k: 1.0,
            dombi_lambda: 1.0,
            clamp: None,
            connectivity: Connectivity::Eight,
            pairs: PairsConfig {
                count: 30,
                seed: 2002,
                clearance_m: 0.35,
                min_separation: 0.4,
                min_detour: 1.1,
                file: None,
            },
            methods: Method::ALL.to_vec(),
            priors: vec![PriorChoice::Paper, PriorChoice::Model],
            plots: true,
        }
    }
}

impl Table1Config {
    /// Reads a TOML config over the defaults and checks every field;
    /// errors name the file, the line and the field.
    pub fn load(path: &Path) -> Result<Table1Config> {
        let renamed = [("resolution_m", "resolution")];
        let config: Table1Config = io::read_config(path, &Table1Config::default(), &renamed, &[])?;
        config.validate().map_err(|e| e.in_file(path))?;
        Ok(config)
    }

    /// Checks the work of `seeds` seeds before any is done: every ray of
    /// every reading (`poses` × `sonar.sensors` × `sonar.rays_per_beam` per
    /// seed) updates at least one cell, so their number is within the
    /// update limit ([`crate::support::limits`]).
    pub fn check_work(&self, seeds: u64) -> Result<()> {
        let s = &self.sonar;
        crate::support::limits::current().check(
            crate::support::limits::Quantity::Updates,
            &format!(
                "{seeds} seed(s) × `poses` {} × `sonar.sensors` {} × `sonar.rays_per_beam` {}",
                self.poses, s.sensors, s.rays_per_beam
            ),
            crate::support::limits::Size::product(&[
                seeds,
                self.poses as u64,
                s.sensors as u64,
                s.rays_per_beam as u64,
            ]),
        )?;
        Ok(())
    }

    /// Checks every setting; errors name the field (`sonar.max_range_m`, …).
    pub fn validate(&self) -> Result<()> {
        crate::support::limits::check_resolution("resolution", self.resolution)?;
        if self.poses == 0 {
            return Err(Error::field("poses", "must be at least 1"));
        }
        self.check_work(1)?;
        crate::support::error::require_non_negative("pose_clearance_m", self.pose_clearance_m)?;
        self.sonar.validate().map_err(|e| e.within("sonar"))?;
        self.model.validate().map_err(|e| e.within("model"))?;
        if !(self.fuzzy_max_k > 0.0 && self.fuzzy_max_k <= 1.0) {
            return Err(Error::field(
                "fuzzy_max_k",
                format!("must be in (0, 1], got {}", self.fuzzy_max_k),
            ));
        }
        if self.dombi_lambda.is_nan() || self.dombi_lambda <= 0.0 {
            return Err(Error::field(
                "dombi_lambda",
                format!("must be > 0, got {}", self.dombi_lambda),
            ));
        }
        self.pairs.validate()?;
        check_unique("priors", &self.priors, PriorChoice::label)?;
        if !self.priors.contains(&PriorChoice::Paper) {
            return Err(Error::field(
                "priors",
                "must include `paper`: the reproduction, which the fuzzy and Dempster–Shafer maps use",
            ));
        }
        check_unique("methods", &self.methods, |m| m.name().to_string())
    }
}

/// One map under construction.
enum Builder {
    Fuzzy(FuzzyGrid),
    Dempster(DempsterGrid),
    Evidence(EvidenceGrid),
}

impl Builder {
    fn new(method: Method, config: &Table1Config, prior: Prior, len: usize) -> Builder {
        let evidence =
            |rule| Builder::Evidence(EvidenceGrid::with_prior(rule, prior, len, config.clamp));
        match method {
            Method::FuzzyMax => Builder::Fuzzy(FuzzyGrid::new(FuzzyUnion::Max, len)),
            Method::FuzzyDombi => Builder::Fuzzy(FuzzyGrid::new(
                FuzzyUnion::Dombi {
                    lambda: config.dombi_lambda,
                },
                len,
            )),
            Method::DempsterShafer => Builder::Dempster(DempsterGrid::new(len)),
            Method::Bayes => evidence(Rule::Bayes { prior: 0.5 }),
            Method::J2 => evidence(Rule::J2),
            Method::J5 => evidence(Rule::J5),
            Method::J6 => evidence(Rule::J6),
        }
    }

    /// Fuses one reading's local update.
    fn fuse(&mut self, update: &[CellEvidence]) {
        match self {
            Builder::Fuzzy(g) => update.iter().for_each(|c| g.fuse(c.index, c.m_o, c.m_e)),
            Builder::Dempster(g) => update.iter().for_each(|c| g.fuse(c.index, c.m_o, c.m_e)),
            Builder::Evidence(g) => update.iter().for_each(|c| g.fuse(c.index, c.probability())),
        }
    }

    /// The finished map: eq. (33) for fuzzy and Dempster–Shafer, the rule's
    /// inverse of the summed measures otherwise.
    fn probabilities(&self) -> Vec<f64> {
        match self {
            Builder::Fuzzy(g) => g.probabilities(),
            Builder::Dempster(g) => g.probabilities(),
            Builder::Evidence(g) => g.probabilities(),
        }
    }
}

/// The sensing poses of one seed.
pub fn sensing_poses(arena: &Arena, config: &Table1Config, seed: u64) -> Result<Vec<Pose>> {
    let mut rng = rng_for(seed, stream::TABLE1_POSES);
    let radius = config.sonar.robot_radius_m + config.pose_clearance_m;
    (0..config.poses)
        .map(|_| random_pose(arena, radius, &mut rng))
        .collect()
}

/// The prior a choice means for the sonar model: `paper` and `model` are
/// 1/2 (eq. 33 puts a reading that says nothing, m_O = m_E = 0, at P =
/// 1/2: the sonar model has no base rate to correct), a number itself.
pub fn sonar_prior(choice: &PriorChoice) -> Result<Prior> {
    Ok(choice.resolve(Some(0.5))?)
}

/// One map of a seed: its method, its prior's label and the map.
pub type LabelledMap = (Method, String, ProbabilityGrid);

/// Builds the maps of `config.methods` for one seed (in that order) under
/// the paper's prior, then those of the Bayes and PINFO methods under every
/// other prior of `config.priors` (fuzzy and Dempster–Shafer fusion take no
/// prior), all from the same readings; a prior that means 1/2 for the sonar
/// copies the paper's maps. Also the per-cell counters of the readings (P
/// of eq. 33 of the default sensor model, or of the fuzzy-MAX one if it is
/// the only method); `tick` is called once per sensing pose.
pub fn build_maps(
    arena: &Arena,
    spec: GridSpec,
    config: &Table1Config,
    seed: u64,
    mut tick: impl FnMut(),
) -> Result<(Vec<LabelledMap>, CellCounters)> {
    let mut counters = CellCounters::new(spec.len());
    let ring = SonarRing::new(config.sonar)?;
    let model = SensorModel::new(config.model);
    let max_model = SensorModel::new(config.model.with_k(config.fuzzy_max_k));
    let paper = PriorChoice::Paper.label();
    let mut builders: Vec<(Method, String, Builder)> = config
        .methods
        .iter()
        .map(|&m| {
            (
                m,
                paper.clone(),
                Builder::new(m, config, Prior::PAPER, spec.len()),
            )
        })
        .collect();
    let mut copies: Vec<(Method, String)> = Vec::new();
    for choice in config.priors.iter().filter(|c| **c != PriorChoice::Paper) {
        let prior = sonar_prior(choice)?;
        for &m in config.methods.iter().filter(|m| m.takes_a_prior()) {
            if prior.is_paper() {
                copies.push((m, choice.label()));
            } else {
                builders.push((
                    m,
                    choice.label(),
                    Builder::new(m, config, prior, spec.len()),
                ));
            }
        }
    }
    let poses = sensing_poses(arena, config, seed)?;
    let mut noise = rng_for(seed, stream::TABLE1_SONAR_NOISE);
    let (mut update, mut max_update) = (Vec::new(), Vec::new());
    let needs_max = config.methods.contains(&Method::FuzzyMax);
    let needs_default = config.methods.iter().any(|m| *m != Method::FuzzyMax);
    for pose in &poses {
        for reading in ring.read_all(arena, pose, &mut noise) {
            if needs_default {
                model.local_update(&spec, &reading, &mut update);
            }
            if needs_max {
                max_model.local_update(&spec, &reading, &mut max_update);
            }
            for (m, _, b) in builders.iter_mut() {
                b.fuse(if *m == Method::FuzzyMax {
                    &max_update
                } else {
                    &update
                });
            }
            let counted = if needs_default { &update } else { &max_update };
            counted
                .iter()
                .for_each(|c| counters.record(c.index, c.probability()));
        }
        tick();
    }
    let mut maps: Vec<LabelledMap> = builders
        .into_iter()
        .map(|(m, label, b)| {
            let data = b.probabilities();
            (m, label, Grid { spec, data })
        })
        .collect();
    for (m, label) in copies {
        let map = maps
            .iter()
            .find(|(x, l, _)| *x == m && *l == paper)
            .map(|x| x.2.clone());
        if let Some(map) = map {
            maps.push((m, label, map));
        }
    }
    Ok((maps, counters))
}

/// What [`run_table1`] produced.
#[derive(Clone, Debug)]
pub struct Table1Report {
    /// One row per seed and method (seed-major), as written to `table1.csv`.
    pub rows: Vec<ResultRow>,
    /// Per row: how many of its routes pass through a cell that is occupied
    /// in the true map (`None` for maps not planned on).
    pub crossings: Vec<Option<usize>>,
    /// The start/goal pairs used (also in `pairs.json`).
    pub pairs: Vec<Pair>,
    /// Every map: (method, prior, seed, map), for
    /// `maps/<method>-<prior>-seed<k>.{pgm,yaml,csv}`.
    pub maps: Vec<(Method, String, u64, ProbabilityGrid)>,
    /// The readings per cell of every seed, for `maps/observed-seed<k>.csv`.
    pub observed: Vec<(u64, Grid<u32>)>,
    /// The paper-prior maps of the first seed with their routes (cells, row
    /// 0 at the bottom; none for maps not planned on), in `config.methods` order.
    pub first_seed: Vec<(Method, ProbabilityGrid, Vec<Route>)>,
    /// The ideal map (eq. 34's reference), as probabilities.
    pub ideal: ProbabilityGrid,
    /// The text of `table1.md`.
    pub markdown: String,
}

/// Runs the experiment for `seeds`, reporting one step per sensing pose
/// and per finished map to `progress`.
pub fn run_table1(
    config: &Table1Config,
    seeds: &[u64],
    progress: &dyn Progress,
) -> Result<Table1Report> {
    config.validate()?;
    if seeds.is_empty() {
        return Err(Error::field("seeds", "must be at least 1"));
    }
    let arena = Arena::load(&config.arena)?;
    let spec = arena.checked_grid_spec("resolution", config.resolution, config.margin_cells)?;
    // Seeds run one after another; every method fuses under every prior.
    super::check_layers(spec, config.methods.len() * config.priors.len(), 1)?;
    let ideal = arena.ideal_map(spec);
    crate::evaluation::metrics::check_scorable(&ideal)?;
    let pairs = config.pairs.pairs(&arena, spec, stream::TABLE1_PAIRS)?;
    let dist = perimeter_distances(&ideal);
    let planner = Planner::Paper(PlanOptions::connected(config.connectivity));
    // Every route judged in the true room for the sonar robot's body (no
    // closed-loop drive: that is the Khepera's simulation).
    let radius = config.sonar.robot_radius_m;
    let oracle = oracle_lengths(&ideal, &arena, &pairs, radius);

    let per_seed = config.methods.len()
        + (config.priors.len() - 1) * config.methods.iter().filter(|m| m.takes_a_prior()).count();
    progress.start((seeds.len() * (config.poses + per_seed)) as u64, "table1");
    let mut rows = Vec::new();
    let mut crossings = Vec::new();
    let mut first_seed = Vec::new();
    let mut all_maps = Vec::new();
    let mut observed = Vec::new();
    for (k, &seed) in seeds.iter().enumerate() {
        progress.message(&format!("table1 seed {seed}"));
        let (maps, counters) = build_maps(&arena, spec, config, seed, || progress.advance(1))?;
        observed.push((
            seed,
            Grid {
                spec,
                data: (0..spec.len()).map(|i| counters.updates(i)).collect(),
            },
        ));
        for (method, prior, map) in maps {
            let scores = score_map(&map, &ideal)?;
            let planned = if method.planned() {
                plan_routes(&map, &[], &pairs, &planner, "the start/goal pairs")?
            } else {
                Vec::new()
            };
            let routes: Vec<Vec<(usize, usize)>> = planned.iter().flatten().cloned().collect();
            let totals = method.planned().then(|| route_totals(&routes, &dist));
            let d = diagnose(&map, &ideal, &counters, &routes)?;
            crossings.push(method.planned().then_some(d.routes_through_obstacles));
            let mut metrics = Metrics::of_map(totals, &scores, &d);
            if method.planned() {
                let judged = judge_routes(&arena, &spec, &pairs, &planned, &oracle, radius);
                metrics.set_judgement(pairs.len(), &judged);
            }
            rows.push(ResultRow {
                method: method.name().to_string(),
                prior: prior.clone(),
                planner: if method.planned() { "paper" } else { "none" }.to_string(),
                seed,
                metrics,
            });
            if k == 0 && prior == PriorChoice::Paper.label() {
                first_seed.push((method, map.clone(), routes));
            }
            all_maps.push((method, prior, seed, map));
            progress.advance(1);
        }
    }
    progress.finish();
    let free = ideal.data.iter().filter(|c| !c.is_occupied()).count();
    let markdown = render_markdown(config, seeds, spec, free, &pairs, &rows, &crossings);
    Ok(Table1Report {
        rows,
        crossings,
        pairs,
        maps: all_maps,
        observed,
        first_seed,
        ideal: ideal_probabilities(&ideal),
        markdown,
    })
}

impl Table1Report {
    /// Writes the report into `dir`: `pairs.json`, every map as
    /// `maps/<method>-seed<k>.{pgm,yaml,csv}`, `table1.csv`, `table1.md`
    /// and, when `config.plots`, one PNG per map of the first seed (with
    /// its routes, cf. Figs. 8–14) and the ideal map (cf. Fig. 7).
    pub fn write(&self, config: &Table1Config, seeds: &[u64], dir: &Path) -> Result<()> {
        io::write_json(&dir.join("pairs.json"), &self.pairs)?;
        if config.plots {
            let arena = Arena::load(&config.arena)?;
            for (method, map, routes) in &self.first_seed {
                let overlays: Vec<Overlay> = if routes.is_empty() {
                    Vec::new()
                } else {
                    vec![Overlay {
                        label: format!("{} A* routes", routes.len()),
                        color: plotters::style::RGBColor(220, 30, 30),
                        lines: cells_to_world(map, routes),
                        endpoints: true,
                    }]
                };
                let title = format!(
                    "{} (cf. Fig. {}), seed {}",
                    method.title(),
                    method.figure(),
                    seeds[0]
                );
                let file = dir.join(format!("fig{:02}-{}.png", method.figure(), method.name()));
                plot_map(map, Some(&arena), &title, &overlays, &file)?;
            }
            let title = format!("Ideal map of {} (cf. Fig. 7)", arena.name);
            plot_map(
                &self.ideal,
                Some(&arena),
                &title,
                &[],
                &dir.join("fig07-ideal.png"),
            )?;
        }
        let maps_dir = dir.join("maps");
        for (seed, counts) in &self.observed {
            let file = maps_dir.join(format!("observed-seed{seed}.csv"));
            io::write_string(&file, &crate::world::ros_map::counts_csv(counts))?;
        }
        for (method, prior, seed, map) in &self.maps {
            let stem = format!("{}-{prior}-seed{seed}", method.name());
            let counts = self.observed.iter().find(|(s, _)| s == seed).map(|c| &c.1);
            let counts =
                counts.ok_or_else(|| Error::invalid(format!("no counts of seed {seed}")))?;
            let file = format!("observed-seed{seed}.csv");
            crate::world::ros_map::save_map_files(map, counts, &file, &maps_dir, &stem)?;
        }
        let csv = dir.join("table1.csv");
        io::write_atomic(&csv, &result_csv(&csv, &self.rows)?)?;
        io::write_string(&dir.join("table1.md"), &self.markdown)
    }
}

/// Decimals of Σ Len, Σ α_d, fitness and a_O in `table1.md`.
const DIGITS: [usize; 4] = [1, 0, 4, 0];

/// The text of `table1.md`.
fn render_markdown(
    config: &Table1Config,
    seeds: &[u64],
    spec: GridSpec,
    free_cells: usize,
    pairs: &[Pair],
    all_rows: &[ResultRow],
    crossings: &[Option<usize>],
) -> String {
    let paper_label = PriorChoice::Paper.label();
    let rows = &with_prior(all_rows, &paper_label);
    let table_rows: Vec<Vec<String>> = config
        .methods
        .iter()
        .map(|&m| {
            let paper = m.paper().values;
            let mut row = vec![format!("{} (`{}`)", m.title(), m.name())];
            for (k, &metric) in PAPER_METRICS.iter().enumerate() {
                row.push(format_ci(&values_of(rows, m.name(), metric), DIGITS[k]));
                row.push(format_value(paper[k], DIGITS[k]));
            }
            row
        })
        .collect();
    let headers = [
        "method",
        "Σ Len (m)",
        "paper",
        "Σ α_d",
        "paper",
        "fitness",
        "paper",
        "a_O",
        "paper",
    ];
    let seed_list = seeds
        .iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let (s, m) = (&config.sonar, &config.model);
    let mut md = String::new();
    md.push_str("# Table 1 — ultrasonic simulation (paper Sec. 3)\n\n");
    md.push_str(&format!(
        "Arena `{}`, {}×{} cells of {} m ({} free cells), {} random sensing poses × {} sonars = {} readings per seed; \
         seeds {seed_list}; {} start/goal pairs, A* with {}-connectivity.\n\n",
        config.arena,
        spec.width,
        spec.height,
        spec.resolution,
        free_cells,
        config.poses,
        s.sensors,
        config.poses * s.sensors,
        pairs.len(),
        config.connectivity
    ));
    md.push_str(&format!(
        "Sonar: robot radius {} m, beam ±{}° ({} rays), range {}–{} m, noise {}·r + {} m, \
         specular miss p = {} beyond {}° incidence (multipath {}). \
         Model: k_E = {}, k_O = {}, Δr = {} m, ρv = {} m, θmax = {}° (fuzzy MAX: k_E = k_O = {}); Dombi λ = {}; \
         Bayes/PINFO readings P ∈ [{}, {}] by eq. (33); per-update clamp (ablation): {}.\n\n",
        s.robot_radius_m,
        s.beam_half_angle_deg,
        s.rays_per_beam,
        s.min_range_m,
        s.max_range_m,
        s.noise_rel,
        s.noise_abs_m,
        s.specular_miss_prob,
        s.specular_angle_deg,
        if s.multipath { "on" } else { "off" },
        m.k_e,
        m.k_o,
        m.delta_r_m,
        m.rho_v_m,
        m.theta_max_deg,
        config.fuzzy_max_k,
        config.dombi_lambda,
        0.5 * (1.0 - m.k_e),
        0.5 * (1.0 + m.k_o),
        super::report::clamp_text(config.clamp)
    ));
    md.push_str(&format!(
        "Ours: mean ± 95 % CI over {} seed(s) (Student's t). Paper: its Table 1, **for orientation only** — \
         the room's furniture, the robot's path and the sensor parameters are not the paper's, \
         α_d counts d_min in cells of the map, and a_O sums over our {} free cells.\n\n",
        seeds.len(),
        free_cells
    ));
    md.push_str(&markdown_table(&headers, &table_rows));
    md.push_str(&format!(
        "\nRoutes judged in the true room (the sonar robot's disc, radius {} m, swept along each route; length against the oracle's shortest safe route; not driven: the closed-loop drive is the Khepera's):\n\n{}",
        config.sonar.robot_radius_m,
        super::report::routes_table(rows)
    ));
    md.push_str(&format!(
        "\nDiagnostics (mean ± 95 % CI; coverage, updates and conflicts are the same for every method):\n\n{}",
        diagnostics_table(rows)
    ));
    md.push_str("\nWhat the orderings show (ours, then the paper's; pairwise agreement with the paper):\n\n");
    let notes = [
        ("Σ Len", false, "shorter routes first"),
        ("Σ α_d", false, "safer routes first"),
        ("fitness", true, "closest to the ideal map first"),
        ("a_O", false, "least occupancy on free cells first"),
    ];
    let paper: Vec<PaperRow> = config.methods.iter().map(|m| *m.paper()).collect();
    for (k, (name, descending, what)) in notes.iter().enumerate() {
        let ours = means(rows, PAPER_METRICS[k]);
        let theirs = paper_values(&paper, k);
        let (agree, total) = concordance(&ours, &theirs);
        md.push_str(&format!(
            "- **{name}** ({what}): ours {}; paper {}; {agree}/{total} pairs in the paper's order.\n",
            ordering(&ours, *descending),
            ordering(&theirs, *descending)
        ));
    }
    let crossing: Vec<String> = config
        .methods
        .iter()
        .filter_map(|&m| {
            let v: Vec<f64> = all_rows
                .iter()
                .zip(crossings)
                .filter(|(r, _)| r.method == m.name() && r.prior == paper_label)
                .filter_map(|(_, c)| c.map(|c| c as f64))
                .collect();
            (!v.is_empty()).then(|| format!("{} {}", m.name(), format_ci(&v, 1)))
        })
        .collect();
    md.push_str(&format!(
        "\nRoutes (of {}) that pass through a cell occupied in the true map — A* of eqs. (26)–(30) may \
         cut through an obstacle the map has half-erased, which shortens Σ Len: {}.\n",
        pairs.len(),
        crossing.join("; ")
    ));
    if priors(all_rows).len() > 1 {
        let sonar_half: Vec<String> = config
            .priors
            .iter()
            .filter(|c| **c != PriorChoice::Paper && sonar_prior(c).is_ok_and(|p| p.is_paper()))
            .map(|c| format!("`{}`", c.label()))
            .collect();
        let mut view = paper_view();
        view.extend([(Metric::WallRecall, 3), (Metric::FreeAccuracy, 3)]);
        md.push_str(&format!(
            "\nThe priors (Bayes and PINFO maps only: fuzzy and Dempster–Shafer fusion take none). \
             For the sonar, eq. (33) puts a reading that says nothing (m_O = m_E = 0) at P = 1/2, so \
             the sonar model has no base rate to correct: {} means 1/2 here and its maps are the paper's. \
             Paired differences against the paper's prior, `*` where the 95 % CI excludes 0:\n\n{}",
            if sonar_half.is_empty() { "no prior".to_string() } else { sonar_half.join(", ") },
            prior_differences(
                &all_rows
                    .iter()
                    .filter(|r| config.methods.iter().any(|m| m.name() == r.method && m.takes_a_prior()))
                    .cloned()
                    .collect::<Vec<_>>(),
                &view
            )
        ));
    }
    md
}
