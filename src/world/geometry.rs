//! Plane geometry in metres: points, segments, rays, polygons and circles.
//! Everything the arena, the IR simulation and collision checks need.

use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul, Sub};

/// A point or vector in the plane (metres).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct Vec2 {
    pub x: f64,
    pub y: f64,
}

impl Vec2 {
    /// Parses `X,Y` (two finite numbers, metres).
    pub fn parse(s: &str) -> crate::Result<Vec2> {
        let v: Option<Vec<f64>> = s
            .split(',')
            .map(|p| p.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect();
        match v.as_deref() {
            Some([x, y]) => Ok(Vec2::new(*x, *y)),
            _ => Err(crate::Error::invalid(format!(
                "point `{s}`: expected X,Y (two finite numbers, metres)"
            ))),
        }
    }

    pub const fn new(x: f64, y: f64) -> Self {
        Vec2 { x, y }
    }
    /// Unit vector at angle `a` (radians, CCW from +x).
    pub fn from_angle(a: f64) -> Self {
        Vec2::new(a.cos(), a.sin())
    }
    pub fn dot(self, o: Vec2) -> f64 {
        self.x * o.x + self.y * o.y
    }
    /// z-component of the 3-D cross product.
    pub fn cross(self, o: Vec2) -> f64 {
        self.x * o.y - self.y * o.x
    }
    pub fn norm(self) -> f64 {
        self.x.hypot(self.y)
    }
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
    /// Rotates by `a` radians CCW.
    pub fn rotate(self, a: f64) -> Vec2 {
        let (s, c) = a.sin_cos();
        Vec2::new(c * self.x - s * self.y, s * self.x + c * self.y)
    }
}

impl Add for Vec2 {
    type Output = Vec2;
    fn add(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x + o.x, self.y + o.y)
    }
}
impl Sub for Vec2 {
    type Output = Vec2;
    fn sub(self, o: Vec2) -> Vec2 {
        Vec2::new(self.x - o.x, self.y - o.y)
    }
}
impl Mul<f64> for Vec2 {
    type Output = Vec2;
    fn mul(self, k: f64) -> Vec2 {
        Vec2::new(self.x * k, self.y * k)
    }
}

/// A line segment from `a` to `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub a: Vec2,
    pub b: Vec2,
}

impl Segment {
    pub const fn new(a: Vec2, b: Vec2) -> Self {
        Segment { a, b }
    }

    /// Distance along the ray `origin + t·dir` (|dir| = 1) to this segment,
    /// with the segment's unit normal facing the ray. `None` if missed or
    /// behind the origin.
    pub fn ray_hit(&self, origin: Vec2, dir: Vec2) -> Option<(f64, Vec2)> {
        let e = self.b - self.a;
        let denom = dir.cross(e);
        if denom.abs() < 1e-15 {
            return None; // parallel: grazing rays see nothing
        }
        let w = self.a - origin;
        let t = w.cross(e) / denom;
        let u = w.cross(dir) / denom;
        if t < 0.0 || !(0.0..=1.0).contains(&u) {
            return None;
        }
        let mut n = Vec2::new(-e.y, e.x) * (1.0 / e.norm());
        if n.dot(dir) > 0.0 {
            n = n * -1.0;
        }
        Some((t, n))
    }

    /// Shortest distance from `p` to the segment.
    pub fn distance_to(&self, p: Vec2) -> f64 {
        let e = self.b - self.a;
        let len2 = e.dot(e);
        let t = if len2 > 0.0 {
            ((p - self.a).dot(e) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (self.a + e * t - p).norm()
    }

    /// Shortest distance between two segments: 0 if they cross or touch,
    /// else the smallest endpoint-to-segment distance.
    pub fn distance_to_segment(&self, o: &Segment) -> f64 {
        if self.intersects(o) {
            return 0.0;
        }
        self.distance_to(o.a)
            .min(self.distance_to(o.b))
            .min(o.distance_to(self.a))
            .min(o.distance_to(self.b))
    }

    /// Whether two segments properly cross or touch (shared endpoints count).
    pub fn intersects(&self, o: &Segment) -> bool {
        let d1 = orient(o.a, o.b, self.a);
        let d2 = orient(o.a, o.b, self.b);
        let d3 = orient(self.a, self.b, o.a);
        let d4 = orient(self.a, self.b, o.b);
        if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
            && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
        {
            return true;
        }
        (d1 == 0.0 && on_segment(o, self.a))
            || (d2 == 0.0 && on_segment(o, self.b))
            || (d3 == 0.0 && on_segment(self, o.a))
            || (d4 == 0.0 && on_segment(self, o.b))
    }
}

fn orient(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    (b - a).cross(c - a)
}

fn on_segment(s: &Segment, p: Vec2) -> bool {
    p.x >= s.a.x.min(s.b.x)
        && p.x <= s.a.x.max(s.b.x)
        && p.y >= s.a.y.min(s.b.y)
        && p.y <= s.a.y.max(s.b.y)
}

/// Distance along the ray `origin + t·dir` (|dir| = 1) to the circle's
/// boundary, with the outward normal. `None` if missed or behind.
pub fn ray_circle(origin: Vec2, dir: Vec2, center: Vec2, r: f64) -> Option<(f64, Vec2)> {
    let m = origin - center;
    let b = m.dot(dir);
    let c = m.dot(m) - r * r;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let t = if -b - sq >= 0.0 { -b - sq } else { -b + sq };
    if t < 0.0 {
        return None;
    }
    let hit = origin + dir * t;
    let n = (hit - center) * (1.0 / r);
    Some((t, n))
}

/// Even–odd point-in-polygon test (vertices in order, closed implicitly).
pub fn point_in_polygon(p: Vec2, poly: &[Vec2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// The polygon's edges, closing the last vertex back to the first.
pub fn polygon_edges(poly: &[Vec2]) -> Vec<Segment> {
    (0..poly.len())
        .map(|i| Segment::new(poly[i], poly[(i + 1) % poly.len()]))
        .collect()
}

/// Whether any two non-adjacent edges of a polygon intersect.
pub fn polygon_self_intersects(poly: &[Vec2]) -> bool {
    let edges = polygon_edges(poly);
    let n = edges.len();
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            if !adjacent && edges[i].intersects(&edges[j]) {
                return true;
            }
        }
    }
    false
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_segment_head_on() {
        let s = Segment::new(Vec2::new(1.0, -1.0), Vec2::new(1.0, 1.0));
        let (t, n) = s.ray_hit(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0)).unwrap();
        assert!((t - 1.0).abs() < 1e-12);
        assert!((n.x + 1.0).abs() < 1e-12 && n.y.abs() < 1e-12);
    }

    #[test]
    fn ray_misses_segment_behind_or_beside() {
        let s = Segment::new(Vec2::new(1.0, -1.0), Vec2::new(1.0, 1.0));
        assert!(s
            .ray_hit(Vec2::new(0.0, 0.0), Vec2::new(-1.0, 0.0))
            .is_none());
        assert!(s
            .ray_hit(Vec2::new(0.0, 2.0), Vec2::new(1.0, 0.0))
            .is_none());
        assert!(s
            .ray_hit(Vec2::new(0.0, 0.0), Vec2::new(0.0, 1.0))
            .is_none());
    }

    #[test]
    fn oblique_ray_distance() {
        let s = Segment::new(Vec2::new(1.0, -5.0), Vec2::new(1.0, 5.0));
        let d = Vec2::from_angle(std::f64::consts::FRAC_PI_4);
        let (t, _) = s.ray_hit(Vec2::new(0.0, 0.0), d).unwrap();
        assert!((t - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn ray_circle_from_outside_and_inside() {
        let c = Vec2::new(2.0, 0.0);
        let (t, n) = ray_circle(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), c, 0.5).unwrap();
        assert!((t - 1.5).abs() < 1e-12 && (n.x + 1.0).abs() < 1e-12);
        let (t, _) = ray_circle(c, Vec2::new(0.0, 1.0), c, 0.5).unwrap();
        assert!((t - 0.5).abs() < 1e-12);
        assert!(ray_circle(Vec2::new(0.0, 1.0), Vec2::new(1.0, 0.0), c, 0.5).is_none());
    }

    #[test]
    fn segment_distance_and_intersection() {
        let s = Segment::new(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0));
        assert!((s.distance_to(Vec2::new(0.5, 2.0)) - 2.0).abs() < 1e-12);
        assert!((s.distance_to(Vec2::new(-3.0, 4.0)) - 5.0).abs() < 1e-12);
        let cross = Segment::new(Vec2::new(0.5, -1.0), Vec2::new(0.5, 1.0));
        let apart = Segment::new(Vec2::new(2.0, -1.0), Vec2::new(2.0, 1.0));
        assert!(s.intersects(&cross));
        assert!(!s.intersects(&apart));
    }

    #[test]
    fn polygons() {
        let sq = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        assert!(point_in_polygon(Vec2::new(0.5, 0.5), &sq));
        assert!(!point_in_polygon(Vec2::new(1.5, 0.5), &sq));
        assert!(!polygon_self_intersects(&sq));
        let bow = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 1.0),
        ];
        assert!(polygon_self_intersects(&bow));
    }

    #[test]
    fn wrapping() {
        assert!((wrap_angle(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap_angle(-0.5) + 0.5).abs() < 1e-15);
    }
}
