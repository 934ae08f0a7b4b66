//! The SGD-ICP matching cost between the gripper's inner surface S and the object cloud R.
//!
//! For a pose θ = (t, q) and source points `s_i` (hand frame), `x_i = R(q) s_i + t` is matched to
//! its nearest cloud point `y_i`. The cost is the truncated quadratic
//! `c(θ) = 1/|B| Σ_{i∈B} min(‖x_i − y_i‖², τ²) / L²`: pairs farther than the cut-off τ add a
//! constant (they pull on nothing), and `L` is a length scale that makes the cost dimensionless.
//! Its gradient treats the correspondences as fixed, as ICP does.

use crate::cloud::ObjectCloud;
use crate::pose::{transform, PoseGradient, State, Vec3};

/// Parameters of the matching cost.
#[derive(Clone, Copy, Debug)]
pub struct MatchParams {
    /// Match cut-off τ, metres: farther pairs do not pull.
    pub cutoff: f64,
    /// Length scale L, metres: the cost is in units of L².
    pub length_scale: f64,
}

impl Default for MatchParams {
    fn default() -> Self {
        Self {
            cutoff: 0.02,
            length_scale: 0.01,
        }
    }
}

/// Matching cost and gradient of one pose.
#[derive(Clone, Copy, Debug, Default)]
pub struct MatchResult {
    /// The cost `c(θ)` (dimensionless).
    pub cost: f64,
    /// `∂c/∂θ` with respect to `(t, q)`; the quaternion part is not projected.
    pub grad: State,
    /// Number of pairs within the cut-off.
    pub matched: usize,
}

/// Matching cost and gradient over the source points selected by `batch` (indices into `source`).
///
/// # Arguments
/// * `cloud` - the object cloud R, world frame.
/// * `source_local` - the inner-surface points S, hand frame.
/// * `batch` - indices of the mini-batch; all of S when it is the identity.
/// * `pose` - θ, the hand frame in the world.
///
/// Correspondences come from [`ObjectCloud::nearest_within_band`]: O(1) and approximate when the
/// cloud has a band grid, exact otherwise.
pub fn matching_cost(
    cloud: &ObjectCloud,
    source_local: &[Vec3],
    batch: impl ExactSizeIterator<Item = usize>,
    pose: &State,
    params: &MatchParams,
) -> MatchResult {
    matching_cost_with(source_local, batch, pose, params, |x| {
        cloud.nearest_within_band(x, params.cutoff)
    })
}

fn matching_cost_with(
    source_local: &[Vec3],
    batch: impl ExactSizeIterator<Item = usize>,
    pose: &State,
    params: &MatchParams,
    nearest: impl Fn(&Vec3) -> Option<(Vec3, f64)>,
) -> MatchResult {
    let n = batch.len().max(1) as f64;
    let mut grad = PoseGradient::new(pose);
    let cut2 = params.cutoff * params.cutoff;
    let inv_l2 = 1.0 / (params.length_scale * params.length_scale);
    let mut out = MatchResult::default();
    let mut sum = 0.0;
    for i in batch {
        let s = &source_local[i];
        let x = transform(pose, s);
        let hit = nearest(&x);
        if let Some((y, d2)) = hit.filter(|(_, d2)| *d2 < cut2) {
            sum += d2;
            out.matched += 1;
            // ∂‖x − y‖²/∂x = 2 (x − y); chain through x = R(q) s + t.
            grad.add_point(&((x - y) * (2.0 * inv_l2 / n)), s);
        } else {
            sum += cut2;
        }
    }
    out.cost = sum * inv_l2 / n;
    out.grad = grad.state();
    out
}

/// Matching cost over all of S (no mini-batch) with exact kd-tree correspondences: the matching
/// error used to rank grasps.
pub fn matching_error(
    cloud: &ObjectCloud,
    source_local: &[Vec3],
    pose: &State,
    params: &MatchParams,
) -> MatchResult {
    // Correspondences beyond the cut-off count as the cut-off whatever they are, so the search
    // can stop there: the cost is the exhaustive search's, bit for bit.
    matching_cost_with(source_local, 0..source_local.len(), pose, params, |x| {
        cloud.nearest_within(x, params.cutoff)
    })
}

/// The cost of [`matching_error`] alone, without its gradient (what the ranking needs): the same
/// sum in the same order, so the same value bit for bit, for about the queries' time alone.
pub fn matching_error_cost(
    cloud: &ObjectCloud,
    source_local: &[Vec3],
    pose: &State,
    params: &MatchParams,
) -> f64 {
    let n = source_local.len().max(1) as f64;
    let cut2 = params.cutoff * params.cutoff;
    let inv_l2 = 1.0 / (params.length_scale * params.length_scale);
    let mut sum = 0.0;
    for s in source_local {
        sum += match cloud.nearest_within(&transform(pose, s), params.cutoff) {
            Some((_, d2)) if d2 < cut2 => d2,
            _ => cut2,
        };
    }
    sum * inv_l2 / n
}

/// [`matching_error`] of each pose of a batch, in parallel over the poses (rayon's pool).
pub fn matching_errors(
    cloud: &ObjectCloud,
    source_local: &[Vec3],
    poses: &[State],
    params: &MatchParams,
) -> Vec<MatchResult> {
    use rayon::prelude::*;
    poses
        .par_iter()
        .map(|s| matching_error(cloud, source_local, s, params))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pose::{normalize, random_quaternion, state};
    use rand::{Rng, SeedableRng};

    fn random_cloud(n: usize, seed: u64) -> Vec<[f64; 3]> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                [
                    rng.random::<f64>() * 0.05,
                    rng.random::<f64>() * 0.05,
                    rng.random::<f64>() * 0.05,
                ]
            })
            .collect()
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let cloud = ObjectCloud::new(&random_cloud(400, 1)).unwrap();
        let source: Vec<Vec3> = random_cloud(60, 2)
            .iter()
            .map(|p| Vec3::new(p[0], p[1], p[2]) * 0.5)
            .collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let params = MatchParams {
            cutoff: 0.05,
            length_scale: 0.01,
        };
        let pose = state(&Vec3::new(0.01, 0.01, 0.01), &random_quaternion(&mut rng));
        let base = matching_error(&cloud, &source, &pose, &params);
        let h = 1e-7;
        for k in 0..7 {
            let mut p = pose;
            let mut m = pose;
            p[k] += h;
            m[k] -= h;
            // Unnormalised q on purpose: the gradient is that of the quadratic form.
            let fd = (matching_error(&cloud, &source, &p, &params).cost
                - matching_error(&cloud, &source, &m, &params).cost)
                / (2.0 * h);
            let tol = 1e-4 * (1.0 + fd.abs());
            assert!(
                (fd - base.grad[k]).abs() < tol,
                "component {k}: fd {fd} vs analytic {}",
                base.grad[k]
            );
        }
        let _ = normalize(&[1.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn cost_alone_is_the_matching_errors_cost_bit_for_bit() {
        let cloud = ObjectCloud::new(&random_cloud(500, 4)).unwrap();
        let source: Vec<Vec3> = random_cloud(80, 5)
            .iter()
            .map(|p| Vec3::new(p[0], p[1], p[2]) * 0.8)
            .collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(6);
        let params = MatchParams::default();
        let mut partly_matched = 0;
        for _ in 0..200 {
            let t = Vec3::new(
                rng.random::<f64>() * 0.1 - 0.025,
                rng.random::<f64>() * 0.1 - 0.025,
                rng.random::<f64>() * 0.1 - 0.025,
            );
            let pose = state(&t, &random_quaternion(&mut rng));
            let full = matching_error(&cloud, &source, &pose, &params);
            partly_matched += (full.matched > 0 && full.matched < source.len()) as usize;
            let alone = matching_error_cost(&cloud, &source, &pose, &params);
            assert_eq!(alone.to_bits(), full.cost.to_bits(), "pose {pose:?}");
        }
        // The poses cover the cut-off's both sides, not only all-near or all-far cases.
        assert!(partly_matched > 20, "{partly_matched}");
    }

    #[test]
    fn cutoff_ignores_far_pairs() {
        let cloud = ObjectCloud::new(&[[0.0, 0.0, 0.0]]).unwrap();
        let source = vec![Vec3::new(1.0, 0.0, 0.0)];
        let r = matching_error(
            &cloud,
            &source,
            &state(&Vec3::zeros(), &[1.0, 0.0, 0.0, 0.0]),
            &MatchParams::default(),
        );
        assert_eq!(r.matched, 0);
        assert!(r.grad.iter().all(|g| *g == 0.0));
        assert!((r.cost - 4.0).abs() < 1e-12); // (0.02 / 0.01)²
    }
}
