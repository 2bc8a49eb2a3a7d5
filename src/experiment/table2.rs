//! Table 2 (Sec. 4): the Khepera maps the test arena with the neural inverse
//! sensor model; the maps of each fusion rule are compared by fitness
//! (eq. 34), augmented occupancy (eq. 35) and 30 A* routes (Σ Len, Σ α_d,
//! eq. 36). For each seed the robot's run — and so every reading and local
//! map — is the same for all rules: only the fusion differs. One sweep
//! ([`super::engine`]) with a single regime and one λ.

use super::engine::{Axes, Keep, Plan, Settings};
use super::pairs::PairsConfig;
use super::report::{
    diagnostics_table, markdown_table, means, ordering, paired_rows, paper_view, planners,
    prior_differences, prior_text, priors, routes_table, significant_vs, summary_rows,
    with_planner, with_prior, PAPER_TABLE2, PRIOR_NOTE,
};
use super::row::{result_csv, Metric, ResultRow, PAPER_METRICS};
use crate::evaluation::drive::DriveConfig;
use crate::evaluation::metrics::{score_map, MapScores};
use crate::fusion::PriorChoice;
use crate::mapping::config::{MapConfig, PoseSource};
use crate::mapping::method::Method;
use crate::planning::astar::Connectivity;
use crate::planning::costmap::CostmapConfig;
use crate::planning::routes::PlannerKind;
use crate::support::error::Result;
use crate::world::grid::Grid;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `experiments/table2.toml`: the map keys of [`MapConfig`] at the top
/// level, beside the experiment's own.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table2Config {
    /// Arena to map (built-in name or file).
    pub arena: String,
    /// Model folder; `None`: the built-in default model (trained if missing).
    pub model: Option<PathBuf>,
    /// Fusion rules to compare; the first is the baseline of the paired differences.
    pub rules: Vec<Method>,
    /// The priors every rule fuses under, paired on the same readings:
    /// `paper` (1/2, the reproduction), `model` (the model's base rate π),
    /// or a probability.
    pub priors: Vec<PriorChoice>,
    /// A* neighbourhood.
    pub connectivity: Connectivity,
    /// The planners every map is planned on: `paper` (eq. 27, the
    /// reproduction) and/or `costmap` (nav2's conventions, the body inflated).
    pub planners: Vec<PlannerKind>,
    /// The costmap planner's settings.
    pub costmap: CostmapConfig,
    /// How every found route is driven in the true arena.
    pub drive: DriveConfig,
    /// Base cost λ of the route cost Σ (λ + μ); 0 is the paper's eq. (27).
    pub base_cost: f64,
    /// Floor under μ when A* reads a map, the same for every rule (0: none).
    pub mu_floor: f64,
    /// One mapping run's settings (its `seed` is set per experiment seed).
    #[serde(flatten)]
    pub map: MapConfig,
    pub pairs: PairsConfig,
}

impl Default for Table2Config {
    fn default() -> Self {
        Table2Config {
            arena: "khepera-maze".into(),
            model: None,
            rules: crate::fusion::pinfo::DEFAULT_RULES
                .map(Method::from)
                .to_vec(),
            priors: vec![PriorChoice::Paper, PriorChoice::Model],
            connectivity: Connectivity::Eight,
            planners: vec![PlannerKind::Paper],
            costmap: CostmapConfig::default(),
            drive: DriveConfig::default(),
            base_cost: 0.0,
            mu_floor: 0.0,
            map: MapConfig::default(),
            pairs: PairsConfig {
                count: 30,
                seed: 2002,
                clearance_m: 0.035,
                min_separation: 0.4,
                min_detour: 1.15,
                file: None,
            },
        }
    }
}

impl Table2Config {
    /// The experiment as a sweep: one regime, one λ, every map kept.
    pub fn settings(&self) -> Settings {
        Settings {
            arena: self.arena.clone(),
            map: self.map.clone(),
            rules: self.rules.clone(),
            priors: self.priors.clone(),
            axes: Axes::single(&self.map, vec![self.base_cost]),
            pairs: self.pairs.clone(),
            connectivity: self.connectivity,
            mu_floor: self.mu_floor,
            planners: self.planners.clone(),
            costmap: self.costmap,
            drive: self.drive,
            routes: true,
            checkpoints: false,
            coverage_every: 0,
            keep: Keep::All,
        }
    }
}

/// The tables of a whole run (or of merged shards): `table2.csv`,
/// `comparison.png` and `table2.md` in `dir`; `base_rate` is the model's π.
pub fn write_tables(
    config: &Table2Config,
    plan: &Plan,
    seeds: &[u64],
    rows: &[ResultRow],
    base_rate: Option<f64>,
    dir: &Path,
) -> Result<()> {
    let uninformed = score_map(&Grid::filled(plan.spec(), 0.5), plan.ideal())?;
    let csv = dir.join("table2.csv");
    crate::support::io::write_atomic(&csv, &result_csv(&csv, rows)?)?;
    let labels: Vec<String> = rows
        .iter()
        .map(|r| format!("{} ({} prior)", r.method, r.prior))
        .collect();
    let points: Vec<(&str, f64, f64)> = rows
        .iter()
        .zip(&labels)
        .filter_map(|(r, label)| {
            Some((
                label.as_str(),
                r.get(Metric::SumLen)?,
                r.get(Metric::SumAlphaD)?,
            ))
        })
        .collect();
    crate::plot::experiment::plot_length_vs_safety(
        &points,
        "Table 2: route length vs safety (one point per seed)",
        &dir.join("comparison.png"),
    )?;
    let md = markdown(
        config,
        seeds,
        rows,
        plan.pairs().len(),
        &uninformed,
        base_rate,
    );
    crate::support::io::write_string(&dir.join("table2.md"), &md)
}

/// The text of `table2.md`.
fn markdown(
    config: &Table2Config,
    seeds: &[u64],
    rows: &[ResultRow],
    n_pairs: usize,
    uninformed: &MapScores,
    base_rate: Option<f64>,
) -> String {
    let view = paper_view();
    let headers = ["method", "Σ Len (m)", "Σ α_d", "fitness", "a_O"];
    let base = rows.first().map_or("", |r| r.method.as_str());
    let mut sections = String::new();
    let planners = planners(rows);
    for &planner in &planners {
        let by_planner = with_planner(rows, planner);
        // With one planner the sections are named by prior alone, as before.
        let of = |prior: &str| match planners.len() {
            1 => prior_text(prior, base_rate),
            _ => format!("{}, the {planner} planner", prior_text(prior, base_rate)),
        };
        for prior in priors(&by_planner) {
            let at = with_prior(&by_planner, prior);
            let mut ours = summary_rows(&at, &view);
            ours.push(vec![
                "uninformed (all 1/2)".into(),
                "–".into(),
                "–".into(),
                format!("{:.4}", uninformed.fitness),
                format!("{:.0}", uninformed.augmented_occupancy),
            ]);
            let name = of(prior);
            sections.push_str(&format!(
            "## Ours, {name}\n\n{}\n### Paired differences (same robot run per seed, only the fusion differs)\n\n{}\n### Routes judged in the true arena and driven (per {n_pairs} pairs)\n\n{}\n### Diagnostics (what the scores rest on; coverage, updates and conflicts are the same for every inverse rule; the forward map observes the cells its readings see)\n\n{}\n",
            markdown_table(&headers, &ours),
            markdown_table(&headers, &paired_rows(&at, base, &view)),
            routes_table(&at),
            diagnostics_table(&at),
        ));
        }
        if priors(&by_planner).len() > 1 {
            let mut delta = paper_view();
            delta.extend([
                (Metric::WallRecall, 3),
                (Metric::FreeAccuracy, 3),
                (Metric::CrossEntropy, 4),
                (Metric::RoutesThroughObstacles, 1),
            ]);
            sections.push_str(&format!(
            "## Between the priors{} (same readings per seed, only the prior differs; `*`: the 95 % CI excludes 0)\n\n{}\n",
            if planners.len() > 1 { format!(", the {planner} planner") } else { String::new() },
            prior_differences(&by_planner, &delta)
        ));
        }
    }
    // The orderings: the first planner's rows under the first prior.
    let first = with_planner(rows, planners.first().copied().unwrap_or("paper"));
    let paper_rows = with_prior(&first, priors(&first).first().copied().unwrap_or("paper"));
    let paper: Vec<Vec<String>> = PAPER_TABLE2
        .iter()
        .map(|p| {
            let [len, alpha, fitness, a_o] = p.values.map(|v| v.unwrap_or(f64::NAN));
            vec![
                p.title.into(),
                format!("{len:.1} m"),
                format!("{alpha:.0}"),
                format!("{fitness:.4}"),
                format!("{a_o:.0}"),
            ]
        })
        .collect();
    let notes = [
        "Σ Len (shorter routes = less detour forced by phantom obstacles): {}, longest first; {}.",
        "Σ α_d (eq. 36, γ = 1.2, d_min in cells to the true perimeter; lower = safer): {}, least safe first; {}.",
        "fitness (eq. 34; higher = closer to the ideal map; the uninformed map scores {u}): {}; {}.",
        "a_O (eq. 35, Σ P over free cells; lower = cleaner free space): {}, most phantom occupancy first; {}.",
    ];
    let mut orderings = String::new();
    for (note, &metric) in notes.iter().zip(&PAPER_METRICS) {
        let line = note
            .replace("{u}", &format!("{:.4}", uninformed.fitness))
            .replacen("{}", &ordering(&means(&paper_rows, metric), true), 1)
            .replacen("{}", &significant_vs(&paper_rows, base, metric), 1);
        orderings.push_str(&format!("- {line}\n"));
    }
    format!(
        "# Table 2: Khepera IR maps under each fusion rule\n\n\
         Arena `{}`, {} sensing iterations, {} m cells, pose from {}, re-calibrated every {} iterations, \
         {} A* routes ({}-connected, route cost Σ (λ + μ) with λ = {}, μ floor {}), seeds {:?}. \
         Readings bounded to [{e}, 1 − {e}]; per-update clamp, an ablation: {}. \
         Mean ± 95 % confidence interval over seeds (Student's t). {PRIOR_NOTE}\n\n\
         {sections}\
         ## The paper's Table 2 (real Khepera, different arena; for orientation only)\n\n{}\n\
         ## What the orderings show ({})\n\n{orderings}",
        config.arena,
        config.map.iterations,
        config.map.resolution,
        match config.map.pose {
            PoseSource::Odometry => "dead reckoning",
            PoseSource::Truth => "the true pose",
        },
        config.map.calibrate_every,
        n_pairs,
        config.connectivity,
        config.base_cost,
        config.mu_floor,
        seeds,
        super::report::clamp_text(config.map.clamp),
        markdown_table(&headers, &paper),
        paper_rows
            .first()
            .map_or("paper".to_string(), |r| prior_text(&r.prior, base_rate)),
        e = crate::fusion::READING_EPSILON,
    )
}
