//! `steingrasp._core.Gripper`: the gripper description, its preshapes and point sets.

use super::*;

pub(super) fn preshape_arg(g: &Gripper, index: i64) -> PyResult<usize> {
    if index < 0 || index as usize >= g.preshapes.len() {
        return Err(PyValueError::new_err(format!(
            "preshape index {index} out of range 0..{}",
            g.preshapes.len()
        )));
    }
    Ok(index as usize)
}

/// A parallel-jaw gripper loaded from its description file (`gripper.json`).
#[pyclass(name = "Gripper", module = "steingrasp._core", frozen)]
pub(super) struct PyGripper {
    pub(super) inner: Arc<Gripper>,
    pub(super) path: PathBuf,
}

impl PyGripper {
    /// The preshape of a Python index, or the binding's error for a bad one.
    fn preshape_at(&self, preshape: i64) -> PyResult<&crate::gripper::Preshape> {
        Ok(self.inner.preshape(preshape_arg(&self.inner, preshape)?)?)
    }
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
        Ok(vecs_to_array(&self.preshape_at(preshape)?.inner_surface).into_pyarray(py))
    }

    /// Vertices of the solid parts' convex hulls at preshape `preshape`, `(n, 3)`, hand frame.
    fn hull_vertices<'py>(
        &self,
        py: Python<'py>,
        preshape: i64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(vecs_to_array(&self.preshape_at(preshape)?.hull_vertices).into_pyarray(py))
    }

    /// Signed distance (negative inside) and its gradient at hand-frame points, from the grid.
    fn signed_distance<'py>(
        &self,
        py: Python<'py>,
        points_local: Bound<'py, PyAny>,
        preshape: i64,
    ) -> PyResult<ValuesAndGradients<'py>> {
        let pts = points_arg(&points_local, "points_local")?;
        let pre = self.preshape_at(preshape)?;
        let (d, g): (Vec<f64>, Vec<Vec3>) = run_detached(py, None, move || {
            Ok(pts.iter().map(|p| pre.sdf.query(&Vec3::from(*p))).unzip())
        })?;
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
        let pre = self.preshape_at(preshape)?;
        let d: Vec<f64> = run_detached(py, None, move || {
            Ok(pts
                .iter()
                .map(|p| crate::sdf::signed_distance_to_parts(&pre.parts, &Vec3::from(*p)))
                .collect())
        })?;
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
