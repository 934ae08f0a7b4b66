//! Signed-distance grids of the gripper's solid parts, with trilinear lookups and gradients.
//!
//! The grid stores the signed distance (negative inside) at cell corners of a regular lattice in
//! the hand frame. It is built once per preshape from parry convex shapes (exact distances at the
//! lattice points) and cached on disk by the gripper loader.

use crate::pose::Vec3;
use parry3d_f64::math::{Isometry, Point};
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::ConvexPolyhedron;
use rayon::prelude::*;

/// A regular grid of signed distances in the hand frame.
#[derive(Clone, Debug, PartialEq)]
pub struct SdfGrid {
    /// The lattice point of index (0, 0, 0), hand frame, metres.
    pub origin: Vec3,
    /// Lattice spacing, metres.
    pub resolution: f64,
    /// Number of lattice points along x, y, z.
    pub dims: [usize; 3],
    /// Signed distances, x fastest: index `i + nx (j + ny k)`.
    pub values: Vec<f32>,
    /// Per block of `BLOCK³` cells, the least value of its lattice points (a cache-friendly lower
    /// bound; see [`SdfGrid::lower_bound`]).
    block_min: Vec<f32>,
    block_dims: [usize; 3],
}

/// Lattice points per axis that cover `[lo, hi]` at `resolution` (at least 2).
pub fn lattice_dims(lo: Vec3, hi: Vec3, resolution: f64) -> [usize; 3] {
    [0, 1, 2].map(|k| (((hi[k] - lo[k]) / resolution).ceil() as usize + 1).max(2))
}

/// Cells per side of a block of the coarse lower-bound grid.
const BLOCK: usize = 4;

/// Signed distance from a point to the union of convex parts (negative inside).
///
/// The minimum over parts: exact outside the union, a bound on the depth inside.
pub fn signed_distance_to_parts(parts: &[ConvexPolyhedron], p_local: &Vec3) -> f64 {
    let pt = Point::new(p_local.x, p_local.y, p_local.z);
    let id = Isometry::identity();
    parts
        .iter()
        .map(|shape| {
            let proj = shape.project_point(&id, &pt, false);
            let d = (proj.point - pt).norm();
            if proj.is_inside {
                -d
            } else {
                d
            }
        })
        .fold(f64::INFINITY, f64::min)
}

impl SdfGrid {
    /// Samples the signed distance of `parts` on a lattice covering `[lo, hi]` (hand frame).
    pub fn build(parts: &[ConvexPolyhedron], lo: Vec3, hi: Vec3, resolution: f64) -> Self {
        Self::build_lattice(parts, lo, resolution, lattice_dims(lo, hi, resolution))
    }

    /// Samples the signed distance of `parts` on the lattice `origin + resolution · (i, j, k)`,
    /// `(i, j, k) < dims`.
    pub fn build_lattice(
        parts: &[ConvexPolyhedron],
        lo: Vec3,
        resolution: f64,
        dims: [usize; 3],
    ) -> Self {
        let (nx, ny) = (dims[0], dims[1]);
        let values: Vec<f32> = (0..dims[0] * dims[1] * dims[2])
            .into_par_iter()
            .map(|idx| {
                let (i, j, k) = (idx % nx, (idx / nx) % ny, idx / (nx * ny));
                let p = lo + Vec3::new(i as f64, j as f64, k as f64) * resolution;
                signed_distance_to_parts(parts, &p) as f32
            })
            .collect();
        Self::from_values(lo, resolution, dims, values)
    }

    /// A grid from sampled values (`values` empty for a grid whose values come later).
    pub fn from_values(origin: Vec3, resolution: f64, dims: [usize; 3], values: Vec<f32>) -> Self {
        let block_dims = dims.map(|n| (n - 1).div_ceil(BLOCK).max(1));
        let mut block_min = vec![f32::INFINITY; block_dims.iter().product()];
        if !values.is_empty() {
            // A block's cells have their corners among lattice points BLOCK·b ..= BLOCK·(b + 1),
            // so each lattice point counts for every block it bounds.
            for k in 0..dims[2] {
                for j in 0..dims[1] {
                    for i in 0..dims[0] {
                        let v = values[i + dims[0] * (j + dims[1] * k)];
                        let blocks = |n: usize, nb: usize| {
                            let hi = (n / BLOCK).min(nb - 1);
                            let lo = if n % BLOCK == 0 && n > 0 {
                                n / BLOCK - 1
                            } else {
                                hi
                            };
                            lo..=hi
                        };
                        for bk in blocks(k, block_dims[2]) {
                            for bj in blocks(j, block_dims[1]) {
                                for bi in blocks(i, block_dims[0]) {
                                    let m = &mut block_min
                                        [bi + block_dims[0] * (bj + block_dims[1] * bk)];
                                    *m = m.min(v);
                                }
                            }
                        }
                    }
                }
            }
        }
        Self {
            origin,
            resolution,
            dims,
            values,
            block_min,
            block_dims,
        }
    }

    /// The upper corner of the grid, hand frame.
    pub fn upper(&self) -> Vec3 {
        self.origin
            + Vec3::new(
                (self.dims[0] - 1) as f64,
                (self.dims[1] - 1) as f64,
                (self.dims[2] - 1) as f64,
            ) * self.resolution
    }

    #[inline]
    fn at(&self, i: usize, j: usize, k: usize) -> f64 {
        self.values[i + self.dims[0] * (j + self.dims[1] * k)] as f64
    }

    /// Whether a hand-frame point lies inside the grid's box (where distances are sampled).
    #[inline]
    pub fn contains(&self, p_local: &Vec3) -> bool {
        let r = (p_local - self.origin) / self.resolution;
        (0..3).all(|a| r[a] >= 0.0 && r[a] <= (self.dims[a] - 1) as f64)
    }

    /// A lower bound of [`Self::query`]'s value at a hand-frame point inside the grid: the least
    /// lattice value of the block of cells around it. The trilinear value is a convex combination
    /// of its cell's corners, which all belong to that block. The block grid is 64× smaller than
    /// the grid, so it stays in cache.
    #[inline]
    pub fn lower_bound(&self, p_local: &Vec3) -> f64 {
        let r = (p_local - self.origin) / self.resolution;
        // The cell that `query` interpolates in, and the block that holds it.
        let b = [0, 1, 2].map(|a| {
            let c =
                (r[a].clamp(0.0, (self.dims[a] - 1) as f64).floor() as usize).min(self.dims[a] - 2);
            (c / BLOCK).min(self.block_dims[a] - 1)
        });
        self.block_min[b[0] + self.block_dims[0] * (b[1] + self.block_dims[1] * b[2])] as f64
    }

    /// Signed distance and its gradient at a hand-frame point (trilinear).
    ///
    /// Outside the grid the distance is that at the nearest grid point plus the distance to the
    /// grid, a positive value with the gradient pointing away from the grid.
    #[inline]
    pub fn query(&self, p_local: &Vec3) -> (f64, Vec3) {
        let rel = (p_local - self.origin) / self.resolution;
        let mut cell = [0usize; 3];
        let mut frac = [0.0f64; 3];
        let mut outside = Vec3::zeros();
        for a in 0..3 {
            let max = (self.dims[a] - 1) as f64;
            let x = rel[a];
            let xc = x.clamp(0.0, max);
            outside[a] = (x - xc) * self.resolution;
            let c = (xc.floor() as usize).min(self.dims[a] - 2);
            cell[a] = c;
            frac[a] = xc - c as f64;
        }
        let [i, j, k] = cell;
        let [fx, fy, fz] = frac;
        let c000 = self.at(i, j, k);
        let c100 = self.at(i + 1, j, k);
        let c010 = self.at(i, j + 1, k);
        let c110 = self.at(i + 1, j + 1, k);
        let c001 = self.at(i, j, k + 1);
        let c101 = self.at(i + 1, j, k + 1);
        let c011 = self.at(i, j + 1, k + 1);
        let c111 = self.at(i + 1, j + 1, k + 1);
        let c00 = c000 + (c100 - c000) * fx;
        let c10 = c010 + (c110 - c010) * fx;
        let c01 = c001 + (c101 - c001) * fx;
        let c11 = c011 + (c111 - c011) * fx;
        let c0 = c00 + (c10 - c00) * fy;
        let c1 = c01 + (c11 - c01) * fy;
        let value = c0 + (c1 - c0) * fz;
        let dx = ((c100 - c000) * (1.0 - fy) + (c110 - c010) * fy) * (1.0 - fz)
            + ((c101 - c001) * (1.0 - fy) + (c111 - c011) * fy) * fz;
        let dy = (c10 - c00) * (1.0 - fz) + (c11 - c01) * fz;
        let dz = c1 - c0;
        let grad = Vec3::new(dx, dy, dz) / self.resolution;
        let out = outside.norm();
        if out > 0.0 {
            (value + out, outside / out)
        } else {
            (value, grad)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Vec<ConvexPolyhedron> {
        let mut pts = Vec::new();
        for x in [-0.01, 0.01] {
            for y in [-0.02, 0.02] {
                for z in [0.0, 0.03] {
                    pts.push(Point::new(x, y, z));
                }
            }
        }
        vec![ConvexPolyhedron::from_convex_hull(&pts).unwrap()]
    }

    /// The grid of a 2 × 4 × 3 cm box standing on z = 0, 2 mm cells, 2 cm around it.
    fn box_grid() -> SdfGrid {
        let lo = Vec3::new(-0.03, -0.04, -0.02);
        SdfGrid::build(&unit_box(), lo, Vec3::new(0.03, 0.04, 0.05), 0.002)
    }

    #[test]
    fn signs_inside_and_outside() {
        let grid = box_grid();
        let (d_in, _) = grid.query(&Vec3::new(0.0, 0.0, 0.015));
        assert!((d_in + 0.01).abs() < 1e-3, "inside depth {d_in}");
        let (d_out, g_out) = grid.query(&Vec3::new(0.0, 0.0305, 0.015));
        assert!((d_out - 0.0105).abs() < 1e-3, "outside distance {d_out}");
        assert!((g_out - Vec3::y()).norm() < 1e-2);
        let (d_far, _) = grid.query(&Vec3::new(0.0, 0.5, 0.015));
        assert!(d_far > 0.4);
    }

    #[test]
    fn lower_bound_never_exceeds_the_value() {
        let grid = box_grid();
        for i in 0..2000 {
            let f = i as f64;
            let p = Vec3::new(
                0.029 * (f * 0.37).sin(),
                0.039 * (f * 0.71).cos(),
                0.015 + 0.034 * (f * 0.13).sin(),
            );
            assert!(grid.lower_bound(&p) <= grid.query(&p).0 + 1e-12);
        }
    }

    #[test]
    fn gradient_matches_finite_differences() {
        let grid = box_grid();
        for p in [
            Vec3::new(0.0031, 0.0247, 0.0113),
            Vec3::new(-0.0153, 0.0012, 0.0318),
        ] {
            let (_, g) = grid.query(&p);
            let h = 1e-6;
            for a in 0..3 {
                let mut pp = p;
                let mut pm = p;
                pp[a] += h;
                pm[a] -= h;
                let fd = (grid.query(&pp).0 - grid.query(&pm).0) / (2.0 * h);
                assert!((fd - g[a]).abs() < 1e-4, "axis {a}: fd {fd} vs {}", g[a]);
            }
        }
    }
}
