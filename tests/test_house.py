"""The house: the frame's path in the folders, each stage importing only the stages below it.

Every import of a scanshade module counts, at module level or inside a
function (the lazy ones too); `from package import name` is an edge to
the submodule `package.name` where there is one, else to the package's
__init__. docs/architecture.md draws the same layers.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "scanshade"

# Lowest first. A module may import its own layer's modules (no circle) and any layer below.
LAYERS = (
    ("scanshade._numba_setup", "scanshade.compiletime", "scanshade.errors", "scanshade.kernelargs",
     "scanshade.kernelstart", "scanshade.lanes", "scanshade.version"),
    ("scanshade.scene",),
    ("scanshade.geometry",),
    ("scanshade.assets",),
    ("scanshade.raster",),
    ("scanshade.shading",),
    ("scanshade.frame",),
    ("scanshade.plain", "scanshade.effects", "scanshade.compileahead"),
    ("scanshade.pipeline",),
    ("scanshade.output", "scanshade.cliutil", "scanshade.bench", "scanshade.batch", "scanshade.direct"),
    ("scanshade.cli", "scanshade.__main__", "scanshade"),
)


def modules(root: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every .py under root (a package's name for its __init__)."""
    found = {}
    for path in root.rglob("*.py"):
        parts = (root.name,) + path.relative_to(root).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def _resolve(name: str, known) -> str | None:
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def _package(module: str, known) -> str:
    return module if known[module].name == "__init__.py" else module.rpartition(".")[0]


def _import_base(module: str, node: ast.ImportFrom, known) -> str:
    if not node.level:
        return node.module or ""
    parts = _package(module, known).split(".")
    parts = parts[:len(parts) - node.level + 1]
    return ".".join(parts + ([node.module] if node.module else []))


def import_graph(root: Path):
    """(edges: module -> set of modules it imports, private: 'a takes _x from b' for every crossing)."""
    known = modules(root)
    top = root.name
    edges, private = {}, []
    for module, path in known.items():
        out = edges.setdefault(module, set())
        aliases = {}   # local name -> scanshade module it is bound to
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    target = _resolve(alias.name, known)
                    if target and alias.name.split(".")[0] == top:
                        out.add(target)
                        aliases[alias.asname or alias.name] = target if alias.asname else top
            elif isinstance(node, ast.ImportFrom):
                base = _import_base(module, node, known)
                if base.split(".")[0] != top:
                    continue
                for alias in node.names:
                    target = _resolve(f"{base}.{alias.name}", known) or _resolve(base, known)
                    out.add(target)
                    if target == f"{base}.{alias.name}":
                        aliases[alias.asname or alias.name] = target
                    elif _is_private(alias.name) and _package(module, known) != _package(target, known):
                        private.append(f"{module} takes {alias.name} from {target}")
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and _is_private(node.attr)
                    and node.value.id in aliases):
                target = aliases[node.value.id]
                if _package(module, known) != _package(target, known):
                    private.append(f"{module} uses {node.value.id}.{node.attr} of {target}")
        out.discard(module)
    return edges, private


def _is_private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def circles(edges) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def layer_of(module: str) -> int:
    best, depth = None, -1
    for i, layer in enumerate(LAYERS):
        for prefix in layer:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > depth:
                best, depth = i, len(prefix)
    return best


def upward(edges) -> list[str]:
    return [f"{a} (layer {layer_of(a)}) imports {b} (layer {layer_of(b)})"
            for a, targets in sorted(edges.items()) for b in sorted(targets) if layer_of(b) > layer_of(a)]


def test_no_module_is_part_of_an_import_circle():
    edges, _ = import_graph(SRC)
    assert len(edges) > 50   # the whole package was read
    assert circles(edges) == []


def test_no_module_takes_a_private_name_from_another_package():
    _, private = import_graph(SRC)
    assert private == []


def test_every_module_has_a_layer_and_imports_only_its_own_or_lower_ones():
    edges, _ = import_graph(SRC)
    assert [m for m in edges if layer_of(m) is None] == []
    assert upward(edges) == []


def test_the_frame_path_reads_top_down():
    edges, _ = import_graph(SRC)
    assert "scanshade.effects.passes" in edges["scanshade.pipeline"]
    assert "scanshade.frame" in edges["scanshade.effects.passes"]
    assert "scanshade.assets" in edges["scanshade.shading.plan"]
    assert not any(m.startswith("scanshade.effects") for m in edges["scanshade.shading.plan"])


# --- the checks themselves, on a little package of known faults --------------------------------

@pytest.fixture
def faulty(tmp_path):
    root = tmp_path / "scanshade"
    files = {
        "__init__.py": "",
        "low/__init__.py": "",
        "low/a.py": "_SECRET = 1\ndef f():\n    from scanshade.high import b\n",
        "high/__init__.py": "",
        "high/b.py": "from scanshade.low.a import _SECRET\nfrom scanshade.low import a\nX = a._SECRET\n",
        "high/c.py": "from ..low import a as alias\nY = alias._SECRET\nfrom . import b\n",
    }
    for name, text in files.items():
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        (root / name).write_text(text)
    return root


def test_the_checks_find_a_lazy_circle_and_private_names_across_packages(faulty):
    edges, private = import_graph(faulty)
    assert edges["scanshade.high.c"] == {"scanshade.low.a", "scanshade.high.b"}
    assert circles(edges) == [["scanshade.high.b", "scanshade.low.a"]]
    assert sorted(private) == ["scanshade.high.b takes _SECRET from scanshade.low.a",
                               "scanshade.high.b uses a._SECRET of scanshade.low.a",
                               "scanshade.high.c uses alias._SECRET of scanshade.low.a"]
