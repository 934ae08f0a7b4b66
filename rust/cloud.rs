//! The object cloud R: points in the world frame, a kd-tree over them and voxel downsampling.

use crate::error::{CoreError, Result};
use crate::pose::Vec3;
use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// The observed object cloud with a kd-tree for nearest-neighbour queries.
pub struct ObjectCloud {
    points: Vec<Vec3>,
    grid: Option<NearestGrid>,
    // Immutable (balanced, built once): about twice as fast to query as kiddo's mutable tree.
    tree: ImmutableKdTree<f64, u32, 3, 32>,
    centroid: Vec3,
}

impl ObjectCloud {
    /// Builds the cloud and its kd-tree.
    ///
    /// # Arguments
    /// * `points_world` - `(n, 3)` points in metres, world frame; at least one, all finite.
    pub fn new(points_world: &[[f64; 3]]) -> Result<Self> {
        check_points(points_world, "cloud")?;
        if points_world.len() > u32::MAX as usize {
            return Err(CoreError::invalid("cloud: more than 2^32 points"));
        }
        let tree = ImmutableKdTree::new_from_slice(points_world);
        let points: Vec<Vec3> = points_world
            .iter()
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let centroid = points.iter().sum::<Vec3>() / points.len() as f64;
        Ok(Self {
            points,
            grid: None,
            tree,
            centroid,
        })
    }

    /// Adds a [`NearestGrid`] for queries within `band` metres of the cloud (see
    /// [`Self::nearest_within_band`]).
    pub fn with_band_grid(mut self, band: f64) -> Self {
        self.grid = Some(NearestGrid::build(&self.points, band));
        self
    }

    /// The nearest cloud point and its squared distance, or `None` when farther than the band.
    ///
    /// With a band grid this is O(1) and approximate: the returned point is the exact nearest
    /// point to the centre of the query's grid cell, at most half a cell diagonal from the true
    /// nearest point. Without a grid it is the exact kd-tree answer.
    #[inline]
    pub fn nearest_within_band(&self, query_world: &Vec3, band: f64) -> Option<(Vec3, f64)> {
        match &self.grid {
            Some(g) => g.lookup(query_world).map(|i| {
                let y = self.points[i];
                (y, (y - query_world).norm_squared())
            }),
            None => {
                let (y, d2) = self.nearest(query_world);
                (d2 < band * band).then_some((y, d2))
            }
        }
    }

    /// The points, world frame.
    pub fn points(&self) -> &[Vec3] {
        &self.points
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the cloud has no points (never true once built).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The mean of the points.
    pub fn centroid(&self) -> Vec3 {
        self.centroid
    }

    /// The nearest cloud point to `query_world` and its squared distance.
    #[inline]
    pub fn nearest(&self, query_world: &Vec3) -> (Vec3, f64) {
        let nn = self.tree.nearest_one::<SquaredEuclidean>(&[
            query_world.x,
            query_world.y,
            query_world.z,
        ]);
        (self.points[nn.item as usize], nn.distance)
    }

    /// The nearest cloud point strictly closer than `radius` to `query_world` and its squared
    /// distance, or `None`: exact, the same distance as [`Self::nearest`] gives.
    ///
    /// Without a band grid, a kd-tree search bounded by `radius` from the start, so that a
    /// query far from the cloud ends early. With one, the grid first proves most far queries
    /// empty (exactly, for `radius` up to its band); the queries left are mostly near the
    /// cloud, where kiddo's unbounded `nearest_one` ends as fast and skips the bounded
    /// search's result collection.
    #[inline]
    pub fn nearest_within(&self, query_world: &Vec3, radius: f64) -> Option<(Vec3, f64)> {
        if let Some(g) = &self.grid {
            if radius <= g.band && g.surely_beyond_band(query_world) {
                return None;
            }
            let (y, d2) = self.nearest(query_world);
            return (d2 < radius * radius).then_some((y, d2));
        }
        let one = std::num::NonZero::new(1).expect("1 is not zero");
        self.tree
            .nearest_n_within_exclusive::<SquaredEuclidean>(
                &[query_world.x, query_world.y, query_world.z],
                radius * radius,
                one,
                true, // sorted: the first is the nearest whatever capacity the collection has
                false,
            )
            .first()
            .map(|nn| (self.points[nn.item as usize], nn.distance))
    }

    /// Indices of the cloud points within `radius` of `center_world`, in ascending index order.
    pub fn within(&self, center_world: &Vec3, radius: f64) -> Vec<usize> {
        let mut idx: Vec<usize> = self
            .tree
            .within_unsorted::<SquaredEuclidean>(
                &[center_world.x, center_world.y, center_world.z],
                radius * radius,
            )
            .into_iter()
            .map(|nn| nn.item as usize)
            .collect();
        // Sorted so that sums over the neighbours do not depend on the tree's traversal order.
        idx.sort_unstable();
        idx
    }
}

/// A lattice that stores, for every cell within a band around the cloud, the index of the cloud
/// point nearest to the cell centre.
///
/// kd-tree queries cost 0.2–1 µs each on a 2k-point cloud (kiddo, measured in
/// `studies/nnprobe.rs`), and the planner makes millions of them; a lookup here is one index.
/// The grid is built by splatting each point into the cells of its band, so its cost scales with
/// the number of points, not with the volume.
pub struct NearestGrid {
    origin: Vec3,
    resolution: f64,
    dims: [usize; 3],
    cells: Vec<u32>,
    /// The band, metres.
    band: f64,
    /// Per cell: whether a cloud point may lie within `band` of some point of the cell (its
    /// centre's nearest point within `band` + half the cell diagonal). A cell without it proves
    /// that every query in it is farther than `band` from the cloud.
    maybe_near: Vec<bool>,
}

/// Most cells a band grid may have (8 bytes each while building).
const MAX_GRID_CELLS: usize = 4_000_000;

impl NearestGrid {
    /// Builds the grid for queries within `band` metres of `points`.
    pub fn build(points: &[Vec3], band: f64) -> Self {
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        lo -= Vec3::repeat(band);
        hi += Vec3::repeat(band);
        let ext = hi - lo;
        // 2.5 mm cells, coarser for clouds so large that the grid would exceed its cap.
        let resolution = 0.0025f64.max((ext.x * ext.y * ext.z / MAX_GRID_CELLS as f64).cbrt());
        let dims = [0, 1, 2].map(|k| ((ext[k] / resolution).ceil() as usize).max(1));
        let (nx, ny, nz) = (dims[0], dims[1], dims[2]);
        // Each z-slab of cells is filled by one task from the points within the band of it.
        let reach = band + resolution;
        let slabs: Vec<Vec<(u32, bool)>> = (0..nz)
            .into_par_iter()
            .map(|k| {
                let zc = lo.z + (k as f64 + 0.5) * resolution;
                let mut best = vec![(f64::INFINITY, u32::MAX); nx * ny];
                for (idx, p) in points.iter().enumerate() {
                    let dz = p.z - zc;
                    if dz.abs() > reach {
                        continue;
                    }
                    let r_xy = (reach * reach - dz * dz).sqrt();
                    let i0 = (((p.x - r_xy - lo.x) / resolution).floor().max(0.0)) as usize;
                    let i1 = ((((p.x + r_xy - lo.x) / resolution).ceil()) as usize).min(nx);
                    let j0 = (((p.y - r_xy - lo.y) / resolution).floor().max(0.0)) as usize;
                    let j1 = ((((p.y + r_xy - lo.y) / resolution).ceil()) as usize).min(ny);
                    for j in j0..j1 {
                        let dy = p.y - (lo.y + (j as f64 + 0.5) * resolution);
                        for i in i0..i1 {
                            let dx = p.x - (lo.x + (i as f64 + 0.5) * resolution);
                            let d2 = dx * dx + dy * dy + dz * dz;
                            let cell = &mut best[i + nx * j];
                            // Ties go to the lower index (points are visited in order).
                            if d2 < cell.0 {
                                *cell = (d2, idx as u32);
                            }
                        }
                    }
                }
                let band2 = band * band;
                // Every point within `reach` ≥ band + half diagonal of a centre was visited, so
                // `d2` is exact wherever this bound can hold (the slack absorbs rounding).
                let near = band + 0.5 * 3f64.sqrt() * resolution;
                let near2 = near * near * (1.0 + 1e-9) + 1e-15;
                best.into_iter()
                    .map(|(d2, i)| (if d2 <= band2 { i } else { u32::MAX }, d2 <= near2))
                    .collect()
            })
            .collect();
        let (cells, maybe_near) = slabs.into_iter().flatten().unzip();
        Self {
            origin: lo,
            resolution,
            dims,
            cells,
            band,
            maybe_near,
        }
    }

    /// The flat index of the cell holding `q`, or `None` outside the grid (which reaches
    /// `band` beyond the cloud's bounding box on every side).
    #[inline]
    fn cell_of(&self, q: &Vec3) -> Option<usize> {
        let r = (q - self.origin) / self.resolution;
        if r.x < 0.0 || r.y < 0.0 || r.z < 0.0 {
            return None;
        }
        let (i, j, k) = (r.x as usize, r.y as usize, r.z as usize);
        if i >= self.dims[0] || j >= self.dims[1] || k >= self.dims[2] {
            return None;
        }
        Some(i + self.dims[0] * (j + self.dims[1] * k))
    }

    /// Whether `q` is certainly farther than the band from every cloud point: outside the grid,
    /// or in a cell that no point comes within the band of. `false` does not mean near.
    #[inline]
    pub fn surely_beyond_band(&self, q: &Vec3) -> bool {
        self.cell_of(q).is_none_or(|c| !self.maybe_near[c])
    }

    /// The index of the point stored for the cell holding `q`, if any.
    #[inline]
    pub fn lookup(&self, q: &Vec3) -> Option<usize> {
        let c = self.cells[self.cell_of(q)?];
        (c != u32::MAX).then_some(c as usize)
    }
}

/// Checks that a point array is non-empty and finite.
pub fn check_points(points: &[[f64; 3]], name: &str) -> Result<()> {
    if points.is_empty() {
        return Err(CoreError::invalid(format!(
            "{name}: the point cloud is empty"
        )));
    }
    let bad = points
        .iter()
        .filter(|p| !p.iter().all(|c| c.is_finite()))
        .count();
    if bad > 0 {
        return Err(CoreError::invalid(format!(
            "{name}: {bad} of {} points are NaN or infinite",
            points.len()
        )));
    }
    Ok(())
}

/// Voxel-grid downsampling: the centroid of the points in each occupied voxel.
///
/// Deterministic: voxels are emitted in lexicographic order of their integer coordinates.
///
/// # Arguments
/// * `points` - `(n, 3)` finite points, metres.
/// * `voxel` - edge length of a voxel, metres, > 0.
///
/// # Returns
/// `(m, 3)` points, `m ≤ n`.
pub fn voxel_downsample(points: &[[f64; 3]], voxel: f64) -> Result<Vec<[f64; 3]>> {
    check_points(points, "points")?;
    if !(voxel.is_finite() && voxel > 0.0) {
        return Err(CoreError::invalid(format!(
            "voxel must be a positive length in metres, got {voxel}"
        )));
    }
    let mut cells: BTreeMap<(i64, i64, i64), ([f64; 3], usize)> = BTreeMap::new();
    for p in points {
        let key = (
            (p[0] / voxel).floor() as i64,
            (p[1] / voxel).floor() as i64,
            (p[2] / voxel).floor() as i64,
        );
        let e = cells.entry(key).or_insert(([0.0; 3], 0));
        for k in 0..3 {
            e.0[k] += p[k];
        }
        e.1 += 1;
    }
    Ok(cells
        .values()
        .map(|(s, n)| [s[0] / *n as f64, s[1] / *n as f64, s[2] / *n as f64])
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic points spread over a ±1 m box.
    fn wavy_points(n: usize) -> Vec<[f64; 3]> {
        (0..n)
            .map(|i| {
                let f = i as f64;
                [(f * 0.37).sin(), (f * 0.11).cos(), (f * 0.05).sin() * 0.5]
            })
            .collect()
    }

    #[test]
    fn nearest_is_exact() {
        let pts = wavy_points(500);
        let cloud = ObjectCloud::new(&pts).unwrap();
        let q = Vec3::new(0.1, 0.2, 0.05);
        let brute = pts
            .iter()
            .map(|p| (Vec3::new(p[0], p[1], p[2]) - q).norm_squared())
            .fold(f64::INFINITY, f64::min);
        let (_, d2) = cloud.nearest(&q);
        assert!((d2 - brute).abs() < 1e-12);
        let within = cloud.within(&q, 0.3);
        let brute_n = pts
            .iter()
            .filter(|p| (Vec3::new(p[0], p[1], p[2]) - q).norm() <= 0.3)
            .count();
        assert_eq!(within.len(), brute_n);
    }

    #[test]
    fn nearest_within_is_the_nearest_when_closer_than_the_radius() {
        let pts = wavy_points(500);
        let cloud = ObjectCloud::new(&pts).unwrap();
        let (mut hits, mut misses) = (0, 0);
        for i in 0..400 {
            let f = i as f64;
            let q = Vec3::new((f * 0.71).sin(), (f * 0.23).cos(), (f * 0.13).sin()) * 1.3;
            let (y, d2) = cloud.nearest(&q);
            for radius in [0.01, 0.05, 0.2] {
                match cloud.nearest_within(&q, radius) {
                    Some((z, e2)) => {
                        hits += 1;
                        assert_eq!((z, e2), (y, d2), "query {i}, radius {radius}");
                    }
                    None => {
                        misses += 1;
                        assert!(d2 >= radius * radius, "query {i}: missed a point at {d2}");
                    }
                }
            }
        }
        assert!(hits > 50 && misses > 50, "{hits} hits, {misses} misses");
    }

    #[test]
    fn band_grid_is_close_to_exact() {
        let pts: Vec<[f64; 3]> = (0..800)
            .map(|i| {
                let f = i as f64;
                [
                    0.05 * (f * 0.37).sin(),
                    0.05 * (f * 0.11).cos(),
                    0.1 * (f * 0.05).sin().abs(),
                ]
            })
            .collect();
        let exact = ObjectCloud::new(&pts).unwrap();
        let fast = ObjectCloud::new(&pts).unwrap().with_band_grid(0.02);
        let mut checked = 0;
        for i in 0..400 {
            let f = i as f64;
            let q = Vec3::new(
                0.06 * (f * 0.7).sin(),
                0.06 * (f * 1.3).cos(),
                0.12 * (f * 0.9).sin().abs(),
            );
            let (_, d2) = exact.nearest(&q);
            match fast.nearest_within_band(&q, 0.02) {
                // Half a cell diagonal of slack (2.5 mm cells).
                Some((_, f2)) => {
                    assert!(f2.sqrt() <= d2.sqrt() + 0.0022 && f2 >= d2 - 1e-15);
                    checked += 1;
                }
                None => assert!(d2.sqrt() > 0.02 - 0.0022),
            }
        }
        assert!(checked > 50);
    }

    #[test]
    fn nearest_within_is_the_same_with_and_without_the_band_grid() {
        // The grid's shortcut for far queries must not change a single answer: same point,
        // same squared distance, bit for bit, for radii up to the band and beyond it.
        use rand::{Rng, SeedableRng};
        let pts: Vec<[f64; 3]> = wavy_points(900)
            .iter()
            .map(|p| p.map(|v| 0.08 * v))
            .collect();
        let exact = ObjectCloud::new(&pts).unwrap();
        let fast = ObjectCloud::new(&pts).unwrap().with_band_grid(0.02);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut found, mut skipped) = (0, 0);
        for _ in 0..20_000 {
            let q = Vec3::new(
                rng.random_range(-0.15..0.15),
                rng.random_range(-0.15..0.15),
                rng.random_range(-0.1..0.2),
            );
            for radius in [0.004, 0.02, 0.05] {
                let a = exact.nearest_within(&q, radius);
                let b = fast.nearest_within(&q, radius);
                assert_eq!(
                    a.map(|(p, d)| (p, d.to_bits())),
                    b.map(|(p, d)| (p, d.to_bits()))
                );
                found += a.is_some() as usize;
            }
            let g = fast.grid.as_ref().unwrap();
            if g.surely_beyond_band(&q) {
                assert!(exact.nearest(&q).1.sqrt() > 0.02);
                skipped += 1;
            }
        }
        // Both kinds of query occur, so the test exercises the shortcut and the search.
        assert!(
            found > 1000 && skipped > 1000,
            "{found} found, {skipped} skipped"
        );
    }

    #[test]
    fn empty_and_nan_are_rejected() {
        assert!(ObjectCloud::new(&[]).is_err());
        assert!(ObjectCloud::new(&[[0.0, f64::NAN, 0.0]]).is_err());
        assert!(voxel_downsample(&[[0.0; 3]], 0.0).is_err());
    }

    #[test]
    fn downsampling_keeps_one_point_per_voxel() {
        let pts = vec![
            [0.001, 0.001, 0.001],
            [0.002, 0.002, 0.002],
            [0.5, 0.5, 0.5],
        ];
        let out = voxel_downsample(&pts, 0.01).unwrap();
        assert_eq!(out.len(), 2);
        assert!((out[0][0] - 0.0015).abs() < 1e-12);
    }
}
