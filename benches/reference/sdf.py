"""The signed-distance lattice (``rust/sdf.rs``) in numpy."""

from __future__ import annotations

import numpy as np
from steingrasp.grippers import load_description


class SdfLattice:
    """The core's signed-distance grid of one preshape, resampled into a numpy array.

    The lattice is the one ``Gripper::set_grid_bounds`` lays out (the hull vertices' bounding box
    grown by the description's padding, at its resolution); its values are read back through
    ``gripper.signed_distance`` at the lattice points, so the trilinear lookup here reproduces the
    core's lookups (up to rounding).

    Parameters
    ----------
    values : (nx, ny, nz) float
        Signed distances at the lattice points, metres (negative inside).
    origin : (3,) float
        The lattice point of index (0, 0, 0), hand frame, metres.
    resolution : float
        Lattice spacing, metres.
    """

    def __init__(self, values: np.ndarray, origin: np.ndarray, resolution: float) -> None:
        self.values = np.ascontiguousarray(values, dtype=np.float64)
        self.flat = self.values.ravel()
        self.origin = np.asarray(origin, dtype=np.float64).reshape(3)
        self.resolution = float(resolution)
        self.dims = np.array(self.values.shape, dtype=np.intp)
        _, ny, nz = self.values.shape
        # Strides of the flat (C-order, z fastest) array and the offsets of the 8 cell corners.
        self.strides = np.array([ny * nz, nz, 1], dtype=np.intp)

    @classmethod
    def sample(cls, gripper, preshape: int) -> SdfLattice:
        """Samples the core's grid of ``preshape`` on its own lattice.

        Parameters
        ----------
        gripper : steingrasp._core.Gripper
            The gripper model.
        preshape : int
            Index of the preshape.

        Returns
        -------
        SdfLattice
        """
        desc = load_description_for(gripper)
        res = float(desc["sdf"]["resolution"])
        pad = float(desc["sdf"]["padding"])
        hv = np.asarray(gripper.hull_vertices(preshape))
        lo = hv.min(axis=0) - pad
        hi = hv.max(axis=0) + pad
        dims = np.maximum(np.ceil((hi - lo) / res).astype(np.intp) + 1, 2)
        axes = [lo[k] + np.arange(dims[k]) * res for k in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        d, _ = gripper.signed_distance(np.ascontiguousarray(grid), preshape)
        return cls(np.asarray(d).reshape(tuple(dims)), lo, res)

    def query(self, p_local: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance and gradient at hand-frame points (``SdfGrid::query``).

        Parameters
        ----------
        p_local : (..., 3) float
            Points in the hand frame, metres.

        Returns
        -------
        d : (...) float
            Trilinear signed distance; outside the grid, that at the nearest grid point plus the
            distance to the grid.
        grad : (..., 3) float
            Its gradient; outside the grid, the unit vector pointing away from it.
        """
        shape = p_local.shape[:-1]
        p = p_local.reshape(-1, 3)
        rel = (p - self.origin) / self.resolution
        maxi = (self.dims - 1).astype(np.float64)
        xc = np.clip(rel, 0.0, maxi)
        outside = (rel - xc) * self.resolution
        cell = np.minimum(np.floor(xc).astype(np.intp), self.dims - 2)
        f = xc - cell
        base = cell @ self.strides
        sx, sy, sz = self.strides
        v = self.flat
        c000 = v[base]
        c100 = v[base + sx]
        c010 = v[base + sy]
        c110 = v[base + sx + sy]
        c001 = v[base + sz]
        c101 = v[base + sx + sz]
        c011 = v[base + sy + sz]
        c111 = v[base + sx + sy + sz]
        fx, fy, fz = f[:, 0], f[:, 1], f[:, 2]
        c00 = c000 + (c100 - c000) * fx
        c10 = c010 + (c110 - c010) * fx
        c01 = c001 + (c101 - c001) * fx
        c11 = c011 + (c111 - c011) * fx
        c0 = c00 + (c10 - c00) * fy
        c1 = c01 + (c11 - c01) * fy
        value = c0 + (c1 - c0) * fz
        dx = ((c100 - c000) * (1.0 - fy) + (c110 - c010) * fy) * (1.0 - fz) + (
            (c101 - c001) * (1.0 - fy) + (c111 - c011) * fy
        ) * fz
        dy = (c10 - c00) * (1.0 - fz) + (c11 - c01) * fz
        dz = c1 - c0
        grad = np.stack([dx, dy, dz], axis=-1) / self.resolution
        out = np.linalg.norm(outside, axis=-1)
        far = out > 0.0
        if np.any(far):
            value = np.where(far, value + out, value)
            grad = np.where(far[:, None], outside / np.where(far, out, 1.0)[:, None], grad)
        return value.reshape(shape), grad.reshape(shape + (3,))


def load_description_for(gripper) -> dict:
    """The parsed ``gripper.json`` of a loaded core gripper."""
    return load_description(gripper.path)
