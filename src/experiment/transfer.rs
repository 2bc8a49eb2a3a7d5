//! The transfer report: models trained on one IR profile, or on a
//! randomized family of robots, scored on simulated sweeps of held-out
//! robots drawn from a wider family — the offline stand-in for "a robot
//! you have never seen".
//!
//! Held-out robots: `robots` robots (profile and sensor mounts) drawn from
//! the population spread ([`Spread`]) × `robot_scale` around the default
//! profile (stream `TRANSFER_ROBOTS` of `robot_seed`). Each records scoring
//! sweeps (`targets` × `gaps` × `bearings`, with noise) and, for the
//! calibrated regimes, wall sweeps at other bearings (`calibration_bearings`,
//! other noise) that `calibrate` fits a profile to.
//!
//! Regimes, each a training set of the same design (`arenas`, `points`,
//! `rotations`, `seed`; the same points in every set):
//! - `default`: the default profile, one guess of the sensor;
//! - `randomized`: a fresh robot per pose from the population spread around
//!   the default profile (`dataset --randomize`);
//! - `calibrated-wall`: the profile fitted to the robot's wall sweeps;
//! - `around-wall`: robots drawn around that fit ± its standard errors
//!   (`dataset --randomize around:PROFILE`);
//! - `true`: the held-out robot itself (profile and mounts), the oracle.
//!
//! The first two are trained once, the others once per robot; each set
//! trains every architecture (`12-10-1`: the paper's online SGD;
//! `reference`: the wider network, `reference_steps` Adam steps). The score
//! is the skill (1 − MSE / MSE₀ against the target's own base rate,
//! [`crate::model::evaluate`]) on each robot's scoring sweeps, per target;
//! a regime's gap to `true` is paired by robot (mean ± 95 % CI over robots).

use super::report::format_ci;
use crate::calibration::fit::{calibrate, FitConfig};
use crate::calibration::sweep::{self, parse_target, parse_values, SweepRow, MAX_GAP_MM};
use crate::calibration::target::Target;
use crate::data::dataset::Dataset;
use crate::data::generate::DatasetConfig;
use crate::evaluation::stats::mean_ci95;
use crate::model::plain::PlainNet;
use crate::model::reference::train_reference;
use crate::model::samples::evaluate_sweeps;
use crate::model::{ReferenceConfig, TrainConfig, TrainOutcome};
use crate::robot::khepera::ir::IrSensors;
use crate::robot::khepera::profile::IrProfile;
use crate::robot::khepera::variation::{AroundRule, Randomization, Spread};
use crate::support::error::{Error, Result};
use crate::support::io;
use crate::support::limits::{self, Quantity, Size};
use crate::support::progress::{Progress, Silent};
use crate::support::rng::{rng_for, stream};
use crate::world::arena::Arena;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How a training set is made (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Regime {
    Default,
    Randomized,
    CalibratedWall,
    AroundWall,
    True,
}

impl Regime {
    pub const ALL: [Regime; 5] = [
        Regime::Default,
        Regime::Randomized,
        Regime::CalibratedWall,
        Regime::AroundWall,
        Regime::True,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Regime::Default => "default",
            Regime::Randomized => "randomized",
            Regime::CalibratedWall => "calibrated-wall",
            Regime::AroundWall => "around-wall",
            Regime::True => "true",
        }
    }

    /// Whether the set depends on the held-out robot (one set per robot).
    pub fn per_robot(self) -> bool {
        !matches!(self, Regime::Default | Regime::Randomized)
    }

    fn calibrates(self) -> bool {
        matches!(self, Regime::CalibratedWall | Regime::AroundWall)
    }
}

/// Which learner trains on a set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Architecture {
    /// The paper's 12-10-1, online SGD until the block MSE reaches 0.03.
    #[serde(rename = "12-10-1")]
    Paper,
    /// The reference 12-64-64-1, Adam on mini-batches.
    #[serde(rename = "reference")]
    Reference,
}

impl Architecture {
    pub fn name(self) -> &'static str {
        match self {
            Architecture::Paper => "12-10-1",
            Architecture::Reference => "reference",
        }
    }
}

/// Settings of the transfer experiment; every field has a default, so a
/// config file lists only what it changes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TransferConfig {
    /// Training arenas (built-in names or files), the design in each.
    pub arenas: Vec<String>,
    pub points: usize,
    pub rotations: usize,
    /// Seed of every training set (points, noise, drawn robots) and training.
    pub seed: u64,
    /// Number of held-out robots.
    pub robots: usize,
    pub robot_seed: u64,
    /// The held-out robots' spread: the population's × this.
    pub robot_scale: f64,
    pub regimes: Vec<Regime>,
    pub architectures: Vec<Architecture>,
    /// Adam steps of the reference.
    pub reference_steps: usize,
    /// The 12-10-1 gives up after this many steps (its online training
    /// otherwise stops at the block MSE 0.03).
    pub max_steps: usize,
    /// Scoring sweeps: `wall` and/or `cylinder:RADIUS_MM`, gaps and bearings
    /// as FROM:TO:STEP or lists (mm, degrees).
    pub targets: Vec<String>,
    pub gaps: String,
    pub bearings: String,
    /// Bearings of the wall sweeps the calibrated regimes fit to.
    pub calibration_bearings: String,
    /// Relative tolerance of that fit (`calibrate` uses 1e-10; a robot
    /// whose mounts the IR model cannot express converges slowly to it,
    /// and the profile no longer moves beyond 1e-6).
    pub calibration_tolerance: f64,
    /// The largest gap to `true` the report calls "within" (skill).
    pub tolerance: f64,
}

impl Default for TransferConfig {
    fn default() -> Self {
        let mix = DatasetConfig::recipe("training-mix").expect("the built-in recipe exists");
        TransferConfig {
            arenas: mix.arenas,
            points: mix.points,
            rotations: mix.rotations,
            seed: 1,
            robots: 4,
            robot_seed: 2026,
            robot_scale: 1.5,
            regimes: Regime::ALL.to_vec(),
            architectures: vec![Architecture::Paper, Architecture::Reference],
            reference_steps: 10_000,
            max_steps: TrainConfig::default().max_steps,
            targets: vec!["wall".into(), "cylinder:12.5".into()],
            gaps: "5:43:2".into(),
            bearings: "-180:178:2".into(),
            calibration_bearings: "-179:179:4".into(),
            calibration_tolerance: 1e-6,
            tolerance: 0.05,
        }
    }
}

/// The parsed sweep design of a config.
struct Design {
    targets: Vec<Target>,
    gaps: Vec<f64>,
    bearings: Vec<f64>,
    calibration_bearings: Vec<f64>,
}

impl TransferConfig {
    /// Reads a config file over the defaults; errors name the file and key.
    pub fn load(path: &Path) -> Result<TransferConfig> {
        let config: TransferConfig = io::read_config(path, &TransferConfig::default(), &[], &[])?;
        config.validate().map_err(|e| e.in_file(path))?;
        Ok(config)
    }

    /// Checks every field before any work.
    pub fn validate(&self) -> Result<()> {
        self.design().map(|_| ())
    }

    fn design(&self) -> Result<Design> {
        super::check_unique("regimes", &self.regimes, |r| r.name().to_string())?;
        super::check_unique("architectures", &self.architectures, |a| {
            a.name().to_string()
        })?;
        super::check_unique("targets", &self.targets, |t| t.clone())?;
        if self.arenas.is_empty() {
            return Err(Error::field("arenas", "must name at least one arena"));
        }
        limits::check_count(Quantity::Seeds, "`robots`", self.robots)?;
        if !(self.robot_scale.is_finite()
            && (0.0..=crate::robot::khepera::variation::MAX_SCALE).contains(&self.robot_scale))
        {
            return Err(Error::field(
                "robot_scale",
                format!(
                    "must be in [0, {}], got {}",
                    crate::robot::khepera::variation::MAX_SCALE,
                    self.robot_scale
                ),
            ));
        }
        if !(self.calibration_tolerance > 0.0 && self.calibration_tolerance < 1.0) {
            return Err(Error::field(
                "calibration_tolerance",
                format!("must be in (0, 1), got {}", self.calibration_tolerance),
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance >= 0.0) {
            return Err(Error::field("tolerance", "must be a finite number ≥ 0"));
        }
        ReferenceConfig {
            steps: self.reference_steps,
            ..ReferenceConfig::default()
        }
        .validate()
        .map_err(|e| e.for_flags(&[("steps", "reference_steps")]))?;
        TrainConfig {
            max_steps: self.max_steps,
            ..TrainConfig::default()
        }
        .validate()?;
        let targets = self
            .targets
            .iter()
            .map(|t| parse_target("targets", t))
            .collect::<Result<Vec<_>>>()?;
        let design = Design {
            targets,
            gaps: parse_values("gaps", &self.gaps, 0.0, MAX_GAP_MM)?,
            bearings: parse_values("bearings", &self.bearings, -360.0, 360.0)?,
            calibration_bearings: parse_values(
                "calibration_bearings",
                &self.calibration_bearings,
                -360.0,
                360.0,
            )?,
        };
        let rows = Size::product(&[
            design.targets.len() as u64,
            design.gaps.len() as u64,
            design.bearings.len() as u64,
        ]);
        limits::current().check(Quantity::DatasetRows, "targets × gaps × bearings", rows)?;
        Ok(design)
    }

    /// Number of training runs: the shared sets once, the others per robot,
    /// times the architectures.
    pub fn trainings(&self) -> usize {
        let sets: usize = self
            .regimes
            .iter()
            .map(|r| if r.per_robot() { self.robots } else { 1 })
            .sum();
        sets * self.architectures.len()
    }
}

/// One held-out robot.
pub struct Robot {
    pub sensors: IrSensors,
    /// Scoring sweeps (every target).
    pub scoring: Vec<SweepRow>,
    /// The profile fitted to its wall sweeps (when a regime needs it).
    pub fitted: Option<IrProfile>,
}

/// One score: a model on one robot's sweeps of one target.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TransferRow {
    pub architecture: &'static str,
    pub regime: &'static str,
    /// 1-based held-out robot.
    pub robot: usize,
    pub target: String,
    pub rows: usize,
    pub skill: Option<f64>,
    pub mse: f64,
    pub brier_occupied: Option<f64>,
    pub base_rate: f64,
    /// The model's own held-out validation MSE and training steps.
    pub validation_mse: Option<f64>,
    pub steps: usize,
    pub reached_target: bool,
}

/// A trained model and what it was trained on.
pub struct Trained {
    pub architecture: Architecture,
    pub regime: Regime,
    /// 1-based robot of a per-robot set.
    pub robot: Option<usize>,
    pub outcome: TrainOutcome,
}

impl Trained {
    /// Folder name under `models/`: `12-10-1-randomized`, `reference-true-robot-2`.
    pub fn folder(&self) -> String {
        let mut s = format!("{}-{}", self.architecture.name(), self.regime.name());
        if let Some(r) = self.robot {
            s.push_str(&format!("-robot-{r}"));
        }
        s
    }
}

/// What the experiment yields.
pub struct TransferReport {
    pub robots: Vec<Robot>,
    pub models: Vec<Trained>,
    pub rows: Vec<TransferRow>,
    pub markdown: String,
}

/// A training set to make: its regime and robot (0-based, per-robot sets).
#[derive(Clone, Copy)]
struct SetJob {
    regime: Regime,
    robot: Option<usize>,
}

/// Runs the experiment; `progress` counts training runs.
pub fn run_transfer(
    config: &TransferConfig,
    progress: &(dyn Progress + Sync),
) -> Result<TransferReport> {
    let design = config.design()?;
    let arenas: Vec<Arena> = config
        .arenas
        .iter()
        .map(|a| Arena::load(a))
        .collect::<Result<_>>()?;
    let default = IrProfile::default();
    let held_out = Randomization::population(
        "held-out robots",
        &Spread {
            scale: config.robot_scale,
            ..Spread::default()
        },
    );
    let mut robot_rng = rng_for(config.robot_seed, stream::TRANSFER_ROBOTS);
    let drawn: Vec<IrSensors> = (0..config.robots)
        .map(|_| held_out.draw(&default, &mut robot_rng))
        .collect();
    let calibrates = config.regimes.iter().any(|r| r.calibrates());
    let robots: Vec<Robot> = drawn
        .into_par_iter()
        .enumerate()
        .map(|(k, sensors)| {
            let seed = config.robot_seed.wrapping_add(k as u64);
            let mut noise = rng_for(seed, stream::TRANSFER_SWEEPS);
            let scoring = sweep::simulate(
                &sensors,
                &design.targets,
                &design.gaps,
                &design.bearings,
                Some(&mut noise),
            );
            let fitted = if calibrates {
                let mut noise = rng_for(seed, stream::TRANSFER_CALIBRATION);
                let wall = sweep::simulate(
                    &sensors,
                    &[Target::Wall],
                    &design.gaps,
                    &design.calibration_bearings,
                    Some(&mut noise),
                );
                let fit = FitConfig {
                    tolerance: config.calibration_tolerance,
                    ..FitConfig::default()
                };
                Some(calibrate(&wall, &IrProfile::default(), &fit)?.profile)
            } else {
                None
            };
            Ok(Robot {
                sensors,
                scoring,
                fitted,
            })
        })
        .collect::<Result<_>>()?;

    let jobs: Vec<SetJob> = config
        .regimes
        .iter()
        .flat_map(|&regime| {
            let robots: Vec<Option<usize>> = if regime.per_robot() {
                (0..config.robots).map(Some).collect()
            } else {
                vec![None]
            };
            robots
                .into_iter()
                .map(move |robot| SetJob { regime, robot })
        })
        .collect();
    let base = DatasetConfig {
        arenas: config.arenas.clone(),
        name: None,
        points: config.points,
        rotations: config.rotations,
        seed: config.seed,
        noise: true,
        randomize: None,
    };
    let sets: Vec<Dataset> = jobs
        .par_iter()
        .map(|job| training_set(job, &base, &robots))
        .collect::<Result<_>>()?;

    let runs: Vec<(usize, Architecture)> = (0..jobs.len())
        .flat_map(|s| config.architectures.iter().map(move |&a| (s, a)))
        .collect();
    progress.start(runs.len() as u64, "training");
    let models: Vec<Trained> = runs
        .par_iter()
        .map(|&(s, architecture)| {
            let outcome = train(architecture, &sets[s], &arenas, config)?;
            progress.advance(1);
            Ok(Trained {
                architecture,
                regime: jobs[s].regime,
                robot: jobs[s].robot.map(|r| r + 1),
                outcome,
            })
        })
        .collect::<Result<_>>()?;
    progress.finish();

    let rows: Vec<TransferRow> = models
        .par_iter()
        .flat_map_iter(|m| score(m, &robots))
        .collect();
    let markdown = markdown(config, &rows);
    Ok(TransferReport {
        robots,
        models,
        rows,
        markdown,
    })
}

/// The training set of `job`.
fn training_set(job: &SetJob, base: &DatasetConfig, robots: &[Robot]) -> Result<Dataset> {
    let fitted = || {
        job.robot
            .and_then(|r| robots[r].fitted.clone())
            .ok_or_else(|| Error::invalid("a calibrated regime without a fitted profile"))
    };
    let (sensors, randomize) = match job.regime {
        Regime::Default => (IrSensors::default(), None),
        Regime::Randomized => (
            IrSensors::default(),
            Some(Randomization::population("default", &Spread::default())),
        ),
        Regime::CalibratedWall => (IrSensors::new(fitted()?), None),
        Regime::AroundWall => {
            let profile = fitted()?;
            let r = Randomization::around(
                "around:the profile fitted to the robot's wall sweeps",
                &profile,
                &Spread::default(),
                AroundRule::default(),
            )
            .map_err(Error::invalid)?;
            (IrSensors::new(profile), Some(r))
        }
        Regime::True => {
            let r = job.robot.expect("a per-robot regime has a robot");
            (robots[r].sensors.clone(), None)
        }
    };
    let config = DatasetConfig {
        randomize,
        ..base.clone()
    };
    Dataset::generate(&config, &sensors)
}

fn train(
    architecture: Architecture,
    set: &Dataset,
    arenas: &[Arena],
    config: &TransferConfig,
) -> Result<TrainOutcome> {
    match architecture {
        Architecture::Paper => crate::model::train_arenas(
            set,
            arenas,
            &TrainConfig {
                seed: config.seed,
                max_steps: config.max_steps,
                ..TrainConfig::default()
            },
            &Silent,
        ),
        Architecture::Reference => train_reference(
            set,
            arenas,
            &ReferenceConfig {
                seed: config.seed,
                steps: config.reference_steps,
                ..ReferenceConfig::default()
            },
            &Silent,
        ),
    }
}

/// The rows of model `m`: every robot it is scored on (its own for a
/// per-robot set), every target.
fn score(m: &Trained, robots: &[Robot]) -> Vec<TransferRow> {
    let o = &m.outcome;
    let plain = crate::model::plain::PlainModel {
        net: PlainNet::from_net(&o.model),
        spec: o.config.spec,
        scaling: o.config.scaling,
    };
    let mine: Vec<usize> = match m.robot {
        Some(r) => vec![r - 1],
        None => (0..robots.len()).collect(),
    };
    let mut rows = Vec::new();
    for k in mine {
        for (target, n, e) in evaluate_sweeps(&plain, &robots[k].scoring).by_target {
            let r = e.report();
            rows.push(TransferRow {
                architecture: m.architecture.name(),
                regime: m.regime.name(),
                robot: k + 1,
                target,
                rows: n,
                skill: r.overall.skill,
                mse: r.overall.mse,
                brier_occupied: r.overall.brier_occupied,
                base_rate: r.prior,
                validation_mse: o.validation.as_ref().map(|v| v.overall.mse),
                steps: o.steps,
                reached_target: o.reached_target,
            });
        }
    }
    rows
}

/// The skills of (architecture, regime, target) by robot, in robot order.
fn skills(rows: &[TransferRow], arch: &str, regime: &str, target: &str) -> Vec<(usize, f64)> {
    let mut v: Vec<(usize, f64)> = rows
        .iter()
        .filter(|r| r.architecture == arch && r.regime == regime && r.target == target)
        .filter_map(|r| Some((r.robot, r.skill?)))
        .collect();
    v.sort_by_key(|(k, _)| *k);
    v
}

/// Targets in order of first appearance.
fn targets(rows: &[TransferRow]) -> Vec<String> {
    let mut t: Vec<String> = Vec::new();
    for r in rows {
        if !t.contains(&r.target) {
            t.push(r.target.clone());
        }
    }
    t
}

/// The report: mean skills, paired gaps to `true`, and the matrix by robot.
fn markdown(config: &TransferConfig, rows: &[TransferRow]) -> String {
    let targets = targets(rows);
    let mut s = format!(
        "# Transfer to held-out robots\n\n\
         {} held-out robots drawn from the population spread × {} (robot seed {}); \
         training sets: {} × {} points × {} rotations, seed {}; reference: {} Adam steps. \
         Skill = 1 − MSE/MSE₀ against each target's base rate on each robot's sweeps \
         (mean ± 95 % CI over robots).\n\n",
        config.robots,
        config.robot_scale,
        config.robot_seed,
        config.arenas.join(", "),
        config.points,
        config.rotations,
        config.seed,
        config.reference_steps
    );
    s.push_str("| model | regime |");
    for t in &targets {
        s.push_str(&format!(" skill, {t} |"));
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---|".repeat(targets.len()));
    s.push('\n');
    for a in &config.architectures {
        for r in &config.regimes {
            s.push_str(&format!("| {} | {} |", a.name(), r.name()));
            for t in &targets {
                let v: Vec<f64> = skills(rows, a.name(), r.name(), t)
                    .into_iter()
                    .map(|(_, x)| x)
                    .collect();
                s.push_str(&format!(" {} |", format_ci(&v, 3)));
            }
            s.push('\n');
        }
    }
    if config.regimes.contains(&Regime::True) {
        s.push_str(&format!(
            "\nGap to the model trained on the robot's true profile (regime − true, paired by robot). \
             \"within\": the mean gap is at least −{tol}; \"beyond noise\": the CI excludes −{tol} \
             (above: within for sure; below: short for sure).\n\n| model | regime |",
            tol = config.tolerance
        ));
        for t in &targets {
            s.push_str(&format!(" gap, {t} |"));
        }
        s.push_str("\n|---|---|");
        s.push_str(&"---|".repeat(targets.len()));
        s.push('\n');
        for a in &config.architectures {
            for r in config.regimes.iter().filter(|r| **r != Regime::True) {
                s.push_str(&format!("| {} | {} |", a.name(), r.name()));
                for t in &targets {
                    let truth = skills(rows, a.name(), "true", t);
                    let gaps: Vec<f64> = skills(rows, a.name(), r.name(), t)
                        .into_iter()
                        .filter_map(|(k, x)| {
                            truth.iter().find(|(j, _)| *j == k).map(|(_, y)| x - y)
                        })
                        .collect();
                    let (m, h) = mean_ci95(&gaps);
                    let verdict = if !m.is_finite() {
                        ""
                    } else if h.is_finite() && m - h > -config.tolerance {
                        " within, beyond noise"
                    } else if h.is_finite() && m + h < -config.tolerance {
                        " short, beyond noise"
                    } else if m >= -config.tolerance {
                        " within"
                    } else {
                        " short"
                    };
                    s.push_str(&format!(" {}{verdict} |", format_ci(&gaps, 3)));
                }
                s.push('\n');
            }
        }
    }
    s.push_str("\nBy robot (skill):\n\n| model | regime | target |");
    for k in 1..=config.robots {
        s.push_str(&format!(" robot {k} |"));
    }
    s.push_str("\n|---|---|---|");
    s.push_str(&"---|".repeat(config.robots));
    s.push('\n');
    for a in &config.architectures {
        for r in &config.regimes {
            for t in &targets {
                s.push_str(&format!("| {} | {} | {t} |", a.name(), r.name()));
                let v = skills(rows, a.name(), r.name(), t);
                for k in 1..=config.robots {
                    match v.iter().find(|(j, _)| *j == k) {
                        Some((_, x)) => s.push_str(&format!(" {x:.3} |")),
                        None => s.push_str(" – |"),
                    }
                }
                s.push('\n');
            }
        }
    }
    s
}

/// The CSV of every row.
pub fn transfer_csv(rows: &[TransferRow]) -> String {
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6}"));
    let mut s = String::from(
        "architecture,regime,robot,target,rows,skill,mse,brier_occupied,base_rate,validation_mse,steps,reached_target\n",
    );
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{:.6},{},{:.6},{},{},{}\n",
            r.architecture,
            r.regime,
            r.robot,
            r.target,
            r.rows,
            opt(r.skill),
            r.mse,
            opt(r.brier_occupied),
            r.base_rate,
            opt(r.validation_mse),
            r.steps,
            r.reached_target
        ));
    }
    s
}

/// One held-out robot as recorded in `robots.json`.
#[derive(Serialize)]
struct RobotRecord<'a> {
    robot: usize,
    profile: &'a IrProfile,
    /// Each sensor's looking direction (degrees) and rim position (mm),
    /// robot frame, sensor 0 first.
    mounts: Vec<(f64, [f64; 2])>,
    fitted_to_wall: Option<&'a IrProfile>,
}

impl TransferReport {
    /// Writes `transfer.md`, `transfer.csv`, `transfer.png`, `robots.json`,
    /// `config.json` and every model folder under `models/`.
    pub fn write(&self, config: &TransferConfig, dir: &Path) -> Result<()> {
        io::write_string(&dir.join("transfer.md"), &self.markdown)?;
        io::write_string(&dir.join("transfer.csv"), &transfer_csv(&self.rows))?;
        io::write_json(&dir.join("config.json"), config)?;
        let robots: Vec<RobotRecord> = self
            .robots
            .iter()
            .enumerate()
            .map(|(k, r)| RobotRecord {
                robot: k + 1,
                profile: &r.sensors.model,
                mounts: r
                    .sensors
                    .mounts()
                    .iter()
                    .map(|m| {
                        (
                            m.direction.to_degrees(),
                            [m.position.x * 1000.0, m.position.y * 1000.0],
                        )
                    })
                    .collect(),
                fitted_to_wall: r.fitted.as_ref(),
            })
            .collect();
        io::write_json(&dir.join("robots.json"), &robots)?;
        for m in &self.models {
            let folder = dir.join("models").join(m.folder());
            std::fs::create_dir_all(&folder).map_err(|e| Error::io(&folder, e))?;
            crate::model::save(&m.outcome, &folder)?;
        }
        let targets = targets(&self.rows);
        let panels: Vec<crate::plot::transfer::Panel> = targets
            .iter()
            .map(|t| crate::plot::transfer::Panel {
                title: format!("skill on held-out robots: {t}"),
                series: config
                    .architectures
                    .iter()
                    .map(|a| crate::plot::transfer::Series {
                        label: a.name().to_string(),
                        skills: config
                            .regimes
                            .iter()
                            .map(|r| {
                                skills(&self.rows, a.name(), r.name(), t)
                                    .into_iter()
                                    .map(|(_, x)| x)
                                    .collect()
                            })
                            .collect(),
                    })
                    .collect(),
            })
            .collect();
        let regimes: Vec<&str> = config.regimes.iter().map(|r| r.name()).collect();
        crate::plot::transfer::plot_transfer(&panels, &regimes, &dir.join("transfer.png"))
    }
}
