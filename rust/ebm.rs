//! Inference of the grasp energy model (the PointNet EBM trained with torch,
//! `steingrasp.ebm.model`): the energy of hand poses and its gradient with respect to `(t, q)`.
//!
//! The weights come from the same `.safetensors` file torch writes. Batch norm (evaluation mode)
//! is folded into the layer before it at load time, so every layer is one affine map.
//!
//! Frames: both encoders see points relative to the object cloud's centroid (world axes,
//! metres). A pose is `(t, q)`, the hand frame's origin and quaternion `(w, x, y, z)` in the
//! world; the gripper's points are hand-frame points of each preshape. As in torch, `q` is
//! normalised inside the model, so the quaternion gradient is tangent to the unit sphere
//! (scaled by `1/‖q‖`).
//!
//! The network (sizes are read from the file):
//! - object encoder: pointwise layers 3 → … with ReLU, max over points, a linear layer, layer
//!   norm, ReLU → object feature `f_o`;
//! - gripper encoder: the same shape on the posed gripper points → `f_g`;
//! - energy: `[f_o, f_g]` → linear + ReLU (× 3) → linear → `E`.

use crate::error::{CoreError, Result};
use crate::pose::{contract, normalize, qdot, rotate, rotate_jacobian, State, Vec3};
use nalgebra::DMatrix;
use rayon::prelude::*;
use safetensors::{Dtype, SafeTensors};
use std::path::Path;

/// `eps` of torch's `BatchNorm1d` and `LayerNorm` defaults.
const NORM_EPS: f64 = 1e-5;

/// An affine layer `y = W x + b` (`W` is `out × inp`), stored both ways for the two loops.
#[derive(Clone, Debug)]
pub struct Dense {
    inp: usize,
    out: usize,
    /// Row-major `out × inp` (the backward pass walks rows of `W`).
    w: Vec<f64>,
    /// Row-major `inp × out` (the forward pass walks rows of `Wᵀ`, a loop that vectorises).
    wt: Vec<f64>,
    b: Vec<f64>,
    /// `W` (`out × inp`) and `Wᵀ` as matrices, for the batched passes (BLAS-style kernels).
    wm: DMatrix<f64>,
    wtm: DMatrix<f64>,
}

impl Dense {
    fn new(inp: usize, out: usize, w: Vec<f64>, b: Vec<f64>) -> Self {
        let mut wt = vec![0.0; inp * out];
        for o in 0..out {
            for i in 0..inp {
                wt[i * out + o] = w[o * inp + i];
            }
        }
        let wm = DMatrix::from_row_slice(out, inp, &w);
        let wtm = wm.transpose();
        Dense {
            inp,
            out,
            w,
            wt,
            b,
            wm,
            wtm,
        }
    }

    /// Rows `x` (`r × inp`) through the layer: `x Wᵀ + b`, `r × out`.
    fn forward_rows(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let mut y = x * &self.wtm;
        for (j, mut col) in y.column_iter_mut().enumerate() {
            col.add_scalar_mut(self.b[j]);
        }
        y
    }

    /// Row gradients back through the layer: `dy W`, `r × inp`.
    fn backward_rows(&self, dy: &DMatrix<f64>) -> DMatrix<f64> {
        dy * &self.wm
    }

    /// `y = W x + b`.
    fn forward(&self, x: &[f64], y: &mut [f64]) {
        y.copy_from_slice(&self.b);
        for (i, &xi) in x.iter().enumerate() {
            if xi == 0.0 {
                continue; // ReLU outputs are often zero
            }
            let row = &self.wt[i * self.out..(i + 1) * self.out];
            for (yo, w) in y.iter_mut().zip(row) {
                *yo += xi * w;
            }
        }
    }

    /// `dx = Wᵀ dy`.
    #[cfg_attr(not(test), allow(dead_code))]
    fn backward(&self, dy: &[f64], dx: &mut [f64]) {
        dx.fill(0.0);
        for (o, &d) in dy.iter().enumerate() {
            if d == 0.0 {
                continue;
            }
            let row = &self.w[o * self.inp..(o + 1) * self.inp];
            for (g, w) in dx.iter_mut().zip(row) {
                *g += d * w;
            }
        }
    }
}

/// A PointNet encoder: pointwise affine layers with ReLU, max over points, then an affine
/// head, layer norm and ReLU.
#[derive(Clone, Debug)]
pub struct PointEncoder {
    layers: Vec<Dense>,
    head: Dense,
    ln_w: Vec<f64>,
    ln_b: Vec<f64>,
}

/// What the backward pass of [`PointEncoder`] needs from its forward pass.
struct EncoderTape {
    /// Post-ReLU activations per layer, `points × width` row-major.
    acts: Vec<Vec<f64>>,
    /// Point index of each pooled channel's maximum.
    argmax: Vec<usize>,
    /// Layer-normalised head output `u` and the inverse standard deviation.
    u: Vec<f64>,
    inv_std: f64,
    /// The output before its ReLU.
    pre: Vec<f64>,
}

impl PointEncoder {
    /// Width of the output feature.
    pub fn feature(&self) -> usize {
        self.head.out
    }

    fn forward(&self, points: &[Vec3]) -> (Vec<f64>, EncoderTape) {
        let n = points.len();
        let mut acts: Vec<Vec<f64>> = Vec::with_capacity(self.layers.len());
        let mut input: Vec<f64> = points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
        let mut width = 3;
        for layer in &self.layers {
            let mut out = vec![0.0; n * layer.out];
            for k in 0..n {
                let y = &mut out[k * layer.out..(k + 1) * layer.out];
                layer.forward(&input[k * width..(k + 1) * width], y);
                for v in y.iter_mut() {
                    *v = v.max(0.0);
                }
            }
            width = layer.out;
            acts.push(out.clone());
            input = out;
        }
        let mut pooled = vec![f64::NEG_INFINITY; width];
        let mut argmax = vec![0usize; width];
        for k in 0..n {
            for (j, &v) in input[k * width..(k + 1) * width].iter().enumerate() {
                if v > pooled[j] {
                    pooled[j] = v;
                    argmax[j] = k;
                }
            }
        }
        let mut z = vec![0.0; self.head.out];
        self.head.forward(&pooled, &mut z);
        let m = z.len() as f64;
        let mean = z.iter().sum::<f64>() / m;
        let var = z.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / m;
        let inv_std = 1.0 / (var + NORM_EPS).sqrt();
        let u: Vec<f64> = z.iter().map(|v| (v - mean) * inv_std).collect();
        let pre: Vec<f64> = u
            .iter()
            .zip(self.ln_w.iter().zip(&self.ln_b))
            .map(|(u, (w, b))| u * w + b)
            .collect();
        let feat = pre.iter().map(|v| v.max(0.0)).collect();
        let tape = EncoderTape {
            acts,
            argmax,
            u,
            inv_std,
            pre,
        };
        (feat, tape)
    }

    /// Gradients of the input points `(n,)` from the gradient of the output feature.
    #[cfg_attr(not(test), allow(dead_code))]
    fn backward(&self, tape: &EncoderTape, dfeat: &[f64], n: usize) -> Vec<Vec3> {
        // ReLU, then layer norm: dz = (du − mean(du) − u·mean(du·u)) / σ.
        let du: Vec<f64> = dfeat
            .iter()
            .zip(tape.pre.iter().zip(&self.ln_w))
            .map(|(d, (p, w))| if *p > 0.0 { d * w } else { 0.0 })
            .collect();
        let m = du.len() as f64;
        let mean_du = du.iter().sum::<f64>() / m;
        let mean_duu = du.iter().zip(&tape.u).map(|(d, u)| d * u).sum::<f64>() / m;
        let dz: Vec<f64> = du
            .iter()
            .zip(&tape.u)
            .map(|(d, u)| (d - mean_du - u * mean_duu) * tape.inv_std)
            .collect();
        let last = self.layers.last().map_or(3, |l| l.out);
        let mut dpooled = vec![0.0; last];
        self.head.backward(&dz, &mut dpooled);
        // Max pool: each channel's gradient goes to its maximising point.
        let mut grad = vec![0.0; n * last];
        for (j, &k) in tape.argmax.iter().enumerate() {
            grad[k * last + j] += dpooled[j];
        }
        let mut out = vec![Vec3::zeros(); n];
        for k in 0..n {
            let mut g = grad[k * last..(k + 1) * last].to_vec();
            if g.iter().all(|v| *v == 0.0) {
                continue;
            }
            for (l, layer) in self.layers.iter().enumerate().rev() {
                let act = &tape.acts[l][k * layer.out..(k + 1) * layer.out];
                for (gv, a) in g.iter_mut().zip(act) {
                    if *a <= 0.0 {
                        *gv = 0.0;
                    }
                }
                let mut below = vec![0.0; layer.inp];
                layer.backward(&g, &mut below);
                g = below;
            }
            out[k] = Vec3::new(g[0], g[1], g[2]);
        }
        out
    }
}

/// `dE/d(t, q)` from `dE/dt` and `dE/dq̂` at the normalised `q̂ = q/‖q‖`: the quaternion part
/// goes through the normalisation, `(I − q̂q̂ᵀ)/‖q‖`.
fn pose_gradient(dt: Vec3, dq: [f64; 4], qh: &[f64; 4], norm: f64) -> State {
    let along = qdot(qh, &dq);
    let scale = if norm > 1e-12 { 1.0 / norm } else { 0.0 };
    let mut out = [dt.x, dt.y, dt.z, 0.0, 0.0, 0.0, 0.0];
    for i in 0..4 {
        out[3 + i] = (dq[i] - along * qh[i]) * scale;
    }
    out
}

/// Poses per batch of [`Ebm::energy`]: large enough for the matrix kernels, small enough to
/// spread over threads.
const BATCH: usize = 16;

/// The energy model with the gripper's point sets.
#[derive(Clone, Debug)]
pub struct Ebm {
    object: PointEncoder,
    gripper: PointEncoder,
    mlp: Vec<Dense>,
    out: Dense,
    /// Hand-frame points of each preshape.
    gripper_points: Vec<Vec<Vec3>>,
    widths: Vec<f64>,
}

/// The object's side of one plan: its feature and the centroid every point is taken from.
#[derive(Clone, Debug)]
pub struct ObjectFeatures {
    pub feature: Vec<f64>,
    pub centroid: Vec3,
}

/// One tensor of a safetensors file as `f64` values and its shape.
struct Tensors<'a> {
    st: SafeTensors<'a>,
    path: String,
}

impl Tensors<'_> {
    fn err(&self, message: String) -> CoreError {
        CoreError::Format {
            path: self.path.clone(),
            message,
        }
    }

    fn has(&self, name: &str) -> bool {
        self.st.tensor(name).is_ok()
    }

    /// The tensor `name` as f64 values; its shape must be `shape` (None: any).
    fn get(&self, name: &str, shape: Option<&[usize]>) -> Result<(Vec<f64>, Vec<usize>)> {
        let t = self
            .st
            .tensor(name)
            .map_err(|_| self.err(format!("tensor {name} is missing")))?;
        let dims = t.shape().to_vec();
        if let Some(want) = shape {
            if dims != want {
                return Err(self.err(format!(
                    "tensor {name} has shape {dims:?}, expected {want:?}"
                )));
            }
        }
        let bytes = t.data();
        let values: Vec<f64> = match t.dtype() {
            Dtype::F32 => bytes
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64)
                .collect(),
            Dtype::F64 => bytes
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                .collect(),
            other => {
                return Err(self.err(format!(
                    "tensor {name} has dtype {other:?}, expected F32 or F64"
                )))
            }
        };
        if values.len() != dims.iter().product::<usize>() {
            return Err(self.err(format!("tensor {name}: data does not match its shape")));
        }
        if values.iter().any(|v| !v.is_finite()) {
            return Err(self.err(format!("tensor {name} holds non-finite values")));
        }
        Ok((values, dims))
    }

    /// An affine layer `prefix.weight` (`out × inp`, with an optional trailing kernel dim of
    /// 1) and `prefix.bias`, with the batch norm `bn` (evaluation mode) folded in.
    fn dense(&self, prefix: &str, inp: Option<usize>, bn: Option<&str>) -> Result<Dense> {
        let (w, dims) = self.get(&format!("{prefix}.weight"), None)?;
        let ok = matches!(dims.len(), 2) || (dims.len() == 3 && dims[2] == 1);
        if !ok {
            return Err(self.err(format!(
                "tensor {prefix}.weight has shape {dims:?}, expected [out, in] or [out, in, 1]"
            )));
        }
        let (out, k) = (dims[0], dims[1]);
        if let Some(want) = inp {
            if k != want {
                return Err(self.err(format!(
                    "tensor {prefix}.weight has {k} inputs, expected {want} (the layer before)"
                )));
            }
        }
        let (mut b, _) = self.get(&format!("{prefix}.bias"), Some(&[out]))?;
        let mut w = w;
        if let Some(bn) = bn {
            let (gamma, _) = self.get(&format!("{bn}.weight"), Some(&[out]))?;
            let (beta, _) = self.get(&format!("{bn}.bias"), Some(&[out]))?;
            let (mean, _) = self.get(&format!("{bn}.running_mean"), Some(&[out]))?;
            let (var, _) = self.get(&format!("{bn}.running_var"), Some(&[out]))?;
            for o in 0..out {
                if var[o] < 0.0 {
                    return Err(self.err(format!("tensor {bn}.running_var is negative")));
                }
                let s = gamma[o] / (var[o] + NORM_EPS).sqrt();
                for v in &mut w[o * k..(o + 1) * k] {
                    *v *= s;
                }
                b[o] = (b[o] - mean[o]) * s + beta[o];
            }
        }
        Ok(Dense::new(k, out, w, b))
    }

    /// A PointNet encoder under `prefix`: `conv.{3i}` layers with `conv.{3i+1}` batch norms,
    /// then `head.0` (linear) and `head.1` (layer norm).
    fn encoder(&self, prefix: &str) -> Result<PointEncoder> {
        let mut layers = Vec::new();
        let mut width = 3;
        while self.has(&format!("{prefix}.conv.{}.weight", 3 * layers.len())) {
            let i = 3 * layers.len();
            let layer = self.dense(
                &format!("{prefix}.conv.{i}"),
                Some(width),
                Some(&format!("{prefix}.conv.{}", i + 1)),
            )?;
            width = layer.out;
            layers.push(layer);
        }
        if layers.is_empty() {
            return Err(self.err(format!("tensor {prefix}.conv.0.weight is missing")));
        }
        let head = self.dense(&format!("{prefix}.head.0"), Some(width), None)?;
        let (ln_w, _) = self.get(&format!("{prefix}.head.1.weight"), Some(&[head.out]))?;
        let (ln_b, _) = self.get(&format!("{prefix}.head.1.bias"), Some(&[head.out]))?;
        Ok(PointEncoder {
            layers,
            head,
            ln_w,
            ln_b,
        })
    }
}

impl Ebm {
    /// Reads a model written by `steingrasp.ebm.save_model`: tensors `model.*` (the torch
    /// state dict), `gripper_points` `(P, G, 3)` and `widths` `(P,)`.
    pub fn from_file(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| CoreError::io(path, &e))?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }

    /// As [`Ebm::from_file`], from the file's bytes; `name` labels errors.
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<Self> {
        let st = SafeTensors::deserialize(bytes).map_err(|e| CoreError::Format {
            path: name.to_string(),
            message: format!("not a readable safetensors file ({e})"),
        })?;
        let t = Tensors {
            st,
            path: name.to_string(),
        };
        let object = t.encoder("model.object_encoder")?;
        let gripper = t.encoder("model.gripper_encoder")?;
        let mut mlp = Vec::new();
        let mut width = object.feature() + gripper.feature();
        // `mlp.{3i}` linear + `mlp.{3i+1}` batch norm + ReLU, then the last linear layer.
        loop {
            let i = 3 * mlp.len();
            let bn = format!("model.mlp.{}.running_mean", i + 1);
            if !t.has(&bn) {
                break;
            }
            let layer = t.dense(
                &format!("model.mlp.{i}"),
                Some(width),
                Some(&format!("model.mlp.{}", i + 1)),
            )?;
            width = layer.out;
            mlp.push(layer);
        }
        let out = t.dense(&format!("model.mlp.{}", 3 * mlp.len()), Some(width), None)?;
        if out.out != 1 {
            return Err(t.err(format!(
                "tensor model.mlp.{}.weight has {} outputs, expected 1 (the energy)",
                3 * mlp.len(),
                out.out
            )));
        }
        let (pts, dims) = t.get("gripper_points", None)?;
        if dims.len() != 3 || dims[2] != 3 || dims[0] == 0 || dims[1] == 0 {
            return Err(t.err(format!(
                "tensor gripper_points has shape {dims:?}, expected [preshapes, points, 3]"
            )));
        }
        let (widths, _) = t.get("widths", Some(&[dims[0]]))?;
        let gripper_points = (0..dims[0])
            .map(|k| {
                (0..dims[1])
                    .map(|i| {
                        let o = (k * dims[1] + i) * 3;
                        Vec3::new(pts[o], pts[o + 1], pts[o + 2])
                    })
                    .collect()
            })
            .collect();
        Ok(Ebm {
            object,
            gripper,
            mlp,
            out,
            gripper_points,
            widths,
        })
    }

    /// Openings of the model's preshapes, metres.
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// Hand-frame gripper points of preshape `k`.
    pub fn gripper_points(&self, k: usize) -> &[Vec3] {
        &self.gripper_points[k]
    }

    /// The object feature of a cloud subset `(k, 3)` (world frame) taken relative to
    /// `centroid`; computed once per plan.
    pub fn object_features(&self, subset: &[Vec3], centroid: Vec3) -> Result<ObjectFeatures> {
        if subset.is_empty() {
            return Err(CoreError::invalid("the object subset is empty"));
        }
        if subset.iter().any(|p| !p.iter().all(|v| v.is_finite()))
            || !centroid.iter().all(|v| v.is_finite())
        {
            return Err(CoreError::invalid(
                "the object subset holds non-finite points",
            ));
        }
        let centred: Vec<Vec3> = subset.iter().map(|p| p - centroid).collect();
        let (feature, _) = self.object.forward(&centred);
        Ok(ObjectFeatures { feature, centroid })
    }

    /// Energy of one pose at preshape `k`, and its gradient `dE/d(t, q)` when `grad`.
    /// The per-pose reference of [`Ebm::energy_batch`] (tests hold the two together).
    #[cfg_attr(not(test), allow(dead_code))]
    fn energy_one(&self, obj: &ObjectFeatures, s: &State, k: usize, grad: bool) -> (f64, State) {
        let q = [s[3], s[4], s[5], s[6]];
        let norm = qdot(&q, &q).sqrt();
        let qh = normalize(&q);
        let t = Vec3::new(s[0], s[1], s[2]);
        let local = &self.gripper_points[k];
        let posed: Vec<Vec3> = local
            .iter()
            .map(|p| rotate(&qh, p) + t - obj.centroid)
            .collect();
        let (fg, tape) = self.gripper.forward(&posed);
        let mut x = obj.feature.clone();
        x.extend_from_slice(&fg);
        let mut acts = Vec::with_capacity(self.mlp.len());
        for layer in &self.mlp {
            let mut y = vec![0.0; layer.out];
            layer.forward(&x, &mut y);
            for v in y.iter_mut() {
                *v = v.max(0.0);
            }
            acts.push(y.clone());
            x = y;
        }
        let mut e = [0.0];
        self.out.forward(&x, &mut e);
        if !grad {
            return (e[0], [0.0; 7]);
        }
        let mut g = self.out.w.clone(); // dE/dx of the last hidden layer
        for (layer, act) in self.mlp.iter().zip(&acts).rev() {
            for (gv, a) in g.iter_mut().zip(act) {
                if *a <= 0.0 {
                    *gv = 0.0;
                }
            }
            let mut below = vec![0.0; layer.inp];
            layer.backward(&g, &mut below);
            g = below;
        }
        let dfg = &g[obj.feature.len()..];
        let dpts = self.gripper.backward(&tape, dfg, posed.len());
        let mut dt = Vec3::zeros();
        let mut dq = [0.0; 4];
        for (d, p) in dpts.iter().zip(local) {
            dt += d;
            let c = contract(d, &rotate_jacobian(&qh, p));
            for i in 0..4 {
                dq[i] += c[i];
            }
        }
        (e[0], pose_gradient(dt, dq, &qh, norm))
    }

    /// Energies (and gradients) of a batch of poses in one pass: every layer is one matrix
    /// product over all posed gripper points of the batch. Same values as [`Ebm::energy_one`].
    fn energy_batch(
        &self,
        obj: &ObjectFeatures,
        states: &[State],
        pre: &[usize],
        grad: bool,
    ) -> Vec<(f64, State)> {
        let m = states.len();
        let g = self.gripper_points[0].len();
        let rows = m * g;
        let mut h = DMatrix::<f64>::zeros(rows, 3);
        let mut quats = Vec::with_capacity(m);
        for (p, s) in states.iter().enumerate() {
            let q = [s[3], s[4], s[5], s[6]];
            let qh = normalize(&q);
            let t = Vec3::new(s[0], s[1], s[2]) - obj.centroid;
            for (i, lp) in self.gripper_points[pre[p]].iter().enumerate() {
                let w = rotate(&qh, lp) + t;
                for k in 0..3 {
                    h[(p * g + i, k)] = w[k];
                }
            }
            quats.push((qh, qdot(&q, &q).sqrt()));
        }
        let enc = &self.gripper;
        let mut acts: Vec<DMatrix<f64>> = Vec::with_capacity(enc.layers.len());
        for layer in &enc.layers {
            let mut y = layer.forward_rows(&h);
            y.apply(|v| *v = v.max(0.0));
            acts.push(y.clone());
            h = y;
        }
        let last = h.ncols();
        let mut pooled = DMatrix::<f64>::zeros(m, last);
        let mut argmax = vec![0usize; m * last];
        for j in 0..last {
            let col = h.column(j);
            for p in 0..m {
                let (mut best, mut at) = (f64::NEG_INFINITY, 0);
                for i in 0..g {
                    if col[p * g + i] > best {
                        best = col[p * g + i];
                        at = i;
                    }
                }
                pooled[(p, j)] = best;
                argmax[p * last + j] = at;
            }
        }
        let z = enc.head.forward_rows(&pooled);
        let (f, fo) = (z.ncols(), obj.feature.len());
        let mut u = DMatrix::<f64>::zeros(m, f);
        let mut pre_ln = DMatrix::<f64>::zeros(m, f);
        let mut inv_std = vec![0.0; m];
        let mut x = DMatrix::<f64>::zeros(m, fo + f);
        for p in 0..m {
            let row = z.row(p);
            let mean = row.sum() / f as f64;
            let var = row.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / f as f64;
            inv_std[p] = 1.0 / (var + NORM_EPS).sqrt();
            for c in 0..fo {
                x[(p, c)] = obj.feature[c];
            }
            for c in 0..f {
                u[(p, c)] = (z[(p, c)] - mean) * inv_std[p];
                pre_ln[(p, c)] = u[(p, c)] * enc.ln_w[c] + enc.ln_b[c];
                x[(p, fo + c)] = pre_ln[(p, c)].max(0.0);
            }
        }
        let mut mlp_acts = Vec::with_capacity(self.mlp.len());
        for layer in &self.mlp {
            let mut y = layer.forward_rows(&x);
            y.apply(|v| *v = v.max(0.0));
            mlp_acts.push(y.clone());
            x = y;
        }
        let e = self.out.forward_rows(&x);
        if !grad {
            return e.iter().map(|v| (*v, [0.0; 7])).collect();
        }
        let mut d = DMatrix::from_fn(m, self.out.inp, |_, j| self.out.w[j]);
        for (layer, act) in self.mlp.iter().zip(&mlp_acts).rev() {
            d.zip_apply(act, |dv, a| {
                if a <= 0.0 {
                    *dv = 0.0
                }
            });
            d = layer.backward_rows(&d);
        }
        // Layer norm backward, row by row: dz = (du − mean(du) − u·mean(du·u)) / σ.
        let mut dz = DMatrix::<f64>::zeros(m, f);
        for p in 0..m {
            let du: Vec<f64> = (0..f)
                .map(|c| {
                    if pre_ln[(p, c)] > 0.0 {
                        d[(p, fo + c)] * enc.ln_w[c]
                    } else {
                        0.0
                    }
                })
                .collect();
            let mean_du = du.iter().sum::<f64>() / f as f64;
            let mean_duu = (0..f).map(|c| du[c] * u[(p, c)]).sum::<f64>() / f as f64;
            for c in 0..f {
                dz[(p, c)] = (du[c] - mean_du - u[(p, c)] * mean_duu) * inv_std[p];
            }
        }
        let dpooled = enc.head.backward_rows(&dz);
        let mut dh = DMatrix::<f64>::zeros(rows, last);
        for p in 0..m {
            for j in 0..last {
                dh[(p * g + argmax[p * last + j], j)] += dpooled[(p, j)];
            }
        }
        for (layer, act) in enc.layers.iter().zip(&acts).rev() {
            dh.zip_apply(act, |dv, a| {
                if a <= 0.0 {
                    *dv = 0.0
                }
            });
            dh = layer.backward_rows(&dh);
        }
        (0..m)
            .map(|p| {
                let (qh, norm) = quats[p];
                let mut dt = Vec3::zeros();
                let mut dq = [0.0; 4];
                for (i, lp) in self.gripper_points[pre[p]].iter().enumerate() {
                    let r = p * g + i;
                    let dv = Vec3::new(dh[(r, 0)], dh[(r, 1)], dh[(r, 2)]);
                    dt += dv;
                    let c = contract(&dv, &rotate_jacobian(&qh, lp));
                    for k in 0..4 {
                        dq[k] += c[k];
                    }
                }
                (e[(p, 0)], pose_gradient(dt, dq, &qh, norm))
            })
            .collect()
    }

    /// Energies `(m,)` of poses `(m,)` at preshapes `(m,)` (indices), in parallel over poses,
    /// and their gradients `dE/d(t, q)` when `grad` (zeros otherwise).
    pub fn energy(
        &self,
        obj: &ObjectFeatures,
        states: &[State],
        preshapes: &[usize],
        grad: bool,
    ) -> Result<(Vec<f64>, Vec<State>)> {
        if states.len() != preshapes.len() {
            return Err(CoreError::invalid(format!(
                "{} poses but {} preshapes",
                states.len(),
                preshapes.len()
            )));
        }
        if obj.feature.len() != self.object.feature() {
            return Err(CoreError::invalid(format!(
                "object feature of length {}, the model expects {}",
                obj.feature.len(),
                self.object.feature()
            )));
        }
        if let Some(&k) = preshapes.iter().find(|&&k| k >= self.widths.len()) {
            return Err(CoreError::invalid(format!(
                "preshape {k} out of range 0..{}",
                self.widths.len()
            )));
        }
        if states.iter().any(|s| !s.iter().all(|v| v.is_finite())) {
            return Err(CoreError::invalid("poses must be finite"));
        }
        let out: Vec<(f64, State)> = states
            .par_chunks(BATCH)
            .zip(preshapes.par_chunks(BATCH))
            .flat_map_iter(|(s, k)| self.energy_batch(obj, s, k, grad))
            .collect();
        Ok(out.into_iter().unzip())
    }

    /// Index of the preshape nearest to each opening.
    pub fn preshape_of(&self, widths: &[f64]) -> Vec<usize> {
        widths
            .iter()
            .map(|w| {
                let mut best = 0;
                for (k, v) in self.widths.iter().enumerate() {
                    if (v - w).abs() < (self.widths[best] - w).abs() {
                        best = k;
                    }
                }
                best
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A small random model (two layers per encoder, one hidden MLP layer), built in memory.
    fn random_model(seed: u64) -> Ebm {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut dense = |inp: usize, out: usize| {
            let s = (1.0 / inp as f64).sqrt();
            let w = (0..inp * out).map(|_| rng.random_range(-s..s)).collect();
            let b = (0..out).map(|_| rng.random_range(-0.1..0.1)).collect();
            Dense::new(inp, out, w, b)
        };
        let mut encoder = |widths: &[usize], feature: usize| {
            let mut layers = Vec::new();
            let mut inp = 3;
            for &w in widths {
                layers.push(dense(inp, w));
                inp = w;
            }
            let head = dense(inp, feature);
            PointEncoder {
                layers,
                head,
                ln_w: vec![1.2; feature],
                ln_b: vec![0.05; feature],
            }
        };
        let object = encoder(&[16, 24], 8);
        let gripper = encoder(&[12, 20], 8);
        let mlp = vec![dense(16, 32), dense(32, 16)];
        let out = dense(16, 1);
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
        let pts = (0..2)
            .map(|_| {
                (0..10)
                    .map(|_| Vec3::from_fn(|_, _| rng.random_range(-0.05..0.05)))
                    .collect()
            })
            .collect();
        Ebm {
            object,
            gripper,
            mlp,
            out,
            gripper_points: pts,
            widths: vec![0.04, 0.08],
        }
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let ebm = random_model(3);
        let cloud: Vec<Vec3> = (0..40)
            .map(|i| Vec3::new((i as f64 * 0.7).sin(), (i as f64).cos(), i as f64 / 40.0) * 0.04)
            .collect();
        let obj = ebm
            .object_features(&cloud, Vec3::new(0.01, -0.02, 0.03))
            .unwrap();
        let mut state: State = [0.01, 0.02, 0.1, 0.9, 0.1, -0.3, 0.2];
        let (_, g) = ebm.energy(&obj, &[state], &[1], true).unwrap();
        let h = 1e-6;
        for i in 0..7 {
            let mut a = state;
            a[i] += h;
            let mut b = state;
            b[i] -= h;
            let ea = ebm.energy(&obj, &[a], &[1], false).unwrap().0[0];
            let eb = ebm.energy(&obj, &[b], &[1], false).unwrap().0[0];
            let fd = (ea - eb) / (2.0 * h);
            assert!(
                (fd - g[0][i]).abs() < 1e-5 * (1.0 + fd.abs()),
                "component {i}: {fd} vs {}",
                g[0][i]
            );
        }
        // Scaling q changes nothing, so the gradient has no component along q.
        let q = [state[3], state[4], state[5], state[6]];
        let gq = [g[0][3], g[0][4], g[0][5], g[0][6]];
        assert!(qdot(&q, &gq).abs() < 1e-9);
        let e1 = ebm.energy(&obj, &[state], &[1], false).unwrap().0[0];
        for i in 3..7 {
            state[i] *= 2.0;
        }
        let e2 = ebm.energy(&obj, &[state], &[1], false).unwrap().0[0];
        assert!((e1 - e2).abs() < 1e-12);
    }

    #[test]
    fn batched_pass_equals_the_per_pose_pass() {
        let ebm = random_model(7);
        let cloud: Vec<Vec3> = (0..25)
            .map(|i| Vec3::new(i as f64, -1.0, 0.5) * 0.002)
            .collect();
        let obj = ebm
            .object_features(&cloud, Vec3::new(0.01, 0.0, 0.0))
            .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let states: Vec<State> = (0..37)
            .map(|_| {
                std::array::from_fn(|i| {
                    if i < 3 {
                        rng.random_range(-0.05..0.05)
                    } else {
                        rng.random_range(-1.0..1.0)
                    }
                })
            })
            .collect();
        let pre: Vec<usize> = (0..37).map(|i| i % 2).collect();
        let (e, g) = ebm.energy(&obj, &states, &pre, true).unwrap();
        for i in 0..states.len() {
            let (e1, g1) = ebm.energy_one(&obj, &states[i], pre[i], true);
            assert!((e[i] - e1).abs() < 1e-10 * (1.0 + e1.abs()));
            for k in 0..7 {
                assert!((g[i][k] - g1[k]).abs() < 1e-10 * (1.0 + g1[k].abs()));
            }
        }
    }

    #[test]
    fn energy_is_invariant_to_a_common_shift() {
        // Object and gripper both seen from the centroid: moving everything moves nothing.
        let ebm = random_model(5);
        let cloud: Vec<Vec3> = (0..30)
            .map(|i| Vec3::new(i as f64, 1.0, 2.0) * 0.003)
            .collect();
        let c = Vec3::new(0.02, 0.0, 0.01);
        let shift = Vec3::new(0.3, -0.2, 0.1);
        let a = ebm.object_features(&cloud, c).unwrap();
        let moved: Vec<Vec3> = cloud.iter().map(|p| p + shift).collect();
        let b = ebm.object_features(&moved, c + shift).unwrap();
        let s: State = [0.0, 0.01, 0.05, 1.0, 0.0, 0.0, 0.0];
        let t: State = [shift.x, 0.01 + shift.y, 0.05 + shift.z, 1.0, 0.0, 0.0, 0.0];
        let ea = ebm.energy(&a, &[s], &[0], false).unwrap().0[0];
        let eb = ebm.energy(&b, &[t], &[0], false).unwrap().0[0];
        assert!((ea - eb).abs() < 1e-9);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let ebm = random_model(1);
        let obj = ebm
            .object_features(&[Vec3::zeros()], Vec3::zeros())
            .unwrap();
        let s: State = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        assert!(ebm.energy(&obj, &[s], &[2], false).is_err());
        assert!(ebm.energy(&obj, &[s], &[], false).is_err());
        let mut nan = s;
        nan[0] = f64::NAN;
        assert!(ebm.energy(&obj, &[nan], &[0], false).is_err());
        assert!(ebm.object_features(&[], Vec3::zeros()).is_err());
        assert!(Ebm::from_bytes(b"not a file", "x").is_err());
    }

    #[test]
    fn preshape_of_picks_the_nearest_width() {
        let ebm = random_model(2);
        assert_eq!(ebm.preshape_of(&[0.0, 0.05, 0.07, 1.0]), vec![0, 0, 1, 1]);
    }
}
