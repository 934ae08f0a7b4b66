//! Loading a model from the `.safetensors` file torch writes: the tensors of the state dict,
//! checked for shape and finiteness, with each batch norm folded into the layer before it.

use super::layers::{Dense, PointEncoder};
use super::{Ebm, NORM_EPS};
use crate::error::{CoreError, Result};
use crate::pose::Vec3;
use safetensors::{Dtype, SafeTensors};
use std::path::Path;

/// The tensors of one safetensors file, read as `f64` values; `path` labels errors.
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

    /// The energy head on the joint feature of width `width`: `mlp.{3i}` linear + `mlp.{3i+1}`
    /// batch norm (+ ReLU at run time) layers, then the last linear layer `(1,)`, the energy.
    fn energy_mlp(&self, mut width: usize) -> Result<(Vec<Dense>, Dense)> {
        let mut mlp = Vec::new();
        loop {
            let i = 3 * mlp.len();
            let bn = format!("model.mlp.{}.running_mean", i + 1);
            if !self.has(&bn) {
                break;
            }
            let layer = self.dense(
                &format!("model.mlp.{i}"),
                Some(width),
                Some(&format!("model.mlp.{}", i + 1)),
            )?;
            width = layer.out;
            mlp.push(layer);
        }
        let out = self.dense(&format!("model.mlp.{}", 3 * mlp.len()), Some(width), None)?;
        if out.out != 1 {
            return Err(self.err(format!(
                "tensor model.mlp.{}.weight has {} outputs, expected 1 (the energy)",
                3 * mlp.len(),
                out.out
            )));
        }
        Ok((mlp, out))
    }

    /// The hand-frame gripper points `(P, G, 3)` of each preshape, and the openings `(P,)`.
    fn gripper_points(&self) -> Result<(Vec<Vec<Vec3>>, Vec<f64>)> {
        let (pts, dims) = self.get("gripper_points", None)?;
        if dims.len() != 3 || dims[2] != 3 || dims[0] == 0 || dims[1] == 0 {
            return Err(self.err(format!(
                "tensor gripper_points has shape {dims:?}, expected [preshapes, points, 3]"
            )));
        }
        let (widths, _) = self.get("widths", Some(&[dims[0]]))?;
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
        Ok((gripper_points, widths))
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
        let (mlp, out) = t.energy_mlp(object.feature() + gripper.feature())?;
        let (gripper_points, widths) = t.gripper_points()?;
        Ok(Ebm {
            object,
            gripper,
            mlp,
            out,
            gripper_points,
            widths,
        })
    }
}
