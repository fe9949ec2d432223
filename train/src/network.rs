//! The networks in burn: the per-joint-branch inverse-dynamics expert of seed Figure 5.6 /
//! Table 5.2 and the vision gating network of Figure 5.7.
//!
//! The J branches (w → 10 → 5, tanh) are one fused layer each over all branches (a `[J, w, B]`
//! input against `[J, w, h]` weights; `crate::kernels`), not J modules in a loop; their
//! outputs, concatenated (5J, plus any visual features), feed the trunk 5J → 240 → 70 → J
//! (tanh between, linear output).
//! Parameters are initialised from a seeded ChaCha stream (uniform ±1/√fan_in, PyTorch's
//! `nn.Linear` range) with stable parameter ids, so a run is reproducible and an optimiser
//! state saved for resuming matches the rebuilt model.

use std::collections::BTreeMap;

use crate::kernels;
use burn::module::{Module, Param, ParamId};
use burn::nn::Linear;
use burn::tensor::{activation, Device, Tensor, TensorData};
use perceive::checkpoint::{ExpertArchitecture, GateOutput, GatingArchitecture, StoredTensor};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `layers` in turn with tanh between them (not after the last): the trunk and the gate.
fn linear_stack(layers: &[Linear], mut z: Tensor<2>) -> Tensor<2> {
    let last = layers.len().saturating_sub(1);
    for (k, layer) in layers.iter().enumerate() {
        z = match (&layer.bias, k < last) {
            (Some(bias), true) => kernels::bias_tanh(z.matmul(layer.weight.val()), bias.val()),
            (None, true) => kernels::composed_tanh(layer.forward(z)),
            (_, false) => layer.forward(z),
        };
    }
    z
}

/// One layer of the J branches, feature-major: `[J, d_in, B] → tanh(Wᵀ·x + b)` as
/// `[J, d_out, B]` (the fused kernel of [`kernels::branch_tanh`] on the CPU).
#[derive(Module, Debug)]
pub struct BranchLayer {
    /// `[J, d_in, d_out]`.
    pub weight: Param<Tensor<3>>,
    /// `[J, d_out]`.
    pub bias: Param<Tensor<2>>,
}

impl BranchLayer {
    /// Forward over all branches at once.
    pub fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        kernels::branch_tanh(x, self.weight.val(), self.bias.val())
    }
}

/// The inverse-dynamics expert (optionally with visual features appended to the trunk input).
#[derive(Module, Debug)]
pub struct ExpertNet {
    /// Branch layers.
    pub branch: Vec<BranchLayer>,
    /// Trunk layers.
    pub trunk: Vec<Linear>,
}

/// The gating network: features → … → E mixture weights.
#[derive(Module, Debug)]
pub struct GatingNet {
    /// Layers.
    pub gate: Vec<Linear>,
}

/// Builds tensors for named parameters, in order, with stable ids.
struct ParamSource<'a> {
    values: &'a BTreeMap<String, StoredTensor>,
    device: &'a Device,
    next_id: u64,
}

impl ParamSource<'_> {
    fn take<const D: usize>(&mut self, name: &str) -> Param<Tensor<D>> {
        let id = ParamId::from(self.next_id);
        self.next_id += 1;
        let t = &self.values[name];
        let data = TensorData::new(t.values.clone(), t.shape.clone());
        let tensor = Tensor::<D>::from_data(data, self.device);
        let tensor = if self.device.is_autodiff() {
            tensor.require_grad()
        } else {
            tensor
        };
        Param::initialized(id, tensor)
    }

    fn linear(&mut self, prefix: &str, k: usize) -> Linear {
        Linear {
            weight: self.take::<2>(&format!("{prefix}.{k}.weight")),
            bias: Some(self.take::<1>(&format!("{prefix}.{k}.bias"))),
        }
    }
}

/// Initial values for `tensors` (uniform ±1/√fan_in, fan_in = the second-to-last dimension for
/// weights, the weight's for biases), drawn in order from a ChaCha8 stream seeded by `seed`.
pub fn initial_values(
    tensors: &[(String, Vec<usize>)],
    seed: u64,
) -> BTreeMap<String, StoredTensor> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = BTreeMap::new();
    let mut fan_in = 1;
    for (name, shape) in tensors {
        if name.ends_with(".weight") {
            fan_in = shape[shape.len() - 2];
        }
        let bound = 1.0 / (fan_in as f32).sqrt();
        let len: usize = shape.iter().product();
        let values = (0..len).map(|_| rng.random_range(-bound..bound)).collect();
        out.insert(
            name.clone(),
            StoredTensor {
                shape: shape.clone(),
                values,
            },
        );
    }
    out
}

impl ExpertNet {
    /// Builds the network of `arch` from named values (a checkpoint or [`initial_values`]).
    pub fn from_values(
        arch: &ExpertArchitecture,
        values: &BTreeMap<String, StoredTensor>,
        device: &Device,
    ) -> Self {
        let mut src = ParamSource {
            values,
            device,
            next_id: 1,
        };
        let branch = (0..arch.branch.len())
            .map(|k| BranchLayer {
                weight: src.take::<3>(&format!("branch.{k}.weight")),
                bias: src.take::<2>(&format!("branch.{k}.bias")),
            })
            .collect();
        let trunk = (0..arch.trunk_sizes().len() - 1)
            .map(|k| src.linear("trunk", k))
            .collect();
        Self { branch, trunk }
    }

    /// `x`: `[J, B, w]` normalised inputs; `features`: `[B, F]` normalised features when the
    /// architecture has them. Returns `[B, J]` normalised predictions.
    pub fn forward(&self, x: Tensor<3>, features: Option<Tensor<2>>) -> Tensor<2> {
        let [_, batch, _] = x.dims();
        // The branches run feature-major ([J, d, B]) so their inner loops run over the batch.
        let mut h = x.swap_dims(1, 2);
        for layer in &self.branch {
            h = layer.forward(h);
        }
        let [joints, width, _] = h.dims();
        let mut z = h.reshape([joints * width, batch]).swap_dims(0, 1);
        if let Some(f) = features {
            z = Tensor::cat(vec![z, f], 1);
        }
        linear_stack(&self.trunk, z)
    }
}

impl GatingNet {
    /// Builds the network of `arch` from named values.
    pub fn from_values(
        arch: &GatingArchitecture,
        values: &BTreeMap<String, StoredTensor>,
        device: &Device,
    ) -> Self {
        let mut src = ParamSource {
            values,
            device,
            next_id: 1,
        };
        let gate = (0..arch.sizes().len() - 1)
            .map(|k| src.linear("gate", k))
            .collect();
        Self { gate }
    }

    /// Mixture weights `[B, E]` for normalised features `[B, F]`.
    pub fn weights(&self, features: Tensor<2>, output: GateOutput) -> Tensor<2> {
        let z = linear_stack(&self.gate, features);
        match output {
            GateOutput::Softmax => activation::softmax(z, 1),
            GateOutput::Linear => z,
        }
    }
}

/// The named values of a module's parameters (for checkpoints), by module path.
pub fn named_values<M: Module>(module: &M) -> BTreeMap<String, StoredTensor> {
    use burn::module::ModuleVisitor;
    struct Collect {
        path: Vec<String>,
        out: BTreeMap<String, StoredTensor>,
    }
    impl ModuleVisitor for Collect {
        fn enter_module(&mut self, name: &str, _container_type: &str) {
            self.path.push(name.to_string());
        }
        fn exit_module(&mut self, _name: &str, _container_type: &str) {
            self.path.pop();
        }
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let tensor = param.val();
            let shape = tensor.dims().to_vec();
            let data = tensor.into_data();
            let values = data
                .as_slice::<f32>()
                .map(|s| s.to_vec())
                .unwrap_or_default();
            self.out
                .insert(self.path.join("."), StoredTensor { shape, values });
        }
    }
    let mut c = Collect {
        path: Vec::new(),
        out: BTreeMap::new(),
    };
    module.visit(&mut c);
    c.out
}
