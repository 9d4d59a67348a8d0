"""A PPO step policy that starts at the reference's decision: the reference reflex cloned.

A raw step request (``ppo:PATH``, ``action_mode="step"``) trained from PPO's usual start
(mean action 0: a step requested half the time, to random places) learns first what the step
cost says at once, that unprovoked steps cost, and reaches "never step" before the rare,
delayed reward of a saved push can teach it when stepping pays: on the boundary pushes its
fixed evaluation fell from 0.55 to 0.30 survival in 100 k steps, where no reflex stands.
This module gives it the reference's decisions as its start instead (behaviour cloning, the
start of DAPG-style fine-tuning):

1. :func:`record_reference` runs the paper reflex (``paper-reflex``) in the training env,
   with the run's own ``env_wrapper`` list (``TrainingSeeds``, ``TrainingMix``), and records
   per control period the env observation, the reflex's step request as a raw action
   (trigger +1 when it requests a step, else -1; the capture-point step it proposes, over
   ``max_step_offset``, requested or not) and the reward.
2. :func:`clone_start` fits a fresh PPO policy of the run's ``policy_kwargs`` to those
   actions (the Gaussian's mean, by weighted least squares on the normalised observations)
   and its value head to the reference's discounted returns, with the observation and
   return statistics of a ``VecNormalize`` set from the same rollouts.
3. The result is written as rl-baselines3-zoo reads a trained agent (``-i START.zip``, its
   ``<env>/vecnormalize.pkl`` beside it), and PPO continues from it.

The policy sees only the env's observation, as any ``ppo:`` agent: it cannot hold the
reflex's adaptive neutral, so the clone is the nearest memoryless copy (its agreement with
the reference, per period and on the periods the reference steps, is reported).

In ``action_mode="joint_residual"`` (the joint residual agents) the reference is the same
reflex stepping through the joint offsets it writes itself
(:mod:`~pushbench.baselines.residual_lunge`): the clone is fitted to those 20 offsets, the
periods of a recovery step weighted as the step requests are, and its error is reported on
the held-out periods that step and on those that do not.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from pushbench.baselines.policy_api import PolicyContext

NO_STEP = -1.0  # the cloned trigger when the reference does not step (far from the 0 boundary)
SEED_STRIDE = 100_000  # seed s records episodes from s x this: seeds share no episode


@dataclass
class ReferenceRollouts:
    """What :func:`record_reference` recorded, one row per control period."""

    obs: np.ndarray  # (N, obs_dim), float32, the env's observation the action answered
    actions: np.ndarray  # step: (N, 3) trigger (+1 / -1), dx, dy / max_step_offset; joint: (N, J)
    rewards: np.ndarray  # (N,)
    episode_end: np.ndarray  # (N,) bool: the period ended its episode
    episodes: int
    survived: int
    action_mode: str = "step"

    @property
    def stepping(self) -> np.ndarray:
        """(N,) bool: the periods the reference steps (requests a step; joint mode: writes a
        non-zero offset, which it does only while a recovery step runs)."""
        if self.action_mode == "step":
            return self.actions[:, 0] > 0.0
        return np.abs(self.actions).max(axis=1) > 0.0


def make_training_env(env_id: str, hyper: Mapping[str, Any]) -> gym.Env:
    """The env a zoo run of ``hyper`` (one YAML entry) trains on, less the zoo's Monitor:
    ``gym.make(env_id, **env_kwargs)`` wrapped by its ``env_wrapper`` list (dotted class
    names, or ``{name: kwargs}``), innermost first, as rl-baselines3-zoo builds it. The zoo is
    not imported: its import patches gymnasium's TimeLimit for the whole process."""
    from pushbench.baselines.zoo_wrappers import apply_env_wrappers

    env = gym.make(env_id, **dict(hyper.get("env_kwargs") or {}))
    return apply_env_wrappers(env, hyper.get("env_wrapper"))


def _episode_reflex(env: gym.Env, reflex: Any | None) -> Any:
    """The reflex for the episode ``env`` was just reset to. In step mode the same one, reset
    (it reads the walking command from the observation). In joint mode a new one: its copies
    of the motion engine run the episode's command, which a training mix draws per episode
    (``TrainingMix``), and are built from the context."""
    from pushbench.baselines.policies import make_policy

    context = PolicyContext.from_env(env)
    if reflex is None or context.action_mode != "step":
        return make_policy("paper-reflex", context)
    reflex.reset()
    return reflex


def record_reference(env: gym.Env, periods: int, seed: int) -> ReferenceRollouts:
    """The paper reflex's raw step requests (joint mode: its joint offsets) over ``periods``
    control periods of ``env`` (episodes seeded ``seed``, ``seed + 1`` ...; an unfinished
    last episode is kept)."""
    from pushbench.baselines.policies import make_policy

    if periods < 1:
        raise ValueError(f"periods must be >= 1, got {periods}")
    context = PolicyContext.from_env(env)
    if context.action_mode not in ("step", "joint_residual"):
        raise ValueError(
            f"cloning needs action_mode 'step' or 'joint_residual', got {context.action_mode!r}"
        )
    # step mode: one reflex for the whole recording, reset per episode; joint mode: one per
    # episode (_episode_reflex)
    reflex = make_policy("paper-reflex", context) if context.action_mode == "step" else None
    m = context.max_step_offset
    obs_rows, act_rows, rewards, ends = [], [], [], []
    episodes = survived = 0
    obs, _ = env.reset(seed=seed)
    reflex = _episode_reflex(env, reflex)
    while len(obs_rows) < periods:
        action, _ = reflex.predict(obs)
        obs_rows.append(np.asarray(obs, dtype=np.float32))
        if context.action_mode == "step":
            dx, dy = reflex.proposed_step
            trigger = 1.0 if float(action[0]) > 0.0 else NO_STEP
            act_rows.append((trigger, float(np.clip(dx / m, -1, 1)), float(np.clip(dy / m, -1, 1))))
        else:
            # as the env reads it: offsets past residual_scale are clipped by its action space
            act_rows.append(np.clip(np.asarray(action, dtype=np.float32).reshape(-1), -1, 1))
        obs, reward, terminated, truncated, _ = env.step(action)
        rewards.append(float(reward))
        ends.append(bool(terminated or truncated))
        if terminated or truncated:
            episodes += 1
            survived += int(not terminated)
            obs, _ = env.reset(seed=seed + episodes)
            reflex = _episode_reflex(env, reflex)
    return ReferenceRollouts(
        np.stack(obs_rows),
        np.asarray(act_rows, dtype=np.float32),
        np.asarray(rewards),
        np.asarray(ends),
        episodes,
        survived,
        context.action_mode,
    )


def _normalize_kwargs(hyper: Mapping[str, Any]) -> dict[str, Any]:
    """``VecNormalize`` kwargs from the YAML's ``normalize`` (true, or a dict as a string)."""
    import ast

    value = hyper.get("normalize", False)
    if isinstance(value, str):
        value = ast.literal_eval(value)
    if value is True:
        return {}
    if isinstance(value, dict):
        return {k: v for k, v in value.items() if k != "norm_obs_keys"}
    raise ValueError(f"cloning needs a normalised run (normalize: true), got {value!r}")


def _policy_kwargs(hyper: Mapping[str, Any]) -> dict[str, Any]:
    """The YAML's ``policy_kwargs`` string, read as the zoo reads it (``nn`` is torch.nn)."""
    from torch import nn

    text = hyper.get("policy_kwargs", "dict()")
    return eval(text, {"nn": nn, "dict": dict}) if isinstance(text, str) else dict(text)


def discounted_returns(rewards: np.ndarray, episode_end: np.ndarray, gamma: float) -> np.ndarray:
    """Per period, the discounted sum of the rewards to its episode's end."""
    out = np.empty_like(rewards, dtype=np.float64)
    acc = 0.0
    for i in range(len(rewards) - 1, -1, -1):
        acc = rewards[i] + (0.0 if episode_end[i] else gamma * acc)
        out[i] = acc
    return out


def _running_returns(rewards: np.ndarray, episode_end: np.ndarray, gamma: float) -> np.ndarray:
    """VecNormalize's running discounted return (``ret = ret * gamma + r``, reset at ends)."""
    out = np.empty_like(rewards, dtype=np.float64)
    acc = 0.0
    for i, r in enumerate(rewards):
        acc = acc * gamma + r
        out[i] = acc
        if episode_end[i]:
            acc = 0.0
    return out


@dataclass(frozen=True)
class CloneSettings:
    """How the clone is fitted: ``epochs`` over the rollouts in batches of ``batch_size`` (Adam,
    ``learning_rate``), the periods the reference steps weighted ``step_weight`` in the
    trigger's loss (they are a few per cent of all), ``holdout`` of the periods kept out to
    report the agreement on."""

    epochs: int = 20
    batch_size: int = 512
    learning_rate: float = 1e-3
    step_weight: float = 5.0
    holdout: float = 0.1
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("epochs", "batch_size"):
            if not (isinstance(getattr(self, name), int) and getattr(self, name) >= 1):
                raise ValueError(f"CloneSettings.{name} must be an int >= 1, got "
                                 f"{getattr(self, name)!r}")  # fmt: skip
        for name, lo, hi in (("learning_rate", 0.0, 1.0), ("step_weight", 0.0, 1e6),
                             ("holdout", 0.0, 1.0)):  # fmt: skip
            v = getattr(self, name)
            if not (isinstance(v, int | float) and lo < v < hi):
                raise ValueError(f"CloneSettings.{name} must be in ({lo:g}, {hi:g}), got {v!r}")


def _rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2))) if len(a) else float("nan")


def _fit_figures(
    mode: str, mean: np.ndarray, target: np.ndarray, steps: np.ndarray
) -> dict[str, float]:
    """The clone against the reference on held-out periods: step mode, the trigger's
    agreement and the placement's error where the reference steps; joint mode, the offsets'
    error (in action units, x ``residual_scale`` rad) where it steps and where it does not."""
    if mode == "step":
        return {
            **{f"holdout_{k}": v for k, v in _agreement(mean[:, 0], target[:, 0]).items()},
            "holdout_placement_rmse": _rmse(mean[steps, 1:], target[steps, 1:]),
        }
    return {
        "holdout_stepping_rmse": _rmse(mean[steps], target[steps]),
        "holdout_quiet_rmse": _rmse(mean[~steps], target[~steps]),
    }


def _agreement(mean_trigger: np.ndarray, target: np.ndarray) -> dict[str, float]:
    steps = target > 0.0
    fired = mean_trigger > 0.0
    return {
        "agreement": float(np.mean(fired == steps)),
        "steps_kept": float(np.mean(fired[steps])) if steps.any() else float("nan"),
        "false_steps": float(np.mean(fired[~steps])) if (~steps).any() else float("nan"),
    }


def clone_start(
    rollouts: ReferenceRollouts,
    env: gym.Env,
    hyper: Mapping[str, Any],
    settings: CloneSettings = CloneSettings(),
) -> tuple[Any, Any, dict[str, Any]]:
    """A PPO model of ``hyper``'s policy fitted to ``rollouts`` (see the module docstring),
    its ``VecNormalize`` and the fit's figures (agreement on the held-out periods)."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    gamma = float(hyper.get("gamma", 0.99))
    venv = VecNormalize(DummyVecEnv([lambda: env]), gamma=gamma, **_normalize_kwargs(hyper))
    venv.obs_rms.mean = rollouts.obs.mean(axis=0).astype(np.float64)
    venv.obs_rms.var = rollouts.obs.var(axis=0).astype(np.float64)
    venv.obs_rms.count = float(len(rollouts.obs))
    running = _running_returns(rollouts.rewards, rollouts.episode_end, gamma)
    venv.ret_rms.var = np.array(np.var(running))
    venv.ret_rms.count = float(len(running))
    x = venv.normalize_obs(rollouts.obs).astype(np.float32)
    value_target = discounted_returns(
        venv.normalize_reward(rollouts.rewards), rollouts.episode_end, gamma
    ).astype(np.float32)
    model = PPO(
        "MlpPolicy", venv, policy_kwargs=_policy_kwargs(hyper), seed=settings.seed, device="cpu"
    )
    rng = np.random.default_rng(settings.seed)
    order = rng.permutation(len(x))
    n_hold = round(settings.holdout * len(x))
    hold, fit = order[:n_hold], order[n_hold:]
    weights = np.ones_like(rollouts.actions)
    if rollouts.action_mode == "step":
        weights[rollouts.stepping, 0] = settings.step_weight  # the trigger's loss
    else:
        weights[rollouts.stepping] = settings.step_weight  # every joint of a recovery step
    tensors = [torch.as_tensor(a) for a in (x, rollouts.actions, weights, value_target)]
    policy = model.policy
    optimizer = torch.optim.Adam(policy.parameters(), lr=settings.learning_rate)
    torch.manual_seed(settings.seed)
    for _ in range(settings.epochs):
        shuffled = rng.permutation(fit)
        for start in range(0, len(shuffled), settings.batch_size):
            idx = torch.as_tensor(shuffled[start : start + settings.batch_size])
            obs_b, act_b, w_b, v_b = (t[idx] for t in tensors)
            mean = policy.get_distribution(obs_b).distribution.mean
            loss = (w_b * (mean - act_b) ** 2).sum(dim=1).mean()
            loss = loss + ((policy.predict_values(obs_b).squeeze(-1) - v_b) ** 2).mean()
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
    with torch.no_grad():
        mean_hold = policy.get_distribution(tensors[0][hold]).distribution.mean.numpy()
        v_hold = policy.predict_values(tensors[0][hold]).squeeze(-1).numpy()
    target = rollouts.actions[hold]
    steps = rollouts.stepping[hold]
    figures = {
        "action_mode": rollouts.action_mode,
        "periods": len(x),
        "episodes": rollouts.episodes,
        "reference_survival": rollouts.survived / max(rollouts.episodes, 1),
        "reference_step_share": float(np.mean(rollouts.stepping)),
        **_fit_figures(rollouts.action_mode, mean_hold, target, steps),
        "holdout_value_r2": float(
            1.0 - np.var(v_hold - value_target[hold]) / max(np.var(value_target[hold]), 1e-12)
        ),
    }
    return model, venv, figures


def write_start(model: Any, venv: Any, env_id: str, out: Path) -> Path:
    """``out/start.zip`` and ``out/<env>/vecnormalize.pkl``, where ``-i out/start.zip`` finds
    them (rl-baselines3-zoo's trained-agent layout), and ``out/start_vecnormalize.pkl``, where
    ``ppo:out/start.zip`` finds them (a shipped checkpoint's layout); returns the ``.zip``."""
    out.mkdir(parents=True, exist_ok=True)
    stats = out / env_id.replace("/", "-")
    stats.mkdir(exist_ok=True)
    venv.save(str(stats / "vecnormalize.pkl"))
    venv.save(str(out / "start_vecnormalize.pkl"))
    model.save(str(out / "start.zip"))
    return out / "start.zip"


def clone_reference(
    env_id: str, conf: Path, seed: int, periods: int, epochs: int, out: Path
) -> dict[str, Any]:
    """Record, fit and write (the module docstring) for ``conf``'s entry of ``env_id``:
    ``out/start.zip`` and ``out/start.json``, whose record (timings and the fit's figures)
    is returned. Episodes are seeded ``seed`` x :data:`SEED_STRIDE` upwards."""
    import yaml

    hyper = yaml.safe_load(conf.read_text(encoding="utf-8")).get(env_id)
    if not isinstance(hyper, dict):
        raise ValueError(f"--conf-file {conf} has no entry for --env {env_id!r}")
    env = make_training_env(env_id, hyper)
    t0 = time.perf_counter()
    rollouts = record_reference(env, periods, seed * SEED_STRIDE)
    t1 = time.perf_counter()
    model, venv, figures = clone_start(rollouts, env, hyper, CloneSettings(epochs, seed=seed))
    t2 = time.perf_counter()
    write_start(model, venv, env_id, out)
    record = {
        "env": env_id,
        "conf_file": str(conf),
        "seed": seed,
        "record_s": round(t1 - t0, 1),
        "fit_s": round(t2 - t1, 1),
        "reference_survived": rollouts.survived,
        **figures,
    }
    (out / "start.json").write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    return record


def summary_line(record: dict[str, Any]) -> str:
    """One line on a :func:`clone_reference` record."""
    if record.get("action_mode", "step") != "step":
        return (
            f"the reference survived {record['reference_survived']} of {record['episodes']} "
            f"episodes ({record['periods']} periods, {100 * record['reference_step_share']:.1f}"
            f" % of them stepping; {record['record_s']} s); the clone's joint offsets are "
            f"off by {record['holdout_stepping_rmse']:.3f} (RMS, action units) on held-out "
            f"stepping periods and {record['holdout_quiet_rmse']:.3f} on the others (fit "
            f"{record['fit_s']} s)"
        )
    return (
        f"the reference survived {record['reference_survived']} of {record['episodes']} "
        f"episodes ({record['periods']} periods, {100 * record['reference_step_share']:.1f} % "
        f"of them stepping; {record['record_s']} s); the clone agrees on "
        f"{100 * record['holdout_agreement']:.1f} % of held-out periods, keeps "
        f"{100 * record['holdout_steps_kept']:.1f} % of the reference's steps, adds "
        f"{100 * record['holdout_false_steps']:.1f} % false ones (fit {record['fit_s']} s)"
    )


__all__ = [
    "SEED_STRIDE",
    "CloneSettings",
    "ReferenceRollouts",
    "clone_reference",
    "clone_start",
    "discounted_returns",
    "make_training_env",
    "record_reference",
    "summary_line",
    "write_start",
]
