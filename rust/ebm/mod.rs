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
//!
//! The files: `layers` (the affine layers and the encoders' passes), `load` (reading the
//! safetensors file), `single` (the per-pose pass, the tests' reference), `batch` (the batched
//! pass that [`Ebm::energy`] runs) and `tests`.

mod batch;
mod layers;
mod load;
mod single;
#[cfg(test)]
mod tests;

pub use layers::{Dense, PointEncoder};

use crate::error::{CoreError, Result};
use crate::pose::{qdot, State, Vec3};
use rayon::prelude::*;

/// `eps` of torch's `BatchNorm1d` and `LayerNorm` defaults.
const NORM_EPS: f64 = 1e-5;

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

impl Ebm {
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
