//! `irmodel experiment table1|table2`: runs an experiment of the paper and
//! writes its tables, maps and plots into `--out`.

use super::{mapping_model, Bar};
use crate::arena::Arena;
use crate::error::{Error, Result};
use crate::experiment::report::rows_csv;
use crate::experiment::table1::{run_table1, Table1Config};
use crate::experiment::table2::{self, Table2Config};
use crate::limits::{self, Quantity, Size};
use crate::plot::map::{cells_to_world, plot_map, Overlay};
use crate::plot::PALETTE;
use crate::staged::StagedDir;
use clap::{Args, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Subcommand)]
pub enum ExperimentCommand {
    /// Table 1: seven fusion methods on a simulated 15 m × 20 m laboratory mapped by 8 sonars.
    Table1(RunArgs),
    /// Table 2: Bayes, J2, J5, J6 maps of the Khepera, fitness, a_O and 30 A* routes.
    Table2(RunArgs),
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
        ExperimentCommand::Table2(a) => table2(a),
    }
}

fn write_timing(out: &Path, seconds: f64, seeds: usize) -> Result<()> {
    super::write_timing(
        out,
        &serde_json::json!({ "seconds_total": seconds, "seeds": seeds }),
    )
}

fn table2(a: &RunArgs) -> Result<()> {
    let config = a.config(Table2Config::load)?;
    let seeds = a.seed_list(|n| {
        // Every iteration of every seed updates at least one cell.
        let work = Size::product(&[n, config.map.iterations as u64]);
        let what = format!("--seeds {n} × `iterations` {}", config.map.iterations);
        limits::current()
            .check(Quantity::Updates, &what, work)
            .map(|_| ())
    })?;
    let t0 = std::time::Instant::now();
    let profile_sha256 = config.map.profile()?.hash();
    let arena = Arena::load(&config.arena)?;
    config.map.grid_spec(&arena)?;
    let staged = StagedDir::new(&a.out("table2"))?;
    let model = mapping_model(config.model.as_deref())?;
    let report = table2::run(&config, &model, &seeds, &Bar::new())?;
    let out = staged.path();
    let csv = out.join("table2.csv");
    crate::io::write_atomic(&csv, &rows_csv(&csv, &report.rows)?)?;
    crate::io::write_json(&out.join("pairs.json"), &report.pairs)?;
    let mut settings = serde_json::to_value(&config)
        .map_err(|e| Error::invalid(format!("cannot encode the config: {e}")))?;
    settings["ir_profile_sha256"] = profile_sha256.into();
    crate::io::write_json(&out.join("config.json"), &settings)?;
    for m in &report.first_seed {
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
        let png = out.join(format!("map-{}.png", m.method));
        plot_map(&m.map, Some(&arena), &title, &overlays, &png)?;
        let name = format!("{}-seed{}", m.method, m.seed);
        crate::grid::save_map(&m.map, &out.join("maps"), &name)?;
    }
    crate::plot::experiment::plot_length_vs_safety(
        &report.rows,
        "Table 2: route length vs safety (one point per seed)",
        &out.join("comparison.png"),
    )?;
    crate::io::write_string(&out.join("table2.md"), &report.markdown)?;
    let secs = t0.elapsed().as_secs_f64();
    write_timing(out, secs, seeds.len())?;
    staged.commit()?;
    let md = a.out("table2").join("table2.md");
    eprintln!("wrote {} in {:.1} s", md.display(), secs);
    Ok(())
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
