//! Planner parameters across the boundary: the dict Python passes (`plan_params`) and the
//! core's defaults (`default_params`), the one source the Python defaults are read from.

use crate::planner::PlanParams;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The planner's defaults (`PlanParams::default()`) under the names `plan_params` accepts.
#[pyfunction]
pub(super) fn default_params(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let p = PlanParams::default();
    let d = PyDict::new(py);
    d.set_item("particles", p.particles)?;
    d.set_item("iterations", p.iterations)?;
    d.set_item("refine_iterations", p.refine_iterations)?;
    d.set_item("batch", p.batch)?;
    d.set_item("collision_batch", p.collision_batch)?;
    d.set_item("cutoff", p.matching.cutoff)?;
    d.set_item("length_scale", p.matching.length_scale)?;
    d.set_item("match_weight", p.match_weight)?;
    d.set_item("centroid_weight", p.centroid_weight)?;
    d.set_item("collision_weight", p.collision_weight)?;
    d.set_item("collision_margin", p.collision_margin)?;
    d.set_item("object_clearance", p.object_clearance)?;
    d.set_item("table_clearance", p.table_clearance)?;
    d.set_item("init_spread", p.init_spread)?;
    d.set_item("max_approach_z", p.max_approach_z)?;
    d.set_item("learning_rate", p.learning_rate)?;
    d.set_item("bandwidth_t", p.bandwidth_t)?;
    d.set_item("cycles", p.cycles)?;
    d.set_item("power", p.power)?;
    d.set_item("min_points_in_grasp", p.min_points_in_grasp)?;
    d.set_item("contact_distance", p.contact_distance)?;
    d.set_item("min_tcp_depth", p.min_tcp_depth)?;
    d.set_item("min_pad_contacts", p.min_pad_contacts)?;
    d.set_item("closing_line_radius", p.closing_line_radius)?;
    d.set_item("min_points_on_line", p.min_points_on_line)?;
    d.set_item("seed", p.seed)?;
    Ok(d)
}

/// Parses planner parameters from a dict, rejecting unknown keys.
pub(super) fn plan_params(params: Option<&Bound<'_, PyDict>>) -> PyResult<PlanParams> {
    let mut p = PlanParams::default();
    let Some(d) = params else { return Ok(p) };
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let as_f = || -> PyResult<f64> {
            v.extract::<f64>()
                .map_err(|_| PyValueError::new_err(format!("parameter {key} must be a number")))
        };
        let as_u = || -> PyResult<usize> {
            v.extract::<usize>().map_err(|_| {
                PyValueError::new_err(format!("parameter {key} must be a non-negative integer"))
            })
        };
        match key.as_str() {
            "particles" => p.particles = as_u()?,
            "iterations" => p.iterations = as_u()?,
            "refine_iterations" => p.refine_iterations = as_u()?,
            "batch" => p.batch = as_u()?,
            "collision_batch" => p.collision_batch = as_u()?,
            "cutoff" => p.matching.cutoff = as_f()?,
            "length_scale" => p.matching.length_scale = as_f()?,
            "match_weight" => p.match_weight = as_f()?,
            "centroid_weight" => p.centroid_weight = as_f()?,
            "collision_weight" => p.collision_weight = as_f()?,
            "collision_margin" => p.collision_margin = as_f()?,
            "object_clearance" => p.object_clearance = as_f()?,
            "table_clearance" => p.table_clearance = as_f()?,
            "init_spread" => p.init_spread = as_f()?,
            "max_approach_z" => p.max_approach_z = as_f()?,
            "learning_rate" => p.learning_rate = as_f()?,
            "bandwidth_t" => p.bandwidth_t = as_f()?,
            "cycles" => p.cycles = as_u()?,
            "power" => p.power = as_f()?,
            "min_points_in_grasp" => p.min_points_in_grasp = as_u()?,
            "contact_distance" => p.contact_distance = as_f()?,
            "min_tcp_depth" => p.min_tcp_depth = as_f()?,
            "min_pad_contacts" => p.min_pad_contacts = as_u()?,
            "closing_line_radius" => p.closing_line_radius = as_f()?,
            "min_points_on_line" => p.min_points_on_line = as_u()?,
            "seed" => {
                p.seed = v.extract::<u64>().map_err(|_| {
                    PyValueError::new_err("seed must be a non-negative integer below 2**64")
                })?
            }
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown planner parameter {other:?}"
                )))
            }
        }
    }
    p.validate()?;
    Ok(p)
}
