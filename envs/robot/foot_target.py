"""Foot poses in the trunk's walking frame and the paths the motions move them along."""

from __future__ import annotations

import math
from dataclasses import dataclass


def smoothstep(s: float) -> float:
    """C1-continuous 0->1 ramp on [0, 1] (zero velocity at both ends)."""
    s = min(max(s, 0.0), 1.0)
    return s * s * (3.0 - 2.0 * s)


@dataclass
class FootTarget:
    """Desired sole pose relative to the trunk's walking frame (level, at the trunk origin).

    ``x, y, z`` are the sole position (m); ``yaw``, ``pitch``, ``roll`` its rotation (rad),
    applied in that order (Rz Ry Rx).
    """

    x: float
    y: float
    z: float
    yaw: float = 0.0
    pitch: float = 0.0
    roll: float = 0.0


def lerp_foot(a: FootTarget, b: FootTarget, s: float) -> FootTarget:
    """The pose a fraction ``s`` of the way from ``a`` to ``b``, field by field."""
    return FootTarget(
        a.x + (b.x - a.x) * s,
        a.y + (b.y - a.y) * s,
        a.z + (b.z - a.z) * s,
        a.yaw + (b.yaw - a.yaw) * s,
        a.pitch + (b.pitch - a.pitch) * s,
        a.roll + (b.roll - a.roll) * s,
    )


def swing_foot(a: FootTarget, b: FootTarget, s: float, lift: float) -> FootTarget:
    """Lift-move-place from ``a`` to ``b``: horizontal motion while the foot is clear."""
    f = lerp_foot(a, b, smoothstep((s - 0.1) / 0.8))
    f.z = (
        a.z
        + (b.z - a.z) * smoothstep(s)
        + lift * 0.5 * (1.0 - math.cos(2.0 * math.pi * min(s, 1.0)))
    )
    return f


def unit(dx: float, dy: float) -> tuple[float, float]:
    """The direction of a step offset (dx, dy); (0, 0) for no offset."""
    n = math.hypot(dx, dy)
    return (dx / n, dy / n) if n > 0 else (0.0, 0.0)
