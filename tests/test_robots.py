"""The robot registry and the second robot end to end: lookup, env, vector env, policies, suites.

What would be wrong if these failed: a robot name that is misspelt would be accepted (or
refused without saying what is allowed); the teen-size robot would not run through the same
env, JSON kwargs, reflex and runner as the kid-size one; or adding it would have changed
what the kid-size robot does.
"""

from __future__ import annotations

import dataclasses
import json

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import pushbench  # noqa: F401  (registers the envs)
from pushbench.baselines.policies import make_policy
from pushbench.baselines.policy_api import PolicyContext
from pushbench.envs.robot.falls import FallCriteria
from pushbench.envs.robot.motion_config import (
    CaptureStepConfig,
    KickConfig,
    LungeConfig,
    WalkConfig,
)
from pushbench.envs.robots import ROBOTS, Robot, get_robot, resolve_robot
from pushbench.envs.robots.kidsize import SPEC as KIDSIZE
from pushbench.envs.suites import content_hash, load_suite, parse_suite

NAMES = sorted(ROBOTS)


# ----------------------------------------------------------------------------- lookup
@pytest.mark.parametrize("bad", ["adultsize", "", "KIDSIZE", None, 3])
def test_unknown_robot_names_argument_value_and_choices(bad: object) -> None:
    """A lookup of anything but a registered name says which argument, what it got and
    which names exist, instead of a KeyError from the registry dict."""
    with pytest.raises(ValueError) as exc:
        get_robot(bad, "robot")
    message = str(exc.value)
    assert message.startswith("robot must be one of the registered robots")
    assert repr(bad) in message
    for name in NAMES:
        assert repr(name) in message


def test_resolve_robot_refuses_other_types_and_unregistered_specs() -> None:
    """A number is a TypeError naming the argument; a spec whose name is not registered is a
    ValueError naming ``robot.name``: its defaults (camera, configs) would be unknown."""
    with pytest.raises(TypeError, match=r"^robot must be a registered robot name"):
        resolve_robot(1.5)
    alien = dataclasses.replace(KIDSIZE, name="alien")
    with pytest.raises(ValueError, match=r"^robot\.name must be one of .*'alien'"):
        resolve_robot(alien)


@pytest.mark.parametrize("name", NAMES)
def test_each_registered_module_defines_its_robot(name: str) -> None:
    """Every registry line leads to a module whose ROBOT carries that name, a spec that
    compiles and the tracking camera it names, and configs of the right classes."""
    robot = get_robot(name)
    assert isinstance(robot, Robot) and robot.name == name
    model = robot.spec.load_model()
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, robot.tracking_camera) >= 0
    for value, cls in (
        (robot.walk, WalkConfig),
        (robot.kick, KickConfig),
        (robot.lunge, LungeConfig),
        (robot.capture, CaptureStepConfig),
        (robot.falls, FallCriteria),
    ):
        assert isinstance(value, cls)
    robot.walk.check_command(*robot.walk_command)


def test_kidsize_entry_is_the_class_defaults() -> None:
    """The kid-size robot's defaults are the configs' class defaults: the registry changed
    nothing for the robot every published result was measured on."""
    kid = get_robot("kidsize")
    assert kid.spec == KIDSIZE
    assert (kid.walk, kid.kick, kid.lunge, kid.capture, kid.falls) == (
        WalkConfig(),
        KickConfig(),
        LungeConfig(),
        CaptureStepConfig(),
        FallCriteria(),
    )
    assert kid.max_step_offset == 0.1 and kid.reflex == {}


# ----------------------------------------------------------------------------- env
def _episode(env: gym.Env, steps: int, seed: int = 3) -> tuple[np.ndarray, list[dict]]:
    obs, info = env.reset(seed=seed)
    rows, infos = [obs], [info]
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        action = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
        obs, _, terminated, truncated, info = env.step(action)
        rows.append(obs)
        infos.append(info)
        if terminated or truncated:
            break
    return np.array(rows), infos


def test_kidsize_by_name_spec_or_default_is_the_same_episode() -> None:
    """``robot="kidsize"``, ``robot=<its spec>`` and no robot argument are one env: the
    same episode bit for bit (random step requests and a push included)."""
    kw = {"disturbances": "random", "max_episode_steps": 150}
    runs = [
        _episode(gym.make("pushbench/Walk-v1", **kw, **extra), 150)[0]
        for extra in ({}, {"robot": "kidsize"}, {"robot": KIDSIZE})
    ]
    assert runs[0].shape[0] > 50
    for other in runs[1:]:
        assert np.array_equal(runs[0], other)


@pytest.mark.parametrize("env_id", ["pushbench/Stand-v1", "pushbench/Walk-v1", "pushbench/Kick-v1"])
@pytest.mark.parametrize("action_mode", ["step", "joint_residual"])
def test_teensize_env_builds_and_steps(env_id: str, action_mode: str) -> None:
    """The teen-size env has its own joint count in the action and observation spaces and
    steps through every motion with random actions; the env reports its robot."""
    env = gym.make(
        env_id,
        robot="teensize",
        action_mode=action_mode,
        obs_mode="proprio",
        disturbances="none",
        command=(0.14, 0.0, 0.0) if env_id.endswith("Walk-v1") else (0.0, 0.0, 0.0),
        max_episode_steps=60,
    )
    nu = len(get_robot("teensize").spec.all_joints())
    assert env.unwrapped.robot == "teensize"
    assert env.unwrapped.model.nu == nu == 22
    assert env.action_space.shape == ((3,) if action_mode == "step" else (nu,))
    assert env.unwrapped.observation_structure["joint_pos"] == nu
    rows, infos = _episode(env, 60)
    assert np.all(np.isfinite(rows))
    assert not any(i["physics_diverged"] for i in infos)


def test_teensize_stands_five_seconds_in_the_env() -> None:
    """Standing with no disturbance and no action, the teen-size robot is up after 5 s,
    both feet where they started (within 1 cm) and the trunk within 3 degrees of upright."""
    env = gym.make(
        "pushbench/Stand-v1", robot="teensize", disturbances="none", max_episode_steps=500
    )
    _, info = env.reset(seed=0)
    u = env.unwrapped
    spec = get_robot("teensize").spec
    soles = [u.model.site(spec.legs[s].sole_site).id for s in ("left", "right")]
    start = u.data.site_xpos[soles].copy()
    for _ in range(500):
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        assert not terminated
    assert truncated and not info["fallen"]
    assert np.abs(u.data.site_xpos[soles] - start).max() < 0.01
    assert max(abs(info["true_roll"]), abs(info["true_pitch"])) < np.radians(3.0)


def test_teensize_through_json_kwargs_and_the_vector_env() -> None:
    """The robot is a string, so it goes through JSON (suites, the runner, the zoo): the
    kwargs after a JSON round trip make the teen-size env, and the native vector env's
    sub-env 0 is the single env reset with the same seed, bit for bit."""
    kwargs = json.loads(json.dumps({"robot": "teensize", "command": [0.14, 0.0, 0.0]}))
    single = gym.make("pushbench/Walk-v1", disturbances="none", max_episode_steps=40, **kwargs)
    assert single.unwrapped.robot == "teensize"
    vec = gym.make_vec(
        "pushbench/Walk-v1",
        num_envs=2,
        vectorization_mode="vector_entry_point",
        disturbances="none",
        **kwargs,
    )
    obs_v, _ = vec.reset(seed=5)
    obs_s, _ = single.reset(seed=5)
    assert np.array_equal(obs_v[0], obs_s)
    for _ in range(20):
        a = np.zeros((2, 3), dtype=np.float32)
        obs_v, *_ = vec.step(a)
        obs_s, *_ = single.step(a[0])
        assert np.array_equal(obs_v[0], obs_s)
    vec.close()


# ----------------------------------------------------------------------------- policies
def test_policy_context_names_the_robot_and_the_reflex_uses_it() -> None:
    """The context carries the env's robot; the reflex takes that robot's pendulum height
    and the joint-residual reflex replays the teen-size engine (22 joints, not the
    kid-size 20, which it would refuse)."""
    env = gym.make(
        "pushbench/Stand-v1", robot="teensize", action_mode="joint_residual", disturbances="none"
    )
    context = PolicyContext.from_env(env)
    assert context.robot == "teensize"
    policy = make_policy("paper-reflex", context)
    assert policy.params.pendulum_height == get_robot("teensize").reflex["pendulum_height"]
    assert policy._residual.nominal.spec.name == "teensize"
    obs, _ = env.reset(seed=0)
    action, _ = policy.predict(obs)
    assert action.shape == (22,) and np.all(action == 0.0)  # nothing to recover from yet


# ----------------------------------------------------------------------------- suites
def _tiny_suite(robot: str | None) -> dict:
    data = load_suite("stand-push-v0").to_dict()
    data["name"] = "tiny-stand-v0"
    data["episode_duration_s"] = 1.0
    data["episodes"] = [
        {**ep, "id": f"tiny-stand-v0/{i:04d}", "disturbances": []}
        for i, ep in enumerate(data["episodes"][:1])
    ]
    if robot is not None:
        data["robot"] = robot
    return data


def test_suite_robot_field() -> None:
    """A suite may name its robot; one without the field is kid-size and hashes as before
    (its dict has no ``robot`` key), naming ``kidsize`` explicitly is the same suite, and an
    unknown robot is refused naming the file and the field."""
    plain = parse_suite(_tiny_suite(None))
    explicit = parse_suite(_tiny_suite("kidsize"))
    teen = parse_suite(_tiny_suite("teensize"))
    assert plain.robot == "kidsize" and "robot" not in plain.to_dict()
    assert content_hash(plain) == content_hash(explicit)
    assert teen.robot == "teensize" and teen.env_kwargs == {"robot": "teensize"}
    assert content_hash(teen) != content_hash(plain)
    assert parse_suite(teen.to_dict()) == teen
    with pytest.raises(ValueError, match=r"^<suite>: field 'robot': robot must be one of"):
        parse_suite(_tiny_suite("adultsize"))


def test_runner_runs_the_suites_robot_and_records_it(tmp_path) -> None:
    """The runner makes the suite's robot and writes it into the records' identity (so a
    kid-size and a teen-size run of the same policy can never be mixed); a conflicting
    ``robot=`` env kwarg is refused naming both robots."""
    from pushbench.baselines.evaluation import evaluate, read_jsonl

    suite = parse_suite(_tiny_suite("teensize"))
    evaluate("no-reflex", suite, tmp_path / "teen", progress=False)
    (record,) = read_jsonl(tmp_path / "teen" / "episodes.jsonl")
    assert record["env_kwargs"] == {"robot": "teensize"}
    assert record["survived"]
    with pytest.raises(ValueError, match=r"robot='kidsize'.*'teensize'"):
        evaluate("no-reflex", suite, tmp_path / "bad", env_kwargs={"robot": "kidsize"})


def test_capturability_is_the_robots_own() -> None:
    """Each robot's capturability bounds come from its own model: the heavier, taller
    teen-size robot (about 2.3 x the mass, 1.7 x the CoM height) survives larger pushes
    standing still, in every direction."""
    kid, teen = get_robot("kidsize").capturability(), get_robot("teensize").capturability()
    assert teen.mass > 2.0 * kid.mass and teen.com_height > 1.5 * kid.com_height
    for d, bound in kid.bound_by_direction.items():
        assert teen.bound_by_direction[d]["0"] > bound["0"]
