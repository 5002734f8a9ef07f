"""The package's structure: no import cycle (module-level or inside functions), modules of a
readable size, every subpackage installed, the paper wing imported by nothing below it."""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "hoctl"
MAX_LINES = 600


def _modules() -> dict[str, Path]:
    mods = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The hoctl module an imported name refers to (its longest known prefix)."""
    parts = name.split(".")
    for k in range(len(parts), 0, -1):
        candidate = ".".join(parts[:k])
        if candidate in MODULES:
            return candidate
    return None


def import_graph() -> dict[str, set[str]]:
    """Module -> the hoctl modules it imports anywhere in its body (functions included)."""
    graph: dict[str, set[str]] = {}
    for mod, path in MODULES.items():
        package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
        edges: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")
                    anchor = anchor[: len(anchor) - (node.level - 1)]
                    base = ".".join([*anchor, base] if base else anchor)
                names = [f"{base}.{a.name}" for a in node.names] or [base]
            for name in names:
                target = _resolve(name)
                if target is not None and target != mod:
                    edges.add(target)
        graph[mod] = edges
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = [0]
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _parent_edges_dropped(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """Drop the edges from a module to a package that contains it: a package's ``__init__``
    re-exporting its own modules is not a loop (Python runs the package first)."""
    return {
        mod: {t for t in targets if not mod.startswith(t + ".")} for mod, targets in graph.items()
    }


def test_the_graph_sees_imports_inside_functions():
    graph = import_graph()
    # tuned controllers read their file through the controllers' own params_file module
    assert "hoctl.controllers.params_file" in graph["hoctl.controllers.tuned"]
    # a lazy import inside a function counts: SimResult.plot imports the plots
    assert "hoctl.viz.plots" in graph["hoctl.sim.result"]


def test_no_import_cycle():
    cycles = _cycles(_parent_edges_dropped(import_graph()))
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_a_cycle_would_be_found():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]


def test_nothing_below_the_paper_wing_imports_it():
    graph = import_graph()
    above = ("hoctl.paper", "hoctl.cli", "hoctl")  # the wing itself, the CLI, the front door
    offenders = {
        mod: sorted(t for t in targets if t.startswith("hoctl.paper"))
        for mod, targets in graph.items()
        if not mod.startswith(above[:2]) and mod != above[2]
    }
    assert not {m: t for m, t in offenders.items() if t}, offenders


#: The layers of docs/architecture.md, bottom up: a module imports only from its own package or
#: from layers below (the packages side by side in one layer do not import one another).
LAYERS = (
    (
        "hoctl.errors",
        "hoctl.backends",
        "hoctl._io",
        "hoctl._signals",
        "hoctl._engine",
        "hoctl._jit",
        "hoctl._numpy_loops",
        "hoctl._markdown",
        "hoctl._lazy",
        "hoctl.data",
    ),
    ("hoctl.robot", "hoctl.trajectories", "hoctl.metrics", "hoctl.optim"),
    ("hoctl.controllers",),
    ("hoctl.sim",),
    ("hoctl.viz", "hoctl.scenario"),
    ("hoctl.tuning",),
    ("hoctl.compare", "hoctl.robustness", "hoctl.crosscheck"),
    ("hoctl.paper",),
    ("hoctl.cli",),
)
#: The one documented upward import: SimResult.plot() draws with viz/ (inside the method).
UPWARD_ALLOWED = {("hoctl.sim.result", "hoctl.viz.plots")}


def _layer(mod: str) -> tuple[int, str] | None:
    for k, packages in enumerate(LAYERS):
        for pkg in packages:
            if mod == pkg or mod.startswith(pkg + "."):
                return k, pkg
    return None


def test_layers_import_only_downwards():
    graph = import_graph()
    bad = []
    for mod, targets in sorted(graph.items()):
        here = _layer(mod)
        if here is None:
            continue
        for target in sorted(targets):
            there = _layer(target)
            if there is None or (mod, target) in UPWARD_ALLOWED:
                continue
            beside = there[0] == here[0] and there[1] != here[1] and here[0] > 0
            if there[0] > here[0] or beside:  # the foundations may use one another
                bad.append(f"{mod} -> {target}")
    assert not bad, "imports against the layers of docs/architecture.md: " + "; ".join(bad)


def test_every_module_has_a_layer():
    assert not [m for m in MODULES if m != "hoctl" and _layer(m) is None]


@pytest.mark.parametrize("mod", sorted(MODULES))
def test_module_size(mod):
    """No module over 600 lines unless its first line says why."""
    lines = MODULES[mod].read_text().splitlines()
    if len(lines) > MAX_LINES:
        assert lines and re.match(r"#\s*\S.*", lines[0]), (
            f"{mod} has {len(lines)} lines (> {MAX_LINES}) and no one-line reason at its top"
        )


def test_every_subpackage_is_installed():
    """pyproject.toml lists every package (a plain, non-editable install needs them all)."""
    text = (ROOT / "pyproject.toml").read_text()
    listed = set(
        re.search(r"^packages = \[(.*?)\]", text, re.M | re.S)
        .group(1)
        .replace('"', "")
        .replace(" ", "")
        .split(",")
    )
    packages = {m for m, p in MODULES.items() if p.name == "__init__.py"}
    assert packages <= listed, sorted(packages - listed)


def test_no_reference_to_documents_outside_the_repository():
    # built from pieces so that this file does not match its own search
    outside = ("spec" + " §", "spec" + "/algorithms", "algorithms" + r"\.md", r"\.\./" + "shared")
    pattern = re.compile("|".join(outside))
    offenders = []
    for folder in ("hoctl", "docs", "examples", "tests", "benchmarks", "scenarios"):
        for path in (ROOT / folder).rglob("*"):
            if path.suffix in (".py", ".md", ".toml", ".html", ".js") and path != Path(__file__):
                if pattern.search(path.read_text(errors="replace")):
                    offenders.append(str(path.relative_to(ROOT)))
    if pattern.search((ROOT / "README.md").read_text()):
        offenders.append("README.md")
    assert not offenders, offenders
