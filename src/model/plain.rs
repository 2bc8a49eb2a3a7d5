//! Fast batched inference: the trained weights copied once out of burn into
//! plain `f32` arrays and a hand-written forward pass.
//!
//! A local map is one reading and many cells, and the 8 reading inputs are
//! the same for every cell. So the first layer's reading part
//! `W_r·r + b` is computed once per reading; each cell then costs only its
//! 4 position inputs (4·H multiply-adds), H sigmoids and the later layers
//! (H multiply-adds for the paper's 12-H-1). Cells are processed in chunks
//! of [`CHUNK`], unit by unit, so the compiler vectorises across cells.
//!
//! The sigmoid uses [`exp_fast`], a branch-free 2^x with a degree-6
//! polynomial: its absolute error is below 1e-6 everywhere
//! ([`SIGMOID_MAX_ERROR`], tested against the exact sigmoid), and the whole
//! forward pass stays within [`FORWARD_MAX_DIFF`] of burn's (tested). The
//! arithmetic is the same fixed sequence for every cell, so results are
//! identical from run to run, whatever the chunking or the vector width.

use super::features::{
    position_features, reading_features, InputScaling, LocalMapSpec, N_INPUTS, N_POSITION,
};
use super::network::InverseSensorNet;
use crate::robot::khepera::{IrReading, N_SENSORS};
use crate::world::geometry::Vec2;

/// Cells per chunk of the forward pass.
pub const CHUNK: usize = 64;

/// Bound on |sigmoid_fast(a) − σ(a)| over all finite a (tested).
pub const SIGMOID_MAX_ERROR: f32 = 1e-6;

/// Bound on the difference between [`PlainNet`] and burn's forward pass (tested).
pub const FORWARD_MAX_DIFF: f32 = 1e-5;

/// e^x for f32 without branches or library calls: x is clamped to ±87
/// (so the result stays a normal f32), split as x·log2(e) = n + f with n an
/// integer and |f| ≤ 1/2, and e^x = 2^n · 2^f with 2^f from its Taylor
/// series to degree 6 (truncation ≤ 2.4e-7 relative). NaN stays NaN.
#[inline(always)]
pub fn exp_fast(x: f32) -> f32 {
    // 1.5·2^23: adding it rounds to an integer, held in the low mantissa bits.
    const ROUND: f32 = 12_582_912.0;
    const LN2: f32 = std::f32::consts::LN_2;
    const C: [f32; 7] = [
        1.0,
        LN2,
        LN2 * LN2 / 2.0,
        LN2 * LN2 * LN2 / 6.0,
        LN2 * LN2 * LN2 * LN2 / 24.0,
        LN2 * LN2 * LN2 * LN2 * LN2 / 120.0,
        LN2 * LN2 * LN2 * LN2 * LN2 * LN2 / 720.0,
    ];
    let t = x.clamp(-87.0, 87.0) * std::f32::consts::LOG2_E;
    let m = t + ROUND;
    let f = t - (m - ROUND);
    let n = (m.to_bits() as i32).wrapping_sub(ROUND.to_bits() as i32);
    let p = C[0] + f * (C[1] + f * (C[2] + f * (C[3] + f * (C[4] + f * (C[5] + f * C[6])))));
    f32::from_bits((n.wrapping_add(127) << 23) as u32) * p
}

/// The logistic sigmoid 1 / (1 + e^−a) with [`exp_fast`].
#[inline(always)]
pub fn sigmoid_fast(a: f32) -> f32 {
    1.0 / (1.0 + exp_fast(-a))
}

/// One dense layer, weights stored output-major: `w[o * n_in + i]`.
#[derive(Clone, Debug, PartialEq)]
struct Dense {
    n_in: usize,
    n_out: usize,
    w: Vec<f32>,
    b: Vec<f32>,
}

impl Dense {
    fn weight(&self, o: usize, i: usize) -> f32 {
        self.w[o * self.n_in + i]
    }
}

/// A sigmoid MLP with 12 inputs (8 readings, then 4 position features) and
/// one output, ready for fast inference.
#[derive(Clone, Debug, PartialEq)]
pub struct PlainNet {
    layers: Vec<Dense>,
}

/// Reusable buffers of a forward pass: two activations of `width × CHUNK`.
struct Scratch {
    a: Vec<f32>,
    b: Vec<f32>,
}

impl PlainNet {
    /// Copies the weights out of a burn network.
    pub fn from_net(net: &InverseSensorNet) -> Self {
        let layers = net
            .dense_layers()
            .into_iter()
            .map(|(w, b)| {
                // burn stores [d_input, d_output] row-major; transpose.
                let (n_out, n_in) = (b.len(), w.len() / b.len().max(1));
                let mut wt = vec![0f32; w.len()];
                for i in 0..n_in {
                    for o in 0..n_out {
                        wt[o * n_in + i] = w[i * n_out + o];
                    }
                }
                Dense {
                    n_in,
                    n_out,
                    w: wt,
                    b,
                }
            })
            .collect();
        PlainNet { layers }
    }

    /// A network from its layers' weights, output-major (`w[o * n_in + i]`),
    /// and biases, first layer first (for tests with hand-set weights).
    #[cfg(test)]
    pub(crate) fn from_layers(layers: Vec<(Vec<f32>, Vec<f32>)>) -> Self {
        let layers = layers
            .into_iter()
            .map(|(w, b)| Dense {
                n_in: w.len() / b.len().max(1),
                n_out: b.len(),
                w,
                b,
            })
            .collect();
        PlainNet { layers }
    }

    /// Layer sizes, inputs first: `[12, 10, 1]` for the paper's network.
    pub fn sizes(&self) -> Vec<usize> {
        let mut s = vec![self.layers.first().map_or(0, |l| l.n_in)];
        s.extend(self.layers.iter().map(|l| l.n_out));
        s
    }

    fn scratch(&self) -> Scratch {
        let width = self.layers.iter().map(|l| l.n_out).max().unwrap_or(1);
        Scratch {
            a: vec![0.0; width * CHUNK],
            b: vec![0.0; width * CHUNK],
        }
    }

    /// P(occupied) of each cell for one reading: `reading` holds the 8
    /// scaled reading inputs, `positions` the 4 position inputs of each
    /// cell. Appends one probability per cell to `out`.
    pub fn predict_reading(
        &self,
        reading: &[f32; N_SENSORS],
        positions: &[[f32; N_POSITION]],
        out: &mut Vec<f32>,
    ) {
        let first = &self.layers[0];
        // The reading part of the first layer, shared by all cells.
        let base: Vec<f32> = (0..first.n_out)
            .map(|o| reading_part(first, o, reading))
            .collect();
        let mut s = self.scratch();
        for chunk in positions.chunks(CHUNK) {
            for (o, base) in base.iter().enumerate() {
                s.a[o * CHUNK..(o + 1) * CHUNK].fill(*base);
            }
            self.finish_chunk(chunk, &mut s, out);
        }
    }

    /// P(occupied) of arbitrary input rows ([`N_INPUTS`] values each,
    /// row-major), one per row; the same arithmetic as [`Self::predict_reading`].
    pub fn predict_rows(&self, rows: &[f32]) -> Vec<f32> {
        let first = &self.layers[0];
        let mut s = self.scratch();
        let mut out = Vec::with_capacity(rows.len() / N_INPUTS);
        let mut positions = [[0f32; N_POSITION]; CHUNK];
        let whole = rows.len() / N_INPUTS * N_INPUTS;
        for chunk in rows[..whole].chunks(N_INPUTS * CHUNK) {
            let n = chunk.len() / N_INPUTS;
            for (k, row) in chunk.chunks_exact(N_INPUTS).enumerate() {
                let reading: &[f32; N_SENSORS] = row[..N_SENSORS].try_into().expect("8 inputs");
                for o in 0..first.n_out {
                    s.a[o * CHUNK + k] = reading_part(first, o, reading);
                }
                positions[k].copy_from_slice(&row[N_SENSORS..]);
            }
            self.finish_chunk(&positions[..n], &mut s, &mut out);
        }
        out
    }

    /// Given the first layer's reading part in `s.a` (unit-major, CHUNK
    /// per unit), adds the position terms and runs every layer; appends
    /// `positions.len()` outputs.
    fn finish_chunk(&self, positions: &[[f32; N_POSITION]], s: &mut Scratch, out: &mut Vec<f32>) {
        let n = positions.len();
        let mut pos = [[0f32; CHUNK]; N_POSITION];
        for (k, p) in positions.iter().enumerate() {
            for (d, v) in p.iter().enumerate() {
                pos[d][k] = *v;
            }
        }
        let first = &self.layers[0];
        for o in 0..first.n_out {
            let w: [f32; N_POSITION] = std::array::from_fn(|d| first.weight(o, N_SENSORS + d));
            let a: &mut [f32; CHUNK] = (&mut s.a[o * CHUNK..(o + 1) * CHUNK])
                .try_into()
                .expect("chunk");
            for k in 0..CHUNK {
                let z = a[k]
                    + w[0] * pos[0][k]
                    + w[1] * pos[1][k]
                    + w[2] * pos[2][k]
                    + w[3] * pos[3][k];
                a[k] = sigmoid_fast(z);
            }
        }
        for layer in &self.layers[1..] {
            for o in 0..layer.n_out {
                let z: &mut [f32; CHUNK] = (&mut s.b[o * CHUNK..(o + 1) * CHUNK])
                    .try_into()
                    .expect("chunk");
                z.fill(layer.b[o]);
                for i in 0..layer.n_in {
                    let w = layer.weight(o, i);
                    let h: &[f32; CHUNK] =
                        s.a[i * CHUNK..(i + 1) * CHUNK].try_into().expect("chunk");
                    for k in 0..CHUNK {
                        z[k] += w * h[k];
                    }
                }
                for v in z.iter_mut() {
                    *v = sigmoid_fast(*v);
                }
            }
            std::mem::swap(&mut s.a, &mut s.b);
        }
        out.extend_from_slice(&s.a[..n]);
    }
}

/// A [`PlainNet`] with the local map and input scaling it was trained for:
/// local maps straight from raw readings.
#[derive(Clone, Debug, PartialEq)]
pub struct PlainModel {
    pub net: PlainNet,
    pub spec: LocalMapSpec,
    pub scaling: InputScaling,
}

impl PlainModel {
    /// The 4 position inputs of each cell (robot frame, metres).
    pub fn positions(&self, cells: &[Vec2]) -> Vec<[f32; N_POSITION]> {
        cells
            .iter()
            .map(|c| position_features(*c, &self.spec))
            .collect()
    }

    /// P(occupied) of each cell (robot frame, metres) for reading `ir`.
    pub fn predict(&self, ir: &IrReading, cells: &[Vec2]) -> Vec<f32> {
        self.predict_positions(ir, &self.positions(cells))
    }

    /// P(occupied) of cells given by their position inputs ([`Self::positions`]).
    pub fn predict_positions(&self, ir: &IrReading, positions: &[[f32; N_POSITION]]) -> Vec<f32> {
        let mut out = Vec::with_capacity(positions.len());
        self.net
            .predict_reading(&reading_features(ir, self.scaling), positions, &mut out);
        out
    }
}

/// b_o + Σ_i w_oi·r_i over the 8 reading inputs, in sensor order.
fn reading_part(layer: &Dense, o: usize, reading: &[f32; N_SENSORS]) -> f32 {
    let mut z = layer.b[o];
    for (i, r) in reading.iter().enumerate() {
        z += layer.weight(o, i) * r;
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::network::{inference_device, predict_rows, InverseSensorNet};

    #[test]
    fn sigmoid_is_within_its_bound() {
        let mut worst = 0f64;
        for k in -2_000_000..=2_000_000 {
            let a = k as f32 * 5e-5; // [-100, 100]
            let exact = 1.0 / (1.0 + (-f64::from(a)).exp());
            worst = worst.max((f64::from(sigmoid_fast(a)) - exact).abs());
        }
        assert!(worst < f64::from(SIGMOID_MAX_ERROR), "max error {worst}");
        assert_eq!(sigmoid_fast(1e30), 1.0);
        assert_eq!(sigmoid_fast(f32::INFINITY), 1.0);
        assert!(sigmoid_fast(f32::NEG_INFINITY) < 1e-37);
        assert!(sigmoid_fast(f32::NAN).is_nan());
        let rel = (exp_fast(1.0) / std::f32::consts::E - 1.0).abs();
        assert!(rel < 1e-6, "{rel}");
    }

    fn rows(n: usize) -> Vec<f32> {
        // A deterministic spread of inputs in the ranges the features take.
        (0..n * N_INPUTS)
            .map(|i| {
                ((i as f32 * 0.618_034).fract() * 2.0 - 1.0)
                    * if i % N_INPUTS < 8 { 0.5 } else { 1.0 }
            })
            .map(|v| if v < -0.5 { v + 0.5 } else { v })
            .collect()
    }

    #[test]
    fn matches_burns_forward_pass() {
        let device = inference_device();
        for hidden in [vec![10], vec![3], vec![16, 7]] {
            let net = InverseSensorNet::init(&device, 3, &hidden);
            let fast = PlainNet::from_net(&net);
            let mut expect = vec![N_INPUTS];
            expect.extend(&hidden);
            expect.push(1);
            assert_eq!(fast.sizes(), expect);
            let x = rows(300); // more than 4 chunks, with a partial one
            let reference = predict_rows(&net, x.clone(), &device);
            let got = fast.predict_rows(&x);
            assert_eq!(got.len(), 300);
            let diff = got
                .iter()
                .zip(&reference)
                .map(|(a, b)| (a - b).abs())
                .fold(0f32, f32::max);
            assert!(diff < FORWARD_MAX_DIFF, "{hidden:?}: max abs diff {diff}");
        }
    }

    #[test]
    fn one_reading_equals_its_rows_exactly() {
        let net = InverseSensorNet::init(&inference_device(), 5, &[10]);
        let fast = PlainNet::from_net(&net);
        let reading = [0.9, 0.2, 0.0, 0.05, 0.0, 0.0, 0.01, 0.3];
        let positions: Vec<[f32; 4]> = (0..150)
            .map(|k| {
                let t = k as f32 / 150.0;
                [t - 0.5, 0.5 - t * t, t, 2.0 * t - 1.0]
            })
            .collect();
        let mut a = Vec::new();
        fast.predict_reading(&reading, &positions, &mut a);
        let rows: Vec<f32> = positions
            .iter()
            .flat_map(|p| reading.iter().chain(p).copied().collect::<Vec<_>>())
            .collect();
        assert_eq!(a, fast.predict_rows(&rows));
        // The same bits again, and per chunk the same as all at once.
        let mut b = Vec::new();
        for c in positions.chunks(7) {
            fast.predict_reading(&reading, c, &mut b);
        }
        assert_eq!(a, b);
    }
}
