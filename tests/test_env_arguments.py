"""Fuzzing ``gym.make`` as a careless user calls it: every call either runs, or fails at once
with a ValueError/TypeError that names the argument.

The property: for any keyword arguments (right and wrong types, signs, NaN, inf, huge values,
objects where configs belong, configs with fuzzed fields) and any actions, either ``make``
(or building the config the user passes) raises ``ValueError``/``TypeError`` whose message
starts with the argument's name (``walk_config``, ``WalkConfig.foot_lift``, ...), or the env
runs 300 steps with finite observations and rewards, each ``reset`` under a second, bad
actions refused by ``step`` naming ``action`` and the env going on. Any other exception, a
crash after acceptance or a slow reset fails the test.

``PUSHBENCH_ARG_FUZZ_EXAMPLES`` sets the number of examples: 150 by default, which keeps CI
near half a minute; ``PUSHBENCH_ARG_FUZZ_EXAMPLES=300 pytest tests/test_env_arguments.py -s -k
every`` is the full count (about a minute). The counts by outcome are printed (``-s``) and
written to the file ``PUSHBENCH_ARG_FUZZ_COUNTS`` names, if set. Derandomized in CI like every
property test (tests/conftest.py); ``HYPOTHESIS_PROFILE=explore`` draws fresh examples.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import time
from collections import Counter
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pushbench  # noqa: F401  (registers the ids)
from pushbench.envs.disturbances.events import (
    Collision,
    DomainRandomization,
    Push,
    RandomPushes,
    SensorFault,
)
from pushbench.envs.registration import ENV_SPECS
from pushbench.envs.robot.falls import FallCriteria
from pushbench.envs.robot.motion_config import (
    CaptureStepConfig,
    KickConfig,
    LungeConfig,
    WalkConfig,
)
from pushbench.envs.robot.simulation import ResetNoise
from pushbench.envs.robots.kidsize import SPEC as KIDSIZE
from pushbench.envs.sensing.imu import ImuParams

N_EXAMPLES = int(os.environ.get("PUSHBENCH_ARG_FUZZ_EXAMPLES", "150"))
N_STEPS = 300
MAX_RESET_S = 1.0
COUNTS: Counter[str] = Counter()

# ------------------------------------------------------------------ values
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.just(10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, 0.0, -1.0]),
    st.text(max_size=4),
    st.lists(st.floats(-2, 2), max_size=4),
    st.tuples(st.floats(-2, 2), st.floats(-2, 2)),
    st.dictionaries(st.text(max_size=2), st.integers(), max_size=2),
    st.complex_numbers(max_magnitude=10, allow_nan=False),
    st.lists(st.floats(-1, 1), min_size=1, max_size=3).map(np.array),
    st.sampled_from([object(), WalkConfig(), ImuParams(), KIDSIZE, RandomPushes(), b"x"]),
)


def mostly(valid: st.SearchStrategy[Any], other: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    """``valid`` three times in four, else ``other`` (one_of would flatten junk's branches
    and draw junk most of the time)."""
    return st.integers(0, 3).flatmap(lambda k: other if k == 0 else valid)


def number(low: float, high: float) -> st.SearchStrategy[Any]:
    """Mostly values from [low, high] (and near it), sometimes junk."""
    near = st.floats(low - abs(low) - 1.0, high * 3.0 + 1.0)
    return mostly(st.floats(low, high), near | junk)


def choice(allowed: list[str]) -> st.SearchStrategy[Any]:
    return mostly(st.sampled_from(allowed), junk)


def field_value(default: Any) -> st.SearchStrategy[Any]:
    """A fuzzed value for a config field whose default is ``default``."""
    if isinstance(default, bool):
        return mostly(st.booleans(), junk)
    if isinstance(default, int | float):
        scaled = st.sampled_from([-1.0, 0.0, 1e-6, 1e-3, 0.5, 0.9, 1.1, 2.0, 10.0, 1e6]).map(
            lambda k: type(default)(default * k) if isinstance(default, float) else int(default * k)
        )
        return mostly(scaled, junk)
    if isinstance(default, tuple) and default and not isinstance(default[0], tuple):
        return mostly(
            st.integers(0, len(default) - 1).flatmap(
                lambda i: field_value(default[i]).map(
                    lambda v: (*default[:i], v, *default[i + 1 :])
                )
            ),
            junk,
        )
    return junk


Thunk = tuple[Callable[[], Any], tuple[str, ...]]


def config(cls: type, **fixed: Any) -> st.SearchStrategy[Thunk]:
    """(builder, names): a ``cls`` with up to two fuzzed fields, built in the test."""
    base = cls(**fixed)
    names = [f.name for f in dataclasses.fields(cls) if f.init and f.name not in fixed]

    @st.composite
    def build(draw: st.DrawFn) -> Thunk:
        chosen = draw(st.lists(st.sampled_from(names), max_size=2, unique=True))
        changes = {n: draw(field_value(getattr(base, n))) for n in chosen}
        return (
            lambda: dataclasses.replace(base, **changes),
            tuple(f"{cls.__name__}.{n}" for n in chosen),
        )

    return build()


def plain(strategy: st.SearchStrategy[Any]) -> st.SearchStrategy[Thunk]:
    return strategy.map(lambda v: ((lambda: v), ()))


def config_arg(cls: type) -> st.SearchStrategy[Thunk]:
    return mostly(plain(st.none()) | config(cls), plain(junk))


events = mostly(
    config(Push, force=10.0, duration=0.1, direction_deg=90.0, start_time=0.5)
    | config(Collision, mass=0.3, speed=3.0, direction_deg=0.0, start_time=0.5)
    | config(SensorFault, kind="acc_offset", magnitude=1.0, start_time=0.2),
    plain(junk),
)


@st.composite
def event_list(draw: st.DrawFn) -> Thunk:
    items = draw(st.lists(events, max_size=3))
    names = tuple(n for _, ns in items for n in ns)
    return (lambda: [build() for build, _ in items]), names


ARGUMENTS: dict[str, st.SearchStrategy[Thunk]] = {
    "motion": plain(choice(["stand", "walk", "kick"])),
    "command": plain(
        mostly(
            st.tuples(st.floats(-0.15, 0.2), st.floats(-0.08, 0.08), st.floats(-0.8, 0.8)),
            st.tuples(st.floats(-0.3, 0.3), st.floats(-0.2, 0.2), st.floats(-2, 2))
            | st.lists(junk, min_size=3, max_size=3)
            | junk,
        )
    ),
    "kick_leg": plain(choice(["left", "right"])),
    "imu_filter": plain(choice(["fixed_point", "float", "none"])),
    "obs_mode": plain(choice(["minimal", "proprio"])),
    "action_mode": plain(choice(["step", "joint_residual"])),
    # "human" opens a window every step: not something a headless test may ask for. Only
    # strings: gym.make itself calls render_mode.endswith before the env exists (an
    # AttributeError from gymnasium for render_mode=False; test_render_mode_type_by_name),
    # and its warning formats the message with %, so no % in them either.
    "render_mode": plain(
        st.one_of(st.none(), st.just("rgb_array"), st.text("abcdefgh_ 0", max_size=6))
    ),
    "disturbances": mostly(
        plain(st.sampled_from(["random", "none"])) | config(RandomPushes) | event_list(),
        plain(junk),
    ),
    "domain_randomization": config_arg(DomainRandomization),
    "imu_params": config_arg(ImuParams),
    "reset_noise": config_arg(ResetNoise),
    "fall_criteria": config_arg(FallCriteria),
    "max_step_offset": plain(number(0.0, 1.0)),
    "residual_scale": plain(number(0.0, 3.0)),
    "alive_reward": plain(number(0.0, 10.0)),
    "upright_weight": plain(number(0.0, 10.0)),
    "effort_weight": plain(number(0.0, 1.0)),
    "fall_penalty": plain(number(0.0, 100.0)),
    "episode_horizon_s": plain(number(0.1, 1e4) | st.sampled_from([1e9, 1e300, 3000.0])),
    "width": plain(mostly(st.integers(16, 4096), junk)),
    "height": plain(mostly(st.integers(16, 4096), junk)),
    "robot": plain(mostly(st.sampled_from([KIDSIZE, "kidsize", "teensize"]), junk)),
    "walk_config": config_arg(WalkConfig),
    "kick_config": config_arg(KickConfig),
    "lunge_config": config_arg(LungeConfig),
    "step_executor": plain(choice(["capture", "lunge"])),
    "capture_config": config_arg(CaptureStepConfig),
}


@st.composite
def calls(draw: st.DrawFn) -> tuple[str, dict[str, Thunk]]:
    env_id = draw(st.sampled_from(sorted(ENV_SPECS)))
    names = draw(st.lists(st.sampled_from(sorted(ARGUMENTS)), min_size=1, max_size=4, unique=True))
    return env_id, {name: draw(ARGUMENTS[name]) for name in names}


bad_actions = st.one_of(
    st.sampled_from([math.nan, math.inf, 1.5, -2.0]).map(lambda v: ("fill", v)),
    st.sampled_from(["wrong_shape", "text", "none", "dict", "complex"]).map(lambda k: (k, None)),
)


# ------------------------------------------------------------------ the property
def _named(exc: BaseException, allowed: set[str]) -> bool:
    """The message starts with one of the argument (or config field) names, or names a
    fuzzed ``Config.field`` (a rule between two fields of a config names both)."""
    message = str(exc)
    word = r"(?![A-Za-z0-9_])"
    if any(re.match(rf"{re.escape(name)}{word}", message) for name in allowed):
        return True
    fields = [name for name in allowed if "." in name]
    return any(re.search(rf"{re.escape(name)}{word}", message) for name in fields)


def _bad_action(kind: str, value: Any, shape: tuple[int, ...]) -> Any:
    if kind == "fill":
        return np.full(shape, value)
    return {
        "wrong_shape": np.zeros(shape[0] + 1),
        "text": "0.5",
        "none": None,
        "dict": {"a": 1},
        "complex": [1j] * shape[0],
    }[kind]


def _run(env: gym.Env, seed: int, extreme: bool, bad: list[tuple[int, Any]]) -> bool:
    """300 steps (resetting after a fall); True if a bad action was refused on the way."""
    rng = np.random.default_rng(seed)
    shape = env.action_space.shape
    bad_at = dict(bad)
    refused = False
    start = time.perf_counter()
    obs, _ = env.reset(seed=seed)
    assert time.perf_counter() - start < MAX_RESET_S, "reset took longer than a second"
    assert np.all(np.isfinite(obs))
    for i in range(N_STEPS):
        if i in bad_at:
            kind, value = bad_at[i]
            with pytest.raises((ValueError, TypeError)) as exc:
                env.step(_bad_action(kind, value, shape))
            assert str(exc.value).startswith("action"), str(exc.value)
            refused = True
        if extreme:
            action = rng.choice([-1.0, 0.0, 1.0], size=shape)
        else:
            action = rng.uniform(-1.0, 1.0, size=shape)
        obs, reward, terminated, truncated, _ = env.step(action.astype(np.float32))
        assert np.all(np.isfinite(obs)), obs
        assert math.isfinite(reward), reward
        if terminated or truncated:
            start = time.perf_counter()
            obs, _ = env.reset()
            assert time.perf_counter() - start < MAX_RESET_S, "reset took longer than a second"
    return refused


@settings(
    max_examples=N_EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(
    call=calls(),
    seed=st.integers(0, 2**16),
    extreme=st.booleans(),
    bad=st.lists(st.tuples(st.integers(0, N_STEPS - 1), bad_actions), max_size=2),
)
def _property(
    call: tuple[str, dict[str, Thunk]], seed: int, extreme: bool, bad: list[tuple[int, Any]]
) -> None:
    env_id, arguments = call
    allowed = set(arguments) | set(ENV_SPECS[env_id][0])
    try:
        kwargs = {}
        for name, (build, fields) in arguments.items():
            allowed.update(fields)
            kwargs[name] = build()
        env = gym.make(env_id, **kwargs)
    except (ValueError, TypeError) as exc:
        if not _named(exc, allowed):
            COUNTS["unnamed rejection"] += 1
            raise AssertionError(f"rejection names none of {sorted(allowed)}: {exc}") from exc
        kind = "TypeError" if isinstance(exc, TypeError) else "ValueError"
        COUNTS[f"rejected at make ({kind})"] += 1
        return
    except Exception:
        COUNTS["other exception at make"] += 1
        raise
    try:
        refused = _run(env, seed, extreme, bad)
    except BaseException:
        COUNTS["crash after acceptance"] += 1
        raise
    finally:
        env.close()
    COUNTS["ran 300 steps, a bad action refused at step" if refused else "ran 300 steps"] += 1


def _issue_cases() -> list[tuple[dict[str, Any], str]]:
    walk = WalkConfig()
    return [
        ({"walk_config": dataclasses.replace(walk, foot_lift=1.0)}, "walk_config (fields set"),
        ({"walk_config": dataclasses.replace(walk, leg_height=0.4)}, "walk_config (fields set"),
        ({"reset_noise": True}, "reset_noise must be a ResetNoise"),
        ({"reset_noise": {}}, "reset_noise must be a ResetNoise"),
        ({"lunge_config": True}, "lunge_config must be a LungeConfig"),
        ({"domain_randomization": "yes"}, "domain_randomization must be"),
        ({"walk_config": "yes"}, "walk_config must be a WalkConfig"),
        ({"fall_criteria": []}, "fall_criteria must be a FallCriteria"),
        ({"robot": None}, "robot must be a registered robot name"),
        ({"robot": "adultsize"}, "robot must be one of the registered robots"),
        ({"alive_reward": []}, "alive_reward must be a finite real number"),
        ({"fall_penalty": (1, 2)}, "fall_penalty must be"),
        ({"max_step_offset": 1 + 1j}, "max_step_offset must be"),
        ({"upright_weight": np.array([1.0])}, "upright_weight must be"),
        ({"command": "0.1,0,0"}, "command must be"),
        ({"command": (0.1, math.nan, 0.0)}, "command[1] must be"),
        # RandomPushes has no event cap (TRAIN_PUSHES, the default, has 3).
        ({"episode_horizon_s": 1e9, "disturbances": "random"}, "episode_horizon_s=1000000000.0 s"),
        ({"disturbances": {"type": "push"}}, "disturbances must be"),
        ({"motion": "kick", "kick_config": KickConfig(leg_height=0.4)}, "kick_config (fields"),
        # A swing shorter than a control period was skipped, and the hold then crashed.
        ({"lunge_config": LungeConfig(swing_time=0.001)}, "lunge_config: LungeConfig.swing_time"),
    ]


@pytest.mark.parametrize(("kwargs", "start"), _issue_cases(), ids=lambda v: str(v)[:30])
def test_issue_examples_rejected_at_make_by_name(kwargs: dict[str, Any], start: str) -> None:
    """Each call that used to crash in reset/step, raise AttributeError or hang is refused
    by gym.make with a message that starts with the argument's name."""
    with pytest.raises((ValueError, TypeError)) as exc:
        gym.make("pushbench/Walk-v1", **kwargs)
    assert str(exc.value).startswith(start), str(exc.value)


def test_config_fields_named() -> None:
    """A config built with a wrong type or NaN names its field (not a bare comparison
    error), and the IMU's ADC width is limited on adc_bits, the field the user sets."""
    for build, start in (
        (lambda: WalkConfig(step_frequency="2"), "WalkConfig.step_frequency must be"),
        (lambda: WalkConfig(step_frequency=50.0), "WalkConfig.step_frequency must be in"),
        (lambda: LungeConfig(hip_gain=math.nan), "LungeConfig.hip_gain must be"),
        (lambda: FallCriteria(non_foot_contact=1), "FallCriteria.non_foot_contact must be"),
        (lambda: Push(force=5.0, duration=0.1, direction_deg=0.0, height="x"), "Push.height"),
        (lambda: ImuParams(adc_bits=30), "ImuParams.adc_bits=30"),
    ):
        with pytest.raises((ValueError, TypeError)) as exc:
            build()
        assert str(exc.value).startswith(start), str(exc.value)


@pytest.mark.parametrize("render_mode", [False, 1, ["rgb_array"]])
def test_render_mode_type_by_name(render_mode: Any) -> None:
    """The env refuses a render_mode that is not a string by name (gym.make does not get
    that far: it calls ``render_mode.endswith`` first)."""
    from pushbench.envs.push_env import PushRecoveryEnv

    with pytest.raises(TypeError, match=r"^render_mode must be one of"):
        PushRecoveryEnv(render_mode=render_mode)


@pytest.mark.filterwarnings("ignore:.*not in the possible render_modes")
def test_every_make_call_runs_or_is_rejected_by_name() -> None:
    """A failure is a call that was accepted and then crashed (or reset slowly), or one
    rejected with another exception or a message that does not say which argument is wrong:
    the user would learn about the mistake seconds into an episode, or not at all."""
    COUNTS.clear()
    _property()
    # The failure kinds are listed with their (zero) counts: reaching here means none.
    failures = ("crash after acceptance", "unnamed rejection", "other exception at make")
    report = {k: COUNTS[k] for k in sorted({*COUNTS, *failures})}
    print(f"\nargument fuzz, {sum(COUNTS.values())} examples: {report}")
    if os.environ.get("PUSHBENCH_ARG_FUZZ_COUNTS"):
        with open(os.environ["PUSHBENCH_ARG_FUZZ_COUNTS"], "w") as f:
            json.dump(report, f, indent=1)
    # The strategies must reach both sides, else the property tests nothing.
    assert COUNTS["rejected at make (TypeError)"] > 0
    assert COUNTS["rejected at make (ValueError)"] > 0
    assert COUNTS["ran 300 steps"] + COUNTS["ran 300 steps, a bad action refused at step"] > 0


def test_validation_helpers_accept_numbers_and_refuse_the_rest() -> None:
    """numpy scalars and ints are numbers; bools, complex, strings, huge ints and NaN are
    not (a bool taken for 1.0 or a 10**400 overflowing float() would slip past a range)."""
    from pushbench.envs import validation

    assert validation.real("x", np.float32(0.5), 0.0, 1.0) == 0.5
    assert validation.real("x", 1, 0.0, 1.0) == 1.0
    assert validation.vector("c", np.array([0.1, 0.0, 0.0]), 3) == (0.1, 0.0, 0.0)
    for bad, error in (
        (True, TypeError),
        (1 + 0j, TypeError),
        ("0.5", TypeError),
        (np.array(0.5), TypeError),
        (10**400, ValueError),
        (math.nan, ValueError),
        (-math.inf, ValueError),
        (0.0, ValueError),  # low_open
    ):
        with pytest.raises(error, match=r"^x must be a finite real number in \(0, 1\]"):
            validation.real("x", bad, 0.0, 1.0, low_open=True)
    with pytest.raises(ValueError, match=r"^c must be 3 finite real numbers, got 2 values"):
        validation.vector("c", [0.1, 0.0], 3)
    with pytest.raises(TypeError, match=r"^c\[1\] must be a finite real number"):
        validation.vector("c", [0.1, "0", 0.0], 3)
    # An ArgumentTypeError is a ValueError too: callers that catch ValueError still do.
    assert issubclass(validation.ArgumentTypeError, ValueError)
