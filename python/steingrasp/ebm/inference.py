"""The energy model's inference in the Rust core (``steingrasp._core.Ebm``): no torch.

:class:`CoreEBM` has the interface of the torch :class:`~steingrasp.ebm.model.GraspEBM` that
planning uses (``object_features``, ``energy``, ``preshape_of``, ``widths``, ``config``) and
reads the same ``.safetensors`` files; tests hold the two to the same energies and gradients.
Frames and units are those of ``steingrasp.ebm.model``: world frame, metres, poses ``(t, q)``
with ``q = (w, x, y, z)``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import _core
from .files import (
    OBJECT_POINTS,
    checked_cloud,
    checked_poses,
    nearest_preshape,
    object_subset,
    read_config,
)


class CoreEBM:
    """A model file's energy, computed in the Rust core.

    Parameters
    ----------
    model : str or path
        A bundled model name or a ``.safetensors`` path.
    """

    def __init__(self, model: str | Path):
        weights, self.config = read_config(model)
        self._ebm = _core.Ebm(str(weights))
        self.widths = np.asarray(self._ebm.widths, dtype=float)
        self.path = weights

    @property
    def core(self):
        """The ``steingrasp._core.Ebm`` itself (for ``SteinIcp.run_with_energy``)."""
        return self._ebm

    def preshape_of(self, widths) -> np.ndarray:
        """Index of the preshape nearest to each opening ``(m,)``."""
        return nearest_preshape(widths, self.widths)

    def object_features(self, cloud) -> tuple[np.ndarray, np.ndarray]:
        """``(feature (F,), centroid (3,))`` of an object cloud ``(n, 3)``, world frame; compute
        once per plan. The subset and the float32 centroid are those of the torch model."""
        pts = checked_cloud(cloud)
        centroid = pts.mean(axis=0).astype(np.float64)
        sub = object_subset(pts, self.config.get("object_points", OBJECT_POINTS))
        feat = self._ebm.object_features(sub.astype(np.float64), centroid.tolist())
        return feat, centroid

    def energy(self, cloud, poses, widths=None, grad: bool = False, features=None, threads=None):
        """Energies of grasps on a cloud, and optionally their gradients w.r.t. the poses.

        Parameters
        ----------
        cloud : (n, 3) float
            Object cloud, world frame, metres (ignored when ``features`` is given).
        poses : (m, 7) float
            ``(t, q)`` per grasp: hand-frame origin and quaternion (w, x, y, z), world.
        widths : (m,) float, optional
            Openings; the widest preshape by default.
        grad : bool
            Also return ``dE/d(t, q)`` ``(m, 7)``.
        features : tuple, optional
            :meth:`object_features` of the cloud, to reuse across calls.
        threads : int, optional
            Worker threads (the core's global pool by default).

        Returns
        -------
        (m,) float64, or ((m,) float64, (m, 7) float64) with ``grad``
        """
        tq, pre = checked_poses(poses, widths, self.widths)
        feat, centroid = features if features is not None else self.object_features(cloud)
        return self._ebm.energy(feat, list(map(float, centroid)), tq, pre.tolist(), grad, threads)


__all__ = ["CoreEBM"]
