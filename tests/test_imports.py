"""The import graph: ``import spacebot`` is light, the model layer comes before the simulation, and the
simulation never needs the URDF writers' libraries."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

import spacebot

HEAVY = ("meshcat", "dask", "distributed", "matplotlib", "pandas", "pyarrow")
"""The periphery's libraries: viewer, sweeps, plots and tables."""
WRITERS = ("yourdfpy", "lxml")
"""The URDF writers' libraries (generators, fits, the servicers' composition)."""


def _modules_after(statement: str) -> set[str]:
    """Every module in ``sys.modules`` after running ``statement`` in a fresh interpreter."""
    code = f"import sys, json\n{statement}\nprint(json.dumps(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    return set(json.loads(done.stdout.splitlines()[-1]))


def _loaded_after(statement: str) -> set[str]:
    """Top-level packages loaded by ``statement`` in a fresh interpreter."""
    return {name.split(".")[0] for name in _modules_after(statement)}


def test_import_spacebot_loads_no_periphery() -> None:
    loaded = _loaded_after("import spacebot")
    assert not loaded & set(HEAVY + WRITERS), sorted(loaded & set(HEAVY + WRITERS))


def test_running_a_trial_loads_no_periphery() -> None:
    """A whole (short) trial of an orbital servicer, the robot loaded from its committed description."""
    loaded = _loaded_after(
        "import spacebot\n"
        "from spacebot.sim.setup import default_config\n"
        "config = spacebot.with_overrides(default_config('orbit-panda'), {'duration_s': 0.01})\n"
        "spacebot.run_trial(config, engine='python')"
    )
    assert not loaded & set(HEAVY + WRITERS), sorted(loaded & set(HEAVY + WRITERS))


def _import_graph() -> dict[str, set[str]]:
    """spacebot's modules and the spacebot modules (and heavy libraries) each imports anywhere in its file.

    Imports inside functions and under ``if TYPE_CHECKING:`` count: they would hide a cycle or a layer
    imported out of order, not remove it.
    """
    package = Path(spacebot.__file__).parent
    names = {
        ".".join(path.relative_to(package.parent).with_suffix("").parts).removesuffix(".__init__"): path
        for path in package.rglob("*.py")
    }
    graph: dict[str, set[str]] = {}
    for name, path in names.items():
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                deps |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                deps.add(node.module)
                deps |= {f"{node.module}.{alias.name}" for alias in node.names}
        graph[name] = {d for d in deps if d in names or d.split(".")[0] in HEAVY + WRITERS}
    return graph


def _reach(graph: dict[str, set[str]], start: str, *, parents: bool = True) -> set[str]:
    """Every module ``start`` imports, directly or not; with ``parents``, each imported module's packages
    too (importing ``a.b`` runs ``a`` first; the top package ``spacebot`` left out)."""
    seen: set[str] = set()
    todo = [start]
    while todo:
        name = todo.pop()
        parts = name.split(".")
        for parent in (".".join(parts[:i]) for i in range(2, len(parts))) if parents else ():
            if parent in graph and parent not in seen:
                seen.add(parent)
                todo.append(parent)
        for dep in graph.get(name, ()):
            if dep not in seen:
                seen.add(dep)
                todo.append(dep)
    return seen


def test_the_model_layer_comes_before_the_simulation() -> None:
    """The registry, the robot and its panels import nothing of the simulation, nor the URDF writers' libraries."""
    graph = _import_graph()
    for module in ("spacebot.model.registry", "spacebot.model.panels", "spacebot.model.robot"):
        reached = _reach(graph, module)
        later = sorted(m for m in reached if m.startswith(("spacebot.sim", "spacebot.analysis", "spacebot.viz")))
        assert not later, f"{module} imports {later}"
        assert not {m.split(".")[0] for m in reached} & set(WRITERS), f"{module} imports a URDF writer's library"
    for module in ("spacebot.sim.setup", "spacebot.sim.log", "spacebot.analysis.panel_wrench"):
        assert not {m.split(".")[0] for m in _reach(graph, module)} & set(WRITERS + HEAVY), module


def test_no_import_cycles() -> None:
    graph = _import_graph()
    cycles = sorted(module for module in graph if module in _reach(graph, module, parents=False))
    assert not cycles, f"modules that import themselves through others: {cycles}"


def test_lazy_names_resolve_to_their_modules() -> None:
    import spacebot
    from spacebot.analysis import sweep
    from spacebot.model import multimode

    assert spacebot.run_sweep is sweep.run_sweep and spacebot.SweepSpec is sweep.SweepSpec
    assert spacebot.fit_chain is multimode.fit_chain
    assert set(spacebot.__all__) <= set(dir(spacebot))
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = spacebot.nope  # type: ignore[attr-defined]


CORE = (
    "spacebot.model",
    "spacebot.dynamics",
    "spacebot.control",
    "spacebot.estimator",
    "spacebot.observer",
    "spacebot.sim",
)
"""Robot model → dynamics → control and estimation → simulation."""
PERIPHERY = ("spacebot.analysis", "spacebot.viz", "spacebot.apps")
"""What reads trials and shows them, in that order: analysis, viewing, applications."""


def _within(module: str, stages: tuple[str, ...]) -> bool:
    return any(module == s or module.startswith(s + ".") for s in stages)


def test_the_core_never_imports_the_periphery() -> None:
    graph = _import_graph()
    bad = {m: sorted(d for d in deps if _within(d, PERIPHERY)) for m, deps in graph.items() if _within(m, CORE)}
    assert {m: d for m, d in bad.items() if d} == {}


@pytest.mark.parametrize(
    ("stage", "later"), [("spacebot.analysis", ("spacebot.viz", "spacebot.apps")), ("spacebot.viz", ("spacebot.apps",))]
)
def test_the_periphery_imports_in_order(stage: str, later: tuple[str, ...]) -> None:
    graph = _import_graph()
    bad = {m: sorted(d for d in deps if _within(d, later)) for m, deps in graph.items() if _within(m, (stage,))}
    assert {m: d for m, d in bad.items() if d} == {}


def test_no_type_checking_imports() -> None:
    """Type-only imports would hide a cycle from the interpreter: every import is a real one."""
    package = Path(spacebot.__file__).parent
    found = [
        str(path.relative_to(package.parent))
        for path in sorted(package.rglob("*.py"))
        for node in ast.walk(ast.parse(path.read_text()))
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
    ]
    assert found == []
