//! The per-pose pass: one pose's energy and gradient through the slice-based layers, the
//! reference that the batched pass ([`super::batch`]) is tested against.

use super::{pose_gradient, Ebm, ObjectFeatures};
use crate::pose::{contract, normalize, qdot, rotate, rotate_jacobian, State, Vec3};

impl Ebm {
    /// Energy of one pose at preshape `k`, and its gradient `dE/d(t, q)` when `grad`.
    /// The per-pose reference of [`Ebm::energy_batch`] (tests hold the two together).
    #[cfg_attr(not(test), allow(dead_code))]
    pub(super) fn energy_one(
        &self,
        obj: &ObjectFeatures,
        s: &State,
        k: usize,
        grad: bool,
    ) -> (f64, State) {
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
}
