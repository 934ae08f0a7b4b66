//! Poses θ = (t, q) and the Jacobians of rotating a point with respect to the quaternion.
//!
//! The rotation uses the homogeneous quadratic form
//! `f(q, v) = (w² − u·u) v + 2 (u·v) u + 2 w (u × v)`, with `q = (w, u)`, which equals `R(q) v`
//! for a unit `q`. Its derivative with respect to `q` is exact on the unit sphere once projected
//! onto the sphere's tangent space (see [`project_tangent`]); the planners renormalise `q` after
//! every step.

use nalgebra::{Matrix3, Vector3};
use rand::Rng;

/// A 3-vector in metres.
pub type Vec3 = Vector3<f64>;
/// A quaternion `(w, x, y, z)`.
pub type Quat = [f64; 4];
/// A particle state `(tx, ty, tz, qw, qx, qy, qz)`.
pub type State = [f64; 7];

/// The translation of a state.
#[inline]
pub fn translation(s: &State) -> Vec3 {
    Vec3::new(s[0], s[1], s[2])
}

/// The quaternion of a state.
#[inline]
pub fn quaternion(s: &State) -> Quat {
    [s[3], s[4], s[5], s[6]]
}

/// Builds a state from a translation and a quaternion.
#[inline]
pub fn state(t: &Vec3, q: &Quat) -> State {
    [t.x, t.y, t.z, q[0], q[1], q[2], q[3]]
}

/// The conjugate (inverse rotation) of a quaternion.
#[inline]
pub fn conjugate(q: &Quat) -> Quat {
    [q[0], -q[1], -q[2], -q[3]]
}

/// Normalises a quaternion; the identity when its norm vanishes.
#[inline]
pub fn normalize(q: &Quat) -> Quat {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n < 1e-12 || !n.is_finite() {
        [1.0, 0.0, 0.0, 0.0]
    } else {
        [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
    }
}

/// Dot product of two quaternions.
#[inline]
pub fn qdot(a: &Quat, b: &Quat) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// Rotates `v` by `q` (exact for unit `q`).
#[inline]
pub fn rotate(q: &Quat, v: &Vec3) -> Vec3 {
    let w = q[0];
    let u = Vec3::new(q[1], q[2], q[3]);
    v * (w * w - u.dot(&u)) + u * (2.0 * u.dot(v)) + u.cross(v) * (2.0 * w)
}

/// Rotates `v` by the inverse of `q`.
#[inline]
pub fn rotate_inv(q: &Quat, v: &Vec3) -> Vec3 {
    rotate(&conjugate(q), v)
}

/// Jacobian of [`rotate`] with respect to `(w, x, y, z)`: the four columns `∂(R v)/∂q_k`.
#[inline]
pub fn rotate_jacobian(q: &Quat, v: &Vec3) -> [Vec3; 4] {
    let w = q[0];
    let u = Vec3::new(q[1], q[2], q[3]);
    let uv = u.dot(v);
    let mut cols = [
        v * (2.0 * w) + u.cross(v) * 2.0,
        Vec3::zeros(),
        Vec3::zeros(),
        Vec3::zeros(),
    ];
    for k in 0..3 {
        let e = Vec3::ith(k, 1.0);
        cols[k + 1] =
            v * (-2.0 * u[k]) + u * (2.0 * v[k]) + e * (2.0 * uv) + e.cross(v) * (2.0 * w);
    }
    cols
}

/// Jacobian of [`rotate_inv`] with respect to `(w, x, y, z)` of `q`.
#[inline]
pub fn rotate_inv_jacobian(q: &Quat, v: &Vec3) -> [Vec3; 4] {
    let mut cols = rotate_jacobian(&conjugate(q), v);
    for c in cols.iter_mut().skip(1) {
        *c = -*c;
    }
    cols
}

/// Contracts a Jacobian with a row vector: `(a·∂f/∂q_k)_k`.
#[inline]
pub fn contract(a: &Vec3, jac: &[Vec3; 4]) -> Quat {
    [
        a.dot(&jac[0]),
        a.dot(&jac[1]),
        a.dot(&jac[2]),
        a.dot(&jac[3]),
    ]
}

/// Removes the component of a quaternion gradient along `q` (the unit sphere's normal).
#[inline]
pub fn project_tangent(q: &Quat, g: &Quat) -> Quat {
    let d = qdot(q, g);
    [
        g[0] - d * q[0],
        g[1] - d * q[1],
        g[2] - d * q[2],
        g[3] - d * q[3],
    ]
}

/// The rotation matrix of a unit quaternion.
pub fn matrix(q: &Quat) -> Matrix3<f64> {
    let c0 = rotate(q, &Vec3::x());
    let c1 = rotate(q, &Vec3::y());
    let c2 = rotate(q, &Vec3::z());
    Matrix3::from_columns(&[c0, c1, c2])
}

/// A quaternion from a rotation matrix (Shepperd's method), with `w ≥ 0`.
pub fn from_matrix(m: &Matrix3<f64>) -> Quat {
    let tr = m.trace();
    let q = if tr > 0.0 {
        let s = (tr + 1.0).sqrt() * 2.0;
        [
            0.25 * s,
            (m[(2, 1)] - m[(1, 2)]) / s,
            (m[(0, 2)] - m[(2, 0)]) / s,
            (m[(1, 0)] - m[(0, 1)]) / s,
        ]
    } else if m[(0, 0)] > m[(1, 1)] && m[(0, 0)] > m[(2, 2)] {
        let s = (1.0 + m[(0, 0)] - m[(1, 1)] - m[(2, 2)]).sqrt() * 2.0;
        [
            (m[(2, 1)] - m[(1, 2)]) / s,
            0.25 * s,
            (m[(0, 1)] + m[(1, 0)]) / s,
            (m[(0, 2)] + m[(2, 0)]) / s,
        ]
    } else if m[(1, 1)] > m[(2, 2)] {
        let s = (1.0 + m[(1, 1)] - m[(0, 0)] - m[(2, 2)]).sqrt() * 2.0;
        [
            (m[(0, 2)] - m[(2, 0)]) / s,
            (m[(0, 1)] + m[(1, 0)]) / s,
            0.25 * s,
            (m[(1, 2)] + m[(2, 1)]) / s,
        ]
    } else {
        let s = (1.0 + m[(2, 2)] - m[(0, 0)] - m[(1, 1)]).sqrt() * 2.0;
        [
            (m[(1, 0)] - m[(0, 1)]) / s,
            (m[(0, 2)] + m[(2, 0)]) / s,
            (m[(1, 2)] + m[(2, 1)]) / s,
            0.25 * s,
        ]
    };
    let q = normalize(&q);
    if q[0] < 0.0 {
        [-q[0], -q[1], -q[2], -q[3]]
    } else {
        q
    }
}

/// The Hamilton product `a ⊗ b` (rotate by `b`, then by `a`).
pub fn multiply(a: &Quat, b: &Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// A quaternion drawn uniformly over rotations (Shoemake 1992).
pub fn random_quaternion<R: Rng + ?Sized>(rng: &mut R) -> Quat {
    let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
    let tau = std::f64::consts::TAU;
    let a = (1.0 - u1).sqrt();
    let b = u1.sqrt();
    [
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
        b * (tau * u3).cos(),
    ]
}

/// Gradient with respect to a pose `θ = (t, q)` of a cost summed over hand-frame points.
///
/// For a point `x = R(q) s + t` whose cost has the world-frame gradient `r = ∂c/∂x`, the chain
/// rule gives `∂c/∂t = r` and `∂c/∂q_k = r · ∂(R s)/∂q_k`; for a hand-frame lookup
/// `l = R(q)ᵀ (x − t)` with gradient `g = ∂c/∂l`, `∂c/∂t = −R g` and
/// `∂c/∂q_k = g · ∂(Rᵀ (x − t))/∂q_k`.
/// Every pose cost of the crate (matching, centroid pull, occlusion, collision) sums these.
pub struct PoseGradient {
    q: Quat,
    grad: State,
}

impl PoseGradient {
    /// A zero gradient at the pose `pose`.
    pub fn new(pose: &State) -> Self {
        Self {
            q: quaternion(pose),
            grad: [0.0; 7],
        }
    }

    /// Adds the term of a point `s_local` (hand frame) whose cost has world gradient `r`.
    #[inline]
    pub fn add_point(&mut self, r: &Vec3, s_local: &Vec3) {
        let gq = contract(r, &rotate_jacobian(&self.q, s_local));
        for k in 0..3 {
            self.grad[k] += r[k];
        }
        for k in 0..4 {
            self.grad[3 + k] += gq[k];
        }
    }

    /// Adds `coef` times the term of a hand-frame lookup at `R(q)ᵀ rel`, `rel = x − t` (world
    /// frame), whose value has the hand-frame gradient `g_local`.
    #[inline]
    pub fn add_lookup(&mut self, coef: f64, g_local: &Vec3, rel: &Vec3) {
        let gt = -rotate(&self.q, g_local);
        let gq = contract(g_local, &rotate_inv_jacobian(&self.q, rel));
        for k in 0..3 {
            self.grad[k] += coef * gt[k];
        }
        for k in 0..4 {
            self.grad[3 + k] += coef * gq[k];
        }
    }

    /// The summed gradient `(∂/∂t, ∂/∂q)`.
    pub fn state(&self) -> State {
        self.grad
    }
}

/// Applies a pose to a point given in the hand frame: `R(q) p + t`.
#[inline]
pub fn transform(s: &State, p_local: &Vec3) -> Vec3 {
    rotate(&quaternion(s), p_local) + translation(s)
}

/// Brings a world point into the hand frame: `R(q)ᵀ (p − t)`.
#[inline]
pub fn inverse_transform(s: &State, p_world: &Vec3) -> Vec3 {
    rotate_inv(&quaternion(s), &(p_world - translation(s)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn finite_difference_check(f: impl Fn(&Quat) -> Vec3, jac: [Vec3; 4], q: &Quat) {
        let h = 1e-6;
        for k in 0..4 {
            let mut qp = *q;
            let mut qm = *q;
            qp[k] += h;
            qm[k] -= h;
            let fd = (f(&qp) - f(&qm)) / (2.0 * h);
            assert!(
                (fd - jac[k]).norm() < 1e-7,
                "column {k}: fd {fd:?} vs {:?}",
                jac[k]
            );
        }
    }

    #[test]
    fn rotation_matches_nalgebra() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let q = random_quaternion(&mut rng);
            let uq = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q[0], q[1], q[2], q[3],
            ));
            let v = Vec3::new(0.3, -1.2, 0.7);
            assert!((rotate(&q, &v) - uq * v).norm() < 1e-12);
            assert!((rotate_inv(&q, &rotate(&q, &v)) - v).norm() < 1e-12);
            assert!(
                (from_matrix(&matrix(&q))
                    .iter()
                    .zip(q.iter())
                    .map(|(a, b)| a * b)
                    .sum::<f64>()
                    .abs()
                    - 1.0)
                    .abs()
                    < 1e-9
            );
        }
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..10 {
            let q = random_quaternion(&mut rng);
            let v = Vec3::new(
                rng.random::<f64>() - 0.5,
                rng.random::<f64>() - 0.5,
                rng.random::<f64>(),
            );
            finite_difference_check(|q| rotate(q, &v), rotate_jacobian(&q, &v), &q);
            finite_difference_check(|q| rotate_inv(q, &v), rotate_inv_jacobian(&q, &v), &q);
        }
    }

    #[test]
    fn pose_gradient_matches_finite_differences() {
        // Linear costs c(θ) = r · (R s + t) and c(θ) = coef · g · Rᵀ (x − t): their gradients
        // are exactly what `add_point` and `add_lookup` sum.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        let pose = state(&Vec3::new(0.1, -0.2, 0.3), &random_quaternion(&mut rng));
        let (r, s) = (Vec3::new(0.4, -0.7, 0.2), Vec3::new(0.05, 0.02, -0.09));
        let (coef, g, x) = (-1.5, Vec3::new(-0.3, 0.8, 0.5), Vec3::new(0.2, 0.1, 0.4));
        let cost = |th: &State| {
            r.dot(&transform(th, &s))
                + coef * g.dot(&rotate_inv(&quaternion(th), &(x - translation(th))))
        };
        let mut grad = PoseGradient::new(&pose);
        grad.add_point(&r, &s);
        grad.add_lookup(coef, &g, &(x - translation(&pose)));
        let analytic = grad.state();
        let h = 1e-6;
        for k in 0..7 {
            let (mut plus, mut minus) = (pose, pose);
            plus[k] += h;
            minus[k] -= h;
            let fd = (cost(&plus) - cost(&minus)) / (2.0 * h);
            assert!(
                (fd - analytic[k]).abs() < 1e-7,
                "{k}: fd {fd} vs {}",
                analytic[k]
            );
        }
    }

    #[test]
    fn multiply_composes_rotations() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let a = random_quaternion(&mut rng);
        let b = random_quaternion(&mut rng);
        let v = Vec3::new(0.1, 0.2, 0.3);
        assert!((rotate(&multiply(&a, &b), &v) - rotate(&a, &rotate(&b, &v))).norm() < 1e-12);
    }
}
