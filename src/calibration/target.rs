//! The targets of sweep files and their scenes.
//!
//! Geometry ([`Target::scene`]): the robot stands at the centre of a large
//! empty arena heading along +x (so robot and world axes agree); a wall is a
//! white slab 2 m wide and 0.5 m deep whose face is perpendicular to the
//! bearing; a cylinder is a white circle. The outer walls are more than 1.5 m
//! beyond the target, out of reach of any sensor (`max_range_m` ≤ 1 m).

use crate::robot::khepera::ir::IrSensors;
use crate::robot::khepera::{Pose, BODY_RADIUS};
use crate::world::arena::{Arena, Obstacle, Shape};
use crate::world::geometry::{ray_circle, Segment, Vec2};
use crate::world::ray_cast::Hit;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::khepera::N_SENSORS;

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
}
