"""The step controller: the one path by which the env and the reflex ask for steps."""

from __future__ import annotations

import math

import pytest

import pushbench  # noqa: F401  (registers the envs)
from pushbench.envs.robot.motion_engine import MotionEngine
from pushbench.envs.robot.step_controller import StepController
from pushbench.envs.robots.kidsize import SPEC


@pytest.fixture(scope="module")
def model():
    return SPEC.load_model()


def test_decode_scales_the_step_action_by_max_offset(model) -> None:
    steps = StepController(MotionEngine(model, SPEC), 0.1)
    assert steps.decode([1.0, 0.5, -0.25]) == (True, 0.05, -0.025)
    assert steps.decode([0.0, 0.5, -0.25])[0] is False  # trigger must be > 0
    assert steps.decode([-1.0, 1.0, 1.0])[0] is False


def test_request_reaches_the_engine_only_when_wanted(model) -> None:
    engine = MotionEngine(model, SPEC)
    engine.reset("stand")
    steps = StepController(engine, 0.1)
    steps.request(False, 0.03, 0.0, attitude=None)
    steps.ctrl(None)
    assert not engine.stepping
    steps.request(True, 0.03, 0.0, attitude=(0.0, 0.0))
    assert engine.stepping and engine.attitude_estimate == (0.0, 0.0)


def test_the_attitude_is_the_argument_of_the_period(model) -> None:
    """The engine keeps no attitude of its own between calls: each period's is the one passed."""
    engine = MotionEngine(model, SPEC)
    engine.reset("stand")
    steps = StepController(engine, 0.1)
    steps.ctrl((0.01, 0.02))
    assert engine.attitude_estimate == (0.01, 0.02)
    steps.ctrl(None)
    assert engine.attitude_estimate is None


@pytest.mark.parametrize("bad", [0.0, -0.1, math.inf, math.nan])
def test_max_offset_must_be_positive_and_finite(model, bad) -> None:
    with pytest.raises(ValueError, match="max_offset"):
        StepController(MotionEngine(model, SPEC), bad)


def test_the_engine_gets_the_attitude_predicted_ahead_along_its_rate(model) -> None:
    """The filter's angle trails the trunk's during a push: with a rate, the engine sees the
    estimate ``attitude_lead_s`` ahead (exactly attitude + lead x rate); without a rate, or
    with lead 0, the estimate itself."""
    import dataclasses

    from pushbench.envs.robot.motion_config import CaptureStepConfig

    engine = MotionEngine(model, SPEC)
    engine.reset("stand")
    steps = StepController(engine, 0.1)
    lead = engine.capture_config.attitude_lead_s
    assert lead > 0.0
    steps.ctrl((0.01, -0.02), (0.5, 2.0))
    assert engine.attitude_estimate == (0.01 + lead * 0.5, -0.02 + lead * 2.0)
    steps.request(True, 0.03, 0.0, attitude=(0.02, 0.03), rate=(-1.0, 1.0))
    assert engine.attitude_estimate == (0.02 - lead, 0.03 + lead)
    steps.ctrl((0.01, -0.02))
    assert engine.attitude_estimate == (0.01, -0.02)
    steps.ctrl(None, (1.0, 1.0))
    assert engine.attitude_estimate is None
    still = MotionEngine(
        model, SPEC, capture=dataclasses.replace(CaptureStepConfig(), attitude_lead_s=0.0)
    )
    still.reset("stand")
    StepController(still, 0.1).ctrl((0.01, -0.02), (0.5, 2.0))
    assert still.attitude_estimate == (0.01, -0.02)
