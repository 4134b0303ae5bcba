"""The Python package reads top-down, like the server: each layer imports only
from itself and the layers below it (docs/decisions.md, "The Python package
by purpose"), no module imports another's private names, the imports have no
cycle, and the client alone needs none of the optional dependencies."""
import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "client_py" / "gouge"

#: Bottom to top. A module belongs to the first layer one of whose prefixes
#: it has; the rest of the package root (client, server, types, ...) is the
#: client core, layer 0.
LAYERS = [("gouge.analysis",), ("gouge.protocols",), ("gouge.figures",), ("gouge.sweep",),
          ("gouge.studies",), ("gouge.dashboard",), ("gouge.cli", "gouge.__main__")]

#: What the extras bring (pyproject.toml), which the client must not need.
OPTIONAL = ("scipy", "matplotlib", "distributed", "dask", "aiohttp")


def _modules():
    """{dotted name: path} of every module of the package (not the generated bindings)."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        if "_proto" in parts:
            continue
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _imports(name, path):
    """(imported module, names taken from it, line) for every import of
    ``gouge`` in the module, at any depth (lazy imports in functions too)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(a.name, [], node.lineno) for a in node.names if a.name.split(".")[0] == "gouge"]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[:len(package.split(".")) - node.level + 1] + ([base] if base else []))
            if base.split(".")[0] != "gouge":
                continue
            for alias in node.names:
                # "from gouge.x import y" imports the module gouge.x.y when there is one.
                if f"{base}.{alias.name}" in MODULES:
                    found.append((f"{base}.{alias.name}", [], node.lineno))
                else:
                    found.append((base, [alias.name], node.lineno))
    return found


def _layer(module):
    for i, prefixes in enumerate(LAYERS, start=1):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return i
    return 0


def _graph():
    return {name: sorted({m for m, _, _ in _imports(name, path) if m != name}) for name, path in MODULES.items()}


def test_every_module_is_in_a_layer_and_the_core_is_the_package_root():
    core = sorted(m for m in MODULES if _layer(m) == 0)
    assert core == ["gouge", "gouge.client", "gouge.errors", "gouge.handshake", "gouge.keys", "gouge.quantities",
                    "gouge.records", "gouge.server", "gouge.types", "gouge.wire"]


def test_no_module_imports_from_a_layer_above_it():
    upward = [f"{name} (layer {_layer(name)}) imports {m} (layer {_layer(m)}) at line {line}"
              for name, path in MODULES.items() for m, _, line in _imports(name, path)
              if _layer(m) > _layer(name)]
    assert upward == []


def test_no_module_imports_another_modules_private_names():
    private = [f"{name}:{line} takes {', '.join(names)} from {m}"
               for name, path in MODULES.items() for m, names, line in _imports(name, path)
               if m != name and any(n.startswith("_") for n in names)]
    private += [f"{name}:{line} imports the private module {m}"
                for name, path in MODULES.items() for m, _, line in _imports(name, path)
                if any(part.startswith("_") and part not in ("__main__",) for part in m.split(".")[1:])
                and not m.startswith("gouge._proto")]
    assert private == []


def test_the_imports_have_no_cycle():
    graph, state, cycles = _graph(), {}, []

    def visit(node, trail):
        state[node] = "open"
        for nxt in graph.get(node, []):
            if state.get(nxt) == "open":
                cycles.append(trail[trail.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = "done"

    for name in graph:
        if name not in state:
            visit(name, [name])
    assert cycles == []


@pytest.mark.parametrize("module", ["gouge", "gouge.protocols", "gouge.sweep", "gouge.cli.main"])
def test_the_lower_layers_import_none_of_the_extras(module):
    # In a fresh interpreter: this one has imported them all for other tests.
    script = (f"import sys, json, {module}\n"
              f"print(json.dumps(sorted(m for m in {OPTIONAL!r} if m in sys.modules)))")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                         env={"PYTHONPATH": str(PACKAGE.parent), "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == []


def test_the_sweep_engine_reaches_the_protocols_through_the_registry_alone():
    reached = {m for name in MODULES if name.startswith("gouge.sweep") for m in _graph()[name]
               if m.startswith("gouge.protocols")}
    assert reached == {"gouge.protocols.registry"}


def test_the_readme_map_names_every_module_of_the_package():
    readme = (PACKAGE.parents[1] / "README.md").read_text()
    table = readme[readme.index("| layer | modules | what |"):].split("\n\n")[0].splitlines()[2:]
    mapped = set()
    for row in table:
        layer, modules = (cell.strip() for cell in row.strip("|").split("|")[:2])
        prefix = "gouge" if layer == "client" else "gouge." + layer.strip("`/")
        mapped |= {f"{prefix}.{m.strip('` ')}" for m in modules.split(",") if not m.strip("` ").endswith("/")}
    # The package roots and the entry point are not modules of their own to map.
    roots = {"gouge", "gouge.__main__"} | {p for p, *_ in LAYERS}
    assert mapped == set(MODULES) - roots


def test_only_the_figures_draw():
    drawing = sorted(name for name, path in MODULES.items()
                     for node in ast.walk(ast.parse(path.read_text()))
                     if (isinstance(node, ast.Import) and any(a.name.split(".")[0] == "matplotlib" for a in node.names))
                     or (isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "matplotlib"))
    assert drawing and all(name.startswith("gouge.figures.") for name in drawing), drawing
