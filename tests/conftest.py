"""Shared test setup: headless rendering and deterministic property tests.

``MUJOCO_GL`` must be set before mujoco's GL bindings (and PyOpenGL) are first imported, so it is
set here, at collection time. EGL is the default headless backend; a machine without it can run
``MUJOCO_GL=osmesa pytest ...`` (``tests/test_env_render.py`` also falls back by itself).
"""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

os.environ.setdefault("MUJOCO_GL", "egl")

# Property tests draw the same examples on every run (CI must not pass or fail by chance);
# ``HYPOTHESIS_PROFILE=explore pytest`` draws fresh ones to hunt for new counterexamples.
settings.register_profile("ci", derandomize=True, print_blob=True)
settings.register_profile("explore", derandomize=False, max_examples=200)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """Say which GL backend the rendering tests used (set by test_env_render's fixture)."""
    backend = os.environ.get("PUSHBENCH_TEST_GL_BACKEND")
    if backend:
        terminalreporter.write_line(f"rendering tests used MUJOCO_GL={backend}")
