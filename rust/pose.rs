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
    fn multiply_composes_rotations() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let a = random_quaternion(&mut rng);
        let b = random_quaternion(&mut rng);
        let v = Vec3::new(0.1, 0.2, 0.3);
        assert!((rotate(&multiply(&a, &b), &v) - rotate(&a, &rotate(&b, &v))).norm() < 1e-12);
    }
}
