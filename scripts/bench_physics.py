"""Benchmark: what the model's physics costs per control period, against alternatives.

Each variant changes one option of the env's compiled model (timestep, integrator, solver,
iterations, tolerance) and runs the undisturbed motions of ``bench-motion`` open loop (stand,
walk at 0.1 and 0.2 m/s, a left kick) for ``--seeds`` seeds of ``--duration`` s: falls, the
``mj_step`` time per 10 ms control period (the engine's time is not counted), the mean number
of contacts, and the ratio to the current model in the same run. It adopts nothing: a
variant is only a candidate if it keeps zero falls here, passes ``pushbench bench-motion`` and
the push-momentum tests (``tests/test_disturbances.py``), and a change would alter every
suite result (a new results version).

Contact pairs: the robot's geoms are contype 2 / conaffinity 1, so robot-robot pairs are
already excluded (2 & 1 = 0); only floor and ball contacts are ever computed.

    pushbench bench-physics --seeds 2 --duration 10
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from pushbench.envs.push_env import build_env_model
from pushbench.envs.robot.motion_config import CONTROL_DT
from pushbench.envs.robot.simulation import HumanoidSim
from pushbench.envs.robots.kidsize import ROBOT, SPEC
from pushbench.scripts.cli_support import ArgumentParser


@dataclass(frozen=True)
class Variant:
    name: str
    change: Callable[[mujoco.MjOption], None]


def _set(**fields: object) -> Callable[[mujoco.MjOption], None]:
    def change(opt: mujoco.MjOption) -> None:
        for k, v in fields.items():
            setattr(opt, k, v)

    return change


VARIANTS: tuple[Variant, ...] = (
    Variant("current model", _set()),
    Variant("timestep 2.5 ms (4 substeps)", _set(timestep=0.0025)),
    Variant("timestep 5 ms (2 substeps)", _set(timestep=0.005)),
    Variant("integrator Euler", _set(integrator=mujoco.mjtIntegrator.mjINT_EULER)),
    Variant("integrator implicit", _set(integrator=mujoco.mjtIntegrator.mjINT_IMPLICIT)),
    Variant("solver CG", _set(solver=mujoco.mjtSolver.mjSOL_CG)),
    Variant("solver PGS", _set(solver=mujoco.mjtSolver.mjSOL_PGS)),
    Variant("iterations 10", _set(iterations=10)),
    Variant("tolerance 1e-5", _set(tolerance=1e-5)),
    Variant("ls_iterations 5", _set(ls_iterations=5)),
)
SCENARIOS: tuple[tuple[str, str, tuple[float, float, float]], ...] = (
    ("stand", "stand", (0.0, 0.0, 0.0)),
    ("walk vx=0.1", "walk", (0.1, 0.0, 0.0)),
    ("walk vx=0.2", "walk", (0.2, 0.0, 0.0)),
    ("kick left", "kick", (0.0, 0.0, 0.0)),
)


class VariantRun:
    """One variant's simulator and its running totals."""

    def __init__(self, variant: Variant) -> None:
        model = build_env_model(SPEC)
        variant.change(model.opt)
        self.variant = variant
        self.sim = HumanoidSim(ROBOT, model=model)
        self.falls, self.physics_s, self.periods, self.contacts = 0, 0.0, 0, 0

    def episode(self, name: str, motion: str, command: tuple, seed: int, duration: float) -> None:
        sim = self.sim
        sim.reset(np.random.default_rng(seed), motion=motion, command=command)
        n_sub = sim.n_substeps
        for _ in range(round(duration / CONTROL_DT)):
            sim.data.ctrl[:] = sim.engine.step()
            t0 = time.perf_counter()
            mujoco.mj_step(sim.model, sim.data, nstep=n_sub)
            self.physics_s += time.perf_counter() - t0
            self.periods += 1
            self.contacts += sim.data.ncon
            if not np.isfinite(sim.data.qpos).all() or sim.fall_cause() is not None:
                self.falls += 1
                print(f"  {self.variant.name}: {name} seed {seed} fell at {sim.time:.2f} s")
                return


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(prog="pushbench bench-physics", description=__doc__)
    parser.add_argument("--seeds", type=int, default=2, help="seeds per motion")
    parser.add_argument("--duration", type=float, default=10.0, help="s per episode")
    args = parser.parse_args(argv)
    if args.seeds < 1 or not (math.isfinite(args.duration) and args.duration > 0):
        parser.error("--seeds must be >= 1 and --duration > 0")
    base = build_env_model(SPEC).opt
    print(
        f"current model: timestep {base.timestep * 1e3:g} ms, "
        f"{mujoco.mjtIntegrator(base.integrator).name}, {mujoco.mjtSolver(base.solver).name}, "
        f"iterations {base.iterations}, tolerance {base.tolerance:g}, "
        f"ls_iterations {base.ls_iterations}"
    )
    print(
        "timestep 4 ms: not a divisor of the 10 ms control period (the paper's delta t), "
        "so not a candidate; 2.5 and 5 ms are.\n"
    )
    runs = [VariantRun(v) for v in VARIANTS]
    # Interleaved: every episode runs under every variant before the next, so machine noise
    # spreads over all variants alike.
    for name, motion, command in SCENARIOS:
        for seed in range(args.seeds):
            for run in runs:
                run.episode(name, motion, command, seed, args.duration)
    ref = runs[0].physics_s / runs[0].periods
    print("\n| variant | falls | mj_step us / control period | vs current | contacts |")
    print("|---|---|---|---|---|")
    for run in runs:
        us = run.physics_s / run.periods
        print(
            f"| {run.variant.name} | {run.falls} / {len(SCENARIOS) * args.seeds} | "
            f"{us * 1e6:.0f} | {us / ref:.2f} | {run.contacts / run.periods:.1f} |"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
