//! Fused CPU kernels of the expert network, each one pass forward and one backward: the J
//! branch layers of seed Figure 5.6 (`tanh(W_j x_j + b_j)` for every joint branch j at once)
//! and the trunk's bias + tanh after a matrix product.
//!
//! They are a burn backend extension ([`ExpertKernels`]) implemented for the Flex CPU backend
//! and for autodiff over it, with hand-written backward passes. Built from burn's own
//! operations, a branch layer was a batched matrix product of `[B, w] · [w, h]` blocks (tiny
//! for gemm), a bias add and tanh as seven element-wise operations (libm's `tanhf` is scalar),
//! each with its own allocation and backward step; here a layer is one loop nest whose inner
//! loops run over the batch (activations are kept feature-major, `[J, d, B]`) and
//! vectorise (compiled for AVX2 and AVX-512 too, picked at run time), and tanh is a
//! branch-free polynomial (see [`tanh`]). On other backends (wgpu,
//! CUDA) and other float types the same maths is composed from burn operations instead.
//!
//! Every sum runs in a fixed order, independent of the thread count, so training stays
//! byte-reproducible.

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::CheckpointStrategy;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::flex::FlexTensor;
use burn::backend::tensor::FloatTensor;
use burn::backend::TensorMetadata;
use burn::backend::{backend_extension, Autodiff, Backend, Dispatch, DispatchDevice, Flex};
use burn::tensor::{DType, Tensor, TensorData};
use multiversion::multiversion;
use rayon::prelude::*;

/// Fused operations of the expert network (see the module docs).
#[backend_extension(Flex, Autodiff)]
pub trait ExpertKernels: Backend {
    /// One branch layer for all J branches: `x` `[J, d_in, B]`, `weight` `[J, d_in, d_out]`,
    /// `bias` `[J, d_out]` → `tanh(Wᵀx + b)` as `[J, d_out, B]`.
    fn branch_tanh(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
    ) -> FloatTensor<Self>;

    /// `tanh(z + bias)` for `z` `[B, n]` and `bias` `[n]`.
    fn bias_tanh(z: FloatTensor<Self>, bias: FloatTensor<Self>) -> FloatTensor<Self>;
}

/// [`ExpertKernels::branch_tanh`] on any device: fused on Flex f32, composed elsewhere.
pub fn branch_tanh(x: Tensor<3>, weight: Tensor<3>, bias: Tensor<2>) -> Tensor<3> {
    if fused(&x) {
        Tensor::from_dispatch(<Dispatch as ExpertKernels>::branch_tanh(
            x.into_dispatch(),
            weight.into_dispatch(),
            bias.into_dispatch(),
        ))
    } else {
        let z = weight.swap_dims(1, 2).matmul(x) + bias.unsqueeze_dim::<3>(2);
        composed_tanh(z)
    }
}

/// [`ExpertKernels::bias_tanh`] on any device: fused on Flex f32, composed elsewhere.
pub fn bias_tanh(z: Tensor<2>, bias: Tensor<1>) -> Tensor<2> {
    if fused(&z) {
        Tensor::from_dispatch(<Dispatch as ExpertKernels>::bias_tanh(
            z.into_dispatch(),
            bias.into_dispatch(),
        ))
    } else {
        composed_tanh(z + bias.unsqueeze_dim::<2>(0))
    }
}

/// tanh from burn operations for the backends without the fused kernels:
/// `1 − 2 / (e^{2x} + 1)` with x clamped above at 15 (tanh is 1 in f32 there).
pub fn composed_tanh<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    let e = x.clamp_max(15.0).mul_scalar(2.0).exp();
    e.add_scalar(1.0).recip().mul_scalar(-2.0).add_scalar(1.0)
}

/// Whether `t` runs on the fused kernels (Flex, with or without autodiff, f32).
fn fused<const D: usize>(t: &Tensor<D>) -> bool {
    let flex = match t.device().as_dispatch() {
        DispatchDevice::Flex(_) => true,
        DispatchDevice::Autodiff(ad) => matches!(ad.clone().inner(), DispatchDevice::Flex(_)),
        #[allow(unreachable_patterns)]
        _ => false,
    };
    flex && t.dtype() == DType::F32
}

/// tanh of one value to within a few f32 ulps, branch-free so loops over it vectorise:
/// `tanh t = −m / (2 + m)` with `m = expm1(−2t)`, t = |x| capped at 9 (tanh 9 rounds to 1),
/// `expm1` by range reduction `−2t·log₂e = n + f` (|f| ≤ ½), a degree-7 Taylor polynomial of
/// `2^f − 1` and the exact scale `2ⁿ` built from its exponent bits. Computing `m` rather than
/// `e^{−2t}` keeps small arguments accurate (tanh x ≈ x). NaN stays NaN; ±∞ gives ±1.
#[inline(always)]
pub fn tanh(x: f32) -> f32 {
    const MAGIC: f32 = 12_582_912.0; // 1.5 · 2²³: adding it rounds to an integer
    let a = x.abs();
    let t = if a > 9.0 { 9.0 } else { a };
    let y = t * (-2.0 * std::f32::consts::LOG2_E);
    let shifted = y + MAGIC;
    let n = shifted - MAGIC;
    let u = (y - n) * std::f32::consts::LN_2;
    let p = u
        * (1.0
            + u * (1.0 / 2.0
                + u * (1.0 / 6.0
                    + u * (1.0 / 24.0
                        + u * (1.0 / 120.0 + u * (1.0 / 720.0 + u * (1.0 / 5040.0)))))));
    let exponent = shifted.to_bits().wrapping_sub(MAGIC.to_bits()) as i32;
    let scale = f32::from_bits((exponent.wrapping_add(127) as u32) << 23);
    let m = scale * p + (scale - 1.0);
    (-m / (2.0 + m)).copysign(x)
}

/// `out[k] = tanh(out[k])`.
#[inline(always)]
fn tanh_in_place(values: &mut [f32]) {
    for v in values {
        *v = tanh(*v);
    }
}

/// Lanes of the partial sums in [`dot`] and [`sum`]: one AVX-512 register.
const LANES: usize = 16;

/// The partial sums of [`dot`] and [`sum`] added in a fixed tree order.
#[inline(always)]
fn reduce(acc: [f32; LANES], tail: f32) -> f32 {
    let mut width = LANES;
    let mut acc = acc;
    while width > 1 {
        width /= 2;
        for k in 0..width {
            acc[k] += acc[k + width];
        }
    }
    acc[0] + tail
}

/// `Σ_b a[b]·g[b]` with [`LANES`] partial sums in a fixed order (so it vectorises and
/// repeats bit for bit).
#[inline(always)]
fn dot(a: &[f32], g: &[f32]) -> f32 {
    let (a_blocks, a_tail) = a.as_chunks::<LANES>();
    let (g_blocks, g_tail) = g.as_chunks::<LANES>();
    let mut acc = [0.0f32; LANES];
    for (x, y) in a_blocks.iter().zip(g_blocks) {
        acc = std::array::from_fn(|k| acc[k] + x[k] * y[k]);
    }
    let mut tail = 0.0;
    for (x, y) in a_tail.iter().zip(g_tail) {
        tail += x * y;
    }
    reduce(acc, tail)
}

/// `Σ_b g[b]` in the order of [`dot`].
#[inline(always)]
fn sum(g: &[f32]) -> f32 {
    let (blocks, rest) = g.as_chunks::<LANES>();
    let mut acc = [0.0f32; LANES];
    for x in blocks {
        acc = std::array::from_fn(|k| acc[k] + x[k]);
    }
    reduce(acc, rest.iter().sum())
}

/// `dw[i, o] = Σ_b x[i, b]·pre[o, b]` and `db[o] = Σ_b pre[o, b]` (x `[d_in, B]`, pre
/// `[d_out, B]`). The sums are what LLVM does not vectorise from [`dot`] (it pairs lanes two
/// by two), so on AVX-512 they are written with its intrinsics, one register of [`LANES`]
/// partial sums; the lanes and their reduction are those of [`dot`], so every path gives the
/// same bits.
fn weight_grads(x: &[f32], pre: &[f32], dw: &mut [f32], db: &mut [f32], batch: usize) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU was just checked to support AVX-512F.
        unsafe { weight_grads_avx512(x, pre, dw, db, batch) };
        return;
    }
    weight_grads_portable(x, pre, dw, db, batch);
}

/// [`weight_grads`] without intrinsics.
fn weight_grads_portable(x: &[f32], pre: &[f32], dw: &mut [f32], db: &mut [f32], batch: usize) {
    let d_out = db.len();
    for (o, p) in pre.chunks_exact(batch).enumerate() {
        db[o] = sum(p);
        for (i, x_i) in x.chunks_exact(batch).enumerate() {
            dw[i * d_out + o] = dot(x_i, p);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn weight_grads_avx512(x: &[f32], pre: &[f32], dw: &mut [f32], db: &mut [f32], batch: usize) {
    use std::arch::x86_64::{__m512, _mm512_storeu_ps};
    use std::arch::x86_64::{_mm512_add_ps, _mm512_loadu_ps, _mm512_mul_ps, _mm512_setzero_ps};
    let lanes = |v: __m512| {
        let mut out = [0.0f32; LANES];
        // SAFETY: `out` holds 16 floats.
        unsafe { _mm512_storeu_ps(out.as_mut_ptr(), v) };
        out
    };
    let d_out = db.len();
    for (o, p) in pre.chunks_exact(batch).enumerate() {
        let (p_blocks, p_tail) = p.as_chunks::<LANES>();
        let mut acc = _mm512_setzero_ps();
        for block in p_blocks {
            // SAFETY: each block holds 16 floats.
            acc = _mm512_add_ps(acc, unsafe { _mm512_loadu_ps(block.as_ptr()) });
        }
        db[o] = reduce(lanes(acc), p_tail.iter().sum());
        for (i, x_i) in x.chunks_exact(batch).enumerate() {
            let (x_blocks, x_tail) = x_i.as_chunks::<LANES>();
            let mut acc = _mm512_setzero_ps();
            for (xb, pb) in x_blocks.iter().zip(p_blocks) {
                // SAFETY: each block holds 16 floats.
                let (xv, pv) =
                    unsafe { (_mm512_loadu_ps(xb.as_ptr()), _mm512_loadu_ps(pb.as_ptr())) };
                acc = _mm512_add_ps(acc, _mm512_mul_ps(xv, pv));
            }
            let mut tail = 0.0;
            for (a, b) in x_tail.iter().zip(p_tail) {
                tail += a * b;
            }
            dw[i * d_out + o] = reduce(lanes(acc), tail);
        }
    }
}

/// The dimensions of a branch layer.
#[derive(Debug, Clone, Copy)]
struct BranchDims {
    joints: usize,
    d_in: usize,
    d_out: usize,
    batch: usize,
}

/// The values of a contiguous f32 Flex tensor (copied into order when it is strided).
fn values(t: &FlexTensor) -> std::borrow::Cow<'_, [f32]> {
    match t.as_slice::<f32>() {
        Some(v) => std::borrow::Cow::Borrowed(v),
        None => std::borrow::Cow::Owned(
            t.to_contiguous()
                .as_slice::<f32>()
                .map(<[f32]>::to_vec)
                .unwrap_or_else(|| panic!("expert kernels take f32 tensors, got {:?}", t.dtype())),
        ),
    }
}

fn tensor(values: Vec<f32>, shape: Vec<usize>) -> FlexTensor {
    FlexTensor::from_data(TensorData::new(values, shape))
}

fn branch_dims(x: &FlexTensor, weight: &FlexTensor, bias: &FlexTensor) -> BranchDims {
    let (xs, ws, bs) = (x.shape(), weight.shape(), bias.shape());
    let dims = BranchDims {
        joints: ws[0],
        d_in: ws[1],
        d_out: ws[2],
        batch: xs[2],
    };
    assert!(
        xs.num_dims() == 3
            && xs[0] == dims.joints
            && xs[1] == dims.d_in
            && bs.num_dims() == 2
            && bs[0] == dims.joints
            && bs[1] == dims.d_out,
        "branch layer: input {xs:?}, weight {ws:?} and bias {bs:?} do not fit"
    );
    dims
}

/// Runs `job` on every item, on rayon's pool, or in order on this thread when the pool has
/// one thread (sending each job to a one-thread pool costs more than the job).
fn for_each_joint<T: Send>(items: Vec<T>, job: impl Fn(T) + Sync + Send) {
    if rayon::current_num_threads() > 1 {
        items.into_par_iter().for_each(job);
    } else {
        items.into_iter().for_each(job);
    }
}

/// Forward of one branch: `out` `[d_out, B]` = tanh(Wᵀx + b) for `x` `[d_in, B]`, `w`
/// `[d_in, d_out]`. Compiled for AVX-512 and AVX2 as well, chosen at run time; all versions
/// do the same IEEE operations in the same order (no fused multiply-adds), so they agree bit
/// for bit.
#[multiversion(targets("x86_64+avx512f", "x86_64+avx2"))]
fn branch_forward_joint(x: &[f32], w: &[f32], bias: &[f32], out: &mut [f32], batch: usize) {
    let d_out = bias.len();
    for (o, row) in out.chunks_exact_mut(batch).enumerate() {
        row.fill(bias[o]);
        for (i, x_i) in x.chunks_exact(batch).enumerate() {
            let w = w[i * d_out + o];
            for (r, xv) in row.iter_mut().zip(x_i) {
                *r += w * xv;
            }
        }
        tanh_in_place(row);
    }
}

/// Forward of one branch layer: `[J, d_out, B]`.
fn branch_forward(x: &[f32], weight: &[f32], bias: &[f32], d: BranchDims) -> Vec<f32> {
    let (xs, ws, ys) = (d.d_in * d.batch, d.d_in * d.d_out, d.d_out * d.batch);
    let mut out = vec![0.0f32; d.joints * ys];
    let parts: Vec<(usize, &mut [f32])> = out.chunks_exact_mut(ys).enumerate().collect();
    for_each_joint(parts, |(j, out_j)| {
        branch_forward_joint(
            &x[j * xs..][..xs],
            &weight[j * ws..][..ws],
            &bias[j * d.d_out..][..d.d_out],
            out_j,
            d.batch,
        )
    });
    out
}

/// Backward of one branch (shapes as [`branch_forward_joint`]; `pre` is scratch of the
/// output's size): fills `dw`, `db` and, when given, `dx`.
#[allow(clippy::too_many_arguments)]
#[multiversion(targets("x86_64+avx512f", "x86_64+avx2"))]
fn branch_backward_joint(
    x: &[f32],
    w: &[f32],
    y: &[f32],
    grad: &[f32],
    pre: &mut [f32],
    dw: &mut [f32],
    db: &mut [f32],
    dx: Option<&mut [f32]>,
    batch: usize,
) {
    let d_out = db.len();
    // The gradient before the tanh: g (1 − y²).
    for ((p, yv), gv) in pre.iter_mut().zip(y).zip(grad) {
        *p = gv * (1.0 - yv * yv);
    }
    weight_grads(x, pre, dw, db, batch);
    if let Some(dx) = dx {
        for (i, row) in dx.chunks_exact_mut(batch).enumerate() {
            row.fill(0.0);
            for (o, p) in pre.chunks_exact(batch).enumerate() {
                let w = w[i * d_out + o];
                for (r, pv) in row.iter_mut().zip(p) {
                    *r += w * pv;
                }
            }
        }
    }
}

/// One joint's share of a branch layer's backward buffers: (joint, scratch, dw, db, dx).
type JointGrads<'a> = (
    usize,
    &'a mut [f32],
    &'a mut [f32],
    &'a mut [f32],
    Option<&'a mut [f32]>,
);

/// Backward of one branch layer from its input, weights, output and the output's gradient:
/// (input gradient when `want_dx`, weight gradient, bias gradient).
fn branch_backward(
    x: &[f32],
    weight: &[f32],
    y: &[f32],
    grad: &[f32],
    d: BranchDims,
    want_dx: bool,
) -> (Option<Vec<f32>>, Vec<f32>, Vec<f32>) {
    let (xs, ws, ys) = (d.d_in * d.batch, d.d_in * d.d_out, d.d_out * d.batch);
    let mut pre = vec![0.0f32; d.joints * ys];
    let mut dw = vec![0.0f32; d.joints * ws];
    let mut db = vec![0.0f32; d.joints * d.d_out];
    let mut dx = want_dx.then(|| vec![0.0f32; d.joints * xs]);
    let mut dx_parts: Vec<Option<&mut [f32]>> = match dx.as_mut() {
        Some(dx) => dx.chunks_exact_mut(xs).map(Some).collect(),
        None => (0..d.joints).map(|_| None).collect(),
    };
    let parts: Vec<JointGrads> = pre
        .chunks_exact_mut(ys)
        .zip(dw.chunks_exact_mut(ws))
        .zip(db.chunks_exact_mut(d.d_out))
        .zip(dx_parts.drain(..))
        .enumerate()
        .map(|(j, (((p, w), b), x))| (j, p, w, b, x))
        .collect();
    for_each_joint(parts, |(j, pre_j, dw_j, db_j, dx_j)| {
        branch_backward_joint(
            &x[j * xs..][..xs],
            &weight[j * ws..][..ws],
            &y[j * ys..][..ys],
            &grad[j * ys..][..ys],
            pre_j,
            dw_j,
            db_j,
            dx_j,
            d.batch,
        )
    });
    (dx, dw, db)
}

/// `out[b, k] = tanh(out[b, k] + bias[k])` over rows of `bias.len()`.
#[multiversion(targets("x86_64+avx512f", "x86_64+avx2"))]
fn bias_tanh_rows(out: &mut [f32], bias: &[f32]) {
    for row in out.chunks_exact_mut(bias.len()) {
        for (v, b) in row.iter_mut().zip(bias) {
            *v += b;
        }
        tanh_in_place(row);
    }
}

/// `grad ← g (1 − y²)` (the gradient of z) and the bias gradient, its column sums in row
/// order.
#[multiversion(targets("x86_64+avx512f", "x86_64+avx2"))]
fn bias_tanh_grads(y: &[f32], grad: &mut [f32], db: &mut [f32]) {
    for (gv, yv) in grad.iter_mut().zip(y) {
        *gv *= 1.0 - yv * yv;
    }
    db.fill(0.0);
    for row in grad.chunks_exact(db.len()) {
        for (acc, v) in db.iter_mut().zip(row) {
            *acc += v;
        }
    }
}

/// `t` as a uniquely owned, contiguous tensor whose buffer holds exactly its values: `t`
/// itself when it already is one (a fresh operation's output), else a copy.
fn owned(t: FlexTensor) -> FlexTensor {
    let whole = t.is_unique()
        && t.as_slice::<f32>()
            .is_some_and(|v| v.len() * 4 == t.bytes().len());
    if whole {
        t
    } else {
        let shape = t.shape().to_vec();
        tensor(values(&t).into_owned(), shape)
    }
}

/// The values of a tensor from [`owned`], to write in place.
fn values_mut(t: &mut FlexTensor) -> &mut [f32] {
    t.storage_mut::<f32>()
}

fn check_bias(z: &FlexTensor, bias: &FlexTensor) -> usize {
    let (zs, bs) = (z.shape(), bias.shape());
    assert!(
        zs.num_dims() == 2 && bs.num_dims() == 1 && zs[1] == bs[0],
        "bias tanh: input {zs:?} and bias {bs:?} do not fit"
    );
    bs[0]
}

impl ExpertKernels for Flex {
    fn branch_tanh(x: FlexTensor, weight: FlexTensor, bias: FlexTensor) -> FlexTensor {
        let d = branch_dims(&x, &weight, &bias);
        let out = branch_forward(&values(&x), &values(&weight), &values(&bias), d);
        tensor(out, vec![d.joints, d.d_out, d.batch])
    }

    fn bias_tanh(z: FlexTensor, bias: FlexTensor) -> FlexTensor {
        check_bias(&z, &bias);
        let mut out = owned(z);
        bias_tanh_rows(values_mut(&mut out), &values(&bias));
        out
    }
}

/// The backward step of [`ExpertKernels::branch_tanh`]: state (input, weight, output).
#[derive(Debug)]
struct BranchTanhBackward;

impl Backward<Flex, 3> for BranchTanhBackward {
    type State = (FlexTensor, FlexTensor, FlexTensor);

    fn backward(self, ops: Ops<Self::State, 3>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [node_x, node_w, node_b] = ops.parents;
        let grad = grads.consume::<Flex>(&ops.node);
        let (x, weight, y) = ops.state;
        let d = BranchDims {
            joints: weight.shape()[0],
            d_in: weight.shape()[1],
            d_out: weight.shape()[2],
            batch: x.shape()[2],
        };
        let (dx, dw, db) = branch_backward(
            &values(&x),
            &values(&weight),
            &values(&y),
            &values(&grad),
            d,
            node_x.is_some(),
        );
        if let (Some(node), Some(dx)) = (node_x, dx) {
            grads.register::<Flex>(node.id, tensor(dx, vec![d.joints, d.d_in, d.batch]));
        }
        if let Some(node) = node_w {
            grads.register::<Flex>(node.id, tensor(dw, vec![d.joints, d.d_in, d.d_out]));
        }
        if let Some(node) = node_b {
            grads.register::<Flex>(node.id, tensor(db, vec![d.joints, d.d_out]));
        }
    }
}

/// The backward step of [`ExpertKernels::bias_tanh`]: state, the output.
#[derive(Debug)]
struct BiasTanhBackward;

impl Backward<Flex, 2> for BiasTanhBackward {
    type State = FlexTensor;

    fn backward(self, ops: Ops<Self::State, 2>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [node_z, node_b] = ops.parents;
        let grad = grads.consume::<Flex>(&ops.node);
        let y = ops.state;
        let shape = y.shape().to_vec();
        // dz is written over the incoming gradient when that buffer is ours alone.
        let mut dz = owned(grad);
        let mut db = vec![0.0f32; shape[1]];
        bias_tanh_grads(&values(&y), values_mut(&mut dz), &mut db);
        if let Some(node) = node_z {
            grads.register::<Flex>(node.id, dz);
        }
        if let Some(node) = node_b {
            grads.register::<Flex>(node.id, tensor(db, vec![shape[1]]));
        }
    }
}

impl<C: CheckpointStrategy> ExpertKernels for Autodiff<Flex, C> {
    fn branch_tanh(
        x: FloatTensor<Self>,
        weight: FloatTensor<Self>,
        bias: FloatTensor<Self>,
    ) -> FloatTensor<Self> {
        let (x, x_node) = x.into_parts();
        let (weight, w_node) = weight.into_parts();
        let (bias, b_node) = bias.into_parts();
        match BranchTanhBackward
            .prepare::<C>([x_node, w_node, b_node])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => {
                let y = Flex::branch_tanh(x.clone(), weight.clone(), bias);
                prep.finish((x, weight, y.clone()), y)
            }
            OpsKind::UnTracked(prep) => prep.finish(Flex::branch_tanh(x, weight, bias)),
        }
    }

    fn bias_tanh(z: FloatTensor<Self>, bias: FloatTensor<Self>) -> FloatTensor<Self> {
        let (z, z_node) = z.into_parts();
        let (bias, b_node) = bias.into_parts();
        match BiasTanhBackward
            .prepare::<C>([z_node, b_node])
            .compute_bound()
            .stateful()
        {
            OpsKind::Tracked(prep) => {
                let y = Flex::bias_tanh(z, bias);
                prep.finish(y.clone(), y)
            }
            OpsKind::UnTracked(prep) => prep.finish(Flex::bias_tanh(z, bias)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::tensor::Device;

    #[test]
    fn tanh_matches_libm_to_a_few_ulps() {
        let mut worst: f32 = 0.0;
        for k in -200_000..=200_000 {
            let x = k as f32 * 1e-4;
            let exact = (x as f64).tanh();
            let err = ((tanh(x) as f64 - exact) / exact.abs().max(1e-30)).abs();
            if x != 0.0 {
                worst = worst.max(err as f32);
            }
        }
        assert!(worst < 4.0 * f32::EPSILON, "worst relative error {worst}");
        assert_eq!(tanh(0.0), 0.0);
        assert_eq!(tanh(f32::INFINITY), 1.0);
        assert_eq!(tanh(f32::NEG_INFINITY), -1.0);
        assert!(tanh(f32::NAN).is_nan());
        assert_eq!(tanh(1e-30), 1e-30);
    }

    fn ramp(shape: &[usize], scale: f32) -> TensorData {
        let n: usize = shape.iter().product();
        let v: Vec<f32> = (0..n)
            .map(|i| ((i * 7919 % 97) as f32 / 48.5 - 1.0) * scale)
            .collect();
        TensorData::new(v, shape.to_vec())
    }

    fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().unwrap_or_default()
    }

    /// The loss and the gradients of (x when tracked, W, b, v) of a branch layer followed by a
    /// bias + tanh, fused or from burn's operations.
    fn layer_and_grads(fused_path: bool, track_x: bool) -> Vec<Vec<f32>> {
        let device = Device::flex().autodiff();
        // 19 samples: not a multiple of the 16 lanes, so the tails run too.
        let (j, d_in, d_out, b) = (3, 5, 4, 19);
        let x = Tensor::<3>::from_data(ramp(&[j, d_in, b], 1.5), &device);
        let x = if track_x { x.require_grad() } else { x };
        let w = Tensor::<3>::from_data(ramp(&[j, d_in, d_out], 0.8), &device).require_grad();
        let bias = Tensor::<2>::from_data(ramp(&[j, d_out], 0.3), &device).require_grad();
        let v = Tensor::<1>::from_data(ramp(&[d_out * b], 0.5), &device).require_grad();
        let h = if fused_path {
            branch_tanh(x.clone(), w.clone(), bias.clone())
        } else {
            let pre = w.clone().swap_dims(1, 2).matmul(x.clone());
            composed_tanh(pre + bias.clone().unsqueeze_dim::<3>(2))
        };
        let z = h.reshape([j, d_out * b]);
        let y = if fused_path {
            bias_tanh(z, v.clone())
        } else {
            composed_tanh(z + v.clone().unsqueeze_dim::<2>(0))
        };
        let loss = (y.clone() * y.clone()).sum() + y.sum().mul_scalar(0.3);
        let grads = loss.clone().backward();
        let mut out = vec![floats(loss)];
        if track_x {
            out.push(x.grad(&grads).map(floats).unwrap_or_default());
        } else {
            assert!(x.grad(&grads).is_none());
        }
        out.push(w.grad(&grads).map(floats).unwrap_or_default());
        out.push(bias.grad(&grads).map(floats).unwrap_or_default());
        out.push(v.grad(&grads).map(floats).unwrap_or_default());
        out
    }

    /// Forward and gradients of the fused layers against the composed burn operations.
    #[test]
    fn fused_layers_match_burns_operations() {
        for track_x in [true, false] {
            let fast = layer_and_grads(true, track_x);
            let slow = layer_and_grads(false, track_x);
            assert_eq!(fast.len(), slow.len());
            for (k, (a, b)) in fast.iter().zip(&slow).enumerate() {
                assert!(
                    !a.is_empty() && a.len() == b.len(),
                    "output {k}: {a:?} vs {b:?}"
                );
                for (p, q) in a.iter().zip(b) {
                    assert!(
                        (p - q).abs() <= 2e-5 * (1.0 + q.abs()),
                        "output {k}: {p} vs {q}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_forward_without_autodiff_is_the_same() {
        let (j, d_in, d_out, b) = (2, 3, 4, 33);
        let run = |device: &Device| {
            let x = Tensor::<3>::from_data(ramp(&[j, d_in, b], 1.0), device);
            let w = Tensor::<3>::from_data(ramp(&[j, d_in, d_out], 0.7), device);
            let bias = Tensor::<2>::from_data(ramp(&[j, d_out], 0.2), device);
            floats(branch_tanh(x, w, bias))
        };
        assert_eq!(run(&Device::flex()), run(&Device::flex().autodiff()));
    }

    #[test]
    fn fused_path_is_taken_on_flex_only_for_f32() {
        let t = Tensor::<2>::zeros([2, 2], &Device::flex());
        assert!(fused(&t));
        let t = Tensor::<2>::zeros([2, 2], &Device::flex().autodiff());
        assert!(fused(&t));
        let t = Tensor::<2>::from_data(
            TensorData::new(vec![0.0f64; 4], [2, 2]),
            (&Device::flex(), DType::F64),
        );
        assert!(!fused(&t));
    }

    #[test]
    fn every_weight_gradient_path_gives_the_same_bits() {
        for batch in [1, 16, 37, 256] {
            let x = floats(Tensor::<1>::from_data(
                ramp(&[3 * batch], 1.0),
                &Device::flex(),
            ));
            let pre = floats(Tensor::<1>::from_data(
                ramp(&[4 * batch], 0.6),
                &Device::flex(),
            ));
            let (mut dw, mut db) = (vec![0.0; 12], vec![0.0; 4]);
            weight_grads(&x, &pre, &mut dw, &mut db, batch);
            let (mut dw2, mut db2) = (vec![0.0; 12], vec![0.0; 4]);
            weight_grads_portable(&x, &pre, &mut dw2, &mut db2, batch);
            assert_eq!((dw, db), (dw2, db2), "batch {batch}");
        }
    }
}
