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
//! The scene of each row (the robot before its target) is [`super::target`].

use crate::calibration::target::{Scene, Target};
use crate::robot::khepera::ir::IrSensors;
use crate::robot::khepera::ir_columns;
use crate::robot::khepera::{IrReading, N_SENSORS};
use crate::support::error::{Error, Result};
use crate::support::table;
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
/// Most rows (and values of one list) a simulated sweep holds.
pub const MAX_ROWS: usize = 2_000_000;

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

/// Reads a sweep file (bounded by the input-size limit, [`crate::support::limits`]).
pub fn load(path: &Path) -> Result<Vec<SweepRow>> {
    parse(path, &crate::support::io::read_string(path)?)
}

/// Parses sweep CSV text; a bad row is refused with its line and column.
pub fn parse(path: &Path, text: &str) -> Result<Vec<SweepRow>> {
    let table = table::parse_table(path, text)?;
    if table.header.iter().map(String::as_str).ne(HEADER) {
        return Err(Error::format(
            path,
            format!("line 1: expected the header `{}`", HEADER.join(",")),
        ));
    }
    let ir_at: [usize; N_SENSORS] = std::array::from_fn(|s| 4 + s);
    let mut rows = Vec::new();
    for record in table.records() {
        let (line, f) = record?;
        let err = |msg: String| Error::format(path, format!("line {line}: {msg}"));
        let target = match f[0].trim() {
            "wall" if f[1].trim().is_empty() => Target::Wall,
            "wall" => {
                return Err(err(format!(
                    "`radius_mm` must be empty for a wall, got `{}`",
                    f[1].escape_debug()
                )))
            }
            "cylinder" if f[1].trim().is_empty() => {
                return Err(err(
                    "`radius_mm` is missing: a cylinder needs its radius".into()
                ))
            }
            "cylinder" => {
                let r = table::number(path, line, "radius_mm", &f[1])?;
                if !(r > 0.0 && r <= MAX_RADIUS_MM) {
                    return Err(err(format!(
                        "`radius_mm` must be in (0, {MAX_RADIUS_MM}], got `{}`",
                        &f[1]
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
        let gap_mm = table::number(path, line, "gap_mm", &f[2])?;
        if !(0.0..=MAX_GAP_MM).contains(&gap_mm) {
            return Err(err(format!(
                "`gap_mm` must be in [0, {MAX_GAP_MM}], got `{}`",
                &f[2]
            )));
        }
        let bearing_deg = table::number(path, line, "bearing_deg", &f[3])?;
        if bearing_deg.abs() > 360.0 {
            return Err(err(format!(
                "`bearing_deg` must be in [-360, 360], got `{}`",
                &f[3]
            )));
        }
        let ir = ir_columns::readings(path, line, &f, &ir_at)?;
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

/// `wall` or `cylinder:RADIUS_MM`; a message starts with `field`.
pub fn parse_target(field: &str, s: &str) -> Result<Target> {
    let bad = || {
        Error::invalid(format!(
            "{field}: expected `wall` or `cylinder:RADIUS_MM`, got `{}`",
            s.escape_debug()
        ))
    };
    match s.split_once(':') {
        None if s == "wall" => Ok(Target::Wall),
        Some(("cylinder", r)) => match r.parse::<f64>() {
            Ok(radius_mm) if radius_mm > 0.0 && radius_mm <= MAX_RADIUS_MM => {
                Ok(Target::Cylinder { radius_mm })
            }
            _ => Err(Error::invalid(format!(
                "{field}: the cylinder radius must be in (0, {MAX_RADIUS_MM}] mm, got `{}`",
                r.escape_debug()
            ))),
        },
        _ => Err(bad()),
    }
}

/// FROM:TO:STEP or a comma-separated list of values, each in `[lo, hi]`,
/// at most [`MAX_ROWS`]; a message starts with `flag`.
pub fn parse_values(flag: &str, s: &str, lo: f64, hi: f64) -> Result<Vec<f64>> {
    let bad = |what: String| Error::invalid(format!("{flag} `{s}`: {what}"));
    let num = |t: &str| {
        t.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(format!("`{t}` is not a finite number")))
    };
    let values = match s.split(':').collect::<Vec<_>>()[..] {
        [a, b, step] => {
            let (a, b, step) = (num(a)?, num(b)?, num(step)?);
            if !(step > 0.0 && b >= a) {
                return Err(bad(
                    "expected FROM:TO:STEP with TO ≥ FROM and STEP > 0".into()
                ));
            }
            if (b - a) / step >= MAX_ROWS as f64 {
                return Err(bad(format!("more than {MAX_ROWS} values")));
            }
            steps(a, b, step)
        }
        [_] => s.split(',').map(num).collect::<Result<Vec<f64>>>()?,
        _ => return Err(bad("expected FROM:TO:STEP or a comma-separated list".into())),
    };
    if let Some(v) = values.iter().find(|v| !(lo..=hi).contains(*v)) {
        return Err(bad(format!("{v} is outside [{lo}, {hi}]")));
    }
    Ok(values)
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

    #[test]
    fn targets_and_value_lists() {
        assert_eq!(parse_target("--targets", "wall").unwrap(), Target::Wall);
        assert_eq!(
            parse_target("--targets", "cylinder:12.5").unwrap(),
            Target::Cylinder { radius_mm: 12.5 }
        );
        for bad in ["cylinder", "cylinder:-1", "cylinder:x", "box", "wall:3"] {
            assert!(parse_target("--targets", bad).is_err(), "{bad}");
        }
        assert_eq!(
            parse_values("--gaps", "5:9:2", 0.0, 100.0).unwrap(),
            [5.0, 7.0, 9.0]
        );
        assert_eq!(
            parse_values("--gaps", "1, 4,2", 0.0, 100.0).unwrap(),
            [1.0, 4.0, 2.0]
        );
        for bad in ["5:3:1", "1:5:0", "1:5", "1:nan:1", "-1", "0:1e12:1e-9"] {
            let e = parse_values("--gaps", bad, 0.0, 100.0)
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("--gaps"), "{bad}: {e}");
        }
    }
}
