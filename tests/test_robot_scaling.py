"""Froude scaling (envs/robots/scaling.py): one rule per config field, checked against the
configs' own fields, against the invariants Froude similarity is defined by, and against the
teen-size robot, whose configs started as the kid-size ones scaled by 1.85."""

from __future__ import annotations

import dataclasses
import math

import pytest

from pushbench.baselines.reflex import ReflexParams
from pushbench.envs.robots import Robot, get_robot
from pushbench.envs.robots.scaling import (
    CONFIG_CLASSES,
    QUANTITIES,
    RULES,
    factor,
    froude_scale,
    scale_config,
)

G = 9.81
KID = get_robot("kidsize")
TEEN = get_robot("teensize")
REFLEX_DEFAULTS = dataclasses.asdict(ReflexParams())
TEEN_RATIO = 1.85  # its straight legs, 0.51 / 0.275 m
# Teen-size fields that are not the kid-size value Froude-scaled, and why. A field missing
# here that differs, or one listed that no longer differs, fails the test: the teen-size
# module and this table must agree on what was tuned.
TEENSIZE_DEVIATIONS: dict[str, str] = {
    "walk.swing_fraction": "tune-motion trial 14",
    "walk.foot_lift": "tune-motion trial 14",
    "walk.lateral_sway": "tune-motion trial 14",
    "walk.foot_spread": "tune-motion trial 14",
    "walk.trunk_lean": "tune-motion trial 14",
    "walk.lean_per_vx": "tune-motion trial 14",
    "walk.vx_range[1]": "bench-motion: 2 of 10 fell at the scaled 0.27 m/s",
    **{f"kick.keyframes[{i}][1]": "trunk shift over its wider-set support foot" for i in range(6)},
    "capture.level_pitch_gain": "held at 0.5 by its trigger search",
    "capture.walk_steer_steps": "rejected by its training split",
    "capture.push_off_depth": "left unscaled (Froude: 0.074 m); frozen under -v1",
    "capture.attitude_lead_s": "left unscaled (Froude: 0.054 s); frozen under -v1",
    "falls.min_trunk_height": "from its own geometry (sitting height)",
    "reflex.pendulum_height": "its CoM height at home",
    "reflex.walk_capture_trigger": "its training-split search",
    "reflex.capture_trigger_per_speed": "its training-split search",
    "reflex.stand_capture_trigger": "its training-split search",
}


def test_every_config_field_has_exactly_one_rule() -> None:
    """A new config field without a rule would keep the reference robot's value on every
    scaled robot, silently; a rule for a field that is gone hides a rename."""
    for cls in CONFIG_CLASSES:
        assert set(RULES[cls.__name__]) == {f.name for f in dataclasses.fields(cls)}, cls
    assert set(RULES["ReflexParams"]) == {f.name for f in dataclasses.fields(ReflexParams)}
    for table in RULES.values():
        for rule in table.values():
            names = rule[1] if isinstance(rule, tuple) and rule[0] == "keyframes" else rule
            for q in (names,) if isinstance(names, str) else names:
                assert q in QUANTITIES


def test_the_reflex_defaults_below_baselines_are_reflex_params_defaults() -> None:
    """If this fails, ``scaling.REFLEX_DEFAULTS`` (what a robot module of ``envs/robots/``
    scales the reflex from, as it may not import ``baselines``) has drifted from
    ``ReflexParams``' own defaults: a shipped scaled robot would get other reflex parameters
    than a plugin scaled with ``dataclasses.asdict(ReflexParams())``."""
    from pushbench.envs.robots.scaling import REFLEX_DEFAULTS as ENV_DEFAULTS

    assert list(ENV_DEFAULTS.items()) == list(REFLEX_DEFAULTS.items())
    assert list(ENV_DEFAULTS) == list(RULES["ReflexParams"])
    with pytest.raises(TypeError):
        ENV_DEFAULTS["pendulum_height"] = 1.0  # type: ignore[index]
    for ratio in (0.9, 1.85):
        assert froude_scale(KID, KID.spec, ratio, ENV_DEFAULTS) == froude_scale(
            KID, KID.spec, ratio, REFLEX_DEFAULTS
        )


def test_scaling_by_one_is_the_identity_and_scalings_compose() -> None:
    assert froude_scale(KID, KID.spec, 1.0, REFLEX_DEFAULTS) == KID
    for cls_config in (KID.walk, KID.kick, KID.lunge, KID.capture, KID.falls):
        twice = scale_config(scale_config(cls_config, 1.3), 1.4)
        once = scale_config(cls_config, 1.3 * 1.4)
        for (key, a), (_, b) in zip(_flat("", twice), _flat("", once), strict=True):
            assert a == pytest.approx(b, rel=1e-12), key


@pytest.mark.parametrize("ratio", [0.6, 1.85, 2.2])
def test_froude_similarity_is_what_scales(ratio: float) -> None:
    """The invariants that define Froude similarity, computed from the scaled values
    themselves: the walk's Froude number v^2 / (g l), its step frequency in pendulum time,
    the reflex's time constants over the pendulum's sqrt(z / g), and a time-per-speed
    trigger slope as a length over a speed."""
    s = froude_scale(KID, KID.spec, ratio, REFLEX_DEFAULTS)
    rk = {**REFLEX_DEFAULTS, **KID.reflex}
    rs = {**REFLEX_DEFAULTS, **s.reflex}

    def froude(walk) -> float:
        return walk.vx_range[1] ** 2 / (G * walk.leg_height)

    assert froude(s.walk) == pytest.approx(froude(KID.walk), rel=1e-12)
    period = lambda w: w.step_frequency * math.sqrt(w.leg_height / G)  # noqa: E731
    assert period(s.walk) == pytest.approx(period(KID.walk), rel=1e-12)
    tau = lambda r: r["neutral_time_constant"] / math.sqrt(r["pendulum_height"] / G)  # noqa: E731
    assert tau(rs) == pytest.approx(tau(rk), rel=1e-12)
    # capture_trigger_per_speed [m per m/s] x a walking speed is a length: scales by L.
    v_k, v_s = KID.walk.vx_range[1], s.walk.vx_range[1]
    trig = rs["capture_trigger_per_speed"] * v_s / (rk["capture_trigger_per_speed"] * v_k)
    assert trig == pytest.approx(ratio, rel=1e-12)
    assert s.walk.accel_limit[:2] == KID.walk.accel_limit[:2]  # g is the same on both
    assert s.capture.max_steps == KID.capture.max_steps  # counts do not scale
    assert factor("angular_acceleration", ratio) == pytest.approx(1 / ratio)


def _flat(prefix: str, value):
    if dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            yield from _flat(f"{prefix}.{f.name}", getattr(value, f.name))
    elif isinstance(value, tuple | list):
        for i, v in enumerate(value):
            yield from _flat(f"{prefix}[{i}]", v)
    else:
        yield prefix, value


def test_the_teen_size_robot_is_the_kid_size_scaled_except_where_tuned() -> None:
    """Every teen-size field is the kid-size one Froude-scaled by 1.85 (within 3 %: its
    values were rounded), or listed in TEENSIZE_DEVIATIONS with why."""
    scaled = froude_scale(KID, TEEN.spec, TEEN_RATIO, REFLEX_DEFAULTS)
    differs = set()
    parts = ("walk", "kick", "lunge", "capture", "falls", "max_step_offset", "walk_command")
    for part in (*parts, "push_height"):
        ours = dict(_flat(part, getattr(scaled, part)))
        theirs = dict(_flat(part, getattr(TEEN, part)))
        for key, a in ours.items():
            b = theirs[key]
            same = (
                math.isclose(a, b, rel_tol=0.03, abs_tol=1e-12) if isinstance(a, float) else a == b
            )
            if not same:
                differs.add(key)
    ra, rb = {**REFLEX_DEFAULTS, **scaled.reflex}, {**REFLEX_DEFAULTS, **TEEN.reflex}
    for key, a in ra.items():
        b = rb[key]
        if not (math.isclose(a, b, rel_tol=0.03) if isinstance(a, float) else a == b):
            differs.add(f"reflex.{key}")
    assert differs == set(TEENSIZE_DEVIATIONS)


def test_bad_ratios_are_refused() -> None:
    for bad in (0.0, -1.0, math.nan, 20.0):
        with pytest.raises(ValueError, match="length_ratio"):
            froude_scale(KID, KID.spec, bad)
    with pytest.raises(ValueError, match="quantity must be one of"):
        factor("mass", 2.0)
    assert isinstance(froude_scale(KID, KID.spec, 1.5), Robot)


def test_scale_mjcf_against_mujocos_compiled_model(tmp_path) -> None:
    """The scaled MJCF, as MuJoCo compiles it: mass x L^3, inertia x L^5, servo gains and
    torque limits x L^4, joint damping x L^4.5, armature x L^5, every body offset x L, the
    home key's root height x L, angles and the physics step unchanged."""
    import mujoco

    from pushbench.envs.robots.scaling import scale_mjcf

    ratio = 1.3
    path = scale_mjcf(KID.spec.scene_xml, tmp_path, ratio, "kid13")
    a = mujoco.MjModel.from_xml_path(str(KID.spec.scene_xml))
    b = mujoco.MjModel.from_xml_path(str(path))
    assert b.nbody == a.nbody and b.nu == a.nu and b.njnt == a.njnt
    assert b.body_subtreemass[0] == pytest.approx(a.body_subtreemass[0] * ratio**3, rel=1e-9)
    assert b.body_inertia == pytest.approx(a.body_inertia * ratio**5, rel=1e-9)
    assert b.body_pos == pytest.approx(a.body_pos * ratio, rel=1e-9, abs=1e-12)
    assert b.actuator_gainprm[:, 0] == pytest.approx(a.actuator_gainprm[:, 0] * ratio**4)
    assert b.actuator_forcerange == pytest.approx(a.actuator_forcerange * ratio**4)
    assert b.dof_damping[6:] == pytest.approx(a.dof_damping[6:] * ratio**4.5)
    assert b.dof_armature[6:] == pytest.approx(a.dof_armature[6:] * ratio**5)
    assert b.key_qpos[0][2] == pytest.approx(a.key_qpos[0][2] * ratio)
    assert b.key_qpos[0][3:] == pytest.approx(a.key_qpos[0][3:])
    assert b.jnt_range == pytest.approx(a.jnt_range)
    assert b.opt.timestep == a.opt.timestep


def test_a_froude_scaled_robot_stands_and_walks(tmp_path) -> None:
    """The kid-size robot and its configs scaled by 1.2 (MJCF and entry), untuned: it must
    stand and walk undisturbed, or the scaling rules do not describe one robot."""
    import gymnasium as gym

    from pushbench.envs.robots.scaling import scale_mjcf

    scene = scale_mjcf(KID.spec.scene_xml, tmp_path, 1.2, "kid12")
    spec = dataclasses.replace(KID.spec, name="kid12", scene_xml=scene)
    robot = froude_scale(KID, spec, 1.2, REFLEX_DEFAULTS)
    for env_id, kwargs in (
        ("pushbench/Stand-v1", {}),
        ("pushbench/Walk-v1", {"command": robot.walk_command}),
    ):
        env = gym.make(env_id, robot=robot, disturbances="none", **kwargs)
        env.reset(seed=0)
        for _ in range(500):
            _, _, terminated, _, info = env.step(env.action_space.sample() * 0)
            assert not terminated, f"{env_id}: {info['fall_cause']} at {info['time']}"
        env.close()
