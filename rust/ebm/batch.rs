//! The batched pass: the energies and gradients of a batch of `m` poses, each layer one matrix
//! product over the rows of the batch.
//!
//! Row layouts: the gripper encoder's rows are the posed gripper points, `m·G` rows (pose `p`'s
//! point `i` is row `p·G + i`, `G` points per preshape); from the max pool on there is one row
//! per pose, `m` rows.

use super::layers::{Dense, PointEncoder};
use super::{pose_gradient, Ebm, ObjectFeatures, NORM_EPS};
use crate::pose::{contract, normalize, qdot, rotate, rotate_jacobian, State, Vec3};
use nalgebra::DMatrix;

/// A pose's normalised quaternion `q̂` and the norm `‖q‖` of its `q`.
type Quat = ([f64; 4], f64);

/// The gripper encoder's layer norm over a batch, `m × F` each (`F` the gripper feature), with
/// what its backward pass needs.
struct LayerNormRows {
    /// Normalised head output `(z − mean) / σ`.
    u: DMatrix<f64>,
    /// The output before its ReLU, `u · ln_w + ln_b`.
    pre: DMatrix<f64>,
    /// `1/σ` of each row, `(m,)`.
    inv_std: Vec<f64>,
}

impl Ebm {
    /// Energies (and gradients) of a batch of poses in one pass: every layer is one matrix
    /// product over all posed gripper points of the batch. Same values as [`Ebm::energy_one`].
    pub(super) fn energy_batch(
        &self,
        obj: &ObjectFeatures,
        states: &[State],
        pre: &[usize],
        grad: bool,
    ) -> Vec<(f64, State)> {
        let m = states.len();
        let g = self.gripper_points[0].len();
        let enc = &self.gripper;
        let (h, quats) = self.posed_rows(obj, states, pre);
        let acts = relu_layers(&enc.layers, h);
        let (pooled, argmax) = max_pool_rows(last_of(&acts), m, g);
        let ln = enc.layer_norm_rows(&enc.head.forward_rows(&pooled));
        let x = joint_rows(&obj.feature, &ln.pre);
        let mlp_acts = relu_layers(&self.mlp, x);
        let e = self.out.forward_rows(last_of(&mlp_acts));
        if !grad {
            return e.iter().map(|v| (*v, [0.0; 7])).collect();
        }
        let d = DMatrix::from_fn(m, self.out.inp, |_, j| self.out.w[j]);
        let d = relu_layers_backward(&self.mlp, &mlp_acts, d);
        let dz = enc.layer_norm_rows_backward(&ln, &d, obj.feature.len());
        let dpooled = enc.head.backward_rows(&dz);
        let dh = encoder_backward_rows(&enc.layers, &acts, &dpooled, &argmax, g);
        self.pose_gradients(&e, &dh, &quats, pre)
    }

    /// The gripper points of each pose at its preshape, posed in the world and taken relative
    /// to the object's centroid: `m·G × 3`, with the poses' normalised quaternions.
    fn posed_rows(
        &self,
        obj: &ObjectFeatures,
        states: &[State],
        pre: &[usize],
    ) -> (DMatrix<f64>, Vec<Quat>) {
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
        (h, quats)
    }

    /// Each pose's energy `e` (`m × 1`) with `dE/d(t, q)`, from the gradients `dh` (`m·G × 3`)
    /// of the centred posed gripper points: `dE/dt` sums them, `dE/dq` goes through the
    /// rotation of each hand-frame point.
    fn pose_gradients(
        &self,
        e: &DMatrix<f64>,
        dh: &DMatrix<f64>,
        quats: &[Quat],
        pre: &[usize],
    ) -> Vec<(f64, State)> {
        let g = self.gripper_points[0].len();
        (0..quats.len())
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
}

impl PointEncoder {
    /// Layer norm of each row of the head output `z` (`m × F`), with the scale and shift.
    fn layer_norm_rows(&self, z: &DMatrix<f64>) -> LayerNormRows {
        let (m, f) = (z.nrows(), z.ncols());
        let mut u = DMatrix::<f64>::zeros(m, f);
        let mut pre = DMatrix::<f64>::zeros(m, f);
        let mut inv_std = vec![0.0; m];
        for p in 0..m {
            let row = z.row(p);
            let mean = row.sum() / f as f64;
            let var = row.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / f as f64;
            inv_std[p] = 1.0 / (var + NORM_EPS).sqrt();
            for c in 0..f {
                u[(p, c)] = (z[(p, c)] - mean) * inv_std[p];
                pre[(p, c)] = u[(p, c)] * self.ln_w[c] + self.ln_b[c];
            }
        }
        LayerNormRows { u, pre, inv_std }
    }

    /// Gradients of the head output (`m × F`) from those of the joint input `d`
    /// (`m × (fo + F)`, the gripper feature in the columns from `fo`), back through the ReLU
    /// and the layer norm, row by row: `dz = (du − mean(du) − u·mean(du·u)) / σ`.
    fn layer_norm_rows_backward(
        &self,
        ln: &LayerNormRows,
        d: &DMatrix<f64>,
        fo: usize,
    ) -> DMatrix<f64> {
        let (m, f) = (ln.u.nrows(), ln.u.ncols());
        let mut dz = DMatrix::<f64>::zeros(m, f);
        for p in 0..m {
            let du: Vec<f64> = (0..f)
                .map(|c| {
                    if ln.pre[(p, c)] > 0.0 {
                        d[(p, fo + c)] * self.ln_w[c]
                    } else {
                        0.0
                    }
                })
                .collect();
            let mean_du = du.iter().sum::<f64>() / f as f64;
            let mean_duu = (0..f).map(|c| du[c] * ln.u[(p, c)]).sum::<f64>() / f as f64;
            for c in 0..f {
                dz[(p, c)] = (du[c] - mean_du - ln.u[(p, c)] * mean_duu) * ln.inv_std[p];
            }
        }
        dz
    }
}

/// Rows `x` through `layers`, each followed by a ReLU: each layer's post-ReLU activations (the
/// last is the output; all of them for [`relu_layers_backward`]). `x` is returned alone when
/// `layers` is empty.
fn relu_layers(layers: &[Dense], x: DMatrix<f64>) -> Vec<DMatrix<f64>> {
    let mut acts: Vec<DMatrix<f64>> = Vec::with_capacity(layers.len().max(1));
    for layer in layers {
        let y = layer.forward_rows_relu(acts.last().unwrap_or(&x));
        acts.push(y);
    }
    if acts.is_empty() {
        acts.push(x);
    }
    acts
}

/// The output of [`relu_layers`].
fn last_of(acts: &[DMatrix<f64>]) -> &DMatrix<f64> {
    acts.last()
        .expect("relu_layers returns at least one matrix")
}

/// Row gradients `d` of the output of [`relu_layers`] back to its input, given its
/// activations `acts`.
fn relu_layers_backward(
    layers: &[Dense],
    acts: &[DMatrix<f64>],
    mut d: DMatrix<f64>,
) -> DMatrix<f64> {
    for (layer, act) in layers.iter().zip(acts).rev() {
        d.zip_apply(act, relu_mask);
        d = layer.backward_rows(&d);
    }
    d
}

/// The ReLU's backward pass on one gradient `dv` with the activation `a` after the ReLU: a
/// select, not a branch (the sign pattern is close to random, so a branch mispredicts).
#[inline]
fn relu_mask(dv: &mut f64, a: f64) {
    *dv = if a > 0.0 { *dv } else { 0.0 };
}

/// Max over each pose's `g` point rows of `h` (`m·g × C`): the pooled features `m × C` and,
/// row-major `m × C`, the point (`0..g`) that gave each maximum.
fn max_pool_rows(h: &DMatrix<f64>, m: usize, g: usize) -> (DMatrix<f64>, Vec<usize>) {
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
    (pooled, argmax)
}

/// The gripper encoder's backward pass: the gradients of the pooled features `dpooled`
/// (`m × C`) back to the posed gripper points, `m·g × 3`.
///
/// The max pool sends each channel's gradient to one point, so the last layer's backward is
/// done channel by channel on those points alone (at most `C` of the `g·C` entries per pose are
/// non-zero), and the layers below see only the rows of points that received any gradient;
/// the other rows' gradients are exactly zero. Same sums as the dense pass, about a third of
/// its multiply-adds.
fn encoder_backward_rows(
    layers: &[Dense],
    acts: &[DMatrix<f64>],
    dpooled: &DMatrix<f64>,
    argmax: &[usize],
    g: usize,
) -> DMatrix<f64> {
    let (m, c) = (dpooled.nrows(), dpooled.ncols());
    let Some((last, below)) = layers.split_last() else {
        // No pointwise layer (the loader never builds one): the pooled features are coordinates.
        let mut dh = DMatrix::<f64>::zeros(m * g, c);
        for p in 0..m {
            for j in 0..c {
                dh[(p * g + argmax[p * c + j], j)] += dpooled[(p, j)];
            }
        }
        return dh;
    };
    let (rows, mut d) = last_layer_backward(last, last_of(acts), dpooled, argmax, g);
    for (layer, act) in below.iter().zip(acts).rev() {
        let active = act.select_rows(&rows);
        d.zip_apply(&active, relu_mask);
        d = layer.backward_rows(&d);
    }
    let mut dh = DMatrix::<f64>::zeros(m * g, 3);
    for (i, &r) in rows.iter().enumerate() {
        for k in 0..3 {
            dh[(r, k)] = d[(i, k)];
        }
    }
    dh
}

/// The last pointwise layer's backward pass on the points that the max pool chose: the rows
/// (indices into the `m·g` point rows) that receive a gradient, and the gradients of
/// the layer's input at those rows, `rows × last.inp`. A channel's gradient passes only where
/// its activation `act` (`m·g × C`) is positive (the ReLU).
fn last_layer_backward(
    last: &Dense,
    act: &DMatrix<f64>,
    dpooled: &DMatrix<f64>,
    argmax: &[usize],
    g: usize,
) -> (Vec<usize>, DMatrix<f64>) {
    let (m, c) = (dpooled.nrows(), dpooled.ncols());
    let mut rows = Vec::new();
    let mut grads: Vec<f64> = Vec::new(); // row-major, `rows × last.inp`
    let mut slot = vec![usize::MAX; g];
    for p in 0..m {
        slot.fill(usize::MAX);
        for j in 0..c {
            let point = argmax[p * c + j];
            let d = dpooled[(p, j)];
            if d == 0.0 || act[(p * g + point, j)] <= 0.0 {
                continue;
            }
            if slot[point] == usize::MAX {
                slot[point] = rows.len();
                rows.push(p * g + point);
                grads.resize(rows.len() * last.inp, 0.0);
            }
            let at = slot[point] * last.inp;
            let w = &last.w[j * last.inp..(j + 1) * last.inp];
            accumulate_like_gemm(&mut grads[at..at + last.inp], d, w);
        }
    }
    let n = rows.len();
    (rows, DMatrix::from_row_slice(n, last.inp, &grads))
}

/// The energy head's input `m × (fo + F)`: the object feature `(fo,)` in every row, then the
/// ReLU of the gripper feature's pre-activation `pre` (`m × F`).
fn joint_rows(object: &[f64], pre: &DMatrix<f64>) -> DMatrix<f64> {
    let (m, f, fo) = (pre.nrows(), pre.ncols(), object.len());
    let mut x = DMatrix::<f64>::zeros(m, fo + f);
    for p in 0..m {
        for c in 0..fo {
            x[(p, c)] = object[c];
        }
        for c in 0..f {
            x[(p, fo + c)] = pre[(p, c)].max(0.0);
        }
    }
    x
}

/// `acc += d · w`, rounded as the matrix kernel rounds the dense pass: with fused multiply-adds
/// where the CPU has them (matrixmultiply then picks its FMA kernel, whose sums run over the
/// inner index in order), else a multiply and an add. Added in ascending channel order, the
/// sparse backward pass then gives the dense pass's gradients bit for bit, so plans do not
/// change with it.
fn accumulate_like_gemm(acc: &mut [f64], d: f64, w: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU was just found to support FMA.
        unsafe { accumulate_fma(acc, d, w) };
        return;
    }
    for (a, wv) in acc.iter_mut().zip(w) {
        *a += d * wv;
    }
}

/// [`accumulate_like_gemm`] with the FMA instruction (callers check that the CPU has it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
unsafe fn accumulate_fma(acc: &mut [f64], d: f64, w: &[f64]) {
    for (a, wv) in acc.iter_mut().zip(w) {
        *a = d.mul_add(*wv, *a);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn sparse_backward_pass_equals_the_dense_one_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut dense = |inp: usize, out: usize| {
            let w = (0..inp * out)
                .map(|_| rng.random_range(-0.6..0.6))
                .collect();
            let b = (0..out).map(|_| rng.random_range(-0.1..0.1)).collect();
            Dense::new(inp, out, w, b)
        };
        let layers = vec![dense(3, 8), dense(8, 16), dense(16, 24)];
        let (m, g) = (6, 10);
        let h = DMatrix::from_fn(m * g, 3, |_, _| rng.random_range(-1.0..1.0));
        let acts = relu_layers(&layers, h);
        let (_, argmax) = max_pool_rows(last_of(&acts), m, g);
        // Some pooled gradients exactly zero, as after a ReLU in the head.
        let dpooled = DMatrix::from_fn(m, 24, |p, j| {
            if (p + j) % 5 == 0 {
                0.0
            } else {
                rng.random_range(-1.0..1.0)
            }
        });
        // The dense pass: every point row, zeros where the max pool sends nothing.
        let mut unpooled = DMatrix::<f64>::zeros(m * g, 24);
        for p in 0..m {
            for j in 0..24 {
                unpooled[(p * g + argmax[p * 24 + j], j)] += dpooled[(p, j)];
            }
        }
        let want = relu_layers_backward(&layers, &acts, unpooled);
        let got = encoder_backward_rows(&layers, &acts, &dpooled, &argmax, g);
        assert_eq!(want.shape(), got.shape());
        for (a, b) in want.iter().zip(got.iter()) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
        }
        assert!(got.iter().filter(|v| **v != 0.0).count() > m * 3);
    }
}
