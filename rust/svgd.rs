//! Stein variational gradient descent over grasp poses θ = (t, q).
//!
//! `φ(θ_i) = 1/J Σ_j [γ k(θ_j, θ_i) ∇log p(θ_j) + ∇_{θ_j} k(θ_j, θ_i)]` with the product kernel
//! `k = exp(−‖t_i − t_j‖² / (2σ²)) · exp(−(1 − (q_i·q_j)²) / h)`: an RBF on translation with a
//! fixed bandwidth σ and a dot-product kernel on quaternions, invariant to the sign of q, whose
//! bandwidth h follows the median heuristic. γ is the annealing schedule (it scales the
//! attraction only). Particles move by Adam ascent on φ; quaternions are renormalised.

use crate::pose::{normalize, project_tangent, qdot, quaternion, State};
use rayon::prelude::*;

/// The cyclical annealing schedule γ(k) of annealed SVGD (D'Angelo & Fortuin 2021).
///
/// `γ(k) = ((k mod c + 1) / c)^p` with the cycle length `c = ⌊K / C⌋`, and γ = 1 over the last
/// cycle.
pub fn annealing(k: usize, iterations: usize, cycles: usize, power: f64) -> f64 {
    let c = (iterations / cycles.max(1)).max(1);
    if k + c >= iterations {
        return 1.0;
    }
    (((k % c) + 1) as f64 / c as f64).powf(power)
}

/// The quaternion distance `1 − (q_i·q_j)²` in [0, 1]: 0 for the same rotation.
#[inline]
pub fn quaternion_distance(a: &State, b: &State) -> f64 {
    let d = qdot(&quaternion(a), &quaternion(b));
    (1.0 - d * d).max(0.0)
}

/// Median-heuristic bandwidth of the quaternion kernel: `median(d) / ln(J + 1)`.
pub fn median_bandwidth(particles: &[State]) -> f64 {
    let n = particles.len();
    let mut d: Vec<f64> = Vec::with_capacity(n * n.saturating_sub(1) / 2);
    for i in 0..n {
        for j in i + 1..n {
            d.push(quaternion_distance(&particles[i], &particles[j]));
        }
    }
    if d.is_empty() {
        return 1.0;
    }
    let mid = d.len() / 2;
    let (_, m, _) = d.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let h = *m / ((n as f64) + 1.0).ln();
    // All particles share one rotation: any positive bandwidth works; keep it O(1).
    if h > 1e-8 {
        h
    } else {
        1.0
    }
}

/// Kernel parameters.
#[derive(Clone, Copy, Debug)]
pub struct Kernel {
    /// Translation bandwidth σ, metres.
    pub sigma_t: f64,
    /// Quaternion bandwidth h (dimensionless).
    pub h_q: f64,
}

impl Kernel {
    /// `k(θ_j, θ_i)` and the repulsion it exerts on θ_i: `−∇_{θ_i} k`, its quaternion part
    /// projected onto the tangent space at `q_i`.
    ///
    /// For the translation RBF this equals SVGD's `∇_{θ_j} k(θ_j, θ_i)`. For the quaternion
    /// kernel `∇_{q_j} k = 2k (q_i·q_j) q_i / h` is parallel to `q_i` and would vanish under the
    /// projection, so the symmetric form `−∇_{q_i} k` is used, which pushes `q_i` away from `q_j`.
    #[inline]
    pub fn eval(&self, theta_j: &State, theta_i: &State) -> (f64, State) {
        let qd = qdot(&quaternion(theta_j), &quaternion(theta_i));
        let k = self.value_with(theta_j, theta_i, qd);
        (k, self.repulsion(theta_j, theta_i, k, qd))
    }

    /// `k(θ_j, θ_i)` given `q_j·q_i`.
    #[inline]
    pub fn value_with(&self, theta_j: &State, theta_i: &State, qd: f64) -> f64 {
        let mut dt2 = 0.0;
        for a in 0..3 {
            let d = theta_j[a] - theta_i[a];
            dt2 += d * d;
        }
        (-dt2 / (2.0 * self.sigma_t * self.sigma_t) - (1.0 - qd * qd) / self.h_q).exp()
    }

    /// The repulsion on θ_i (see [`Self::eval`]) given the kernel value `k` and `q_j·q_i`.
    #[inline]
    pub fn repulsion(&self, theta_j: &State, theta_i: &State, k: f64, qd: f64) -> State {
        let mut g = [0.0; 7];
        for a in 0..3 {
            g[a] = -k * (theta_j[a] - theta_i[a]) / (self.sigma_t * self.sigma_t);
        }
        for a in 0..4 {
            g[3 + a] = -k * 2.0 * qd * (theta_j[3 + a] - qd * theta_i[3 + a]) / self.h_q;
        }
        g
    }
}

/// The SVGD direction φ for every particle; particles interact only within their group.
///
/// # Arguments
/// * `particles` - the states θ, `(J, 7)`.
/// * `scores` - `∇log p(θ_j)` at each particle, `(J, 7)`.
/// * `groups` - a group id per particle (e.g. the preshape); kernels act within a group.
/// * `kernels` - the kernel of each group, indexed by group id.
/// * `gamma` - the annealing factor on the attraction.
///
/// # Returns
/// φ per particle, its quaternion part projected onto the tangent space of that particle's q.
pub fn direction(
    particles: &[State],
    scores: &[State],
    groups: &[usize],
    kernels: &[Kernel],
    gamma: f64,
) -> Vec<State> {
    // Members of each group, so a row only visits its own group.
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); kernels.len()];
    for (i, &g) in groups.iter().enumerate() {
        members[g].push(i);
    }
    // k and q_i·q_j per pair, computed once for both orders: the kernel is symmetric and the
    // repulsion needs only (k, q_i·q_j) and the two states.
    let pair_tables: Vec<Vec<(f64, f64)>> = members
        .par_iter()
        .zip(kernels.par_iter())
        .map(|(m, kernel)| {
            let n = m.len();
            let rows: Vec<Vec<(f64, f64)>> = (0..n)
                .into_par_iter()
                .map(|a| {
                    (a..n)
                        .map(|b| {
                            let (ta, tb) = (&particles[m[a]], &particles[m[b]]);
                            let qd = qdot(&quaternion(ta), &quaternion(tb));
                            (kernel.value_with(ta, tb, qd), qd)
                        })
                        .collect()
                })
                .collect();
            let mut table = vec![(0.0, 0.0); n * n];
            for (a, row) in rows.into_iter().enumerate() {
                for (off, v) in row.into_iter().enumerate() {
                    table[a * n + a + off] = v;
                    table[(a + off) * n + a] = v;
                }
            }
            table
        })
        .collect();
    // Position of each particle within its group.
    let mut slot = vec![0usize; particles.len()];
    for m in &members {
        for (k, &i) in m.iter().enumerate() {
            slot[i] = k;
        }
    }
    (0..particles.len())
        .into_par_iter()
        .map(|i| {
            let g = groups[i];
            let (m, kernel, table) = (&members[g], &kernels[g], &pair_tables[g]);
            let n = m.len();
            let mut phi = [0.0; 7];
            for (b, &j) in m.iter().enumerate() {
                let (k, qd) = table[slot[i] * n + b];
                let gk = kernel.repulsion(&particles[j], &particles[i], k, qd);
                for a in 0..7 {
                    phi[a] += gamma * k * scores[j][a] + gk[a];
                }
            }
            let inv = 1.0 / n.max(1) as f64;
            for v in phi.iter_mut() {
                *v *= inv;
            }
            let qp = project_tangent(
                &quaternion(&particles[i]),
                &[phi[3], phi[4], phi[5], phi[6]],
            );
            phi[3..7].copy_from_slice(&qp);
            phi
        })
        .collect()
}

/// Adam state of one particle.
#[derive(Clone, Copy, Debug, Default)]
pub struct Adam {
    m: State,
    v: State,
    steps: i32,
}

impl Adam {
    /// The Adam step for an ascent direction `g` (β = 0.9, 0.999; ε = 1e-8).
    #[inline]
    pub fn step(&mut self, g: &State, lr: f64) -> State {
        const B1: f64 = 0.9;
        const B2: f64 = 0.999;
        self.steps += 1;
        let c1 = 1.0 - B1.powi(self.steps);
        let c2 = 1.0 - B2.powi(self.steps);
        let mut d = [0.0; 7];
        for a in 0..7 {
            self.m[a] = B1 * self.m[a] + (1.0 - B1) * g[a];
            self.v[a] = B2 * self.v[a] + (1.0 - B2) * g[a] * g[a];
            d[a] = lr * (self.m[a] / c1) / ((self.v[a] / c2).sqrt() + 1e-8);
        }
        d
    }
}

/// Applies a step to a state and renormalises its quaternion.
#[inline]
pub fn apply(theta: &mut State, delta: &State) {
    for a in 0..7 {
        theta[a] += delta[a];
    }
    let q = normalize(&quaternion(theta));
    theta[3..7].copy_from_slice(&q);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn annealing_ends_at_one_and_cycles() {
        assert_eq!(annealing(99, 100, 10, 10.0), 1.0);
        assert_eq!(annealing(90, 100, 10, 10.0), 1.0);
        assert!(annealing(0, 100, 10, 10.0) < 1e-9);
        assert!((annealing(9, 100, 10, 10.0) - 1.0).abs() < 1e-12);
        assert!(annealing(10, 100, 10, 10.0) < 1e-9);
    }

    #[test]
    fn kernel_repulsion_is_minus_the_gradient_in_theta_i() {
        let kern = Kernel {
            sigma_t: 0.03,
            h_q: 0.4,
        };
        let qa = normalize(&[0.9, 0.1, -0.3, 0.2]);
        let qb = normalize(&[0.5, -0.4, 0.6, 0.1]);
        let a: State = [0.01, 0.02, -0.01, qa[0], qa[1], qa[2], qa[3]];
        let b: State = [0.03, -0.01, 0.02, qb[0], qb[1], qb[2], qb[3]];
        let (_, g) = kern.eval(&a, &b);
        let h = 1e-7;
        let mut fd = [0.0; 7];
        for k in 0..7 {
            let mut p = b;
            let mut m = b;
            p[k] += h;
            m[k] -= h;
            fd[k] = -(kern.eval(&a, &p).0 - kern.eval(&a, &m).0) / (2.0 * h);
        }
        let fq = project_tangent(&qb, &[fd[3], fd[4], fd[5], fd[6]]);
        fd[3..].copy_from_slice(&fq);
        for k in 0..7 {
            assert!(
                (fd[k] - g[k]).abs() < 1e-6,
                "component {k}: {} vs {}",
                fd[k],
                g[k]
            );
        }
        // Sign invariance: −q is the same rotation.
        let mut b_neg = b;
        for v in b_neg[3..].iter_mut() {
            *v = -*v;
        }
        assert!((kern.eval(&a, &b).0 - kern.eval(&a, &b_neg).0).abs() < 1e-15);
    }

    #[test]
    fn rotations_repel_too() {
        let qa = normalize(&[1.0, 0.05, 0.0, 0.0]);
        let qb = normalize(&[1.0, -0.05, 0.0, 0.0]);
        let p: Vec<State> = vec![
            [0.0, 0.0, 0.0, qa[0], qa[1], qa[2], qa[3]],
            [0.0, 0.0, 0.0, qb[0], qb[1], qb[2], qb[3]],
        ];
        let phi = direction(
            &p,
            &[[0.0; 7]; 2],
            &[0, 0],
            &[Kernel {
                sigma_t: 0.03,
                h_q: 0.1,
            }],
            1.0,
        );
        // q_a has x > 0 and must move further to +x; q_b to −x.
        assert!(phi[0][4] > 1e-3 && phi[1][4] < -1e-3, "{:?}", phi);
    }

    #[test]
    fn repulsion_pushes_particles_apart() {
        let q = [1.0, 0.0, 0.0, 0.0];
        let p: Vec<State> = vec![
            [0.0, 0.0, 0.0, q[0], q[1], q[2], q[3]],
            [0.01, 0.0, 0.0, q[0], q[1], q[2], q[3]],
        ];
        let scores = vec![[0.0; 7]; 2];
        let phi = direction(
            &p,
            &scores,
            &[0, 0],
            &[Kernel {
                sigma_t: 0.03,
                h_q: 1.0,
            }],
            1.0,
        );
        assert!(phi[0][0] < 0.0 && phi[1][0] > 0.0);
    }
}
