//! Arenas: the walled floor and its obstacles (a vector model, or a raster
//! read from a ROS map), with the queries the simulator needs besides ray
//! casting ([`super::ray_cast`]): occupancy, clearance, collision, and the
//! grid the maps of an arena use. Files are read by [`super::arena_file`];
//! the ideal map M_I of eqs. (34)–(35) is [`super::ideal`].

use crate::support::error::Result;
use crate::support::limits;
use crate::world::geometry::{point_in_polygon, polygon_edges, Segment, Vec2};
use crate::world::grid::{Grid, GridSpec};

/// The shape of one obstacle.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A simple polygon (rectangles become four-vertex polygons).
    Polygon(Vec<Vec2>),
    Circle {
        center: Vec2,
        radius: f64,
    },
}

/// One obstacle: a shape and how well it reflects IR (1 = white).
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    pub shape: Shape,
    pub reflectance: f64,
}

/// An occupancy raster used as an arena (from a ROS map): `true` = occupied.
#[derive(Clone, Debug, PartialEq)]
pub struct Raster {
    pub grid: Grid<bool>,
}

/// A walled arena.
#[derive(Clone, Debug, PartialEq)]
pub struct Arena {
    pub name: String,
    /// Width and height (m); the outer walls enclose [0, W] × [0, H].
    pub size: [f64; 2],
    pub obstacles: Vec<Obstacle>,
    /// Set for arenas read from a ROS map: the raster replaces the obstacles.
    pub raster: Option<Raster>,
    pub(in crate::world) edges: Vec<(Segment, f64)>,
}

impl Arena {
    /// Builds an arena from parts (obstacles are assumed valid).
    pub fn new(
        name: String,
        size: [f64; 2],
        obstacles: Vec<Obstacle>,
        raster: Option<Raster>,
    ) -> Arena {
        let [w, h] = size;
        let corners = [
            Vec2::new(0.0, 0.0),
            Vec2::new(w, 0.0),
            Vec2::new(w, h),
            Vec2::new(0.0, h),
        ];
        let mut edges: Vec<(Segment, f64)> = polygon_edges(&corners)
            .into_iter()
            .map(|e| (e, 1.0))
            .collect();
        for o in &obstacles {
            if let Shape::Polygon(poly) = &o.shape {
                edges.extend(polygon_edges(poly).into_iter().map(|e| (e, o.reflectance)));
            }
        }
        Arena {
            name,
            size,
            obstacles,
            raster,
            edges,
        }
    }

    /// The same arena with other reflectances: `walls` for the outer walls,
    /// `obstacles[k]` for obstacle k (a raster's cells keep theirs).
    pub fn with_reflectances(&self, walls: f64, obstacles: &[f64]) -> Arena {
        let mut obs = self.obstacles.clone();
        for (o, r) in obs.iter_mut().zip(obstacles) {
            o.reflectance = *r;
        }
        let mut a = Arena::new(self.name.clone(), self.size, obs, None);
        for (_, r) in a.edges.iter_mut().take(4) {
            *r = walls;
        }
        a.raster = self.raster.clone();
        a
    }

    /// Whether `p` is inside an obstacle or outside the walls.
    pub fn is_occupied(&self, p: Vec2) -> bool {
        let [w, h] = self.size;
        if !(p.x > 0.0 && p.y > 0.0 && p.x < w && p.y < h) {
            return true;
        }
        if let Some(r) = &self.raster {
            return r
                .grid
                .spec
                .cell_of(p)
                .is_none_or(|(c, row)| *r.grid.get(c, row));
        }
        self.obstacles.iter().any(|o| match &o.shape {
            Shape::Polygon(poly) => point_in_polygon(p, poly),
            Shape::Circle { center, radius } => (p - *center).norm() < *radius,
        })
    }

    /// Distance from `p` (in free space) to the nearest wall or obstacle surface.
    pub fn clearance(&self, p: Vec2) -> f64 {
        if let Some(r) = &self.raster {
            return raster_clearance(r, p, self.size);
        }
        let mut d = self
            .edges
            .iter()
            .map(|(e, _)| e.distance_to(p))
            .fold(f64::INFINITY, f64::min);
        for o in &self.obstacles {
            if let Shape::Circle { center, radius } = o.shape {
                d = d.min(((p - center).norm() - radius).abs());
            }
        }
        d
    }

    /// The clearance of the segment from `a` to `b`: the smallest distance
    /// from any point of it to a wall or obstacle surface, 0 where it
    /// touches, crosses or lies in one. A disc of radius r swept along the
    /// segment hits nothing iff this exceeds r. Exact for vector arenas;
    /// raster arenas are sampled every quarter cell.
    pub fn segment_clearance(&self, a: Vec2, b: Vec2) -> f64 {
        if self.is_occupied(a) || self.is_occupied(b) {
            return 0.0;
        }
        if let Some(r) = &self.raster {
            let step = r.grid.spec.resolution / 4.0;
            let n = ((b - a).norm() / step).ceil().max(1.0) as usize;
            return (0..=n)
                .map(|k| {
                    let p = a + (b - a) * (k as f64 / n as f64);
                    if self.is_occupied(p) {
                        0.0
                    } else {
                        raster_clearance(r, p, self.size)
                    }
                })
                .fold(f64::INFINITY, f64::min);
        }
        let seg = Segment::new(a, b);
        let mut d = self
            .edges
            .iter()
            .map(|(e, _)| e.distance_to_segment(&seg))
            .fold(f64::INFINITY, f64::min);
        for o in &self.obstacles {
            if let Shape::Circle { center, radius } = o.shape {
                d = d.min((seg.distance_to(center) - radius).max(0.0));
            }
        }
        d
    }

    /// Whether a disc (the robot's body) overlaps any wall or obstacle.
    pub fn disc_collides(&self, center: Vec2, radius: f64) -> bool {
        self.is_occupied(center) || self.clearance(center) < radius
    }

    /// As [`Arena::grid_spec`], checked: `resolution` (named `field` in the
    /// error) must be in [`limits::RESOLUTION_M`], and the cell count is
    /// computed without overflow and checked against the grid-cell limit.
    pub fn checked_grid_spec(
        &self,
        field: &str,
        resolution: f64,
        margin: usize,
    ) -> Result<GridSpec> {
        limits::check_resolution(field, resolution)?;
        let side = |extent: f64| {
            limits::cells_along(extent, resolution)
                .and_then(|n| n.checked_add((margin as u64).checked_mul(2)?))
                .unwrap_or(u64::MAX)
        };
        let m = margin as f64 * resolution;
        GridSpec::checked(
            &format!(
                "map of `{}` at {resolution} m with {margin} margin cells",
                self.name
            ),
            side(self.size[0]),
            side(self.size[1]),
            resolution,
            Vec2::new(-m, -m),
        )
    }

    /// The grid the maps of this arena use: the arena plus `margin` cells of
    /// wall on every side, cells of side `resolution`, origin at (−margin·res, −margin·res).
    pub fn grid_spec(&self, resolution: f64, margin: usize) -> GridSpec {
        let m = margin as f64 * resolution;
        GridSpec {
            width: (self.size[0] / resolution - 1e-9).ceil() as usize + 2 * margin,
            height: (self.size[1] / resolution - 1e-9).ceil() as usize + 2 * margin,
            resolution,
            origin: Vec2::new(-m, -m),
        }
    }
}

/// Distance to the nearest occupied raster cell (or outer wall), by a
/// bounded search of the cells around `p`.
fn raster_clearance(r: &Raster, p: Vec2, size: [f64; 2]) -> f64 {
    let spec = r.grid.spec;
    let wall = p.x.min(p.y).min(size[0] - p.x).min(size[1] - p.y);
    let reach = (wall / spec.resolution).ceil() as isize + 1;
    let Some((c0, r0)) = spec.cell_of(p) else {
        return 0.0;
    };
    let mut best = wall;
    for dr in -reach..=reach {
        for dc in -reach..=reach {
            let (c, row) = (c0 as isize + dc, r0 as isize + dr);
            if c < 0 || row < 0 || c as usize >= spec.width || row as usize >= spec.height {
                continue;
            }
            if *r.grid.get(c as usize, row as usize) {
                let lo = Vec2::new(
                    spec.origin.x + c as f64 * spec.resolution,
                    spec.origin.y + row as f64 * spec.resolution,
                );
                let hi = lo + Vec2::new(spec.resolution, spec.resolution);
                let dx = (lo.x - p.x).max(0.0).max(p.x - hi.x);
                let dy = (lo.y - p.y).max(0.0).max(p.y - hi.y);
                best = best.min(dx.hypot(dy));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn arena(text: &str) -> Arena {
        Arena::from_toml(Path::new("t.toml"), text).unwrap()
    }

    #[test]
    fn checked_grid_spec_refuses_huge_and_meaningless_grids() {
        let a = arena("name='t'\nsize=[1.0,0.8]\n");
        let s = a.checked_grid_spec("resolution", 0.1, 1).unwrap();
        assert_eq!(s, a.grid_spec(0.1, 1));
        for res in [0.0, -0.1, f64::NAN, 1e-300, 1e300] {
            let e = a
                .checked_grid_spec("resolution", res, 1)
                .unwrap_err()
                .to_string();
            assert!(e.contains("`resolution`"), "{e}");
        }
        let lab = Arena::load("lab-15x20").unwrap();
        let e = lab
            .checked_grid_spec("resolution_m", 0.0001, 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("IRMODEL_MAX_GRID_CELLS"), "{e}");
        let e = lab
            .checked_grid_spec("resolution_m", 0.1, 100_000)
            .unwrap_err()
            .to_string();
        assert!(e.contains("IRMODEL_MAX_GRID_CELLS"), "{e}");
        assert!(lab
            .checked_grid_spec("resolution_m", 0.1, usize::MAX)
            .is_err());
    }

    #[test]
    fn queries_on_shapes() {
        let a = arena(
            "name='t'\nsize=[1.0,1.0]\n[[obstacles]]\ncircle=[0.5,0.5,0.1]\nreflectance=0.5\n",
        );
        assert!(a.is_occupied(Vec2::new(0.5, 0.55)));
        assert!(!a.is_occupied(Vec2::new(0.5, 0.65)));
        assert!(a.is_occupied(Vec2::new(1.2, 0.5)), "outside the walls");
        assert!((a.clearance(Vec2::new(0.5, 0.7)) - 0.1).abs() < 1e-12);
        let hit = a
            .ray_cast(Vec2::new(0.1, 0.5), Vec2::new(1.0, 0.0), 1.0)
            .unwrap();
        assert!((hit.distance - 0.3).abs() < 1e-12 && hit.reflectance == 0.5);
        let wall = a
            .ray_cast(Vec2::new(0.1, 0.9), Vec2::new(1.0, 0.0), 2.0)
            .unwrap();
        assert!((wall.distance - 0.9).abs() < 1e-12 && wall.reflectance == 1.0);
        assert!(a.disc_collides(Vec2::new(0.5, 0.62), 0.0275));
        // a segment passing the circle at 0.15 from its centre clears it by 0.05
        let c = a.segment_clearance(Vec2::new(0.2, 0.65), Vec2::new(0.8, 0.65));
        assert!((c - 0.05).abs() < 1e-12, "{c}");
        // one through it touches it; one along the top wall clears it by 0.02
        assert_eq!(
            a.segment_clearance(Vec2::new(0.2, 0.5), Vec2::new(0.8, 0.5)),
            0.0
        );
        let top = a.segment_clearance(Vec2::new(0.1, 0.98), Vec2::new(0.2, 0.98));
        assert!((top - 0.02).abs() < 1e-12, "{top}");
        assert!(!a.disc_collides(Vec2::new(0.5, 0.65), 0.0275));
    }
}
