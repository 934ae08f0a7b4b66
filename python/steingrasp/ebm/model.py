"""PointNet energy model over (object cloud, gripper cloud transformed by the grasp pose).

Frames: both clouds are expressed relative to the object cloud's centroid (world axes, metres),
so the energy does not depend on where the object stands. Poses are ``(t, q)``: the hand frame's
origin ``t`` (3,) and unit quaternion ``q = (w, x, y, z)`` (4,), world frame, as in the core.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from .files import (
    FEATURE,
    OBJECT_POINTS,
    checked_cloud,
    checked_poses,
    nearest_preshape,
    object_subset,
)


class PointNetEncoder(nn.Module):
    """Five kernel-1 convolutions with batch norm and ReLU, global max pool, then a linear
    layer with layer norm and ReLU: ``(B, N, 3) -> (B, FEATURE)``."""

    def __init__(self, channels=(64, 64, 64, 128, 256), feature: int = FEATURE):
        super().__init__()
        layers, c_in = [], 3
        for c in channels:
            layers += [nn.Conv1d(c_in, c, 1), nn.BatchNorm1d(c), nn.ReLU()]
            c_in = c
        self.conv = nn.Sequential(*layers)
        self.head = nn.Sequential(nn.Linear(c_in, feature), nn.LayerNorm(feature), nn.ReLU())

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        return self.head(self.conv(points.transpose(1, 2)).amax(dim=2))


class EnergyModel(nn.Module):
    """Object and gripper encoders and the energy MLP (three linear layers with batch norm and
    ReLU, then a linear output)."""

    def __init__(self, hidden: int = 256):
        super().__init__()
        self.object_encoder = PointNetEncoder()
        # Narrower: it runs on every particle at every iteration of the hybrid planner.
        self.gripper_encoder = PointNetEncoder(channels=(32, 64, 64, 128, 128))
        dims = [2 * FEATURE, hidden, hidden, hidden // 2]
        layers = []
        for a, b in zip(dims[:-1], dims[1:], strict=True):
            layers += [nn.Linear(a, b), nn.BatchNorm1d(b), nn.ReLU()]
        self.mlp = nn.Sequential(*layers, nn.Linear(dims[-1], 1))

    def energy_from_features(self, obj_feat: torch.Tensor, grip_pts: torch.Tensor) -> torch.Tensor:
        """Energies ``(B,)`` from object features ``(B, FEATURE)`` and gripper clouds
        ``(B, GRIPPER_POINTS, 3)`` (object-centred)."""
        g = self.gripper_encoder(grip_pts)
        return self.mlp(torch.cat([obj_feat, g], dim=1)).squeeze(1)


def quat_to_matrix(q: torch.Tensor) -> torch.Tensor:
    """Rotation matrices ``(B, 3, 3)`` of quaternions ``(B, 4)`` (w, x, y, z), normalised here
    so that gradients stay tangent-friendly for unnormalised inputs."""
    q = q / q.norm(dim=1, keepdim=True).clamp_min(1e-12)
    w, x, y, z = q.unbind(1)
    return torch.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        ],
        dim=1,
    ).reshape(-1, 3, 3)


class GraspEBM:
    """A trained :class:`EnergyModel` with the gripper's point sets: the user-facing energy.

    Parameters
    ----------
    model : EnergyModel
    gripper_points : (P, GRIPPER_POINTS, 3) float
        Hand-frame points of each preshape (:func:`gripper_local_points`).
    widths : (P,) float
        Opening of each preshape, metres.
    config : dict
        The checkpoint's JSON config.
    """

    def __init__(self, model: EnergyModel, gripper_points, widths, config: dict):
        self.model = model.eval()
        self.gripper_points = torch.as_tensor(np.asarray(gripper_points), dtype=torch.float32)
        self.widths = np.asarray(widths, dtype=float)
        self.config = dict(config)

    @property
    def dtype(self) -> torch.dtype:
        """The network's floating-point type (float32 unless converted)."""
        return next(self.model.parameters()).dtype

    def preshape_of(self, widths) -> np.ndarray:
        """Index of the preshape nearest to each opening ``(m,)``."""
        return nearest_preshape(widths, self.widths)

    def object_features(self, cloud) -> tuple[torch.Tensor, torch.Tensor]:
        """``(feature (1, FEATURE), centroid (3,))`` of an object cloud ``(n, 3)``, world frame;
        compute once per plan."""
        pts = checked_cloud(cloud)
        centroid = torch.as_tensor(pts.mean(axis=0), dtype=self.dtype)
        sub = object_subset(pts, self.config.get("object_points", OBJECT_POINTS))
        sub = torch.as_tensor(sub, dtype=self.dtype)
        with torch.no_grad():
            feat = self.model.object_encoder((sub - centroid)[None])
        return feat, centroid

    def _energy(self, feat, centroid, tq: torch.Tensor, preshapes) -> torch.Tensor:
        rot = quat_to_matrix(tq[:, 3:])
        local = self.gripper_points[torch.as_tensor(preshapes, dtype=torch.long)].to(tq.dtype)
        world = local @ rot.transpose(1, 2) + tq[:, None, :3]
        return self.model.energy_from_features(
            feat.expand(len(tq), -1), world - centroid[None, None, :]
        )

    def energy(self, cloud, poses, widths=None, grad: bool = False, features=None):
        """Energies of grasps on a cloud, and optionally their gradients w.r.t. the poses.

        Parameters
        ----------
        cloud : (n, 3) float
            Object cloud, world frame, metres (ignored when ``features`` is given).
        poses : (m, 7) float
            ``(t, q)`` per grasp: hand-frame origin and unit quaternion (w, x, y, z), world.
        widths : (m,) float, optional
            Openings; the widest preshape by default.
        grad : bool
            Also return ``dE/d(t, q)`` ``(m, 7)`` by autograd.
        features : tuple, optional
            :meth:`object_features` of the cloud, to reuse across calls.

        Returns
        -------
        (m,) float64, or ((m,) float64, (m, 7) float64) with ``grad``
        """
        tq, pre = checked_poses(poses, widths, self.widths)
        feat, centroid = features if features is not None else self.object_features(cloud)
        x = torch.as_tensor(tq, dtype=self.dtype).requires_grad_(grad)
        with torch.set_grad_enabled(grad):
            e = self._energy(feat, centroid, x, pre)
            if not grad:
                return e.detach().double().numpy()
            (g,) = torch.autograd.grad(e.sum(), x)
        return e.detach().double().numpy(), g.double().numpy()
