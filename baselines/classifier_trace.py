"""The paper's classifier run open loop on an env: the per-step record Fig. 3 and Fig. 4 plot."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from pushbench.baselines.classifier import ClassifierParams, InstabilityClassifier
from pushbench.baselines.policy_api import PolicyContext


def classifier_trace(
    env: gym.Env, seed: int, duration: float, warmup: float = 0.0
) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Step ``env`` with zero actions for ``duration`` s (or until it falls), the default
    classifier reading each observation. Returns per-step arrays (rad, rad/s, s) — ``t``,
    ``att`` (filtered roll, pitch), ``L``, ``N`` (neutral), ``D`` (deviation), ``alarm``,
    ``score``, ``truth`` (true roll, pitch) — and the last ``info``; closes ``env``.

    ``warmup`` s are stepped first with the filter running and the classifier not yet
    started (its neutral starts at N_L,0 = 0 when it does): a robot whose filter has been on
    since power-up; ``t`` then counts from the classifier's start."""
    if not (isinstance(warmup, int | float) and warmup >= 0):
        raise ValueError(f"warmup={warmup!r} must be a number of seconds >= 0")
    dt = float(env.unwrapped.control_dt)
    sl = PolicyContext.from_env(env).slices()
    clf = InstabilityClassifier(ClassifierParams(), dt)
    obs, info = env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    rows = []
    n_warm = round(warmup / dt)
    try:
        for _ in range(n_warm):
            obs, _, terminated, _, info = env.step(zero)
            if terminated:
                raise ValueError(f"the robot fell during the {warmup} s warm-up")
        t0 = n_warm * dt
        for _ in range(round(duration / dt)):
            obs, _, terminated, _, info = env.step(zero)
            out = clf.from_observation(obs, sl)
            rows.append(
                [
                    info["time"] - t0,
                    float(obs[sl["roll"].start]),
                    float(obs[sl["pitch"].start]),
                    *clf.L,
                    *clf.neutral,
                    *clf.deviation,
                    float(out.unstable),
                    out.score,
                    info["true_roll"],
                    info["true_pitch"],
                ]
            )
            if terminated:
                break
    finally:
        env.close()
    a = np.array(rows)
    trace = {
        "t": a[:, 0],
        "att": a[:, 1:3],
        "L": a[:, 3:5],
        "N": a[:, 5:7],
        "D": a[:, 7:9],
        "alarm": a[:, 9] > 0.5,
        "score": a[:, 10],
        "truth": a[:, 11:13],
    }
    return trace, info
