use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use rand::{Rng, SeedableRng};
use std::time::Instant;
fn main() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let pts: Vec<[f64; 3]> = (0..2000)
        .map(|_| {
            let a: f64 = rng.random_range(-1.6..1.6);
            let z: f64 = rng.random_range(0.0..0.12);
            [-0.035 * a.cos(), 0.035 * a.sin(), z]
        })
        .collect();
    let t1: ImmutableKdTree<f64, u32, 3, 32> = ImmutableKdTree::new_from_slice(&pts);
    let t2: ImmutableKdTree<f64, u32, 3, 8> = ImmutableKdTree::new_from_slice(&pts);
    let mut t3: kiddo::KdTree<f64, 3> = kiddo::KdTree::new();
    for (i, p) in pts.iter().enumerate() {
        t3.add(p, i as u64);
    }
    for off in [0.005, 0.05] {
        let qs: Vec<[f64; 3]> = (0..100000)
            .map(|_| {
                let p = pts[rng.random_range(0..2000)];
                [
                    p[0] + rng.random_range(-off..off),
                    p[1] + rng.random_range(-off..off),
                    p[2] + rng.random_range(-off..off),
                ]
            })
            .collect();
        let t = Instant::now();
        let mut s = 0.0;
        for q in &qs {
            s += t1.nearest_one::<SquaredEuclidean>(q).distance;
        }
        println!(
            "imm32 off {off}: {:.0} ns {s}",
            t.elapsed().as_nanos() as f64 / 1e5
        );
        let t = Instant::now();
        let mut s = 0.0;
        for q in &qs {
            s += t2.nearest_one::<SquaredEuclidean>(q).distance;
        }
        println!(
            "imm8 off {off}: {:.0} ns {s}",
            t.elapsed().as_nanos() as f64 / 1e5
        );
        let t = Instant::now();
        let mut s = 0.0;
        for q in &qs {
            s += t3.nearest_one::<SquaredEuclidean>(q).distance;
        }
        println!(
            "mut off {off}: {:.0} ns {s}",
            t.elapsed().as_nanos() as f64 / 1e5
        );
    }
}
