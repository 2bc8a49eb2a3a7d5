//! A training set: poses and the 8 IR readings of each, with the manifest
//! that says what the set is (its arenas, design, robot and IR profile),
//! and its folder format.
//!
//! Only poses and readings are stored: the true local map of any pose comes
//! from the arena, so the set stays small and the same format can hold
//! readings taken on a real robot at measured poses.
//!
//! A set may span several arenas (`arenas` in the manifest): each arena's
//! points are numbered after the previous arena's, and each sample's true
//! local map comes from its own arena. A single-arena manifest has no
//! `arenas` entry.
//!
//! Files: `poses.csv` (columns `point,rotation,x,y,theta,ir0..ir7`; x, y in
//! metres, theta in degrees CCW from +x) and `manifest.json`. Generation is
//! [`super::generate`]; sets recorded on a robot, [`super::import`].

use crate::robot::khepera::variation::Randomization;
use crate::robot::khepera::{IrReading, Pose, RobotParams, IR_MAX, N_SENSORS};
use crate::support::error::{Error, Result};
use crate::support::io;
use crate::support::limits::{self, Size};
use crate::world::arena::Arena;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// File names inside a dataset folder.
pub const MANIFEST_FILE: &str = "manifest.json";
pub const POSES_FILE: &str = "poses.csv";

/// Version of the on-disk format written by [`Dataset::save`].
pub const FORMAT_VERSION: u32 = 1;

/// One pose and its readings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub point: usize,
    pub rotation: usize,
    pub pose: Pose,
    pub ir: IrReading,
}

/// What kind of surface a training point faces (for stratified sampling).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Feature {
    StraightWall,
    ConvexCorner,
    ConcaveCorner,
    Curved,
}

/// One arena of a dataset and the range of point ids made in it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArenaPart {
    /// Built-in name or file, as given.
    pub arena: String,
    pub arena_name: String,
    /// Point ids `first_point .. first_point + points`.
    pub first_point: usize,
    pub points: usize,
}

/// `manifest.json`: what the set is and how it was made.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub format_version: u32,
    /// The arena (built-in name or file); for a multi-arena set, the set's
    /// name (a recipe name, or the arenas joined by `+`).
    pub arena: String,
    pub arena_name: String,
    /// The arenas of a multi-arena set, in order; absent for one arena.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub arenas: Vec<ArenaPart>,
    pub seed: u64,
    pub points: usize,
    pub rotations: usize,
    pub rows: usize,
    pub noise: bool,
    pub robot: RobotParams,
    /// Number of points per feature kind and distance band.
    pub strata: Vec<(Feature, String, usize)>,
    /// Where the readings come from (manifests without it are simulated).
    #[serde(default)]
    pub source: Source,
    /// SHA-256 of the IR profile the readings were simulated with
    /// ([`crate::robot::khepera::profile::IrProfile::hash`]); none for imported readings.
    #[serde(default)]
    pub ir_profile_sha256: Option<String>,
    /// The distributions the robots were drawn from, for a randomized set
    /// (`robot.ir` is their centre); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub randomization: Option<Randomization>,
}

/// Where a dataset's readings come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Simulated by `irmodel dataset`.
    #[default]
    Simulated,
    /// Recorded on a robot and read by `irmodel dataset import`.
    Imported,
}

impl Manifest {
    /// The set's arenas: `arenas`, or the one arena with all points.
    pub fn parts(&self) -> Vec<ArenaPart> {
        if !self.arenas.is_empty() {
            return self.arenas.clone();
        }
        vec![ArenaPart {
            arena: self.arena.clone(),
            arena_name: self.arena_name.clone(),
            first_point: 0,
            points: self.points,
        }]
    }
}

/// A loaded or generated training set.
#[derive(Clone, Debug, PartialEq)]
pub struct Dataset {
    pub manifest: Manifest,
    pub samples: Vec<Sample>,
}

impl Dataset {
    /// The `poses.csv` text.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write;
        let mut out = String::with_capacity(64 * (self.samples.len() + 1));
        out.push_str("point,rotation,x,y,theta,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7\n");
        // Written in place (no string per field): 10^6 rows in well under a second.
        for s in &self.samples {
            let theta = s.pose.theta.to_degrees();
            let theta = if theta < 0.0 { theta + 360.0 } else { theta };
            let _ = write!(
                out,
                "{},{},{:.6},{:.6},{:.4}",
                s.point, s.rotation, s.pose.x, s.pose.y, theta
            );
            for r in s.ir {
                let _ = write!(out, ",{r}");
            }
            out.push('\n');
        }
        out
    }

    /// Writes `poses.csv` and `manifest.json` into `dir` (atomically).
    pub fn save(&self, dir: &Path) -> Result<()> {
        io::write_string(&dir.join(POSES_FILE), &self.to_csv())?;
        io::write_json(&dir.join(MANIFEST_FILE), &self.manifest)
    }

    /// Reads a dataset folder, checking every row; errors name the file and
    /// line. The arena the manifest names is loaded (it must still have the
    /// name the set was made in), and every row's pose must lie in its free
    /// space; point and rotation ids must be below the manifest's counts.
    pub fn load(dir: &Path) -> Result<Dataset> {
        if !dir.is_dir() {
            return Err(Error::invalid(format!(
                "{}: no such dataset folder (`irmodel dataset` makes one)",
                dir.display()
            )));
        }
        let manifest_path = dir.join(MANIFEST_FILE);
        if !manifest_path.is_file() {
            return Err(Error::format(
                dir,
                format!(
                    "no {MANIFEST_FILE}: a dataset folder holds {MANIFEST_FILE} and {POSES_FILE}"
                ),
            ));
        }
        let manifest = Manifest::parse(&manifest_path, &io::read_string(&manifest_path)?)?;
        let parts = manifest.parts();
        let arenas = load_arenas(&parts, &manifest_path)?;
        let csv_path = dir.join(POSES_FILE);
        let text = io::read_string(&csv_path)?;
        let samples = parse_poses_with(&csv_path, &text, |s| {
            check_sample(&manifest, &parts, &arenas, s)
        })?;
        if samples.len() != manifest.rows {
            return Err(Error::format(
                &csv_path,
                format!(
                    "{} rows, but manifest.json says {}",
                    samples.len(),
                    manifest.rows
                ),
            ));
        }
        Ok(Dataset { manifest, samples })
    }

    /// For each sample, the index into [`Manifest::parts`] of its arena;
    /// an error names the first sample whose point belongs to no arena.
    pub fn arena_indices(&self) -> Result<Vec<usize>> {
        let parts = self.manifest.parts();
        if parts.len() == 1 {
            return Ok(vec![0; self.samples.len()]);
        }
        self.samples
            .iter()
            .enumerate()
            .map(|(i, s)| {
                parts
                    .iter()
                    .position(|p| (p.first_point..p.first_point + p.points).contains(&s.point))
                    .ok_or_else(|| {
                        Error::invalid(format!(
                            "poses.csv row {}: point {} is in none of the manifest's arenas",
                            i + 2,
                            s.point
                        ))
                    })
            })
            .collect()
    }

    /// The arenas the set was made in (in [`Manifest::parts`] order), as
    /// its manifest names them; refused if an arena file now holds an arena
    /// of another name.
    pub fn arenas(&self, dir: &Path) -> Result<Vec<Arena>> {
        load_arenas(&self.manifest.parts(), &dir.join(MANIFEST_FILE))
    }

    /// SHA-256 of the `poses.csv` content (recorded with trained models).
    pub fn hash(&self) -> String {
        io::sha256_hex(self.to_csv().as_bytes())
    }
}

impl Manifest {
    /// Parses and checks a `manifest.json`: the format version, and
    /// 1 ≤ `points` ≤ `rows` ≤ `points` × `rotations` with `rows` within
    /// the dataset-row limit (every point has a row; no point has more rows
    /// than rotations).
    pub fn parse(path: &Path, text: &str) -> Result<Manifest> {
        let m: Manifest =
            serde_json::from_str(text).map_err(|e| Error::format(path, e.to_string()))?;
        io::check_version(path, m.format_version, FORMAT_VERSION)?;
        limits::current()
            .check(limits::Quantity::DatasetRows, "`rows`", m.rows)
            .map_err(|e| Error::format(path, e.to_string()))?;
        let most = Size::product(&[m.points as u64, m.rotations as u64]);
        if m.points == 0
            || m.rotations == 0
            || m.points > m.rows
            || most.0.is_some_and(|v| v < m.rows as u128)
        {
            return Err(Error::format(
                path,
                format!(
                    "`points` {}, `rotations` {} and `rows` {} must satisfy 1 <= points <= rows <= points × rotations",
                    m.points, m.rotations, m.rows
                ),
            ));
        }
        let mut next = 0;
        for (i, p) in m.arenas.iter().enumerate() {
            if p.first_point != next || p.points == 0 {
                return Err(Error::format(
                    path,
                    format!(
                        "`arenas[{i}]`: `first_point` {} and `points` {}: the arenas must number the points 0.. one after another, each at least one",
                        p.first_point, p.points
                    ),
                ));
            }
            next += p.points;
        }
        if !m.arenas.is_empty() && next != m.points {
            return Err(Error::format(
                path,
                format!("`arenas` hold {next} points, but `points` is {}", m.points),
            ));
        }
        Ok(m)
    }
}

/// The arenas of `parts`, loaded; refused (naming `manifest_path`) if an
/// arena file now holds an arena of another name than the set was made in.
fn load_arenas(parts: &[ArenaPart], manifest_path: &Path) -> Result<Vec<Arena>> {
    parts
        .iter()
        .map(|p| {
            let arena = Arena::load(&p.arena)
                .map_err(|e| Error::format(manifest_path, format!("`arena`: {e}")))?;
            if arena.name != p.arena_name {
                return Err(Error::format(
                    manifest_path,
                    format!(
                        "`arena` `{}` now holds an arena named `{}`, but `arena_name` says the set was made in `{}`: the arena file was swapped or renamed",
                        p.arena, arena.name, p.arena_name
                    ),
                ));
            }
            Ok(arena)
        })
        .collect()
}

/// A row of a loaded set: ids below the manifest's counts, the robot's
/// centre in the free space of the arena its point belongs to.
fn check_sample(
    m: &Manifest,
    parts: &[ArenaPart],
    arenas: &[Arena],
    s: &Sample,
) -> std::result::Result<(), String> {
    if s.point >= m.points || s.rotation >= m.rotations {
        return Err(format!(
            "point {} / rotation {}: manifest.json has {} points × {} rotations (ids from 0)",
            s.point, s.rotation, m.points, m.rotations
        ));
    }
    // Manifest::parse checked that the parts tile 0..points.
    let k = parts
        .iter()
        .position(|p| s.point < p.first_point + p.points)
        .unwrap_or(0);
    let arena = &arenas[k];
    let p = s.pose.position();
    if arena.is_occupied(p) {
        let [w, h] = arena.size;
        let where_ = if p.x > 0.0 && p.y > 0.0 && p.x < w && p.y < h {
            "inside an obstacle"
        } else {
            "outside the walls"
        };
        return Err(format!(
            "the pose ({}, {}) is {where_} of arena `{}` ([0, {w}] x [0, {h}]): the robot cannot have been there",
            s.pose.x, s.pose.y, arena.name
        ));
    }
    Ok(())
}

/// Parses `poses.csv`, naming the line and column of any bad value.
pub fn parse_poses(path: &Path, text: &str) -> Result<Vec<Sample>> {
    parse_poses_with(path, text, |_| Ok(()))
}

/// As [`parse_poses`], with `check` run on every row (its message gets the line).
fn parse_poses_with(
    path: &Path,
    text: &str,
    check: impl Fn(&Sample) -> std::result::Result<(), String>,
) -> Result<Vec<Sample>> {
    let expected = [
        "point", "rotation", "x", "y", "theta", "ir0", "ir1", "ir2", "ir3", "ir4", "ir5", "ir6",
        "ir7",
    ];
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| Error::format(path, format!("line 1: {e}")))?
        .clone();
    if header.iter().map(str::trim).ne(expected.iter().copied()) {
        return Err(Error::format(
            path,
            format!("line 1: expected header `{}`", expected.join(",")),
        ));
    }
    let max_rows = limits::current().dataset_rows;
    let mut samples = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| Error::format(path, e.to_string()))?;
        let line = rec.position().map_or(0, |p| p.line());
        let at = |m: String| Error::format(path, format!("line {line}: {m}"));
        if samples.len() as u64 >= max_rows {
            return Err(at(format!(
                "more than {max_rows} rows exceeds the dataset-row limit (set {} to raise it)",
                limits::Quantity::DatasetRows.env_var()
            )));
        }
        let field = |k: usize| -> Result<f64> {
            rec[k]
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    at(format!(
                        "`{}` expects a finite number, got `{}`",
                        expected[k], &rec[k]
                    ))
                })
        };
        let whole = |k: usize, max: f64| -> Result<f64> {
            let v = field(k)?;
            if v.fract() != 0.0 || v < 0.0 || v > max {
                return Err(at(format!(
                    "`{}` expects an integer in 0..={max}, got `{}`",
                    expected[k], &rec[k]
                )));
            }
            Ok(v)
        };
        let mut ir = [0u16; N_SENSORS];
        for (s, v) in ir.iter_mut().enumerate() {
            *v = whole(5 + s, f64::from(IR_MAX))? as u16;
        }
        let coord = |k: usize| {
            limits::check_coordinate(expected[k], field(k)?).map_err(|e| at(e.to_string()))
        };
        let theta = limits::check_heading_deg("theta", field(4)?).map_err(|e| at(e.to_string()))?;
        let sample = Sample {
            point: whole(0, 1e9)? as usize,
            rotation: whole(1, 1e9)? as usize,
            pose: Pose::new(coord(2)?, coord(3)?, theta.to_radians()),
            ir,
        };
        check(&sample).map_err(at)?;
        samples.push(sample);
    }
    Ok(samples)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::generate::DatasetConfig;
    use crate::robot::khepera::ir::IrSensors;
    use crate::world::geometry::Vec2;

    /// A small default-arena set of `points` × `rotations`.
    fn small(points: usize, rotations: usize) -> Dataset {
        let cfg = DatasetConfig {
            points,
            rotations,
            ..Default::default()
        };
        Dataset::generate(&cfg, &IrSensors::default()).unwrap()
    }

    #[test]
    fn small_set_is_stratified_and_round_trips() {
        let d = small(12, 4);
        assert_eq!(d.samples.len(), 48);
        let kinds: std::collections::HashSet<_> = d.manifest.strata.iter().map(|s| s.0).collect();
        assert!(kinds.contains(&Feature::StraightWall));
        assert!(kinds.contains(&Feature::ConvexCorner));
        assert!(kinds.contains(&Feature::ConcaveCorner));
        let dir = tempfile::tempdir().unwrap();
        d.save(dir.path()).unwrap();
        let back = Dataset::load(dir.path()).unwrap();
        assert_eq!(back.manifest, d.manifest);
        assert_eq!(back.to_csv(), d.to_csv());
    }

    #[test]
    fn a_set_over_several_arenas_lists_them_and_checks_rows_in_their_own() {
        let cfg = DatasetConfig {
            arenas: vec!["l-obstacle".into(), "mix-cylinders".into()],
            points: 6,
            rotations: 2,
            ..Default::default()
        };
        let d = Dataset::generate(&cfg, &IrSensors::default()).unwrap();
        let m = &d.manifest;
        assert_eq!(
            (m.points, m.rows, m.arena.as_str()),
            (12, 24, "l-obstacle+mix-cylinders")
        );
        let parts: Vec<_> = m
            .arenas
            .iter()
            .map(|p| (p.arena.as_str(), p.first_point, p.points))
            .collect();
        assert_eq!(parts, [("l-obstacle", 0, 6), ("mix-cylinders", 6, 6)]);
        assert_eq!(
            d.arena_indices().unwrap()[..],
            [[0; 12], [1; 12]].concat()[..]
        );
        // The first arena's part is the one-arena set of the same seed.
        let single = small(6, 2);
        assert_eq!(d.samples[..12], single.samples[..]);
        let dir = tempfile::tempdir().unwrap();
        d.save(dir.path()).unwrap();
        let back = Dataset::load(dir.path()).unwrap();
        assert_eq!(back.manifest, d.manifest);
        assert_eq!(back.to_csv(), d.to_csv());
        let arenas = back.arenas(dir.path()).unwrap();
        assert_eq!(arenas[1].name, "mix-cylinders");
        // Rows are checked against their own arena: an L pose moved into a post
        // of mix-cylinders (free in the L) is refused.
        let post = Vec2::new(0.42, 0.18);
        assert!(!arenas[0].is_occupied(post) && arenas[1].is_occupied(post));
        let mut moved = d.clone();
        moved.samples[12].pose = Pose::new(post.x, post.y, 0.0);
        moved.save(dir.path()).unwrap();
        let e = Dataset::load(dir.path()).unwrap_err().to_string();
        assert!(e.contains("line 14") && e.contains("mix-cylinders"), "{e}");
        // The arenas must tile the point ids.
        let mut m2 = d.manifest.clone();
        m2.arenas[1].first_point = 7;
        d.save(dir.path()).unwrap();
        std::fs::write(
            dir.path().join(MANIFEST_FILE),
            serde_json::to_string(&m2).unwrap(),
        )
        .unwrap();
        let e = Dataset::load(dir.path()).unwrap_err().to_string();
        assert!(e.contains("arenas[1]") && e.contains("first_point"), "{e}");
        // The recipe: the L and the four mix arenas, named after the recipe.
        let r = DatasetConfig::recipe("training-mix").unwrap();
        assert_eq!(r.arenas.len(), 5);
        assert_eq!(r.name.as_deref(), Some("training-mix"));
        assert!(r.arenas.iter().all(|a| Arena::load(a).is_ok()));
        let e = DatasetConfig::recipe("nope").unwrap_err().to_string();
        assert!(e.contains("nope") && e.contains("training-mix"), "{e}");
    }

    #[test]
    fn rows_outside_the_free_space_and_bad_manifests_are_refused() {
        let d = small(3, 2);
        let dir = tempfile::tempdir().unwrap();
        let load = |csv: &str, manifest: &Manifest| {
            std::fs::write(dir.path().join("poses.csv"), csv).unwrap();
            std::fs::write(
                dir.path().join("manifest.json"),
                serde_json::to_string(manifest).unwrap(),
            )
            .unwrap();
            Dataset::load(dir.path()).map_err(|e| e.to_string())
        };
        let csv = d.to_csv();
        assert!(load(&csv, &d.manifest).is_ok());
        // Row 3 (line 4) moved outside the walls, then into the L obstacle.
        let lines: Vec<&str> = csv.lines().collect();
        let moved = |x: &str, y: &str| {
            let mut f: Vec<&str> = lines[3].split(',').collect();
            f[2] = x;
            f[3] = y;
            let mut l = lines.clone();
            let row = f.join(",");
            l[3] = &row;
            l.join("\n") + "\n"
        };
        let e = load(&moved("1.5", "0.2"), &d.manifest).unwrap_err();
        assert!(
            e.contains("line 4") && e.contains("outside the walls"),
            "{e}"
        );
        let e = load(&moved("0.22", "0.3"), &d.manifest).unwrap_err();
        assert!(
            e.contains("line 4") && e.contains("inside an obstacle"),
            "{e}"
        );
        // Ids beyond the manifest's counts, and counts that cannot hold the rows.
        let e = load(&csv.replacen("\n2,1,", "\n7,1,", 1), &d.manifest).unwrap_err();
        assert!(e.contains("line 7") && e.contains("point 7"), "{e}");
        for (points, rotations) in [(0, 2), (7, 2), (3, 1), (usize::MAX, usize::MAX)] {
            let m = Manifest {
                points,
                rotations,
                ..d.manifest.clone()
            };
            let e = load(&csv, &m).unwrap_err();
            assert!(e.contains("manifest.json"), "{e}");
        }
        // A swapped arena: the message says what changed.
        let m = Manifest {
            arena: "khepera-maze".into(),
            ..d.manifest.clone()
        };
        let e = load(&csv, &m).unwrap_err();
        assert!(
            e.contains("`khepera-maze`") && e.contains("`l-obstacle`"),
            "{e}"
        );
    }

    #[test]
    fn bad_rows_name_the_line() {
        let p = Path::new("poses.csv");
        let head = "point,rotation,x,y,theta,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7\n";
        let e = parse_poses(
            p,
            &format!("{head}0,0,0.1,0.1,0,1,2,3,4,5,6,7,8\n0,1,0.1,nan,0,1,2,3,4,5,6,7,8\n"),
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("line 3") && e.to_string().contains("`y`"),
            "{e}"
        );
        let e = parse_poses(p, &format!("{head}0,0,0.1,0.1,0,1,2,3,4,5,6,7,2000\n")).unwrap_err();
        assert!(e.to_string().contains("ir7"), "{e}");
        let e = parse_poses(p, "a,b\n").unwrap_err();
        assert!(e.to_string().contains("header"), "{e}");
    }
}
