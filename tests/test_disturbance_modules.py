"""The disturbance modules one way: the events reach the simulation only through the
:class:`~pushbench.envs.disturbances.context.DisturbanceContext` the manager hands them, no
event module imports the manager, and the manager names no event type."""

from __future__ import annotations

import ast
import inspect
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import mujoco
import numpy as np
import pytest

import pushbench
from pushbench.envs.disturbances import (
    context,
    events,
    field_checks,
    manager,
    model_randomization,
    projectile,
    random_pushes,
    random_schedule,
)
from pushbench.envs.disturbances.context import DisturbanceContext
from pushbench.envs.disturbances.events import (
    EVENT_TYPES,
    Collision,
    Disturbance,
    Push,
    SensorFault,
)
from pushbench.envs.disturbances.manager import DisturbanceManager, load_model_with_projectile
from pushbench.envs.robot.motion_engine import MotionEngine
from pushbench.envs.robots.kidsize import SPEC
from pushbench.envs.sensing.imu import ImuModel, ImuParams

ROOT = Path(pushbench.__file__).parent
MANAGER = "pushbench.envs.disturbances.manager"
CONTEXT_MEMBERS = sorted(n for n in vars(DisturbanceContext) if not n.startswith("_"))


# --------------------------------------------------------------------------- the import graph
def _module_file(name: str) -> Path | None:
    """The source file of the pushbench module ``name`` (None: not a pushbench module)."""
    if name != "pushbench" and not name.startswith("pushbench."):
        return None
    parts = name.split(".")[1:]
    for path in (ROOT.joinpath(*parts).with_suffix(".py"), ROOT.joinpath(*parts, "__init__.py")):
        if parts and path.is_file():
            return path
    return None


def _imports(name: str) -> set[str]:
    """The pushbench modules ``name``'s source imports, TYPE_CHECKING blocks included."""
    path = _module_file(name)
    assert path is not None, name
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:  # ``from pkg import submodule`` imports the submodule
                sub = f"{node.module}.{alias.name}"
                found.add(sub if _module_file(sub) else node.module)
    return {m for m in found if _module_file(m) is not None}


def _reachable(name: str) -> set[str]:
    seen: set[str] = set()
    todo = [name]
    while todo:
        for dep in _imports(todo.pop()) - seen:
            seen.add(dep)
            todo.append(dep)
    return seen


@pytest.mark.parametrize(
    "module",
    [context, events, field_checks, model_randomization, projectile, random_pushes,
     random_schedule],
    ids=lambda m: m.__name__.rsplit(".", 1)[-1],
)  # fmt: skip
def test_no_event_module_imports_the_manager(module) -> None:
    """If this fails, the events and the manager import each other again (directly, under
    TYPE_CHECKING, or through a module in between): an event type would be written against
    the manager's internals rather than the interface it is handed."""
    assert MANAGER not in _reachable(module.__name__)


def test_the_manager_names_no_event_type() -> None:
    """If this fails, the manager's code refers to a built-in event class or tag, so a new
    disturbance type would need an edit in the manager too, not one subclass in one file."""
    tree = ast.parse(Path(manager.__file__).read_text(encoding="utf-8"))
    classes = {cls.__name__ for cls in EVENT_TYPES.values()} | {"RandomPushes"}
    tags = set(EVENT_TYPES)
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    names |= {a.asname or a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
              for a in n.names}  # fmt: skip
    strings = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)}
    assert not names & classes
    assert not strings & tags


def test_the_manager_implements_the_whole_context() -> None:
    """If this fails, an event written against DisturbanceContext calls something the
    manager does not have (or calls it with other argument names) and breaks when run."""
    model = SPEC.load_model()
    imu = ImuModel(ImuParams.ideal(), np.random.default_rng(0))
    man = DisturbanceManager(model, mujoco.MjData(model), SPEC, imu=imu)
    for name in CONTEXT_MEMBERS:
        spec = getattr(DisturbanceContext, name)
        value = getattr(man, name)  # an attribute or a property
        if isinstance(spec, property):
            assert not callable(value) or isinstance(value, mujoco.MjModel | mujoco.MjData), name
        else:
            assert (
                list(inspect.signature(value).parameters)
                == list(inspect.signature(spec).parameters)[1:]
            ), name  # the bound method has no ``self``


# --------------------------------------------------------------------------- the interface
class _OnlyTheInterface:
    """The manager as seen through DisturbanceContext: anything else is an AttributeError."""

    def __init__(self, target: DisturbanceManager) -> None:
        self._target = target

    def __getattr__(self, name: str) -> Any:
        if name not in CONTEXT_MEMBERS:
            raise AttributeError(f"{name!r} is not part of DisturbanceContext")
        return getattr(self._target, name)


EPISODE = [
    Push(force=20.0, duration=0.0537, direction_deg=30.0, start_time=0.0233, height=0.1),
    Push(force=12.0, duration=0.08, direction_deg=-100.0, start_time=0.2, start_phase=0.4),
    Collision(mass=0.4, speed=3.0, direction_deg=-60.0, start_time=0.3),
    SensorFault(kind="noise", magnitude=2.0, start_time=0.1, duration=0.2),
    SensorFault(kind="acc_offset", magnitude=1.0, start_time=0.15),
]


def _episode(through_proxy: bool, n: int = 70) -> tuple[list[np.ndarray], list[dict]]:
    """Per period the trunk wrench, the ball's pose and the IMU faults, and the records.

    ``through_proxy``: this test calls the events' hooks itself, in the manager's order,
    with the manager seen only through the interface; else the manager calls them.
    """
    model = load_model_with_projectile(SPEC)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(SPEC.home_key).id)
    data.ctrl[:] = MotionEngine(model, SPEC).home_ctrl
    mujoco.mj_forward(model, data)
    imu = ImuModel(ImuParams.ideal(), np.random.default_rng(0))
    man = DisturbanceManager(model, data, SPEC, imu=imu)
    ctx = _OnlyTheInterface(man)
    pending = list(EPISODE)
    if through_proxy:
        man.reset([])
        assert all(ev.unmet_requirement(ctx) is None for ev in pending)
    else:
        man.reset(pending)
    trace = []
    for k in range(n):
        t, phase = float(data.time), (0.037 * k) % 1.0
        if through_proxy:
            starts = [ev.start_in(ctx, t, phase) for ev in pending]
            due = [(ev, s) for ev, s in zip(pending, starts, strict=True) if s is not None]
            pending = [ev for ev, s in zip(pending, starts, strict=True) if s is None]
            for ev, start in due:
                assert ev.begin(ctx, t, start) is None  # the built-in types use the channels
        man.apply(t, phase)
        ball = data.qpos[-7:-4].copy()
        faults = [imu.faults.get(kind, np.nan) for kind in ("noise", "acc_offset")]
        trace.append(np.concatenate([data.xfrc_applied[man.trunk], ball, faults]))
        mujoco.mj_step(model, data, nstep=5)
    return trace, man.events_so_far()


def test_the_built_in_events_act_only_through_the_interface() -> None:
    """If this fails, a built-in event reaches past DisturbanceContext into the manager (a
    private attribute, a method outside the interface), or the manager does something for an
    event that the event's own hooks do not ask for: then the interface is not the one way an
    event acts, and a new type could not be written against it alone."""
    by_manager, records = _episode(through_proxy=False)
    by_hand, records_by_hand = _episode(through_proxy=True)
    assert records_by_hand == records
    assert [r["type"] for r in records] == [
        "push", "sensor_fault", "sensor_fault", "collision", "push"
    ]  # fmt: skip
    assert records[3]["hit"] and records[4]["start_phase"] == 0.4  # everything took part
    assert all(r["end_time"] is not None for r in records if r["type"] != "sensor_fault")
    np.testing.assert_array_equal(np.array(by_hand), np.array(by_manager))


@dataclass(frozen=True)
class _Shove(Disturbance):
    """A push by another name, through the trunk-force channel of the interface."""

    tag: ClassVar[str] = "test_shove"
    mechanical: ClassVar[bool] = True
    force: float
    duration: float
    direction_deg: float
    start_time: float = 0.0

    def begin(self, ctx: DisturbanceContext, t: float, start: float) -> None:
        psi = ctx.trunk_heading() + math.radians(self.direction_deg)
        force = self.force * np.array([math.cos(psi), math.sin(psi), 0.0])
        record = ctx.new_record(self.tag, start, impulse=self.force * self.duration)
        ctx.add_trunk_force(force, start, self.duration, 0.08, record)


@pytest.fixture(scope="module", autouse=True)
def _registered():
    """Other test modules should not see the throw-away type in the registry."""
    yield
    EVENT_TYPES.pop(_Shove.tag, None)


def test_the_manager_applies_a_new_type_through_the_channel_it_asks_for() -> None:
    """If this fails, the manager does not carry out a channel request of a type it was not
    written for (a new type would need a manager edit): the shove must give the trunk
    exactly the wrench of the Push it equals, period by period, and close its record."""
    model = SPEC.load_model()

    def wrenches(event: Disturbance) -> tuple[np.ndarray, list[dict]]:
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key(SPEC.home_key).id)
        mujoco.mj_forward(model, data)
        man = DisturbanceManager(model, data, SPEC)
        man.reset([event])
        out = []
        for k in range(20):
            man.apply(k * 0.01)
            out.append(data.xfrc_applied[man.trunk].copy())
        return np.array(out), man.events_so_far()

    args = {"force": 20.0, "duration": 0.0537, "direction_deg": 30.0, "start_time": 0.0233}
    shoved, (record,) = wrenches(_Shove(**args))
    pushed, _ = wrenches(Push(**args, height=0.08))
    assert np.abs(shoved).max() > 0
    np.testing.assert_array_equal(shoved, pushed)
    assert record["type"] == "test_shove"
    assert record["end_time"] == pytest.approx(0.0233 + 0.0537)


# --------------------------------------------------------------------------- the old names
EVENTS_NAMES = """BOUNDARY_PUSHES COLLISION_RADIUS EVENT_TYPES PHYSICS_TIMESTEP SENSOR_FAULT_KINDS
TRAIN_PUSHES Collision Disturbance DisturbanceRun DomainRandomization Event Push RandomPushes
Range SensorFault check_range event_from_dict event_to_dict event_type event_type_names
is_mechanical""".split()
MANAGER_NAMES = """FAULT_DURATION_RANGE FAULT_MAGNITUDE_RANGES MAX_RANDOM_EVENTS PARK_POS
PROJECTILE_BODY PROJECTILE_GEOM PROJECTILE_MASS DisturbanceManager add_projectile
check_random_horizon draw_schedule load_model_with_projectile random_event_bound""".split()


def test_the_names_importable_before_the_split_still_are() -> None:
    """If this fails, a user's ``from pushbench.envs.disturbances.events import ...`` (or
    ``.manager``) of a name that worked before the modules were split breaks, or the two
    paths give different objects (an ``isinstance`` across them would fail)."""
    homes = [context, field_checks, model_randomization, projectile, random_pushes,
             random_schedule]  # fmt: skip
    for module, names in ((events, EVENTS_NAMES), (manager, MANAGER_NAMES)):
        for name in names:
            obj = getattr(module, name)
            for home in homes:
                if hasattr(home, name):
                    assert getattr(home, name) is obj, (module.__name__, name, home.__name__)


# --------------------------------------------------------------------------- field checks
def test_field_checks_name_the_field_the_value_and_what_is_allowed() -> None:
    """If this fails, a bad event or schedule field is refused without saying which field of
    which class, the value, or the limit (or not refused at all)."""

    class Thing:
        size, gap, span = -1.0, math.nan, (3.0, 1.0)

    with pytest.raises(ValueError, match=r"^Thing\.size must be a finite number > 0, got -1\.0$"):
        field_checks.check_positive(Thing(), "size")
    with pytest.raises(ValueError, match=r"^Thing\.gap must be a finite number >= 0, got nan$"):
        field_checks.check_non_negative(Thing(), "gap")
    with pytest.raises(ValueError, match=r"^Thing\.span must be \(min, max\) with 0\.0 <= min"):
        field_checks.check_range("Thing", "span", Thing.span, 0.0, 5.0)
    assert field_checks.check_range("Thing", "span", [1, 3], 0.0, 5.0) == (1.0, 3.0)
