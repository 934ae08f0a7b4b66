//! Occlusion from a single viewpoint: the space behind the observed surface is unknown and may
//! be solid, so the gripper must not enter it.
//!
//! A partial cloud shows only the surface that faces the camera. A gripper that pinches that
//! visible shell puts one finger inside the real object. With the viewpoint known, the cloud
//! becomes a depth map around it (a pinhole image on the plane facing the object); a gripper point
//! farther from the viewpoint than the surface in its pixel, by more than a tolerance, is in the
//! occluded volume, up to the object's estimated depth (its width across the view): beyond that
//! the space is free, so fingers may close around the back of the object. Pixels are dilated by one so that gaps between sparse points do not leak.

use crate::error::{CoreError, Result};
use crate::pose::Vec3;

/// A depth map of the cloud as seen from the viewpoint.
pub struct Occlusion {
    viewpoint: Vec3,
    axis: Vec3,
    right: Vec3,
    up: Vec3,
    pixel: f64,
    origin: (f64, f64),
    dims: (usize, usize),
    depth: Vec<f64>,
    /// Points behind the surface by more than this are occluded, metres.
    pub tolerance: f64,
    /// Estimated depth of the object behind its observed surface, metres: its width across the
    /// view (a single view cannot tell more). Space farther behind is free, so a finger may
    /// reach around the object.
    pub thickness: f64,
}

impl Occlusion {
    /// Builds the depth map of `points_world` seen from `viewpoint`.
    ///
    /// The pixel size is twice the cloud's median angular spacing, so that each pixel of the
    /// object's image holds points.
    pub fn new(points_world: &[Vec3], viewpoint: Vec3, tolerance: f64) -> Result<Self> {
        if points_world.is_empty() || !viewpoint.iter().all(|c| c.is_finite()) {
            return Err(CoreError::invalid(
                "viewpoint must be finite and the cloud non-empty",
            ));
        }
        let centroid = points_world.iter().sum::<Vec3>() / points_world.len() as f64;
        let axis = (centroid - viewpoint)
            .try_normalize(1e-9)
            .ok_or_else(|| CoreError::invalid("viewpoint coincides with the cloud's centroid"))?;
        let helper = if axis.z.abs() < 0.9 {
            Vec3::z()
        } else {
            Vec3::x()
        };
        let right = axis.cross(&helper).normalize();
        let up = right.cross(&axis);
        let project = |p: &Vec3| -> Option<(f64, f64, f64)> {
            let d = p - viewpoint;
            let along = d.dot(&axis);
            (along > 1e-6).then(|| (d.dot(&right) / along, d.dot(&up) / along, d.norm()))
        };
        let proj: Vec<(f64, f64, f64)> = points_world.iter().filter_map(project).collect();
        if proj.len() < points_world.len() {
            return Err(CoreError::invalid("viewpoint: some cloud points lie behind it; is it the camera position in the cloud's frame?"));
        }
        let pixel = 2.0 * median_spacing(&proj).max(1e-5);
        let (mut umin, mut vmin, mut umax, mut vmax) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for (u, v, _) in &proj {
            umin = umin.min(*u);
            vmin = vmin.min(*v);
            umax = umax.max(*u);
            vmax = vmax.max(*v);
        }
        let margin = 2.0 * pixel;
        let origin = (umin - margin, vmin - margin);
        let dims = (
            ((umax - umin + 2.0 * margin) / pixel).ceil() as usize + 1,
            ((vmax - vmin + 2.0 * margin) / pixel).ceil() as usize + 1,
        );
        if dims.0.checked_mul(dims.1).is_none_or(|n| n > 16_000_000) {
            return Err(CoreError::invalid(
                "viewpoint: the cloud spans too wide an angle for a depth map",
            ));
        }
        let mut depth = vec![f64::INFINITY; dims.0 * dims.1];
        for (u, v, r) in &proj {
            let (i, j) = (
                ((u - origin.0) / pixel) as usize,
                ((v - origin.1) / pixel) as usize,
            );
            for jj in j.saturating_sub(1)..=(j + 1).min(dims.1 - 1) {
                for ii in i.saturating_sub(1)..=(i + 1).min(dims.0 - 1) {
                    let cell = &mut depth[ii + dims.0 * jj];
                    *cell = cell.min(*r);
                }
            }
        }
        let mut ranges: Vec<f64> = proj.iter().map(|p| p.2).collect();
        let mid = ranges.len() / 2;
        let median_range = *ranges.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1;
        let thickness = (umax - umin) * median_range;
        Ok(Self {
            viewpoint,
            axis,
            right,
            up,
            pixel,
            origin,
            dims,
            depth,
            tolerance,
            thickness,
        })
    }

    /// How far `p_world` lies behind the observed surface in its pixel (negative in front), or
    /// `None` where the view saw nothing.
    pub fn depth_behind_surface(&self, p_world: &Vec3) -> Option<f64> {
        let d = p_world - self.viewpoint;
        let along = d.dot(&self.axis);
        if along <= 1e-6 {
            return None;
        }
        let (u, v) = (d.dot(&self.right) / along, d.dot(&self.up) / along);
        let (fi, fj) = (
            (u - self.origin.0) / self.pixel,
            (v - self.origin.1) / self.pixel,
        );
        if fi < 0.0 || fj < 0.0 || fi >= self.dims.0 as f64 || fj >= self.dims.1 as f64 {
            return None;
        }
        let surface = self.depth[fi as usize + self.dims.0 * fj as usize];
        surface.is_finite().then(|| d.norm() - surface)
    }

    /// How far `p_world` lies inside the occluded slab (behind the observed surface, less than
    /// the object's estimated depth) beyond the tolerance (≤ 0: not occluded), and the unit
    /// direction in which that depth grows.
    #[inline]
    pub fn behind(&self, p_world: &Vec3) -> (f64, Vec3) {
        let Some(behind) = self.depth_behind_surface(p_world) else {
            return (f64::NEG_INFINITY, Vec3::zeros());
        };
        let d = p_world - self.viewpoint;
        let r = d.norm();
        if behind > self.thickness {
            // Beyond the object's estimated depth the space is free again.
            return (f64::NEG_INFINITY, Vec3::zeros());
        }
        // Depth to the nearer face of the occluded slab, and the way out through it.
        if behind < 0.5 * self.thickness {
            (behind - self.tolerance, d / r)
        } else {
            (self.thickness - behind - self.tolerance, -d / r)
        }
    }
}

/// Median angular distance (in the image plane) from a sample of points to their nearest other
/// point.
fn median_spacing(proj: &[(f64, f64, f64)]) -> f64 {
    let step = (proj.len() / 200).max(1);
    let mut d: Vec<f64> = proj
        .iter()
        .step_by(step)
        .map(|a| {
            proj.iter()
                .map(|b| (a.0 - b.0).powi(2) + (a.1 - b.1).powi(2))
                .filter(|&x| x > 0.0)
                .fold(f64::INFINITY, f64::min)
                .sqrt()
        })
        .filter(|x| x.is_finite())
        .collect();
    if d.is_empty() {
        return 1e-3;
    }
    let mid = d.len() / 2;
    *d.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn space_behind_a_wall_is_occluded() {
        // A wall at x = 0 seen from x = −0.5.
        let pts: Vec<Vec3> = (0..40)
            .flat_map(|i| {
                (0..40).map(move |j| Vec3::new(0.0, -0.05 + i as f64 * 0.0025, j as f64 * 0.0025))
            })
            .collect();
        let occ = Occlusion::new(&pts, Vec3::new(-0.5, 0.0, 0.05), 0.005).unwrap();
        assert!(occ.behind(&Vec3::new(0.02, 0.0, 0.05)).0 > 0.01);
        // The wall is 10 cm wide, so 10 cm behind it the space is free again.
        assert!(
            (occ.thickness - 0.1).abs() < 0.01,
            "thickness {}",
            occ.thickness
        );
        assert!(occ.behind(&Vec3::new(0.15, 0.0, 0.05)).0 < 0.0);
        assert!(occ.behind(&Vec3::new(-0.02, 0.0, 0.05)).0 < 0.0);
        // Beside the wall is free.
        assert!(occ.behind(&Vec3::new(0.02, 0.2, 0.05)).0 < 0.0);
        assert!(Occlusion::new(&pts, Vec3::new(0.5, 0.0, 0.05), 0.005).is_ok());
    }
}
