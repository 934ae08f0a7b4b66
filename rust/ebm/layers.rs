//! The model's layers: affine maps and the PointNet encoder, with their forward and backward
//! passes for one point set (slices) and for batches of rows (matrices).

use super::NORM_EPS;
use crate::pose::Vec3;
use nalgebra::DMatrix;

/// An affine layer `y = W x + b` (`W` is `out × inp`), stored both ways for the two loops.
#[derive(Clone, Debug)]
pub struct Dense {
    pub(super) inp: usize,
    pub(super) out: usize,
    /// Row-major `out × inp` (the backward pass walks rows of `W`).
    pub(super) w: Vec<f64>,
    /// Row-major `inp × out` (the forward pass walks rows of `Wᵀ`, a loop that vectorises).
    wt: Vec<f64>,
    b: Vec<f64>,
    /// `W` (`out × inp`) and `Wᵀ` as matrices, for the batched passes (BLAS-style kernels).
    wm: DMatrix<f64>,
    wtm: DMatrix<f64>,
}

impl Dense {
    /// A layer from `W` (row-major `out × inp`) and `b` (`out`).
    pub(super) fn new(inp: usize, out: usize, w: Vec<f64>, b: Vec<f64>) -> Self {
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
    pub(super) fn forward_rows(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let mut y = x * &self.wtm;
        for (j, mut col) in y.column_iter_mut().enumerate() {
            col.add_scalar_mut(self.b[j]);
        }
        y
    }

    /// [`Self::forward_rows`] followed by a ReLU, in one pass over the output.
    pub(super) fn forward_rows_relu(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let mut y = x * &self.wtm;
        for (j, mut col) in y.column_iter_mut().enumerate() {
            let b = self.b[j];
            col.apply(|v| *v = (*v + b).max(0.0));
        }
        y
    }

    /// Row gradients back through the layer: `dy W`, `r × inp`.
    pub(super) fn backward_rows(&self, dy: &DMatrix<f64>) -> DMatrix<f64> {
        dy * &self.wm
    }

    /// `y = W x + b`.
    pub(super) fn forward(&self, x: &[f64], y: &mut [f64]) {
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
    pub(super) fn backward(&self, dy: &[f64], dx: &mut [f64]) {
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
    /// The pointwise layers, `3 → …`.
    pub(super) layers: Vec<Dense>,
    /// The affine map of the pooled feature.
    pub(super) head: Dense,
    /// Layer norm's scale and shift.
    pub(super) ln_w: Vec<f64>,
    pub(super) ln_b: Vec<f64>,
}

/// What the backward pass of [`PointEncoder`] needs from its forward pass.
pub(super) struct EncoderTape {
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

    /// The feature of the points `(n,)` (frame of the caller), and the tape for
    /// [`PointEncoder::backward`].
    pub(super) fn forward(&self, points: &[Vec3]) -> (Vec<f64>, EncoderTape) {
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
    pub(super) fn backward(&self, tape: &EncoderTape, dfeat: &[f64], n: usize) -> Vec<Vec3> {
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
