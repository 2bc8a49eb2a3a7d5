//! The Khepera I robot: body, sensors, drive, odometry and obstacle avoidance.
//!
//! Published figures (K-Team Khepera I user manual):
//! body Ø 55 mm, wheel base 53 mm, wheel Ø 15.3 mm, 600 encoder pulses per
//! wheel revolution (≈ 1/12 mm of travel per pulse), 8 IR proximity sensors
//! read as 10-bit values 0–1023.
//!
//! Files in dependency order: [`profile`] (the IR model's parameters) →
//! [`ir`] (the sensors) → [`variation`] (robots drawn around a profile,
//! for domain randomization) → [`ir_columns`] (readings in CSV files) →
//! [`drive`] (wheels, encoders, odometry) → [`braitenberg`] (avoidance) →
//! [`follow`] (pure pursuit along a route) → [`sim`] (the exploring robot).

pub mod braitenberg;
pub mod drive;
pub mod follow;
pub mod ir;
pub mod ir_columns;
pub mod profile;
pub mod sim;
pub mod variation;

use serde::{Deserialize, Serialize};

/// Body radius (m): the body is Ø 55 mm.
pub const BODY_RADIUS: f64 = 0.0275;
/// Distance between the wheels' contact points (m): 53 mm.
pub const WHEEL_BASE: f64 = 0.053;
/// Wheel diameter (m): 15.3 mm.
pub const WHEEL_DIAMETER: f64 = 0.0153;
/// Encoder pulses per wheel revolution.
pub const PULSES_PER_REV: f64 = 600.0;
/// Wheel travel per encoder pulse (m): π·15.3 mm / 600 ≈ 0.0801 mm ≈ 1/12 mm.
pub const METRES_PER_PULSE: f64 = std::f64::consts::PI * WHEEL_DIAMETER / PULSES_PER_REV;
/// Largest IR reading (10-bit converter).
pub const IR_MAX: u16 = 1023;
/// Number of IR sensors.
pub const N_SENSORS: usize = 8;

/// Sensor layout: (direction the sensor looks, position on the rim), both in
/// degrees CCW from the robot's forward axis. 0 is the left side, 2–3 the
/// front, 4–5 the right, 6–7 the back.
pub const SENSOR_LAYOUT_DEG: [(f64, f64); N_SENSORS] = [
    (90.0, 68.0),
    (45.0, 43.0),
    (10.0, 13.0),
    (-10.0, -13.0),
    (-45.0, -43.0),
    (-90.0, -68.0),
    (180.0, -158.0),
    (180.0, 158.0),
];

/// A pose in the world: position (m) and heading (rad, CCW from +x).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose {
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose { x, y, theta }
    }
    pub fn position(&self) -> crate::world::geometry::Vec2 {
        crate::world::geometry::Vec2::new(self.x, self.y)
    }
    /// A point given in the robot frame (x forward, y left) in world coordinates.
    pub fn to_world(&self, local: crate::world::geometry::Vec2) -> crate::world::geometry::Vec2 {
        self.position() + local.rotate(self.theta)
    }
}

/// Eight raw IR readings, sensor 0 first.
pub type IrReading = [u16; N_SENSORS];

/// All the robot's published parameters in one record (for manifests).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RobotParams {
    pub body_radius_m: f64,
    pub wheel_base_m: f64,
    pub wheel_diameter_m: f64,
    pub pulses_per_rev: f64,
    pub sensor_layout_deg: Vec<(f64, f64)>,
    pub ir: ir::IrModel,
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            body_radius_m: BODY_RADIUS,
            wheel_base_m: WHEEL_BASE,
            wheel_diameter_m: WHEEL_DIAMETER,
            pulses_per_rev: PULSES_PER_REV,
            sensor_layout_deg: SENSOR_LAYOUT_DEG.to_vec(),
            ir: ir::IrModel::default(),
        }
    }
}

/// Why the robot cannot stand at `p` in `arena`, in the words every
/// command uses: its centre lies outside the arena, or its body (Ø 55 mm)
/// overlaps an obstacle or wall.
pub fn body_fits(
    arena: &crate::world::arena::Arena,
    p: crate::world::geometry::Vec2,
) -> std::result::Result<(), String> {
    let [w, h] = arena.size;
    if !(p.x > 0.0 && p.y > 0.0 && p.x < w && p.y < h) {
        return Err(format!(
            "({}, {}) lies outside the arena `{}` [0, {w}] x [0, {h}]",
            p.x, p.y, arena.name
        ));
    }
    if arena.disc_collides(p, BODY_RADIUS) {
        return Err(format!(
            "({}, {}): the robot's body (Ø 55 mm) overlaps an obstacle or wall of `{}`",
            p.x, p.y, arena.name
        ));
    }
    Ok(())
}

/// Parses `X,Y,THETA_DEG` (metres, degrees CCW from +x).
pub fn parse_pose(s: &str) -> crate::Result<Pose> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let nums: Option<Vec<f64>> = parts
        .iter()
        .map(|p| p.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect();
    let [x, y, t] = nums
        .as_deref()
        .and_then(|n| <[f64; 3]>::try_from(n).ok())
        .ok_or_else(|| {
            crate::Error::invalid(format!(
                "pose `{s}`: expected X,Y,THETA_DEG (three finite numbers)"
            ))
        })?;
    let checked = || -> crate::Result<Pose> {
        let x = crate::support::limits::check_coordinate("x", x)?;
        let y = crate::support::limits::check_coordinate("y", y)?;
        let t = crate::support::limits::check_heading_deg("theta", t)?;
        Ok(Pose::new(x, y, t.to_radians()))
    };
    checked().map_err(|e| crate::Error::invalid(format!("pose `{s}`: {e}")))
}

/// Reads poses from a CSV with columns x,y,theta_deg (optional header).
pub fn read_pose_file(path: &std::path::Path) -> crate::Result<Vec<Pose>> {
    let text = crate::support::io::read_string(path)?;
    let mut poses = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        match parse_pose(line) {
            Ok(p) => poses.push(p),
            Err(_) if i == 0 && line.chars().any(|c| c.is_ascii_alphabetic()) => {} // header
            Err(e) => {
                return Err(crate::Error::format(
                    path,
                    format!("line {}: {e} (columns x,y,theta_deg)", i + 1),
                ));
            }
        }
    }
    Ok(poses)
}
