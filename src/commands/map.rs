//! `irmodel map`: explore, sense, predict, fuse (the paper's Fig. 17);
//! writes `map.pgm`/`map.yaml` (ROS map_server; never-observed cells
//! unknown), `map.csv`, `observed.csv` (readings per cell), `map.png`,
//! `coverage.csv`/`coverage.png` (coverage of the local maps against
//! iterations), `trajectory.csv` (simulated runs), `run.json` (with
//! `forward.log_likelihood` for the forward map) and `timing.json`.

use super::{model_dir, model_or_default};
use crate::fusion::PriorChoice;
use crate::mapping::config::{ExplorePolicy, MapConfig, PoseSource};
use crate::mapping::forward::{self, ForwardConfig, Reading};
use crate::mapping::method::Method;
use crate::mapping::survey::{survey_online, survey_recorded, Record};
use crate::plot::curves::{Axes as PlotAxes, Curve};
use crate::plot::map::Overlay;
use crate::robot::khepera::ir::IrSensors;
use crate::robot::khepera::Pose;
use crate::support::error::{Error, Result};
use crate::support::paths;
use crate::support::progress::Progress;
use crate::support::staged::StagedDir;
use crate::support::table::Cell;
use crate::world::arena::Arena;
use crate::world::geometry::Vec2;
use clap::Args;
use std::path::PathBuf;

/// The flags of one mapping run ([`MapConfig`], whose defaults they show).
#[derive(Args)]
pub struct MapConfigArgs {
    /// Sensing iterations.
    #[arg(long, default_value_t = MapConfig::default().iterations)]
    pub iterations: usize,
    /// Seed of the start pose, sensor noise, wheel slip and wander.
    #[arg(long, default_value_t = MapConfig::default().seed)]
    pub seed: u64,
    /// Map cell side in metres.
    #[arg(long, allow_negative_numbers = true, default_value_t = MapConfig::default().resolution)]
    pub resolution: f64,
    /// Snap the dead-reckoning estimate to the true pose every K iterations (0 = never).
    #[arg(long, default_value_t = MapConfig::default().calibrate_every)]
    pub calibrate_every: usize,
    /// Place local maps with the `odometry` estimate or the `truth` pose.
    #[arg(long, default_value = "odometry")]
    pub pose: PoseSource,
    /// How the robot explores: `braitenberg` (the paper's obstacle
    /// avoidance) or `frontier` (drive to the nearest frontier; may stop
    /// before the iterations when none is left).
    #[arg(long, default_value = "braitenberg")]
    pub explore: ExplorePolicy,
    /// IR profile the simulated robot senses with [default: the built-in profile].
    #[arg(long, value_name = "PROFILE.toml")]
    pub ir_profile: Option<String>,
}

impl MapConfigArgs {
    /// The run's settings (the others at their defaults).
    pub fn config(&self) -> MapConfig {
        MapConfig {
            iterations: self.iterations,
            resolution: self.resolution,
            seed: self.seed,
            calibrate_every: self.calibrate_every,
            pose: self.pose,
            explore: self.explore,
            ir_profile: self.ir_profile.clone(),
            ..MapConfig::default()
        }
    }
}

/// Flag of each [`MapConfig`] field, for error messages.
pub const FLAGS: [(&str, &str); 5] = [
    ("iterations", "--iterations"),
    ("forward.passes", "--passes"),
    ("explore", "--explore"),
    ("resolution", "--resolution"),
    ("pose", "--pose"),
];

#[derive(Args)]
pub struct MapArgs {
    /// Fusion rule: bayes, j1–j6, pow:Q, tbayes:W; or `forward`: the map that
    /// best explains all the run's readings under the forward IR model
    /// (Thrun 2003), searched for from the corrected Bayes map.
    #[arg(long, default_value = "j5")]
    pub fusion: String,
    /// The prior readings are fused under: `model` (the model's base rate π:
    /// a reading adds D(p) − D(π), never-observed cells hold π), `paper`
    /// (1/2, the paper's fusion) or a probability P. For `forward`, the
    /// prior occupancy of every cell.
    #[arg(long, default_value = "model")]
    pub prior: String,
    /// Arena to explore (built-in name, arena .toml, or a ROS map .yaml).
    #[arg(long, default_value = "khepera-maze")]
    pub arena: String,
    /// Model folder [default: the built-in models/khepera-12-10-1, trained first if missing].
    #[arg(long)]
    pub model: Option<PathBuf>,
    #[command(flatten)]
    pub map: MapConfigArgs,
    /// Most passes of the forward map's search (it stops sooner at a local maximum).
    #[arg(long, default_value_t = ForwardConfig::default().passes)]
    pub passes: usize,
    /// Map a recorded run instead of simulating one: a CSV of readings at
    /// the poses the robot estimated, in time order, with the columns
    /// `dataset import` reads (x, y, theta_deg, ir0..ir7); `--arena` gives
    /// the grid and the truth the map is scored against.
    #[arg(long, value_name = "RUN.csv", conflicts_with_all = ["iterations", "seed", "calibrate_every", "pose", "explore"])]
    pub recorded: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "experiments/results/map")]
    pub out: PathBuf,
}

/// Iterations between two points of `coverage.csv`.
const COVERAGE_EVERY: usize = 10;

/// The estimated path as polylines broken before every re-calibration
/// (iterations K, 2K, …), where the estimate jumps to the true pose.
fn split_at_calibrations(path: &[Pose], every: usize) -> Vec<Vec<Vec2>> {
    let mut lines = vec![Vec::new()];
    for (i, p) in path.iter().enumerate() {
        if every > 0 && (i + 1) % every == 0 {
            lines.push(Vec::new());
        }
        if let Some(line) = lines.last_mut() {
            line.push(p.position());
        }
    }
    lines
}

/// The readings of a recorded run, in file order.
fn recorded_readings(path: &std::path::Path, arena: &Arena) -> Result<Vec<Reading>> {
    let text = crate::support::io::read_string(path)?;
    // A file without data rows is refused there.
    let samples = crate::data::import::parse_readings(path, &text, arena)?;
    Ok(samples
        .iter()
        .map(|s| Reading {
            pose: s.pose,
            ir: s.ir,
        })
        .collect())
}

pub fn run(a: &MapArgs) -> Result<()> {
    // Everything that can fail on user input is checked before any output is written.
    let mut config = a.map.config();
    config.forward.passes = a.passes;
    config.validate().map_err(|e| e.for_flags(&FLAGS))?;
    let method = Method::parse(&a.fusion).map_err(|e| Error::invalid(format!("--fusion: {e}")))?;
    let choice: PriorChoice = a
        .prior
        .parse()
        .map_err(|e| Error::invalid(format!("--prior: {e}")))?;
    if let Some(rule) = method.rule() {
        crate::experiment::check_own_priors(&[rule], &[choice]).map_err(|_| {
            Error::invalid(format!(
                "--prior {} with --fusion {}: a prior given twice (use --fusion bayes --prior P, or --prior paper)",
                choice.label(),
                rule.name()
            ))
        })?;
    }
    let model = model_dir(a.model.as_deref());
    let mut inputs = vec![paths::named("--model", &model)];
    inputs.extend(paths::name_or_path("--arena", &a.arena));
    inputs.extend(
        a.map
            .ir_profile
            .as_deref()
            .and_then(|p| paths::name_or_path("--ir-profile", p)),
    );
    inputs.extend(a.recorded.as_deref().map(|p| paths::named("--recorded", p)));
    paths::check(&inputs, &[paths::named("--out", &a.out)])?;
    let arena = Arena::load(&a.arena)?;
    let profile = config.profile()?;
    let profile_sha256 = profile.hash();
    let spec = config.grid_spec(&arena)?;
    let ideal = arena.ideal_map(spec);
    crate::evaluation::metrics::check_scorable(&ideal)?;
    let recorded = match &a.recorded {
        Some(p) => Some(recorded_readings(p, &arena)?),
        None => None,
    };
    let iterations = recorded.as_ref().map_or(config.iterations, Vec::len);
    let sensors = IrSensors::new(profile);
    if method == Method::Forward {
        forward::check_setup(&sensors, &config.forward)
            .map_err(|e| Error::invalid(format!("--fusion forward: {}", e.for_flags(&FLAGS))))?;
    }
    // Fusion is online (no local map is kept), but both paths, the
    // readings and trajectory.csv grow with the iterations: about 168
    // bytes each, less than 16 stored cell updates, so the update limit
    // bounds them.
    crate::support::limits::current().check(
        crate::support::limits::Quantity::Updates,
        &format!(
            "{iterations} iterations × 16 (the paths, readings and trajectory.csv kept per iteration)"
        ),
        crate::support::limits::Size::product(&[iterations as u64, 16]),
    )?;
    let staged = StagedDir::new(&a.out)?;
    let model = model_or_default(a.model.as_deref())?;
    let base_rate = crate::mapping::InverseModel::base_rate(&model);
    let prior = choice.resolve(base_rate).map_err(|e| {
        Error::invalid(format!(
            "--prior {}: {}: {e}",
            choice.label(),
            model_dir(a.model.as_deref()).display()
        ))
    })?;
    let scheme = match method {
        Method::Inverse(rule) => (rule, prior),
        Method::Forward => forward::start_scheme(base_rate),
    };
    // Fused online (one evidence grid): memory does not grow with the iterations.
    crate::mapping::reach::check_local_size(&config, model.spec().radius_m)?;
    let bar = super::Bar::new();
    bar.start(iterations as u64, &format!("map {}", method.name()));
    let t0 = std::time::Instant::now();
    let track = crate::evaluation::diagnostics::CoverageTrack::new(&ideal);
    let mut coverage = Vec::new();
    let mut visit = |it: usize, fusion: &crate::fusion::OnlineFusion| {
        bar.advance(1);
        if it.is_multiple_of(COVERAGE_EVERY) || it == iterations {
            coverage.push((it, track.share(fusion.counters())));
        }
    };
    let survey = match &recorded {
        Some(readings) => survey_recorded(spec, &model, &config, readings, &[scheme], &mut visit)?,
        None => survey_online(
            &arena,
            &model,
            &config,
            &[scheme],
            Record {
                path: true,
                readings: method == Method::Forward,
            },
            |it, fusion, _| visit(it, fusion),
        )?,
    };
    // Frontier exploration may end early: its last iteration closes the curve.
    if coverage
        .last()
        .is_none_or(|&(it, _)| it < survey.iterations)
    {
        coverage.push((survey.iterations, track.share(survey.fusion.counters())));
    }
    let survey_seconds = t0.elapsed().as_secs_f64();
    bar.finish();
    let (map, observed, counters, search) = match method {
        Method::Inverse(_) => (
            survey.map(0),
            survey.observed(),
            survey.fusion.counters().clone(),
            None,
        ),
        Method::Forward => {
            let bar = super::Bar::new();
            bar.start(config.forward.passes as u64, "forward passes");
            let t1 = std::time::Instant::now();
            let start = forward::start_map(&survey.map(0).data);
            let f = forward::forward_map(
                spec,
                &sensors,
                &survey.readings,
                &start,
                prior.initial,
                &config.forward,
                |pass, _| {
                    if pass > 0 {
                        bar.advance(1);
                    }
                },
            )?;
            bar.finish();
            let seconds = t1.elapsed().as_secs_f64();
            let counters = f.counters();
            let search = serde_json::json!({
                "log_likelihood": f.log_likelihood,
                "moves": f.moves,
                "passes_run": f.moves.len(),
                "converged": f.converged,
                "settings": config.forward,
                "prior": prior.initial,
                "start": format!("{} under the prior {}", scheme.0.name(), scheme.1.initial),
                "readings": survey.readings.len() * crate::robot::khepera::N_SENSORS,
                "seconds": seconds,
            });
            (f.map, f.reach, counters, Some(search))
        }
    };
    let seconds = t0.elapsed().as_secs_f64();
    let scores = crate::evaluation::metrics::score_with_reference(&map, &ideal)?;
    let diagnostics = crate::evaluation::diagnostics::diagnose(&map, &ideal, &counters, &[])?;
    let out = staged.path();
    crate::world::ros_map::save_map_files(&map, &observed, "observed.csv", out, "map")?;
    crate::support::io::write_string(
        &out.join("observed.csv"),
        &crate::world::ros_map::counts_csv(&observed),
    )?;
    let file = out.join("coverage.csv");
    let rows = coverage
        .iter()
        .map(|&(it, c)| vec![Cell::Count(it as u64), Cell::Real(c)]);
    let csv = crate::support::table::write_cells(&file, &["iteration", "coverage"], rows)?;
    crate::support::io::write_atomic(&file, &csv)?;
    let curve = Curve {
        label: if recorded.is_some() {
            "recorded".to_string()
        } else {
            config.explore.name().to_string()
        },
        dashed: false,
        panel: arena.name.clone(),
        points: coverage
            .iter()
            .map(|&(it, c)| (it as f64, c, 0.0))
            .collect(),
    };
    let axes = PlotAxes {
        title: "Coverage of the free and perimeter cells",
        y_desc: "coverage",
        y: (0.0, 1.0),
        log_x: false,
    };
    crate::plot::curves::plot_curves(&[curve], axes, &out.join("coverage.png"))?;
    let mut overlays = Vec::new();
    if recorded.is_none() {
        crate::support::io::write_string(
            &out.join("trajectory.csv"),
            &crate::mapping::survey::trajectory_csv(&survey.true_path, &survey.estimated_path),
        )?;
        overlays.push(Overlay {
            label: "true path".into(),
            color: crate::plot::PALETTE[2],
            lines: vec![survey.true_path.iter().map(|p| p.position()).collect()],
            endpoints: false,
        });
    }
    overlays.push(Overlay {
        label: if recorded.is_some() {
            "recorded path".into()
        } else {
            "estimated path".into()
        },
        color: crate::plot::PALETTE[1],
        // Broken at each re-calibration, where the estimate jumps to the truth.
        lines: if recorded.is_some() {
            vec![survey.estimated_path.iter().map(|p| p.position()).collect()]
        } else {
            split_at_calibrations(&survey.estimated_path, config.calibrate_every)
        },
        endpoints: false,
    });
    let title = match &a.recorded {
        Some(p) => format!(
            "{} map of {} (recorded {}, {} readings)",
            method.name(),
            arena.name,
            p.display(),
            iterations
        ),
        None => format!(
            "{} map of {} ({} iterations, seed {})",
            method.name(),
            arena.name,
            config.iterations,
            config.seed
        ),
    };
    crate::plot::map::plot_map(&map, Some(&arena), &title, &overlays, &out.join("map.png"))?;
    let mut run = serde_json::json!({
        "fusion": method.name(),
        "prior": choice.label(),
        "prior_evidence": prior.evidence,
        "prior_initial": prior.initial,
        "model_base_rate": base_rate,
        "arena": a.arena,
        "model": model_dir(a.model.as_deref()),
        "model_sha256": model.model_hash(),
        "seed": config.seed,
        "explore": config.explore.name(),
        "iterations_run": survey.iterations,
        "settings": config,
        "ir_profile_sha256": profile_sha256,
        "fused_cells": survey.fused_cells,
        "collisions": survey.collisions,
        "mean_pose_error_m": survey.mean_pose_error_m,
        "fitness": scores.map.fitness,
        "augmented_occupancy": scores.map.augmented_occupancy,
        "cross_entropy": scores.map.cross_entropy,
        "coverage": diagnostics.coverage,
        "wall_recall": diagnostics.wall_recall,
        "free_accuracy": diagnostics.free_accuracy,
        "uninformed": scores.uninformed,
    });
    if let Some(p) = &a.recorded {
        run["recorded"] = serde_json::json!(p);
        for key in ["seed", "explore", "collisions", "mean_pose_error_m"] {
            run.as_object_mut().map(|o| o.remove(key));
        }
    }
    if let Some(search) = search {
        run["forward"] = search;
    }
    crate::support::io::write_json(&out.join("run.json"), &run)?;
    super::write_timing(
        out,
        &serde_json::json!({
            "seconds": seconds,
            "survey_seconds": survey_seconds,
            "iterations_per_second": iterations as f64 / survey_seconds.max(1e-12),
        }),
    )?;
    staged.commit()?;
    // A share of no cells (no wall cell observed yet) is not a number.
    let share = |v: f64| {
        if v.is_nan() {
            "n/a (no such cell observed)".to_string()
        } else {
            format!("{v:.3}")
        }
    };
    eprintln!(
        "wrote {} (fitness {:.4}, augmented occupancy {:.1}, coverage {:.3}, wall recall {}, free accuracy {}; {:.2} s)",
        a.out.display(),
        scores.map.fitness,
        scores.map.augmented_occupancy,
        diagnostics.coverage,
        share(diagnostics.wall_recall),
        share(diagnostics.free_accuracy),
        seconds
    );
    Ok(())
}
