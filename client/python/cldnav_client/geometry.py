"""Small planar geometry for robot loops and tests, in numpy: the exact unicycle step the
planner uses, footprints at a pose, and convex polygon overlap (separating axes) and distance.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np


def unicycle_step(pose: Sequence[float], control: Sequence[float], dt: float) -> np.ndarray:
    """The exact zero-order-hold arc: ``(v, omega)`` held for ``dt`` from ``(x, y, theta)``.

    ``x' = x + v dt S cos(phi)``, ``y' = y + v dt S sin(phi)``, ``theta' = theta + omega dt`` with
    ``phi = theta + omega dt / 2`` and ``S = sin(omega dt / 2) / (omega dt / 2)``.
    """
    x, y, theta = (float(c) for c in pose)
    v, omega = (float(c) for c in control)
    half = omega * dt / 2.0
    sinc = 1.0 - half * half / 6.0 if abs(half) < 1e-6 else math.sin(half) / half
    phi = theta + half
    arc = v * dt * sinc
    return np.array([x + arc * math.cos(phi), y + arc * math.sin(phi), theta + omega * dt])


def footprint_at(footprint: np.ndarray, pose: Sequence[float]) -> np.ndarray:
    """The body-frame footprint ``(n, 2)`` placed at ``pose``."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rotation = np.array([[c, -s], [s, c]])
    return np.asarray(footprint, dtype=float) @ rotation.T + np.array([pose[0], pose[1]])


def _axes(p: np.ndarray) -> np.ndarray:
    edges = np.roll(p, -1, axis=0) - p
    return np.stack([-edges[:, 1], edges[:, 0]], axis=1)


def convex_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether two convex polygons overlap (touching counts), by the separating axis theorem."""
    for axis in np.vstack([_axes(a), _axes(b)]):
        pa, pb = a @ axis, b @ axis
        if pa.max() < pb.min() or pb.max() < pa.min():
            return False
    return True


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances from points ``p (m, 2)`` to the segments ``a -> b (n, 2)``: ``(m, n)``."""
    d = b - a
    t = np.einsum("mnk,nk->mn", p[:, None, :] - a[None], d) / np.maximum(np.einsum("nk,nk->n", d, d), 1e-300)
    t = np.clip(t, 0.0, 1.0)
    closest = a[None] + t[..., None] * d[None]
    return np.linalg.norm(p[:, None, :] - closest, axis=2)


def convex_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Distance between two convex polygons; 0 when they overlap."""
    if convex_overlap(a, b):
        return 0.0
    a_next, b_next = np.roll(a, -1, axis=0), np.roll(b, -1, axis=0)
    return float(min(_point_segment(a, b, b_next).min(), _point_segment(b, a, a_next).min()))


def clearance(footprint: np.ndarray, pose: Sequence[float], obstacles: Sequence[np.ndarray]) -> float:
    """Distance from the footprint at ``pose`` to the nearest obstacle (``inf`` without any)."""
    body = footprint_at(footprint, pose)
    return min((convex_distance(body, np.asarray(o, dtype=float)) for o in obstacles), default=math.inf)
