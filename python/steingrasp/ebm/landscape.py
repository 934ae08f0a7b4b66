"""The energy landscape picture: the energy of top-down grasps over a grid of TCP positions.

Two panels, as in the paper's energy figures: TCP positions over the object at mid-height
(x–y, seen from above) and in the vertical plane through the cloud's centre (x–z, seen from the
side), each grasp approaching straight down with the fingers closing along the footprint's
narrowest direction. Lower energy (darker) = a grasp the model expects to hold.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..grasps import default_tcp


def _down_rotation(close_dir: np.ndarray) -> np.ndarray:
    """Hand rotation with +z pointing down and the finger axis +y along ``close_dir`` (3,)."""
    y = np.array([close_dir[0], close_dir[1], 0.0])
    y /= np.linalg.norm(y)
    z = np.array([0.0, 0.0, -1.0])
    return np.column_stack([np.cross(y, z), y, z])


def _tq(rot: np.ndarray, tcps: np.ndarray) -> np.ndarray:
    """``(t, q)`` rows of hand poses with rotation ``rot`` and TCPs ``(n, 3)``."""
    from ..grasps import tq_from_pose

    poses = np.tile(np.eye(4), (len(tcps), 1, 1))
    poses[:, :3, :3] = rot
    poses[:, :3, 3] = tcps - rot @ default_tcp()
    t, q = tq_from_pose(poses)
    return np.concatenate([t, q], axis=1)


def landscape_grids(ebm, cloud: np.ndarray, resolution: int = 41, width: float | None = None):
    """Energies of top-down grasps on two grids.

    Returns
    -------
    dict
        ``xy`` (resolution, resolution) energies over (x, y) at mid-height with axes ``x``, ``y``;
        ``xz`` over (x, z) through the centre with axes ``x``, ``z``; ``close_dir`` (3,).
    """
    pts = np.asarray(cloud, dtype=float)
    centre = pts.mean(axis=0)
    xy = pts[:, :2] - centre[:2]
    # The footprint's narrowest direction: the minor principal axis.
    _, vecs = np.linalg.eigh(xy.T @ xy)
    close_dir = np.array([vecs[0, 0], vecs[1, 0], 0.0])
    rot = _down_rotation(close_dir)
    lo, hi = pts.min(axis=0) - 0.04, pts.max(axis=0) + 0.04
    xs = np.linspace(lo[0], hi[0], resolution)
    ys = np.linspace(lo[1], hi[1], resolution)
    zs = np.linspace(pts[:, 2].min(), hi[2], resolution)
    features = ebm.object_features(pts)
    w = np.full(resolution * resolution, ebm.widths.max() if width is None else width)

    def grid(a, b, make):
        A, B = np.meshgrid(a, b, indexing="xy")
        tcps = make(A.ravel(), B.ravel())
        return ebm.energy(None, _tq(rot, tcps), w, features=features).reshape(A.shape)

    mid = 0.5 * (pts[:, 2].min() + pts[:, 2].max())
    e_xy = grid(xs, ys, lambda a, b: np.stack([a, b, np.full_like(a, mid)], axis=1))
    e_xz = grid(xs, zs, lambda a, b: np.stack([a, np.full_like(a, centre[1]), b], axis=1))
    return {"xy": e_xy, "xz": e_xz, "x": xs, "y": ys, "z": zs, "close_dir": close_dir}


def render_landscape(ebm, cloud, path, resolution: int = 41, title: str | None = None) -> Path:
    """Writes the energy landscape PNG of a cloud ``(n, 3)`` (world frame) to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = np.asarray(cloud, dtype=float)
    g = landscape_grids(ebm, pts, resolution)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    panels = [
        (axes[0], g["xy"], g["x"], g["y"], (0, 1), "y [m]", "from above, TCP at mid-height"),
        (axes[1], g["xz"], g["x"], g["z"], (0, 2), "z [m]", "from the side, through the centre"),
    ]
    lo = min(float(g["xy"].min()), float(g["xz"].min()))
    hi = max(float(g["xy"].max()), float(g["xz"].max()))
    for ax, e, a, b, dims, yl, sub in panels:
        im = ax.pcolormesh(a, b, e, cmap="viridis", vmin=lo, vmax=hi, shading="auto")
        ax.scatter(pts[:, dims[0]], pts[:, dims[1]], s=1, c="white", alpha=0.5)
        k = np.unravel_index(np.argmin(e), e.shape)
        ax.plot(a[k[1]], b[k[0]], "r*", ms=14, label="lowest energy")
        ax.set_xlabel("x [m]")
        ax.set_ylabel(yl)
        ax.set_aspect("equal")
        ax.set_title(sub)
        ax.legend(loc="upper right", fontsize=8)
    fig.colorbar(im, ax=axes, label="energy (lower = more likely to hold)")
    d = g["close_dir"]
    fig.suptitle(
        (title or "EBM energy of top-down grasps")
        + f" (fingers close along ({d[0]:.2f}, {d[1]:.2f}, 0))"
    )
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
