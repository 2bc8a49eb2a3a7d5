//! The 12-10-1 multilayer perceptron of the paper's Sec. 4: the 12 inputs of
//! [`super::local::features`], 10 sigmoid hidden units, one sigmoid output
//! read as P(cell occupied).

#![allow(deprecated)] // burn 0.22 deprecates the NdArray device, the backend this crate enables.

use super::local::N_INPUTS;
use burn::module::{ModuleMapper, Param, ParamId};
use burn::nn::{Linear, LinearConfig, Sigmoid};
use burn::prelude::*;
use std::sync::Mutex;

/// Hidden units.
pub const N_HIDDEN: usize = 10;

/// The architecture, as recorded in a model's metadata.
pub const ARCHITECTURE: &str = "12-10-1 MLP, sigmoid hidden and output (burn Linear)";

/// The network.
#[derive(Module, Debug)]
pub struct InverseSensorNet {
    hidden: Linear,
    output: Linear,
    activation: Sigmoid,
}

/// The NdArray backend's generator is global, so seeding and drawing the
/// initial weights happen under one lock: concurrent initialisations
/// (e.g. parallel tests) cannot interleave their draws.
static INIT_LOCK: Mutex<()> = Mutex::new(());

impl InverseSensorNet {
    /// A network with burn's default (Kaiming-uniform) initial weights,
    /// drawn after `device.seed(seed)`.
    pub fn init(device: &Device, seed: u64) -> Self {
        let _guard = INIT_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        device.seed(seed);
        InverseSensorNet {
            hidden: LinearConfig::new(N_INPUTS, N_HIDDEN).init(device),
            output: LinearConfig::new(N_HIDDEN, 1).init(device),
            activation: Sigmoid::new(),
        }
    }

    /// A network to load saved weights into (its initial draws are discarded).
    pub fn blank(device: &Device) -> Self {
        let _guard = INIT_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        InverseSensorNet {
            hidden: LinearConfig::new(N_INPUTS, N_HIDDEN).init(device),
            output: LinearConfig::new(N_HIDDEN, 1).init(device),
            activation: Sigmoid::new(),
        }
    }

    /// `[batch, 12]` inputs → `[batch, 1]` occupancy probabilities.
    pub fn forward(&self, input: Tensor<2>) -> Tensor<2> {
        let h = self.activation.forward(self.hidden.forward(input));
        self.activation.forward(self.output.forward(h))
    }

    /// Shapes of the weight matrices, `[[12, 10], [10, 1]]` for a sound model.
    pub fn weight_shapes(&self) -> [[usize; 2]; 2] {
        [self.hidden.weight.dims(), self.output.weight.dims()]
    }

    /// All parameters flattened (hidden weight, hidden bias, output weight,
    /// output bias), for determinism checks.
    pub fn parameters(&self) -> Vec<f32> {
        let mut out = Vec::new();
        for t in [self.hidden.weight.val(), self.output.weight.val()] {
            out.extend(t.into_data().to_vec::<f32>().unwrap_or_default());
        }
        for b in [&self.hidden.bias, &self.output.bias].into_iter().flatten() {
            out.extend(b.val().into_data().to_vec::<f32>().unwrap_or_default());
        }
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
/// batched forward pass and returns one probability per row.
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
