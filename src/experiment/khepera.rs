//! The Khepera experiments as one type: table2, frontier, regimes and
//! persistence are each a config over the sweep engine ([`super::engine`]). [`Experiment`]
//! holds which one and its config (as `sweep.json` and `config.json` record
//! it); a [`Study`] is one checked and prepared run of it (its [`Plan`],
//! arena loaded once, and its seeds), which runs, writes its outputs, or
//! is rebuilt from shards by [`merge`].
//!
//! Output layout of a run, in `dir`: `pairs.json`; for table2 every map as
//! `maps/<method>-<prior>-seed<k>.{pgm,yaml,csv}`, the readings per cell of
//! every run as `maps/observed-seed<k>.csv` (a forward map's own as
//! `maps/observed-forward-<prior>-seed<k>.csv`), and unit 0's maps as
//! `map-<method>-<prior>.png`; then either a shard's `rows.csv` and
//! `sweep.json`, or the whole run's `config.json` and its tables and plots.

use super::engine::{run, Keep, KeptMap, Plan, Settings, SweepOutput};
use super::frontier::{self, FrontierConfig};
use super::navigation::{self, NavigationConfig};
use super::persistence::{self, PersistenceConfig};
use super::regimes::{self, RegimesConfig};
use super::row::{
    check_finite, coverage_csv, read_coverage, read_unit_rows, unit_csv, CoverageCurve, UnitRow,
};
use super::shard::{find_shards, merge_rows, Shard, ShardInfo, INFO_FILE, ROWS_FILE};
use super::table2::{self, Table2Config};
use crate::mapping::InverseModel;
use crate::plot::map::{cells_to_world, plot_map, Overlay};
use crate::plot::PALETTE;
use crate::support::error::{Error, Result};
use crate::support::io;
use crate::support::limits;
use crate::support::progress::Progress;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Which Khepera experiment, with its config.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "experiment", content = "config", rename_all = "lowercase")]
pub enum Experiment {
    Table2(Table2Config),
    Frontier(FrontierConfig),
    Regimes(RegimesConfig),
    Persistence(PersistenceConfig),
    Navigation(NavigationConfig),
}

/// Config keys every Khepera experiment refuses, with the reason.
const REFUSED: [(&str, &str); 1] = [(
    "dataset",
    "is not a key of the Khepera experiments (it was never read): they map with a trained model; train one on the dataset and give its folder as `model`",
)];

/// Config keys regimes refuses besides: its axes set them.
const REFUSED_BY_REGIMES: [(&str, &str); 6] = [
    REFUSED[0],
    (
        "map.iterations",
        "is set per regime by the top-level `iterations` axis",
    ),
    (
        "map.calibrate_every",
        "is set per regime by the top-level `calibrate_every` axis",
    ),
    (
        "map.robot.slip_scale",
        "is set per regime by the top-level `slip_scale` axis",
    ),
    ("map.pose", "is set per regime by the top-level `pose` axis"),
    (
        "map.explore",
        "is set per regime by the top-level `explore` axis",
    ),
];

/// Config keys navigation refuses besides: its checkpoints and policies set them.
const REFUSED_BY_NAVIGATION: [(&str, &str); 3] = [
    REFUSED[0],
    (
        "map.iterations",
        "is set by the top-level `iterations` (the checkpoints of each run)",
    ),
    (
        "map.explore",
        "is set per run by the top-level `explore` list",
    ),
];

/// Config keys persistence refuses besides: its checkpoints and poses set them.
const REFUSED_BY_PERSISTENCE: [(&str, &str); 3] = [
    REFUSED[0],
    (
        "map.iterations",
        "is set by the top-level `iterations` (the checkpoints of each run)",
    ),
    ("map.pose", "is set per run by the top-level `pose` list"),
];

/// The config keys experiment `name` refuses, with why: keys it would
/// ignore (its axes set them per run), which `config.json` leaves out too.
fn refused_keys(name: &str) -> &'static [(&'static str, &'static str)] {
    match name {
        "regimes" => &REFUSED_BY_REGIMES,
        "persistence" => &REFUSED_BY_PERSISTENCE,
        "navigation" => &REFUSED_BY_NAVIGATION,
        _ => &REFUSED,
    }
}

impl Experiment {
    /// The experiment `name` (`table2`, `frontier`, `regimes`) with the
    /// config read from `path` over its defaults (every key optional), or
    /// its defaults; errors name the file, the line and the key.
    pub fn load(name: &str, path: Option<&Path>) -> Result<Experiment> {
        fn read<T: Serialize + serde::de::DeserializeOwned + Default>(
            path: Option<&Path>,
            refused: &[(&str, &str)],
        ) -> Result<T> {
            path.map_or_else(
                || Ok(T::default()),
                |p| io::read_config(p, &T::default(), &[], refused),
            )
        }
        let refused = refused_keys(name);
        let experiment = match name {
            "table2" => Experiment::Table2(read(path, refused)?),
            "frontier" => Experiment::Frontier(read(path, refused)?),
            "regimes" => Experiment::Regimes(read(path, refused)?),
            "persistence" => Experiment::Persistence(read(path, refused)?),
            "navigation" => Experiment::Navigation(read(path, refused)?),
            _ => {
                return Err(Error::invalid(format!(
                    "no Khepera experiment `{name}` (table2, frontier, regimes, persistence, navigation)"
                )))
            }
        };
        // Sections only some settings read are refused where these do not.
        if let Some(p) = path {
            let text = io::read_string(p)?;
            let table: toml::Table = io::parse_toml(p, &text)?;
            let unused = experiment.unused_sections().map_err(|e| e.in_file(p))?;
            let unused: Vec<(&str, &str)> = unused.iter().map(|(k, w)| (k.as_str(), *w)).collect();
            io::refuse_keys(p, &text, &table, &unused)?;
        }
        Ok(experiment)
    }

    /// The config sections these settings never read, with why: the
    /// frontier explorer's when no run explores by frontier, the costmap
    /// planner's when it plans no route, the drive's when no route is
    /// driven.
    fn unused_sections(&self) -> Result<Vec<(String, &'static str)>> {
        use crate::mapping::config::ExplorePolicy;
        use crate::planning::routes::PlannerKind;
        let s = self.settings()?;
        let nested = self
            .config_value()
            .map_err(|e| Error::invalid(format!("cannot encode the config: {e}")))?
            .get("map")
            .is_some_and(serde_json::Value::is_object);
        let mut out = Vec::new();
        if !s.axes.explore.contains(&ExplorePolicy::Frontier) {
            let key = if nested { "map.frontier" } else { "frontier" };
            out.push((
                key.to_string(),
                "is read only when a run explores by frontier (`explore`)",
            ));
        }
        if !(s.routes && s.planners.contains(&PlannerKind::Costmap)) {
            out.push((
                "costmap".to_string(),
                "is read only by the `costmap` planner (`planners`)",
            ));
        }
        if !s.routes {
            out.push(("drive".to_string(), "is read only where routes are driven"));
        }
        Ok(out)
    }

    pub fn name(&self) -> &'static str {
        match self {
            Experiment::Table2(_) => "table2",
            Experiment::Frontier(_) => "frontier",
            Experiment::Regimes(_) => "regimes",
            Experiment::Persistence(_) => "persistence",
            Experiment::Navigation(_) => "navigation",
        }
    }

    /// Seeds when none are asked for.
    pub fn default_seeds(&self) -> usize {
        match self {
            Experiment::Frontier(_) | Experiment::Navigation(_) => 10,
            _ => 5,
        }
    }

    /// The model folder the config names (`None`: the built-in default).
    pub fn model_dir(&self) -> Option<&Path> {
        match self {
            Experiment::Table2(c) => c.model.as_deref(),
            Experiment::Frontier(c) => c.model.as_deref(),
            Experiment::Regimes(c) => c.model.as_deref(),
            Experiment::Persistence(c) => c.model.as_deref(),
            Experiment::Navigation(c) => c.model.as_deref(),
        }
    }

    /// `experiments/results/<name>`.
    pub fn default_out(&self) -> PathBuf {
        Path::new("experiments/results").join(self.name())
    }

    fn settings(&self) -> Result<Settings> {
        match self {
            Experiment::Table2(c) => Ok(c.settings()),
            Experiment::Frontier(c) => c.settings(),
            Experiment::Regimes(c) => Ok(c.settings()),
            Experiment::Persistence(c) => Ok(c.settings()),
            Experiment::Navigation(c) => Ok(c.settings()),
        }
    }

    fn config_value(&self) -> std::result::Result<serde_json::Value, serde_json::Error> {
        match self {
            Experiment::Table2(c) => serde_json::to_value(c),
            Experiment::Frontier(c) => serde_json::to_value(c),
            Experiment::Regimes(c) => serde_json::to_value(c),
            Experiment::Persistence(c) => serde_json::to_value(c),
            Experiment::Navigation(c) => serde_json::to_value(c),
        }
    }
}

/// One checked run of an experiment: its plan and seeds 1..=N.
#[derive(Debug)]
pub struct Study {
    experiment: Experiment,
    plan: Plan,
    seeds: Vec<u64>,
}

impl Study {
    /// Checks the experiment's settings into a [`Plan`] (errors name the
    /// field, in `config` when the settings came from a file) and bounds
    /// the work of `seeds` seeds, all before any model is loaded. `seeds_flag`
    /// names where the seed count came from, for the message.
    pub fn new(
        experiment: Experiment,
        seeds: usize,
        seeds_flag: &str,
        config: Option<&Path>,
    ) -> Result<Study> {
        let in_config = |e: Error| match config {
            Some(p) => e.in_file(p),
            None => e,
        };
        let n = limits::check_count(limits::Quantity::Seeds, seeds_flag, seeds)? as u64;
        let plan = Plan::new(experiment.settings().map_err(in_config)?).map_err(in_config)?;
        let seeds: Vec<u64> = (1..=n).collect();
        plan.check_work(&seeds, seeds_flag)?;
        Ok(Study {
            experiment,
            plan,
            seeds,
        })
    }

    pub fn experiment(&self) -> &Experiment {
        &self.experiment
    }

    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    pub fn seeds(&self) -> &[u64] {
        &self.seeds
    }

    /// Checks the memory of running on `threads` threads (see
    /// [`Plan::check_memory`]) before any model is loaded.
    pub fn check_memory(&self, threads: Option<usize>) -> Result<()> {
        self.plan
            .check_memory(self.plan.units(&self.seeds).len(), threads)
    }

    /// The units of `shard` (all if `None`) on `threads` threads.
    pub fn run<M: InverseModel + Sync>(
        &self,
        model: &M,
        shard: Option<Shard>,
        threads: Option<usize>,
        progress: &(dyn Progress + Sync),
    ) -> Result<SweepOutput> {
        run(
            &self.plan,
            model,
            &self.plan.units(&self.seeds),
            shard,
            threads,
            progress,
        )
    }

    /// Number of robot runs in `output`.
    pub fn robot_runs(&self, output: &SweepOutput) -> usize {
        output.rows.len() / self.plan.rows_per_unit().max(1)
    }

    /// Writes a run's outputs into `dir` (see the module docs): a shard's
    /// rows and `sweep.json`, or the whole run's tables.
    pub fn write(&self, output: &SweepOutput, shard: Option<Shard>, dir: &Path) -> Result<()> {
        io::write_json(&dir.join("pairs.json"), &self.plan.pairs())?;
        let files = self.save_maps(&output.maps, dir)?;
        match shard {
            Some(shard) => {
                if self.plan.settings().coverage_every > 0 {
                    let file = dir.join(COVERAGE_FILE);
                    io::write_atomic(&file, &coverage_csv(&file, &output.coverage)?)?;
                }
                let file = dir.join(ROWS_FILE);
                io::write_atomic(&file, &unit_csv(&file, &output.rows)?)?;
                let info = ShardInfo {
                    experiment: self.experiment.clone(),
                    seeds: self.seeds.clone(),
                    shard,
                    files,
                    base_rate: output.base_rate,
                };
                io::write_json(&dir.join(INFO_FILE), &info)
            }
            None => self.write_tables(&output.rows, &output.coverage, output.base_rate, dir),
        }
    }

    /// `config.json` (the config and the IR profile's hash) and the tables
    /// and plots of a complete set of rows.
    fn write_tables(
        &self,
        rows: &[UnitRow],
        coverage: &[CoverageCurve],
        base_rate: Option<f64>,
        dir: &Path,
    ) -> Result<()> {
        io::write_json(&dir.join("config.json"), &self.config_json(base_rate)?)?;
        let seeds = &self.seeds;
        match &self.experiment {
            Experiment::Table2(c) => {
                let rows: Vec<_> = rows.iter().map(|r| r.row.clone()).collect();
                table2::write_tables(c, &self.plan, seeds, &rows, base_rate, dir)
            }
            Experiment::Frontier(c) => frontier::write_tables(c, seeds, rows, base_rate, dir),
            Experiment::Regimes(c) => regimes::write_tables(c, seeds, rows, base_rate, dir),
            Experiment::Persistence(c) => persistence::write_tables(c, seeds, rows, base_rate, dir),
            Experiment::Navigation(c) => {
                navigation::write_tables(c, seeds, rows, coverage, base_rate, dir)
            }
        }
    }

    /// The config as `config.json` records it, with the IR profile's hash
    /// and the model's base rate (the `model` prior's π).
    pub fn config_json(&self, base_rate: Option<f64>) -> Result<serde_json::Value> {
        let mut v = self
            .experiment
            .config_value()
            .map_err(|e| Error::invalid(format!("cannot encode the config: {e}")))?;
        // Only what was used: the keys the axes set per run, and the
        // sections these settings never read, are left out.
        let unused = self.experiment.unused_sections()?;
        let keys = refused_keys(self.experiment.name())
            .iter()
            .map(|(k, _)| *k)
            .chain(unused.iter().map(|(k, _)| k.as_str()));
        for key in keys {
            let (parent, last) = key.rsplit_once('.').unwrap_or(("", key));
            let table = parent
                .split('.')
                .filter(|p| !p.is_empty())
                .try_fold(&mut v, |at, part| at.get_mut(part));
            if let Some(serde_json::Value::Object(m)) = table {
                m.remove(last);
            }
        }
        v["ir_profile_sha256"] = self.plan.settings().map.profile()?.hash().into();
        v["model_base_rate"] = base_rate.into();
        Ok(v)
    }

    /// Every kept map as `maps/<stem>.{pgm,yaml,csv}` with its readings per
    /// cell as `maps/observed-<run>.csv` and its routes as
    /// `routes/<stem>-<planner>.csv` (`pair,x,y`, metres, the waypoints of
    /// each found route in order), and unit 0's maps as
    /// `map-<method>-<prior>.png`; returns the files written (relative to `dir`).
    fn save_maps(&self, maps: &[KeptMap], dir: &Path) -> Result<Vec<String>> {
        let mut files = Vec::new();
        if self.plan.settings().keep != Keep::All {
            return Ok(files);
        }
        let mut counted = Vec::new();
        let maps_dir = dir.join("maps");
        for m in maps {
            let run = run_stem(self, m);
            let stem = format!("{}-{}-{run}", m.method, m.prior);
            // The inverse rules of a run share its readings per cell; a
            // forward map observes the cells its own search left visible.
            let observed = if m.method == crate::mapping::method::FORWARD {
                format!("observed-{stem}.csv")
            } else {
                format!("observed-{run}.csv")
            };
            crate::world::ros_map::save_map_files(
                &m.map,
                &m.observed,
                &observed,
                &maps_dir,
                &stem,
            )?;
            files.extend(["pgm", "yaml", "csv"].map(|e| format!("maps/{stem}.{e}")));
            if !counted.contains(&observed) {
                let text = crate::world::ros_map::counts_csv(&m.observed);
                io::write_string(&maps_dir.join(&observed), &text)?;
                files.push(format!("maps/{observed}"));
                counted.push(observed);
            }
            for (planner, routes) in &m.routes {
                let name = format!("routes/{stem}-{planner}.csv");
                let mut text = String::from("pair,x,y\n");
                for (pair, points) in routes {
                    for p in points {
                        text.push_str(&format!("{pair},{},{}\n", p.x, p.y));
                    }
                }
                io::write_string(&dir.join(&name), &text)?;
                files.push(name);
            }
            if m.unit == 0 {
                let png = format!("map-{}-{}.png", m.method, m.prior);
                self.plot_map(m, &dir.join(&png))?;
                files.push(png);
            }
        }
        Ok(files)
    }

    fn plot_map(&self, m: &KeptMap, file: &Path) -> Result<()> {
        let overlays = [
            Overlay {
                label: format!("{} A* routes", m.route_cells.len()),
                color: PALETTE[1],
                lines: cells_to_world(&m.map, &m.route_cells),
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
            "{} map, {} prior, seed {} ({} iterations)",
            m.method, m.prior, m.seed, m.regime.iterations
        );
        plot_map(&m.map, Some(self.plan.arena()), &title, &overlays, file)
    }
}

/// The units' coverage curves, when the sweep samples them.
const COVERAGE_FILE: &str = "coverage.csv";

/// The part of a kept map's file stem that names its robot run: its seed,
/// and its exploration and iterations where the sweep has several.
fn run_stem(study: &Study, m: &KeptMap) -> String {
    let axes = &study.plan.settings().axes;
    let mut s = String::new();
    if axes.explore.len() > 1 {
        s.push_str(&format!("{}-", m.regime.explore.name()));
    }
    if axes.iterations.len() > 1 {
        s.push_str(&format!("it{}-", m.regime.iterations));
    }
    s.push_str(&format!("seed{}", m.seed));
    s
}

/// The shard folders in a folder, merged: the study they ran (prepared
/// anew), their rows in unit order, and what to copy from them.
pub struct Merged {
    pub study: Study,
    rows: Vec<UnitRow>,
    coverage: Vec<CoverageCurve>,
    base_rate: Option<f64>,
    pairs: Vec<u8>,
    /// (shard folder, file relative to it) for every map file.
    files: Vec<(PathBuf, String)>,
    pub shards: usize,
}

/// Reads the shard folders `shard-I-of-N` of one sweep in `dir` and checks
/// them: all N of the same sweep, every file they list present, the same
/// pairs, every unit's rows once and finite.
pub fn merge(dir: &Path) -> Result<Merged> {
    let folders = find_shards::<Experiment>(dir)?;
    let info = folders[0].1.clone();
    let study = Study::new(info.experiment.clone(), info.seeds.len(), "seeds", None)?;
    if study.seeds != info.seeds {
        return Err(Error::format(
            folders[0].0.join(INFO_FILE),
            "`seeds` must be 1..=N",
        ));
    }
    let pairs = io::read_bytes(&folders[0].0.join("pairs.json"))?;
    let mut shards = Vec::with_capacity(folders.len());
    let mut files = Vec::new();
    let units: Vec<(super::row::Regime, u64)> = study
        .plan
        .units(&study.seeds)
        .iter()
        .map(|u| (u.regime, u.seed))
        .collect();
    let mut coverage = Vec::new();
    let mut owner: std::collections::HashMap<String, PathBuf> = std::collections::HashMap::new();
    for (folder, info) in &folders {
        let rows_file = folder.join(ROWS_FILE);
        let rows = read_unit_rows(&rows_file)?;
        check_finite(&rows_file, &rows)?;
        shards.push(rows);
        if io::read_bytes(&folder.join("pairs.json"))? != pairs {
            return Err(Error::format(
                folder.join("pairs.json"),
                "other start/goal pairs than shard 1's",
            ));
        }
        for f in &info.files {
            if let Some(other) = owner.insert(f.clone(), folder.clone()) {
                return Err(Error::format(
                    folder.join(INFO_FILE),
                    format!("lists `{f}`, which {} lists too", other.display()),
                ));
            }
            files.push((folder.clone(), f.clone()));
        }
        if study.plan.settings().coverage_every > 0 {
            coverage.extend(read_coverage(&folder.join(COVERAGE_FILE), &units)?);
        }
    }
    coverage.sort_by_key(|c| c.unit);
    let n_units = study.plan.units(&study.seeds).len();
    let rows = merge_rows(shards, n_units, study.plan.rows_per_unit())?;
    Ok(Merged {
        study,
        rows,
        coverage,
        base_rate: info.base_rate,
        pairs,
        files,
        shards: folders.len(),
    })
}

impl Merged {
    /// Writes what the unsharded run writes (every file but `timing.json`).
    pub fn write(&self, dir: &Path) -> Result<()> {
        io::write_atomic(&dir.join("pairs.json"), &self.pairs)?;
        for (folder, f) in &self.files {
            io::write_atomic(&dir.join(f), &io::read_bytes(&folder.join(f))?)?;
        }
        self.study
            .write_tables(&self.rows, &self.coverage, self.base_rate, dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shipped(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("experiments/{name}.toml"))
    }

    #[test]
    fn the_shipped_configs_are_the_defaults() {
        for name in ["table2", "frontier", "regimes", "persistence", "navigation"] {
            let file = Experiment::load(name, Some(&shipped(name))).unwrap();
            assert_eq!(
                file,
                Experiment::load(name, None).unwrap(),
                "experiments/{name}.toml"
            );
        }
    }

    #[test]
    fn navigation_refuses_empty_lists_and_unknown_names_by_key() {
        let dir = tempfile::tempdir().unwrap();
        for (text, key) in [
            ("explore = []\n", "explore"),
            ("planners = []\n", "planners"),
            ("iterations = []\n", "iterations"),
            ("rules = []\n", "rules"),
            ("priors = []\n", "priors"),
            ("explore = [\"random\"]\n", "explore"),
            ("planners = [\"rrt\"]\n", "planners"),
            ("[map]\niterations = 10\n", "map.iterations"),
            ("[costmap]\nrobot_radius_m = -1.0\n", "robot_radius_m"),
        ] {
            let path = dir.path().join("nav.toml");
            std::fs::write(&path, text).unwrap();
            let e = Experiment::load("navigation", Some(&path))
                .and_then(|x| Study::new(x, 2, "--seeds", Some(&path)))
                .unwrap_err()
                .to_string();
            assert!(e.contains(key) && e.contains("nav.toml"), "{text:?}: {e}");
            assert_eq!(e.lines().count(), 1, "{e}");
        }
    }
}
