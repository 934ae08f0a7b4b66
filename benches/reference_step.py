"""A vectorised numpy reference of one SVGD-ICP step of ``steingrasp._core.SteinIcp``.

This is the baseline that ``benches/plan_bench.py`` times against the Rust core. It implements
the same maths as ``rust/planner/step.rs`` (``potential_gradients`` and ``step``), ``rust/icp.rs``,
``rust/collision.rs``, ``rust/sdf.rs``, ``rust/svgd.rs`` and ``rust/pose.rs``, for the particles
of ONE preshape group, with the same amount of work per step:

* a mini-batch of ``batch`` inner-surface points per particle (drawn with replacement), moved by
  ``(t, q)`` and matched to their nearest cloud points (``scipy.spatial.cKDTree``, exact, within
  the cut-off; the core uses an O(1) approximate band grid), truncated-quadratic cost gradient;
* the TCP-to-centroid pull;
* the collision penalty of a mini-batch of ``collision_batch`` object points, looked up in a dense
  signed-distance lattice with trilinear interpolation (the lattice is the core's own grid,
  sampled once through ``gripper.signed_distance`` outside any timed region), plus the table
  term over the hull vertices;
* the SVGD direction with the product kernel (RBF on t, ``exp(-(1 - (q_i.q_j)^2) / h)`` on q,
  median heuristic), the annealing factor, Adam and the quaternion renormalisation.

Everything is vectorised over particles and points; there is no Python loop over particles.
Run ``python benches/reference_step.py`` for the sanity check against the core.
"""

from __future__ import annotations

from reference import ReferenceStein, SdfLattice, annealing, sanity_check
from reference.potential import collision_gradient as collision_gradient
from reference.potential import matching_gradient as matching_gradient
from reference.quaternion import conjugate as conjugate
from reference.quaternion import contract_inv_jacobian as contract_inv_jacobian
from reference.quaternion import contract_jacobian as contract_jacobian
from reference.quaternion import normalize as normalize
from reference.quaternion import random_quaternions as random_quaternions
from reference.quaternion import rotate as rotate
from reference.sdf import load_description_for as load_description_for
from reference.svgd import median_bandwidth as median_bandwidth
from reference.svgd import svgd_direction as svgd_direction

__all__ = ["ReferenceStein", "SdfLattice", "annealing", "sanity_check"]


if __name__ == "__main__":
    from steingrasp import load_cloud
    from steingrasp.assets import example_cloud
    from steingrasp.grippers import load_gripper

    sanity_check(
        load_cloud(example_cloud("006_mustard_bottle", "yaw000_h0.10")), load_gripper(), 3, 64
    )
