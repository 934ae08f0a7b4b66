//! Collision of the gripper with the object cloud and the table plane.
//!
//! An object point `p` is brought into the hand frame, `l = R(q)ᵀ (p − t)`, and looked up in the
//! preshape's signed-distance grid. The table is the plane `z = table_z`; the gripper's lowest
//! point is one of its convex parts' vertices, so the table clearance is exact:
//! `min_v (R(q) v + t)_z − table_z`. The penalty on a signed distance `d` below a margin `m` is
//! `(m − d)²`, summed over the points and the vertices.

use crate::cloud::ObjectCloud;
use crate::gripper::Preshape;
use crate::pose::{
    contract, inverse_transform, quaternion, rotate, rotate_inv_jacobian, rotate_jacobian,
    translation, State, Vec3,
};

/// Collision penalty, its gradient and the clearances behind it.
#[derive(Clone, Copy, Debug)]
pub struct CollisionResult {
    /// Sum of squared margin violations, m².
    pub penalty: f64,
    /// `∂penalty/∂θ` with respect to `(t, q)`.
    pub grad: State,
    /// Smallest signed distance of an object point to the gripper, metres (+∞ when none near).
    pub object_clearance: f64,
    /// Smallest height of the gripper above the table, metres (+∞ without a table).
    pub table_clearance: f64,
}

/// Penalty and gradient of the object points selected by `points` against the gripper at `pose`.
///
/// # Arguments
/// * `points_world` - object points, world frame (a mini-batch or all of them).
/// * `preshape` - the gripper opening whose grid is used.
/// * `table_z` - height of the table plane, or `None` for no table.
/// * `margin` - signed distances below this, metres, are penalised.
pub fn collision_penalty<'a>(
    points_world: impl Iterator<Item = &'a Vec3>,
    preshape: &Preshape,
    table_z: Option<f64>,
    pose: &State,
    margin: f64,
) -> CollisionResult {
    let q = quaternion(pose);
    let t = translation(pose);
    let mut out = CollisionResult {
        penalty: 0.0,
        grad: [0.0; 7],
        object_clearance: f64::INFINITY,
        table_clearance: f64::INFINITY,
    };
    for p in points_world {
        let rel = p - t;
        let local = rotate_inv(&q, &rel);
        let (d, grad_local) = preshape.sdf.query(&local);
        out.object_clearance = out.object_clearance.min(d);
        if d < margin {
            let v = margin - d;
            out.penalty += v * v;
            // ∂d/∂t = −R ∇d ; ∂d/∂q = ∇d · ∂(Rᵀ rel)/∂q.
            let coef = -2.0 * v;
            let gt = -rotate(&q, &grad_local);
            let gq = contract(&grad_local, &rotate_inv_jacobian(&q, &rel));
            for k in 0..3 {
                out.grad[k] += coef * gt[k];
            }
            for k in 0..4 {
                out.grad[3 + k] += coef * gq[k];
            }
        }
    }
    if let Some(z0) = table_z {
        for v in &preshape.hull_vertices {
            let h = rotate(&q, v).z + t.z - z0;
            out.table_clearance = out.table_clearance.min(h);
            if h < margin {
                let e = margin - h;
                out.penalty += e * e;
                let coef = -2.0 * e;
                out.grad[2] += coef;
                let jac = rotate_jacobian(&q, v);
                for k in 0..4 {
                    out.grad[3 + k] += coef * jac[k].z;
                }
            }
        }
    }
    out
}

/// Clearances of the gripper at `pose` against the whole cloud and the table.
///
/// Only cloud points within the grid's bounding sphere can touch the gripper; the kd-tree finds
/// them, so this is exact for the grid and cheap for a large cloud.
pub fn clearances(
    cloud: &ObjectCloud,
    preshape: &Preshape,
    table_z: Option<f64>,
    pose: &State,
) -> (f64, f64) {
    let center_world = crate::pose::transform(pose, &preshape.sdf.center());
    let near = cloud.within(&center_world, preshape.sdf.bounding_radius());
    let pts = cloud.points();
    let r = collision_penalty(
        near.iter().map(|&i| &pts[i]),
        preshape,
        table_z,
        pose,
        f64::NEG_INFINITY,
    );
    (r.object_clearance, r.table_clearance)
}

/// The signed distance of world points to the gripper at `pose` (for checks and tests).
pub fn signed_distances_world(
    points_world: &[Vec3],
    preshape: &Preshape,
    pose: &State,
) -> Vec<f64> {
    points_world
        .iter()
        .map(|p| preshape.sdf.query(&inverse_transform(pose, p)).0)
        .collect()
}

use crate::pose::rotate_inv;
