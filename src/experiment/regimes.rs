//! Where, if anywhere, the rule matters: the paired comparison of Bayes, J2,
//! J5 and J6 under several sources of conflicting evidence — how often dead
//! reckoning is re-calibrated (every 50 / 250 iterations or never), how long
//! the robot maps (250 / 1000 / 4000 iterations) and, optionally, doubled
//! odometry slip. One sweep ([`super::engine`]) over those axes.

use super::engine::{Axes, Keep, Settings};
use super::pairs::PairsConfig;
use super::report::{
    first_seen, format_ci, markdown_table, marked_ci, methods, paired, paired_priors, prior_text,
    priors, values_of, with_prior, PRIOR_NOTE,
};
use super::row::{unit_csv, Metric, Regime, ResultRow, UnitRow};
use crate::evaluation::drive::DriveConfig;
use crate::fusion::PriorChoice;
use crate::mapping::config::{ExplorePolicy, MapConfig, PoseSource};
use crate::mapping::method::Method;
use crate::planning::astar::Connectivity;
use crate::planning::costmap::CostmapConfig;
use crate::planning::routes::PlannerKind;
use crate::support::error::Result;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `experiments/regimes.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegimesConfig {
    pub arena: String,
    pub model: Option<PathBuf>,
    /// The rules compared; the first is the baseline.
    pub rules: Vec<Method>,
    /// The priors every rule fuses under (`paper`, `model`, a probability).
    pub priors: Vec<PriorChoice>,
    /// The run axes (`calibrate_every`, `iterations`, `slip_scale`) and the base cost λ.
    #[serde(flatten)]
    pub axes: Axes,
    pub mu_floor: f64,
    pub connectivity: Connectivity,
    /// The planners every map is planned on: `paper` (eq. 27, the
    /// reproduction) and/or `costmap` (nav2's conventions, the body inflated).
    pub planners: Vec<PlannerKind>,
    /// The costmap planner's settings.
    pub costmap: CostmapConfig,
    /// How every found route is driven in the true arena.
    pub drive: DriveConfig,
    /// Everything else of a mapping run (resolution, pose source, clamp, …).
    pub map: MapConfig,
    pub pairs: PairsConfig,
}

impl Default for RegimesConfig {
    fn default() -> Self {
        let t2 = super::table2::Table2Config::default();
        RegimesConfig {
            arena: t2.arena,
            model: None,
            rules: crate::fusion::pinfo::DEFAULT_RULES
                .map(Method::from)
                .to_vec(),
            priors: t2.priors,
            axes: Axes {
                calibrate_every: vec![50, 250, 0],
                iterations: vec![250, 1000, 4000],
                slip_scale: vec![1.0, 2.0],
                pose: vec![PoseSource::Odometry],
                explore: vec![ExplorePolicy::Braitenberg],
                base_cost: vec![0.0],
            },
            mu_floor: 0.0,
            connectivity: Connectivity::Eight,
            planners: vec![PlannerKind::Paper],
            costmap: CostmapConfig::default(),
            drive: DriveConfig::default(),
            map: t2.map,
            pairs: t2.pairs,
        }
    }
}

impl RegimesConfig {
    /// The regimes as a sweep.
    pub fn settings(&self) -> Settings {
        Settings {
            arena: self.arena.clone(),
            map: self.map.clone(),
            rules: self.rules.clone(),
            priors: self.priors.clone(),
            axes: self.axes.clone(),
            pairs: self.pairs.clone(),
            connectivity: self.connectivity,
            mu_floor: self.mu_floor,
            planners: self.planners.clone(),
            costmap: self.costmap,
            drive: self.drive,
            routes: true,
            checkpoints: false,
            coverage_every: 0,
            keep: Keep::None,
        }
    }
}

fn regime_name(r: &Regime) -> String {
    let cal = if r.calibrate_every == 0 {
        "never".to_string()
    } else {
        format!("every {}", r.calibrate_every)
    };
    format!(
        "calibration {cal}, {} iterations, slip × {}, {} pose, {} exploration",
        r.iterations,
        r.slip_scale,
        r.pose.name(),
        r.explore.name()
    )
}

/// `regimes.csv` (every row, with its unit, regime and λ) and `regimes.md` in `dir`.
pub fn write_tables(
    config: &RegimesConfig,
    seeds: &[u64],
    rows: &[UnitRow],
    base_rate: Option<f64>,
    dir: &Path,
) -> Result<()> {
    let csv = dir.join("regimes.csv");
    crate::support::io::write_atomic(&csv, &unit_csv(&csv, rows)?)?;
    let md = markdown(config, seeds, rows, base_rate);
    crate::support::io::write_string(&dir.join("regimes.md"), &md)
}

/// The differences `regimes.md` reports, with their decimals.
const DELTAS: [(Metric, usize); 9] = [
    (Metric::SumLen, 2),
    (Metric::SumAlphaD, 1),
    (Metric::Collide, 1),
    (Metric::Arrived, 1),
    (Metric::Fitness, 4),
    (Metric::AugmentedOccupancy, 0),
    (Metric::FitnessObserved, 4),
    (Metric::WallRecall, 3),
    (Metric::FreeAccuracy, 3),
];

/// `regimes.md`: for every regime, λ and prior, coverage and conflict
/// share, and the paired differences against the baseline (`*`: CI
/// excludes 0); then, per regime, the differences between the priors.
fn markdown(
    config: &RegimesConfig,
    seeds: &[u64],
    rows: &[UnitRow],
    base_rate: Option<f64>,
) -> String {
    let base = config.rules[0].name();
    let mut s = format!(
        "# Regimes: where the rule matters\n\n\
         Arena `{}`, seeds {:?}; every rule fuses the same readings of each run \
         (readings bounded to [{e}, 1 − {e}]; per-update clamp, an ablation: {}; route cost Σ (λ + μ), μ floor {}). For each regime: \
         coverage and conflict share (the same for every inverse rule), then the per-seed paired \
         differences against {base} as mean ± 95 % CI, `*` where the CI excludes 0. {PRIOR_NOTE}\n\n",
        config.arena,
        seeds,
        super::report::clamp_text(config.map.clamp),
        config.mu_floor,
        e = crate::fusion::READING_EPSILON,
    );
    let mut headers = vec![
        "regime",
        "λ or planner",
        "prior",
        Metric::Coverage.column().header,
        Metric::ConflictShare.column().header,
        "method",
    ];
    let delta_headers: Vec<String> = DELTAS
        .iter()
        .map(|(m, _)| format!("Δ {}", m.column().header))
        .collect();
    headers.extend(delta_headers.iter().map(String::as_str));
    let mut table = Vec::new();
    let mut between = Vec::new();
    let regimes = first_seen(
        rows.iter()
            .map(|r| (r.regime, r.base_cost, r.row.planner.as_str())),
    );
    for (regime, lambda, planner) in &regimes {
        // The paper planner by its λ, the costmap planner by name.
        let route_cost = if *planner == "paper" {
            format!("{lambda}")
        } else {
            planner.to_string()
        };
        let all: Vec<ResultRow> = rows
            .iter()
            .filter(|r| r.regime == *regime && r.base_cost == *lambda && r.row.planner == *planner)
            .map(|r| r.row.clone())
            .collect();
        let ps = priors(&all);
        for prior in &ps {
            let at = with_prior(&all, prior);
            let cov = format_ci(&values_of(&at, &base, Metric::Coverage), 3);
            let conf = format_ci(&values_of(&at, &base, Metric::ConflictShare), 3);
            for m in methods(&at).into_iter().filter(|m| *m != base) {
                let mut line = vec![
                    regime_name(regime),
                    route_cost.clone(),
                    prior.to_string(),
                    cov.clone(),
                    conf.clone(),
                    format!("{m} − {base}"),
                ];
                line.extend(
                    DELTAS
                        .iter()
                        .map(|&(metric, d)| marked_ci(&paired(&at, m, &base, metric), d)),
                );
                table.push(line);
            }
        }
        if let Some((first, others)) = ps.split_first() {
            for other in others {
                for m in methods(&all) {
                    let mut line = vec![
                        regime_name(regime),
                        route_cost.clone(),
                        format!("{m}: {other} − {first}"),
                    ];
                    line.extend(DELTAS.iter().map(|&(metric, d)| {
                        marked_ci(&paired_priors(&all, m, first, other, metric), d)
                    }));
                    between.push(line);
                }
            }
        }
    }
    s.push_str(&markdown_table(&headers, &table));
    if !between.is_empty() {
        let mut h = vec!["regime", "λ or planner", "method"];
        h.extend(delta_headers.iter().map(String::as_str));
        s.push_str(&format!(
            "\n## Between the priors ({}; same readings per seed)\n\n{}",
            ps_text(rows, base_rate),
            markdown_table(&h, &between)
        ));
    }
    s
}

/// The priors of the rows, named.
fn ps_text(rows: &[UnitRow], base_rate: Option<f64>) -> String {
    let all: Vec<ResultRow> = rows.iter().map(|r| r.row.clone()).collect();
    priors(&all)
        .iter()
        .map(|p| format!("{p}: {}", prior_text(p, base_rate)))
        .collect::<Vec<_>>()
        .join("; ")
}
