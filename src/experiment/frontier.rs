//! The P^−q frontier: can the family `J(P) = P^−q` reach length–safety
//! trade-offs that Bayes, its named cousins (J2 = q 1, J5, J6) and the
//! standard remedy for correlated readings (tempered Bayes, log-odds × w)
//! cannot?
//!
//! Every rule is fused on the same robot runs (paired, one per seed), the
//! maps are scored (eqs. 34, 35 and the diagnostics) and planned on for each
//! base cost λ (route cost Σ (λ + μ); λ = 0 is eq. 27). One sweep
//! ([`super::engine`]) with a single regime.

use super::engine::{Axes, Keep, Settings};
use super::pairs::PairsConfig;
use super::report::{
    first_seen, format_ci, headers, markdown_table, marked_ci, methods, paired, prior_differences,
    prior_text, priors, values_of, with_prior, PRIOR_NOTE,
};
use super::row::{rows_csv, Key, Metric, ResultRow, UnitRow};
use crate::evaluation::drive::DriveConfig;
use crate::evaluation::stats::{excludes_zero, mean_ci95};
use crate::fusion::{PriorChoice, Rule};
use crate::mapping::config::MapConfig;
use crate::mapping::method::Method;
use crate::planning::astar::Connectivity;
use crate::planning::costmap::CostmapConfig;
use crate::planning::routes::PlannerKind;
use crate::plot::frontier::FrontierPoint;
use crate::support::error::{Error, Result};
use crate::support::table::Cell;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `experiments/frontier.toml`: the map keys of [`MapConfig`] at the top
/// level, beside the frontier's own.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrontierConfig {
    pub arena: String,
    pub model: Option<PathBuf>,
    /// The exponents q of `pow:q` (a log grid).
    pub q: Vec<f64>,
    /// Named rules at their own rows; the first is the baseline of the paired differences.
    pub rules: Vec<Method>,
    /// The priors every rule fuses under (`paper`, `model`, a probability).
    pub priors: Vec<PriorChoice>,
    /// Weights w of tempered Bayes (`tbayes:w`; w = 1 is Bayes itself).
    pub tbayes: Vec<f64>,
    /// Base costs λ of the route cost Σ (λ + μ); each gets its own tables.
    pub base_cost: Vec<f64>,
    /// Floor under μ when A* reads a map, the same for every rule.
    pub mu_floor: f64,
    pub connectivity: Connectivity,
    /// The planners every map is planned on: `paper` (eq. 27, the
    /// reproduction) and/or `costmap` (nav2's conventions, the body inflated).
    pub planners: Vec<PlannerKind>,
    /// The costmap planner's settings.
    pub costmap: CostmapConfig,
    /// How every found route is driven in the true arena.
    pub drive: DriveConfig,
    #[serde(flatten)]
    pub map: MapConfig,
    pub pairs: PairsConfig,
}

impl Default for FrontierConfig {
    fn default() -> Self {
        let t2 = super::table2::Table2Config::default();
        FrontierConfig {
            arena: t2.arena,
            model: None,
            q: vec![
                0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.5, 0.7, 1.5, 2.0, 3.0, 4.0,
            ],
            rules: crate::fusion::pinfo::DEFAULT_RULES
                .map(Method::from)
                .to_vec(),
            priors: t2.priors,
            tbayes: vec![0.5, 0.25, 0.1],
            base_cost: vec![0.0, 0.01],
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

impl FrontierConfig {
    /// Every rule of the sweep: the named rules, `pow:q`, then `tbayes:w`.
    pub fn all_rules(&self) -> Result<Vec<Method>> {
        let mut rules = self.rules.clone();
        for &q in &self.q {
            rules.push(
                Rule::parse(&format!("pow:{q}"))
                    .map_err(|e| Error::field("q", e.to_string()))?
                    .into(),
            );
        }
        for &w in &self.tbayes {
            rules.push(
                Rule::parse(&format!("tbayes:{w}"))
                    .map_err(|e| Error::field("tbayes", e.to_string()))?
                    .into(),
            );
        }
        Ok(rules)
    }

    /// The frontier as a sweep: one regime, every rule, each λ.
    pub fn settings(&self) -> Result<Settings> {
        if self.rules.first() != Some(&Method::Inverse(Rule::Bayes { prior: 0.5 })) {
            return Err(Error::field(
                "rules",
                "must start with `bayes`, the baseline",
            ));
        }
        Ok(Settings {
            arena: self.arena.clone(),
            map: self.map.clone(),
            rules: self.all_rules()?,
            priors: self.priors.clone(),
            axes: Axes::single(&self.map, self.base_cost.clone()),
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
        })
    }
}

/// The q of a rule on the frontier: q of `pow:q`, 1 for J2, 2 for J4, 1.1
/// for J3, 0 for Bayes (the q → 0 limit); none for J5, J6 and tempered Bayes.
pub fn q_of(rule: &Rule) -> Option<f64> {
    match *rule {
        Rule::Pow(q) => Some(q),
        Rule::J2 => Some(1.0),
        Rule::J3 => Some(1.1),
        Rule::J4 => Some(2.0),
        Rule::Bayes { prior: 0.5 } => Some(0.0),
        _ => None,
    }
}

/// The q of a method name, if it has one.
fn q_of_method(method: &str) -> Option<f64> {
    Rule::parse(method).ok().and_then(|r| q_of(&r))
}

/// `frontier.csv`: method, q, prior, seed, then every metric.
const KEYS: [Key<ResultRow>; 4] = [
    ("method", |r| Cell::Text(r.method.clone())),
    ("q", |r| {
        q_of_method(&r.method).map_or(Cell::Empty, Cell::Real)
    }),
    ("prior", |r| Cell::Text(r.prior.clone())),
    ("seed", |r| Cell::Count(r.seed)),
];

/// The quantities the frontier's tables report, with their decimals.
const VIEW: [(Metric, usize); 7] = [
    (Metric::SumLen, 2),
    (Metric::SumAlphaD, 1),
    (Metric::Fitness, 4),
    (Metric::AugmentedOccupancy, 0),
    (Metric::FitnessObserved, 4),
    (Metric::CrossEntropy, 4),
    (Metric::RoutesThroughObstacles, 2),
];

/// The rows of one planner and λ.
fn at_lambda(rows: &[UnitRow], planner: &str, lambda: f64) -> Vec<ResultRow> {
    rows.iter()
        .filter(|r| r.base_cost == lambda && r.row.planner == planner)
        .map(|r| r.row.clone())
        .collect()
}

/// The (planner, λ) groups of the rows, in first-seen order: the paper
/// planner once per λ, the costmap planner once.
fn route_groups(rows: &[UnitRow]) -> Vec<(&str, f64)> {
    first_seen(rows.iter().map(|r| (r.row.planner.as_str(), r.base_cost)))
}

/// A group's heading: its λ for the paper planner, else the planner.
fn group_text(planner: &str, lambda: f64) -> String {
    if planner == "paper" {
        format!(
            "λ = {lambda} (route cost Σ (λ + μ){})",
            if lambda == 0.0 {
                ", the paper's eq. 27"
            } else {
                ""
            }
        )
    } else {
        format!("the {planner} planner")
    }
}

/// Per planner and λ: `frontier.csv` (every prior) and one `frontier.png`
/// per prior (the first `frontier.png`, the others `frontier-<prior>.png`),
/// the first group in `dir`, the paper planner's other λ in
/// `dir/lambda-<λ>/`, the costmap planner in `dir/costmap/`; then
/// `frontier.md` in `dir`.
pub fn write_tables(
    config: &FrontierConfig,
    seeds: &[u64],
    rows: &[UnitRow],
    base_rate: Option<f64>,
    dir: &Path,
) -> Result<()> {
    for (k, (planner, lambda)) in route_groups(rows).into_iter().enumerate() {
        let at = at_lambda(rows, planner, lambda);
        let sub = match (k, planner) {
            (0, _) => dir.to_path_buf(),
            (_, "paper") => dir.join(format!("lambda-{lambda}")),
            _ => dir.join(planner),
        };
        let csv = sub.join("frontier.csv");
        crate::support::io::write_atomic(&csv, &rows_csv(&csv, &at, &KEYS, |r| &r.metrics)?)?;
        for (j, prior) in priors(&at).into_iter().enumerate() {
            let title = format!(
                "P^-q frontier, {}, {} ({} seeds, mean ± 95 % CI)",
                group_text(planner, lambda),
                prior_text(prior, base_rate),
                seeds.len()
            );
            let png = if j == 0 {
                "frontier.png".to_string()
            } else {
                format!("frontier-{prior}.png")
            };
            let pts = points(&with_prior(&at, prior));
            crate::plot::frontier::plot_frontier(&pts, &title, &sub.join(png))?;
        }
    }
    let md = markdown(config, seeds, rows, base_rate);
    crate::support::io::write_string(&dir.join("frontier.md"), &md)
}

/// Every rule's mean and CI of the plotted metrics.
fn points(rows: &[ResultRow]) -> Vec<FrontierPoint> {
    methods(rows)
        .into_iter()
        .filter_map(|m| {
            let ci = |metric| mean_ci95(&values_of(rows, m, metric));
            Some(FrontierPoint {
                method: m.to_string(),
                rule: Rule::parse(m).ok()?,
                q: q_of_method(m),
                len: ci(Metric::SumLen),
                alpha: ci(Metric::SumAlphaD),
                fitness: ci(Metric::Fitness),
                augmented_occupancy: ci(Metric::AugmentedOccupancy),
            })
        })
        .collect()
}

/// `frontier.md`: per λ and prior, mean ± 95 % CI of every rule and the
/// paired differences against Bayes (`*`: beyond the seed-to-seed noise),
/// then the paired differences between the priors.
fn markdown(
    config: &FrontierConfig,
    seeds: &[u64],
    rows: &[UnitRow],
    base_rate: Option<f64>,
) -> String {
    let base = config.rules[0].name();
    let mut s = format!(
        "# The P^−q frontier\n\n\
         Arena `{}`, {} sensing iterations, re-calibrated every {} iterations, {} A* routes \
         ({}-connected, μ floor {}), seeds {:?}. Every rule fuses the same readings \
         (readings bounded to [{e}, 1 − {e}]; per-update clamp, an ablation: {}). \
         Mean ± 95 % CI over seeds; paired differences against {base} are per seed, `*` marks \
         the ones whose CI excludes 0. {PRIOR_NOTE}\n",
        config.arena,
        config.map.iterations,
        config.map.calibrate_every,
        config.pairs.count,
        config.connectivity,
        config.mu_floor,
        seeds,
        super::report::clamp_text(config.map.clamp),
        e = crate::fusion::READING_EPSILON,
    );
    let headers = headers(&["method", "q"], &VIEW);
    let q_text = |m: &str| q_of_method(m).map_or("–".to_string(), |q| format!("{q}"));
    for (planner, lambda) in route_groups(rows) {
        let all = at_lambda(rows, planner, lambda);
        let group = group_text(planner, lambda);
        for prior in priors(&all) {
            let at = with_prior(&all, prior);
            let summary: Vec<Vec<String>> = methods(&at)
                .iter()
                .map(|m| {
                    let mut row = vec![m.to_string(), q_text(m)];
                    row.extend(
                        VIEW.iter()
                            .map(|&(metric, d)| format_ci(&values_of(&at, m, metric), d)),
                    );
                    row
                })
                .collect();
            let diffs: Vec<Vec<String>> = methods(&at)
                .iter()
                .filter(|m| **m != base)
                .map(|m| {
                    let mut row = vec![format!("{m} − {base}"), q_text(m)];
                    row.extend(
                        VIEW.iter()
                            .map(|&(metric, d)| marked_ci(&paired(&at, m, &base, metric), d)),
                    );
                    row
                })
                .collect();
            s.push_str(&format!(
            "\n## {group}, {}\n\n### Mean ± 95 % CI\n\n{}\n### Paired differences against {base}\n\n{}",
            prior_text(prior, base_rate),
            markdown_table(&headers, &summary),
            markdown_table(&headers, &diffs),
        ));
            s.push_str(&verdicts(&at, &base));
            s.push_str(&format!(
                "\n### Routes judged in the true arena and driven (per {} pairs)\n\n{}",
                config.pairs.count,
                super::report::routes_table(&at)
            ));
        }
        if priors(&all).len() > 1 {
            let mut view = VIEW.to_vec();
            view.extend([(Metric::WallRecall, 3), (Metric::FreeAccuracy, 3)]);
            s.push_str(&format!(
                "\n## {group}: between the priors (same readings per seed)\n\n{}",
                prior_differences(&all, &view)
            ));
        }
    }
    s
}

/// Which rules beat the baseline on both route axes.
fn verdicts(rows: &[ResultRow], base: &str) -> String {
    let mut better = Vec::new();
    let mut lines = String::from("\n### Reading\n\n");
    for m in methods(rows).into_iter().filter(|m| *m != base) {
        let len = paired(rows, m, base, Metric::SumLen);
        let alpha = paired(rows, m, base, Metric::SumAlphaD);
        let (dl, da) = (mean_ci95(&len).0, mean_ci95(&alpha).0);
        if excludes_zero(&alpha) && da < 0.0 && !(excludes_zero(&len) && dl > 0.0) {
            better.push(format!("{m} (Σ α_d {da:+.1}, Σ Len {dl:+.2} m)"));
        }
    }
    if better.is_empty() {
        lines.push_str(&format!(
            "- No rule has routes safer than {base} beyond noise without longer routes.\n"
        ));
    } else {
        lines.push_str(&format!(
            "- Safer than {base} beyond noise, routes not longer beyond noise: {}.\n",
            better.join(", ")
        ));
    }
    lines
}
