//! Braitenberg obstacle avoidance: wheel speeds are a fixed linear function
//! of the eight IR readings, plus a slow random wander so the robot explores
//! rather than repeating one loop.
//!
//!   v_left  = v0 · (1 + Σ_i W_L[i] · s_i) + wander
//!   v_right = v0 · (1 + Σ_i W_R[i] · s_i) − wander
//!
//! with s_i = reading_i / 1023. An obstacle on the left (sensors 0–2) speeds
//! the left wheel and slows the right one, turning the robot away; the front
//! pair (2, 3) also brakes both wheels.

use super::{IrReading, IR_MAX, N_SENSORS};
use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// Weights from the 8 sensors to the left wheel (sensor 0 first).
pub const WEIGHTS_LEFT: [f64; N_SENSORS] = [1.0, 1.6, 1.2, -2.4, -2.0, -1.2, 0.4, 0.4];
/// Weights to the right wheel: the mirror image of [`WEIGHTS_LEFT`].
pub const WEIGHTS_RIGHT: [f64; N_SENSORS] = [-1.2, -2.0, -2.4, 1.2, 1.6, 1.0, 0.4, 0.4];

/// Settings of the avoidance controller.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Braitenberg {
    /// Cruising wheel speed v0 (m/s).
    pub cruise_speed: f64,
    /// Standard deviation of the wander term, as a fraction of v0.
    pub wander: f64,
    /// How much of the wander persists from one call to the next (0..1).
    pub wander_memory: f64,
}

impl Default for Braitenberg {
    fn default() -> Self {
        Braitenberg {
            cruise_speed: 0.05,
            wander: 0.35,
            wander_memory: 0.8,
        }
    }
}

/// The controller's state (the current wander value).
#[derive(Clone, Copy, Debug, Default)]
pub struct Avoidance {
    pub params: Braitenberg,
    wander: f64,
}

impl Avoidance {
    pub fn new(params: Braitenberg) -> Self {
        Avoidance {
            params,
            wander: 0.0,
        }
    }

    /// Wheel speeds (left, right) in m/s for one reading.
    pub fn wheel_speeds<R: Rng>(&mut self, ir: &IrReading, rng: &mut R) -> (f64, f64) {
        let p = self.params;
        let m = p.wander_memory.clamp(0.0, 1.0);
        let innovation = Normal::new(0.0, p.wander * (1.0 - m * m).sqrt())
            .expect("finite sd")
            .sample(rng);
        self.wander = m * self.wander + innovation; // an AR(1) process, sd = wander
        let s = ir.map(|r| f64::from(r) / f64::from(IR_MAX));
        let dot = |w: &[f64; N_SENSORS]| w.iter().zip(&s).map(|(a, b)| a * b).sum::<f64>();
        let v0 = p.cruise_speed;
        let w = self.wander * v0;
        let vl = v0 * (1.0 + dot(&WEIGHTS_LEFT)) + w;
        let vr = v0 * (1.0 + dot(&WEIGHTS_RIGHT)) - w;
        let limit = 3.0 * v0;
        (vl.clamp(-limit, limit), vr.clamp(-limit, limit))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn turns_away_from_obstacles() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let mut a = Avoidance::new(Braitenberg {
            wander: 0.0,
            ..Default::default()
        });
        let (l, r) = a.wheel_speeds(&[900, 600, 100, 0, 0, 0, 0, 0], &mut rng);
        assert!(l > r, "obstacle on the left: turn right ({l} vs {r})");
        let (l, r) = a.wheel_speeds(&[0, 0, 0, 100, 600, 900, 0, 0], &mut rng);
        assert!(r > l, "obstacle on the right: turn left");
        let (l, r) = a.wheel_speeds(&[0; 8], &mut rng);
        assert!((l - r).abs() < 1e-12 && l > 0.0, "free: straight ahead");
        let (l, r) = a.wheel_speeds(&[0, 0, 1023, 1023, 0, 0, 0, 0], &mut rng);
        assert!(l < 0.0 && r < 0.0, "wall ahead: back off");
    }
}
