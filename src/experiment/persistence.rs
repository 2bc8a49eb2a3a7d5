//! Persistence: do a map's walls survive more readings? One robot run per
//! seed and pose source, mapped to 16 000 iterations, every rule fused
//! under every prior on the same readings, and the maps scored at
//! checkpoints of that run (250 … 16 000 iterations): wall recall, free
//! accuracy and fitness against iterations. With the paper's prior,
//! readings that say only "the base rate" count as evidence of free and
//! wear the walls away; with the model's prior they add nothing. One sweep
//! ([`super::engine`]) whose iterations are checkpoints; no routes.

use super::engine::{Axes, Keep, Settings};
use super::pairs::PairsConfig;
use super::report::{
    checkpoints, ci_point, first_seen, format_ci, markdown_table, methods, prior_text, priors,
    values_of,
};
use super::row::{rows_csv, Key, Metric, ResultRow, UnitRow};
use crate::evaluation::drive::DriveConfig;
use crate::evaluation::stats::mean_ci95;
use crate::fusion::PriorChoice;
use crate::mapping::config::{MapConfig, PoseSource};
use crate::mapping::method::Method;
use crate::planning::astar::Connectivity;
use crate::planning::costmap::CostmapConfig;
use crate::plot::curves::{plot_curves, Axes as PlotAxes, Curve};
use crate::support::error::Result;
use crate::support::table::Cell;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `experiments/persistence.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PersistenceConfig {
    pub arena: String,
    pub model: Option<PathBuf>,
    /// The rules compared.
    pub rules: Vec<Method>,
    /// The priors every rule fuses under.
    pub priors: Vec<PriorChoice>,
    /// The checkpoints (iterations) of each run; the run lasts the largest.
    pub iterations: Vec<usize>,
    /// The poses local maps are placed with.
    pub pose: Vec<PoseSource>,
    /// Everything else of a mapping run (resolution, re-calibration, …).
    pub map: MapConfig,
}

impl Default for PersistenceConfig {
    fn default() -> Self {
        let t2 = super::table2::Table2Config::default();
        PersistenceConfig {
            arena: t2.arena,
            model: None,
            rules: t2.rules,
            priors: t2.priors,
            iterations: vec![250, 500, 1000, 2000, 4000, 8000, 16000],
            pose: vec![PoseSource::Odometry, PoseSource::Truth],
            map: t2.map,
        }
    }
}

impl PersistenceConfig {
    /// The persistence study as a sweep: one run per seed and pose, its
    /// maps scored at every checkpoint, no routes.
    pub fn settings(&self) -> Settings {
        let mut iterations = self.iterations.clone();
        iterations.sort_unstable();
        Settings {
            arena: self.arena.clone(),
            map: self.map.clone(),
            rules: self.rules.clone(),
            priors: self.priors.clone(),
            axes: Axes {
                calibrate_every: vec![self.map.calibrate_every],
                iterations,
                slip_scale: vec![self.map.robot.slip_scale],
                pose: self.pose.clone(),
                explore: vec![self.map.explore],
                base_cost: vec![0.0],
            },
            pairs: PairsConfig {
                count: 1,
                ..super::table2::Table2Config::default().pairs
            },
            connectivity: Connectivity::Eight,
            mu_floor: 0.0,
            keep: Keep::None,
            planners: Vec::new(),
            costmap: CostmapConfig::default(),
            drive: DriveConfig::default(),
            routes: false,
            checkpoints: true,
            coverage_every: 0,
        }
    }
}

/// `persistence.csv`: method, prior, pose, iterations, seed, then every metric.
const KEYS: [Key<UnitRow>; 5] = [
    ("method", |r| Cell::Text(r.row.method.clone())),
    ("prior", |r| Cell::Text(r.row.prior.clone())),
    ("pose", |r| Cell::Text(r.regime.pose.name().into())),
    ("iterations", |r| Cell::Count(r.regime.iterations as u64)),
    ("seed", |r| Cell::Count(r.row.seed)),
];

/// The scores `persistence.md` reports, with their decimals.
const VIEW: [(Metric, usize); 4] = [
    (Metric::WallRecall, 3),
    (Metric::FreeAccuracy, 3),
    (Metric::Fitness, 4),
    (Metric::Coverage, 3),
];

/// `persistence.csv`, `persistence.md` and `persistence.png` in `dir`.
pub fn write_tables(
    config: &PersistenceConfig,
    seeds: &[u64],
    rows: &[UnitRow],
    base_rate: Option<f64>,
    dir: &Path,
) -> Result<()> {
    let csv = dir.join("persistence.csv");
    crate::support::io::write_atomic(&csv, &rows_csv(&csv, rows, &KEYS, |r| &r.row.metrics)?)?;
    let curves = curves(rows, base_rate);
    let title = format!(
        "Wall recall against iterations ({} seeds, mean ± 95 % CI)",
        seeds.len()
    );
    let axes = PlotAxes {
        title: &title,
        y_desc: "wall recall",
        y: (0.0, 1.0),
        log_x: true,
    };
    plot_curves(&curves, axes, &dir.join("persistence.png"))?;
    let md = markdown(config, seeds, rows, base_rate);
    crate::support::io::write_string(&dir.join("persistence.md"), &md)
}

/// The rows of one pose, as result rows tagged with their iterations.
fn at_pose(rows: &[UnitRow], pose: PoseSource) -> Vec<(usize, ResultRow)> {
    rows.iter()
        .filter(|r| r.regime.pose == pose)
        .map(|r| (r.regime.iterations, r.row.clone()))
        .collect()
}

/// The poses of the rows, in first-seen order.
fn poses(rows: &[UnitRow]) -> Vec<PoseSource> {
    first_seen(rows.iter().map(|r| r.regime.pose))
}

/// One curve per pose, prior and rule: wall recall against iterations.
fn curves(rows: &[UnitRow], base_rate: Option<f64>) -> Vec<Curve> {
    let mut out = Vec::new();
    for pose in poses(rows) {
        let tagged = at_pose(rows, pose);
        let flat: Vec<ResultRow> = tagged.iter().map(|t| t.1.clone()).collect();
        for prior in priors(&flat) {
            for m in methods(&flat) {
                let points = checkpoints(rows)
                    .into_iter()
                    .map(|it| {
                        let v: Vec<f64> = tagged
                            .iter()
                            .filter(|(i, r)| *i == it && r.method == m && r.prior == prior)
                            .filter_map(|(_, r)| r.get(Metric::WallRecall))
                            .collect();
                        ci_point(it as f64, &v)
                    })
                    .collect();
                out.push(Curve {
                    label: format!(
                        "{m}, {}, {} pose",
                        prior_text(prior, base_rate),
                        pose.name()
                    ),
                    dashed: prior == "paper",
                    panel: format!("{} pose", pose.name()),
                    points,
                });
            }
        }
    }
    out
}

/// `persistence.md`: per pose and prior, every rule's scores at every
/// checkpoint, and whether wall recall holds from 2000 iterations on.
fn markdown(
    config: &PersistenceConfig,
    seeds: &[u64],
    rows: &[UnitRow],
    base_rate: Option<f64>,
) -> String {
    let its = checkpoints(rows);
    let mut s = format!(
        "# Persistence: do the walls survive more readings?\n\n\
         Arena `{}`, one run per seed and pose source to {} iterations, re-calibrated every {} \
         iterations, every rule fused on the same readings under every prior and scored at \
         iterations {:?}; seeds {:?}. Mean ± 95 % CI over seeds. {}\n",
        config.arena,
        its.last().copied().unwrap_or(0),
        config.map.calibrate_every,
        its,
        seeds,
        super::report::PRIOR_NOTE,
    );
    let mut holds = Vec::new();
    for pose in poses(rows) {
        let tagged = at_pose(rows, pose);
        let flat: Vec<ResultRow> = tagged.iter().map(|t| t.1.clone()).collect();
        for prior in priors(&flat) {
            let mut headers = vec!["method", "iterations"];
            headers.extend(VIEW.iter().map(|(m, _)| m.column().header));
            let mut body = Vec::new();
            for m in methods(&flat) {
                for &it in &its {
                    let at: Vec<ResultRow> = tagged
                        .iter()
                        .filter(|(i, r)| *i == it && r.prior == prior)
                        .map(|t| t.1.clone())
                        .collect();
                    let mut line = vec![m.to_string(), it.to_string()];
                    line.extend(
                        VIEW.iter()
                            .map(|&(metric, d)| format_ci(&values_of(&at, m, metric), d)),
                    );
                    body.push(line);
                }
                if let Some(line) = hold(&tagged, m, prior, &its) {
                    holds.push(format!(
                        "{} pose, {}: {line}",
                        pose.name(),
                        prior_text(prior, base_rate)
                    ));
                }
            }
            s.push_str(&format!(
                "\n## {} pose, {}\n\n{}",
                pose.name(),
                prior_text(prior, base_rate),
                markdown_table(&headers, &body)
            ));
        }
    }
    s.push_str("\n## Does wall recall hold? (at the last checkpoint against 2000 iterations, mean over seeds)\n\n");
    for h in holds {
        s.push_str(&format!("- {h}\n"));
    }
    s
}

/// "method: 0.xxx at 2000 → 0.yyy at N (Δ ±d, holds|falls)", when both exist.
fn hold(tagged: &[(usize, ResultRow)], method: &str, prior: &str, its: &[usize]) -> Option<String> {
    let last = *its.last()?;
    let from = its.iter().copied().find(|&i| i >= 2000)?;
    let mean = |it: usize| {
        let v: Vec<f64> = tagged
            .iter()
            .filter(|(i, r)| *i == it && r.method == method && r.prior == prior)
            .filter_map(|(_, r)| r.get(Metric::WallRecall))
            .collect();
        mean_ci95(&v).0
    };
    let (a, b) = (mean(from), mean(last));
    let verdict = if b >= a - 0.02 { "holds" } else { "falls" };
    Some(format!(
        "{method}: wall recall {a:.3} at {from} → {b:.3} at {last} ({:+.3}, {verdict})",
        b - a
    ))
}
