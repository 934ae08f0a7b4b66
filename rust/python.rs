//! Python bindings (`steingrasp._core`): argument checks, the GIL released around batch work, and
//! the one place where core errors become Python exceptions. A Rust panic is caught here and
//! raised as `RuntimeError`; it never unwinds into Python.

use crate::camera::{render, triangle_mesh, DepthCamera};
use crate::cloud::{voxel_downsample, ObjectCloud};
use crate::collision::{clearances, collision_penalty};
use crate::error::CoreError;
use crate::gripper::Gripper;
use crate::icp::{matching_error, MatchParams};
use crate::planner::{Grasp, SteinIcp};
use crate::pose::{normalize, State, Vec3};
use crate::svgd::{annealing, direction, median_bandwidth, Kernel};
use nalgebra::Matrix4;
use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{
    PyFileNotFoundError, PyOSError, PyPermissionError, PyRuntimeError, PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

mod ebm;
mod params;

use params::plan_params;

/// A `(values (n,), gradients (n, k))` pair of arrays.
type ValuesAndGradients<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

impl From<CoreError> for PyErr {
    fn from(e: CoreError) -> PyErr {
        match &e {
            CoreError::InvalidInput(_) | CoreError::Format { .. } => {
                PyValueError::new_err(e.to_string())
            }
            CoreError::Io { kind, .. } => match kind {
                std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(e.to_string()),
                std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(e.to_string()),
                _ => PyOSError::new_err(e.to_string()),
            },
            CoreError::Internal(_) => PyRuntimeError::new_err(e.to_string()),
        }
    }
}

/// A dedicated rayon pool of `threads` threads, or `None` for rayon's global pool.
fn thread_pool(threads: Option<i64>) -> PyResult<Option<Arc<rayon::ThreadPool>>> {
    match threads {
        None => Ok(None),
        Some(n) if !(1..=1024).contains(&n) => Err(PyValueError::new_err(format!(
            "threads must be in 1..=1024, got {n}"
        ))),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n as usize)
            .build()
            .map(|p| Some(Arc::new(p)))
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start {n} threads: {e}"))),
    }
}

/// Runs `f` without the GIL, in `pool` when given, turning panics into RuntimeError.
fn run_detached<T: Send>(
    py: Python<'_>,
    pool: Option<&rayon::ThreadPool>,
    f: impl FnOnce() -> crate::Result<T> + Send,
) -> PyResult<T> {
    let out = py.detach(move || {
        catch_unwind(AssertUnwindSafe(|| match pool {
            Some(p) => p.install(f),
            None => f(),
        }))
    });
    match out {
        Ok(r) => r.map_err(PyErr::from),
        Err(_) => Err(PyRuntimeError::new_err("internal error in steingrasp's core (a Rust panic); please report it with the input that caused it")),
    }
}

/// Converts any array-like to a C-contiguous 2-D float64 array, or a ValueError naming it.
fn array2<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<PyReadonlyArray2<'py, f64>> {
    let py = obj.py();
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", "float64")?;
    let arr = py
        .import("numpy")?
        .call_method("ascontiguousarray", (obj,), Some(&kwargs))
        .map_err(|e| PyValueError::new_err(format!("{name} must be a numeric array: {e}")))?;
    let ndim: usize = arr.getattr("ndim")?.extract()?;
    if ndim != 2 {
        let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
        return Err(PyValueError::new_err(format!(
            "{name} must be a 2-D array, got shape {shape:?}"
        )));
    }
    arr.extract::<PyReadonlyArray2<'py, f64>>()
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
}

/// A preshape index from Python (negative or out of range is a ValueError).
/// Rows of a `(J, 7)` array-like as states, or a ValueError naming the argument.
fn rows7(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<State>> {
    let a = array2(obj, name)?;
    let v = a.as_array();
    if v.ncols() != 7 {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (m, 7) = (tx, ty, tz, qw, qx, qy, qz), got {:?}",
            v.shape()
        )));
    }
    Ok(v.rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5], r[6]])
        .collect())
}

fn preshape_arg(g: &Gripper, index: i64) -> PyResult<usize> {
    if index < 0 || index as usize >= g.preshapes.len() {
        return Err(PyValueError::new_err(format!(
            "preshape index {index} out of range 0..{}",
            g.preshapes.len()
        )));
    }
    Ok(index as usize)
}

/// Preshape indices from Python; a negative one is an error.
fn preshape_list(v: Option<Vec<i64>>) -> crate::Result<Option<Vec<usize>>> {
    v.map(|v| {
        v.into_iter()
            .map(|i| {
                usize::try_from(i)
                    .map_err(|_| CoreError::invalid(format!("preshape index {i} is negative")))
            })
            .collect()
    })
    .transpose()
}

/// Checks that a float argument is finite (and positive when asked).
fn finite_arg(v: f64, name: &str, positive: bool) -> PyResult<f64> {
    if !v.is_finite() || (positive && v <= 0.0) {
        let what = if positive {
            "a positive finite number"
        } else {
            "finite"
        };
        return Err(PyValueError::new_err(format!(
            "{name} must be {what}, got {v}"
        )));
    }
    Ok(v)
}

/// Reads an `(n, 3)` float64 array into points, checking the shape and finiteness.
fn points_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<[f64; 3]>> {
    let a = array2(obj, name)?;
    let v = a.as_array();
    if v.ncols() != 3 {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (n, 3), got {:?}",
            v.shape()
        )));
    }
    let pts: Vec<[f64; 3]> = v.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    crate::cloud::check_points(&pts, name)?;
    Ok(pts)
}

/// Reads an `(m, 7)` array of poses `(t, q)`; quaternions must be non-zero and are normalised.
fn states_arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<State>> {
    let mut out = rows7(obj, name)?;
    for (i, r) in out.iter_mut().enumerate() {
        if !r.iter().all(|x| x.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "{name}: row {i} is not finite"
            )));
        }
        let qn = (r[3] * r[3] + r[4] * r[4] + r[5] * r[5] + r[6] * r[6]).sqrt();
        if qn < 1e-9 {
            return Err(PyValueError::new_err(format!(
                "{name}: row {i} has a zero quaternion"
            )));
        }
        let q = normalize(&[r[3], r[4], r[5], r[6]]);
        r[3..7].copy_from_slice(&q);
    }
    Ok(out)
}

fn states_to_array(states: &[State]) -> Array2<f64> {
    Array2::from_shape_fn((states.len(), 7), |(i, k)| states[i][k])
}

fn vecs_to_array(points: &[Vec3]) -> Array2<f64> {
    Array2::from_shape_fn((points.len(), 3), |(i, k)| points[i][k])
}

/// A parallel-jaw gripper loaded from its description file (`gripper.json`).
#[pyclass(name = "Gripper", module = "steingrasp._core", frozen)]
struct PyGripper {
    inner: Arc<Gripper>,
    path: PathBuf,
}

#[pymethods]
impl PyGripper {
    #[new]
    #[pyo3(signature = (path, cache_path=None))]
    fn new(py: Python<'_>, path: PathBuf, cache_path: Option<PathBuf>) -> PyResult<Self> {
        let p = path.clone();
        let g = run_detached(py, None, move || {
            Gripper::from_file(&p, cache_path.as_deref())
        })?;
        Ok(Self {
            inner: Arc::new(g),
            path,
        })
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    #[getter]
    fn widths(&self) -> Vec<f64> {
        self.inner.widths()
    }

    #[getter]
    fn tcp(&self) -> [f64; 3] {
        self.inner.tcp.into()
    }

    #[getter]
    fn closing_axis(&self) -> [f64; 3] {
        self.inner.closing_axis.into()
    }

    #[getter]
    fn max_width(&self) -> f64 {
        self.inner.max_width
    }

    #[getter]
    fn sdf_from_cache(&self) -> bool {
        self.inner.sdf_from_cache
    }

    /// The inner-surface cloud S at preshape `preshape`, `(n, 3)`, hand frame.
    fn inner_surface<'py>(
        &self,
        py: Python<'py>,
        preshape: i64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(vecs_to_array(
            &self
                .inner
                .preshape(preshape_arg(&self.inner, preshape)?)?
                .inner_surface,
        )
        .into_pyarray(py))
    }

    /// Vertices of the solid parts' convex hulls at preshape `preshape`, `(n, 3)`, hand frame.
    fn hull_vertices<'py>(
        &self,
        py: Python<'py>,
        preshape: i64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(vecs_to_array(
            &self
                .inner
                .preshape(preshape_arg(&self.inner, preshape)?)?
                .hull_vertices,
        )
        .into_pyarray(py))
    }

    /// Signed distance (negative inside) and its gradient at hand-frame points, from the grid.
    fn signed_distance<'py>(
        &self,
        py: Python<'py>,
        points_local: Bound<'py, PyAny>,
        preshape: i64,
    ) -> PyResult<ValuesAndGradients<'py>> {
        let pts = points_arg(&points_local, "points_local")?;
        let pre = self.inner.preshape(preshape_arg(&self.inner, preshape)?)?;
        let (d, g): (Vec<f64>, Vec<Vec3>) =
            pts.iter().map(|p| pre.sdf.query(&Vec3::from(*p))).unzip();
        Ok((
            Array1::from(d).into_pyarray(py),
            vecs_to_array(&g).into_pyarray(py),
        ))
    }

    /// Exact signed distance to the parry convex parts (slow; for checks of the grid).
    fn exact_signed_distance<'py>(
        &self,
        py: Python<'py>,
        points_local: Bound<'py, PyAny>,
        preshape: i64,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pts = points_arg(&points_local, "points_local")?;
        let pre = self.inner.preshape(preshape_arg(&self.inner, preshape)?)?;
        let d: Vec<f64> = pts
            .iter()
            .map(|p| crate::sdf::signed_distance_to_parts(&pre.parts, &Vec3::from(*p)))
            .collect();
        Ok(Array1::from(d).into_pyarray(py))
    }

    fn __repr__(&self) -> String {
        format!(
            "Gripper(name={:?}, preshapes={:?})",
            self.inner.name,
            self.inner.widths()
        )
    }
}

fn grasps_to_dict<'py>(py: Python<'py>, grasps: &[Grasp]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let poses: Vec<State> = grasps.iter().map(|g| g.pose).collect();
    d.set_item("poses", states_to_array(&poses).into_pyarray(py))?;
    let float = |f: fn(&Grasp) -> f64| grasps.iter().map(f).collect::<Vec<_>>();
    let int = |f: fn(&Grasp) -> i64| grasps.iter().map(f).collect::<Vec<_>>();
    d.set_item("preshape", int(|g| g.preshape as i64).into_pyarray(py))?;
    d.set_item("width", float(|g| g.width).into_pyarray(py))?;
    d.set_item(
        "matching_error",
        float(|g| g.matching_error).into_pyarray(py),
    )?;
    d.set_item(
        "object_clearance",
        float(|g| g.object_clearance).into_pyarray(py),
    )?;
    d.set_item(
        "table_clearance",
        float(|g| g.table_clearance).into_pyarray(py),
    )?;
    d.set_item(
        "occluded_depth",
        float(|g| g.occluded_depth).into_pyarray(py),
    )?;
    d.set_item("tcp_depth", float(|g| g.tcp_depth).into_pyarray(py))?;
    d.set_item(
        "points_in_grasp",
        int(|g| g.points_in_grasp as i64).into_pyarray(py),
    )?;
    d.set_item(
        "points_on_line",
        int(|g| g.points_on_line as i64).into_pyarray(py),
    )?;
    d.set_item("group", int(|g| g.group as i64).into_pyarray(py))?;
    let free: Vec<bool> = grasps.iter().map(|g| g.collision_free).collect();
    d.set_item("collision_free", free.into_pyarray(py))?;
    let pads = Array2::from_shape_fn((grasps.len(), 2), |(i, k)| {
        let c = grasps[i].pad_contacts;
        (if k == 0 { c.0 } else { c.1 }) as i64
    });
    d.set_item("pad_contacts", pads.into_pyarray(py))?;
    let holds: Vec<bool> = grasps.iter().map(|g| g.holds).collect();
    d.set_item("holds", holds.into_pyarray(py))?;
    Ok(d)
}

fn centroid_arg(c: Option<[f64; 3]>) -> Option<Vec3> {
    c.map(Vec3::from)
}

/// The particle state of a Stein ICP run, kept in Rust between iterations.
#[pyclass(name = "SteinIcp", module = "steingrasp._core")]
struct PySteinIcp {
    inner: Arc<Mutex<SteinIcp>>,
    pool: Option<Arc<rayon::ThreadPool>>,
}

const POISONED: &str = "planner state is unusable after an earlier internal error; build a new one";

impl PySteinIcp {
    /// Runs `f` on the planner state without the GIL, in this run's thread pool.
    fn with_state<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut SteinIcp) -> crate::Result<T> + Send,
    ) -> PyResult<T> {
        let inner = self.inner.clone();
        run_detached(py, self.pool.as_deref(), move || {
            let mut s = inner
                .lock()
                .map_err(|_| CoreError::Internal(POISONED.into()))?;
            f(&mut s)
        })
    }

    /// The planner state, for quick reads under the GIL.
    fn state(&self) -> PyResult<std::sync::MutexGuard<'_, SteinIcp>> {
        self.inner
            .lock()
            .map_err(|_| PyRuntimeError::new_err(POISONED))
    }
}

#[pymethods]
impl PySteinIcp {
    #[new]
    #[pyo3(signature = (cloud, gripper, preshapes, table_z=None, centroid=None, params=None, threads=None, viewpoint=None, occlusion_tolerance=0.01))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        cloud: Bound<'_, PyAny>,
        gripper: &PyGripper,
        preshapes: Vec<usize>,
        table_z: Option<f64>,
        centroid: Option<[f64; 3]>,
        params: Option<&Bound<'_, PyDict>>,
        threads: Option<i64>,
        viewpoint: Option<[f64; 3]>,
        occlusion_tolerance: f64,
    ) -> PyResult<Self> {
        let pts = points_arg(&cloud, "cloud")?;
        let p = plan_params(params)?;
        let g = gripper.inner.clone();
        let pool = thread_pool(threads)?;
        let run = run_detached(py, pool.as_deref(), move || {
            let c = Arc::new(ObjectCloud::new(&pts)?.with_band_grid(p.matching.cutoff));
            let run = SteinIcp::new(c, g, preshapes, table_z, centroid_arg(centroid), p)?;
            match viewpoint {
                Some(v) => run.with_viewpoint(Vec3::from(v), occlusion_tolerance),
                None => Ok(run),
            }
        })?;
        Ok(Self {
            inner: Arc::new(Mutex::new(run)),
            pool,
        })
    }

    /// One SVGD iteration; `extra_score` `(J, 7)` is added to ∇log p of each particle.
    #[pyo3(signature = (extra_score=None))]
    fn step(&self, py: Python<'_>, extra_score: Option<Bound<'_, PyAny>>) -> PyResult<()> {
        let extra = match extra_score {
            None => None,
            Some(a) => Some(rows7(&a, "extra_score")?),
        };
        self.with_state(py, move |s| s.step(extra.as_deref()))
    }

    /// One hybrid Stein iteration with the energy gradient `(J, 7)` of each particle (dE/dθ).
    fn step_hybrid(&self, py: Python<'_>, energy_grad: Bound<'_, PyAny>) -> PyResult<()> {
        let grad = rows7(&energy_grad, "energy_grad")?;
        self.with_state(py, move |s| s.step_hybrid(&grad))
    }

    /// Runs the remaining iterations.
    fn run(&self, py: Python<'_>) -> PyResult<()> {
        self.with_state(py, |s| s.run())
    }

    /// The particle states `(J, 7)`, `(t, q)`.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(states_to_array(self.state()?.states()).into_pyarray(py))
    }

    /// The preshape index each particle is optimised with, `(J,)`.
    #[getter]
    fn particle_preshapes(&self) -> PyResult<Vec<usize>> {
        Ok(self.state()?.particle_preshapes())
    }

    #[getter]
    fn iteration(&self) -> PyResult<usize> {
        Ok(self.state()?.iteration())
    }

    /// Scores and ranks given hand poses `(m, 7)` as `finish` ranks the particles.
    #[pyo3(signature = (poses, preshapes=None))]
    fn rank<'py>(
        &self,
        py: Python<'py>,
        poses: Bound<'py, PyAny>,
        preshapes: Option<Vec<i64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let states = states_arg(&poses, "poses")?;
        let grasps = self.with_state(py, move |s| {
            s.rank(&states, None, preshape_list(preshapes)?.as_deref())
        })?;
        grasps_to_dict(py, &grasps)
    }

    /// Scores every particle at the given preshapes (all when None) and ranks them.
    #[pyo3(signature = (preshapes=None))]
    fn finish<'py>(
        &self,
        py: Python<'py>,
        preshapes: Option<Vec<i64>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let grasps =
            self.with_state(py, move |s| s.finish(preshape_list(preshapes)?.as_deref()))?;
        grasps_to_dict(py, &grasps)
    }
}

/// Plans with AS-ICP over all preshapes; returns the ranked grasps as a dict of arrays.
#[pyfunction]
#[pyo3(signature = (cloud, gripper, table_z=None, centroid=None, params=None, threads=None))]
fn plan_as_icp<'py>(
    py: Python<'py>,
    cloud: Bound<'py, PyAny>,
    gripper: &PyGripper,
    table_z: Option<f64>,
    centroid: Option<[f64; 3]>,
    params: Option<&Bound<'py, PyDict>>,
    threads: Option<i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let pts = points_arg(&cloud, "cloud")?;
    let p = plan_params(params)?;
    let g = gripper.inner.clone();
    let pool = thread_pool(threads)?;
    let grasps = run_detached(py, pool.as_deref(), move || {
        let c = Arc::new(ObjectCloud::new(&pts)?.with_band_grid(p.matching.cutoff));
        crate::planner::plan_as_icp(c, g, table_z, centroid_arg(centroid), p)
    })?;
    grasps_to_dict(py, &grasps)
}

/// Matching cost over all of S at `preshape` and its gradient, for poses `(m, 7)`.
#[pyfunction]
#[pyo3(signature = (cloud, gripper, preshape, poses, cutoff=0.02, length_scale=0.01))]
fn matching_cost<'py>(
    py: Python<'py>,
    cloud: Bound<'py, PyAny>,
    gripper: &PyGripper,
    preshape: i64,
    poses: Bound<'py, PyAny>,
    cutoff: f64,
    length_scale: f64,
) -> PyResult<ValuesAndGradients<'py>> {
    let pts = points_arg(&cloud, "cloud")?;
    let states = states_arg(&poses, "poses")?;
    let g = gripper.inner.clone();
    let preshape = preshape_arg(&g, preshape)?;
    let params = MatchParams {
        cutoff: finite_arg(cutoff, "cutoff", true)?,
        length_scale: finite_arg(length_scale, "length_scale", true)?,
    };
    let res = run_detached(py, None, move || {
        use rayon::prelude::*;
        let c = ObjectCloud::new(&pts)?;
        let pre = &g.preshapes[preshape];
        Ok(states
            .par_iter()
            .map(|s| matching_error(&c, &pre.inner_surface, s, &params))
            .collect::<Vec<_>>())
    })?;
    let cost: Vec<f64> = res.iter().map(|r| r.cost).collect();
    let grads: Vec<State> = res.iter().map(|r| r.grad).collect();
    Ok((
        Array1::from(cost).into_pyarray(py),
        states_to_array(&grads).into_pyarray(py),
    ))
}

/// Collision penalty of all cloud points and the table at `preshape`: `(penalty, grad (m, 7),
/// object_clearance, table_clearance)`; clearances are exact for the grid over the whole cloud.
#[pyfunction]
#[pyo3(signature = (cloud, gripper, preshape, poses, table_z=None, margin=0.004))]
#[allow(clippy::type_complexity)]
fn collision<'py>(
    py: Python<'py>,
    cloud: Bound<'py, PyAny>,
    gripper: &PyGripper,
    preshape: i64,
    poses: Bound<'py, PyAny>,
    table_z: Option<f64>,
    margin: f64,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
)> {
    let pts = points_arg(&cloud, "cloud")?;
    let states = states_arg(&poses, "poses")?;
    let g = gripper.inner.clone();
    let preshape = preshape_arg(&g, preshape)?;
    finite_arg(margin, "margin", false)?;
    if let Some(z) = table_z {
        finite_arg(z, "table_z", false)?;
    }
    let res = run_detached(py, None, move || {
        use rayon::prelude::*;
        let c = ObjectCloud::new(&pts)?;
        let pre = &g.preshapes[preshape];
        Ok(states
            .par_iter()
            .map(|s| {
                let r = collision_penalty(c.points().iter(), pre, table_z, s, margin);
                let (obj, table) = clearances(&c, pre, table_z, s);
                (r.penalty, r.grad, obj, table)
            })
            .collect::<Vec<_>>())
    })?;
    let pen: Vec<f64> = res.iter().map(|r| r.0).collect();
    let grads: Vec<State> = res.iter().map(|r| r.1).collect();
    let obj: Vec<f64> = res.iter().map(|r| r.2).collect();
    let table: Vec<f64> = res.iter().map(|r| r.3).collect();
    Ok((
        Array1::from(pen).into_pyarray(py),
        states_to_array(&grads).into_pyarray(py),
        Array1::from(obj).into_pyarray(py),
        Array1::from(table).into_pyarray(py),
    ))
}

/// The SVGD direction φ `(J, 7)` for particles and scores `(J, 7)` in one group.
#[pyfunction]
#[pyo3(signature = (particles, scores, bandwidth_t=0.02, h_q=None, gamma=1.0))]
fn svgd_direction<'py>(
    py: Python<'py>,
    particles: Bound<'py, PyAny>,
    scores: Bound<'py, PyAny>,
    bandwidth_t: f64,
    h_q: Option<f64>,
    gamma: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let p = states_arg(&particles, "particles")?;
    let scores = array2(&scores, "scores")?;
    let s = scores.as_array();
    if s.shape() != [p.len(), 7] {
        return Err(PyValueError::new_err(format!(
            "scores must have shape ({}, 7), got {:?}",
            p.len(),
            s.shape()
        )));
    }
    let sc: Vec<State> = s
        .rows()
        .into_iter()
        .map(|r| [r[0], r[1], r[2], r[3], r[4], r[5], r[6]])
        .collect();
    if !(bandwidth_t > 0.0) {
        return Err(PyValueError::new_err("bandwidth_t must be positive"));
    }
    if let Some(h) = h_q {
        finite_arg(h, "h_q", true)?;
    }
    finite_arg(gamma, "gamma", false)?;
    if sc.iter().any(|r| !r.iter().all(|v| v.is_finite())) {
        return Err(PyValueError::new_err("scores must be finite"));
    }
    let phi = run_detached(py, None, move || {
        let kernel = Kernel {
            sigma_t: bandwidth_t,
            h_q: h_q.unwrap_or_else(|| median_bandwidth(&p)),
        };
        Ok(direction(&p, &sc, &vec![0; p.len()], &[kernel], gamma))
    })?;
    Ok(states_to_array(&phi).into_pyarray(py))
}

/// The annealing factor γ(k) of a run of `iterations` steps.
#[pyfunction(name = "annealing")]
#[pyo3(signature = (k, iterations, cycles=10, power=10.0))]
fn annealing_py(k: usize, iterations: usize, cycles: usize, power: f64) -> f64 {
    annealing(k, iterations, cycles, power)
}

/// Renders a mesh (world frame) with a pinhole depth camera; returns `(n, 3)` world points.
#[pyfunction]
#[pyo3(signature = (vertices, faces, cam_to_world, width=320, height=240, fov_y_deg=58.0, noise_std=0.0, seed=0, max_depth=5.0, threads=None))]
#[allow(clippy::too_many_arguments)]
fn render_depth<'py>(
    py: Python<'py>,
    vertices: Bound<'py, PyAny>,
    faces: Bound<'py, PyAny>,
    cam_to_world: Bound<'py, PyAny>,
    width: usize,
    height: usize,
    fov_y_deg: f64,
    noise_std: f64,
    seed: u64,
    max_depth: f64,
    threads: Option<i64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let v = points_arg(&vertices, "vertices")?;
    let faces = array2(&faces, "faces")?;
    let fa = faces.as_array();
    if fa.ncols() != 3 {
        return Err(PyValueError::new_err(format!(
            "faces must have shape (f, 3), got {:?}",
            fa.shape()
        )));
    }
    let mut f = Vec::with_capacity(fa.nrows());
    for r in fa.rows() {
        // Faces arrive as float64 through array2; they must be whole, non-negative indices.
        if r.iter()
            .any(|&i| !(i >= 0.0 && i <= u32::MAX as f64 && i.fract() == 0.0))
        {
            return Err(PyValueError::new_err(
                "faces: indices must be non-negative integers",
            ));
        }
        f.push([r[0] as u32, r[1] as u32, r[2] as u32]);
    }
    let cam_to_world = array2(&cam_to_world, "cam_to_world")?;
    let m = cam_to_world.as_array();
    if m.shape() != [4, 4] {
        return Err(PyValueError::new_err(format!(
            "cam_to_world must have shape (4, 4), got {:?}",
            m.shape()
        )));
    }
    let mat = Matrix4::from_fn(|i, j| m[(i, j)]);
    let camera = DepthCamera {
        width,
        height,
        fov_y: fov_y_deg.to_radians(),
        cam_to_world: mat,
        max_depth,
    };
    let pool = thread_pool(threads)?;
    let pts = run_detached(py, pool.as_deref(), move || {
        let mesh = triangle_mesh(&v, &f)?;
        render(&mesh, &camera, noise_std, seed)
    })?;
    Ok(Array2::from_shape_fn((pts.len(), 3), |(i, k)| pts[i][k]).into_pyarray(py))
}

/// Voxel-grid downsampling (centroid per voxel), deterministic order.
#[pyfunction(name = "voxel_downsample")]
fn voxel_downsample_py<'py>(
    py: Python<'py>,
    points: Bound<'py, PyAny>,
    voxel: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let pts = points_arg(&points, "points")?;
    let out = run_detached(py, None, move || voxel_downsample(&pts, voxel))?;
    Ok(Array2::from_shape_fn((out.len(), 3), |(i, k)| out[i][k]).into_pyarray(py))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyGripper>()?;
    m.add_class::<PySteinIcp>()?;
    m.add_class::<ebm::PyEbm>()?;
    m.add_function(wrap_pyfunction!(params::default_params, m)?)?;
    m.add_function(wrap_pyfunction!(plan_as_icp, m)?)?;
    m.add_function(wrap_pyfunction!(matching_cost, m)?)?;
    m.add_function(wrap_pyfunction!(collision, m)?)?;
    m.add_function(wrap_pyfunction!(svgd_direction, m)?)?;
    m.add_function(wrap_pyfunction!(annealing_py, m)?)?;
    m.add_function(wrap_pyfunction!(render_depth, m)?)?;
    m.add_function(wrap_pyfunction!(voxel_downsample_py, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
