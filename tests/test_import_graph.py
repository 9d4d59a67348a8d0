"""The package's module import graph: no cycles, no arrow pointing up a layer.

The layers, bottom to top: ``envs/robot/`` (the motion engine, the low level) is below
``envs/robots/`` (the robot entries and plugins) and the top-level env modules
``envs/*.py``; ``envs/`` is below ``baselines/`` (policies, evaluation, training), which is
below ``scripts/`` (the commands). An import may point down or sideways, never up.

The graph is built statically: :mod:`ast` over every ``.py`` file of the package except
``tests/`` (and ``examples/``, which is not part of the package), resolving relative imports
and absolute ``pushbench.`` imports, including the ones inside functions and under
``TYPE_CHECKING``: each is counted, a deferred import is still a dependency. ``from a import
b`` is an edge to ``a.b`` when that is a module and to ``a`` otherwise; the implicit import of
a module's parent packages is not an edge (every module would then depend on
``pushbench/__init__``). Imports by name through :func:`importlib.import_module` (the robot
registry, the command dispatcher, user policies) are not seen; they are the extension points.

Run as a script to print the cycles, the upward arrows and the size report of any checkout
(``python tests/test_import_graph.py [ROOT]``; ``docs/architecture.md`` has the numbers).
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

ROOT = Path(__file__).resolve().parents[1]  # the repository root is the package
PACKAGE = "pushbench"
EXCLUDED_DIRS = ("tests", "examples", "build", ".venv")

# Shared leaves: modules that import nothing of the package (a test checks it), so any layer
# may use them without an arrow up or a cycle. The argument checks sit beside the env they
# were written for but are used by every layer of envs/ (the engine's configs too).
SHARED_LEAVES = frozenset({"pushbench.envs.validation"})

# Known exceptions, each an edge (importer, imported), commented with its fix. Only these: a
# new upward arrow or a new cycle fails the tests.
ALLOWED_UPWARD: frozenset[tuple[str, str]] = frozenset()
ALLOWED_CYCLE_EDGES: frozenset[tuple[str, str]] = frozenset(
    {
        # policies (loading a checkpoint) reads the training run's files through the training
        # module zoo.py (run_record, params_dir, wrapper_kwargs, find_vecnormalize,
        # load_obs_normalizer), and zoo -> zoo_runs -> evaluation.protocol -> policies closes
        # the loop. Fix: move those run-folder readers out of zoo.py into a module of their
        # own (zoo.py re-exporting them), imported by policies.
        ("pushbench.baselines.policies", "pushbench.baselines.zoo"),
    }
)


# --- the graph --------------------------------------------------------------------------------


def module_files(root: Path = ROOT) -> dict[str, Path]:
    """Every module of the package under ``root``, by dotted name (``__init__`` as the package)."""
    modules = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts[0] in EXCLUDED_DIRS or any(p.startswith(".") for p in rel.parts):
            continue
        parts = [PACKAGE, *rel.with_suffix("").parts]
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


def _resolve(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    """The absolute name of the module a ``from ... import`` statement imports from."""
    if not node.level:
        return node.module or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]  # a module's package
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _longest_module(name: str, files: dict[str, Path]) -> str | None:
    """``name`` or its longest prefix that is a module of the package (None: not ours)."""
    while name and name not in files:
        name = name.rpartition(".")[0]
    return name or None


def imports_of(module: str, path: Path, files: dict[str, Path]) -> set[str]:
    """The package modules ``module`` imports, anywhere in the file.

    ``import a.b`` is an edge to ``a.b``; ``from a import b`` to ``a.b`` when that is a module
    and to ``a`` when ``b`` is one of a's attributes.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    is_package = path.name == "__init__.py"
    targets: set[str | None] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets.update(_longest_module(a.name, files) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            prefix = _resolve(module, is_package, node)
            for alias in node.names:
                full = f"{prefix}.{alias.name}"
                targets.add(full if full in files else _longest_module(prefix, files))
    targets.discard(None)
    targets.discard(module)
    return targets  # type: ignore[return-value]


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """Each module of the package and the package modules it imports."""
    files = module_files(root)
    return {module: imports_of(module, path, files) for module, path in files.items()}


def cycles(
    graph: dict[str, set[str]], without: frozenset[tuple[str, str]] = frozenset()
) -> list[list[str]]:
    """The strongly connected components of more than one module, each sorted (``without``:
    edges to leave out first)."""
    names = sorted(graph)
    index = {n: i for i, n in enumerate(names)}
    rows, cols = [], []
    for src, targets in graph.items():
        for dst in targets - {d for s, d in without if s == src}:
            rows.append(index[src])
            cols.append(index[dst])
    adjacency = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(names), len(names)))
    _, labels = connected_components(adjacency, directed=True, connection="strong")
    components: dict[int, list[str]] = {}
    for name, label in zip(names, labels, strict=True):
        components.setdefault(int(label), []).append(name)
    return sorted(c for c in components.values() if len(c) > 1)


def edges(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    return sorted((src, dst) for src, targets in graph.items() for dst in targets)


# --- the layer rules ----------------------------------------------------------------------------


def _under(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def _envs_top_level(module: str) -> bool:
    """``envs/__init__.py`` and the ``envs/*.py`` env modules (not the subpackages)."""
    return module == "pushbench.envs" or (
        module.startswith("pushbench.envs.") and module.count(".") == 2
    )


_SCRIPTS_SHARED = ("pushbench.scripts.cli_support", "pushbench.scripts")


def rule_violations(src: str, dst: str) -> list[str]:
    """The layer rules the edge ``src -> dst`` breaks (an empty list: none)."""
    broken = []
    if _under(src, "pushbench.envs") and (
        _under(dst, "pushbench.baselines") or _under(dst, "pushbench.scripts")
    ):
        broken.append("envs imports baselines/scripts")
    if _under(src, "pushbench.baselines") and _under(dst, "pushbench.scripts"):
        broken.append("baselines imports scripts")
    if _under(src, "pushbench.envs.robot") and (
        _under(dst, "pushbench.envs.robots") or (_envs_top_level(dst) and dst not in SHARED_LEAVES)
    ):
        broken.append("envs/robot imports envs/robots or an envs/*.py env module")
    if src == "pushbench.baselines.learned_detector" and _under(
        dst, "pushbench.baselines.evaluation"
    ):
        broken.append("learned_detector imports baselines/evaluation")
    if (
        _under(src, "pushbench.scripts")
        and src != "pushbench.scripts.cli"
        and _under(dst, "pushbench.scripts")
        and dst not in _SCRIPTS_SHARED
    ):
        broken.append("a script imports another script's module")
    return broken


def upward_arrows(graph: dict[str, set[str]]) -> list[tuple[str, str, str]]:
    """Each edge that breaks a layer rule, with the rule."""
    return [(s, d, rule) for s, d in edges(graph) for rule in rule_violations(s, d)]


# --- the sizes ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Sized:
    name: str
    lines: int


def _definitions(tree: ast.Module) -> Iterable[tuple[str, ast.AST]]:
    """Every class and function of a module with its qualified name (``Class.method``)."""
    stack: list[tuple[str, ast.AST]] = [("", tree)]
    while stack:
        prefix, node = stack.pop()
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                name = f"{prefix}{child.name}"
                yield name, child
                stack.append((f"{name}.", child))
            else:
                stack.append((prefix, child))


def sizes(root: Path = ROOT) -> tuple[list[Sized], list[Sized], list[Sized]]:
    """Modules, classes and functions (methods and nested ones too), largest first."""
    modules, classes, functions = [], [], []
    for path in module_files(root).values():
        text = path.read_text(encoding="utf-8")
        rel = path.relative_to(root).as_posix()
        modules.append(Sized(rel, len(text.splitlines())))
        for name, node in _definitions(ast.parse(text)):
            size = Sized(f"{rel}:{name}", node.end_lineno - node.lineno + 1)
            (classes if isinstance(node, ast.ClassDef) else functions).append(size)
    key = lambda s: (-s.lines, s.name)  # noqa: E731
    return sorted(modules, key=key), sorted(classes, key=key), sorted(functions, key=key)


def report(root: Path = ROOT) -> str:
    graph = import_graph(root)
    found_cycles = cycles(graph)
    arrows = upward_arrows(graph)
    leaf_edges = [
        (s, d) for s, d in edges(graph) if d in SHARED_LEAVES and _under(s, "pushbench.envs.robot")
    ]
    modules, classes, functions = sizes(root)
    big_modules = [m for m in modules if m.lines > 600]
    long_functions = [f for f in functions if f.lines > 100]
    out = [
        f"modules: {len(graph)}, import edges: {len(edges(graph))}",
        f"cycles (SCCs of more than one module): {len(found_cycles)}",
        *(f"  {' <-> '.join(c)}" for c in found_cycles),
        f"upward arrows: {len(arrows)}",
        *(f"  {s} -> {d}  ({rule})" for s, d, rule in arrows),
        f"edges into the shared leaves (exempt): {len(leaf_edges)}",
        *(f"  {s} -> {d}" for s, d in leaf_edges),
        f"largest module: {modules[0].name} ({modules[0].lines} lines)",
        f"largest class: {classes[0].name} ({classes[0].lines} lines)",
        f"longest function: {functions[0].name} ({functions[0].lines} lines)",
        f"modules over 600 lines: {len(big_modules)}",
        *(f"  {m.name} ({m.lines})" for m in big_modules),
        f"functions over 100 lines: {len(long_functions)}",
        *(f"  {f.name} ({f.lines})" for f in long_functions),
    ]
    return "\n".join(out)


# --- the tests ----------------------------------------------------------------------------------


def test_graph_sees_every_kind_of_import(tmp_path: Path):
    """The builder resolves each form of import; were it blind to one, the tests below would
    pass over the arrows of that form. A tiny package: ``q/a.py`` imports ``b`` relatively,
    ``c.d`` two levels up, an attribute of ``b``, one module inside a function and one under
    ``TYPE_CHECKING``; ``e`` and ``d`` import each other (a cycle)."""
    files = {
        "__init__.py": "",
        "q/__init__.py": "",
        "q/a.py": (
            "from typing import TYPE_CHECKING\n"
            "from . import b\n"
            "from ..c import d\n"
            "from .b import NAME\n"
            "if TYPE_CHECKING:\n"
            "    import pushbench.c\n"
            "def f():\n"
            "    from pushbench.e import g\n"
        ),
        "q/b.py": "NAME = 1\n",
        "c/__init__.py": "",
        "c/d.py": "import pushbench.e\n",
        "e.py": "from pushbench.c import d\ng = 1\n",
    }
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    graph = import_graph(tmp_path)
    assert graph["pushbench.q.a"] == {
        "pushbench.q.b",
        "pushbench.c.d",
        "pushbench.c",
        "pushbench.e",
    }
    assert cycles(graph) == [["pushbench.c.d", "pushbench.e"]]
    assert cycles(graph, without=frozenset({("pushbench.e", "pushbench.c.d")})) == []
    real = import_graph()
    assert "pushbench.envs.registration" in real["pushbench"]
    assert "pushbench.envs.push_env" in real["pushbench.envs.registration"]  # in a function


def test_no_import_cycles():
    """No two modules import each other, directly or around a loop.

    A cycle means neither module can be understood, tested or moved without the other, and
    that what runs first depends on which one is imported first: a partly initialised module,
    an ``ImportError`` or ``AttributeError`` that shows only for some entry point.
    """
    found = cycles(import_graph(), without=ALLOWED_CYCLE_EDGES)
    assert not found, "import cycles (each a strongly connected component):\n" + "\n".join(
        "  " + " <-> ".join(c) for c in found
    )


def test_no_upward_arrows():
    """Every import points down a layer or sideways, never up.

    An upward arrow means a lower layer depends on what is built on it: the env would need
    the policies or the commands to load (and could not be used, tested or shipped without
    them), the motion engine would know the robots it drives, the learned detector would
    load the whole evaluation runner, or a command would reach into another command's
    module instead of the library code they share.
    """
    arrows = [
        (s, d, r) for s, d, r in upward_arrows(import_graph()) if (s, d) not in ALLOWED_UPWARD
    ]
    assert not arrows, "upward imports (importer -> imported: rule):\n" + "\n".join(
        f"  {s} -> {d}: {r}" for s, d, r in arrows
    )


def test_shared_leaves_import_nothing_of_the_package():
    """A shared leaf may be imported from any layer only while it imports nothing of ours;
    if this failed, a leaf would carry an upward arrow (or a cycle) to every layer using it."""
    graph = import_graph()
    assert {leaf: sorted(graph[leaf]) for leaf in SHARED_LEAVES if graph[leaf]} == {}


def test_allow_lists_are_current():
    """Each known exception still exists; once fixed it must leave its list, or it could come
    back unnoticed. A cycle edge is current while both ends are in one cycle."""
    graph = import_graph()
    arrows = {(s, d) for s, d, _ in upward_arrows(graph)}
    components = cycles(graph)
    in_a_cycle = {
        (s, d) for s, d in ALLOWED_CYCLE_EDGES if any(s in c and d in c for c in components)
    }
    stale = (ALLOWED_UPWARD - arrows) | (ALLOWED_CYCLE_EDGES - in_a_cycle)
    assert not stale, f"fixed exceptions still allow-listed: {sorted(stale)}"
    assert all(d in graph.get(s, ()) for s, d in ALLOWED_CYCLE_EDGES)


if __name__ == "__main__":
    print(report(Path(sys.argv[1]).resolve() if len(sys.argv) > 1 else ROOT))
