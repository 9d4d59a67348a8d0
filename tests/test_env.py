"""The Gymnasium env ``PushRecoveryEnv``: API checkers, rewards, episode end, manual, input checks.

Episodes are short (a few hundred 10 ms steps) so the file runs in seconds; determinism lives in
``test_env_determinism.py`` and rendering in ``test_env_render.py``.
"""

from __future__ import annotations

import ast
import inspect
import math
import re
import warnings
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import pushbench  # noqa: F401  (registers the ids)
from pushbench.envs.disturbances.events import DomainRandomization, Push, RandomPushes
from pushbench.envs.push_env import (
    ACTION_MODES,
    IMU_FILTERS,
    OBS_MODES,
    REWARD_TERMS,
    PushRecoveryEnv,
)
from pushbench.envs.registration import ENV_IDS as CURRENT_IDS
from pushbench.envs.registration import ENV_SPECS, LEGACY_ENV_IDS
from pushbench.envs.robot.falls import FallCriteria

ENV_IDS: list[str] = sorted(CURRENT_IDS.values())  # the -v0 aliases: tests/test_env_ids.py
PUBLIC_INFO_KEYS: tuple[str, ...] = (
    "true_roll",
    "true_pitch",
    "true_roll_rate",
    "true_pitch_rate",
    "imu_counts",
    "disturbances",
    "fallen",
    "fall_time",
    "fall_cause",
    "physics_diverged",
)
# Gymnasium warns about unbounded Boxes; the manual documents the observation as unbounded.
ALLOWED_CHECKER_WARNINGS: tuple[str, ...] = (
    "A Box observation space minimum value is -infinity",
    "A Box observation space maximum value is infinity",
)


def _zero(env: gym.Env) -> np.ndarray:
    return np.zeros(env.action_space.shape, dtype=np.float32)


def _unexpected(caught: list[warnings.WarningMessage]) -> list[str]:
    messages = [str(w.message) for w in caught]
    return [m for m in messages if not any(a in m for a in ALLOWED_CHECKER_WARNINGS)]


# --------------------------------------------------------------------------- API checkers
def test_all_ids_registered() -> None:
    """``import pushbench`` must register every public id with its time limit, else
    ``gym.make("pushbench/...")`` in users' scripts fails."""
    assert set(ENV_IDS) == {"pushbench/Stand-v1", "pushbench/Walk-v1", "pushbench/Kick-v1"}
    assert set(ENV_SPECS) == set(ENV_IDS) | set(LEGACY_ENV_IDS)
    for env_id, (_, steps) in ENV_SPECS.items():
        assert gym.spec(env_id).max_episode_steps == steps


@pytest.mark.parametrize("imu_filter", IMU_FILTERS)
@pytest.mark.parametrize("obs_mode", OBS_MODES)
@pytest.mark.parametrize("action_mode", ACTION_MODES)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_check_env(env_id: str, action_mode: str, obs_mode: str, imu_filter: str) -> None:
    """Gymnasium's checker on every id x mode: a failure means the env breaks the Gymnasium API
    (spaces, dtypes, seeding, reset/step signatures, data reuse). Rendering is checked in
    test_env_render.py (the checker would also open a ``human`` window)."""
    env = gym.make(env_id, action_mode=action_mode, obs_mode=obs_mode, imu_filter=imu_filter)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(env.unwrapped, skip_render_check=True)
    env.close()
    assert not _unexpected(caught), _unexpected(caught)


@pytest.mark.parametrize("latency", [0, 1, 2])
def test_gymnasium_check_env_with_domain_randomization(latency: int) -> None:
    """The checker with domain randomization and sensor/action latency on: a failure (e.g.
    "infos returned by reset and step share an object") means delayed IMU samples hand the
    same arrays to two infos, so a user's stored info changes after the fact."""
    dr = DomainRandomization(
        action_latency_steps=(latency, latency), sensor_latency_steps=(latency, latency)
    )
    env = gym.make("pushbench/Walk-v1", domain_randomization=dr)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        gym_check_env(env.unwrapped, skip_render_check=True)
    env.close()
    assert not _unexpected(caught), _unexpected(caught)


@pytest.mark.parametrize("imu_filter", IMU_FILTERS)
@pytest.mark.parametrize("obs_mode", OBS_MODES)
@pytest.mark.parametrize("action_mode", ACTION_MODES)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env(env_id: str, action_mode: str, obs_mode: str, imu_filter: str) -> None:
    """Stable-Baselines3's checker: a failure (or warning) means SB3 agents cannot train on the
    env as made (e.g. an action space that is not symmetric and normalised)."""
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id, action_mode=action_mode, obs_mode=obs_mode, imu_filter=imu_filter)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_checker.check_env(env, warn=True, skip_render_check=True)
    env.close()
    assert not _unexpected(caught), _unexpected(caught)


# --------------------------------------------------------------------------- rewards, episode end
@pytest.mark.parametrize("action_mode", ACTION_MODES)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reward_terms_sum_to_reward(env_id: str, action_mode: str) -> None:
    """The ``reward_*`` terms in info must add up to the reward at every step (reset and falls
    included) and costs must be <= 0; otherwise the reward logged per term lies about what the
    agent optimises."""
    env = gym.make(env_id, action_mode=action_mode)
    env.action_space.seed(7)
    _, info = env.reset(seed=7)
    assert {k for k in info if k.startswith("reward_")} == set(REWARD_TERMS)
    for _ in range(300):
        action = env.action_space.sample()
        _, reward, terminated, truncated, info = env.step(action)
        terms = {k: v for k, v in info.items() if k.startswith("reward_")}
        assert set(terms) == set(REWARD_TERMS)
        assert math.isfinite(reward)
        assert reward == pytest.approx(sum(terms.values()), rel=1e-12, abs=1e-12)
        assert terms["reward_upright"] <= 0.0
        assert terms["reward_effort"] <= 0.0
        assert terms["reward_fall"] <= 0.0
        assert terms["reward_effort"] == pytest.approx(-0.01 * float(np.mean(action**2)))
        if terminated or truncated:
            env.reset()
    env.close()


def test_fall_terminates_with_penalty_and_labels() -> None:
    """A push far beyond survivable must end the episode as a fall: ``terminated``, the fall
    penalty (the argument's value, not a constant), no alive bonus, and the fall labels in info.
    A failure means falls are not detected, not penalised, or mislabelled for the benchmark."""
    push = Push(force=400.0, duration=0.1, direction_deg=0.0, start_time=0.3)
    env = gym.make("pushbench/Stand-v1", disturbances=[push], fall_penalty=7.5)
    _, info = env.reset(seed=0)
    assert info["fallen"] is False and info["fall_time"] is None and info["fall_cause"] is None
    for _ in range(300):
        _, reward, terminated, truncated, info = env.step(_zero(env))
        assert not truncated
        if terminated:
            break
        assert info["fallen"] is False and info["reward_fall"] == 0.0
    else:
        pytest.fail("a 40 N*s push did not make the standing robot fall within 3 s")
    assert info["fallen"] is True
    assert info["physics_diverged"] is False
    assert info["reward_fall"] == -7.5
    assert info["reward_alive"] == 0.0
    assert reward == pytest.approx(sum(info[k] for k in REWARD_TERMS))
    assert info["fall_time"] == pytest.approx(info["time"])
    assert push.start_time < info["fall_time"] <= info["time"]
    cause = info["fall_cause"]
    assert cause in ("tilt", "height") or cause.startswith("contact:"), cause
    env.close()


def test_truncation_only_from_time_limit() -> None:
    """``truncated`` must come from ``max_episode_steps`` alone (the env itself never
    truncates) and exactly at the limit; otherwise episode lengths and bootstrapping are off."""
    env = gym.make("pushbench/Stand-v1", disturbances="none", max_episode_steps=50)
    env.reset(seed=1)
    for step in range(1, 51):
        _, _, terminated, truncated, _ = env.step(_zero(env))
        assert not terminated
        assert truncated == (step == 50), step
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_undisturbed_motion_survives_to_registered_time_limit(env_id: str) -> None:
    """With no disturbance and no action the open-loop motion must keep the robot up for the
    whole registered episode and end it by truncation at ``max_episode_steps``; a fall here
    means the motion itself is unstable (every push result would be meaningless)."""
    env = gym.make(env_id, disturbances="none")
    env.reset(seed=3)
    limit = ENV_SPECS[env_id][1]
    for step in range(1, limit + 1):
        _, _, terminated, truncated, info = env.step(_zero(env))
        assert not terminated, (step, info["fall_cause"])
        assert truncated == (step == limit)
    assert env.unwrapped.data.time == pytest.approx(limit * 0.01)
    env.close()


@pytest.mark.parametrize("action_mode", ACTION_MODES)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_random_actions_never_raise(env_id: str, action_mode: str) -> None:
    """Any action inside ``action_space`` must be accepted for 1000 steps (falls end the
    episode, they never raise). Seed 11 made the step-mode lunge ask the leg IK for an
    unreachable foot pose (IKUnreachableError out of ``step``), which kills a training run."""
    env = gym.make(env_id, action_mode=action_mode)
    env.action_space.seed(11)
    env.reset(seed=11)
    for _ in range(1000):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    env.close()


# --------------------------------------------------------------------------- the manual
def _doc_tables() -> dict[str, list[dict[str, str]]]:
    """The class docstring's Markdown tables by section heading, as rows of header -> cell."""
    tables: dict[str, list[list[str]]] = {}
    section = ""
    for line in inspect.cleandoc(PushRecoveryEnv.__doc__ or "").splitlines():
        text = line.strip()
        if text.startswith("## "):
            section = text[3:].strip()
        elif text.startswith("|") and section:
            tables.setdefault(section, []).append([c.strip() for c in text.strip("|").split("|")])
    out: dict[str, list[dict[str, str]]] = {}
    for name, rows in tables.items():
        header, body = rows[0], rows[2:]  # rows[1] is the |---| separator
        assert all(len(r) == len(header) for r in body), f"ragged table in {name!r}"
        out[name] = [dict(zip(header, r, strict=True)) for r in body]
    return out


def test_docstring_has_the_manual_tables() -> None:
    """The manual must keep its six tables (Conventions); a missing one is a missing manual page."""
    tables = _doc_tables()
    for section in (
        "Action space",
        "Observation space",
        "Rewards",
        "Episode end",
        "Arguments",
        "Version history",
    ):
        assert tables.get(section), f"no table under '## {section}'"


@pytest.mark.parametrize("obs_mode", OBS_MODES)
def test_docstring_observation_table(obs_mode: str) -> None:
    """The Observation table must list ``observation_structure`` (names, sizes, order); else
    users slice the observation wrongly."""
    rows = _doc_tables()["Observation space"]
    modes = ("minimal",) if obs_mode == "minimal" else ("minimal", "proprio")
    documented = [(r["name"], int(r["size"])) for r in rows if r["obs_mode"] in modes]
    env = PushRecoveryEnv(obs_mode=obs_mode)
    assert documented == list(env.observation_structure.items())
    assert sum(s for _, s in documented) == env.observation_space.shape[0]


@pytest.mark.parametrize("action_mode", ACTION_MODES)
def test_docstring_action_table(action_mode: str) -> None:
    """The Action table's shape, indices and range per mode must match ``action_space``."""
    rows = [r for r in _doc_tables()["Action space"] if r["action_mode"] == action_mode]
    assert rows, f"action_mode {action_mode!r} not documented"
    env = PushRecoveryEnv(action_mode=action_mode)
    shapes = {ast.literal_eval(r["shape"]) for r in rows}
    assert shapes == {env.action_space.shape}
    indices: list[int] = []
    for r in rows:
        lo, _, hi = r["index"].partition("-")
        indices.extend(range(int(lo), int(hi or lo) + 1))
    assert sorted(indices) == list(range(env.action_space.shape[0]))
    for r in rows:
        assert ast.literal_eval(r["range"]) == [-1, 1]
    assert np.all(env.action_space.low == -1.0) and np.all(env.action_space.high == 1.0)


def test_docstring_reward_table() -> None:
    """The Rewards table must name exactly the ``reward_*`` terms the env reports in info."""
    documented = {r["term"] for r in _doc_tables()["Rewards"]}
    env = PushRecoveryEnv(disturbances="none")
    _, info = env.reset(seed=0)
    _, _, _, _, info = env.step(_zero(env))
    assert documented == {k for k in info if k.startswith("reward_")} == set(REWARD_TERMS)


def test_docstring_episode_end_table() -> None:
    """The Episode-end table's thresholds must be FallCriteria's defaults."""
    text = " ".join(r["condition"] for r in _doc_tables()["Episode end"])
    tilt = re.search(r"max_tilt``\s*\((\d+(?:\.\d+)?)°\)", text)
    height = re.search(r"min_trunk_height``\s*\((\d+(?:\.\d+)?) m\)", text)
    assert tilt and height, text
    assert math.radians(float(tilt.group(1))) == pytest.approx(FallCriteria().max_tilt)
    assert float(height.group(1)) == pytest.approx(FallCriteria().min_trunk_height)


def _documented_arguments() -> dict[str, str]:
    """Argument name -> default cell; a row ``width, height | 640, 480`` names two."""
    out: dict[str, str] = {}
    for row in _doc_tables()["Arguments"]:
        names = [n.strip() for n in row["argument"].split(",")]
        if len(names) == 1:
            out[names[0]] = row["default"]
        else:
            defaults = [d.strip() for d in row["default"].split(",")]
            assert len(defaults) == len(names), row
            out.update(zip(names, defaults, strict=True))
    return out


def _constructor_parameters() -> dict[str, inspect.Parameter]:
    params = inspect.signature(PushRecoveryEnv.__init__).parameters
    return {n: p for n, p in params.items() if n != "self"}


def test_docstring_arguments_exist() -> None:
    """Every documented argument must be a constructor parameter (no stale rows)."""
    missing = sorted(set(_documented_arguments()) - set(_constructor_parameters()))
    assert not missing, f"documented but not in __init__: {missing}"


def test_docstring_documents_every_argument() -> None:
    """Every constructor parameter must have a row in the Arguments table (Conventions: the
    docstring is the manual); a missing row is an argument users cannot discover."""
    undocumented = sorted(set(_constructor_parameters()) - set(_documented_arguments()))
    assert not undocumented, f"__init__ parameters missing from the Arguments table: {undocumented}"


def test_docstring_argument_defaults() -> None:
    """Defaults written as simple literals in the Arguments table must equal the signature's."""
    params = _constructor_parameters()
    checked = 0
    for name, cell in _documented_arguments().items():
        if name not in params:
            continue
        try:
            documented = ast.literal_eval(cell)
        except (ValueError, SyntaxError):
            continue  # not a simple literal (e.g. "RandomPushes()")
        assert documented == params[name].default, (name, cell, params[name].default)
        checked += 1
    assert checked >= 15


# --------------------------------------------------------------------------- bad input
def _raises_naming(fn: Callable[[], Any], *tokens: str) -> None:
    with pytest.raises(ValueError) as exc:
        fn()
    message = str(exc.value)
    for token in tokens:
        assert token in message, f"{token!r} not in {message!r}"


@pytest.mark.parametrize(
    ("kwargs", "tokens"),
    [
        ({"motion": "run"}, ("motion", "'run'")),
        ({"imu_filter": "kalman"}, ("imu_filter", "'kalman'")),
        ({"obs_mode": "full"}, ("obs_mode", "'full'")),
        ({"action_mode": "torque"}, ("action_mode", "'torque'")),
        ({"render_mode": "bogus"}, ("render_mode", "'bogus'")),
        ({"kick_leg": "middle"}, ("kick_leg", "'middle'")),
        ({"command": (5.0, 0.0, 0.0)}, ("command", "vx", "5.0")),
        ({"command": (0.0, 0.0, 50.0)}, ("command", "yaw_rate", "50.0")),
        ({"command": (0.1, 0.0)}, ("command",)),
        ({"disturbances": "lots"}, ("disturbances", "'lots'")),
        ({"disturbances": 3}, ("disturbances", "3")),
        ({"disturbances": ["push"]}, ("disturbances[0]", "'push'")),
        (
            {"disturbances": [{"type": "push", "force": -5, "duration": 0.1, "direction_deg": 0}]},
            ("disturbances[0]", "force", "-5"),
        ),
        ({"max_step_offset": -0.1}, ("max_step_offset", "-0.1")),
        ({"residual_scale": math.nan}, ("residual_scale", "nan")),
        ({"fall_penalty": -1.0}, ("fall_penalty", "-1.0")),
        ({"width": 8}, ("width", "8")),
    ],
    ids=lambda v: str(v)[:40] if isinstance(v, dict) else None,
)
@pytest.mark.filterwarnings("ignore:.*not in the possible render_modes")
def test_bad_constructor_argument_raises(kwargs: dict[str, Any], tokens: tuple[str, ...]) -> None:
    """Bad constructor arguments must raise ValueError naming the argument and value
    (Conventions), through ``gym.make`` as users call it, not fail later or silently."""
    _raises_naming(lambda: gym.make("pushbench/Walk-v1", **kwargs), *tokens)


@pytest.mark.parametrize(
    ("make_event", "tokens"),
    [
        (lambda: Push(force=-5.0, duration=0.1, direction_deg=0.0), ("Push.force", "-5.0")),
        (lambda: Push(force=5.0, duration=-0.1, direction_deg=0.0), ("Push.duration", "-0.1")),
        (lambda: Push(force=5.0, duration=0.0, direction_deg=0.0), ("Push.duration", "0.0")),
        (lambda: RandomPushes(force=(10, 5)), ("RandomPushes.force", "(10, 5)")),
    ],
    ids=["push-negative-force", "push-negative-duration", "push-zero-duration", "force-min>max"],
)
def test_bad_disturbance_event_raises(
    make_event: Callable[[], Any], tokens: tuple[str, ...]
) -> None:
    """Invalid disturbance events must be refused when built (ValueError naming field and
    value), so a bad suite or script fails loudly instead of pushing the wrong way."""
    _raises_naming(make_event, *tokens)


@pytest.mark.parametrize("action_mode", ACTION_MODES)
def test_bad_action_raises(action_mode: str) -> None:
    """Actions of the wrong shape, NaN or outside [-1, 1] must raise ValueError naming
    ``action`` (not be clipped or propagated into the physics), and leave the env usable."""
    env = gym.make("pushbench/Walk-v1", action_mode=action_mode)
    env.reset(seed=0)
    env.step(_zero(env))
    n = env.action_space.shape[0]
    _raises_naming(lambda: env.step(np.zeros(n + 1, np.float32)), "action", f"({n + 1},)")
    _raises_naming(lambda: env.step(np.zeros((1, n), np.float32)), "action", f"(1, {n})")
    nan = _zero(env)
    nan[0] = np.nan
    _raises_naming(lambda: env.step(nan), "action", "nan")
    big = _zero(env)
    big[-1] = 2.0
    _raises_naming(lambda: env.step(big), "action", "2.")
    time_before = env.unwrapped.data.time
    obs, _, _, _, _ = env.step(_zero(env))
    assert env.unwrapped.data.time == pytest.approx(time_before + 0.01)
    assert np.all(np.isfinite(obs))
    env.close()


# --------------------------------------------------------------------------- physics divergence
def _blow_up_qvel(env: PushRecoveryEnv) -> None:
    env.data.qvel[:] = 1e10


def _nan_qpos(env: PushRecoveryEnv) -> None:
    env.data.qpos[3] = np.nan


def _huge_force(env: PushRecoveryEnv) -> None:
    env.data.xfrc_applied[env.model.body(env.sim.spec.trunk_body).id, :3] = 1e12


@pytest.mark.parametrize("break_it", [_blow_up_qvel, _nan_qpos, _huge_force])
def test_physics_divergence_terminates_and_reset_recovers(
    break_it: Callable[[PushRecoveryEnv], None],
) -> None:
    """A diverging simulation must end the episode (``terminated``,
    ``info["physics_diverged"] is True``, finite obs and reward) instead of raising or emitting
    NaN, and ``reset()`` must give a clean, normal episode; else one bad episode kills training."""
    env = gym.make("pushbench/Stand-v1", disturbances="none")
    env.reset(seed=0)
    env.step(_zero(env))
    break_it(env.unwrapped)
    obs, reward, terminated, truncated, info = env.step(_zero(env))
    assert terminated is True and truncated is False
    assert info["physics_diverged"] is True
    assert np.all(np.isfinite(obs)) and math.isfinite(reward)
    assert reward == pytest.approx(sum(info[k] for k in REWARD_TERMS))

    obs, info = env.reset()
    assert np.all(np.isfinite(obs))
    assert info["physics_diverged"] is False
    data = env.unwrapped.data
    assert data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0
    assert not np.any(data.xfrc_applied), "reset must clear applied forces"
    for _ in range(100):
        obs, _, terminated, _, info = env.step(_zero(env))
        assert not terminated, info["fall_cause"]
        assert info["physics_diverged"] is False
        assert np.all(np.isfinite(obs))
    assert abs(info["true_roll"]) < 0.1 and abs(info["true_pitch"]) < 0.1
    env.close()


# --------------------------------------------------------------------------- info, observations
def _check_public_info(info: dict[str, Any]) -> None:
    missing = [k for k in PUBLIC_INFO_KEYS if k not in info]
    assert not missing, f"public info keys missing: {missing}"
    for k in ("true_roll", "true_pitch", "true_roll_rate", "true_pitch_rate"):
        assert isinstance(info[k], float) and math.isfinite(info[k]), k
    counts = info["imu_counts"]
    assert set(counts) >= {"acc", "gyro"}
    for axis in ("acc", "gyro"):
        assert np.issubdtype(np.asarray(counts[axis]).dtype, np.integer), axis
    assert isinstance(info["disturbances"], list)
    assert isinstance(info["fallen"], bool) and isinstance(info["physics_diverged"], bool)
    if info["fallen"]:
        assert isinstance(info["fall_time"], float) and isinstance(info["fall_cause"], str)
    else:
        assert info["fall_time"] is None and info["fall_cause"] is None


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_public_info_keys(env_id: str) -> None:
    """Reset and step infos must carry the public ``info`` keys with their types (ground truth
    as finite floats, integer IMU counts, the event list, fall labels); the benchmark's
    labels and users' scripts read them."""
    env = gym.make(env_id)
    env.action_space.seed(0)
    _, info = env.reset(seed=0)
    _check_public_info(info)
    for _ in range(50):
        _, _, terminated, _, info = env.step(env.action_space.sample())
        _check_public_info(info)
        if terminated:
            break
    env.close()


def test_scheduled_push_appears_in_info() -> None:
    """A scheduled push must show up in ``info["disturbances"]`` once it started (not before),
    with its impulse (force x duration) and direction; the recovery track is reported from it."""
    push = Push(force=20.0, duration=0.1, direction_deg=90.0, start_time=0.2)
    env = gym.make("pushbench/Stand-v1", disturbances=[push])
    _, info = env.reset(seed=0)
    assert info["disturbances"] == []
    seen_at = None
    for _ in range(60):
        _, _, terminated, _, info = env.step(_zero(env))
        assert not terminated
        if info["disturbances"] and seen_at is None:
            seen_at = info["time"]
        elif seen_at is None:
            assert info["time"] <= push.start_time + 1e-9
    assert seen_at is not None and seen_at == pytest.approx(push.start_time + 0.01)
    (record,) = info["disturbances"]
    assert record["type"] == "push"
    assert record["impulse"] == pytest.approx(2.0)
    assert record["force"] == pytest.approx(20.0)
    assert record["duration"] == pytest.approx(0.1)
    assert record["direction_deg"] == pytest.approx(90.0)
    assert record["start_time"] == pytest.approx(0.2)
    assert record["end_time"] == pytest.approx(0.3)
    env.close()


@pytest.mark.parametrize("obs_mode", OBS_MODES)
def test_observation_structure(obs_mode: str) -> None:
    """``observation_structure`` must start with the paper's filtered attitude
    (``roll``, ``pitch``, ``roll_rate``, ``pitch_rate``) and sum to the observation size, and its
    slices must hold what they name (command, gait phase, joints); policies index by it."""
    env = gym.make("pushbench/Walk-v1", obs_mode=obs_mode, disturbances="none")
    structure = env.unwrapped.observation_structure
    assert list(structure)[:4] == ["roll", "pitch", "roll_rate", "pitch_rate"]
    assert all(structure[k] == 1 for k in ("roll", "pitch", "roll_rate", "pitch_rate"))
    assert sum(structure.values()) == env.observation_space.shape[0]
    obs, _ = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape and obs.dtype == np.float32
    offsets: dict[str, slice] = {}
    start = 0
    for name, size in structure.items():
        offsets[name] = slice(start, start + size)
        start += size
    for _ in range(150):  # the engine rate-limits the command from 0 to Walk-v1's (0.1, 0, 0)
        obs, *_ = env.step(_zero(env))
    np.testing.assert_allclose(obs[offsets["command"]], (0.1, 0.0, 0.0), atol=1e-6)
    assert np.sum(obs[offsets["gait_phase"]] ** 2) == pytest.approx(1.0, abs=1e-5)
    assert obs[offsets["lunge_active"]][0] == 0.0
    if obs_mode == "proprio":
        u = env.unwrapped
        joints = u.sim.spec.all_joints()
        q = [u.data.qpos[u.model.jnt_qposadr[u.model.joint(j).id]] for j in joints]
        np.testing.assert_allclose(obs[offsets["joint_pos"]], q, rtol=1e-6, atol=1e-6)
    env.close()


@pytest.mark.parametrize("imu_filter", IMU_FILTERS)
def test_filtered_attitude_tracks_ground_truth(imu_filter: str) -> None:
    """Standing undisturbed, the observed roll/pitch must track ``info["true_roll"/"true_pitch"]``
    within 3° after the filter settles (0.5 s); else the sensor chain (IMU axes, calibration,
    filter scaling) feeds the policy a wrong attitude."""
    env = gym.make("pushbench/Stand-v1", disturbances="none", imu_filter=imu_filter)
    env.reset(seed=3)
    errors = []
    for _ in range(300):
        obs, _, terminated, _, info = env.step(_zero(env))
        assert not terminated
        errors.append((obs[0] - info["true_roll"], obs[1] - info["true_pitch"]))
    worst = np.degrees(np.max(np.abs(np.asarray(errors[50:])), axis=0))
    assert np.all(worst < 3.0), f"max |filtered - true| (roll, pitch) = {worst} deg"
    env.close()


def test_info_ground_truth_is_mujocos_site_attitude() -> None:
    """The env reads its ground-truth rates from MuJoCo's gyro sensor (cheap); they must be the
    site's own angular velocity from ``mj_objectVelocity`` (``attitude_ground_truth``), on a
    walking, pushed robot. A failure means info's truth is not MuJoCo's state."""
    from pushbench.envs.disturbances.events import Push
    from pushbench.envs.sensing.imu import attitude_ground_truth

    env = gym.make(
        "pushbench/Walk-v1", disturbances=[Push(force=10.0, duration=0.1, direction_deg=90.0)]
    )
    env.reset(seed=2)
    u = env.unwrapped
    site = u.model.site(u.sim.spec.imu_site).id
    worst = 0.0
    for _ in range(200):
        _, _, terminated, _, info = env.step(np.zeros(3, dtype=np.float32))
        truth = attitude_ground_truth(u.model, u.data, site)
        got = (
            info["true_roll"],
            info["true_pitch"],
            info["true_roll_rate"],
            info["true_pitch_rate"],
        )
        worst = max(worst, max(abs(a - b) for a, b in zip(got, truth, strict=True)))
        assert not terminated
    assert worst < 1e-9
    assert max(abs(info["true_roll_rate"]), abs(info["true_pitch_rate"])) > 0.0


def test_an_env_made_without_render_mode_drops_only_the_textures() -> None:
    """No render_mode: the model carries no textures (the ~5 MB skybox and floor checker),
    and nothing the physics reads changes: every other model array is the same as the
    rendering env's, and so is a pushed walk, step for step. If this fails, leaving the
    textures out changed the benchmark's physics."""
    from pushbench.envs.push_env import build_env_model
    from pushbench.envs.robots import get_robot

    spec = get_robot("kidsize").spec
    drawn, bare = build_env_model(spec), build_env_model(spec, textures=False)
    assert drawn.ntexdata > 1_000_000 and bare.ntex == 0 and bare.ntexdata == 0
    for name in dir(drawn):
        value = getattr(drawn, name)
        if name.startswith(("tex", "mat_tex", "name", "_")) or not isinstance(value, np.ndarray):
            continue  # the textures themselves and the name table that lists them
        assert np.array_equal(value, getattr(bare, name), equal_nan=True), name
    envs = [
        gym.make("pushbench/Walk-v1", render_mode=mode, disturbances="train")
        for mode in ("rgb_array", None)
    ]
    assert envs[0].unwrapped.model.ntexdata > 0 and envs[1].unwrapped.model.ntexdata == 0
    obs = [env.reset(seed=7)[0] for env in envs]
    assert np.array_equal(obs[0], obs[1])
    action = np.array([1.0, 0.3, -0.2], dtype=np.float32)
    for k in range(300):
        a = action if 100 <= k < 110 else np.zeros(3, dtype=np.float32)
        steps = [env.step(a) for env in envs]
        assert np.array_equal(steps[0][0], steps[1][0]) and steps[0][1] == steps[1][1], k
    for env in envs:
        env.close()
