//! Importing readings a real robot recorded at measured poses in a known
//! arena, as a normal training set (`source: imported` in its manifest).
//!
//! Input (CSV, `#` lines are comments; columns in any order):
//! `x,y,theta_deg,ir0..ir7`, optionally with `point` (and `rotation`).
//! x, y in metres in the arena's frame, theta in degrees CCW from +x.
//! A point is the rows with the same `point` label (any whole number), or,
//! without that column, the rows at the same (x, y); points are numbered
//! 0, 1, … in order of first appearance (training holds out whole points
//! for validation). A point's rows are numbered 0, 1, … by their `rotation`
//! label (unique within the point), or in file order without that column.

use crate::data::dataset::{Dataset, Manifest, Sample, Source, FORMAT_VERSION};
use crate::robot::khepera::ir_columns::{self, IR_COLUMNS};
use crate::robot::khepera::profile::IrProfile;
use crate::robot::khepera::{Pose, RobotParams, N_SENSORS};
use crate::support::error::{Error, Result};
use crate::support::limits::{self, Quantity};
use crate::support::table;
use crate::world::arena::Arena;
use std::collections::HashMap;
use std::path::Path;

/// Largest `point` or `rotation` label accepted.
pub const MAX_LABEL: f64 = 1e9;

/// Reads `path` and builds a dataset in `arena` (a built-in name or file).
/// `profile`, when given, is recorded as the robot's IR model (e.g. the one
/// calibrated for this robot); otherwise the default is.
pub fn import(path: &Path, arena: &str, profile: Option<&IrProfile>) -> Result<Dataset> {
    let a = Arena::load(arena)?;
    let samples = parse_readings(path, &crate::support::io::read_string(path)?, &a)?;
    let points = samples.iter().map(|s| s.point).max().map_or(0, |m| m + 1);
    let mut per_point = vec![0usize; points];
    for s in &samples {
        per_point[s.point] += 1;
    }
    // Ids are dense (every point has rows), as `Dataset::load` checks.
    let manifest = Manifest {
        format_version: FORMAT_VERSION,
        arena: arena.to_string(),
        arena_name: a.name.clone(),
        arenas: Vec::new(),
        seed: 0,
        points,
        rotations: per_point.iter().copied().max().unwrap_or(0),
        rows: samples.len(),
        noise: true,
        robot: RobotParams {
            ir: profile.cloned().unwrap_or_default(),
            ..RobotParams::default()
        },
        strata: Vec::new(),
        source: Source::Imported,
        ir_profile_sha256: profile.map(IrProfile::hash),
        randomization: None,
    };
    Ok(Dataset { manifest, samples })
}

/// Parses recorded readings, refusing (with the line) a pose outside the
/// arena or one whose body overlaps an obstacle or wall.
pub fn parse_readings(path: &Path, text: &str, arena: &Arena) -> Result<Vec<Sample>> {
    let table = table::parse_table(path, text)?;
    let col = |name: &str| table.header.iter().position(|h| h == name);
    let expected = format!("x,y,theta_deg,{}[,point[,rotation]]", IR_COLUMNS.join(","));
    for (k, h) in table.header.iter().enumerate() {
        let known = ["x", "y", "theta_deg", "point", "rotation"].contains(&h.as_str())
            || IR_COLUMNS.contains(&h.as_str());
        if !known || table.header[..k].contains(h) {
            let what = if known { "repeated" } else { "unknown" };
            return Err(Error::format(
                path,
                format!(
                    "line 1: {what} column `{}` (expected the columns {expected}, in any order)",
                    h.escape_debug()
                ),
            ));
        }
    }
    let need = |name: &str| {
        col(name).ok_or_else(|| {
            Error::format(
                path,
                format!("line 1: missing column `{name}` (expected {expected})"),
            )
        })
    };
    let (cx, cy, ct) = (need("x")?, need("y")?, need("theta_deg")?);
    let mut ir_cols = [0usize; N_SENSORS];
    for (s, c) in ir_cols.iter_mut().enumerate() {
        *c = need(IR_COLUMNS[s])?;
    }
    let (cp, cr) = (col("point"), col("rotation"));
    if cr.is_some() && cp.is_none() {
        return Err(Error::format(
            path,
            "line 1: a `rotation` column needs a `point` column",
        ));
    }
    let max_rows = limits::current().dataset_rows;
    // Point labels (given, or the position's bits) → ids in order of first appearance.
    let mut ids: HashMap<(u64, u64), usize> = HashMap::new();
    // Per row: (point, rotation label, line); rows per point so far.
    let mut keys: Vec<(usize, u64, usize)> = Vec::new();
    let mut per_point: Vec<u64> = Vec::new();
    let mut samples = Vec::new();
    for record in table.records() {
        let (line, f) = record?;
        if samples.len() as u64 >= max_rows {
            limits::current()
                .check(Quantity::DatasetRows, "rows", samples.len() as u64 + 1)
                .map_err(|e| Error::format(path, format!("line {line}: {e}")))?;
        }
        let x = table::number(path, line, "x", &f[cx])?;
        let y = table::number(path, line, "y", &f[cy])?;
        let theta =
            limits::check_heading_deg("theta_deg", table::number(path, line, "theta_deg", &f[ct])?)
                .map_err(|e| Error::format(path, format!("line {line}: {e}")))?;
        let ir = ir_columns::readings(path, line, &f, &ir_cols)?;
        crate::robot::khepera::body_fits(arena, Pose::new(x, y, 0.0).position())
            .map_err(|why| Error::format(path, format!("line {line}: pose {why}")))?;
        let label = match cp {
            Some(c) => (
                table::whole(path, line, "point", &f[c], MAX_LABEL)? as u64,
                0,
            ),
            None => (x.to_bits(), y.to_bits()),
        };
        let next = ids.len();
        let point = *ids.entry(label).or_insert_with(|| {
            per_point.push(0);
            next
        });
        let rotation = match cr {
            Some(c) => table::whole(path, line, "rotation", &f[c], MAX_LABEL)? as u64,
            None => per_point[point],
        };
        per_point[point] += 1;
        keys.push((point, rotation, line));
        samples.push(Sample {
            point,
            rotation: 0,
            pose: Pose::new(x, y, theta.to_radians()),
            ir,
        });
    }
    number_rotations(path, &mut samples, keys)?;
    if samples.is_empty() {
        return Err(Error::format(path, "no data rows after the header"));
    }
    Ok(samples)
}

/// Numbers each point's rows 0, 1, … in the order of their rotation
/// labels (`keys[row]` = (point, label, line)), refusing a label that
/// repeats within a point: the error names the first line that repeats
/// one, as a reader going down the file would meet it. Sorting keeps this
/// O(rows log rows) with one array, whatever the number of points.
fn number_rotations(
    path: &Path,
    samples: &mut [Sample],
    keys: Vec<(usize, u64, usize)>,
) -> Result<()> {
    let mut order: Vec<usize> = (0..keys.len()).collect();
    order.sort_unstable_by_key(|&r| keys[r]);
    let mut repeat: Option<(usize, usize, u64)> = None;
    for w in order.windows(2) {
        let (a, b) = (keys[w[0]], keys[w[1]]);
        if (a.0, a.1) == (b.0, b.1) && repeat.is_none_or(|(line, _, _)| b.2 < line) {
            repeat = Some((b.2, a.2, a.1));
        }
    }
    if let Some((line, first, rotation)) = repeat {
        return Err(Error::format(
            path,
            format!("line {line}: rotation {rotation} of this point is already on line {first}"),
        ));
    }
    let mut k = 0;
    for (i, &r) in order.iter().enumerate() {
        let point = keys[r].0;
        if i > 0 && keys[order[i - 1]].0 != point {
            k = 0;
        }
        samples[r].rotation = k;
        k += 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "x,y,theta_deg,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7";

    fn write(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("readings.csv");
        std::fs::write(&p, text).unwrap();
        (dir, p)
    }

    #[test]
    fn imports_a_normal_dataset_marked_imported() {
        // l-obstacle: free space around (0.1, 0.1) and (0.15, 0.1).
        let text = format!(
            "{HEAD}\n0.1,0.1,0,1,2,3,4,5,6,7,8\n0.1,0.1,90,1,2,3,4,5,6,7,8\n0.15,0.1,0,9,9,9,9,9,9,9,9\n"
        );
        let (dir, p) = write(&text);
        let d = import(&p, "l-obstacle", None).unwrap();
        assert_eq!(d.manifest.source, Source::Imported);
        assert_eq!(d.manifest.ir_profile_sha256, None);
        assert_eq!(
            (d.manifest.points, d.manifest.rotations, d.manifest.rows),
            (2, 2, 3)
        );
        assert_eq!([d.samples[1].point, d.samples[1].rotation], [0, 1]);
        assert_eq!([d.samples[2].point, d.samples[2].rotation], [1, 0]);
        assert!((d.samples[1].pose.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let out = dir.path().join("set");
        d.save(&out).unwrap();
        let back = Dataset::load(&out).unwrap();
        assert_eq!(back.manifest, d.manifest);
        assert!(std::fs::read_to_string(out.join("manifest.json"))
            .unwrap()
            .contains("\"source\": \"imported\""));

        // Columns in another order, point and rotation labels renumbered
        // densely (labels 7 and 3; rotations 40 and 10), a profile recorded.
        let text = "point,rotation,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,theta_deg,y,x\n\
            7,40,1,2,3,4,5,6,7,8,45,0.1,0.1\n3,0,1,1,1,1,1,1,1,1,0,0.5,0.5\n7,10,8,7,6,5,4,3,2,1,90,0.1,0.1\n";
        let (dir2, p) = write(text);
        let prof = IrProfile::default();
        let d = import(&p, "l-obstacle", Some(&prof)).unwrap();
        let ids: Vec<[usize; 2]> = d.samples.iter().map(|s| [s.point, s.rotation]).collect();
        assert_eq!(ids, [[0, 1], [1, 0], [0, 0]]);
        assert_eq!(d.samples[0].ir, [1, 2, 3, 4, 5, 6, 7, 8]);
        assert_eq!(d.manifest.ir_profile_sha256, Some(prof.hash()));
        assert_eq!((d.manifest.points, d.manifest.rotations), (2, 2));
        d.save(&dir2.path().join("set")).unwrap();
        assert_eq!(
            Dataset::load(&dir2.path().join("set")).unwrap().samples,
            d.samples
        );
    }

    #[test]
    fn manifests_from_before_profiles_load_as_simulated() {
        let d = Dataset::generate(
            &crate::data::generate::DatasetConfig {
                points: 2,
                rotations: 1,
                ..Default::default()
            },
            &crate::robot::khepera::ir::IrSensors::default(),
        )
        .unwrap();
        assert_eq!(
            d.manifest.ir_profile_sha256,
            Some(IrProfile::default().hash())
        );
        let mut v = serde_json::to_value(&d.manifest).unwrap();
        let m = v.as_object_mut().unwrap();
        m.remove("source");
        m.remove("ir_profile_sha256");
        let ir = m["robot"]["ir"].as_object_mut().unwrap();
        ir.remove("gain");
        ir.insert("cone_half_deg".into(), 10.0.into());
        ir.insert("incidence_exponent".into(), 6.0.into());
        let old: Manifest = serde_json::from_value(v).unwrap();
        assert_eq!(old.source, Source::Simulated);
        assert_eq!(old.robot, d.manifest.robot);
    }

    #[test]
    fn bad_files_name_the_line() {
        let ok = "0.1,0.1,0,1,2,3,4,5,6,7,8\n";
        let cases = [
            (
                format!("{HEAD}\n{ok}-0.1,0.5,0,1,2,3,4,5,6,7,8\n"),
                "line 3",
                "outside the arena",
            ),
            (
                format!("{HEAD}\n{ok}0.5,9,0,1,2,3,4,5,6,7,8\n"),
                "line 3",
                "outside the arena",
            ),
            // A body 10 mm from the left wall overlaps it.
            (
                format!("{HEAD}\n{ok}0.01,0.5,0,1,2,3,4,5,6,7,8\n"),
                "line 3",
                "overlaps",
            ),
            (
                format!("{HEAD}\n{ok}0.1,nan,0,1,2,3,4,5,6,7,8\n"),
                "line 3",
                "`y` expects a finite number",
            ),
            (
                format!("{HEAD}\n{ok}0.1,0.1,0,1,2,3,4,5,6,7,1024\n"),
                "line 3",
                "`ir7` expects an integer",
            ),
            (
                format!("{HEAD}\n{ok}0.1,0.1,0,1,2,3\n"),
                "line 3",
                "expected 11 columns",
            ),
            (
                format!("{HEAD},speed\n0.1,0.1,0,1,2,3,4,5,6,7,8,1\n"),
                "line 1",
                "unknown column `speed`",
            ),
            (
                "x,y,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7\n0.1,0.1,1,2,3,4,5,6,7,8\n".to_string(),
                "line 1",
                "missing column `theta_deg`",
            ),
            (
                format!("{HEAD},rotation\n0.1,0.1,0,1,2,3,4,5,6,7,8,0\n"),
                "line 1",
                "needs a `point`",
            ),
            (
                format!("{HEAD},point\n0.1,0.1,0,1,2,3,4,5,6,7,8,1.5\n"),
                "line 2",
                "`point` expects an integer",
            ),
            (
                format!("{HEAD},point,rotation\n0.1,0.1,0,1,2,3,4,5,6,7,8,1,5\n0.1,0.1,9,1,2,3,4,5,6,7,8,1,5\n"),
                "line 3",
                "already on line 2",
            ),
            (format!("{HEAD}\n0.1,0.1,1e300,1,2,3,4,5,6,7,8\n"), "line 2", "theta_deg"),
            (format!("{HEAD}\n"), "", "no data rows"),
        ];
        for (text, line, want) in cases {
            let (_dir, p) = write(&text);
            let e = import(&p, "l-obstacle", None).unwrap_err().to_string();
            assert!(e.contains(line) && e.contains(want), "{want}: {e}");
            assert!(e.contains("readings.csv"), "{e}");
        }
        // Inside the L's vertical leg (x 0.20–0.25, y 0.20–0.40).
        let (_dir, p) = write(&format!("{HEAD}\n0.22,0.3,0,1,2,3,4,5,6,7,8\n"));
        let e = import(&p, "l-obstacle", None).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("overlaps"), "{e}");
    }
}
