"""The robot's capturability bounds: the largest push it can survive with 0, 1 or 2 steps.

Linear inverted pendulum (Pratt et al. 2006, "Capture Point"; Koolen et al. 2012,
"Capturability-based analysis and control of legged locomotion"): with the CoM at height
``z`` and ``ω0 = √(g/z)``, the capture point is ``ξ = x + ẋ/ω0``, and an instantaneous push of
impulse ``p`` moves it by ``p / (m·ω0)``. Without a step the robot survives while ξ stays
inside its support polygon, ``r`` m from the CoM in the push direction:

    p0 = m·ω0·r

A step that moves the support edge ``l`` m further, landing ``Δt`` s after the push (the
capture point has run away by ``e^(ω0·Δt)`` by then), and N such steps in a row:

    d0 = r,   dN = (dN−1 − r + l)·e^(−ω0·Δt) + r,   pN = m·ω0·dN

These are ceilings, not predictions: the pendulum has no rotational inertia, the push is
instantaneous, the foot lands at its full reach and the step starts at the push. A policy's
largest survivable impulse as a fraction of the one-step bound says how much of what a step
can give it gets.

:func:`model_capturability` reads ``m``, ``z``, the support polygon (the two soles at the
``home`` keyframe) and the leg's largest step in each direction (by the leg IK) from the
model itself, so another robot gets its own bounds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from pushbench.envs.robot.leg_ik import IKUnreachableError
from pushbench.envs.robot.motion_engine import MotionEngine
from pushbench.envs.robot.spec import SIDES, RobotSpec

G = 9.81
STEPS: tuple[int, ...] = (0, 1, 2)


def step_bounds(
    mass: float, com_height: float, r: float, reach: float, step_time: float, steps: int = 2
) -> list[float]:
    """``[p0, p1, …, p_steps]`` in N·s for support margin ``r`` m, step reach ``reach`` m
    (the docstring's ``l``) and step time ``step_time`` s (the module docstring's recursion)."""
    for name, value in (("mass", mass), ("com_height", com_height)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    for name, value in (("r", r), ("reach", reach), ("step_time", step_time)):
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    if not (isinstance(steps, int) and steps >= 0):
        raise ValueError(f"steps must be an int >= 0, got {steps!r}")
    w0 = math.sqrt(G / com_height)
    decay = math.exp(-w0 * step_time)
    d = [r]
    for _ in range(steps):
        d.append((d[-1] - r + reach) * decay + r)
    return [mass * w0 * dk for dk in d]


def ray_to_hull(points: np.ndarray, origin: Sequence[float], direction_deg: float) -> float:
    """Distance from ``origin`` (inside the convex hull of ``points``, (n, 2)) to the hull's
    edge along ``direction_deg`` (0 = +x, 90 = +y)."""
    u = np.array([math.cos(math.radians(direction_deg)), math.sin(math.radians(direction_deg))])
    pts = np.asarray(points, dtype=np.float64) - np.asarray(origin, dtype=np.float64)
    # The hull's support function in every edge normal bounds the ray: for a convex polygon
    # {q : n_i·q <= h_i}, the ray t·u leaves it at min over n_i·u > 0 of h_i / (n_i·u).
    from scipy.spatial import ConvexHull

    hull = ConvexHull(pts)
    best = math.inf
    for a, b, c in hull.equations:  # a·x + b·y + c <= 0 inside
        nu = a * u[0] + b * u[1]
        if nu > 1e-12:
            best = min(best, -c / nu)
    if not (best >= 0 and math.isfinite(best)):
        raise ValueError(f"origin {tuple(origin)} is not inside the support polygon")
    return float(best)


@dataclass(frozen=True)
class Capturability:
    """A robot's pendulum parameters and its 0/1/2-step bounds per push direction."""

    mass: float  # kg
    com_height: float  # m, at ``home``
    step_time: float  # s, from the push to the step's landing (the executor's fastest)
    margin_by_direction: dict[str, float]  # r, m
    reach_by_direction: dict[str, float]  # l, m: how much one step moves the support edge
    bound_by_direction: dict[str, dict[str, float]]  # direction -> {"0","1","2"} -> N·s

    @property
    def omega0(self) -> float:
        return math.sqrt(G / self.com_height)

    def mean_bound(self, steps: int) -> float:
        """The bound for ``steps`` steps, averaged over the directions (N·s)."""
        return float(np.mean([b[str(steps)] for b in self.bound_by_direction.values()]))


def _foot_corners(model: mujoco.MjModel, data: mujoco.MjData, geom: str) -> np.ndarray:
    """The sole's four corners (x, y) of a box foot geom, in the world."""
    g = model.geom(geom).id
    if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_BOX:
        raise ValueError(f"foot geom {geom!r} is not a box; the support polygon needs one")
    hx, hy, hz = model.geom_size[g]
    rot = data.geom_xmat[g].reshape(3, 3)
    corners = [data.geom_xpos[g] + rot @ np.array([sx * hx, sy * hy, -hz]) for sx in (-1, 1)
               for sy in (-1, 1)]  # fmt: skip
    return np.array([c[:2] for c in corners])


def model_capturability(
    spec: RobotSpec,
    step_time: float,
    directions: Sequence[float] = tuple(45.0 * k for k in range(8)),
    model: mujoco.MjModel | None = None,
    leg_height: float | None = None,
) -> Capturability:
    """The bounds of ``spec``'s robot standing at its ``home`` keyframe.

    ``r`` is the ray from the CoM's ground projection to the edge of the two soles' convex
    hull; a step with the leg on the push's side (the right one for a sagittal push) moves
    that foot as far along the push direction as the leg IK reaches with the trunk at the
    stand height (bisection to 1 mm), and ``l`` is how much that moves the hull's edge.
    ``leg_height`` is that stand height (m; None: the default
    :class:`~pushbench.envs.robot.motion_config.WalkConfig`'s, the kid-size robot's);
    :meth:`~pushbench.envs.robot.entry.Robot.capturability` passes its robot's own.
    """
    model = spec.load_model() if model is None else model
    data = mujoco.MjData(model)
    key = model.key(spec.home_key).id
    mujoco.mj_resetDataKeyframe(model, data, key)
    mujoco.mj_forward(model, data)
    mass = float(np.sum(model.body_mass))
    com = data.subtree_com[0].copy()
    ground = min(float(data.site_xpos[model.site(spec.legs[s].sole_site).id][2]) for s in SIDES)
    com_height = float(com[2] - ground)
    feet = {s: _foot_corners(model, data, spec.legs[s].foot_geom) for s in SIDES}
    hull = np.vstack(list(feet.values()))

    engine = MotionEngine(model, spec)
    height = engine.walk_config.leg_height if leg_height is None else leg_height
    stand = engine._stand_feet(height)  # the engine's own stand posture

    def reachable(side: str, dx: float, dy: float) -> bool:
        f = dict(stand)
        f[side] = type(stand[side])(stand[side].x + dx, stand[side].y + dy, stand[side].z)
        try:
            engine.ctrl_from_feet(f)
        except IKUnreachableError:
            return False
        return True

    margins, reaches, bounds = {}, {}, {}
    for d in directions:
        ux, uy = math.cos(math.radians(d)), math.sin(math.radians(d))
        side = "left" if uy > 1e-9 else "right"
        lo, hi = 0.0, 0.5
        while hi - lo > 1e-3:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if reachable(side, mid * ux, mid * uy) else (lo, mid)
        moved = {s: c + (np.array([lo * ux, lo * uy]) if s == side else 0.0) for s, c in
                 feet.items()}  # fmt: skip
        r = ray_to_hull(hull, com[:2], d)
        l_eff = ray_to_hull(np.vstack(list(moved.values())), com[:2], d) - r
        key_d = f"{d:g}"
        margins[key_d], reaches[key_d] = r, l_eff
        values = step_bounds(mass, com_height, r, l_eff, step_time, steps=max(STEPS))
        bounds[key_d] = {str(k): values[k] for k in STEPS}
    return Capturability(mass, com_height, step_time, margins, reaches, bounds)
