"""SB3's VecEnv over the native vector env against SB3's own DummyVecEnv of gym.make envs.

If these fail, an SB3 agent trained on the native vector env sees other episodes than one
trained on single envs with the same seed (the paired comparison of the two is void).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv

from pushbench.baselines.sb3_vec_env import NativeSb3VecEnv
from pushbench.envs.disturbances.events import RandomPushes
from pushbench.envs.vector_env import PushVectorEnv

ENV = "pushbench/Walk-v1"
HARSH = RandomPushes(interval=(0.4, 0.9), first_after=0.2, force=(20.0, 70.0))


def test_adapter_steps_like_dummy_vec_env_of_single_envs() -> None:
    n, kwargs = 3, {"disturbances": HARSH, "max_episode_steps": 90}
    native = NativeSb3VecEnv(
        gym.make_vec(ENV, num_envs=n, vectorization_mode="vector_entry_point",
                     autoreset_mode="same_step", **kwargs)
    )  # fmt: skip
    dummy = make_vec_env(
        lambda **kw: gym.make(ENV, **kw),
        n_envs=n, env_kwargs=kwargs, vec_env_cls=DummyVecEnv,
    )  # fmt: skip
    for v in (native, dummy):
        v.seed(40)
    a, b = native.reset(), dummy.reset()
    assert np.array_equal(a, b)
    rng = np.random.default_rng(2)
    ends = {"fall": 0, "time": 0}
    for t in range(250):
        act = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
        native.step_async(act)
        dummy.step_async(act)
        oa, ra, da, ia = native.step_wait()
        ob, rb, db, ib = dummy.step_wait()
        assert np.array_equal(oa, ob) and np.array_equal(ra, rb), t
        assert ra.dtype == rb.dtype and np.array_equal(da, db), t
        for x, y in zip(ia, ib, strict=True):
            assert x["TimeLimit.truncated"] == y["TimeLimit.truncated"], t
            assert x["time"] == y["time"] and x["fallen"] == y["fallen"], t
            if "terminal_observation" in y:
                assert np.array_equal(x["terminal_observation"], y["terminal_observation"])
                assert x["is_success"] == y["is_success"]
                ends["time" if y["is_success"] else "fall"] += 1
    assert ends["fall"] > 0 and ends["time"] > 0, ends
    native.close()
    dummy.close()


def test_adapter_refuses_next_step_autoreset() -> None:
    with pytest.raises(ValueError, match="same_step"):
        NativeSb3VecEnv(PushVectorEnv(1))
    with pytest.raises(TypeError, match="PushVectorEnv"):
        NativeSb3VecEnv(gym.make(ENV))


def test_ppo_on_the_native_env_learns_the_same_weights_as_on_single_envs() -> None:
    """Same seed, same hyperparameters: the PPO weights after 256 steps are identical."""
    from stable_baselines3 import PPO

    kwargs = {"disturbances": HARSH, "max_episode_steps": 90}
    params = []
    for kind in ("dummy", "native"):
        if kind == "native":
            venv = NativeSb3VecEnv(
                gym.make_vec(ENV, num_envs=2, vectorization_mode="vector_entry_point",
                             num_threads=2, autoreset_mode="same_step", **kwargs)
            )  # fmt: skip
        else:
            venv = make_vec_env(
                lambda **kw: gym.make(ENV, **kw), n_envs=2, env_kwargs=kwargs,
                vec_env_cls=DummyVecEnv,
            )  # fmt: skip
        model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=4,
                    device="cpu")  # fmt: skip
        model.learn(256)
        params.append({k: v.numpy().copy() for k, v in model.policy.state_dict().items()})
        venv.close()
    assert params[0].keys() == params[1].keys()
    for key in params[0]:
        assert np.array_equal(params[0][key], params[1][key]), key


def test_seed_map_maps_every_seeded_reset() -> None:
    """seed_map (the zoo's TrainingSeeds) applies to each sub-env's seed seed + i; unseeded
    resets continue each env's stream, as a DummyVecEnv of TrainingSeeds-wrapped envs."""
    from pushbench.baselines.zoo import TrainingSeeds, training_seed

    native = NativeSb3VecEnv(
        gym.make_vec(ENV, num_envs=2, vectorization_mode="vector_entry_point",
                     autoreset_mode="same_step"),
        seed_map=training_seed,
    )  # fmt: skip
    dummy = DummyVecEnv([lambda: TrainingSeeds(gym.make(ENV)) for _ in range(2)])
    plain = gym.make(ENV)
    for v in (native, dummy):
        v.seed(2**32 - 1)  # seed + 1 passes 2**32: still mapped into the range
    a, b = native.reset(), dummy.reset()
    assert np.array_equal(a, b)
    for i in range(2):
        assert np.array_equal(a[i], plain.reset(seed=training_seed(2**32 - 1 + i))[0])
    assert not np.array_equal(a[0], plain.reset(seed=2**32 - 1)[0])  # the map did apply
    assert np.array_equal(native.reset(), dummy.reset())  # unseeded: the envs' own streams
    with pytest.raises(TypeError, match="seed_map"):
        NativeSb3VecEnv(native.venv, seed_map=3)  # type: ignore[arg-type]
    native.close()
    dummy.close()
