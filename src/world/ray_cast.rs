//! Ray casting in an arena: the nearest surface along a ray, against the
//! walls and obstacles of a vector arena, or by ray-marching the cells of a
//! raster arena. The IR and sonar simulators see the world through it.

use crate::world::arena::{Arena, Raster, Shape};
use crate::world::geometry::{ray_circle, Vec2};
use crate::world::grid::GridSpec;

/// A surface hit by a ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance from the ray origin (m).
    pub distance: f64,
    /// Unit surface normal, facing the ray.
    pub normal: Vec2,
    pub reflectance: f64,
}

impl Arena {
    /// The nearest surface along a ray from `origin` in unit direction `dir`,
    /// up to `max_range` metres.
    pub fn ray_cast(&self, origin: Vec2, dir: Vec2, max_range: f64) -> Option<Hit> {
        if let Some(r) = &self.raster {
            return raster_ray(r, origin, dir, max_range);
        }
        let mut best: Option<Hit> = None;
        let mut consider = |t: f64, n: Vec2, refl: f64| {
            if t <= max_range && best.is_none_or(|b| t < b.distance) {
                best = Some(Hit {
                    distance: t,
                    normal: n,
                    reflectance: refl,
                });
            }
        };
        for (e, refl) in &self.edges {
            if let Some((t, n)) = e.ray_hit(origin, dir) {
                consider(t, n, *refl);
            }
        }
        for o in &self.obstacles {
            if let Shape::Circle { center, radius } = o.shape {
                if let Some((t, n)) = ray_circle(origin, dir, center, radius) {
                    consider(t, n, o.reflectance);
                }
            }
        }
        best
    }
}

/// Ray-marches a raster arena cell by cell ([`march`]); the hit face gives
/// an axis-aligned normal. Reflectance is 1.
fn raster_ray(r: &Raster, origin: Vec2, dir: Vec2, max_range: f64) -> Option<Hit> {
    march(&r.grid.spec, origin, dir, max_range, |i| r.grid.data[i])
}

/// The nearest cell of `spec` along a ray for which `occupied(index)`
/// holds, or the grid's edge (beyond it all is occupied), up to
/// `max_range` m; a ray that starts off the grid hits at distance 0.
pub fn march(
    spec: &GridSpec,
    origin: Vec2,
    dir: Vec2,
    max_range: f64,
    mut occupied: impl FnMut(usize) -> bool,
) -> Option<Hit> {
    let mut hit = None;
    let inside = walk(spec, origin, dir, max_range, |cell, t, normal| match cell {
        Some(i) if !occupied(i) => true,
        _ => {
            hit = Some(Hit {
                distance: t,
                normal,
                reflectance: 1.0,
            });
            false
        }
    });
    if !inside {
        return Some(Hit {
            distance: 0.0,
            normal: dir * -1.0,
            reflectance: 1.0,
        });
    }
    hit
}

/// Walks the cells a ray from `origin` in unit direction `dir` enters
/// (Amanatides–Woo traversal), in order, up to `max_range` m: `visit` gets
/// each cell's index (`None` once the ray leaves the grid, which ends the
/// walk), the distance at which the ray enters it and the face's normal
/// (facing the ray), and returns whether to go on. The cell the ray starts
/// in is not visited. Returns false if `origin` is off the grid.
pub fn walk(
    spec: &GridSpec,
    origin: Vec2,
    dir: Vec2,
    max_range: f64,
    mut visit: impl FnMut(Option<usize>, f64, Vec2) -> bool,
) -> bool {
    let res = spec.resolution;
    let (mut col, mut row) = match spec.cell_of(origin) {
        Some(c) => (c.0 as isize, c.1 as isize),
        None => return false,
    };
    let step_c = if dir.x > 0.0 { 1 } else { -1 };
    let step_r = if dir.y > 0.0 { 1 } else { -1 };
    let next_boundary = |i: isize, step: isize, o: f64, d: f64| {
        let edge = (i + if step > 0 { 1 } else { 0 }) as f64 * res;
        if d == 0.0 {
            f64::INFINITY
        } else {
            (edge - o) / d
        }
    };
    let ox = origin.x - spec.origin.x;
    let oy = origin.y - spec.origin.y;
    let mut t_max_c = next_boundary(col, step_c, ox, dir.x);
    let mut t_max_r = next_boundary(row, step_r, oy, dir.y);
    let dt_c = if dir.x == 0.0 {
        f64::INFINITY
    } else {
        res / dir.x.abs()
    };
    let dt_r = if dir.y == 0.0 {
        f64::INFINITY
    } else {
        res / dir.y.abs()
    };
    loop {
        let (t, normal) = if t_max_c < t_max_r {
            col += step_c;
            let t = t_max_c;
            t_max_c += dt_c;
            (t, Vec2::new(-step_c as f64, 0.0))
        } else {
            row += step_r;
            let t = t_max_r;
            t_max_r += dt_r;
            (t, Vec2::new(0.0, -step_r as f64))
        };
        if t > max_range {
            return true;
        }
        let outside =
            col < 0 || row < 0 || col as usize >= spec.width || row as usize >= spec.height;
        let cell = (!outside).then(|| spec.index(col as usize, row as usize));
        if !visit(cell, t, normal) || outside {
            return true;
        }
    }
}
