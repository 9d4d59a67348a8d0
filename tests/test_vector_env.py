"""The native vector env against N single envs stepped alone (``gym.make``), bit for bit.

What is covered, exactly (robot steps = sub-envs x vector steps):

* N = 1, 1000 steps; N = 7, 1000 steps (both Walk-v1, step actions, minimal observation,
  fixed-point filter, a random schedule with pushes, balls and sensor faults frequent enough
  that robots fall, and a 100-step time limit: terminations, truncations and autoresets);
* N = 64, 60 steps, same disturbances, two physics threads, a 40-step time limit;
* N = 7, 300 steps, every other mode: joint_residual actions with the proprio observation and
  the float filter (with domain randomization: latencies), the unfiltered IMU, Stand-v1 and
  Kick-v1, and a fixed event list (push, ball, sensor fault);
* the N = 1 and 7 runs, every mode and a diverged robot, each both with the arrays over the
  robots (``batched=True``, the default from 8 or 16 robots on) and with each robot's own
  env code (``batched=False``);
* Gymnasium's SAME_STEP autoreset against ``SyncVectorEnv(autoreset_mode=SAME_STEP)``,
  DISABLED with ``reset_mask``, and one vs three threads, each by default and batched.

If one of these fails, a sub-env of the vector env no longer runs the single env's episode:
a training run or an evaluation through the vector env would see other robots than the
benchmark's.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import pushbench  # noqa: F401
from pushbench.envs.disturbances.events import (
    Collision,
    DomainRandomization,
    Push,
    RandomPushes,
    SensorFault,
)
from pushbench.envs.vector_env import PushVectorEnv

HARSH = RandomPushes(
    interval=(0.4, 0.9),
    first_after=0.2,
    force=(5.0, 70.0),
    collision_probability=0.3,
    sensor_fault_probability=0.3,
)


def make_vec(env_id: str, n: int, **kwargs: Any) -> PushVectorEnv:
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    assert isinstance(venv, PushVectorEnv)
    return venv


def same(a: Any, b: Any) -> bool:
    """Exact equality, NaN equal to NaN, arrays element- and dtype-wise."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return bool(a == b)


def check_info(vinfo: dict[str, Any], i: int, info: dict[str, Any], where: str) -> None:
    assert set(vinfo) == set(info) | {f"_{k}" for k in info}, where
    for key, value in info.items():
        assert vinfo[f"_{key}"][i], (where, key)
        if isinstance(value, dict):
            for sub, v in value.items():
                assert same(vinfo[key][sub][i], v), (where, key, sub)
        else:
            got = vinfo[key][i]
            assert same(got, value), (where, key, got, value)
            assert type(got) is type(value) or isinstance(got, np.generic), (where, key)


def check_dict(got: dict[str, Any], want: dict[str, Any], where: str) -> None:
    """A sub-env's own info dict (``venv.step_infos[i]``, what the SB3 adapter hands on)
    against the single env's: same keys, values and Python types."""
    assert list(got) == list(want), where
    for key, value in want.items():
        if isinstance(value, dict):
            assert list(got[key]) == list(value), (where, key)
            for sub, v in value.items():
                assert same(got[key][sub], v) and got[key][sub].dtype == v.dtype, (where, key)
        else:
            assert same(got[key], value), (where, key, got[key], value)
            assert type(got[key]) is type(value), (where, key, type(got[key]), type(value))


def run_against_singles(
    env_id: str, n: int, steps: int, seed: int, vec_kwargs: dict[str, Any], **kwargs: Any
) -> dict[str, int]:
    """Step the vector env and N ``gym.make`` envs (NEXT_STEP autoreset by hand) with the
    same actions; assert everything equal; return how many episodes ended and how."""
    venv = make_vec(env_id, n, **vec_kwargs, **kwargs)
    singles = [gym.make(env_id, **kwargs) for _ in range(n)]
    space = venv.single_action_space
    rng = np.random.default_rng(seed)
    obs, vinfo = venv.reset(seed=seed)
    for i, env in enumerate(singles):
        o, info = env.reset(seed=seed + i)
        assert np.array_equal(obs[i], o)
        check_info(vinfo, i, info, f"reset {i}")
    pending = [False] * n
    ends = {"terminated": 0, "truncated": 0}
    for t in range(steps):
        actions = rng.uniform(-1.0, 1.0, (n, *space.shape)).astype(np.float32)
        obs, rew, term, trunc, vinfo = venv.step(actions)
        assert obs.dtype == np.float32 and rew.dtype == np.float64
        for i, env in enumerate(singles):
            if pending[i]:
                o, info = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, info = env.step(actions[i])
            pending[i] = te or tr
            where = f"step {t} env {i}"
            assert np.array_equal(obs[i], o), where
            assert rew[i] == r and term[i] == te and trunc[i] == tr, where
            check_info(vinfo, i, info, where)
            check_dict(venv.step_infos[i], info, where)
            ends["terminated"] += te
            ends["truncated"] += tr and not te
    venv.close()
    return ends


# batched: the arrays over the robots (the default from 8 / 16 robots on) or each robot
# through its own env's code (the default below); both must be the single env's episodes.
BATCHED = pytest.mark.parametrize("batched", [True, False], ids=["arrays", "per-robot"])


@BATCHED
@pytest.mark.parametrize(("n", "steps"), [(1, 1000), (7, 1000)])
def test_walk_matches_single_envs_through_falls_and_time_limits(
    n: int, steps: int, batched: bool
) -> None:
    ends = run_against_singles(
        "pushbench/Walk-v1",
        n,
        steps,
        100,
        {"batched": batched},
        disturbances=HARSH,
        max_episode_steps=100,
    )
    # The comparison must have gone through autoresets of both kinds.
    assert ends["terminated"] > 0 and ends["truncated"] > 0, ends


def test_64_robots_two_threads_match_single_envs() -> None:
    ends = run_against_singles(
        "pushbench/Walk-v1",
        64,
        60,
        7,
        {"num_threads": 2},
        disturbances=HARSH,
        max_episode_steps=40,
    )
    assert ends["truncated"] == 64, ends  # every robot through one autoreset


@pytest.mark.parametrize(
    ("env_id", "kwargs"),
    [
        (
            "pushbench/Walk-v1",
            {
                "action_mode": "joint_residual",
                "obs_mode": "proprio",
                "imu_filter": "float",
                "disturbances": HARSH,
                "domain_randomization": DomainRandomization(),
            },
        ),
        ("pushbench/Walk-v1", {"imu_filter": "none", "disturbances": HARSH}),
        (
            "pushbench/Walk-v1",
            {
                "obs_mode": "proprio",
                "disturbances": HARSH,
                "domain_randomization": DomainRandomization(),
            },
        ),
        ("pushbench/Stand-v1", {"obs_mode": "proprio", "disturbances": HARSH}),
        ("pushbench/Kick-v1", {"action_mode": "joint_residual", "disturbances": HARSH}),
        (
            "pushbench/Walk-v1",
            {
                "disturbances": [
                    Push(force=30.0, duration=0.1, direction_deg=90.0, start_time=0.5),
                    Collision(mass=0.4, speed=4.0, direction_deg=180.0, start_time=1.2),
                    SensorFault(kind="dropout", magnitude=0.5, start_time=0.3, duration=1.0),
                    SensorFault(kind="acc_offset", magnitude=1.0, start_time=1.5),
                ]
            },
        ),
    ],
    ids=["residual-proprio-float-dr", "unfiltered", "proprio-dr", "stand", "kick", "events"],
)
@BATCHED
def test_every_mode_matches_single_envs(env_id: str, kwargs: dict[str, Any], batched: bool) -> None:
    run_against_singles(env_id, 7, 300, 3, {"batched": batched}, max_episode_steps=120, **kwargs)


def test_same_step_autoreset_matches_sync_vector_env() -> None:
    n, kwargs = 5, {"disturbances": HARSH, "max_episode_steps": 80}
    venv = make_vec("pushbench/Walk-v1", n, autoreset_mode="same_step", **kwargs)
    sync = gym.make_vec(
        "pushbench/Walk-v1",
        num_envs=n,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": AutoresetMode.SAME_STEP},
        **kwargs,
    )
    a, _ = venv.reset(seed=11)
    b, _ = sync.reset(seed=11)
    assert np.array_equal(a, b)
    rng = np.random.default_rng(0)
    ended = 0
    for t in range(200):
        act = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
        oa, ra, ta, ua, ia = venv.step(act)
        ob, rb, tb, ub, ib = sync.step(act)
        assert np.array_equal(oa, ob) and np.array_equal(ra, rb), t
        assert np.array_equal(ta, tb) and np.array_equal(ua, ub), t
        assert ("final_obs" in ia) == ("final_obs" in ib), t
        if "final_obs" in ib:
            assert np.array_equal(ia["_final_obs"], ib["_final_obs"])
            for i in np.flatnonzero(ib["_final_obs"]):
                ended += 1
                assert np.array_equal(ia["final_obs"][i], ib["final_obs"][i])
                assert ia["final_info"]["time"][i] == ib["final_info"]["time"][i]
                assert ia["final_info"]["fallen"][i] == ib["final_info"]["fallen"][i]
            assert np.array_equal(ia["time"], ib["time"])  # reset rows: the reset's info
    assert ended > 0
    venv.close()
    sync.close()


def test_disabled_autoreset_needs_reset_mask() -> None:
    venv = make_vec("pushbench/Walk-v1", 3, autoreset_mode="disabled", max_episode_steps=5)
    venv.reset(seed=0)
    act = np.zeros((3, 3), dtype=np.float32)
    for _ in range(5):
        _, _, _, trunc, _ = venv.step(act)
    assert trunc.all()
    with pytest.raises(ValueError, match="reset_mask"):
        venv.step(act)
    mask = np.array([True, False, True])
    single = gym.make("pushbench/Walk-v1")
    single.reset(seed=0)
    obs, info = venv.reset(seed=0, options={"reset_mask": mask})
    assert np.array_equal(info["_time"], mask)
    assert np.array_equal(obs[0], single.reset(seed=0)[0])
    with pytest.raises(ValueError, match="reset_mask"):
        venv.step(act)  # sub-env 1 still waits for its reset
    venv.close()


def test_threads_and_batching_do_not_change_results() -> None:
    outs = []
    for threads, batched in ((1, None), (3, None), (1, True), (3, True)):
        venv = make_vec(
            "pushbench/Walk-v1", 7, num_threads=threads, batched=batched, disturbances=HARSH
        )
        obs, _ = venv.reset(seed=5)
        trace = [obs]
        rng = np.random.default_rng(1)
        for _ in range(150):
            obs, rew, term, _, _ = venv.step(rng.uniform(-1, 1, (7, 3)).astype(np.float32))
            trace += [obs, rew, term]
        venv.close()
        outs.append(trace)
    for other in outs[1:]:
        assert all(np.array_equal(a, b) for a, b in zip(outs[0], other, strict=True))


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"num_envs": 0}, ValueError, "num_envs"),
        ({"num_envs": 2.0}, TypeError, "num_envs"),
        ({"num_envs": 2, "num_threads": 0}, ValueError, "num_threads"),
        ({"num_envs": 2, "autoreset_mode": "sometimes"}, ValueError, "autoreset_mode"),
        ({"num_envs": 2, "render_mode": "rgb_array"}, ValueError, "render_mode"),
        ({"num_envs": 2, "max_episode_steps": 0}, ValueError, "max_episode_steps"),
        ({"num_envs": 2, "obs_mode": "pixels"}, ValueError, "obs_mode"),
        ({"num_envs": 2, "batched": "yes"}, TypeError, "batched"),
    ],
)
def test_bad_arguments_are_refused(kwargs: dict[str, Any], error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        PushVectorEnv(**kwargs)


def test_bad_actions_and_order_are_refused() -> None:
    venv = PushVectorEnv(2)
    with pytest.raises(ValueError, match="reset"):
        venv.step(np.zeros((2, 3)))
    venv.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(2, 3\)"):
        venv.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"actions\[1\].*\[-1, 1\]"):
        venv.step(np.array([[0, 0, 0], [0, 2.0, 0]]))
    with pytest.raises(ValueError, match=r"actions\[0\].*finite"):
        venv.step(np.array([[np.nan, 0, 0], [0, 0, 0]]))
    with pytest.raises(TypeError, match="actions"):
        venv.step("left")
    with pytest.raises(ValueError, match="seed"):
        venv.reset(seed=[1, 2, 3])
    venv.close()


def test_copied_model_steps_like_a_freshly_compiled_one() -> None:
    """build_env_model compiles once and hands out copies; a copy that lost or changed an
    array would step differently from a model compiled from the MJCF now."""
    import mujoco

    from pushbench.envs.disturbances.manager import add_projectile
    from pushbench.envs.push_env import build_env_model
    from pushbench.envs.robot.falls import add_ground_contact_sensors
    from pushbench.envs.robots.kidsize import SPEC

    spec = mujoco.MjSpec.from_file(str(SPEC.scene_xml))
    add_projectile(spec)
    add_ground_contact_sensors(spec, SPEC)
    fresh = spec.compile()
    copied = build_env_model(SPEC)
    build_env_model(SPEC)  # a second copy: the first must not share arrays with it
    assert copied.nq == fresh.nq and copied.nsensordata == fresh.nsensordata
    rng = np.random.default_rng(0)
    datas = [mujoco.MjData(m) for m in (fresh, copied)]
    for m, d in zip((fresh, copied), datas, strict=True):
        mujoco.mj_resetDataKeyframe(m, d, m.key(SPEC.home_key).id)
    for _ in range(200):
        u = rng.uniform(-0.3, 0.3, fresh.nu)
        for m, d in zip((fresh, copied), datas, strict=True):
            d.ctrl[:] = u
            mujoco.mj_step(m, d, nstep=5)
    assert np.array_equal(datas[0].qpos, datas[1].qpos)
    assert np.array_equal(datas[0].sensordata, datas[1].sensordata)


@BATCHED
def test_diverged_physics_matches_single_envs(batched: bool) -> None:
    """A robot whose physics diverges (NaN velocities: MuJoCo warns and resets its data)
    reports it as the single env does (zero observation, fall penalty, the resting IMU
    reading, ``physics_diverged``) while the others step on; if this fails, the vector
    env's batched sensing and step end treat a diverged row differently."""
    n, kwargs = 4, {"disturbances": "none", "max_episode_steps": 50}
    venv = make_vec("pushbench/Walk-v1", n, batched=batched, **kwargs)
    singles = [gym.make("pushbench/Walk-v1", **kwargs) for _ in range(n)]
    obs, _ = venv.reset(seed=3)
    for i, env in enumerate(singles):
        env.reset(seed=3 + i)
    act = np.zeros((n, 3), dtype=np.float32)
    seen, pending = 0, [False] * n
    for t in range(12):
        if t in (5, 8):  # robot 1, then robots 2 and 3 together
            for i in [1] if t == 5 else [2, 3]:
                venv.envs[i].data.qvel[:] = np.nan
                singles[i].unwrapped.data.qvel[:] = np.nan
        obs, rew, term, _, vinfo = venv.step(act)
        for i, env in enumerate(singles):
            if pending[i]:  # the NEXT_STEP reset after the divergence
                o, info = env.reset()
                r, te = 0.0, False
            else:
                o, r, te, _, info = env.step(act[i])
            pending[i] = te
            where = f"step {t} env {i}"
            assert np.array_equal(obs[i], o) and rew[i] == r and term[i] == te, where
            check_info(vinfo, i, info, where)
            check_dict(venv.step_infos[i], info, where)
            seen += bool(info.get("physics_diverged"))
    assert seen == 3
    venv.close()
