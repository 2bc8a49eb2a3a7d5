//! `irmodel sweep simulate|check`: simulated sweep files (to try the
//! calibration, or the worked example of the README), and how well a
//! profile reproduces measured sweeps.

use crate::calibration::assess::assess;
use crate::calibration::report::describe;
use crate::calibration::sweep::{MAX_GAP_MM, MAX_RADIUS_MM};
use crate::calibration::target::Target;
use crate::robot::khepera::ir::IrSensors;
use crate::robot::khepera::profile::{IrProfile, DEFAULT_NAME};
use crate::support::error::{Error, Result};
use crate::support::rng::{rng_for, stream};
use clap::{Args, Subcommand};
use std::path::PathBuf;

/// Most rows `sweep simulate` writes.
pub const MAX_ROWS: usize = 2_000_000;

#[derive(Subcommand)]
pub enum SweepCommand {
    /// Write the sweep file a robot with the given IR profile would record (simulated, with sensor noise).
    Simulate(SimulateArgs),
    /// How well a profile reproduces sweep files: reading errors and the d@500 / d@60 crossings.
    Check(CheckArgs),
}

#[derive(Args)]
pub struct SimulateArgs {
    /// IR profile of the simulated robot: `default` or a profile file.
    #[arg(long, default_value = DEFAULT_NAME)]
    pub profile: String,
    /// Targets, comma-separated: `wall` and/or `cylinder:RADIUS_MM`.
    #[arg(long, default_value = "wall,cylinder:12.5")]
    pub targets: String,
    /// Gaps from the body edge (mm): FROM:TO:STEP or a comma-separated list.
    #[arg(long, default_value = "5:43:2", allow_hyphen_values = true)]
    pub gaps: String,
    /// Bearings (degrees, CCW from the heading): FROM:TO:STEP or a comma-separated list.
    #[arg(long, default_value = "-180:178:2", allow_hyphen_values = true)]
    pub bearings: String,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the noise-free mean readings instead.
    #[arg(long)]
    pub no_noise: bool,
    /// Output sweep file.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
}

#[derive(Args)]
pub struct CheckArgs {
    /// IR profile to check: `default` or a profile file.
    #[arg(long, default_value = DEFAULT_NAME)]
    pub profile: String,
    /// A sweep file; repeatable.
    #[arg(long = "sweeps", value_name = "FILE.csv", required = true)]
    pub sweeps: Vec<PathBuf>,
}

pub fn run(cmd: &SweepCommand) -> Result<()> {
    match cmd {
        SweepCommand::Simulate(a) => simulate(a),
        SweepCommand::Check(a) => check(a),
    }
}

/// `wall` or `cylinder:RADIUS_MM`.
fn parse_target(s: &str) -> Result<Target> {
    let bad = || {
        Error::invalid(format!(
            "--targets: expected `wall` or `cylinder:RADIUS_MM`, got `{}`",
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
                "--targets: the cylinder radius must be in (0, {MAX_RADIUS_MM}] mm, got `{}`",
                r.escape_debug()
            ))),
        },
        _ => Err(bad()),
    }
}

/// FROM:TO:STEP or a comma-separated list of values, each in `[lo, hi]`.
fn parse_values(flag: &str, s: &str, lo: f64, hi: f64) -> Result<Vec<f64>> {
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
            crate::calibration::sweep::steps(a, b, step)
        }
        [_] => s.split(',').map(num).collect::<Result<Vec<f64>>>()?,
        _ => return Err(bad("expected FROM:TO:STEP or a comma-separated list".into())),
    };
    if let Some(v) = values.iter().find(|v| !(lo..=hi).contains(*v)) {
        return Err(bad(format!("{v} is outside [{lo}, {hi}]")));
    }
    Ok(values)
}

fn simulate(a: &SimulateArgs) -> Result<()> {
    crate::support::paths::check(
        &crate::support::paths::name_or_path("--profile", &a.profile)
            .into_iter()
            .collect::<Vec<_>>(),
        &[crate::support::paths::named("--out", &a.out)],
    )?;
    let profile = IrProfile::load(&a.profile)?;
    let targets = a
        .targets
        .split(',')
        .map(parse_target)
        .collect::<Result<Vec<_>>>()?;
    let gaps = parse_values("--gaps", &a.gaps, 0.0, MAX_GAP_MM)?;
    let bearings = parse_values("--bearings", &a.bearings, -360.0, 360.0)?;
    let n = targets.len() as f64 * gaps.len() as f64 * bearings.len() as f64;
    if n > MAX_ROWS as f64 {
        return Err(Error::invalid(format!(
            "{n} rows (targets × gaps × bearings); at most {MAX_ROWS}"
        )));
    }
    let sensors = IrSensors::new(profile);
    let mut rng = rng_for(a.seed, stream::SWEEP_NOISE);
    let rows = crate::calibration::sweep::simulate(
        &sensors,
        &targets,
        &gaps,
        &bearings,
        (!a.no_noise).then_some(&mut rng),
    );
    crate::support::io::write_string(&a.out, &crate::calibration::sweep::to_csv(&rows))?;
    eprintln!("wrote {} rows to {}", rows.len(), a.out.display());
    Ok(())
}

fn check(a: &CheckArgs) -> Result<()> {
    let profile = IrProfile::load(&a.profile)?;
    let mut rows = Vec::new();
    for f in &a.sweeps {
        rows.extend(crate::calibration::sweep::load(f)?);
    }
    super::stdout(&format!(
        "profile {} (sha256 {})\n{}",
        a.profile,
        profile.hash(),
        describe(&assess(&profile, &rows))
    ))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn targets_and_value_lists() {
        assert_eq!(parse_target("wall").unwrap(), Target::Wall);
        assert_eq!(
            parse_target("cylinder:12.5").unwrap(),
            Target::Cylinder { radius_mm: 12.5 }
        );
        for bad in ["cylinder", "cylinder:-1", "cylinder:x", "box", "wall:3"] {
            assert!(parse_target(bad).is_err(), "{bad}");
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
