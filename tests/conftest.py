"""Shared test setup: headless rendering.

``MUJOCO_GL`` must be set before mujoco's GL bindings (and PyOpenGL) are first imported, so it is
set here, at collection time. EGL is the default headless backend; a machine without it can run
``MUJOCO_GL=osmesa pytest ...`` (``tests/test_env_render.py`` also falls back by itself).
"""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """Say which GL backend the rendering tests used (set by test_env_render's fixture)."""
    backend = os.environ.get("PUSHBENCH_TEST_GL_BACKEND")
    if backend:
        terminalreporter.write_line(f"rendering tests used MUJOCO_GL={backend}")
