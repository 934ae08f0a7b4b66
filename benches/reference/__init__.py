"""The vectorised numpy reference of one SVGD-ICP step (``benches/reference_step.py``).

* :mod:`.quaternion`: quaternion algebra (``rust/pose.rs``);
* :mod:`.sdf`: the signed-distance lattice (``rust/sdf.rs``);
* :mod:`.potential`: matching and collision gradients (``rust/icp.rs``, ``rust/collision.rs``);
* :mod:`.svgd`: annealing, bandwidth and the SVGD direction (``rust/svgd.rs``);
* :mod:`.particles`: :class:`ReferenceStein`, one preshape group of particles;
* :mod:`.sanity`: :func:`sanity_check` against the core.
"""

from .particles import ReferenceStein
from .sanity import sanity_check
from .sdf import SdfLattice
from .svgd import annealing

__all__ = ["ReferenceStein", "SdfLattice", "annealing", "sanity_check"]
