"""Run by test_install.py with the Python of a venv that gouge is installed
in: ``python undeclared_imports.py EXTRA MODULE...`` imports the modules and
prints, as JSON,

* ``undeclared``: third-party packages that gouge's code imports anywhere
  (lazy imports too) that no requirement of gouge provides, whatever the extra;
* ``outside_extra``: third-party packages among MODULES that neither the
  client's requirements nor EXTRA's provide.

Only direct requirements count: an extra must declare what its modules
import themselves, not rely on another package bringing it along."""
import ast
import importlib
import importlib.metadata as md
import json
import re
import sys
from pathlib import Path


def normalised(name):
    return re.sub(r"[-_.]+", "-", name).lower()


def requirements(extra=None):
    """The distributions gouge requires: with ``extra``, the client's and
    that extra's; with None, every extra's too."""
    out = set()
    for text in md.requires("gouge") or []:
        name, _, marker = text.partition(";")
        extras = re.findall(r"extra\s*==\s*['\"]([^'\"]+)['\"]", marker)
        if not extras or extra is None or extra in extras:
            out.add(normalised(re.split(r"[ (<>=!~\[]", name.strip())[0]))
    return out


def imported_by_gouge(package_dir):
    """Top-level names of the third-party packages gouge's modules import."""
    names = set()
    for path in package_dir.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                names.add(node.module.split(".")[0])
    return names - set(sys.stdlib_module_names) - {"gouge"}


def unprovided(packages, declared, providers):
    return sorted(p for p in packages if not {normalised(d) for d in providers.get(p, [])} & declared)


def main(extra, modules):
    for m in modules:
        importlib.import_module(m)
    import gouge

    providers = md.packages_distributions()
    third_party = {m.split(".")[0] for m in modules} - {"gouge"}
    print(json.dumps({"undeclared": unprovided(imported_by_gouge(Path(gouge.__file__).parent), requirements(),
                                               providers),
                      "outside_extra": unprovided(third_party, requirements(extra), providers)}))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
