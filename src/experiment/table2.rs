//! Table 2 (Sec. 4): the Khepera maps the test arena with the neural inverse
//! sensor model; the maps of each fusion rule are compared by fitness
//! (eq. 34), augmented occupancy (eq. 35) and 30 A* routes (Σ Len, Σ α_d,
//! eq. 36). For each seed the robot's run — and so every reading and local
//! map — is the same for all rules: only the fusion differs.

use super::report::{
    diagnostics_table, markdown_table, means, ordering, paired_rows, significant_vs, summary_rows,
    COLUMNS, PAPER_TABLE2,
};
use super::sweep::{execute, Axes, Keep, Plan, Shard, SweepOutput, SweepRow};
use super::{check_unique, Pair, PairsConfig, ResultRow};
use crate::arena::Arena;
use crate::error::Result;
use crate::fusion::Rule;
use crate::mapping::{InverseModel, MapConfig, PoseSource};
use crate::metrics::{score_map, MapScores};
use crate::planning::Connectivity;
use crate::progress::Progress;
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
    /// Dataset the default model is trained on; `None`: the built-in default.
    pub dataset: Option<PathBuf>,
    /// Fusion rules to compare; the first is the baseline of the paired differences.
    pub rules: Vec<Rule>,
    /// A* neighbourhood.
    pub connectivity: Connectivity,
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
            dataset: None,
            rules: crate::fusion::pinfo::DEFAULT_RULES.to_vec(),
            connectivity: Connectivity::Eight,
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
    /// Reads a config file over the defaults and checks every field; errors
    /// name the file, the line and the key.
    pub fn load(path: &Path) -> Result<Table2Config> {
        let cfg: Table2Config = crate::io::read_config(path, &Table2Config::default(), &[])?;
        cfg.validate().map_err(|e| e.in_file(path))?;
        Ok(cfg)
    }

    /// Checks every setting; errors name the field.
    pub fn validate(&self) -> Result<()> {
        check_unique("rules", &self.rules, Rule::name)?;
        self.plan().axes.validate()?;
        super::check_mu_floor(self.mu_floor)?;
        self.map.validate()?;
        self.pairs.validate()
    }

    /// The experiment as a sweep: one regime, one λ.
    pub fn plan(&self) -> Plan {
        Plan {
            arena: self.arena.clone(),
            map: self.map.clone(),
            rules: self.rules.clone(),
            axes: Axes::single(&self.map, self.base_cost),
            pairs: self.pairs.clone(),
            connectivity: self.connectivity,
            mu_floor: self.mu_floor,
        }
    }
}

/// What [`report`] produced.
#[derive(Clone, Debug)]
pub struct Table2Report {
    /// One row per seed and rule (seed-major), as in `table2.csv`.
    pub rows: Vec<ResultRow>,
    /// The uninformed map's (all 1/2) scores.
    pub uninformed: MapScores,
    /// The text of `table2.md`.
    pub markdown: String,
}

/// Runs the experiment (the units of `shard`, all if `None`) for `seeds`
/// with `model`, keeping every map (for `maps/<method>-seed<k>.csv`).
pub fn run<M: InverseModel + Sync>(
    config: &Table2Config,
    model: &M,
    seeds: &[u64],
    shard: Option<Shard>,
    threads: Option<usize>,
    progress: &(dyn Progress + Sync),
) -> Result<(SweepOutput, Vec<Pair>)> {
    config.validate()?;
    execute(
        &config.plan(),
        model,
        seeds,
        shard,
        threads,
        Keep::All,
        progress,
    )
}

/// The tables of the sweep rows of a whole run (or of merged shards).
pub fn report(config: &Table2Config, seeds: &[u64], rows: &[SweepRow]) -> Result<Table2Report> {
    let arena = Arena::load(&config.arena)?;
    let spec = config.map.grid_spec(&arena)?;
    let uninformed = score_map(
        &crate::grid::Grid::filled(spec, 0.5),
        &arena.ideal_map(spec),
    )?;
    let rows: Vec<ResultRow> = rows.iter().map(SweepRow::result_row).collect();
    let markdown = markdown(config, seeds, &rows, config.pairs.count, &uninformed);
    Ok(Table2Report {
        rows,
        uninformed,
        markdown,
    })
}

/// Decimals of Σ Len, Σ α_d, fitness and a_O in `table2.md`.
const DIGITS: [usize; 4] = [2, 1, 4, 0];

fn markdown(
    config: &Table2Config,
    seeds: &[u64],
    rows: &[ResultRow],
    n_pairs: usize,
    uninformed: &MapScores,
) -> String {
    let headers = ["method", "Σ Len (m)", "Σ α_d", "fitness", "a_O"];
    let mut ours = summary_rows(rows, DIGITS);
    ours.push(vec![
        "uninformed (all 1/2)".into(),
        "–".into(),
        "–".into(),
        format!("{:.4}", uninformed.fitness),
        format!("{:.0}", uninformed.augmented_occupancy),
    ]);
    let base = rows.first().map_or("", |r| r.method.as_str());
    let paper: Vec<Vec<String>> = PAPER_TABLE2
        .iter()
        .map(|p| {
            vec![
                p.title.into(),
                format!("{:.1} m", p.sum_len_m.unwrap_or(f64::NAN)),
                format!("{:.0}", p.sum_alpha_d.unwrap_or(f64::NAN)),
                format!("{:.4}", p.fitness),
                format!("{:.0}", p.augmented_occupancy),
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
    for (note, column) in notes.iter().zip(&COLUMNS) {
        let line = note
            .replace("{u}", &format!("{:.4}", uninformed.fitness))
            .replacen("{}", &ordering(&means(rows, column), true), 1)
            .replacen("{}", &significant_vs(rows, base, column), 1);
        orderings.push_str(&format!("- {line}\n"));
    }
    format!(
        "# Table 2: Khepera IR maps under each fusion rule\n\n\
         Arena `{}`, {} sensing iterations, {} m cells, pose from {}, re-calibrated every {} iterations, \
         {} A* routes ({}-connected, route cost Σ (λ + μ) with λ = {}, μ floor {}), seeds {:?}. \
         Readings bounded to [{e}, 1 − {e}]; per-update clamp, an ablation: {}. \
         Mean ± 95 % confidence interval over seeds (Student's t).\n\n\
         ## Ours\n\n{}\n\
         ## Paired differences (same robot run per seed, only the fusion differs)\n\n{}\n\
         ## Diagnostics (what the scores rest on; coverage, updates and conflicts are the same for every rule)\n\n{}\n\
         ## The paper's Table 2 (real Khepera, different arena; for orientation only)\n\n{}\n\
         ## What the orderings show\n\n{orderings}",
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
        markdown_table(&headers, &ours),
        markdown_table(&headers, &paired_rows(rows, base, DIGITS)),
        diagnostics_table(rows),
        markdown_table(&headers, &paper),
        e = crate::fusion::READING_EPSILON,
    )
}
