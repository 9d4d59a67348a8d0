"""The collision ball: a free body added to a robot's scene, parked out of reach until thrown.

Robot-agnostic: :func:`add_projectile` works on any scene MJCF whose robot geoms collide with
free bodies of contype 1 (the kid-size convention: robot contype 2 / conaffinity 1). The
disturbance manager finds the ball by :data:`PROJECTILE_BODY` and :data:`PROJECTILE_GEOM`.
"""

from __future__ import annotations

import math

import mujoco

from pushbench.envs.robot.spec import RobotSpec

__all__ = [
    "COLLISION_RADIUS",
    "PARK_POS",
    "PHYSICS_TIMESTEP",
    "PROJECTILE_BODY",
    "PROJECTILE_GEOM",
    "PROJECTILE_MASS",
    "add_projectile",
    "load_model_with_projectile",
]

PHYSICS_TIMESTEP = 0.002
"""s, the shipped scenes' physics step (``<option timestep>``): what a Collision's speed is
checked against when it is made (the env checks the model's own again)."""
COLLISION_RADIUS = 0.05
"""m, the ball's default radius (a Collision's, and the one RandomPushes' balls have)."""

PROJECTILE_BODY = "projectile"
PROJECTILE_GEOM = "projectile"
PROJECTILE_MASS = 0.4
"""kg in the compiled model; a collision sets its own mass at launch."""
PARK_POS: tuple[float, float, float] = (0.0, 0.0, 50.0)
"""Where the ball waits: 50 m straight above the origin, out of reach of any episode."""


def add_projectile(
    spec: mujoco.MjSpec, radius: float = COLLISION_RADIUS, mass: float = PROJECTILE_MASS
) -> None:
    """Add the collision ball (free body ``projectile``) to a scene spec, parked.

    Parking choice: the ball floats at :data:`PARK_POS` with ``gravcomp = 1`` (gravity
    cancelled) and zero velocity, so it stays there exactly, touches nothing and costs only its
    6 decoupled dofs and a trivial gravity-compensation force; the manager switches
    ``model.body_gravcomp`` off at launch and back on when it parks the ball again. (Resting it
    on the floor far away would keep a floor contact in the solver at every step.) Its cost
    unused is that of 6 more dofs in the solver: measured 43.6 vs 41.1 µs per physics step for
    the kid-size robot standing (+6 %), so build it only where collisions can happen.

    The model statistics (``extent``, ``center``, ``meansize``, ``meanmass``: the renderer's
    and the viewer's scales) are frozen at the robot-only values so that a ball parked 50 m
    away does not change how the scene is drawn. Every keyframe's ``qpos`` (and
    ``qvel`` where given) is extended with the parked pose, so ``home`` still loads.
    """
    if not (isinstance(radius, int | float) and math.isfinite(radius) and 0 < radius <= 0.15):
        raise ValueError(f"radius must be in (0, 0.15] m, got {radius!r}")
    if not (isinstance(mass, int | float) and math.isfinite(mass) and mass > 0):
        raise ValueError(f"mass must be a finite number > 0 kg, got {mass!r}")
    if any(b.name == PROJECTILE_BODY for b in spec.bodies):
        raise ValueError(f"the spec already has a body named {PROJECTILE_BODY!r}")
    robot_only = spec.compile()  # for its nq and statistics
    for name in ("meanmass", "meansize", "extent"):
        setattr(spec.stat, name, float(getattr(robot_only.stat, name)))
    spec.stat.center = robot_only.stat.center.copy()
    # Appended as the last child of the world: its 7 qpos / 6 qvel come last.
    body = spec.worldbody.add_body(name=PROJECTILE_BODY, pos=list(PARK_POS), gravcomp=1.0)
    body.add_freejoint(name=PROJECTILE_BODY)
    body.add_geom(
        name=PROJECTILE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[radius, 0.0, 0.0],
        mass=mass,
        contype=1,
        conaffinity=3,
        condim=3,
        rgba=[0.9, 0.3, 0.1, 1.0],
    )
    for key in spec.keys:
        if len(key.qpos) == robot_only.nq:
            key.qpos = [*key.qpos, *PARK_POS, 1.0, 0.0, 0.0, 0.0]
        if len(key.qvel) == robot_only.nv:
            key.qvel = [*key.qvel, *([0.0] * 6)]


def load_model_with_projectile(
    robot_spec: RobotSpec, radius: float = COLLISION_RADIUS
) -> mujoco.MjModel:
    """The robot's scene plus the parked collision ball, checked against the spec."""
    spec = mujoco.MjSpec.from_file(str(robot_spec.scene_xml))
    add_projectile(spec, radius=radius)
    model = spec.compile()
    robot_spec.validate_against(model)
    return model
