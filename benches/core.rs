//! Criterion benches of the core's hot loops on the bundled Franka hand and a synthetic
//! ~2k-point partial cylinder (seeded, so runs are comparable).
//!
//! Run: `cargo bench --bench core`. Numbers are per call; see the README for the figures.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use steingrasp::cloud::ObjectCloud;
use steingrasp::collision::collision_penalty;
use steingrasp::ebm::Ebm;
use steingrasp::gripper::Gripper;
use steingrasp::icp::{matching_cost, matching_error, matching_error_cost, MatchParams};
use steingrasp::planner::{PlanParams, SteinIcp};
use steingrasp::pose::{random_quaternion, state, Vec3};

/// The visible half of a 3.5 cm-radius, 12 cm-tall cylinder standing on z = 0 (~2k points).
fn partial_cylinder(seed: u64) -> Vec<[f64; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..2000)
        .map(|_| {
            let a: f64 = rng.random_range(-1.6..1.6);
            let z: f64 = rng.random_range(0.0..0.12);
            [-0.035 * a.cos(), 0.035 * a.sin(), z]
        })
        .collect()
}

fn gripper() -> Arc<Gripper> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let desc = root.join("assets/grippers/franka_panda/gripper.json");
    let cache = root.join("target/bench-sdf-cache.bin");
    Arc::new(Gripper::from_file(&desc, Some(&cache)).expect("bundled gripper"))
}

fn random_poses(n: usize, seed: u64) -> Vec<[f64; 7]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let q = random_quaternion(&mut rng);
            let t = Vec3::new(
                rng.random_range(-0.05..0.05),
                rng.random_range(-0.05..0.05),
                rng.random_range(0.0..0.15),
            );
            state(&t, &q)
        })
        .collect()
}

fn bench_matching(c: &mut Criterion) {
    let cloud = ObjectCloud::new(&partial_cylinder(1))
        .unwrap()
        .with_band_grid(0.02);
    let g = gripper();
    let s = &g.preshapes[3].inner_surface;
    let poses = random_poses(64, 2);
    let params = MatchParams::default();
    c.bench_function("matching_cost_grad/64_poses_x_batch_64", |b| {
        b.iter(|| {
            for p in &poses {
                black_box(matching_cost(
                    &cloud,
                    s,
                    (0..64).map(|i| i % s.len()),
                    p,
                    &params,
                ));
            }
        })
    });
    // The ranking's exact matching errors over the whole inner surface of every preshape, with
    // the gradient it does not use (as before `matching_error_cost`) and without.
    let near: Vec<_> = random_poses(224, 3)
        .into_iter()
        .map(|mut p| {
            p[2] = 0.08 + 0.3 * (p[2] - 0.075); // hand origins near the cylinder, not above it
            p
        })
        .collect();
    let mut group = c.benchmark_group("matching_error/224_poses_x_7_preshapes");
    group.sample_size(20);
    group.bench_function("with_gradient", |b| {
        b.iter(|| {
            for p in &near {
                for pre in &g.preshapes {
                    black_box(matching_error(&cloud, &pre.inner_surface, p, &params).cost);
                }
            }
        })
    });
    group.bench_function("cost_alone", |b| {
        b.iter(|| {
            for p in &near {
                for pre in &g.preshapes {
                    black_box(matching_error_cost(&cloud, &pre.inner_surface, p, &params));
                }
            }
        })
    });
    group.finish();
}

fn bench_sdf(c: &mut Criterion) {
    let g = gripper();
    let pre = &g.preshapes[3];
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let pts: Vec<Vec3> = (0..10_000)
        .map(|_| {
            Vec3::new(
                rng.random_range(-0.05..0.05),
                rng.random_range(-0.1..0.1),
                rng.random_range(-0.02..0.13),
            )
        })
        .collect();
    c.bench_function("sdf_query/10k_points", |b| {
        b.iter(|| pts.iter().map(|p| pre.sdf.query(p).0).sum::<f64>())
    });
    let cloud = partial_cylinder(4);
    let cloud_v: Vec<Vec3> = cloud.iter().map(|p| Vec3::from(*p)).collect();
    let pose = random_poses(1, 5)[0];
    c.bench_function("collision_penalty/2k_points_and_table", |b| {
        b.iter(|| {
            black_box(collision_penalty(
                cloud_v.iter(),
                pre,
                Some(0.0),
                &pose,
                0.004,
            ))
        })
    });
}

fn bench_svgd_step(c: &mut Criterion) {
    let cloud = Arc::new(
        ObjectCloud::new(&partial_cylinder(6))
            .unwrap()
            .with_band_grid(0.02),
    );
    let g = gripper();
    let mut group = c.benchmark_group("svgd_step");
    for j in [64usize, 128, 256] {
        group.bench_with_input(BenchmarkId::from_parameter(j), &j, |b, &j| {
            let params = PlanParams {
                particles: j,
                seed: 7,
                ..PlanParams::default()
            };
            let mut run =
                SteinIcp::new(cloud.clone(), g.clone(), vec![3], Some(0.0), None, params).unwrap();
            b.iter(|| run.step(None).unwrap());
        });
    }
    group.finish();
}

fn bench_plan(c: &mut Criterion) {
    let cloud = Arc::new(
        ObjectCloud::new(&partial_cylinder(8))
            .unwrap()
            .with_band_grid(0.02),
    );
    let g = gripper();
    let mut group = c.benchmark_group("as_icp_plan");
    group.sample_size(10);
    group.bench_function("7_preshapes_default", |b| {
        b.iter(|| {
            steingrasp::planner::plan_as_icp(
                cloud.clone(),
                g.clone(),
                Some(0.0),
                None,
                PlanParams::default(),
            )
            .unwrap()
        })
    });
    group.finish();
}

/// The final ranking alone (every particle at every preshape: exact matching errors,
/// clearances, closing-region counts), on the particles of one finished plan.
fn bench_rank(c: &mut Criterion) {
    let cloud = Arc::new(
        ObjectCloud::new(&partial_cylinder(8))
            .unwrap()
            .with_band_grid(0.02),
    );
    let g = gripper();
    let preshapes: Vec<usize> = (0..g.preshapes.len()).collect();
    let mut run =
        SteinIcp::new(cloud, g, preshapes, Some(0.0), None, PlanParams::default()).unwrap();
    run.run().unwrap();
    let mut group = c.benchmark_group("as_icp_rank");
    group.sample_size(20);
    group.bench_function("224_particles_7_preshapes", |b| {
        b.iter(|| run.finish(None).unwrap())
    });
    group.finish();
}

/// One of the default's two models (frozen_hard): its object feature (256 points, once per plan) and its energy with
/// and without the pose gradient over J poses at the widest preshape (the hybrid's per-iteration
/// call at J = 32; the default's ranking of AS-ICP's 224 grasps at J = 224, no gradient).
fn bench_ebm(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let ebm = Ebm::from_file(&root.join("assets/models/frozen_hard.safetensors")).expect("model");
    let subset: Vec<Vec3> = partial_cylinder(9)[..256]
        .iter()
        .map(|p| Vec3::new(p[0], p[1], p[2]))
        .collect();
    let centroid = Vec3::new(0.0, 0.0, 0.06);
    let mut group = c.benchmark_group("ebm");
    group.bench_function("object_features_256", |b| {
        b.iter(|| ebm.object_features(black_box(&subset), centroid).unwrap())
    });
    let obj = ebm.object_features(&subset, centroid).unwrap();
    let widest = ebm.widths().len() - 1;
    for &(j, grad) in &[(32usize, true), (32, false), (224, false)] {
        let poses = random_poses(j, 10);
        let pre = vec![widest; j];
        let name = if grad {
            "energy_and_gradient"
        } else {
            "energy"
        };
        group.bench_with_input(BenchmarkId::new(name, j), &poses, |b, poses| {
            b.iter(|| ebm.energy(&obj, black_box(poses), &pre, grad).unwrap())
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    bench_matching,
    bench_sdf,
    bench_svgd_step,
    bench_plan,
    bench_rank,
    bench_ebm
);
criterion_main!(benches);
