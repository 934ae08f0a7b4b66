//! Unit tests of the energy model on small random models built in memory: the gradient against
//! finite differences, the batched pass against the per-pose one, invariances and bad inputs.

use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A small random model (two layers per encoder, one hidden MLP layer), built in memory.
fn random_model(seed: u64) -> Ebm {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut dense = |inp: usize, out: usize| {
        let s = (1.0 / inp as f64).sqrt();
        let w = (0..inp * out).map(|_| rng.random_range(-s..s)).collect();
        let b = (0..out).map(|_| rng.random_range(-0.1..0.1)).collect();
        Dense::new(inp, out, w, b)
    };
    let mut encoder = |widths: &[usize], feature: usize| {
        let mut layers = Vec::new();
        let mut inp = 3;
        for &w in widths {
            layers.push(dense(inp, w));
            inp = w;
        }
        let head = dense(inp, feature);
        PointEncoder {
            layers,
            head,
            ln_w: vec![1.2; feature],
            ln_b: vec![0.05; feature],
        }
    };
    let object = encoder(&[16, 24], 8);
    let gripper = encoder(&[12, 20], 8);
    let mlp = vec![dense(16, 32), dense(32, 16)];
    let out = dense(16, 1);
    let mut rng = ChaCha8Rng::seed_from_u64(seed + 1);
    let pts = (0..2)
        .map(|_| {
            (0..10)
                .map(|_| Vec3::from_fn(|_, _| rng.random_range(-0.05..0.05)))
                .collect()
        })
        .collect();
    Ebm {
        object,
        gripper,
        mlp,
        out,
        gripper_points: pts,
        widths: vec![0.04, 0.08],
    }
}

#[test]
fn gradient_matches_finite_differences() {
    let ebm = random_model(3);
    let cloud: Vec<Vec3> = (0..40)
        .map(|i| Vec3::new((i as f64 * 0.7).sin(), (i as f64).cos(), i as f64 / 40.0) * 0.04)
        .collect();
    let obj = ebm
        .object_features(&cloud, Vec3::new(0.01, -0.02, 0.03))
        .unwrap();
    let mut state: State = [0.01, 0.02, 0.1, 0.9, 0.1, -0.3, 0.2];
    let (_, g) = ebm.energy(&obj, &[state], &[1], true).unwrap();
    let h = 1e-6;
    for i in 0..7 {
        let mut a = state;
        a[i] += h;
        let mut b = state;
        b[i] -= h;
        let ea = ebm.energy(&obj, &[a], &[1], false).unwrap().0[0];
        let eb = ebm.energy(&obj, &[b], &[1], false).unwrap().0[0];
        let fd = (ea - eb) / (2.0 * h);
        assert!(
            (fd - g[0][i]).abs() < 1e-5 * (1.0 + fd.abs()),
            "component {i}: {fd} vs {}",
            g[0][i]
        );
    }
    // Scaling q changes nothing, so the gradient has no component along q.
    let q = [state[3], state[4], state[5], state[6]];
    let gq = [g[0][3], g[0][4], g[0][5], g[0][6]];
    assert!(qdot(&q, &gq).abs() < 1e-9);
    let e1 = ebm.energy(&obj, &[state], &[1], false).unwrap().0[0];
    for i in 3..7 {
        state[i] *= 2.0;
    }
    let e2 = ebm.energy(&obj, &[state], &[1], false).unwrap().0[0];
    assert!((e1 - e2).abs() < 1e-12);
}

#[test]
fn batched_pass_equals_the_per_pose_pass() {
    let ebm = random_model(7);
    let cloud: Vec<Vec3> = (0..25)
        .map(|i| Vec3::new(i as f64, -1.0, 0.5) * 0.002)
        .collect();
    let obj = ebm
        .object_features(&cloud, Vec3::new(0.01, 0.0, 0.0))
        .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let states: Vec<State> = (0..37)
        .map(|_| {
            std::array::from_fn(|i| {
                if i < 3 {
                    rng.random_range(-0.05..0.05)
                } else {
                    rng.random_range(-1.0..1.0)
                }
            })
        })
        .collect();
    let pre: Vec<usize> = (0..37).map(|i| i % 2).collect();
    let (e, g) = ebm.energy(&obj, &states, &pre, true).unwrap();
    for i in 0..states.len() {
        let (e1, g1) = ebm.energy_one(&obj, &states[i], pre[i], true);
        assert!((e[i] - e1).abs() < 1e-10 * (1.0 + e1.abs()));
        for k in 0..7 {
            assert!((g[i][k] - g1[k]).abs() < 1e-10 * (1.0 + g1[k].abs()));
        }
    }
}

#[test]
fn energy_is_invariant_to_a_common_shift() {
    // Object and gripper both seen from the centroid: moving everything moves nothing.
    let ebm = random_model(5);
    let cloud: Vec<Vec3> = (0..30)
        .map(|i| Vec3::new(i as f64, 1.0, 2.0) * 0.003)
        .collect();
    let c = Vec3::new(0.02, 0.0, 0.01);
    let shift = Vec3::new(0.3, -0.2, 0.1);
    let a = ebm.object_features(&cloud, c).unwrap();
    let moved: Vec<Vec3> = cloud.iter().map(|p| p + shift).collect();
    let b = ebm.object_features(&moved, c + shift).unwrap();
    let s: State = [0.0, 0.01, 0.05, 1.0, 0.0, 0.0, 0.0];
    let t: State = [shift.x, 0.01 + shift.y, 0.05 + shift.z, 1.0, 0.0, 0.0, 0.0];
    let ea = ebm.energy(&a, &[s], &[0], false).unwrap().0[0];
    let eb = ebm.energy(&b, &[t], &[0], false).unwrap().0[0];
    assert!((ea - eb).abs() < 1e-9);
}

#[test]
fn bad_inputs_are_errors() {
    let ebm = random_model(1);
    let obj = ebm
        .object_features(&[Vec3::zeros()], Vec3::zeros())
        .unwrap();
    let s: State = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    assert!(ebm.energy(&obj, &[s], &[2], false).is_err());
    assert!(ebm.energy(&obj, &[s], &[], false).is_err());
    let mut nan = s;
    nan[0] = f64::NAN;
    assert!(ebm.energy(&obj, &[nan], &[0], false).is_err());
    assert!(ebm.object_features(&[], Vec3::zeros()).is_err());
    assert!(Ebm::from_bytes(b"not a file", "x").is_err());
}

#[test]
fn preshape_of_picks_the_nearest_width() {
    let ebm = random_model(2);
    assert_eq!(ebm.preshape_of(&[0.0, 0.05, 0.07, 1.0]), vec![0, 0, 1, 1]);
}
