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
use crate::limits::{self, Quantity, Size};
use crate::plot::map::{cells_to_world, plot_map, Overlay};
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
    super::write_timing(
        out,
        &serde_json::json!({ "seconds_total": secs, "seeds": seeds.len() }),
    )?;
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
    /// Output folder [default: experiments/results/<name>; with --shard I/N:
    /// experiments/results/<name>-shards/shard-I-of-N].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard I of N of the robot runs (units with index mod N = I − 1);
    /// put the shards together with `experiment merge`.
    #[arg(long)]
    pub shard: Option<String>,
    /// Worker threads [default: all cores]; the results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

#[derive(Args)]
pub struct MergeArgs {
    /// The folder holding the shard folders `shard-I-of-N` (as `--shard` writes them).
    #[arg(long)]
    pub shards: PathBuf,
    /// Output folder [default: experiments/results/<name>].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Which sweep experiment, with its config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "experiment", content = "config", rename_all = "lowercase")]
pub enum Experiment {
    Table2(Table2Config),
    Frontier(FrontierConfig),
    Regimes(RegimesConfig),
}

/// `sweep.json` of a shard folder: what the shard ran, for the merge.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct ShardInfo {
    experiment: Experiment,
    seeds: Vec<u64>,
    shard: Shard,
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

    fn default_out(&self) -> PathBuf {
        Path::new("experiments/results").join(self.name())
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

/// Checks the grid and the work of a sweep before any model is loaded:
/// every iteration of every unit updates at least one cell.
fn check_sweep(plan: &Plan, seeds: &[u64]) -> Result<()> {
    let arena = Arena::load(&plan.arena)?;
    plan.map.grid_spec(&arena)?;
    let runs = units(&plan.axes, seeds);
    let iterations = runs
        .iter()
        .try_fold(0u64, |acc, u| acc.checked_add(u.regime.iterations as u64));
    let what = format!(
        "--seeds {} × {} regime(s): {} robot runs' iterations",
        seeds.len(),
        runs.len() / seeds.len().max(1),
        iterations.map_or("too many".to_string(), |n| n.to_string())
    );
    let work = iterations.map_or(Size(None), Size::from);
    limits::current()
        .check(Quantity::Updates, &what, work)
        .map(|_| ())
}

/// The config as `config.json` records it, with the IR profile's hash.
fn settings(experiment: &Experiment, plan: &Plan) -> Result<serde_json::Value> {
    let mut v = match experiment {
        Experiment::Table2(c) => serde_json::to_value(c),
        Experiment::Frontier(c) => serde_json::to_value(c),
        Experiment::Regimes(c) => serde_json::to_value(c),
    }
    .map_err(|e| Error::invalid(format!("cannot encode the config: {e}")))?;
    v["ir_profile_sha256"] = plan.map.profile()?.hash().into();
    Ok(v)
}

fn run_sweep(a: &SweepArgs, experiment: Experiment, default_seeds: usize) -> Result<()> {
    // Everything that can fail on user input is checked before the model is loaded.
    let n = a.seeds.unwrap_or(default_seeds);
    if n == 0 {
        return Err(Error::invalid("--seeds must be at least 1"));
    }
    if a.threads == Some(0) {
        return Err(Error::invalid("--threads must be at least 1"));
    }
    let seeds: Vec<u64> = (1..=n as u64).collect();
    let shard: Option<Shard> = a.shard.as_deref().map(str::parse).transpose()?;
    let plan = experiment.plan()?;
    check_sweep(&plan, &seeds)?;
    let settings = settings(&experiment, &plan)?;
    let out = a.out.clone().unwrap_or_else(|| match shard {
        Some(s) => Path::new("experiments/results")
            .join(format!("{}-shards", experiment.name()))
            .join(s.folder()),
        None => experiment.default_out(),
    });
    let staged = StagedDir::new(&out)?;
    let t0 = std::time::Instant::now();
    let model = mapping_model(experiment.model_dir())?;
    let keep = match experiment {
        Experiment::Table2(_) => sweep::Keep::All,
        _ => sweep::Keep::None,
    };
    let (output, pairs) =
        sweep::execute(&plan, &model, &seeds, shard, a.threads, keep, &Bar::new())?;
    let dir = staged.path();
    crate::io::write_json(&dir.join("pairs.json"), &pairs)?;
    save_maps(&experiment, &output, dir)?;
    match shard {
        Some(s) => {
            let file = dir.join("rows.csv");
            crate::io::write_atomic(&file, &sweep::rows_csv(&file, &output.rows)?)?;
            let info = ShardInfo {
                experiment: experiment.clone(),
                seeds: seeds.clone(),
                shard: s,
            };
            crate::io::write_json(&dir.join("sweep.json"), &info)?;
        }
        None => finish(&experiment, &settings, &seeds, &output.rows, dir)?,
    }
    let secs = t0.elapsed().as_secs_f64();
    super::write_timing(
        dir,
        &serde_json::json!({
            "seconds_total": secs,
            "seeds": seeds.len(),
            "robot_runs": output.rows.len() / plan.rows_per_unit().max(1),
            "threads": a.threads.unwrap_or_else(rayon::current_num_threads),
        }),
    )?;
    staged.commit()?;
    match shard {
        Some(s) => eprintln!(
            "{} shard {}/{}: {} rows in {secs:.1} s in {}; put the shards together with `irmodel experiment merge --shards {}`",
            experiment.name(),
            s.index,
            s.count,
            output.rows.len(),
            out.display(),
            out.parent().unwrap_or(Path::new(".")).display()
        ),
        None => eprintln!(
            "{}: {} seeds in {secs:.1} s; wrote {}",
            experiment.name(),
            seeds.len(),
            out.display()
        ),
    }
    Ok(())
}

/// The shard folders `shard-I-of-N` in `dir`, checked to be all N of one
/// sweep, in shard order, with their `sweep.json`.
fn shard_folders(dir: &Path) -> Result<Vec<(PathBuf, ShardInfo)>> {
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut found: Vec<PathBuf> = Vec::new();
    for e in entries {
        let p = e.map_err(|e| Error::io(dir, e))?.path();
        let name = p.file_name().unwrap_or_default().to_string_lossy();
        if p.is_dir() && name.starts_with("shard-") && !name.contains(".staging-") {
            found.push(p);
        }
    }
    found.sort();
    let Some(first) = found.first() else {
        return Err(Error::invalid(format!(
            "{}: no shard folders `shard-I-of-N` (run with --shard I/N first)",
            dir.display()
        )));
    };
    let info0: ShardInfo = crate::io::read_json(&first.join("sweep.json"))?;
    let count = info0.shard.count;
    let mut out = Vec::with_capacity(count);
    for index in 1..=count {
        let s = Shard { index, count };
        let folder = dir.join(s.folder());
        if !folder.is_dir() {
            return Err(Error::invalid(format!(
                "{}: missing: run `--shard {index}/{count}` first",
                folder.display()
            )));
        }
        let info: ShardInfo = crate::io::read_json(&folder.join("sweep.json"))?;
        if info.shard != s || info.experiment != info0.experiment || info.seeds != info0.seeds {
            return Err(Error::format(
                folder.join("sweep.json"),
                format!(
                    "not shard {index}/{count} of the same sweep as {}",
                    first.display()
                ),
            ));
        }
        out.push((folder, info));
    }
    if found.len() != count {
        return Err(Error::invalid(format!(
            "{}: {} shard folders, but the sweep has {count} shards",
            dir.display(),
            found.len()
        )));
    }
    Ok(out)
}

/// `experiment merge`: the shard folders in `--shards` into the tables,
/// plots and maps an unsharded run writes (byte for byte, but for
/// `timing.json`).
pub fn run_merge(a: &MergeArgs) -> Result<()> {
    let t0 = std::time::Instant::now();
    let folders = shard_folders(&a.shards)?;
    let info = folders[0].1.clone();
    let plan = info.experiment.plan()?;
    let n_units = units(&plan.axes, &info.seeds).len();
    let mut shards = Vec::with_capacity(folders.len());
    let pairs = crate::io::read_bytes(&folders[0].0.join("pairs.json"))?;
    for (folder, _) in &folders {
        shards.push(read_rows_csv(&folder.join("rows.csv"))?);
        if crate::io::read_bytes(&folder.join("pairs.json"))? != pairs {
            return Err(Error::format(
                folder.join("pairs.json"),
                "other start/goal pairs than shard 1's",
            ));
        }
    }
    let rows = merge_rows(shards, n_units, plan.rows_per_unit())?;
    let settings = settings(&info.experiment, &plan)?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| info.experiment.default_out());
    let staged = StagedDir::new(&out)?;
    let dir = staged.path();
    crate::io::write_atomic(&dir.join("pairs.json"), &pairs)?;
    for (folder, _) in &folders {
        copy_maps(folder, dir)?;
    }
    finish(&info.experiment, &settings, &info.seeds, &rows, dir)?;
    super::write_timing(
        dir,
        &serde_json::json!({
            "seconds_total": t0.elapsed().as_secs_f64(),
            "merged_shards": folders.len(),
        }),
    )?;
    staged.commit()?;
    eprintln!(
        "merged {} shards of {} into {}",
        folders.len(),
        info.experiment.name(),
        out.display()
    );
    Ok(())
}

/// Copies a shard folder's saved maps (`maps/…`, `map-*.png`) into `dir`.
fn copy_maps(shard: &Path, dir: &Path) -> Result<()> {
    let copy_dir = |from: &Path, to: &Path, pick: &dyn Fn(&str) -> bool| -> Result<()> {
        if !from.is_dir() {
            return Ok(());
        }
        for e in std::fs::read_dir(from).map_err(|e| Error::io(from, e))? {
            let p = e.map_err(|e| Error::io(from, e))?.path();
            let name = p
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .to_string();
            if p.is_file() && pick(&name) {
                crate::io::write_atomic(&to.join(&name), &crate::io::read_bytes(&p)?)?;
            }
        }
        Ok(())
    };
    copy_dir(&shard.join("maps"), &dir.join("maps"), &|_| true)?;
    copy_dir(shard, dir, &|n| {
        n.starts_with("map-") && n.ends_with(".png")
    })
}

/// The tables and plots of a complete set of rows.
fn finish(
    experiment: &Experiment,
    settings: &serde_json::Value,
    seeds: &[u64],
    rows: &[SweepRow],
    out: &Path,
) -> Result<()> {
    crate::io::write_json(&out.join("config.json"), settings)?;
    match experiment {
        Experiment::Table2(config) => {
            let report = table2::report(config, seeds, rows)?;
            let csv = out.join("table2.csv");
            crate::io::write_atomic(&csv, &rows_csv(&csv, &report.rows)?)?;
            crate::plot::experiment::plot_length_vs_safety(
                &report.rows,
                "Table 2: route length vs safety (one point per seed)",
                &out.join("comparison.png"),
            )?;
            crate::io::write_string(&out.join("table2.md"), &report.markdown)
        }
        Experiment::Frontier(config) => {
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
