//! `steingrasp._core.Ebm`: the grasp energy model's inference (`crate::ebm`), torch-free.

use super::{
    array2, points_arg, rows7, run_detached, thread_pool, vecs_to_array, ValuesAndGradients,
};
use crate::ebm::{Ebm, ObjectFeatures};
use crate::pose::{State, Vec3};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// The energy model of a `.safetensors` file written by `steingrasp.ebm.save_model`, batch norm
/// folded in. Energies and their gradients with respect to the poses `(t, q)`, in parallel over
/// poses. Loading a file whose tensors do not fit raises ValueError naming the tensor.
#[pyclass(name = "Ebm", module = "steingrasp._core", frozen)]
pub(super) struct PyEbm {
    pub(super) inner: Arc<Ebm>,
}

/// The object of `Ebm.object_features`: its feature `(F,)` (any array shape) and centroid.
pub(super) fn object_arg(
    feature: &Bound<'_, PyAny>,
    centroid: [f64; 3],
) -> PyResult<ObjectFeatures> {
    let feat = array2(&feature.call_method1("reshape", (1, -1))?, "feature")?
        .as_array()
        .iter()
        .copied()
        .collect::<Vec<f64>>();
    Ok(ObjectFeatures {
        feature: feat,
        centroid: Vec3::new(centroid[0], centroid[1], centroid[2]),
    })
}

#[pymethods]
impl PyEbm {
    #[new]
    fn new(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let ebm = run_detached(py, None, move || Ebm::from_file(&path))?;
        Ok(PyEbm {
            inner: Arc::new(ebm),
        })
    }

    /// Openings of the model's preshapes, metres, `(P,)`.
    #[getter]
    fn widths<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.widths().to_vec().into_pyarray(py)
    }

    /// Hand-frame gripper points of preshape `k`, `(G, 3)`.
    fn gripper_points<'py>(
        &self,
        py: Python<'py>,
        k: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if k >= self.inner.widths().len() {
            return Err(PyValueError::new_err(format!(
                "preshape {k} out of range 0..{}",
                self.inner.widths().len()
            )));
        }
        Ok(vecs_to_array(self.inner.gripper_points(k)).into_pyarray(py))
    }

    /// The object feature `(F,)` of a cloud subset `(k, 3)` (world frame, metres) seen from
    /// `centroid` (3,) (the centroid of the whole cloud).
    fn object_features<'py>(
        &self,
        py: Python<'py>,
        subset: Bound<'py, PyAny>,
        centroid: [f64; 3],
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pts: Vec<Vec3> = points_arg(&subset, "subset")?
            .into_iter()
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let ebm = self.inner.clone();
        let c = Vec3::new(centroid[0], centroid[1], centroid[2]);
        let f = run_detached(py, None, move || ebm.object_features(&pts, c))?;
        Ok(f.feature.into_pyarray(py))
    }

    /// Energies `(m,)` of poses `(m, 7)` `(t, q)` at preshape indices `(m,)`, given the object
    /// feature and centroid of `object_features`; with `grad`, also `dE/d(t, q)` `(m, 7)`.
    #[pyo3(signature = (feature, centroid, poses, preshapes, grad=false, threads=None))]
    #[allow(clippy::too_many_arguments)]
    fn energy<'py>(
        &self,
        py: Python<'py>,
        feature: Bound<'py, PyAny>,
        centroid: [f64; 3],
        poses: Bound<'py, PyAny>,
        preshapes: Vec<i64>,
        grad: bool,
        threads: Option<i64>,
    ) -> PyResult<Py<PyAny>> {
        let states: Vec<State> = rows7(&poses, "poses")?;
        let pre = preshapes
            .iter()
            .map(|&k| {
                usize::try_from(k)
                    .map_err(|_| PyValueError::new_err(format!("preshape {k} is negative")))
            })
            .collect::<PyResult<Vec<usize>>>()?;
        let obj = object_arg(&feature, centroid)?;
        let pool = thread_pool(threads)?;
        let ebm = self.inner.clone();
        let (e, g) = run_detached(py, pool.as_deref(), move || {
            ebm.energy(&obj, &states, &pre, grad)
        })?;
        let e = e.into_pyarray(py);
        if !grad {
            return Ok(e.into_any().unbind());
        }
        let g = Array2::from_shape_fn((g.len(), 7), |(i, k)| g[i][k]).into_pyarray(py);
        let out: ValuesAndGradients<'py> = (e, g);
        Ok(out.into_pyobject(py)?.into_any().unbind())
    }

    fn __repr__(&self) -> String {
        format!("Ebm(preshapes={:?})", self.inner.widths())
    }
}
