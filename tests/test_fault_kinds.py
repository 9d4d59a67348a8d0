"""The sensor fault kinds are named once (``envs/sensing/fault_kinds.py``): the event, the IMU,
the manager and the random schedules all read that table."""

from __future__ import annotations

import re
import typing

import mujoco
import numpy as np
import pytest

from pushbench.envs.disturbances.events import SensorFault, event_from_dict
from pushbench.envs.disturbances.manager import DisturbanceManager
from pushbench.envs.disturbances.random_schedule import FAULT_MAGNITUDE_RANGES
from pushbench.envs.robots.kidsize import SPEC
from pushbench.envs.sensing import fault_kinds, imu
from pushbench.envs.sensing.fault_kinds import (
    SENSOR_FAULT_KINDS,
    SensorFaultKind,
    combine_fault_magnitudes,
    fault_magnitude_problem,
)
from pushbench.envs.sensing.imu import ImuModel, ImuParams


def _ideal_imu() -> ImuModel:
    return ImuModel(ImuParams.ideal(), np.random.default_rng(0))


def _one_line_naming(message: str, *parts: str) -> None:
    assert "\n" not in message, message
    for part in parts:
        assert part in message, (part, message)


def test_an_unknown_fault_kind_is_refused_naming_the_argument_value_and_allowed_kinds() -> None:
    """If this fails, a fault kind the table does not know (a typo in a suite, a kind only one
    side was taught) is accepted somewhere, or refused without saying which argument, what
    value, or which kinds there are."""
    allowed = [repr(k) for k in SENSOR_FAULT_KINDS]
    with pytest.raises(ValueError) as err:
        SensorFault(kind="bias", magnitude=1.0)  # type: ignore[arg-type]
    _one_line_naming(str(err.value), "SensorFault.kind", "'bias'", *allowed)
    with pytest.raises(ValueError) as err:
        event_from_dict({"type": "sensor_fault", "kind": "bias", "magnitude": 1.0})
    _one_line_naming(str(err.value), "SensorFault.kind", "'bias'", *allowed)
    for hook in (lambda u: u.set_fault("bias", 1.0), lambda u: u.clear_fault("bias")):
        with pytest.raises(ValueError) as err:
            hook(_ideal_imu())
        _one_line_naming(str(err.value), "fault kind", "'bias'", *allowed)


def test_the_kinds_are_the_one_table() -> None:
    """If this fails, a module keeps its own list of fault kinds again: the event could ask
    for a kind the IMU refuses, or the schedules draw one without a magnitude range. The
    order is pinned: random schedules pick a kind by its index, so reordering the table (a
    new kind anywhere but last) changes every drawn schedule with a sensor fault."""
    assert SENSOR_FAULT_KINDS == ("acc_offset", "gyro_drift", "noise", "dropout")
    assert imu.FAULT_KINDS is SENSOR_FAULT_KINDS
    assert typing.get_type_hints(SensorFault)["kind"] == SensorFaultKind
    assert set(FAULT_MAGNITUDE_RANGES) == set(SENSOR_FAULT_KINDS)
    assert set(fault_kinds.SIGNED_FAULT_KINDS) < set(SENSOR_FAULT_KINDS)


@pytest.mark.parametrize(
    ("kind", "bad", "good"),
    [("noise", 0.5, (1.0, 4.0)), ("dropout", 1.5, (0.0, 1.0)), ("dropout", -0.1, (0.5,))],
)
def test_the_event_and_the_sensor_refuse_the_same_magnitudes(kind, bad, good) -> None:
    """If this fails, a SensorFault the event accepts would raise mid-episode in the IMU (or
    the other way round): both read the one limit, in the same words."""
    problem = fault_magnitude_problem(kind, bad)
    assert problem is not None
    with pytest.raises(
        ValueError, match=re.escape(f"SensorFault.magnitude for '{kind}' {problem}, got ")
    ):
        SensorFault(kind=kind, magnitude=bad)
    with pytest.raises(
        ValueError, match=re.escape(f"fault magnitude for '{kind}' {problem}, got ")
    ):
        _ideal_imu().set_fault(kind, bad)
    for value in good:
        assert fault_magnitude_problem(kind, value) is None
        SensorFault(kind=kind, magnitude=value)
        _ideal_imu().set_fault(kind, value)


def test_the_magnitude_problems_read_as_documented() -> None:
    """If this fails, the one-line refusal of a bad noise factor or dropout fraction no longer
    says what the allowed range is (the event's and the sensor's messages are built from
    these words, so the test above cannot see them change)."""
    assert fault_magnitude_problem("noise", 0.5) == "must be >= 1"
    assert fault_magnitude_problem("dropout", 1.5) == "must be in [0, 1]"
    assert fault_magnitude_problem("dropout", -0.1) == "must be in [0, 1]"
    assert fault_magnitude_problem("acc_offset", -3.0) is None


def test_overlapping_faults_combine_by_kind_in_the_manager() -> None:
    """If this fails, two faults of one kind on at once reach the IMU as the last one only
    (or combined the wrong way): offsets and drifts add, noise factors multiply, dropouts
    are independent losses, and each kind comes back to one fault when the other ends."""
    assert combine_fault_magnitudes("acc_offset", 1.0, -0.25) == 0.75
    assert combine_fault_magnitudes("gyro_drift", 0.1, 0.1) == 0.2
    assert combine_fault_magnitudes("noise", 2.0, 3.0) == 6.0
    assert combine_fault_magnitudes("dropout", 0.5, 0.5) == 0.75
    first = {"acc_offset": 1.0, "gyro_drift": 0.1, "noise": 2.0, "dropout": 0.5}
    second = {"acc_offset": -0.25, "gyro_drift": 0.1, "noise": 3.0, "dropout": 0.5}
    events = [SensorFault(kind=k, magnitude=x, start_time=0.1) for k, x in first.items()]
    events += [
        SensorFault(kind=k, magnitude=x, start_time=0.2, duration=0.1) for k, x in second.items()
    ]
    model = SPEC.load_model()
    unit = _ideal_imu()
    man = DisturbanceManager(model, mujoco.MjData(model), SPEC, imu=unit)
    man.reset(events)
    seen = {}
    for k in range(40):
        man.apply(k * 0.01)
        seen[k] = unit.faults
    assert seen[5] == {}
    assert seen[15] == first
    assert seen[25] == {k: combine_fault_magnitudes(k, first[k], second[k]) for k in first}
    assert seen[35] == first
