//! `irmodel experiment table1|table2|frontier|regimes|merge`: runs an
//! experiment and writes its tables, maps and plots into `--out`. Table 1
//! is the sonar lab; the Khepera experiments (table2, frontier, regimes)
//! are each a config over one sweep engine ([`crate::experiment::sweep`]).
//! `--shard I/N` runs a share of their robot runs and leaves
//! `shards/shard-I-of-N.csv`; `experiment merge` puts the shards together
//! and writes the same tables as an unsharded run.

use super::{mapping_model, Bar};
use crate::arena::Arena;
use crate::error::{Error, Result};
use crate::experiment::frontier::{self, FrontierConfig};
use crate::experiment::regimes::{self, RegimesConfig};
use crate::experiment::report::rows_csv;
use crate::experiment::sweep::{
    self, merge_rows, read_rows_csv, units, KeptMap, Plan, Shard, SweepOutput, SweepRow,
};
use crate::experiment::table1::{run_table1, Table1Config};
use crate::experiment::table2::{self, Table2Config};
use crate::plot::map::{cells_to_world, plot_map, Overlay};
use crate::limits::{self, Quantity, Size};
use crate::plot::PALETTE;
use crate::staged::StagedDir;
use clap::{Args, Subcommand};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Subcommand)]
pub enum ExperimentCommand {
    /// Table 1: seven fusion methods on a simulated 15 m × 20 m laboratory mapped by 8 sonars.
    Table1(RunArgs),
    /// Table 2: Bayes, J2, J5, J6 maps of the Khepera, fitness, a_O and 30 A* routes.
    Table2(SweepArgs),
    /// The P^-q frontier: pow:Q over a log grid, Bayes, J2, J5, J6 and tempered Bayes, paired.
    Frontier(SweepArgs),
    /// Bayes, J2, J5, J6 paired under calibration × iterations (× slip) regimes.
    Regimes(SweepArgs),
    /// Merge the shards (`--shard I/N` runs) in an output folder into its tables.
    Merge(MergeArgs),
}

#[derive(Args)]
pub struct RunArgs {
    /// Config file (TOML; every key optional, defaults as in experiments/<name>.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Number of seeds (1..=N).
    #[arg(long, default_value_t = 5)]
    pub seeds: usize,
    /// Output folder [default: experiments/results/<name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl RunArgs {
    /// Seeds 1..=N, after `check_work(N)` has bounded the work of N seeds.
    fn seed_list(&self, check_work: impl Fn(u64) -> Result<()>) -> Result<Vec<u64>> {
        if self.seeds == 0 {
            return Err(Error::invalid("--seeds must be at least 1"));
        }
        check_work(self.seeds as u64)?;
        Ok((1..=self.seeds as u64).collect())
    }

    /// The config file's settings, or the experiment's defaults.
    fn config<T: Default>(&self, load: fn(&Path) -> Result<T>) -> Result<T> {
        self.config
            .as_deref()
            .map_or_else(|| Ok(T::default()), load)
    }

    fn out(&self, name: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| Path::new("experiments/results").join(name))
    }
}

pub fn run(cmd: &ExperimentCommand) -> Result<()> {
    match cmd {
        ExperimentCommand::Table1(a) => table1(a),
        ExperimentCommand::Table2(a) => run_table2(a),
        ExperimentCommand::Frontier(a) => run_frontier(a),
        ExperimentCommand::Regimes(a) => run_regimes(a),
        ExperimentCommand::Merge(a) => run_merge(a),
    }
}

fn table1(a: &RunArgs) -> Result<()> {
    let config = a.config(Table1Config::load)?;
    let seeds = a.seed_list(|n| config.check_work(n))?;
    let start = std::time::Instant::now();
    let staged = StagedDir::new(&a.out("table1"))?;
    let report = run_table1(&config, &seeds, &Bar::new())?;
    let out = staged.path();
    crate::io::write_json(&out.join("pairs.json"), &report.pairs)?;
    if config.plots {
        let arena = Arena::load(&config.arena)?;
        for (method, map, routes) in &report.first_seed {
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
            let file = out.join(format!("fig{:02}-{}.png", method.figure(), method.name()));
            plot_map(map, Some(&arena), &title, &overlays, &file)?;
        }
        let title = format!("Ideal map of {} (cf. Fig. 7)", arena.name);
        plot_map(
            &report.ideal,
            Some(&arena),
            &title,
            &[],
            &out.join("fig07-ideal.png"),
        )?;
    }
    for (method, seed, map) in &report.maps {
        let name = format!("{}-seed{seed}", method.name());
        super::save_map_files(map, &out.join("maps"), &name)?;
    }
    let csv = out.join("table1.csv");
    crate::io::write_atomic(&csv, &rows_csv(&csv, &report.rows)?)?;
    crate::io::write_string(&out.join("table1.md"), &report.markdown)?;
    let secs = start.elapsed().as_secs_f64();
    write_timing(out, secs, seeds.len())?;
    staged.commit()?;
    print!("{}", report.markdown);
    eprintln!(
        "table1: {} seed(s) in {secs:.1} s; wrote {}",
        seeds.len(),
        a.out("table1").join("table1.md").display()
    );
    Ok(())
}

#[derive(Args)]
pub struct SweepArgs {
    /// Config file (TOML; every key optional, defaults as in experiments/<name>.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Number of seeds (1..=N) [default: 5 for table2 and regimes, 10 for frontier].
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Output folder [default: experiments/results/<name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard I of N of the robot runs (then `experiment merge`).
    #[arg(long)]
    pub shard: Option<String>,
    /// Worker threads [default: all cores]; results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

#[derive(Args)]
pub struct MergeArgs {
    /// The output folder the shards were written to.
    #[arg(long)]
    pub out: PathBuf,
}

/// Which sweep experiment, with its config.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(tag = "experiment", content = "config", rename_all = "lowercase")]
pub enum Experiment {
    Table2(Table2Config),
    Frontier(FrontierConfig),
    Regimes(RegimesConfig),
}

/// `shards/sweep.json`: what every shard ran, for the merge.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct ShardInfo {
    experiment: Experiment,
    seeds: Vec<u64>,
    shards: usize,
}

impl Experiment {
    fn name(&self) -> &'static str {
        match self {
            Experiment::Table2(_) => "table2",
            Experiment::Frontier(_) => "frontier",
            Experiment::Regimes(_) => "regimes",
        }
    }

    fn plan(&self) -> Result<Plan> {
        match self {
            Experiment::Table2(c) => Ok(c.plan()),
            Experiment::Frontier(c) => c.plan(),
            Experiment::Regimes(c) => Ok(c.plan()),
        }
    }

    fn model_dir(&self) -> Option<&Path> {
        match self {
            Experiment::Table2(c) => c.model.as_deref(),
            Experiment::Frontier(c) => c.model.as_deref(),
            Experiment::Regimes(c) => c.model.as_deref(),
        }
    }
}

/// `experiment table2`.
pub fn run_table2(a: &SweepArgs) -> Result<()> {
    let config = load(a, Table2Config::load)?;
    run_sweep(a, Experiment::Table2(config), 5)
}

/// `experiment frontier`.
pub fn run_frontier(a: &SweepArgs) -> Result<()> {
    let config = load(a, FrontierConfig::load)?;
    run_sweep(a, Experiment::Frontier(config), 10)
}

/// `experiment regimes`.
pub fn run_regimes(a: &SweepArgs) -> Result<()> {
    let config = load(a, RegimesConfig::load)?;
    run_sweep(a, Experiment::Regimes(config), 5)
}

fn load<T: Default>(a: &SweepArgs, f: fn(&Path) -> Result<T>) -> Result<T> {
    a.config.as_deref().map_or_else(|| Ok(T::default()), f)
}

fn run_sweep(a: &SweepArgs, experiment: Experiment, default_seeds: usize) -> Result<()> {
    let n = a.seeds.unwrap_or(default_seeds);
    if n == 0 {
        return Err(Error::invalid("--seeds must be at least 1"));
    }
    let seeds: Vec<u64> = (1..=n as u64).collect();
    let shard: Option<Shard> = a.shard.as_deref().map(str::parse).transpose()?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("experiments/results").join(experiment.name()));
    let t0 = std::time::Instant::now();
    let model = mapping_model(experiment.model_dir())?;
    let plan = experiment.plan()?;
    let keep = match experiment {
        Experiment::Table2(_) => sweep::Keep::All,
        _ => sweep::Keep::None,
    };
    let (output, pairs) =
        sweep::execute(&plan, &model, &seeds, shard, a.threads, keep, &Bar::new())?;
    crate::io::write_json(&out.join("pairs.json"), &pairs)?;
    save_maps(&experiment, &output, &out)?;
    match shard {
        Some(s) => {
            let dir = out.join("shards");
            let file = dir.join(format!("shard-{}-of-{}.csv", s.index, s.count));
            crate::io::write_atomic(&file, &sweep::rows_csv(&file, &output.rows)?)?;
            let info = ShardInfo {
                experiment,
                seeds,
                shards: s.count,
            };
            crate::io::write_json(&dir.join("sweep.json"), &info)?;
            eprintln!(
                "shard {}/{}: {} rows in {:.1} s; merge with `irmodel experiment merge --out {}`",
                s.index,
                s.count,
                output.rows.len(),
                t0.elapsed().as_secs_f64(),
                out.display()
            );
        }
        None => {
            finish(&experiment, &seeds, &output.rows, &out)?;
            let secs = t0.elapsed().as_secs_f64();
            crate::io::write_json(
                &out.join("timing.json"),
                &serde_json::json!({ "seconds_total": secs, "seeds": seeds.len() }),
            )?;
            eprintln!(
                "{}: {} seeds in {secs:.1} s; wrote {}",
                experiment.name(),
                seeds.len(),
                out.display()
            );
        }
    }
    Ok(())
}

/// `experiment merge`: the shards of `--out` into the experiment's tables.
pub fn run_merge(a: &MergeArgs) -> Result<()> {
    let dir = a.out.join("shards");
    let info: ShardInfo = crate::io::read_json(&dir.join("sweep.json"))?;
    let plan = info.experiment.plan()?;
    let n_units = units(&plan.axes, &info.seeds).len();
    let mut shards = Vec::with_capacity(info.shards);
    for i in 1..=info.shards {
        let file = dir.join(format!("shard-{i}-of-{}.csv", info.shards));
        if !file.is_file() {
            return Err(Error::format(
                &file,
                format!("missing: run `--shard {i}/{}` first", info.shards),
            ));
        }
        shards.push(read_rows_csv(&file)?);
    }
    let rows = merge_rows(shards, n_units, plan.rows_per_unit())?;
    finish(&info.experiment, &info.seeds, &rows, &a.out)?;
    eprintln!("merged {} shards into {}", info.shards, a.out.display());
    Ok(())
}

/// The tables and plots of a complete set of rows.
fn finish(experiment: &Experiment, seeds: &[u64], rows: &[SweepRow], out: &Path) -> Result<()> {
    match experiment {
        Experiment::Table2(config) => {
            let report = table2::report(config, seeds, rows)?;
            let csv = out.join("table2.csv");
            crate::io::write_atomic(&csv, &rows_csv(&csv, &report.rows)?)?;
            crate::io::write_json(&out.join("config.json"), config)?;
            crate::plot::experiment::plot_length_vs_safety(
                &report.rows,
                "Table 2: route length vs safety (one point per seed)",
                &out.join("comparison.png"),
            )?;
            crate::io::write_string(&out.join("table2.md"), &report.markdown)
        }
        Experiment::Frontier(config) => {
            crate::io::write_json(&out.join("config.json"), config)?;
            for (k, &lambda) in config.base_cost.iter().enumerate() {
                let at: Vec<SweepRow> = rows
                    .iter()
                    .filter(|r| r.base_cost == lambda)
                    .cloned()
                    .collect();
                let dir = if k == 0 {
                    out.to_path_buf()
                } else {
                    out.join(format!("lambda-{lambda}"))
                };
                let csv = dir.join("frontier.csv");
                crate::io::write_atomic(&csv, &frontier::frontier_csv(&csv, &at)?)?;
                let title = format!(
                    "P^-q frontier, λ = {lambda} ({} seeds, mean ± 95 % CI)",
                    seeds.len()
                );
                crate::plot::frontier::plot_frontier(&at, &title, &dir.join("frontier.png"))?;
            }
            crate::io::write_string(
                &out.join("frontier.md"),
                &frontier::markdown(config, seeds, rows),
            )
        }
        Experiment::Regimes(config) => {
            crate::io::write_json(&out.join("config.json"), config)?;
            let csv = out.join("regimes.csv");
            crate::io::write_atomic(&csv, &sweep::rows_csv(&csv, rows)?)?;
            crate::io::write_string(
                &out.join("regimes.md"),
                &regimes::markdown(config, seeds, rows),
            )
        }
    }
}

/// Every kept map as `maps/<method>-seed<k>.{pgm,yaml,csv}` (full
/// precision CSV), and unit 0's maps as PNGs with their routes.
fn save_maps(experiment: &Experiment, output: &SweepOutput, out: &Path) -> Result<()> {
    let Experiment::Table2(config) = experiment else {
        return Ok(());
    };
    let arena = Arena::load(&config.arena)?;
    for m in &output.maps {
        let name = format!("{}-seed{}", m.method, m.seed);
        super::save_map_files(&m.map, &out.join("maps"), &name)?;
        if m.unit == 0 {
            plot_first(config, &arena, m, out)?;
        }
    }
    Ok(())
}

fn plot_first(config: &Table2Config, arena: &Arena, m: &KeptMap, out: &Path) -> Result<()> {
    let overlays = [
        Overlay {
            label: format!("{} A* routes", m.routes.len()),
            color: PALETTE[1],
            lines: cells_to_world(&m.map, &m.routes),
            endpoints: true,
        },
        Overlay {
            label: "robot path".into(),
            color: plotters::style::RGBColor(110, 190, 110),
            lines: vec![m.path.iter().map(|p| p.position()).collect()],
            endpoints: false,
        },
    ];
    let title = format!(
        "{} map, seed {} ({} iterations)",
        m.method, m.seed, config.map.iterations
    );
    plot_map(
        &m.map,
        Some(arena),
        &title,
        &overlays,
        &out.join(format!("map-{}.png", m.method)),
    )
}
