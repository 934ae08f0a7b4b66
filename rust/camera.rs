//! A pinhole depth camera that ray-casts a triangle mesh into a partial point cloud.
//!
//! Camera frame (OpenCV): +x right, +y down, +z forward (the viewing direction). A pixel's ray
//! has direction `((u + ½ − c_x)/f, (v + ½ − c_y)/f, 1)`, so the ray parameter of a hit is its
//! depth. Depth noise is Gaussian along the viewing axis.

use crate::error::{CoreError, Result};
use crate::pose::Vec3;
use nalgebra::{Matrix3, Matrix4};
use parry3d_f64::math::{Point, Vector};
use parry3d_f64::query::{Ray, RayCast};
use parry3d_f64::shape::TriMesh;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;

/// Intrinsics and pose of a depth camera.
#[derive(Clone, Debug)]
pub struct DepthCamera {
    /// Image size in pixels.
    pub width: usize,
    pub height: usize,
    /// Vertical field of view, radians.
    pub fov_y: f64,
    /// Camera-to-world transform (4×4, camera frame as above).
    pub cam_to_world: Matrix4<f64>,
    /// Farthest depth that is returned, metres.
    pub max_depth: f64,
}

impl DepthCamera {
    fn validate(&self) -> Result<()> {
        if self.width == 0
            || self.height == 0
            || self
                .width
                .checked_mul(self.height)
                .is_none_or(|n| n > 16_000_000)
        {
            return Err(CoreError::invalid(
                "camera width and height must be positive with at most 16 megapixels",
            ));
        }
        if !(self.fov_y > 0.0 && self.fov_y < std::f64::consts::PI) {
            return Err(CoreError::invalid("fov must be in (0°, 180°)"));
        }
        if !(self.max_depth.is_finite() && self.max_depth > 0.0) {
            return Err(CoreError::invalid("max_depth must be a positive length"));
        }
        if !self.cam_to_world.iter().all(|v| v.is_finite()) {
            return Err(CoreError::invalid("camera pose must be finite"));
        }
        let r: Matrix3<f64> = self.cam_to_world.fixed_view::<3, 3>(0, 0).into();
        if (r.transpose() * r - Matrix3::identity()).abs().max() > 1e-6 {
            return Err(CoreError::invalid(
                "camera pose rotation must be orthonormal",
            ));
        }
        Ok(())
    }
}

/// Builds a parry triangle mesh from vertices and faces, checking the indices.
pub fn triangle_mesh(vertices: &[[f64; 3]], faces: &[[u32; 3]]) -> Result<TriMesh> {
    if vertices.is_empty() || faces.is_empty() {
        return Err(CoreError::invalid(
            "mesh: vertices and faces must be non-empty",
        ));
    }
    if vertices.iter().any(|v| !v.iter().all(|c| c.is_finite())) {
        return Err(CoreError::invalid("mesh: vertices must be finite"));
    }
    if faces
        .iter()
        .flatten()
        .any(|&i| i as usize >= vertices.len())
    {
        return Err(CoreError::invalid(format!(
            "mesh: a face index is out of range 0..{}",
            vertices.len()
        )));
    }
    let pts: Vec<Point<f64>> = vertices
        .iter()
        .map(|v| Point::new(v[0], v[1], v[2]))
        .collect();
    TriMesh::new(pts, faces.to_vec()).map_err(|e| CoreError::invalid(format!("mesh: {e}")))
}

/// Renders the world points that the camera sees on `mesh` (world frame).
///
/// # Arguments
/// * `mesh` - the scene's triangles, world frame.
/// * `noise_std` - standard deviation of the depth noise, metres (0 for none).
/// * `seed` - seed of the noise; the same seed gives the same cloud on any thread count.
///
/// # Returns
/// `(n, 3)` world points, row-major over the image.
pub fn render(
    mesh: &TriMesh,
    camera: &DepthCamera,
    noise_std: f64,
    seed: u64,
) -> Result<Vec<[f64; 3]>> {
    camera.validate()?;
    if !(noise_std.is_finite() && noise_std >= 0.0) {
        return Err(CoreError::invalid(format!(
            "noise_std must be a non-negative length, got {noise_std}"
        )));
    }
    let f = 0.5 * camera.height as f64 / (0.5 * camera.fov_y).tan();
    let (cx, cy) = (0.5 * camera.width as f64, 0.5 * camera.height as f64);
    let rot: Matrix3<f64> = camera.cam_to_world.fixed_view::<3, 3>(0, 0).into();
    let origin = Vec3::new(
        camera.cam_to_world[(0, 3)],
        camera.cam_to_world[(1, 3)],
        camera.cam_to_world[(2, 3)],
    );
    let noise = Normal::new(0.0, noise_std.max(1e-300)).expect("positive std");
    let rows: Vec<Vec<[f64; 3]>> = (0..camera.height)
        .into_par_iter()
        .map(|v| {
            let mut rng =
                ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E3779B97F4A7C15) ^ v as u64);
            let mut row = Vec::new();
            for u in 0..camera.width {
                let d_cam = Vec3::new((u as f64 + 0.5 - cx) / f, (v as f64 + 0.5 - cy) / f, 1.0);
                let d = rot * d_cam;
                let ray = Ray::new(Point::from(origin), Vector::new(d.x, d.y, d.z));
                if let Some(depth) = mesh.cast_local_ray(&ray, camera.max_depth, true) {
                    let depth = if noise_std > 0.0 {
                        depth + noise.sample(&mut rng)
                    } else {
                        depth
                    };
                    let p = origin + d * depth;
                    row.push([p.x, p.y, p.z]);
                }
            }
            row
        })
        .collect();
    Ok(rows.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A camera at (−0.5, 0, 0.05) looking along +x (world) with image y down = world −z.
    fn side_camera() -> DepthCamera {
        #[rustfmt::skip]
        let m = Matrix4::new(
            0.0, 0.0, 1.0, -0.5,
            -1.0, 0.0, 0.0, 0.0,
            0.0, -1.0, 0.0, 0.05,
            0.0, 0.0, 0.0, 1.0,
        );
        DepthCamera {
            width: 64,
            height: 48,
            fov_y: 0.8,
            cam_to_world: m,
            max_depth: 3.0,
        }
    }

    fn cube(h: f64) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
        let v = vec![
            [-h, -h, 0.0],
            [h, -h, 0.0],
            [h, h, 0.0],
            [-h, h, 0.0],
            [-h, -h, 2.0 * h],
            [h, -h, 2.0 * h],
            [h, h, 2.0 * h],
            [-h, h, 2.0 * h],
        ];
        let f = vec![
            [0, 2, 1],
            [0, 3, 2],
            [4, 5, 6],
            [4, 6, 7],
            [0, 1, 5],
            [0, 5, 4],
            [1, 2, 6],
            [1, 6, 5],
            [2, 3, 7],
            [2, 7, 6],
            [3, 0, 4],
            [3, 4, 7],
        ];
        (v, f)
    }

    #[test]
    fn sees_only_the_front_face() {
        let (v, f) = cube(0.05);
        let mesh = triangle_mesh(&v, &f).unwrap();
        let pts = render(&mesh, &side_camera(), 0.0, 0).unwrap();
        assert!(!pts.is_empty());
        for p in &pts {
            assert!(
                (p[0] + 0.05).abs() < 1e-9,
                "point off the front face: {p:?}"
            );
        }
    }

    #[test]
    fn noise_is_seeded() {
        let (v, f) = cube(0.05);
        let mesh = triangle_mesh(&v, &f).unwrap();
        let a = render(&mesh, &side_camera(), 0.001, 5).unwrap();
        let b = render(&mesh, &side_camera(), 0.001, 5).unwrap();
        assert_eq!(a, b);
        assert!(triangle_mesh(&v, &[[0, 1, 99]]).is_err());
    }
}
