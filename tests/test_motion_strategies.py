"""The balance strategies and foot-pose helpers of the motion engine, function by function.

The engine's tests (``test_capture_step``, ``test_motion_engine``) drive these through whole
recoveries at the default gains; these pin the formulas themselves at gains and inputs the
defaults never reach (a gain of exactly 1, a cap that binds, a zero offset, a foot turned
about one axis only), where a slip would change a recovery without toppling any robot in
those tests (docs/mutation_testing.md: the mutants they killed).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pushbench.envs.robot.ankle_strategy import ankle_pitch
from pushbench.envs.robot.attitude_reference import attitude_error, track_held_posture
from pushbench.envs.robot.foot_target import FootTarget, lerp_foot, smoothstep, swing_foot, unit
from pushbench.envs.robot.hip_strategy import lunge_hip_lean, walking_hip_lean
from pushbench.envs.robot.leg_ik import LegGeometry
from pushbench.envs.robot.leg_pose import leg_pose
from pushbench.envs.robot.levelling import levelling_tilt
from pushbench.envs.robot.motion_config import CaptureStepConfig, LungeConfig


# --------------------------------------------------------------------------- ankle strategy
@pytest.mark.parametrize("gain", [0.5, 1.0, 2.0])
def test_ankle_pitch_is_the_gain_times_the_pitch_error(gain) -> None:
    """If this fails, the stance feet pitch by something other than ``ankle_gain`` times the
    trunk's pitch error (a gain of exactly 1 switched the strategy off, or the roll was used)."""
    cfg = CaptureStepConfig(ankle_gain=gain)
    assert ankle_pitch(cfg, (0.3, -0.2)) == gain * -0.2
    assert ankle_pitch(cfg, None) == 0.0
    assert ankle_pitch(CaptureStepConfig(ankle_gain=0.0), (0.3, -0.2)) == 0.0


# --------------------------------------------------------------------------- hip strategy
def test_walking_hip_lean_is_the_gain_times_the_pitch_error_within_its_cap() -> None:
    """If this fails, a walking recovery bends at the hips by the wrong amount: not
    ``walk_hip_gain`` times the pitch error (at a gain of exactly 1 too), or past
    ``max_walk_hip_lean`` either way, or with an estimate missing."""
    cfg = CaptureStepConfig(walk_hip_gain=1.0, max_walk_hip_lean=0.3)
    assert walking_hip_lean(cfg, (0.5, 0.1)) == 0.1
    assert walking_hip_lean(cfg, (0.5, -0.1)) == -0.1
    assert walking_hip_lean(cfg, (0.0, 0.5)) == 0.3  # capped forward
    assert walking_hip_lean(cfg, (0.0, -0.5)) == -0.3  # and back
    assert walking_hip_lean(cfg, None) == 0.0
    assert walking_hip_lean(CaptureStepConfig(walk_hip_gain=0.0), (0.0, 0.5)) == 0.0
    assert walking_hip_lean(CaptureStepConfig(walk_hip_gain=2.0), (0.0, 0.1)) == 0.2


def test_lunge_hip_lean_takes_the_gain_times_the_pitch_change_off_the_lean() -> None:
    """If this fails, the lunge's trunk lean during its hold does not follow the pitch
    change since the lunge began (``hip_gain`` times it, capped at ``max_hip_lean`` either
    way), or it leans without an estimate."""
    cfg = LungeConfig(hip_gain=2.0, max_hip_lean=0.3)
    assert lunge_hip_lean(0.1, cfg, (0.4, 0.25), (0.2, 0.2)) == pytest.approx(0.1 - 0.1)
    assert lunge_hip_lean(0.1, cfg, (0.4, 0.15), (0.2, 0.2)) == pytest.approx(0.1 + 0.1)
    assert lunge_hip_lean(0.1, cfg, (0.0, 0.6), (0.0, 0.1)) == pytest.approx(0.1 - 0.3)
    assert lunge_hip_lean(0.1, cfg, (0.0, -0.4), (0.0, 0.1)) == pytest.approx(0.1 + 0.3)
    assert lunge_hip_lean(0.1, cfg, None, (0.0, 0.1)) == 0.1
    assert lunge_hip_lean(0.1, cfg, (0.0, 0.1), None) == 0.1


# --------------------------------------------------------------------------- levelling
def test_levelling_tilt_scales_roll_and_pitch_by_their_own_gains() -> None:
    """If this fails, the swing foot is levelled by the wrong part of the trunk's tilt (a
    gain applied to the other axis, levelling skipped at gains of 1 or with one gain 0), or
    levelled without an estimate or with both gains 0."""
    err = (0.2, -0.1)
    assert levelling_tilt(CaptureStepConfig(level_gain=1.0, level_pitch_gain=1.0), err) == err
    assert levelling_tilt(CaptureStepConfig(level_gain=0.5, level_pitch_gain=0.0), err) == (
        0.1,
        0.0,
    )
    assert levelling_tilt(CaptureStepConfig(level_gain=0.0, level_pitch_gain=1.5), err) == (
        0.0,
        -0.1 * 1.5,
    )
    assert levelling_tilt(CaptureStepConfig(level_gain=0.0, level_pitch_gain=0.0), err) is None
    assert levelling_tilt(CaptureStepConfig(), None) is None


@pytest.mark.parametrize("tilt", [0.025, 0.361])
@pytest.mark.parametrize("side", [-1.0, 1.0])
def test_untilt_survives_a_foot_at_ninety_degrees_of_pitch_to_the_trunk(tilt, side) -> None:
    """At these tilts the rotation's ``[2][0]`` element rounds to just past ±1: if this fails,
    ``untilt`` no longer clamps it before ``asin`` and raises a math domain error (or returns
    a pitch other than ∓90°) for a foot turned a right angle to the trunk."""
    from pushbench.envs.robot.levelling import untilt

    f = untilt(FootTarget(0.0, 0.0, -0.3, 0.0, tilt + side * math.pi / 2, 0.0), 0.0, tilt)
    assert f.pitch == pytest.approx(side * math.pi / 2, abs=1e-7)


# --------------------------------------------------------------------------- held posture
def test_held_posture_starts_at_the_estimate_and_follows_it_unless_stepping() -> None:
    """If this fails, the posture a recovery's tilt is measured from is wrong: not the first
    estimate, not a running mean with ``dt / time_constant`` per period, updated while a
    step is under way, or dropped when an estimate is missing."""
    assert track_held_posture(None, None, False, 0.01, 0.5) is None
    held = track_held_posture(None, (0.1, 0.2), False, 0.01, 0.5)
    assert held == [0.1, 0.2]
    same = track_held_posture(held, (0.6, -0.3), False, 0.01, 0.5)
    assert same is held  # updated in place
    a = 0.01 / 0.5
    assert held == [0.1 + a * 0.5, 0.2 + a * -0.5]
    before = list(held)
    assert track_held_posture(held, (5.0, 5.0), True, 0.01, 0.5) == before  # stepping
    assert track_held_posture(held, None, False, 0.01, 0.5) == before


def test_attitude_error_is_the_estimate_less_the_held_posture() -> None:
    """If this fails, the strategies act on something other than the trunk's tilt away from
    the held posture (a sum, or an error made up before the first estimate)."""
    assert attitude_error((0.3, 0.1), [0.1, 0.4]) == pytest.approx((0.2, -0.3))
    assert attitude_error(None, [0.1, 0.4]) is None
    assert attitude_error((0.3, 0.1), None) is None


# --------------------------------------------------------------------------- foot paths
def test_foot_target_turns_default_to_zero() -> None:
    """If this fails, a foot target given by position alone is turned."""
    f = FootTarget(0.1, 0.2, -0.3)
    assert (f.yaw, f.pitch, f.roll) == (0.0, 0.0, 0.0)


def test_smoothstep_is_the_clamped_cubic_ramp() -> None:
    """If this fails, the feet's paths start or end with a jump or a velocity: the ramp is
    not ``3s² - 2s³`` on [0, 1], held at 0 below and at 1 above."""
    for s in (0.0, 0.25, 0.5, 0.8, 1.0):
        assert smoothstep(s) == pytest.approx(3 * s**2 - 2 * s**3, abs=1e-15)
    assert smoothstep(-0.5) == 0.0
    assert smoothstep(1.5) == 1.0


def test_lerp_foot_moves_every_field_by_the_fraction() -> None:
    """If this fails, a foot moving between two poses moves some field the wrong way or by
    the wrong fraction (each of x, y, z, yaw, pitch, roll is checked on its own)."""
    a = FootTarget(0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    b = FootTarget(1.1, -0.8, 2.3, -0.6, 1.5, -1.4)
    f = lerp_foot(a, b, 0.25)
    want = [u + (v - u) * 0.25 for u, v in zip(vars(a).values(), vars(b).values(), strict=True)]
    assert list(vars(f).values()) == pytest.approx(want, abs=1e-15)


def test_swing_foot_lifts_then_moves_then_places() -> None:
    """If this fails, the swing foot's path is not lift-move-place: it moves horizontally
    before 10 % or after 90 % of the swing, does not reach its apex of ``lift`` above the
    straight line at half the swing, or does not start and end on the two poses."""
    a, b = FootTarget(0.0, 0.1, -0.3, 0.0), FootTarget(0.2, 0.05, -0.28, 0.3)
    lift = 0.04
    for s in (0.0, 0.05, 0.1):
        f = swing_foot(a, b, s, lift)
        assert (f.x, f.y, f.yaw) == (a.x, a.y, a.yaw)
    for s in (0.9, 0.95, 1.0):
        f = swing_foot(a, b, s, lift)
        assert (f.x, f.y, f.yaw) == pytest.approx((b.x, b.y, b.yaw), abs=1e-15)
    mid = swing_foot(a, b, 0.5, lift)
    assert mid.x == pytest.approx(a.x + (b.x - a.x) * 0.5)
    assert mid.z == pytest.approx(a.z + (b.z - a.z) * 0.5 + lift)
    quarter = swing_foot(a, b, 0.25, lift)
    s_h = (0.25 - 0.1) / 0.8
    assert quarter.x == pytest.approx(b.x * (3 * s_h**2 - 2 * s_h**3))
    assert quarter.z == pytest.approx(
        a.z + (b.z - a.z) * smoothstep(0.25) + lift * 0.5 * (1 - math.cos(math.pi / 2))
    )
    assert swing_foot(a, b, 0.0, lift).z == a.z
    assert swing_foot(a, b, 1.0, lift).z == pytest.approx(b.z, abs=1e-15)
    assert swing_foot(a, b, 1.3, lift).z == pytest.approx(b.z, abs=1e-15)  # held past the end


def test_unit_is_the_direction_of_any_nonzero_offset() -> None:
    """If this fails, a step offset's direction is wrong, short offsets (under 1 m: all of
    them) get no direction, or no offset divides by zero."""
    assert unit(0.03, -0.04) == pytest.approx((0.6, -0.8))
    assert unit(3.0, 4.0) == pytest.approx((0.6, 0.8))
    assert unit(0.0, 0.0) == (0.0, 0.0)


# --------------------------------------------------------------------------- leg pose
def _geom() -> LegGeometry:
    z6 = np.zeros(6)
    return LegGeometry("left", np.array([0.01, 0.05, -0.1]), 0.12, 0.12, 0.03, z6, z6)


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@pytest.mark.parametrize(
    "turn",
    [
        (0.0, 0.0, 0.0),
        (0.3, 0.0, 0.0),
        (0.0, 0.3, 0.0),
        (0.0, 0.0, 0.3),
        (1.0, 0.0, 0.0),
        (0.0, 1.0, 0.0),
        (0.0, 0.0, 1.0),
        (0.2, -0.1, 0.15),
    ],
)
def test_leg_pose_is_the_foot_target_seen_from_the_leaning_trunk(turn) -> None:
    """Against numpy's matrices: the sole is ``Ry(lean)ᵀ p - hip`` and the foot rotation
    ``Ry(lean)ᵀ Rz Ry Rx``. If this fails, the leg IK is aimed at the wrong pose, e.g. for a
    foot turned about one axis only, by any angle (the shortcut for an unturned foot taken
    for it)."""
    from scipy.spatial.transform import Rotation

    geom, lean = _geom(), 0.2
    f = FootTarget(0.05, 0.08, -0.3, *turn)
    sole, rot = leg_pose(geom, f, math.cos(lean), math.sin(lean))
    rt = _ry(lean).T
    want_sole = rt @ np.array([f.x, f.y, f.z]) - geom.hip_point
    assert sole == pytest.approx(want_sole.tolist(), abs=1e-15)
    r_foot = Rotation.from_euler("ZYX", list(turn)).as_matrix()
    assert np.array(rot) == pytest.approx(rt @ r_foot, abs=1e-15)
