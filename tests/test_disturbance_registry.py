"""A disturbance type defined here, in this file only, runs through the env, a suite and the
runner: the registry (:class:`~pushbench.envs.disturbances.events.Disturbance`) is the one
place an event type is declared."""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import pushbench  # noqa: F401  (registers the ids)
from pushbench.baselines.evaluation import evaluate, read_jsonl
from pushbench.envs.disturbances.context import DisturbanceContext
from pushbench.envs.disturbances.events import (
    EVENT_TYPES,
    Disturbance,
    Push,
    event_from_dict,
    event_to_dict,
    is_mechanical,
)


@dataclass(frozen=True)
class RootForce(Disturbance):
    """A horizontal force at the trunk origin, through the root free joint's generalised
    force (``qfrc_applied``) instead of the push channel's ``xfrc_applied``: physically a
    :class:`Push` of ``height=0``, by another route through MuJoCo."""

    tag: ClassVar[str] = "root_force"
    mechanical: ClassVar[bool] = True
    summary_fields: ClassVar[tuple[tuple[str, str], ...]] = (
        ("direction_deg", "direction_deg"),
        ("impulse", "impulse"),
    )
    force: float
    duration: float
    direction_deg: float
    start_time: float = 1.0

    def begin(self, ctx: DisturbanceContext, t: float, start: float) -> _RootForceRun:
        psi = ctx.trunk_heading() + math.radians(self.direction_deg)
        record = ctx.new_record(
            self.tag,
            start,
            direction_deg=float(self.direction_deg),
            impulse=float(self.force * self.duration),
        )
        return _RootForceRun(self, ctx, start, psi, record)


class _RootForceRun:
    def __init__(
        self,
        event: RootForce,
        ctx: DisturbanceContext,
        start: float,
        psi: float,
        record: dict[str, Any],
    ) -> None:
        model = ctx.model
        joint = int(model.body_jntadr[ctx.trunk])
        assert model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_FREE
        self.dof = int(model.jnt_dofadr[joint])
        self.event, self.ctx, self.start, self.record = event, ctx, start, record
        self.force = event.force * np.array([math.cos(psi), math.sin(psi), 0.0])
        self.remaining = float(event.duration)
        self.first = True

    def advance(self, t: float) -> bool:
        qfrc = self.ctx.data.qfrc_applied
        if self.remaining <= 0.0:
            qfrc[self.dof : self.dof + 3] = 0.0
            return False
        dt = self.ctx.control_dt
        # Spread over the periods it overlaps, so force x time is the impulse exactly.
        avail = (t + dt - self.start) if self.first else dt
        active = min(max(avail, 0.0), self.remaining)
        self.first = False
        self.remaining -= active
        qfrc[self.dof : self.dof + 3] = self.force * (active / dt)
        if self.remaining <= 1e-12:
            self.remaining = 0.0
            self.record["end_time"] = float(self.start + self.event.duration)
        return True


@pytest.fixture(scope="module", autouse=True)
def _registered() -> Iterator[None]:
    """Other test modules should not see the throw-away type in the registry."""
    yield
    EVENT_TYPES.pop(RootForce.tag, None)


FORCE, DURATION, DIRECTION, START = 15.0, 0.1, 60.0, 1.0


def _trunk_path(*events: Any, steps: int = 150) -> tuple[np.ndarray, list[dict]]:
    env = gym.make("pushbench/Stand-v1", disturbances=list(events))
    try:
        env.reset(seed=3)
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
        path = []
        for _ in range(steps):
            _, _, terminated, truncated, info = env.step(zero)
            path.append(env.unwrapped.data.qpos[:3].copy())
            assert not (terminated or truncated)
        return np.array(path), info["disturbances"]
    finally:
        env.close()


def test_a_disturbance_defined_in_a_test_file_is_registered_and_round_trips() -> None:
    """If this fails, defining a Disturbance subclass does not make its type known to the
    dict/suite format (a new type would need edits in the event module)."""
    event = RootForce(force=FORCE, duration=DURATION, direction_deg=DIRECTION, start_time=START)
    assert EVENT_TYPES["root_force"] is RootForce
    assert event_to_dict(event) == {
        "type": "root_force",
        "force": FORCE,
        "duration": DURATION,
        "direction_deg": DIRECTION,
        "start_time": START,
    }
    assert event_from_dict(event_to_dict(event)) == event
    assert is_mechanical("root_force") and not is_mechanical("sensor_fault")
    with pytest.raises(TypeError, match="'push' is taken by Push"):

        class Shove(Disturbance):  # defining it is the test
            tag: ClassVar[str] = "push"
            mechanical: ClassVar[bool] = True


def test_the_new_type_acts_through_the_env_like_the_push_it_equals() -> None:
    """If this fails, the manager does not start a registered type at its time, advance it
    each period or end it, or the env refuses an event type it was not edited for. The
    independent reference is the push channel: a force at the trunk origin through
    ``qfrc_applied`` is a ``height=0`` push through ``xfrc_applied``, so the trunk must
    follow the same path (to rounding), and not the undisturbed one."""
    as_object, records = _trunk_path(
        RootForce(force=FORCE, duration=DURATION, direction_deg=DIRECTION, start_time=START)
    )
    as_dict, _ = _trunk_path(
        {"type": "root_force", "force": FORCE, "duration": DURATION,
         "direction_deg": DIRECTION, "start_time": START}
    )  # fmt: skip
    pushed, _ = _trunk_path(
        Push(force=FORCE, duration=DURATION, direction_deg=DIRECTION, start_time=START, height=0.0)
    )
    still, _ = _trunk_path()
    assert np.array_equal(as_object, as_dict)
    assert np.max(np.abs(as_object - pushed)) < 1e-6
    moved = np.max(np.linalg.norm(as_object[:, :2] - still[:, :2], axis=1))
    assert moved > 0.005, f"the force moved the trunk only {moved} m"
    before = int(START / 0.01) - 1
    assert np.array_equal(as_object[:before], still[:before])  # nothing before its start
    assert records == [
        {
            "type": "root_force",
            "start_time": pytest.approx(START, abs=1e-9),
            "end_time": pytest.approx(START + DURATION, abs=1e-9),
            "direction_deg": DIRECTION,
            "impulse": pytest.approx(FORCE * DURATION),
        }
    ]


def test_the_runner_scores_the_new_type_as_a_mechanical_disturbance(tmp_path: Path) -> None:
    """If this fails, a suite cannot name a registered type, or the runner's record does not
    count it as a disturbance (no push start, no impulse), so the metrics would treat the
    episode as undisturbed."""
    event = {"type": "root_force", "force": FORCE, "duration": DURATION,
             "direction_deg": DIRECTION, "start_time": START}  # fmt: skip
    suite = {
        "name": "root-force-v0",
        "version": 0,
        "track": "both",
        "split": "eval",
        "description": "one standing episode with a root force",
        "episode_duration_s": 1.5,
        "episodes": [
            {"id": "root-force-v0/0", "motion": "stand", "command": [0, 0, 0],
             "kick_leg": None, "seed": 3, "disturbances": [event], "tags": {}}
        ],
    }  # fmt: skip
    path = tmp_path / "root-force-v0.json"
    path.write_text(json.dumps(suite), encoding="utf-8")
    evaluate("no-reflex", str(path), tmp_path / "run", progress=False)
    (record,) = read_jsonl(tmp_path / "run" / "episodes.jsonl")
    assert record["mechanical_disturbances"] == 1
    assert record["push_start_time"] == pytest.approx(START, abs=1e-6)
    assert record["push_impulse"] == pytest.approx(FORCE * DURATION)
    assert record["push_direction_deg"] == DIRECTION
    assert [d["type"] for d in record["disturbances"]] == ["root_force"]
