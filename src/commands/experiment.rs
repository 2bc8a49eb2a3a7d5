//! `irmodel experiment table1|table2|frontier|regimes|persistence|navigation|transfer|merge`: runs an
//! experiment into `--out` (staged, swapped in as a whole) and prints its
//! summary. What each experiment runs and writes is the library's
//! ([`crate::experiment`]); this file parses, calls and prints.

use super::{model_or_default, Bar};
use crate::experiment::khepera::{merge, Experiment, Study};
use crate::experiment::shard::Shard;
use crate::experiment::table1::{run_table1, Table1Config};
use crate::experiment::transfer::{run_transfer, TransferConfig};
use crate::support::error::{Error, Result};
use crate::support::limits;
use crate::support::paths;
use crate::support::staged::StagedDir;
use clap::{Args, Subcommand};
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
    /// Wall recall, free accuracy and fitness against iterations (250 … 16 000), each rule under the paper's and the model's prior.
    Persistence(SweepArgs),
    /// Routes that arrive: both exploration policies, both planners, both priors; every route judged in the true arena and driven closed-loop.
    Navigation(SweepArgs),
    /// Models carried to robots they have never seen: trained on one IR profile, on a randomized family, on a calibrated fit, scored on held-out robots' sweeps.
    Transfer(TransferArgs),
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

#[derive(Args)]
pub struct SweepArgs {
    /// Config file (TOML; every key optional, defaults as in experiments/<name>.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Number of seeds (1..=N) [default: 10 for frontier and navigation, 5 for the others].
    #[arg(long)]
    pub seeds: Option<usize>,
    /// Output folder [default: experiments/results/<name>; with --shard I/N:
    /// experiments/results/<name>-shards/shard-I-of-N].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard I of N of the robot runs (units with index mod N = I − 1);
    /// put the shards together with `experiment merge`.
    #[arg(long, allow_hyphen_values = true)]
    pub shard: Option<String>,
    /// Worker threads [default: all cores]; the results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

#[derive(Args)]
pub struct TransferArgs {
    /// Config file (TOML; every key optional, defaults as in experiments/transfer.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder [default: experiments/results/transfer].
    #[arg(long)]
    pub out: Option<PathBuf>,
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

pub fn run(cmd: &ExperimentCommand) -> Result<()> {
    match cmd {
        ExperimentCommand::Table1(a) => table1(a),
        ExperimentCommand::Table2(a) => sweep("table2", a),
        ExperimentCommand::Frontier(a) => sweep("frontier", a),
        ExperimentCommand::Regimes(a) => sweep("regimes", a),
        ExperimentCommand::Persistence(a) => sweep("persistence", a),
        ExperimentCommand::Navigation(a) => sweep("navigation", a),
        ExperimentCommand::Transfer(a) => transfer(a),
        ExperimentCommand::Merge(a) => run_merge(a),
    }
}

fn transfer(a: &TransferArgs) -> Result<()> {
    let config = a
        .config
        .as_deref()
        .map_or_else(|| Ok(TransferConfig::default()), TransferConfig::load)?;
    config.validate()?;
    if let Some(n) = a.threads {
        limits::check_count(limits::Quantity::Threads, "--threads", n)?;
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("experiments/results/transfer"));
    let mut inputs: Vec<paths::Named> = a
        .config
        .as_deref()
        .map(|c| paths::named("--config", c))
        .into_iter()
        .collect();
    inputs.extend(
        config
            .arenas
            .iter()
            .filter_map(|s| paths::name_or_path("the config's `arenas`", s)),
    );
    paths::check(&inputs, &[paths::named("--out", &out)])?;
    let staged = StagedDir::new(&out)?;
    let t0 = std::time::Instant::now();
    eprintln!(
        "transfer: {} training runs ({} held-out robots)",
        config.trainings(),
        config.robots
    );
    let report = crate::experiment::on_threads(a.threads, || run_transfer(&config, &Bar::new()))??;
    report.write(&config, staged.path())?;
    let secs = t0.elapsed().as_secs_f64();
    super::write_timing(
        staged.path(),
        &serde_json::json!({
            "seconds_total": secs,
            "trainings": report.models.len(),
            "threads": a.threads.unwrap_or_else(rayon::current_num_threads),
        }),
    )?;
    staged.commit()?;
    super::stdout(&report.markdown)?;
    eprintln!(
        "transfer: {} models in {secs:.1} s; wrote {}",
        report.models.len(),
        out.join("transfer.md").display()
    );
    Ok(())
}

fn table1(a: &RunArgs) -> Result<()> {
    let config = a
        .config
        .as_deref()
        .map_or_else(|| Ok(Table1Config::default()), Table1Config::load)?;
    let n = limits::check_count(limits::Quantity::Seeds, "--seeds", a.seeds)? as u64;
    config.check_work(n)?;
    let seeds: Vec<u64> = (1..=n).collect();
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("experiments/results/table1"));
    let inputs = config_inputs(a.config.as_deref(), &config.arena, &config.pairs);
    paths::check(&inputs, &[paths::named("--out", &out)])?;
    let start = std::time::Instant::now();
    let staged = StagedDir::new(&out)?;
    let report = run_table1(&config, &seeds, &Bar::new())?;
    report.write(&config, &seeds, staged.path())?;
    let secs = start.elapsed().as_secs_f64();
    super::write_timing(
        staged.path(),
        &serde_json::json!({ "seconds_total": secs, "seeds": seeds.len() }),
    )?;
    staged.commit()?;
    super::stdout(&report.markdown)?;
    eprintln!(
        "table1: {} seed(s) in {secs:.1} s; wrote {}",
        seeds.len(),
        out.join("table1.md").display()
    );
    Ok(())
}

/// The files an experiment reads: its config and the arena and pairs
/// files the config names.
fn config_inputs<'a>(
    config: Option<&'a Path>,
    arena: &'a str,
    pairs: &'a crate::experiment::pairs::PairsConfig,
) -> Vec<paths::Named<'a>> {
    let mut inputs: Vec<paths::Named> = config
        .map(|c| paths::named("--config", c))
        .into_iter()
        .collect();
    inputs.extend(paths::name_or_path("the config's `arena`", arena));
    inputs.extend(
        pairs
            .file
            .as_deref()
            .map(|f| paths::named("the config's `pairs.file`", f)),
    );
    inputs
}

/// `experiment table2|frontier|regimes`.
fn sweep(name: &str, a: &SweepArgs) -> Result<()> {
    // Everything that can fail on user input is checked before the model is loaded.
    let experiment = Experiment::load(name, a.config.as_deref())?;
    if let Some(n) = a.threads {
        limits::check_count(limits::Quantity::Threads, "--threads", n)?;
    }
    let shard: Option<Shard> = a
        .shard
        .as_deref()
        .map(str::parse)
        .transpose()
        .map_err(|e: Error| e.for_flags(&[("shard", "--shard")]))?;
    let seeds = a.seeds.unwrap_or(experiment.default_seeds());
    let study = Study::new(experiment, seeds, "--seeds", a.config.as_deref())?;
    study.check_memory(a.threads)?;
    let out = a.out.clone().unwrap_or_else(|| match shard {
        Some(s) => Path::new("experiments/results")
            .join(format!("{name}-shards"))
            .join(s.folder()),
        None => study.experiment().default_out(),
    });
    let settings = study.plan().settings();
    let model_dir = super::model_dir(study.experiment().model_dir());
    let mut inputs = config_inputs(a.config.as_deref(), &settings.arena, &settings.pairs);
    inputs.push(paths::named("the model", &model_dir));
    inputs.extend(
        settings
            .map
            .ir_profile
            .as_deref()
            .and_then(|p| paths::name_or_path("the config's `ir_profile`", p)),
    );
    paths::check(&inputs, &[paths::named("--out", &out)])?;
    let staged = StagedDir::new(&out)?;
    let t0 = std::time::Instant::now();
    let model = model_or_default(study.experiment().model_dir())?;
    let output = study.run(&model, shard, a.threads, &Bar::new())?;
    study.write(&output, shard, staged.path())?;
    let secs = t0.elapsed().as_secs_f64();
    super::write_timing(
        staged.path(),
        &serde_json::json!({
            "seconds_total": secs,
            "seeds": study.seeds().len(),
            "robot_runs": study.robot_runs(&output),
            "threads": a.threads.unwrap_or_else(rayon::current_num_threads),
        }),
    )?;
    staged.commit()?;
    match shard {
        Some(s) => eprintln!(
            "{name} shard {}/{}: {} rows in {secs:.1} s in {}; put the shards together with `irmodel experiment merge --shards {}`",
            s.index,
            s.count,
            output.rows.len(),
            out.display(),
            out.parent().unwrap_or(Path::new(".")).display()
        ),
        None => eprintln!(
            "{name}: {} seeds in {secs:.1} s; wrote {}",
            study.seeds().len(),
            out.display()
        ),
    }
    Ok(())
}

/// `experiment merge`: the shard folders in `--shards` into the tables,
/// plots and maps an unsharded run writes (byte for byte, but for
/// `timing.json`).
fn run_merge(a: &MergeArgs) -> Result<()> {
    let t0 = std::time::Instant::now();
    let merged = merge(&a.shards)?;
    let experiment = merged.study.experiment();
    let out = a.out.clone().unwrap_or_else(|| experiment.default_out());
    paths::check(
        &[paths::named("--shards", &a.shards)],
        &[paths::named("--out", &out)],
    )?;
    let staged = StagedDir::new(&out)?;
    merged.write(staged.path())?;
    super::write_timing(
        staged.path(),
        &serde_json::json!({
            "seconds_total": t0.elapsed().as_secs_f64(),
            "merged_shards": merged.shards,
        }),
    )?;
    staged.commit()?;
    eprintln!(
        "merged {} shards of {} into {}",
        merged.shards,
        experiment.name(),
        out.display()
    );
    Ok(())
}
