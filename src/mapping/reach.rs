//! The cells a local map covers: the global cells within the model's radius
//! of the pose used, in the robot frame, and the bound on their number.

use super::config::MapConfig;
use crate::robot::khepera::Pose;
use crate::support::error::Result;
use crate::world::geometry::Vec2;
use crate::world::grid::GridSpec;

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
/// cells, within the local-map limit ([`crate::support::limits`]). Returns that
/// bound.
pub fn check_local_size(config: &MapConfig, radius: f64) -> Result<usize> {
    let l = crate::support::limits::current();
    let side = crate::support::limits::count((radius / config.resolution).ceil())
        .and_then(|n| n.checked_mul(2)?.checked_add(1))
        .unwrap_or(u64::MAX);
    let what = format!(
        "local map of radius {radius} m at `resolution` {} m",
        config.resolution
    );
    l.check(
        crate::support::limits::Quantity::LocalCells,
        &what,
        crate::support::limits::Size::product(&[side, side]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
