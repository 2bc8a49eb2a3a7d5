//! Sweep files: IR readings measured with one target — a flat wall or a
//! cylinder — at known gaps and bearings, for calibrating the IR model and
//! for scoring local maps against the target's true shape.
//!
//! Format (CSV, one row per robot placement; `#` lines are comments):
//! ```text
//! target,radius_mm,gap_mm,bearing_deg,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7
//! wall,,5,0,2,1023,1023,1023,1023,0,4,4
//! cylinder,12.5,9,-30,...
//! ```
//! `gap_mm` is the shortest distance from the robot's body edge to the
//! target's surface; `bearing_deg` the direction of the target's nearest
//! point in the robot frame, CCW from the heading (0 ahead, 90 the left
//! side); `ir0..ir7` the raw readings, sensor 0 first.
//!
//! Geometry ([`Target::scene`]): the robot stands at the centre of a large
//! empty arena heading along +x (so robot and world axes agree); a wall is a
//! white slab 2 m wide and 0.5 m deep whose face is perpendicular to the
//! bearing; a cylinder is a white circle. The outer walls are more than 1.5 m
//! beyond the target, out of reach of any sensor (`max_range_m` ≤ 1 m).

use crate::arena::{Arena, Hit, Obstacle, Shape};
use crate::csvfields;
use crate::error::{Error, Result};
use crate::geometry::{ray_circle, Segment, Vec2};
use crate::khepera::ir::IrSensors;
use crate::khepera::{IrReading, Pose, BODY_RADIUS, N_SENSORS};
use rand::Rng;
use std::path::Path;

/// The header every sweep file starts with.
pub const HEADER: [&str; 4 + N_SENSORS] = [
    "target",
    "radius_mm",
    "gap_mm",
    "bearing_deg",
    "ir0",
    "ir1",
    "ir2",
    "ir3",
    "ir4",
    "ir5",
    "ir6",
    "ir7",
];
/// Largest gap and cylinder radius accepted (mm).
pub const MAX_GAP_MM: f64 = 1000.0;
pub const MAX_RADIUS_MM: f64 = 1000.0;
/// Half-width and depth of the wall slab (m).
pub const WALL_HALF_WIDTH_M: f64 = 1.0;
pub const WALL_DEPTH_M: f64 = 0.5;

/// What the robot faces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// A flat white surface much wider than the robot.
    Wall,
    /// A white cylinder of this radius (mm).
    Cylinder { radius_mm: f64 },
}

impl Target {
    /// `wall`, `cylinder`.
    pub fn name(&self) -> &'static str {
        match self {
            Target::Wall => "wall",
            Target::Cylinder { .. } => "cylinder",
        }
    }

    /// A short label: `wall`, `cylinder r=12.5 mm`.
    pub fn label(&self) -> String {
        match self {
            Target::Wall => "wall".into(),
            Target::Cylinder { radius_mm } => format!("cylinder r={radius_mm} mm"),
        }
    }

    /// The robot and this target at `gap_mm` from the body edge, at
    /// `bearing_deg` in the robot frame (see the module docs).
    pub fn scene(&self, gap_mm: f64, bearing_deg: f64) -> Scene {
        let u = Vec2::from_angle(bearing_deg.to_radians());
        let v = Vec2::new(-u.y, u.x);
        let near = BODY_RADIUS + gap_mm / 1000.0;
        let extent = match self {
            Target::Wall => WALL_DEPTH_M + WALL_HALF_WIDTH_M,
            Target::Cylinder { radius_mm } => 2.0 * radius_mm / 1000.0,
        };
        let half = near + extent + 1.5;
        let c = Vec2::new(half, half);
        let (shape, surface) = match *self {
            Target::Wall => {
                let a = c + u * near - v * WALL_HALF_WIDTH_M;
                let b = c + u * near + v * WALL_HALF_WIDTH_M;
                let depth = u * WALL_DEPTH_M;
                (
                    Shape::Polygon(vec![a, b, b + depth, a + depth]),
                    Surface::Face(Segment::new(a, b)),
                )
            }
            Target::Cylinder { radius_mm } => {
                let radius = radius_mm / 1000.0;
                let center = c + u * (near + radius);
                (
                    Shape::Circle { center, radius },
                    Surface::Circle { center, radius },
                )
            }
        };
        let obstacle = Obstacle {
            shape,
            reflectance: 1.0,
        };
        Scene {
            arena: Arena::new(
                format!("sweep-{}", self.name()),
                [2.0 * half; 2],
                vec![obstacle],
                None,
            ),
            pose: Pose::new(c.x, c.y, 0.0),
            surface,
        }
    }
}

/// The target's near surface, for analytic ray hits.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Surface {
    Face(Segment),
    Circle { center: Vec2, radius: f64 },
}

/// One sweep row's geometry: an arena holding the target and the robot's pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub arena: Arena,
    pub pose: Pose,
    surface: Surface,
}

impl Scene {
    /// The target surface along a ray within `max_range` (m) — the same hit
    /// as `arena.ray_cast`, computed directly (nothing else is in range).
    pub fn ray_cast(&self, origin: Vec2, dir: Vec2, max_range: f64) -> Option<Hit> {
        let (distance, normal) = match self.surface {
            Surface::Face(s) => s.ray_hit(origin, dir)?,
            Surface::Circle { center, radius } => ray_circle(origin, dir, center, radius)?,
        };
        (distance <= max_range).then_some(Hit {
            distance,
            normal,
            reflectance: 1.0,
        })
    }

    /// The true local map: whether the point `local` (robot frame, m:
    /// x forward, y left) lies inside the target.
    pub fn occupied(&self, local: Vec2) -> bool {
        self.arena.is_occupied(self.pose.to_world(local))
    }

    /// Noise-free mean response of sensor `i` (before background), by the
    /// analytic ray hits.
    pub fn mean_response(&self, sensors: &IrSensors, i: usize) -> f64 {
        let range = sensors.model.max_range_m;
        sensors.mean_response_by(&self.pose, i, |o, d| self.ray_cast(o, d, range))
    }
}

/// One measured placement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepRow {
    pub target: Target,
    pub gap_mm: f64,
    pub bearing_deg: f64,
    pub ir: IrReading,
}

impl SweepRow {
    pub fn scene(&self) -> Scene {
        self.target.scene(self.gap_mm, self.bearing_deg)
    }
}

/// Reads a sweep file (bounded by the input-size limit, [`crate::limits`]).
pub fn load(path: &Path) -> Result<Vec<SweepRow>> {
    parse(path, &crate::io::read_string(path)?)
}

/// Parses sweep CSV text; a bad row is refused with its line and column.
pub fn parse(path: &Path, text: &str) -> Result<Vec<SweepRow>> {
    let table = csvfields::parse_table(path, text)?;
    if table.header.iter().map(String::as_str).ne(HEADER) {
        return Err(Error::format(
            path,
            format!("line 1: expected the header `{}`", HEADER.join(",")),
        ));
    }
    let ir_columns: [usize; N_SENSORS] = std::array::from_fn(|s| 4 + s);
    let mut rows = Vec::with_capacity(table.rows.len());
    for (line, f) in &table.rows {
        let line = *line;
        let err = |msg: String| Error::format(path, format!("line {line}: {msg}"));
        let target = match f[0].as_str() {
            "wall" if f[1].is_empty() => Target::Wall,
            "wall" => {
                return Err(err(format!(
                    "`radius_mm` must be empty for a wall, got `{}`",
                    f[1].escape_debug()
                )))
            }
            "cylinder" if f[1].is_empty() => {
                return Err(err(
                    "`radius_mm` is missing: a cylinder needs its radius".into()
                ))
            }
            "cylinder" => {
                let r = csvfields::number(path, line, "radius_mm", &f[1])?;
                if !(r > 0.0 && r <= MAX_RADIUS_MM) {
                    return Err(err(format!(
                        "`radius_mm` must be in (0, {MAX_RADIUS_MM}], got `{}`",
                        f[1]
                    )));
                }
                Target::Cylinder { radius_mm: r }
            }
            other => {
                return Err(err(format!(
                    "unknown `target` `{}` (expected `wall` or `cylinder`)",
                    other.escape_debug()
                )))
            }
        };
        let gap_mm = csvfields::number(path, line, "gap_mm", &f[2])?;
        if !(0.0..=MAX_GAP_MM).contains(&gap_mm) {
            return Err(err(format!(
                "`gap_mm` must be in [0, {MAX_GAP_MM}], got `{}`",
                f[2]
            )));
        }
        let bearing_deg = csvfields::number(path, line, "bearing_deg", &f[3])?;
        if bearing_deg.abs() > 360.0 {
            return Err(err(format!(
                "`bearing_deg` must be in [-360, 360], got `{}`",
                f[3]
            )));
        }
        let ir = csvfields::readings(path, line, f, &ir_columns)?;
        rows.push(SweepRow {
            target,
            gap_mm,
            bearing_deg,
            ir,
        });
    }
    if rows.is_empty() {
        return Err(Error::format(path, "no data rows after the header"));
    }
    Ok(rows)
}

/// The sweep file text of `rows`.
pub fn to_csv(rows: &[SweepRow]) -> String {
    let mut out = HEADER.join(",");
    out.push('\n');
    for r in rows {
        let radius = match r.target {
            Target::Wall => String::new(),
            Target::Cylinder { radius_mm } => radius_mm.to_string(),
        };
        out.push_str(&format!(
            "{},{radius},{},{}",
            r.target.name(),
            r.gap_mm,
            r.bearing_deg
        ));
        for v in r.ir {
            out.push_str(&format!(",{v}"));
        }
        out.push('\n');
    }
    out
}

/// Simulated sweeps: every target at every gap and bearing, read by
/// `sensors` in the row's arena (with sensor noise drawn from `rng`, or the
/// noise-free mean when `None`).
pub fn simulate<R: Rng>(
    sensors: &IrSensors,
    targets: &[Target],
    gaps_mm: &[f64],
    bearings_deg: &[f64],
    mut rng: Option<&mut R>,
) -> Vec<SweepRow> {
    let mut rows = Vec::with_capacity(targets.len() * gaps_mm.len() * bearings_deg.len());
    for &target in targets {
        for &gap_mm in gaps_mm {
            for &bearing_deg in bearings_deg {
                let scene = target.scene(gap_mm, bearing_deg);
                let ir = sensors.read(&scene.arena, &scene.pose, rng.as_deref_mut());
                rows.push(SweepRow {
                    target,
                    gap_mm,
                    bearing_deg,
                    ir,
                });
            }
        }
    }
    rows
}

/// `a, a + step, …` up to `b` (inclusive, within rounding).
pub fn steps(a: f64, b: f64, step: f64) -> Vec<f64> {
    let n = ((b - a) / step + 1e-9).floor().max(0.0) as usize;
    (0..=n).map(|k| a + step * k as f64).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::ChaCha8Rng;

    const HEAD: &str = "target,radius_mm,gap_mm,bearing_deg,ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7\n";

    fn err(body: &str) -> String {
        parse(Path::new("s.csv"), &format!("{HEAD}{body}"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn parses_and_round_trips() {
        let text = format!(
            "{HEAD}# a comment\nwall,,5,0,2,1023,1023,1023,1023,0,4,4\n\ncylinder,12.5,9,-30,1,2,3,4,5,6,7,8\n"
        );
        let rows = parse(Path::new("s.csv"), &text).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].target, Target::Wall);
        assert_eq!(rows[0].ir[1], 1023);
        assert_eq!(rows[1].target, Target::Cylinder { radius_mm: 12.5 });
        assert_eq!((rows[1].gap_mm, rows[1].bearing_deg), (9.0, -30.0));
        assert_eq!(parse(Path::new("s.csv"), &to_csv(&rows)).unwrap(), rows);
    }

    #[test]
    fn every_kind_of_bad_row_names_its_line() {
        let ok = "wall,,5,0,1,1,1,1,1,1,1,1\n";
        let cases = [
            ("plane,,5,0,1,1,1,1,1,1,1,1", "unknown `target`"),
            ("cylinder,,5,0,1,1,1,1,1,1,1,1", "`radius_mm` is missing"),
            (
                "cylinder,abc,5,0,1,1,1,1,1,1,1,1",
                "`radius_mm` expects a finite number",
            ),
            ("cylinder,-3,5,0,1,1,1,1,1,1,1,1", "`radius_mm` must be in"),
            ("wall,12,5,0,1,1,1,1,1,1,1,1", "must be empty for a wall"),
            ("wall,,-1,0,1,1,1,1,1,1,1,1", "`gap_mm` must be in"),
            (
                "wall,,inf,0,1,1,1,1,1,1,1,1",
                "`gap_mm` expects a finite number",
            ),
            (
                "wall,,NaN,0,1,1,1,1,1,1,1,1",
                "`gap_mm` expects a finite number",
            ),
            ("wall,,5,x,1,1,1,1,1,1,1,1", "`bearing_deg` expects"),
            (
                "wall,,5,0,1,1,1,1,1,1,1,1024",
                "`ir7` expects an integer in 0..=1023",
            ),
            ("wall,,5,0,-1,1,1,1,1,1,1,1", "`ir0` expects an integer"),
            ("wall,,5,0,1,1.5,1,1,1,1,1,1", "`ir1` expects an integer"),
            ("wall,,5,0,1,1,1,1,1,1,1", "expected 12 columns"),
            ("wall,,5,0,1,1,1,1,1,1,1,1,1", "expected 12 columns"),
        ];
        for (row, want) in cases {
            let e = err(&format!("{ok}{row}\n"));
            assert!(e.contains("line 3") && e.contains(want), "{row}: {e}");
            assert!(e.starts_with("s.csv"), "{e}");
        }
        let e = parse(Path::new("s.csv"), "target,gap_mm\nwall,5\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1") && e.contains("header"), "{e}");
        let e = parse(Path::new("s.csv"), "").unwrap_err().to_string();
        assert!(e.contains("no header"), "{e}");
        let e = parse(Path::new("s.csv"), HEAD).unwrap_err().to_string();
        assert!(e.contains("no data rows"), "{e}");
    }

    #[test]
    fn wall_labels_the_half_plane_beyond_the_gap() {
        // Wall at 10 mm from the body edge on the left (bearing 90°): its
        // face is the line y = 27.5 + 10 mm in the robot frame.
        let s = Target::Wall.scene(10.0, 90.0);
        let face = BODY_RADIUS + 0.010;
        assert!(s.occupied(Vec2::new(0.0, face + 0.001)));
        assert!(s.occupied(Vec2::new(0.2, face + 0.05)), "wide");
        assert!(s.occupied(Vec2::new(-0.2, face + 0.3)), "deep");
        assert!(!s.occupied(Vec2::new(0.0, face - 0.001)));
        assert!(!s.occupied(Vec2::new(0.1, 0.0)), "ahead is free");
        assert!(
            !s.occupied(Vec2::new(0.0, -face - 0.01)),
            "the other side is free"
        );
        // Oblique: bearing 45°, a point on the bearing line just past the face.
        let s = Target::Wall.scene(20.0, 45.0);
        let u = Vec2::from_angle(45f64.to_radians());
        let face = BODY_RADIUS + 0.020;
        assert!(s.occupied(u * (face + 0.0005)));
        assert!(!s.occupied(u * (face - 0.0005)));
        // Along the face direction the wall continues: same distance along u, offset sideways.
        let side = Vec2::new(-u.y, u.x) * 0.1;
        assert!(s.occupied(u * (face + 0.0005) + side));
    }

    #[test]
    fn cylinder_labels_its_disc() {
        // Radius 12.5 mm, 9 mm from the body edge, 30° to the right.
        let s = Target::Cylinder { radius_mm: 12.5 }.scene(9.0, -30.0);
        let u = Vec2::from_angle((-30f64).to_radians());
        let near = BODY_RADIUS + 0.009;
        let centre = u * (near + 0.0125);
        assert!(s.occupied(centre));
        assert!(s.occupied(u * (near + 0.0005)), "just past the near point");
        assert!(!s.occupied(u * (near - 0.0005)), "just before it");
        assert!(s.occupied(centre + Vec2::new(-u.y, u.x) * 0.012));
        assert!(
            !s.occupied(centre + Vec2::new(-u.y, u.x) * 0.013),
            "beyond the radius"
        );
        assert!(!s.occupied(u * (near + 0.026)), "behind the cylinder");
        // The body edge is exactly `gap` from the surface.
        let gap = s.arena.clearance(s.pose.position()) - BODY_RADIUS;
        assert!((gap - 0.009).abs() < 1e-12, "{gap}");
    }

    #[test]
    fn analytic_hits_match_the_arena() {
        let sensors = IrSensors::default();
        for target in [Target::Wall, Target::Cylinder { radius_mm: 12.5 }] {
            for (gap, bearing) in [
                (3.0, 0.0),
                (17.0, 47.0),
                (9.0, -133.0),
                (30.0, 180.0),
                (0.0, 12.0),
            ] {
                let s = target.scene(gap, bearing);
                let wall_gap = s.arena.clearance(s.pose.position()) - BODY_RADIUS;
                assert!((wall_gap - gap / 1000.0).abs() < 1e-12);
                for i in 0..N_SENSORS {
                    let fast = s.mean_response(&sensors, i);
                    let slow = sensors.mean_response(&s.arena, &s.pose, i);
                    assert_eq!(
                        fast, slow,
                        "{target:?} gap {gap} bearing {bearing} sensor {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn simulated_sweeps_see_the_target_with_the_facing_sensors() {
        let sensors = IrSensors::default();
        let rows =
            simulate::<ChaCha8Rng>(&sensors, &[Target::Wall], &[10.0, 60.0], &[0.0, 90.0], None);
        assert_eq!(rows.len(), 4);
        // 10 mm ahead: the front sensors 2 and 3 saturate, the back ones see nothing.
        assert_eq!(rows[0].ir[2], 1023);
        assert_eq!(rows[0].ir[3], 1023);
        assert!(rows[0].ir[6] <= 3 && rows[0].ir[7] <= 3, "{:?}", rows[0].ir);
        // 10 mm on the left: sensor 0 saturates.
        assert_eq!(rows[1].ir[0], 1023);
        // 60 mm away: background only.
        assert!(rows[2].ir.iter().all(|&v| v < 20), "{:?}", rows[2].ir);
        assert_eq!(steps(5.0, 43.0, 2.0).len(), 20);
    }
}
