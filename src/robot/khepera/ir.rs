//! The Khepera I infrared proximity sensor.
//!
//! Measured on a real Khepera facing a white wall (distance from the body
//! edge): saturated at 1023 up to about 17–21 mm; an exponential fall-off
//! with a decay length of about 3.5–7.5 mm (sensors differ); about 500 at
//! 22–27 mm; under about 60 beyond 35–45 mm; background ≈ 3 ± 3 counts.
//! Against the incidence angle: near the peak within ±10°, about half at
//! ±20–25°, near zero beyond ±35–40°.
//!
//! Model: each sensor casts a fan of rays over its cone. A ray leaving at
//! angle δ off the sensor axis and hitting a surface at distance d with
//! incidence φ and reflectance ρ returns
//!
//!   w(δ) · ρ · cos^n(φ) · 500 · exp(−(d − d½) / λ)
//!
//! with the cone weight w(δ) = exp(−ln 2 · (δ/δ½)^4) (flat near the axis,
//! half at δ½, negligible past ~1.6 δ½). The weighted mean over the fan is
//! scaled so that a white wall straight ahead at d½ reads exactly 500 · gain;
//! then multiplicative noise and the background are added, and the result is
//! rounded and clamped to 0–1023. Every parameter (gain, d½, λ, δ½, n per
//! sensor; background and noise) comes from an [`IrProfile`].

pub use super::profile::IrProfile;
use super::{IrReading, Pose, BODY_RADIUS, IR_MAX, N_SENSORS, SENSOR_LAYOUT_DEG};
use crate::world::arena::Arena;
use crate::world::geometry::Vec2;
use crate::world::ray_cast::Hit;
use rand::Rng;
use rand_distr::{Distribution, Normal};

/// The IR model's parameters: an [`IrProfile`] (the older name stays).
pub type IrModel = IrProfile;

/// Where a sensor sits and looks, in the robot frame.
#[derive(Clone, Copy, Debug)]
pub struct SensorMount {
    /// Position on the rim (m), robot frame.
    pub position: Vec2,
    /// Looking direction (rad), robot frame.
    pub direction: f64,
}

/// The eight sensor mounts of [`SENSOR_LAYOUT_DEG`].
pub fn mounts() -> [SensorMount; N_SENSORS] {
    SENSOR_LAYOUT_DEG.map(|(dir, rim)| SensorMount {
        position: Vec2::from_angle(rim.to_radians()) * BODY_RADIUS,
        direction: dir.to_radians(),
    })
}

/// A ready-to-use IR simulator: the model plus its precomputed fan.
#[derive(Clone, Debug)]
pub struct IrSensors {
    pub model: IrModel,
    mounts: [SensorMount; N_SENSORS],
    /// Per sensor: (offset angle, weight) of each ray, weights summing to 1.
    fans: [Vec<(f64, f64)>; N_SENSORS],
    /// Per-sensor scale that makes a white wall ahead at d½ read 500.
    scale: [f64; N_SENSORS],
}

impl IrSensors {
    /// The sensors of `model` at the nominal mounts ([`mounts`]).
    pub fn new(model: IrModel) -> Self {
        IrSensors::with_mounts(model, mounts())
    }

    /// The sensors of `model` at the given mounts (a robot whose sensors
    /// sit a little off the nominal layout, [`super::variation`]).
    pub fn with_mounts(model: IrModel, mounts: [SensorMount; N_SENSORS]) -> Self {
        let fans = std::array::from_fn(|i| fan(model.cone_half_deg[i], model.rays));
        let mut s = IrSensors {
            model,
            mounts,
            fans,
            scale: [1.0; N_SENSORS],
        };
        for i in 0..N_SENSORS {
            let d = s.model.half_distance_mm[i] / 1000.0;
            s.scale[i] = s.model.gain[i] * 500.0 / s.wall_response(i, d, 0.0);
        }
        s
    }

    /// Where each sensor sits and looks.
    pub fn mounts(&self) -> &[SensorMount; N_SENSORS] {
        &self.mounts
    }

    /// Unscaled fan response of sensor `i` to a flat white wall at distance
    /// `d` (m) ahead of the sensor, turned by `angle` (rad) from facing it.
    fn wall_response(&self, i: usize, d: f64, angle: f64) -> f64 {
        self.fans[i]
            .iter()
            .map(|&(delta, w)| {
                let phi = delta + angle;
                if phi.cos() <= 1e-9 {
                    return 0.0;
                }
                let dist = d / phi.cos();
                if dist > self.model.max_range_m {
                    return 0.0;
                }
                w * self.ray_return(i, dist, phi.cos(), 1.0)
            })
            .sum()
    }

    /// What one ray returns: ρ · cos^n(φ) · 500 · exp(−(d − d½)/λ).
    fn ray_return(&self, i: usize, dist: f64, cos_inc: f64, reflectance: f64) -> f64 {
        let d_mm = dist * 1000.0;
        let m = &self.model;
        reflectance
            * cos_inc.max(0.0).powf(m.incidence_exponent[i])
            * 500.0
            * (-(d_mm - m.half_distance_mm[i]) / m.decay_mm[i]).exp()
    }

    /// Noise-free mean reading of sensor `i` (before background) at `pose`.
    pub fn mean_response(&self, arena: &Arena, pose: &Pose, i: usize) -> f64 {
        let range = self.model.max_range_m;
        self.mean_response_by(pose, i, |origin, dir| arena.ray_cast(origin, dir, range))
    }

    /// [`Self::mean_response`] with the scene given by `cast(origin, dir)`:
    /// the nearest surface along that ray within `max_range_m`, if any (a
    /// fast path for scenes with analytic ray hits, e.g. calibration sweeps).
    pub fn mean_response_by(
        &self,
        pose: &Pose,
        i: usize,
        mut cast: impl FnMut(Vec2, Vec2) -> Option<Hit>,
    ) -> f64 {
        let mount = &self.mounts[i];
        let origin = pose.to_world(mount.position);
        let axis = pose.theta + mount.direction;
        let sum: f64 = self.fans[i]
            .iter()
            .map(|&(delta, w)| {
                let dir = Vec2::from_angle(axis + delta);
                match cast(origin, dir) {
                    Some(hit) => {
                        let cos_inc = -hit.normal.dot(dir);
                        w * self.ray_return(i, hit.distance, cos_inc, hit.reflectance)
                    }
                    None => 0.0,
                }
            })
            .sum();
        sum * self.scale[i]
    }

    /// The mean reading of a white wall at `distance_m` from the body edge,
    /// the sensor turned `angle_deg` from facing it (for curves and tests).
    pub fn wall_curve(&self, i: usize, distance_m: f64, angle_deg: f64) -> f64 {
        let v = self.scale[i] * self.wall_response(i, distance_m, angle_deg.to_radians())
            + self.model.background_mean;
        v.min(f64::from(IR_MAX))
    }

    /// The eight readings at `pose`. With `rng = None`, the noise-free mean
    /// response plus the mean background, rounded and clamped.
    pub fn read<R: Rng>(&self, arena: &Arena, pose: &Pose, mut rng: Option<&mut R>) -> IrReading {
        let m = &self.model;
        let rel = Normal::new(0.0, m.noise_rel.max(0.0)).expect("finite sd");
        let bg = Normal::new(m.background_mean, m.background_sd.max(0.0)).expect("finite sd");
        let mut out = [0u16; N_SENSORS];
        for (i, o) in out.iter_mut().enumerate() {
            let mean = self
                .mean_response(arena, pose, i)
                .min(f64::from(IR_MAX) * 4.0);
            let v = match rng.as_deref_mut() {
                Some(r) => mean * (1.0 + rel.sample(r)) + bg.sample(r),
                None => mean + m.background_mean,
            };
            *o = v.round().clamp(0.0, f64::from(IR_MAX)) as u16;
        }
        out
    }
}

/// The fan of `rays` rays over a cone of half-width `cone_half_deg`:
/// (offset angle in rad, weight), weights summing to 1.
fn fan(cone_half_deg: f64, rays: usize) -> Vec<(f64, f64)> {
    let n = rays.max(1);
    let span = 1.6 * cone_half_deg; // w(1.6 δ½) ≈ 0.011
    let raw: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let delta = if n == 1 {
                0.0
            } else {
                -span + 2.0 * span * i as f64 / (n - 1) as f64
            };
            let w = (-(2f64.ln()) * (delta / cone_half_deg).powi(4)).exp();
            (delta.to_radians(), w)
        })
        .collect();
    let total: f64 = raw.iter().map(|(_, w)| w).sum();
    raw.into_iter().map(|(d, w)| (d, w / total)).collect()
}

impl Default for IrSensors {
    fn default() -> Self {
        IrSensors::new(IrModel::default())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curve_is_monotone_saturates_and_fades() {
        let s = IrSensors::default();
        for i in 0..N_SENSORS {
            let mut prev = f64::INFINITY;
            for mm in 0..80 {
                let v = s.wall_curve(i, mm as f64 / 1000.0, 0.0);
                assert!(v <= prev + 1e-9, "sensor {i} rises at {mm} mm");
                prev = v;
            }
            assert_eq!(
                s.wall_curve(i, 0.015, 0.0),
                1023.0,
                "sensor {i} saturated at 15 mm"
            );
            let half = s.model.half_distance_mm[i] / 1000.0;
            assert!((s.wall_curve(i, half, 0.0) - 503.0).abs() < 1e-6);
            assert!(
                s.wall_curve(i, 0.045, 0.0) < 60.0,
                "sensor {i} below 60 at 45 mm"
            );
            assert!(
                s.wall_curve(i, 0.075, 0.0) < 5.0,
                "sensor {i} ~background at 75 mm"
            );
        }
    }

    #[test]
    fn published_ranges_hold() {
        let s = IrSensors::default();
        for i in 0..N_SENSORS {
            // Saturation ends between 17 and 21.5 mm.
            let sat_end = (100..300)
                .map(|t| t as f64 / 10.0)
                .find(|mm| s.wall_curve(i, mm / 1000.0, 0.0) < 1023.0)
                .unwrap();
            assert!(
                (17.0..=21.5).contains(&sat_end),
                "sensor {i}: saturation ends at {sat_end} mm"
            );
            // Reads 500 between 22 and 27 mm.
            let v22 = s.wall_curve(i, 0.022, 0.0);
            let v27 = s.wall_curve(i, 0.027, 0.0);
            assert!(
                v22 >= 500.0 && v27 <= 500.0,
                "sensor {i}: {v22} at 22, {v27} at 27"
            );
        }
    }

    #[test]
    fn incidence_response_matches_measurements() {
        let s = IrSensors::default();
        for i in 0..N_SENSORS {
            let d = s.model.half_distance_mm[i] / 1000.0;
            let r = |deg: f64| (s.wall_curve(i, d, deg) - 3.0) / (s.wall_curve(i, d, 0.0) - 3.0);
            assert!(r(10.0) > 0.8, "sensor {i}: {} at 10°", r(10.0));
            assert!(
                r(20.0) > 0.4 && r(25.0) < 0.6,
                "sensor {i}: {} at 20°, {} at 25°",
                r(20.0),
                r(25.0)
            );
            assert!(r(40.0) < 0.1, "sensor {i}: {} at 40°", r(40.0));
            assert!((r(-15.0) - r(15.0)).abs() < 1e-9, "symmetric");
        }
    }

    #[test]
    fn reflectance_scales_the_echo() {
        let arena = |refl: f64| {
            let t = format!("name='t'\nsize=[1.0,1.0]\n[[obstacles]]\nrect=[0.53,0.2,0.6,0.8]\nreflectance={refl}\n");
            Arena::from_toml(std::path::Path::new("t"), &t).unwrap()
        };
        let s = IrSensors::default();
        // Front sensors 2 and 3 face +x; the rect face is 30 mm from the body edge.
        let pose = Pose::new(0.5 - BODY_RADIUS + 0.0025, 0.5, 0.0);
        let white = s.mean_response(&arena(1.0), &pose, 2);
        let grey = s.mean_response(&arena(0.5), &pose, 2);
        assert!(white > 50.0);
        assert!((grey / white - 0.5).abs() < 1e-9);
    }
}
