"""The package's shape: no import circles, leaves that stay leaves (docs/architecture.md).

Imports are read from the source (``ast``), not executed. Module-level imports must form no
circle anywhere; the ``io`` readers and the leaves below must not reach back even through the
imports inside functions that break a circle at run time only.
"""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "photometria"


def _modules():
    out = {}
    for f in SRC.rglob("*.py"):
        rel = f.relative_to(SRC.parent).with_suffix("")
        name = ".".join(rel.parts)
        out[name[:-len(".__init__")] if name.endswith(".__init__") else name] = f
    return out


def _imports(mods, name, f, lazy: bool):
    tree = ast.parse(f.read_text(encoding="utf-8"))
    package = name if f.name == "__init__.py" else name.rsplit(".", 1)[0]
    nodes = ast.walk(tree) if lazy else (n for top in tree.body
                                          for n in ([top] if not isinstance(top, (ast.If, ast.Try)) else ast.walk(top)))
    deps = set()
    for n in nodes:
        if isinstance(n, ast.ImportFrom):
            base = package.split(".")
            target = ".".join(base[:len(base) - (n.level - 1)] + ([n.module] if n.module else [])) if n.level \
                else (n.module or "")
            for a in n.names:
                deps.add(f"{target}.{a.name}" if f"{target}.{a.name}" in mods else target)
        elif isinstance(n, ast.Import):
            deps |= {a.name for a in n.names}
    return {d for d in deps if d in mods and d != name}


def _cycles(graph):
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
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
                found.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_no_module_level_import_circle():
    mods = _modules()
    assert not _cycles({m: _imports(mods, m, f, lazy=False) for m, f in mods.items()})


def test_io_and_the_leaves_have_no_circle_even_through_lazy_imports():
    mods = _modules()
    keep = {m for m in mods if m.startswith(("photometria.io", "photometria.scene", "photometria.geometry"))
            or m in ("photometria.color", "photometria.errors", "photometria.aovs")}
    graph = {m: _imports(mods, m, mods[m], lazy=True) & keep for m in keep}
    assert not _cycles(graph)


def test_leaves_import_nothing_of_the_renderer():
    mods = _modules()
    for leaf in ("photometria.color", "photometria.errors", "photometria.aovs", "photometria.geometry.polygon",
                 "photometria.io.mesh_data"):
        deps = _imports(mods, leaf, mods[leaf], lazy=True)
        assert deps <= {"photometria.errors", "photometria.scene.material"}, (leaf, deps)


def test_no_circle_anywhere_even_through_lazy_imports():
    """A function-level import may defer a circle to run time; none is left to defer (the
    command and its subcommands share flags through ``flags``, sweeps and Dask share
    ``scene_source``, the figures' registry is a module of its own)."""
    mods = _modules()
    assert not _cycles({m: _imports(mods, m, f, lazy=True) for m, f in mods.items()})
