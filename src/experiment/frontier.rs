//! The P^−q frontier: can the family `J(P) = P^−q` reach length–safety
//! trade-offs that Bayes, its named cousins (J2 = q 1, J5, J6) and the
//! standard remedy for correlated readings (tempered Bayes, log-odds × w)
//! cannot?
//!
//! Every rule is fused on the same robot runs (paired, one per seed), the
//! maps are scored (eqs. 34, 35 and the diagnostics) and planned on for each
//! base cost λ (route cost Σ (λ + μ); λ = 0 is eq. 27). One sweep
//! ([`super::sweep`]) with a single regime.

use super::report::{format_ci, markdown_table, mean_ci95};
use super::sweep::{Axes, SweepRow};
use super::PairsConfig;
use crate::error::{Error, Result};
use crate::fusion::Rule;
use crate::mapping::MapConfig;
use crate::planning::Connectivity;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `experiments/frontier.toml`: the map keys of [`MapConfig`] at the top
/// level, beside the frontier's own.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrontierConfig {
    pub arena: String,
    pub model: Option<PathBuf>,
    pub dataset: Option<PathBuf>,
    /// The exponents q of `pow:q` (a log grid).
    pub q: Vec<f64>,
    /// Named rules at their own rows; the first is the baseline of the paired differences.
    pub rules: Vec<Rule>,
    /// Weights w of tempered Bayes (`tbayes:w`; w = 1 is Bayes itself).
    pub tbayes: Vec<f64>,
    /// Base costs λ of the route cost Σ (λ + μ); each gets its own tables.
    pub base_cost: Vec<f64>,
    /// Floor under μ when A* reads a map, the same for every rule.
    pub mu_floor: f64,
    pub connectivity: Connectivity,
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
            dataset: None,
            q: vec![
                0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.5, 0.7, 1.5, 2.0, 3.0, 4.0,
            ],
            rules: crate::fusion::pinfo::DEFAULT_RULES.to_vec(),
            tbayes: vec![0.5, 0.25, 0.1],
            base_cost: vec![0.0, 0.01],
            mu_floor: 0.0,
            connectivity: Connectivity::Eight,
            map: t2.map,
            pairs: t2.pairs,
        }
    }
}

impl FrontierConfig {
    pub fn load(path: &Path) -> Result<FrontierConfig> {
        let cfg: FrontierConfig = crate::io::read_config(path, &FrontierConfig::default(), &[])?;
        cfg.validate().map_err(|e| e.in_file(path))?;
        Ok(cfg)
    }

    /// Every rule of the sweep: the named rules, `pow:q`, then `tbayes:w`.
    pub fn all_rules(&self) -> Result<Vec<Rule>> {
        let mut rules = self.rules.clone();
        for &q in &self.q {
            rules.push(
                Rule::parse(&format!("pow:{q}")).map_err(|e| Error::field("q", e.to_string()))?,
            );
        }
        for &w in &self.tbayes {
            rules.push(
                Rule::parse(&format!("tbayes:{w}"))
                    .map_err(|e| Error::field("tbayes", e.to_string()))?,
            );
        }
        super::check_unique("rules", &rules, Rule::name)?;
        Ok(rules)
    }

    /// The frontier as a sweep: one regime, every rule, each λ.
    pub fn plan(&self) -> Result<super::sweep::Plan> {
        Ok(super::sweep::Plan {
            arena: self.arena.clone(),
            map: self.map.clone(),
            rules: self.all_rules()?,
            axes: self.axes(),
            pairs: self.pairs.clone(),
            connectivity: self.connectivity,
            mu_floor: self.mu_floor,
        })
    }

    pub fn axes(&self) -> Axes {
        Axes {
            base_cost: self.base_cost.clone(),
            ..Axes::single(&self.map, 0.0)
        }
    }

    pub fn validate(&self) -> Result<()> {
        if self.rules.first() != Some(&Rule::Bayes { prior: 0.5 }) {
            return Err(Error::field(
                "rules",
                "must start with `bayes`, the baseline",
            ));
        }
        self.all_rules()?;
        self.axes().validate()?;
        super::check_mu_floor(self.mu_floor)?;
        self.map.validate()?;
        self.pairs.validate()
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

/// One row of `frontier.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrontierRow {
    pub method: String,
    pub q: Option<f64>,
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

impl FrontierRow {
    pub fn of(r: &SweepRow) -> Result<FrontierRow> {
        let rule = Rule::parse(&r.method).map_err(|e| Error::invalid(e.to_string()))?;
        Ok(FrontierRow {
            method: r.method.clone(),
            q: q_of(&rule),
            seed: r.seed,
            sum_len_m: r.sum_len_m,
            sum_alpha_d: r.sum_alpha_d,
            fitness: r.fitness,
            augmented_occupancy: r.augmented_occupancy,
            coverage: r.coverage,
            updates_median: r.updates_median,
            conflict_share: r.conflict_share,
            fitness_observed: r.fitness_observed,
            cross_entropy: r.cross_entropy,
            routes_through_obstacles: r.routes_through_obstacles,
            route_unobserved_share: r.route_unobserved_share,
        })
    }
}

/// One number of a row.
pub type Metric = fn(&SweepRow) -> f64;

/// The quantities the frontier reports: header, digits, value.
pub const METRICS: [(&str, usize, Metric); 7] = [
    ("Σ Len (m)", 2, |r| r.sum_len_m),
    ("Σ α_d", 1, |r| r.sum_alpha_d),
    ("fitness", 4, |r| r.fitness),
    ("a_O", 0, |r| r.augmented_occupancy),
    ("fitness (observed)", 4, |r| r.fitness_observed),
    ("cross-entropy", 4, |r| r.cross_entropy),
    ("routes through obstacles", 2, |r| {
        r.routes_through_obstacles as f64
    }),
];

/// The methods of `rows`, in first-seen order.
pub fn methods(rows: &[SweepRow]) -> Vec<&str> {
    let mut out: Vec<&str> = Vec::new();
    for r in rows {
        if !out.contains(&r.method.as_str()) {
            out.push(&r.method);
        }
    }
    out
}

/// Values of `f` for `method`, in row (seed) order.
pub fn values(rows: &[SweepRow], method: &str, f: Metric) -> Vec<f64> {
    rows.iter().filter(|r| r.method == method).map(f).collect()
}

/// Per-seed differences method − baseline of `f` (same unit, same λ).
pub fn paired(rows: &[SweepRow], method: &str, baseline: &str, f: Metric) -> Vec<f64> {
    rows.iter()
        .filter(|r| r.method == method)
        .filter_map(|r| {
            let b = rows
                .iter()
                .find(|x| x.method == baseline && x.unit == r.unit && x.base_cost == r.base_cost)?;
            Some(f(r) - f(b))
        })
        .collect()
}

/// "mean ± ci", with `*` when the 95 % CI excludes 0.
pub fn marked_ci(d: &[f64], digits: usize) -> String {
    let (m, h) = mean_ci95(d);
    let star = if h.is_finite() && m.abs() > h {
        " *"
    } else {
        ""
    };
    format!("{}{star}", format_ci(d, digits))
}

/// `frontier.md`: per λ, mean ± 95 % CI of every rule and the paired
/// differences against Bayes (`*`: beyond the seed-to-seed noise).
pub fn markdown(config: &FrontierConfig, seeds: &[u64], rows: &[SweepRow]) -> String {
    let base = config.rules[0].name();
    let mut s = format!(
        "# The P^−q frontier\n\n\
         Arena `{}`, {} sensing iterations, re-calibrated every {} iterations, {} A* routes \
         ({}-connected, μ floor {}), seeds {:?}. Every rule fuses the same readings \
         (readings bounded to [{e}, 1 − {e}]; per-update clamp, an ablation: {}). \
         Mean ± 95 % CI over seeds; paired differences against {base} are per seed, `*` marks \
         the ones whose CI excludes 0.\n",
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
    let mut headers = vec!["method", "q"];
    headers.extend(METRICS.iter().map(|m| m.0));
    for &lambda in &config.base_cost {
        let at: Vec<SweepRow> = rows
            .iter()
            .filter(|r| r.base_cost == lambda)
            .cloned()
            .collect();
        let q_text = |m: &str| {
            Rule::parse(m)
                .ok()
                .and_then(|r| q_of(&r))
                .map_or("–".to_string(), |q| format!("{q}"))
        };
        let summary: Vec<Vec<String>> = methods(&at)
            .iter()
            .map(|m| {
                let mut row = vec![m.to_string(), q_text(m)];
                row.extend(
                    METRICS
                        .iter()
                        .map(|(_, d, f)| format_ci(&values(&at, m, *f), *d)),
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
                    METRICS
                        .iter()
                        .map(|(_, d, f)| marked_ci(&paired(&at, m, &base, *f), *d)),
                );
                row
            })
            .collect();
        s.push_str(&format!(
            "\n## λ = {lambda} (route cost Σ (λ + μ){})\n\n### Mean ± 95 % CI\n\n{}\n### Paired differences against {base}\n\n{}",
            if lambda == 0.0 { ", the paper's eq. 27" } else { "" },
            markdown_table(&headers, &summary),
            markdown_table(&headers, &diffs),
        ));
        s.push_str(&verdicts(&at, &base));
    }
    s
}

/// Which rules beat the baseline on both route axes, and whether tempered
/// Bayes reaches the same trade-offs.
fn verdicts(rows: &[SweepRow], base: &str) -> String {
    let mut better = Vec::new();
    let mut lines = String::from("\n### Reading\n\n");
    for m in methods(rows).into_iter().filter(|m| *m != base) {
        let (dl, hl) = mean_ci95(&paired(rows, m, base, |r| r.sum_len_m));
        let (da, ha) = mean_ci95(&paired(rows, m, base, |r| r.sum_alpha_d));
        let sig = |d: f64, h: f64| h.is_finite() && d.abs() > h;
        if sig(da, ha) && da < 0.0 && !(sig(dl, hl) && dl > 0.0) {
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

/// The frontier rows as CSV bytes (`frontier.csv`).
pub fn frontier_csv(path: &Path, rows: &[SweepRow]) -> Result<Vec<u8>> {
    let rows = rows
        .iter()
        .map(FrontierRow::of)
        .collect::<Result<Vec<_>>>()?;
    super::report::rows_csv(path, &rows)
}
