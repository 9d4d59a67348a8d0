"""The project builds into a wheel that carries the robot's assets and only the package.

The project requires both an editable install and a wheel install to work with the MJCF
inside the package. The explicit ``packages`` list and ``package-dir = {"pushbench" = "."}``
in pyproject.toml make that easy to break (a new subpackage left off the list, the assets'
package data pattern not matching), so the wheel is built and inspected here.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import zipfile
from importlib import metadata
from pathlib import Path

import pytest
from packaging.version import Version

REPO = Path(__file__).resolve().parents[1]
# What a checkout holds but the wheel must not: mirrors .gitignore, plus the VCS folder.
NOT_SOURCE = (
    ".git",
    ".venv",
    "build",
    "dist",
    "*.egg-info",
    "__pycache__",
    ".pytest_cache",
    ".ruff_cache",
    ".hypothesis",
    "runs",
    "logs",
    "*.mp4",
)
# Folders of the source tree that are subpackages of ``pushbench`` (the project layout).
SUBPACKAGES = ("envs", "baselines", "assets", "scripts", "tests")
REQUIRED = (
    "pushbench/__init__.py",
    "pushbench/assets/kidsize/robot.xml",
    "pushbench/assets/kidsize/scene.xml",
    "pushbench/envs/robot/leg_ik.py",
    "pushbench/envs/robot/spec.py",
    "pushbench/envs/robots/kidsize.py",
    "pushbench/envs/suite_data/walk-push-v0.json",
    "pushbench/baselines/hyperparams/ppo.yml",
    "pushbench/baselines/checkpoints/learned_detector_v0.npz",
    "pushbench/baselines/sample_logs/walk-push-v0_0014.csv",
)
BUILD_TIMEOUT = 300  # s


@pytest.fixture(scope="module")
def source_copy(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the source tree with junk planted where a working checkout has it.

    Building from a copy keeps setuptools' ``build/`` and ``*.egg-info`` out of the working
    tree that other processes are using; the planted ``.venv`` and ``runs`` files prove that
    the package configuration, not the copy, keeps them out of the wheel.
    """
    dst = tmp_path_factory.mktemp("src") / "pushbench"
    shutil.copytree(REPO, dst, ignore=shutil.ignore_patterns(*NOT_SOURCE))
    for junk in (".venv/lib/site-packages/junk/__init__.py", "runs/junk.xml", "logs/junk.py"):
        (dst / junk).parent.mkdir(parents=True, exist_ok=True)
        (dst / junk).write_text("# junk\n")
    return dst


def _build_requirements_met() -> bool:
    """Whether this interpreter has pyproject's [build-system] requirements itself."""
    try:
        setuptools_version = metadata.version("setuptools")
        metadata.version("wheel")
    except metadata.PackageNotFoundError:
        return False
    return Version(setuptools_version) >= Version("68")


@pytest.fixture(scope="module")
def wheel(source_copy: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Build the wheel once for this module.

    Without build isolation (offline, about a second) when this environment has the
    [build-system] requirements; otherwise, as a plain ``pip install`` would, in an isolated
    environment that ``build`` fills from the package index (a venv made by Python 3.11's
    ``venv`` has setuptools 65 and no ``wheel``).
    """
    out = tmp_path_factory.mktemp("wheel")
    cmd = [sys.executable, "-m", "build", "--wheel", "--outdir", str(out)]
    if _build_requirements_met():
        cmd.append("--no-isolation")
    proc = subprocess.run(
        [*cmd, str(source_copy)],
        capture_output=True,
        text=True,
        timeout=BUILD_TIMEOUT,
        cwd=source_copy,
    )
    assert proc.returncode == 0, (
        f"wheel build failed ({' '.join(cmd[2:])}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    )
    wheels = list(out.glob("pushbench-*.whl"))
    assert len(wheels) == 1, wheels
    return wheels[0]


def _names(wheel: Path) -> list[str]:
    with zipfile.ZipFile(wheel) as zf:
        return zf.namelist()


def test_wheel_contains_package_and_assets(wheel: Path) -> None:
    """The wheel has the package's root module, the IK and both MJCF files under
    ``pushbench/``: without the assets a wheel install cannot load the robot at all."""
    names = set(_names(wheel))
    missing = [n for n in REQUIRED if n not in names]
    assert not missing, f"wheel lacks {missing}"


def test_wheel_has_no_junk(wheel: Path) -> None:
    """Everything in the wheel is under ``pushbench/`` or its dist-info, with no virtualenv,
    run output, bytecode or build folders: ``package-dir = "."`` maps the whole checkout
    root, so a loose pattern would ship the developer's environment."""
    bad = []
    for name in _names(wheel):
        top = name.split("/", 1)[0]
        parts = set(name.split("/"))
        if top != "pushbench" and not (top.startswith("pushbench-") and top.endswith(".dist-info")):
            bad.append(name)
        elif parts & {".venv", "runs", "logs", "build", "dist", "__pycache__", ".git"}:
            bad.append(name)
        elif name.endswith((".pyc", ".egg-info")):
            bad.append(name)
    assert not bad, f"wheel holds files outside the package: {bad}"


def test_wheel_holds_every_source_module(wheel: Path, source_copy: Path) -> None:
    """Every ``.py`` file of the subpackages and every asset file in the source tree is in
    the wheel. pyproject lists packages by hand, so a new subpackage (``envs/foo/``) that is
    not added there is silently missing from a wheel install; this catches it."""
    names = set(_names(wheel))
    expected = ["pushbench/__init__.py"]
    for sub in SUBPACKAGES:
        for path in sorted((source_copy / sub).rglob("*.py")):
            expected.append(f"pushbench/{path.relative_to(source_copy).as_posix()}")
    for path in sorted((source_copy / "assets").rglob("*.xml")):
        expected.append(f"pushbench/{path.relative_to(source_copy).as_posix()}")
    missing = [n for n in expected if n not in names]
    assert not missing, f"source files missing from the wheel (add their packages): {missing}"


def _run_python(code: str, cwd: Path, env_path: str | None = None) -> str:
    env = None
    if env_path is not None:
        env = {**os.environ, "PYTHONPATH": env_path}
    proc = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
        env=env,
    )
    assert proc.returncode == 0, f"{proc.stdout}\n{proc.stderr}"
    return proc.stdout


_ASSET_CHECK = """
    import importlib.resources as resources
    from pathlib import Path

    import mujoco
    import pushbench

    root = resources.files("pushbench.assets")
    assert root.is_dir(), root
    scene = root.joinpath("kidsize", "scene.xml")
    assert scene.is_file(), scene
    model = mujoco.MjModel.from_xml_path(str(scene))
    assert model.nu == 20, model.nu
    from pushbench.envs.robots.kidsize import SPEC

    SPEC.load_model()
    print(Path(pushbench.__file__).resolve().parent)
"""


def test_installed_assets_resolve_and_compile(tmp_path: Path) -> None:
    """In the current (editable) install, ``importlib.resources`` finds
    ``pushbench.assets/kidsize/scene.xml`` from outside the checkout and MuJoCo compiles
    it: that is how every env locates the robot, so a broken mapping breaks them all."""
    out = _run_python(_ASSET_CHECK, cwd=tmp_path)
    assert out.strip(), "subprocess printed no package location"


def test_unpacked_wheel_is_self_contained(wheel: Path, tmp_path: Path) -> None:
    """The wheel's contents alone (unpacked, first on the path, nothing installed) import,
    find the assets and compile the scene: the wheel install works without the checkout."""
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as zf:
        zf.extractall(site)
    out = _run_python(_ASSET_CHECK, cwd=tmp_path, env_path=str(site))
    assert Path(out.strip()) == (site / "pushbench").resolve(), f"imported from {out.strip()}"
