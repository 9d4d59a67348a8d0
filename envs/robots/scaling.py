"""Froude scaling: a new robot's configs from a reference robot's, one rule per field.

Two robots of the same shape, legs in the ratio ``L`` and both under gravity, move alike
when their Froude number v² / (g l) is the same: lengths scale by ``L``, times by ``√L``,
velocities by ``√L``, accelerations and angles not at all, frequencies and angular rates
by ``1/√L``, angular accelerations by ``1/L``. :data:`RULES` gives every field of every
config a robot carries its quantity; :func:`froude_scale` applies them. A scaled robot is a
starting point: its gait is then tuned on it (``pushbench tune-motion``) and its reflex on its
training split (``pushbench tune-reflex``), as the teen-size robot's were.
"""

from __future__ import annotations

import dataclasses
import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pushbench.envs.robot.entry import Robot
from pushbench.envs.robot.falls import FallCriteria
from pushbench.envs.robot.motion_config import (
    CaptureStepConfig,
    KickConfig,
    LungeConfig,
    WalkConfig,
)
from pushbench.envs.robot.reflex_defaults import REFLEX_DEFAULTS
from pushbench.envs.robot.spec import RobotSpec

# The exponent of L for each quantity (L ** exponent).
QUANTITIES: dict[str, float] = {
    "length": 1.0,
    "time": 0.5,
    "velocity": 0.5,
    "frequency": -0.5,
    "angular_velocity": -0.5,
    "acceleration": 0.0,
    "angular_acceleration": -1.0,
    "angle": 0.0,
    "angle_per_velocity": -0.5,  # rad per m/s
    "length_per_velocity": 0.5,  # m per m/s: a time
    "ratio": 0.0,  # gains, fractions and dimensionless limits
    "count": 0.0,  # whole numbers (steps, cycles)
    "flag": 0.0,  # booleans and names
}
_KICK_KEYFRAME = ("time", "length", "length", "length", "angle", "angle")
RULES: dict[str, dict[str, Any]] = {
    "WalkConfig": {
        "step_frequency": "frequency",
        "swing_fraction": "ratio",
        "foot_lift": "length",
        "swing_ground_margin": "ratio",
        "lateral_sway": "length",
        "foot_spread": "length",
        "leg_height": "length",
        "trunk_lean": "angle",
        "lean_per_vx": "angle_per_velocity",
        "start_cycles": "count",
        "accel_limit": ("acceleration", "acceleration", "angular_acceleration"),
        "vx_range": "velocity",
        "vy_range": "velocity",
        "yaw_rate_range": "angular_velocity",
        "combined_limit": "ratio",
    },
    "KickConfig": {"leg_height": "length", "keyframes": ("keyframes", _KICK_KEYFRAME)},
    "LungeConfig": {
        "shift_time": "time",
        "shift": "length",
        "swing_time": "time",
        "lift": "length",
        "hold_time": "time",
        "return_time": "time",
        "settle_time": "time",
        "refractory_time": "time",
        "walk_window": "time",
        "max_offset": "length",
        "hip_gain": "ratio",
        "max_hip_lean": "angle",
    },
    "CaptureStepConfig": {
        "max_offset": "length",
        "min_width": "length",
        "sweep": "ratio",
        "retarget_until": "ratio",
        "cadence": "ratio",
        "release_time": "time",
        "max_steps": "count",
        "refractory_time": "time",
        "settle_time": "time",
        "min_lateral": "length",
        "level_gain": "ratio",
        "level_pitch_gain": "ratio",
        "level_time_constant": "time",
        "unloaded_leg_ratio": "ratio",
        "push_off_depth": "length",
        "push_off_fraction": "ratio",
        "attitude_lead_s": "time",
        "walk_steer_steps": "count",
        "walk_hip_gain": "ratio",
        "max_walk_hip_lean": "angle",
        "ankle_gain": "ratio",
    },
    "FallCriteria": {"max_tilt": "angle", "min_trunk_height": "length", "non_foot_contact": "flag"},
    # The reflex's parameters (pushbench.baselines.reflex.ReflexParams; plain names here,
    # envs does not import baselines, and their defaults are REFLEX_DEFAULTS): Robot.reflex
    # holds the scaled values that differ.
    "ReflexParams": {
        "pendulum_height": "length",
        "step_gain": "ratio",
        "min_step": "length",
        "neutral_time_constant": "time",
        "min_lateral": "length",
        "trigger_scale": "ratio",
        "latency_s": "time",
        "continue_offset": "length",
        "tilt_source": "flag",
        "capture_trigger": "length",
        "walk_capture_trigger": "length",
        "capture_trigger_per_speed": "length_per_velocity",
        "stand_capture_trigger": "length",
    },
    "Robot": {
        "max_step_offset": "length",
        "walk_command": ("velocity", "velocity", "angular_velocity"),
        "push_height": "length",
    },
}
"""Config class name -> field -> its quantity (a name of :data:`QUANTITIES`, a tuple of them
per element, or ``("keyframes", per-column quantities)``). A test holds it to every field."""


def factor(quantity: str, length_ratio: float) -> float:
    """What a value of ``quantity`` is multiplied by when lengths scale by ``length_ratio``."""
    if quantity not in QUANTITIES:
        raise ValueError(f"quantity must be one of {sorted(QUANTITIES)}, got {quantity!r}")
    return length_ratio ** QUANTITIES[quantity]


def _scale_value(value: Any, rule: Any, length_ratio: float) -> Any:
    if isinstance(rule, tuple) and rule and rule[0] == "keyframes":
        return tuple(_scale_value(tuple(row), tuple(rule[1]), length_ratio) for row in value)
    if isinstance(rule, tuple):
        return tuple(_scale_value(v, q, length_ratio) for v, q in zip(value, rule, strict=True))
    if rule in ("count", "flag") or isinstance(value, bool):
        return value
    if isinstance(value, tuple):  # a (min, max) range of one quantity
        return tuple(_scale_value(v, rule, length_ratio) for v in value)
    return float(value) * factor(rule, length_ratio)


def scale_config(config: Any, length_ratio: float) -> Any:
    """A config dataclass with every field scaled by its rule in :data:`RULES`."""
    rules = RULES[type(config).__name__]
    changes = {
        f.name: _scale_value(getattr(config, f.name), rules[f.name], length_ratio)
        for f in dataclasses.fields(config)
    }
    return dataclasses.replace(config, **changes)


def scale_reflex(
    reflex: Mapping[str, Any], defaults: Mapping[str, Any], length_ratio: float
) -> dict:
    """``Robot.reflex`` for the scaled robot: every ReflexParams field whose scaled value
    differs from ``defaults`` (the reference robot's reflex values over ReflexParams')."""
    rules = RULES["ReflexParams"]
    merged = {**defaults, **reflex}
    out = {}
    for name, value in merged.items():
        scaled = _scale_value(value, rules[name], length_ratio)
        if scaled != defaults.get(name):
            out[name] = scaled
    return out


def froude_scale(
    reference: Robot,
    spec: RobotSpec,
    length_ratio: float,
    reflex_defaults: Mapping[str, Any] | None = None,
    **overrides: Any,
) -> Robot:
    """``reference``'s configs scaled to a robot whose legs are ``length_ratio`` times as
    long, on ``spec``; ``overrides`` replace whole Robot fields after scaling (a tuned walk,
    its own seed block). ``reflex_defaults``: ReflexParams' defaults as a mapping (pass
    :data:`REFLEX_DEFAULTS`, which needs no ``baselines`` import), needed to scale the reflex's
    parameters; without it the reference's ``reflex`` dict is kept unscaled."""
    if not (isinstance(length_ratio, int | float) and math.isfinite(length_ratio)):
        raise ValueError(f"length_ratio must be a finite number, got {length_ratio!r}")
    if not 0.1 <= length_ratio <= 10.0:
        raise ValueError(f"length_ratio must be in [0.1, 10], got {length_ratio!r}")
    robot_rules = RULES["Robot"]
    scaled = dataclasses.replace(
        reference,
        spec=spec,
        walk=scale_config(reference.walk, length_ratio),
        kick=scale_config(reference.kick, length_ratio),
        lunge=scale_config(reference.lunge, length_ratio),
        capture=scale_config(reference.capture, length_ratio),
        falls=scale_config(reference.falls, length_ratio),
        reflex=scale_reflex(reference.reflex, reflex_defaults or {}, length_ratio)
        if reflex_defaults is not None
        else dict(reference.reflex),
        **{
            name: _scale_value(getattr(reference, name), rule, length_ratio)
            for name, rule in robot_rules.items()
        },
    )
    return dataclasses.replace(scaled, **overrides) if overrides else scaled


# MJCF attributes and the power of L they scale by, per element (same density, same g): a
# length L, a mass L^3, an inertia L^5, a torque (m g l) L^4, a joint damping (torque per
# rad/s) L^4.5, a servo's kp (torque per rad) L^4 and kv L^4.5. Angles, friction
# coefficients, gear ratios and the physics options are unchanged.
MJCF_RULES: dict[str, dict[str, float]] = {
    "geom": {"pos": 1, "size": 1, "fromto": 1, "mass": 3},
    "body": {"pos": 1},
    "inertial": {"pos": 1, "mass": 3, "diaginertia": 5, "fullinertia": 5},
    "site": {"pos": 1, "size": 1, "fromto": 1},
    "camera": {"pos": 1},
    "light": {"pos": 1},
    "joint": {"pos": 1, "damping": 4.5, "armature": 5, "frictionloss": 4, "stiffness": 4},
    "position": {"kp": 4, "kv": 4.5, "forcerange": 4},
    "motor": {"forcerange": 4},
}


def _scaled_numbers(text: str, power: float, length_ratio: float) -> str:
    k = length_ratio**power
    return " ".join(repr(float(v) * k) for v in text.split())


def scale_mjcf(scene_xml: str | Path, out_dir: str | Path, length_ratio: float, name: str) -> Path:
    """Write ``scene_xml`` and the files it includes, Froude-scaled by ``length_ratio``
    (:data:`MJCF_RULES`; the ``home`` key's root height scales with the lengths), into
    ``out_dir``, the robot renamed ``name``; returns the new scene's path. The model is a
    robot of the same shape and density, which a scaled robot entry (:func:`froude_scale`)
    can drive."""
    if not (isinstance(length_ratio, int | float) and 0.1 <= length_ratio <= 10.0):
        raise ValueError(f"length_ratio must be in [0.1, 10], got {length_ratio!r}")
    src = Path(scene_xml)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    def rewrite(path: Path) -> None:
        tree = ET.parse(path)
        root = tree.getroot()
        if root.get("model"):
            root.set("model", f"{name}_scene" if root.get("model", "").endswith("_scene") else name)
        for element in root.iter():
            for attr, power in MJCF_RULES.get(element.tag, {}).items():
                if attr in element.attrib:
                    element.set(attr, _scaled_numbers(element.get(attr, ""), power, length_ratio))
            if element.tag == "key" and "qpos" in element.attrib:
                q = element.get("qpos", "").split()
                q[:3] = [repr(float(v) * length_ratio) for v in q[:3]]  # the free root's xyz
                element.set("qpos", " ".join(q))
            if element.tag == "include":
                rewrite(path.parent / element.get("file", ""))
        tree.write(out / path.name, encoding="unicode")

    rewrite(src)
    return out / src.name


__all__ = [
    "MJCF_RULES",
    "QUANTITIES",
    "REFLEX_DEFAULTS",
    "RULES",
    "factor",
    "froude_scale",
    "scale_config",
    "scale_mjcf",
    "scale_reflex",
]

# Every config class the table covers, for the test that holds it to their fields.
CONFIG_CLASSES = (WalkConfig, KickConfig, LungeConfig, CaptureStepConfig, FallCriteria)
