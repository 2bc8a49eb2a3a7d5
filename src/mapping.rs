//! The mapping loop of the paper's Fig. 17 (Sec. 4).
//!
//! For each sensing iteration: the robot moves under Braitenberg avoidance;
//! the 8 IR readings and the encoder ticks are read; the pose is estimated
//! by dead reckoning (re-calibrated at known points every K iterations); the
//! inverse sensor model gives the local map — P(occupied) for every global
//! cell whose centre lies within the local-map radius of the estimated pose,
//! in one batched call; those cells are fused with the chosen rule (one
//! addition of pseudo-information per cell, eq. 11/15) and written back.
//! The global map starts at P = 1/2 everywhere.

use crate::arena::Arena;
use crate::error::{Error, Result};
use crate::fusion::{Clamp, EvidenceGrid, OnlineFusion, Rule};
use crate::geometry::Vec2;
use crate::grid::{Grid, GridSpec, ProbabilityGrid};
use crate::khepera::ir::{IrProfile, IrSensors};
use crate::khepera::sim::{random_free_pose, ExploreConfig, Explorer};
use crate::khepera::{IrReading, Pose};
use crate::rng::{rng_for, stream};
use serde::{Deserialize, Serialize};

/// An inverse sensor model: P(occupied) of cells (robot frame) given a reading.
pub trait InverseModel {
    /// Radius of the local map around the robot centre (m).
    fn radius_m(&self) -> f64;
    /// P(occupied) for each cell centre `cells` (robot frame, x forward, y left).
    fn predict(&self, ir: &IrReading, cells: &[Vec2]) -> Vec<f64>;
}

impl InverseModel for crate::model::InverseSensorModel {
    fn radius_m(&self) -> f64 {
        self.spec().radius_m
    }
    fn predict(&self, ir: &IrReading, cells: &[Vec2]) -> Vec<f64> {
        crate::model::InverseSensorModel::predict(self, ir, cells)
    }
}

/// Which pose the local maps are placed with: `odometry` or `truth`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PoseSource {
    /// Dead reckoning from the encoders (re-calibrated every K iterations).
    Odometry,
    /// The true pose (no odometry error), for ablations.
    Truth,
}

impl std::str::FromStr for PoseSource {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "odometry" => Ok(PoseSource::Odometry),
            "truth" => Ok(PoseSource::Truth),
            _ => Err(Error::field(
                "pose",
                format!("must be `odometry` or `truth`, got `{s}`"),
            )),
        }
    }
}

/// Settings of one mapping run: the `map` command's flags and the map keys
/// of the experiment configs. Defaults (the paper's run) are in [`Default`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MapConfig {
    /// Sensing iterations (the paper: 1000).
    pub iterations: usize,
    /// Cell side of the global map (m).
    pub resolution: f64,
    /// Cells of wall around the arena in the map.
    pub margin_cells: usize,
    /// Seed of the start pose, sensor noise, wheel slip and wander (set by
    /// `--seed` or per experiment seed, so not a config key).
    #[serde(skip)]
    pub seed: u64,
    /// Snap the dead-reckoning estimate to the true pose every K iterations (0 = never).
    pub calibrate_every: usize,
    pub pose: PoseSource,
    /// Per-update clamp of the accumulated evidence, an **ablation**
    /// (`clamp = [lo, hi]`); none by default: readings are bounded instead
    /// ([`crate::fusion::bound`]).
    pub clamp: Option<Clamp>,
    pub explore: ExploreConfig,
    /// IR profile the simulated robot senses with: a profile file
    /// (`irmodel calibrate` writes one); `None`: the built-in default.
    pub ir_profile: Option<String>,
}

/// Default K of `--calibrate-every`: every 50 iterations (about 0.5 m of travel).
pub const DEFAULT_CALIBRATE_EVERY: usize = 50;

impl MapConfig {
    /// Checks every setting; errors name the field.
    pub fn validate(&self) -> Result<()> {
        crate::limits::check_resolution("resolution", self.resolution)?;
        if self.iterations == 0 {
            return Err(Error::field("iterations", "must be at least 1"));
        }
        self.explore.validate().map_err(|e| e.within("explore"))?;
        // Every iteration updates at least one cell: a bound checked before
        // the model (and so the local map's size) is known.
        crate::limits::current().check(
            crate::limits::Quantity::Updates,
            "`iterations` (one cell update each at the least)",
            self.iterations,
        )?;
        Ok(())
    }

    /// The map's grid on `arena`, after [`MapConfig::validate`]; its size is
    /// checked ([`Arena::checked_grid_spec`]), so callers can refuse bad
    /// settings before loading or training a model.
    pub fn grid_spec(&self, arena: &Arena) -> Result<GridSpec> {
        self.validate()?;
        arena.checked_grid_spec("resolution", self.resolution, self.margin_cells)
    }
}

impl Default for MapConfig {
    fn default() -> Self {
        MapConfig {
            iterations: 1000,
            resolution: 0.005,
            margin_cells: 2,
            seed: 1,
            calibrate_every: DEFAULT_CALIBRATE_EVERY,
            pose: PoseSource::Odometry,
            clamp: None,
            explore: ExploreConfig::default(),
            ir_profile: None,
        }
    }
}

impl MapConfig {
    /// The IR profile of [`MapConfig::ir_profile`] (read from its file).
    pub fn profile(&self) -> Result<IrProfile> {
        self.ir_profile
            .as_deref()
            .map_or_else(|| Ok(IrProfile::default()), IrProfile::load)
    }
}

/// One sensing iteration's local map placed on the global grid: the flat
/// indices of the cells within reach and their predicted P(occupied).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LocalMap {
    pub cells: Vec<usize>,
    pub p: Vec<f64>,
}

/// What the robot gathered: the local maps of every iteration, in order, and
/// where it really was. The fusion rule is applied afterwards
/// ([`Survey::fuse`]), so several rules can be compared on the very same
/// readings.
#[derive(Clone, Debug)]
pub struct Survey {
    pub spec: GridSpec,
    pub local_maps: Vec<LocalMap>,
    pub true_path: Vec<Pose>,
    pub estimated_path: Vec<Pose>,
    /// Steps whose translation a wall blocked.
    pub collisions: u64,
    /// Mean distance between the pose used for mapping and the true one (m).
    pub mean_pose_error_m: f64,
}

impl Survey {
    /// Fuses the local maps cell by cell into a global map that starts at
    /// P = 1/2 (eq. 11/15: one addition of pseudo-information per cell).
    pub fn fuse(&self, rule: Rule, clamp: Option<Clamp>) -> ProbabilityGrid {
        let mut evidence = EvidenceGrid::new(rule, self.spec.len(), clamp);
        for lm in &self.local_maps {
            for (&i, &p) in lm.cells.iter().zip(&lm.p) {
                evidence.fuse(i, p);
            }
        }
        Grid {
            spec: self.spec,
            data: evidence.probabilities(),
        }
    }

    /// The true and estimated poses of every iteration as CSV ([`trajectory_csv`]).
    pub fn trajectory_csv(&self) -> String {
        trajectory_csv(&self.true_path, &self.estimated_path)
    }

    /// Number of cell updates over the whole run.
    pub fn fused_cells(&self) -> usize {
        self.local_maps.iter().map(|l| l.cells.len()).sum()
    }
}

/// The true and estimated poses of every iteration as CSV (theta in degrees).
pub fn trajectory_csv(true_path: &[Pose], estimated_path: &[Pose]) -> String {
    let mut out = String::from("iteration,true_x,true_y,true_theta,est_x,est_y,est_theta\n");
    for (i, (t, e)) in true_path.iter().zip(estimated_path).enumerate() {
        out.push_str(&format!(
            "{},{:.6},{:.6},{:.3},{:.6},{:.6},{:.3}\n",
            i + 1,
            t.x,
            t.y,
            t.theta.to_degrees(),
            e.x,
            e.y,
            e.theta.to_degrees()
        ));
    }
    out
}

/// The global cells whose centres lie within `radius` of `pose`, as flat
/// indices, with their centres in the robot frame of `pose`.
pub fn cells_in_reach(
    spec: &GridSpec,
    pose: &Pose,
    radius: f64,
    out_idx: &mut Vec<usize>,
    out_local: &mut Vec<Vec2>,
) {
    out_idx.clear();
    out_local.clear();
    let res = spec.resolution;
    let lo_c = ((pose.x - radius - spec.origin.x) / res).floor().max(0.0) as usize;
    let lo_r = ((pose.y - radius - spec.origin.y) / res).floor().max(0.0) as usize;
    let hi_c = (((pose.x + radius - spec.origin.x) / res).ceil().max(0.0) as usize).min(spec.width);
    let hi_r =
        (((pose.y + radius - spec.origin.y) / res).ceil().max(0.0) as usize).min(spec.height);
    let (s, c) = (-pose.theta).sin_cos();
    for row in lo_r..hi_r {
        for col in lo_c..hi_c {
            let d = spec.center(col, row) - pose.position();
            if d.dot(d) <= radius * radius {
                out_idx.push(spec.index(col, row));
                out_local.push(Vec2::new(c * d.x - s * d.y, s * d.x + c * d.y));
            }
        }
    }
}

/// Checks the work of one sensing iteration before a run starts: a local
/// map of `radius` at the map's resolution covers at most (2⌈R/res⌉ + 1)²
/// cells, within the local-map limit ([`crate::limits`]). Returns that
/// bound.
pub fn check_local_size(config: &MapConfig, radius: f64) -> Result<usize> {
    let l = crate::limits::current();
    let side = crate::limits::count((radius / config.resolution).ceil())
        .and_then(|n| n.checked_mul(2)?.checked_add(1))
        .unwrap_or(u64::MAX);
    let what = format!(
        "local map of radius {radius} m at `resolution` {} m",
        config.resolution
    );
    l.check(
        crate::limits::Quantity::LocalCells,
        &what,
        crate::limits::Size::product(&[side, side]),
    )
}

/// Checks the work of a stored survey before it starts: the local map is
/// within its limit ([`check_local_size`]) and iterations × that many cell
/// updates are stored, within the update limit ([`crate::limits`]). An
/// online run ([`survey_online`]) stores no updates and checks only the
/// local map.
pub fn check_survey_size(config: &MapConfig, radius: f64) -> Result<()> {
    let l = crate::limits::current();
    let cells = check_local_size(config, radius)?;
    l.check(
        crate::limits::Quantity::Updates,
        &format!(
            "`iterations` {} × up to {cells} cells per local map",
            config.iterations
        ),
        crate::limits::Size::product(&[config.iterations as u64, cells as u64]),
    )?;
    Ok(())
}

/// One sensing iteration as the loop hands it on: its local map (bounded
/// readings, [`crate::fusion::bound`]), the true pose and the pose used.
pub struct Sensed<'a> {
    pub cells: &'a [usize],
    pub p: &'a [f64],
    pub true_pose: Pose,
    pub pose: Pose,
}

/// What a run reports besides its local maps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunStats {
    pub spec: GridSpec,
    /// Steps whose translation a wall blocked.
    pub collisions: u64,
    /// Mean distance between the pose used for mapping and the true one (m).
    pub mean_pose_error_m: f64,
}

/// The loop of Fig. 17 up to the local map: runs the robot in `arena` for
/// `config.iterations` sensing iterations, turns every reading into a
/// local map with `model` (one batched call per reading), bounds it, and
/// hands it to `visit` with the iteration number.
pub fn explore<M: InverseModel>(
    arena: &Arena,
    model: &M,
    config: &MapConfig,
    mut visit: impl FnMut(usize, Sensed<'_>),
) -> Result<RunStats> {
    let spec = config.grid_spec(arena)?;
    let radius = model.radius_m();
    check_local_size(config, radius)?;
    let start = random_free_pose(arena, 0.02, &mut rng_for(config.seed, stream::START))?;
    let mut robot = Explorer::new(
        arena,
        start,
        IrSensors::new(config.profile()?),
        config.explore,
        config.seed,
    );
    let (mut cells, mut local) = (Vec::new(), Vec::new());
    let mut err_sum = 0.0;
    for it in 1..=config.iterations {
        let step = robot.step(arena);
        let mut estimate = step.estimate;
        if config.calibrate_every > 0 && it % config.calibrate_every == 0 {
            robot.calibrate();
            estimate = step.true_pose;
        }
        let pose = match config.pose {
            PoseSource::Odometry => estimate,
            PoseSource::Truth => step.true_pose,
        };
        err_sum += (pose.position() - step.true_pose.position()).norm();
        cells_in_reach(&spec, &pose, radius, &mut cells, &mut local);
        let p = crate::fusion::bound_readings(model.predict(&step.ir, &local));
        visit(
            it,
            Sensed {
                cells: &cells,
                p: &p,
                true_pose: step.true_pose,
                pose,
            },
        );
    }
    Ok(RunStats {
        spec,
        collisions: robot.drive.collisions,
        mean_pose_error_m: err_sum / config.iterations as f64,
    })
}

/// Runs [`explore`] and keeps every local map and both paths, so that
/// several rules can be fused afterwards ([`Survey::fuse`]). Memory grows
/// with the iterations; [`survey_online`] does not.
pub fn survey<M: InverseModel>(
    arena: &Arena,
    model: &M,
    config: &MapConfig,
    mut progress: impl FnMut(usize),
) -> Result<Survey> {
    config.grid_spec(arena)?;
    check_survey_size(config, model.radius_m())?;
    let (mut local_maps, mut true_path, mut estimated_path) = (Vec::new(), Vec::new(), Vec::new());
    let stats = explore(arena, model, config, |it, s| {
        local_maps.push(LocalMap {
            cells: s.cells.to_vec(),
            p: s.p.to_vec(),
        });
        true_path.push(s.true_pose);
        estimated_path.push(s.pose);
        progress(it);
    })?;
    Ok(Survey {
        spec: stats.spec,
        local_maps,
        true_path,
        estimated_path,
        collisions: stats.collisions,
        mean_pose_error_m: stats.mean_pose_error_m,
    })
}

/// What an online robot run leaves behind: every rule's evidence grid with
/// the shared counters (memory `rules × cells`, whatever the iterations).
#[derive(Clone, Debug)]
pub struct OnlineSurvey {
    pub spec: GridSpec,
    pub fusion: OnlineFusion,
    /// The true and the estimated path, if asked for (they grow with the
    /// iterations, 48 bytes per iteration).
    pub true_path: Vec<Pose>,
    pub estimated_path: Vec<Pose>,
    /// Number of cell updates over the whole run.
    pub fused_cells: u64,
    pub collisions: u64,
    /// Mean distance between the pose used for mapping and the true one (m).
    pub mean_pose_error_m: f64,
}

impl OnlineSurvey {
    /// The map of rule number `k`.
    pub fn map(&self, k: usize) -> ProbabilityGrid {
        Grid {
            spec: self.spec,
            data: self.fusion.probabilities(k),
        }
    }
}

/// Runs [`explore`] and fuses every local map into one evidence grid per
/// rule of `rules` as soon as it is read, then drops it, so memory does not
/// grow with the iterations (the paths are kept only if `keep_path`).
/// The per-update clamp is `config.clamp` (an ablation; `None` by default).
pub fn survey_online<M: InverseModel>(
    arena: &Arena,
    model: &M,
    config: &MapConfig,
    rules: &[Rule],
    keep_path: bool,
    mut progress: impl FnMut(usize),
) -> Result<OnlineSurvey> {
    let len = config.grid_spec(arena)?.len();
    let mut fusion = OnlineFusion::new(rules, len, config.clamp);
    let (mut true_path, mut estimated_path, mut fused_cells) = (Vec::new(), Vec::new(), 0u64);
    let stats = explore(arena, model, config, |it, s| {
        fusion.update(s.cells, s.p);
        fused_cells += s.cells.len() as u64;
        if keep_path {
            true_path.push(s.true_pose);
            estimated_path.push(s.pose);
        }
        progress(it);
    })?;
    Ok(OnlineSurvey {
        spec: stats.spec,
        fusion,
        true_path,
        estimated_path,
        fused_cells,
        collisions: stats.collisions,
        mean_pose_error_m: stats.mean_pose_error_m,
    })
}

/// The whole Fig. 17 loop: [`survey`] then [`Survey::fuse`] with `rule`.
pub fn build_map<M: InverseModel>(
    arena: &Arena,
    model: &M,
    rule: Rule,
    config: &MapConfig,
    progress: impl FnMut(usize),
) -> Result<(Survey, ProbabilityGrid)> {
    let s = survey(arena, model, config, progress)?;
    let map = s.fuse(rule, config.clamp);
    Ok((s, map))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A model that says "probably free" everywhere.
    struct Constant(f64);
    impl InverseModel for Constant {
        fn radius_m(&self) -> f64 {
            0.05
        }
        fn predict(&self, _ir: &IrReading, cells: &[Vec2]) -> Vec<f64> {
            vec![self.0; cells.len()]
        }
    }

    #[test]
    fn reach_cells_are_within_radius_and_rotate_into_the_robot_frame() {
        let spec = GridSpec {
            width: 40,
            height: 40,
            resolution: 0.01,
            origin: Vec2::new(0.0, 0.0),
        };
        let pose = Pose::new(0.2, 0.2, std::f64::consts::FRAC_PI_2);
        let (mut idx, mut local) = (Vec::new(), Vec::new());
        cells_in_reach(&spec, &pose, 0.05, &mut idx, &mut local);
        assert!(idx.len() > 70 && idx.len() < 90, "{}", idx.len()); // π·5² ≈ 78.5
        for (i, l) in idx.iter().zip(&local) {
            let (c, r) = spec.col_row(*i);
            let w = pose.to_world(*l);
            assert!((w - spec.center(c, r)).norm() < 1e-12);
            assert!(l.norm() <= 0.05 + 1e-12);
        }
    }

    #[test]
    fn fuses_only_cells_near_the_path_and_is_deterministic() {
        let arena = Arena::load("khepera-maze").unwrap();
        let config = MapConfig {
            iterations: 200,
            pose: PoseSource::Truth,
            ..Default::default()
        };
        let run_once = || {
            build_map(
                &arena,
                &Constant(0.3),
                Rule::Bayes { prior: 0.5 },
                &config,
                |_| {},
            )
            .unwrap()
        };
        let (run, map) = run_once();
        assert_eq!(run.true_path.len(), 200);
        assert_eq!(run.mean_pose_error_m, 0.0);
        assert!(run.fused_cells() > 200 * 200);
        let spec = map.spec;
        let mut touched = 0;
        for (i, p) in map.data.iter().enumerate() {
            if *p == 0.5 {
                continue;
            }
            touched += 1;
            assert!(*p <= 0.3 + 1e-12, "fused 0.3 at least once: at most 0.3");
            let (c, r) = spec.col_row(i);
            let near = run
                .true_path
                .iter()
                .any(|q| (q.position() - spec.center(c, r)).norm() <= 0.05 + 1e-9);
            assert!(near, "cell {c},{r} fused far from the path");
        }
        assert!(touched > 500, "{touched}");
        let (_, again) = run_once();
        assert_eq!(map.data, again.data, "same seed, same map");
        assert!(!arena.disc_collides(run.true_path[199].position(), crate::khepera::BODY_RADIUS));
    }
}
