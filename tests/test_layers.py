"""The house rules of the layers (DESIGN.md "Layers", docs/DEVELOPING.md "Layers and imports").

``ops/`` is pure physics and imports no project layer above it (``pipeline``, ``products``);
``products/`` (writers/parsers/verifiers) never imports ``pipeline``; ``schemas/`` imports only
``schemas``; and no project modules import each other in a cycle. Every ``import`` statement counts,
including the ones inside functions (a deferred import hides a cycle from Python but not from the
design). The graph is read from the source with :mod:`ast`, so the test proves it for every module,
imported by a test or not.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("ops", "pipeline", "products", "schemas")
# layer -> the project layers it must never import
FORBIDDEN = {"ops": {"pipeline", "products"}, "products": {"pipeline"},
             "schemas": {"ops", "pipeline", "products"}}


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg in PACKAGES:
        for p in sorted((ROOT / pkg).rglob("*.py")):
            rel = p.relative_to(ROOT).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            mods[".".join(parts)] = p
    return mods


def _resolve(name: str, mods: dict) -> str | None:
    """The most specific project module ``name`` denotes (``pipeline.config.load_mission`` →
    ``pipeline.config``), or None for a module outside the project."""
    parts = name.split(".")
    while parts:
        cand = ".".join(parts)
        if cand in mods:
            return cand
        parts.pop()
    return None


def import_graph() -> dict[str, set[str]]:
    """{module: project modules it imports} over every import statement of its source."""
    mods = _modules()
    graph: dict[str, set[str]] = {}
    for mod, path in mods.items():
        is_pkg = path.name == "__init__.py"
        edges = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    pkg = mod.split(".") if is_pkg else mod.split(".")[:-1]
                    pkg = pkg[:len(pkg) - (node.level - 1)]
                    base = ".".join(pkg + ([base] if base else []))
                names = [f"{base}.{a.name}" for a in node.names] if base else []
                names.append(base)
            for n in names:
                target = _resolve(n, mods)
                if target and target != mod:
                    edges.add(target)
        graph[mod] = edges
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_graph_sees_the_project():
    """The checker itself: it finds the modules and the edges we know exist (else it proves nothing)."""
    g = import_graph()
    assert len(g) > 100
    assert "ops.timescales" in g["products.uplink.roll"]          # `from ops import timescales as ts`
    assert "pipeline.warehouse" in g["pipeline.sql"]               # `from pipeline.warehouse import ...`
    assert "ops.pointing" in g["ops.targets"]


def test_no_upward_import():
    bad = sorted(f"{m} imports {t}" for m, ts in import_graph().items() for t in ts
                 if t.split(".")[0] in FORBIDDEN.get(m.split(".")[0], set()))
    assert not bad, "upward imports (a lower layer reaching up):\n" + "\n".join(bad)


def test_no_import_cycle():
    cyc = _cycles(import_graph())
    assert not cyc, "import cycles among project modules:\n" + "\n".join(" <-> ".join(c) for c in cyc)


def test_cycle_detector_finds_a_cycle():
    """Tarjan on a graph with a known two-module cycle and a chain: it must report exactly the cycle."""
    assert _cycles({"a": {"b"}, "b": {"a", "c"}, "c": set()}) == [["a", "b"]]


@pytest.mark.parametrize("module,attr,section,key", [
    ("products.uplink.roll", "DEFAULT_TOLERANCE_ARCSEC", "pointing", "tolerance_arcsec"),
    ("products.uplink.quaternion", "DEFAULT_LOAD_TOLERANCE_ARCSEC", "attitude", "load_tolerance_arcsec"),
    ("products.ccsds.aem", "DEFAULT_TOLERANCE_ARCSEC", "attitude", "aem_tolerance_arcsec"),
])
def test_product_default_tolerances_are_the_mission_defaults(module, attr, section, key):
    """The verifiers' fallback tolerance (used without a mission config, since products/ cannot read
    one) is the default mission's value: the two cannot drift apart."""
    import importlib

    from pipeline.config import load_mission

    assert getattr(importlib.import_module(module), attr) == load_mission()[section][key]
