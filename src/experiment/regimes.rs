//! Where, if anywhere, the rule matters: the paired comparison of Bayes, J2,
//! J5 and J6 under several sources of conflicting evidence — how often dead
//! reckoning is re-calibrated (every 50 / 250 iterations or never), how long
//! the robot maps (250 / 1000 / 4000 iterations) and, optionally, doubled
//! odometry slip. One sweep ([`super::sweep`]) over those axes.

use super::frontier::{marked_ci, methods, paired, values};
use super::report::{format_ci, markdown_table};
use super::sweep::{Axes, Regime, SweepRow};
use super::PairsConfig;
use crate::error::Result;
use crate::fusion::Rule;
use crate::mapping::MapConfig;
use crate::planning::Connectivity;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `experiments/regimes.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RegimesConfig {
    pub arena: String,
    pub model: Option<PathBuf>,
    pub dataset: Option<PathBuf>,
    /// The rules compared; the first is the baseline.
    pub rules: Vec<Rule>,
    /// The run axes (`calibrate_every`, `iterations`, `slip_scale`) and the base cost λ.
    #[serde(flatten)]
    pub axes: Axes,
    pub mu_floor: f64,
    pub connectivity: Connectivity,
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
            dataset: None,
            rules: crate::fusion::pinfo::DEFAULT_RULES.to_vec(),
            axes: Axes {
                calibrate_every: vec![50, 250, 0],
                iterations: vec![250, 1000, 4000],
                slip_scale: vec![1.0, 2.0],
                base_cost: vec![0.0],
            },
            mu_floor: 0.0,
            connectivity: Connectivity::Eight,
            map: t2.map,
            pairs: t2.pairs,
        }
    }
}

impl RegimesConfig {
    pub fn load(path: &Path) -> Result<RegimesConfig> {
        let cfg: RegimesConfig = crate::io::read_config(path, &RegimesConfig::default(), &[])?;
        cfg.validate().map_err(|e| e.in_file(path))?;
        Ok(cfg)
    }

    /// The regimes as a sweep.
    pub fn plan(&self) -> super::sweep::Plan {
        super::sweep::Plan {
            arena: self.arena.clone(),
            map: self.map.clone(),
            rules: self.rules.clone(),
            axes: self.axes.clone(),
            pairs: self.pairs.clone(),
            connectivity: self.connectivity,
            mu_floor: self.mu_floor,
        }
    }

    pub fn validate(&self) -> Result<()> {
        super::check_unique("rules", &self.rules, Rule::name)?;
        self.axes.validate()?;
        super::check_mu_floor(self.mu_floor)?;
        self.map.validate()?;
        self.pairs.validate()
    }
}

fn regime_name(r: &Regime) -> String {
    let cal = if r.calibrate_every == 0 {
        "never".to_string()
    } else {
        format!("every {}", r.calibrate_every)
    };
    format!(
        "calibration {cal}, {} iterations, slip × {}",
        r.iterations, r.slip_scale
    )
}

/// `regimes.md`: for every regime and λ, coverage and conflict share, and
/// the paired differences against the baseline (`*`: CI excludes 0).
pub fn markdown(config: &RegimesConfig, seeds: &[u64], rows: &[SweepRow]) -> String {
    let base = config.rules[0].name();
    let mut s = format!(
        "# Regimes: where the rule matters\n\n\
         Arena `{}`, seeds {:?}; every rule fuses the same readings of each run \
         (readings bounded to [{e}, 1 − {e}]; per-update clamp, an ablation: {}; route cost Σ (λ + μ), μ floor {}). For each regime: \
         coverage and conflict share (the same for every rule), then the per-seed paired \
         differences against {base} as mean ± 95 % CI, `*` where the CI excludes 0.\n\n",
        config.arena,
        seeds,
        super::report::clamp_text(config.map.clamp),
        config.mu_floor,
        e = crate::fusion::READING_EPSILON,
    );
    let headers = [
        "regime",
        "λ",
        "coverage",
        "conflict share",
        "method",
        "Δ Σ Len (m)",
        "Δ Σ α_d",
        "Δ fitness",
        "Δ a_O",
        "Δ fitness (observed)",
    ];
    let mut table = Vec::new();
    let mut regimes: Vec<(Regime, f64)> = Vec::new();
    for r in rows {
        let key = (r.regime(), r.base_cost);
        if !regimes.contains(&key) {
            regimes.push(key);
        }
    }
    for (regime, lambda) in &regimes {
        let at: Vec<SweepRow> = rows
            .iter()
            .filter(|r| r.regime() == *regime && r.base_cost == *lambda)
            .cloned()
            .collect();
        let cov = format_ci(&values(&at, &base, |r| r.coverage), 3);
        let conf = format_ci(&values(&at, &base, |r| r.conflict_share), 3);
        for m in methods(&at).into_iter().filter(|m| *m != base) {
            let d =
                |f: super::frontier::Metric, digits| marked_ci(&paired(&at, m, &base, f), digits);
            table.push(vec![
                regime_name(regime),
                format!("{lambda}"),
                cov.clone(),
                conf.clone(),
                format!("{m} − {base}"),
                d(|r| r.sum_len_m, 2),
                d(|r| r.sum_alpha_d, 1),
                d(|r| r.fitness, 4),
                d(|r| r.augmented_occupancy, 0),
                d(|r| r.fitness_observed, 4),
            ]);
        }
    }
    s.push_str(&markdown_table(&headers, &table));
    s
}
