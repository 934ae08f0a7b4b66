//! The gripper: its description file, inner surface S, preshapes and solid parts.
//!
//! A parallel-jaw gripper is described by a JSON data file (`steingrasp.gripper/1`, written by
//! `scripts/build_gripper_assets.py`): convex solid parts in the hand frame at the closed
//! position, each with a `closing_sign` (+1 moves with the finger on +y, −1 with the one on −y,
//! 0 fixed), the inner-surface points with the same signs, the preshape openings and the TCP.
//! A preshape of opening `w` moves a part of sign `s` by `s (w − closed_gap)/2` along the
//! closing axis. Adding a gripper is adding such a file.

use crate::error::{CoreError, Result};
use crate::pose::Vec3;
use crate::sdf::SdfGrid;
use parry3d_f64::math::Point;
use parry3d_f64::shape::ConvexPolyhedron;
use serde::Deserialize;
use std::io::{Read, Write};
use std::path::Path;

const FORMAT: &str = "steingrasp.gripper/1";
const CACHE_MAGIC: &[u8; 8] = b"SGSDF001";
/// Most lattice points of one preshape's grid (4 bytes each).
const MAX_SDF_CELLS: usize = 8_000_000;

#[derive(Deserialize)]
struct PartFile {
    name: String,
    closing_sign: i32,
    vertices: Vec<[f64; 3]>,
}

#[derive(Deserialize)]
struct InnerSurfaceFile {
    points: Vec<[f64; 3]>,
    closing_sign: Vec<i32>,
}

#[derive(Deserialize)]
struct SdfFile {
    resolution: f64,
    padding: f64,
}

#[derive(Deserialize)]
struct GripperFile {
    format: String,
    name: String,
    closing_axis: [f64; 3],
    tcp: [f64; 3],
    closed_gap: f64,
    max_width: f64,
    preshapes: Vec<f64>,
    parts: Vec<PartFile>,
    inner_surface: InnerSurfaceFile,
    sdf: SdfFile,
}

/// One finger opening: its inner surface, solid parts and signed-distance grid.
pub struct Preshape {
    /// Gap between the finger pads, metres.
    pub width: f64,
    /// The inner-surface cloud S at this opening, hand frame.
    pub inner_surface: Vec<Vec3>,
    /// The `closing_sign` of each inner-surface point: +1 / −1 on the two pads, 0 on the palm.
    pub inner_sign: Vec<i32>,
    /// Vertices of all solid parts at this opening, hand frame (for the table check).
    pub hull_vertices: Vec<Vec3>,
    /// The solid parts at this opening (parry shapes, hand frame).
    pub parts: Vec<ConvexPolyhedron>,
    /// Signed distance of the solid parts, hand frame.
    pub sdf: SdfGrid,
    /// Margin of the grid around the parts, metres: points outside the grid are at least this far.
    pub sdf_padding: f64,
    /// The closing region between the pads, an axis-aligned box `(lo, hi)` in the hand frame:
    /// the pads' extent across and along the approach, the gap between them along the closing
    /// axis. An object point in it is held when the fingers close.
    pub closing_box: (Vec3, Vec3),
}

/// A parallel-jaw gripper with its preshapes.
pub struct Gripper {
    /// Name from the description file.
    pub name: String,
    /// Tool centre point (between the pads), hand frame.
    pub tcp: Vec3,
    /// Unit axis along which the fingers close, hand frame.
    pub closing_axis: Vec3,
    /// The largest opening, metres.
    pub max_width: f64,
    /// The preshapes, in the order of the description file.
    pub preshapes: Vec<Preshape>,
    /// Whether the grids came from the cache file.
    pub sdf_from_cache: bool,
}

fn format_error(path: &Path, message: impl Into<String>) -> CoreError {
    CoreError::Format {
        path: path.display().to_string(),
        message: message.into(),
    }
}

/// FNV-1a hash: identifies the description that a cache file was built from.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf29ce484222325u64, |h, b| {
        (h ^ *b as u64).wrapping_mul(0x100000001b3)
    })
}

impl GripperFile {
    /// Checks the description (format, closing axis, pads, preshapes, inner surface, parts, SDF
    /// settings) and returns the closing axis, a unit coordinate axis of the hand frame.
    fn validated_axis(&self, path: &Path) -> Result<Vec3> {
        if self.format != FORMAT {
            return Err(format_error(
                path,
                format!("format is {:?}, expected {FORMAT:?}", self.format),
            ));
        }
        let axis = Vec3::from(self.closing_axis);
        if !(0..3).any(|k| (axis[k].abs() - 1.0).abs() < 1e-9) || (axis.norm() - 1.0).abs() > 1e-9 {
            // The closing region is an axis-aligned box in the hand frame.
            return Err(format_error(
                path,
                "closing_axis must be a coordinate axis of the hand frame, e.g. [0, 1, 0]",
            ));
        }
        if !self.inner_surface.closing_sign.iter().any(|s| *s != 0) {
            return Err(format_error(
                path,
                "inner_surface needs points on the finger pads (closing_sign ±1)",
            ));
        }
        if self.preshapes.is_empty()
            || self
                .preshapes
                .iter()
                .any(|w| !(w.is_finite() && *w >= 0.0 && *w <= self.max_width + 1e-9))
        {
            return Err(format_error(
                path,
                "preshapes must be non-empty openings in [0, max_width]",
            ));
        }
        if self.inner_surface.points.len() != self.inner_surface.closing_sign.len()
            || self.inner_surface.points.is_empty()
        {
            return Err(format_error(
                path,
                "inner_surface: points and closing_sign must have the same non-zero length",
            ));
        }
        if self.parts.is_empty() || !(self.sdf.resolution > 0.0 && self.sdf.padding >= 0.0) {
            return Err(format_error(
                path,
                "parts must be non-empty and sdf.resolution positive",
            ));
        }
        Ok(axis)
    }

    /// Shift, hand frame, of the points of closing sign `sign` at opening `width`: the pads
    /// move by `±(width − closed_gap)/2` along the closing `axis`.
    fn shift(&self, axis: &Vec3, width: f64, sign: i32) -> Vec3 {
        axis * (sign as f64 * (width - self.closed_gap) * 0.5)
    }

    /// The preshape of opening `width` (hand frame), its SDF grid still empty.
    fn preshape(&self, width: f64, axis: &Vec3, path: &Path) -> Result<Preshape> {
        let (inner_surface, inner_sign): (Vec<Vec3>, Vec<i32>) = self
            .inner_surface
            .points
            .iter()
            .zip(&self.inner_surface.closing_sign)
            // Palm points outside the gap would lie under the fingers.
            .filter(|(p, s)| **s != 0 || Vec3::from(**p).dot(axis).abs() < width * 0.5)
            .map(|(p, s)| (Vec3::from(*p) + self.shift(axis, width, *s), *s))
            .unzip();
        let (parts, hull_vertices) = self.solid_parts(width, axis, path)?;
        Ok(Preshape {
            width,
            inner_surface,
            inner_sign,
            hull_vertices,
            parts,
            sdf_padding: self.sdf.padding,
            closing_box: closing_box(&self.inner_surface, axis, width),
            sdf: SdfGrid::from_values(Vec3::zeros(), self.sdf.resolution, [2, 2, 2], Vec::new()),
        })
    }

    /// The solid parts at opening `width` as convex hulls (hand frame), and all their hull
    /// vertices `(n, 3)`.
    fn solid_parts(
        &self,
        width: f64,
        axis: &Vec3,
        path: &Path,
    ) -> Result<(Vec<ConvexPolyhedron>, Vec<Vec3>)> {
        let mut parts = Vec::new();
        let mut hull_vertices = Vec::new();
        for part in &self.parts {
            let pts: Vec<Point<f64>> = part
                .vertices
                .iter()
                .map(|v| Point::from(Vec3::from(*v) + self.shift(axis, width, part.closing_sign)))
                .collect();
            let shape = ConvexPolyhedron::from_convex_hull(&pts).ok_or_else(|| {
                format_error(
                    path,
                    format!(
                        "part {:?}: its vertices do not span a convex solid",
                        part.name
                    ),
                )
            })?;
            hull_vertices.extend(shape.points().iter().map(|p| p.coords));
            parts.push(shape);
        }
        Ok((parts, hull_vertices))
    }
}

impl Gripper {
    /// Loads a gripper description; the SDF grids come from `cache_path` when it holds grids of
    /// this very description, otherwise they are built (and written there when `cache_path` is
    /// given and writable).
    pub fn from_file(path: &Path, cache_path: Option<&Path>) -> Result<Self> {
        let text = std::fs::read(path).map_err(|e| CoreError::io(path, &e))?;
        let file: GripperFile = serde_json::from_slice(&text)
            .map_err(|e| format_error(path, format!("not a valid gripper description: {e}")))?;
        let key = fnv1a(&text);
        let mut gripper = Self::from_description(file, path)?;
        let cached = cache_path.and_then(|c| read_cache(c, key, &gripper).ok());
        match cached {
            Some(grids) => {
                for (p, g) in gripper.preshapes.iter_mut().zip(grids) {
                    p.sdf = g;
                }
                gripper.sdf_from_cache = true;
            }
            None => {
                gripper.build_grids();
                if let Some(c) = cache_path {
                    // A cache that cannot be written only costs time on the next load.
                    let _ = write_cache(c, key, &gripper);
                }
            }
        }
        Ok(gripper)
    }

    /// The gripper of a parsed description `file`, its grids empty (only their lattice set).
    fn from_description(file: GripperFile, path: &Path) -> Result<Self> {
        let axis = file.validated_axis(path)?;
        let preshapes = file
            .preshapes
            .iter()
            .map(|&width| file.preshape(width, &axis, path))
            .collect::<Result<Vec<_>>>()?;
        let mut g = Self {
            name: file.name,
            tcp: Vec3::from(file.tcp),
            closing_axis: axis,
            max_width: file.max_width,
            preshapes,
            sdf_from_cache: false,
        };
        g.set_grid_bounds(file.sdf.resolution, file.sdf.padding, path)?;
        Ok(g)
    }

    /// Records, in each preshape's (empty) grid, the lattice that [`Self::build_grids`] fills.
    fn set_grid_bounds(&mut self, resolution: f64, padding: f64, path: &Path) -> Result<()> {
        for p in &mut self.preshapes {
            let mut lo = Vec3::repeat(f64::INFINITY);
            let mut hi = Vec3::repeat(f64::NEG_INFINITY);
            for v in &p.hull_vertices {
                lo = lo.inf(v);
                hi = hi.sup(v);
            }
            lo -= Vec3::repeat(padding);
            hi += Vec3::repeat(padding);
            let cells = (0..3)
                .map(|k| ((hi[k] - lo[k]) / resolution).ceil() + 1.0)
                .product::<f64>();
            if !(cells <= MAX_SDF_CELLS as f64) {
                return Err(format_error(path, format!("sdf: a grid of {cells:.0} cells exceeds {MAX_SDF_CELLS}; raise sdf.resolution")));
            }
            let dims = crate::sdf::lattice_dims(lo, hi, resolution);
            p.sdf = SdfGrid::from_values(lo, resolution, dims, Vec::new());
        }
        Ok(())
    }

    /// Builds every preshape's grid from its parts (rayon inside each grid).
    pub fn build_grids(&mut self) {
        for p in &mut self.preshapes {
            // The lattice recorded by set_grid_bounds, not one recomputed from its corners:
            // rounding could add a point and the cache would never match.
            p.sdf = SdfGrid::build_lattice(&p.parts, p.sdf.origin, p.sdf.resolution, p.sdf.dims);
        }
    }

    /// The preshape openings, metres.
    pub fn widths(&self) -> Vec<f64> {
        self.preshapes.iter().map(|p| p.width).collect()
    }

    /// The preshape of index `i`, or an error naming the valid range.
    pub fn preshape(&self, i: usize) -> Result<&Preshape> {
        self.preshapes.get(i).ok_or_else(|| {
            CoreError::invalid(format!(
                "preshape index {i} out of range 0..{}",
                self.preshapes.len()
            ))
        })
    }
}

/// The box between the pads at opening `width` (see [`Preshape::closing_box`]).
fn closing_box(surface: &InnerSurfaceFile, axis: &Vec3, width: f64) -> (Vec3, Vec3) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for (p, s) in surface.points.iter().zip(&surface.closing_sign) {
        if *s != 0 {
            lo = lo.inf(&Vec3::from(*p));
            hi = hi.sup(&Vec3::from(*p));
        }
    }
    // Along the closing axis the box is the gap itself.
    for k in 0..3 {
        if axis[k].abs() > 0.5 {
            lo[k] = -0.5 * width;
            hi[k] = 0.5 * width;
        }
    }
    (lo, hi)
}

fn read_cache(path: &Path, key: u64, gripper: &Gripper) -> std::io::Result<Vec<SdfGrid>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)?.read_to_end(&mut bytes)?;
    let bad = || std::io::Error::new(std::io::ErrorKind::InvalidData, "stale or corrupt cache");
    if bytes.len() < 20
        || &bytes[..8] != CACHE_MAGIC
        || u64::from_le_bytes(bytes[8..16].try_into().unwrap()) != key
    {
        return Err(bad());
    }
    let mut at = 16usize;
    let mut take = |n: usize| -> std::io::Result<&[u8]> {
        let s = bytes.get(at..at + n).ok_or_else(bad)?;
        at += n;
        Ok(s)
    };
    let count = u32::from_le_bytes(take(4)?.try_into().unwrap()) as usize;
    if count != gripper.preshapes.len() {
        return Err(bad());
    }
    let mut grids = Vec::with_capacity(count);
    for p in &gripper.preshapes {
        let n = p.sdf.dims.iter().product::<usize>();
        let stored = u64::from_le_bytes(take(8)?.try_into().unwrap()) as usize;
        if stored != n {
            return Err(bad());
        }
        let raw = take(4 * n)?;
        let values: Vec<f32> = raw
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
            .collect();
        if values.iter().any(|v| !v.is_finite()) {
            return Err(bad());
        }
        grids.push(SdfGrid::from_values(
            p.sdf.origin,
            p.sdf.resolution,
            p.sdf.dims,
            values,
        ));
    }
    Ok(grids)
}

fn write_cache(path: &Path, key: u64, gripper: &Gripper) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        f.write_all(CACHE_MAGIC)?;
        f.write_all(&key.to_le_bytes())?;
        f.write_all(&(gripper.preshapes.len() as u32).to_le_bytes())?;
        for p in &gripper.preshapes {
            f.write_all(&(p.sdf.values.len() as u64).to_le_bytes())?;
            for v in &p.sdf.values {
                f.write_all(&v.to_le_bytes())?;
            }
        }
        f.flush()?;
    }
    // Rename so a concurrent reader never sees half a file.
    std::fs::rename(&tmp, path)
}
