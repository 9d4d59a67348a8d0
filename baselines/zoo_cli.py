"""``pushbench train``'s zoo command line: which VecEnv a config trains on and the argv it runs.

Above both :mod:`pushbench.baselines.zoo` and :mod:`pushbench.baselines.zoo_native` (which
imports the former), so that the choice of the native vector env needs no import cycle;
``pushbench train`` and ``pushbench bench-train`` build their zoo commands here.
"""

from __future__ import annotations

import argparse

from pushbench.baselines.zoo import VEC_ENVS, conf_file, env_kwargs_args, zoo_command
from pushbench.baselines.zoo_native import conf_native_refusal

__all__ = ["DEFAULT_VEC_ENV", "vec_env_choice", "zoo_argv"]


DEFAULT_VEC_ENV = "dummy"
"""``--vec-env`` when none is given (``native``: where the config allows it, else ``dummy``
with a note). ``pushbench bench-train`` measures what the native env costs or gains at the
file's ``n_envs``: at the packaged 2 it is slower, so the zoo's DummyVecEnv stays default."""


def vec_env_choice(args: argparse.Namespace, conf: str) -> tuple[str, str | None]:
    """(the VecEnv to train on, a note for stderr or None) for ``pushbench train``'s
    ``args.vec_env`` (None: :data:`DEFAULT_VEC_ENV`) and the config file ``conf``; ValueError
    when ``--vec-env native`` cannot run the config."""
    if args.vec_env is not None and args.vec_env not in VEC_ENVS:
        raise ValueError(f"--vec-env must be one of {VEC_ENVS}, got {args.vec_env!r}")
    wanted = args.vec_env or DEFAULT_VEC_ENV
    if wanted in ("dummy", "subproc"):
        return wanted, None
    reason = conf_native_refusal(conf, args.env)
    if reason is None:
        return "native", None
    if args.vec_env == "native":
        raise ValueError(f"--vec-env native: {reason}")
    return "dummy", f"training on the zoo's DummyVecEnv, not the native vector env: {reason}"


def zoo_argv(args: argparse.Namespace, extra: list[str]) -> list[str]:
    """The command ``pushbench train`` runs for its parsed ``args`` (``algo``, ``env``,
    ``seed``, ``log_dir``, ``timesteps``, ``conf_file``, ``vec_env``) and the zoo's own
    arguments ``extra`` (those after ``--``; a ``--vec-env`` among them decides the VecEnv)."""
    algo = "ppo" if args.algo in ("residual-reflex", "capture-step", "ppo-joint") else args.algo
    conf = args.conf_file or conf_file(args.algo)
    more = ["--num-threads", "1", "-f", args.log_dir]
    if "--env-kwargs" not in extra:  # the zoo's eval env needs them on the command line
        more += env_kwargs_args(conf, args.env)
    if args.timesteps is not None:
        more += ["-n", str(args.timesteps)]
    vec_env = _zoo_vec_env(extra)
    if vec_env is None:
        vec_env = vec_env_choice(args, str(conf))[0]
    else:  # the zoo's own --vec-env after "--" (as before): it decides
        i = extra.index("--vec-env")
        extra = extra[:i] + extra[i + 2 :]
    return zoo_command(algo, args.env, conf, args.seed, [*more, *extra], vec_env=vec_env)


def _zoo_vec_env(extra: list[str]) -> str | None:
    """The value of a ``--vec-env`` among the zoo's arguments, or None."""
    if "--vec-env" not in extra:
        return None
    i = extra.index("--vec-env")
    if i + 1 >= len(extra):
        raise ValueError("--vec-env after '--' needs a value")
    return extra[i + 1]
