//! Integration tests of the core through its public API: ICP recovers a known rigid transform,
//! and the planner is deterministic whatever the thread count.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::sync::Arc;
use steingrasp::cloud::ObjectCloud;
use steingrasp::gripper::Gripper;
use steingrasp::icp::{matching_error, MatchParams};
use steingrasp::planner::{plan_as_icp, PlanParams};
use steingrasp::pose::{
    multiply, normalize, project_tangent, qdot, quaternion, state, transform, Vec3,
};
use steingrasp::svgd::{apply, Adam};

/// Points on three faces of an asymmetric box (no rotational symmetry to hide an error).
fn box_corner(n: usize, seed: u64) -> Vec<Vec3> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (a, b, c) = (0.06, 0.04, 0.025);
    (0..n)
        .map(|i| {
            let (u, v): (f64, f64) = (rng.random(), rng.random());
            match i % 3 {
                0 => Vec3::new(u * a, v * b, 0.0),
                1 => Vec3::new(u * a, 0.0, v * c),
                _ => Vec3::new(0.0, u * b, v * c),
            }
        })
        .collect()
}

#[test]
fn icp_recovers_a_known_rigid_transform() {
    let q_true = normalize(&[0.9, 0.2, -0.3, 0.25]);
    let truth = state(&Vec3::new(0.1, -0.05, 0.2), &q_true);
    // The cloud is the source moved by the true pose, sampled more densely.
    let dense: Vec<[f64; 3]> = box_corner(3000, 1)
        .iter()
        .map(|p| transform(&truth, p).into())
        .collect();
    let cloud = ObjectCloud::new(&dense).unwrap();
    let source = box_corner(300, 2);
    // Start 1.5 cm and about 11° away.
    let dq = normalize(&[1.0, 0.05, -0.06, 0.07]);
    let q0 = normalize(&multiply(&dq, &q_true));
    let mut theta = state(
        &(Vec3::new(0.1, -0.05, 0.2) + Vec3::new(0.01, -0.008, 0.008)),
        &q0,
    );
    let params = MatchParams {
        cutoff: 0.05,
        length_scale: 0.01,
    };
    let mut adam = Adam::default();
    for _ in 0..600 {
        let r = matching_error(&cloud, &source, &theta, &params);
        let mut g = r.grad;
        let gq = project_tangent(&quaternion(&theta), &[g[3], g[4], g[5], g[6]]);
        g[3..].copy_from_slice(&gq);
        let descent: [f64; 7] = g.map(|v| -v);
        let step = adam.step(&descent, 0.002);
        apply(&mut theta, &step);
    }
    let t_err =
        (Vec3::new(theta[0], theta[1], theta[2]) - Vec3::new(truth[0], truth[1], truth[2])).norm();
    let angle = 2.0 * qdot(&quaternion(&theta), &q_true).abs().min(1.0).acos();
    assert!(t_err < 1e-3, "translation error {t_err} m");
    assert!(
        angle.to_degrees() < 1.0,
        "rotation error {}°",
        angle.to_degrees()
    );
}

fn bundled_gripper() -> Arc<Gripper> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let cache = root.join("target/test-sdf-cache.bin");
    Arc::new(
        Gripper::from_file(
            &root.join("assets/grippers/franka_panda/gripper.json"),
            Some(&cache),
        )
        .unwrap(),
    )
}

#[test]
fn plan_is_the_same_on_one_and_two_threads() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let pts: Vec<[f64; 3]> = (0..1500)
        .map(|_| {
            let a: f64 = rng.random_range(-1.5..1.5);
            [
                -0.035 * a.cos(),
                0.035 * a.sin(),
                rng.random_range(0.0..0.1),
            ]
        })
        .collect();
    let gripper = bundled_gripper();
    let run = |threads: usize| {
        let cloud = Arc::new(ObjectCloud::new(&pts).unwrap().with_band_grid(0.02));
        let params = PlanParams {
            particles: 8,
            iterations: 20,
            seed: 5,
            ..PlanParams::default()
        };
        let g = gripper.clone();
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| plan_as_icp(cloud, g, Some(0.0), None, params).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.len(), 8 * 7);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.pose, y.pose);
        assert_eq!(x.matching_error, y.matching_error);
        assert_eq!(x.preshape, y.preshape);
    }
}

#[test]
fn sdf_signs_on_the_bundled_hand() {
    let gripper = bundled_gripper();
    let pre = &gripper.preshapes[6];
    // The TCP lies between the open fingers: free space.
    assert!(pre.sdf.query(&gripper.tcp).0 > 0.01);
    // The middle of the palm hull is solid.
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for v in &pre.hull_vertices {
        if v.z < 0.05 {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
    }
    let palm_centre = Vec3::new(0.0, 0.0, 0.5 * (lo.z + hi.z));
    assert!(pre.sdf.query(&palm_centre).0 < -0.005);
    // Far away is outside.
    assert!(pre.sdf.query(&Vec3::new(0.0, 0.0, 0.5)).0 > 0.3);
}
