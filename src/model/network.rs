//! The multilayer perceptron of the paper's Sec. 4: the 12 inputs of
//! [`super::features::features`], sigmoid hidden units (the paper: one layer
//! of 10), one sigmoid output read as P(cell occupied). The reference
//! learner ([`super::reference`]) uses the same module with more layers.

#![allow(deprecated)] // burn 0.22 deprecates the NdArray device, the backend this crate enables.

use super::features::N_INPUTS;
use burn::module::{ModuleMapper, Param, ParamId};
use burn::nn::{Initializer, Linear, LinearConfig, Sigmoid};
use burn::prelude::*;
use std::sync::Mutex;

/// Hidden units of the paper's network (12-10-1).
pub const N_HIDDEN: usize = 10;

/// The architecture of a network with these hidden layers, as recorded in a
/// model's metadata, e.g. "12-10-1 MLP, sigmoid hidden and output (burn Linear)".
pub fn architecture(hidden: &[usize]) -> String {
    let sizes: Vec<String> = std::iter::once(N_INPUTS)
        .chain(hidden.iter().copied())
        .chain(std::iter::once(1))
        .map(|n| n.to_string())
        .collect();
    format!(
        "{} MLP, sigmoid hidden and output (burn Linear)",
        sizes.join("-")
    )
}

/// The network: a first hidden layer, optional further hidden layers
/// (`deep`, empty for the paper's 12-H-1, so its file keeps the names
/// `hidden` and `output`), and the output unit.
#[derive(Module, Debug)]
pub struct InverseSensorNet {
    hidden: Linear,
    deep: Vec<Linear>,
    output: Linear,
    activation: Sigmoid,
}

/// The NdArray backend's generator is global, so seeding and drawing the
/// initial weights happen under one lock: concurrent initialisations
/// (e.g. parallel tests) cannot interleave their draws.
static INIT_LOCK: Mutex<()> = Mutex::new(());

/// Glorot (Xavier) uniform initial weights, U(±√(6 / (fan_in + fan_out))),
/// the scale suited to sigmoid units; biases start at 0.
fn layer(d_input: usize, d_output: usize, device: &Device) -> Linear {
    let mut l = LinearConfig::new(d_input, d_output)
        .with_initializer(Initializer::XavierUniform { gain: 1.0 })
        .init(device);
    l.bias = l.bias.map(|b| b.map(|t| t.zeros_like()));
    l
}

impl InverseSensorNet {
    fn build(device: &Device, hidden: &[usize]) -> Self {
        assert!(!hidden.is_empty() && hidden.iter().all(|h| *h > 0));
        let deep = hidden
            .windows(2)
            .map(|w| layer(w[0], w[1], device))
            .collect();
        InverseSensorNet {
            hidden: layer(N_INPUTS, hidden[0], device),
            deep,
            output: layer(hidden[hidden.len() - 1], 1, device),
            activation: Sigmoid::new(),
        }
    }

    /// A network with hidden layers of `hidden` units (`[10]`: the paper's)
    /// and Glorot-uniform initial weights drawn after `device.seed(seed)`.
    /// Every size must be at least 1 (checked by the configs).
    pub fn init(device: &Device, seed: u64, hidden: &[usize]) -> Self {
        let _guard = INIT_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        device.seed(seed);
        Self::build(device, hidden).drawn()
    }

    /// A network to load saved weights into (its initial draws are discarded).
    pub fn blank(device: &Device, hidden: &[usize]) -> Self {
        let _guard = INIT_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        Self::build(device, hidden).drawn()
    }

    /// Draws every weight now: burn initialises a parameter lazily, on its
    /// first use, and that draw must happen under [`INIT_LOCK`] (trainings
    /// running in parallel would otherwise interleave their draws from the
    /// global generator, and a seed would no longer fix the weights).
    fn drawn(self) -> Self {
        for l in self.layers() {
            let _ = l.weight.val();
        }
        self
    }

    fn layers(&self) -> impl Iterator<Item = &Linear> {
        std::iter::once(&self.hidden)
            .chain(&self.deep)
            .chain(std::iter::once(&self.output))
    }

    /// `[batch, 12]` inputs → `[batch, 1]` occupancy probabilities.
    pub fn forward(&self, input: Tensor<2>) -> Tensor<2> {
        let mut h = self.activation.forward(self.hidden.forward(input));
        for l in &self.deep {
            h = self.activation.forward(l.forward(h));
        }
        self.activation.forward(self.output.forward(h))
    }

    /// Shapes `[d_input, d_output]` of the weight matrices, input layer first:
    /// `[[12, 10], [10, 1]]` for the paper's network.
    pub fn weight_shapes(&self) -> Vec<[usize; 2]> {
        self.layers().map(|l| l.weight.dims()).collect()
    }

    /// Each layer's weights (`[d_input, d_output]`, row-major) and biases
    /// (zeros if the layer has none), input layer first.
    pub fn dense_layers(&self) -> Vec<(Vec<f32>, Vec<f32>)> {
        let values = |t: Tensor<2>| t.into_data().to_vec::<f32>().unwrap_or_default();
        self.layers()
            .map(|l| {
                let [_, d_out] = l.weight.dims();
                let bias = match &l.bias {
                    Some(b) => b.val().into_data().to_vec::<f32>().unwrap_or_default(),
                    None => vec![0.0; d_out],
                };
                (values(l.weight.val()), bias)
            })
            .collect()
    }

    /// All parameters flattened (weights layer by layer, then biases), for
    /// determinism checks.
    pub fn parameters(&self) -> Vec<f32> {
        let layers = self.dense_layers();
        let mut out: Vec<f32> = layers.iter().flat_map(|l| l.0.iter().copied()).collect();
        out.extend(layers.iter().flat_map(|l| l.1.iter().copied()));
        out
    }
}

/// First of the fixed parameter ids; ids are saved in `model.bpk`, and ids
/// this large take the same 8 bytes there as burn's random ones.
const STABLE_ID_BASE: u64 = 1 << 62;

/// Numbers the parameters in traversal order (burn draws their ids from an
/// unseeded generator, which would make two runs with the same seed save
/// different `model.bpk` bytes).
#[derive(Default)]
struct StableIds(u64);

impl ModuleMapper for StableIds {
    fn map_float<const D: usize>(&mut self, mut param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        param.id = ParamId::from(STABLE_ID_BASE + self.0);
        self.0 += 1;
        param
    }
}

impl InverseSensorNet {
    /// The same network with its parameters numbered deterministically, so
    /// that its saved bytes depend on its weights alone.
    pub fn with_stable_ids(self) -> Self {
        self.map(&mut StableIds::default())
    }
}

/// The plain CPU device used for inference (no autodiff).
pub fn inference_device() -> Device {
    Device::ndarray()
}

/// The autodiff CPU device used for training.
pub fn training_device() -> Device {
    Device::ndarray().autodiff()
}

/// Runs the network on `rows` (each [`N_INPUTS`] long, row-major) in one
/// batched burn forward pass and returns one probability per row. The
/// reference the fast path ([`super::plain`]) is tested against.
pub fn predict_rows(net: &InverseSensorNet, rows: Vec<f32>, device: &Device) -> Vec<f32> {
    let n = rows.len() / N_INPUTS;
    if n == 0 {
        return Vec::new();
    }
    let x = Tensor::<2>::from_data(TensorData::new(rows, [n, N_INPUTS]), device);
    net.forward(x)
        .into_data()
        .to_vec::<f32>()
        .unwrap_or_else(|_| vec![f32::NAN; n])
}
