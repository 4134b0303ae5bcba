"""The documentation lists what a person can set: every steady_shear setting
with its default in docs/sweeps.md, and every fluid model, coupling and grid
the server's scene reader takes in the README and docs/sweeps.md."""
import dataclasses
import re
from pathlib import Path

from gouge.protocols.steady_shear import SteadyShearSettings

ROOT = Path(__file__).resolve().parents[2]


def test_sweeps_doc_lists_each_steady_shear_setting_with_its_default():
    docs = (ROOT / "docs" / "sweeps.md").read_text()
    row = next(line for line in docs.splitlines() if line.startswith("| `steady_shear` |"))
    for f in dataclasses.fields(SteadyShearSettings):
        assert f"`{f.name}`" in row, f"docs/sweeps.md: steady_shear's {f.name} is not listed"
        if f.default is not dataclasses.MISSING:
            given = re.search(rf"`{f.name}`[^|,(]*\(([^):;]*)", row)
            assert given, f"docs/sweeps.md: steady_shear's {f.name} without its default"
            text = given.group(1).split()[0]
            assert (text == "none") if f.default is None else float(text) == f.default, \
                f"docs/sweeps.md: steady_shear's {f.name} default {text}, the code's {f.default}"


def test_every_fluid_form_the_reader_takes_is_documented():
    reader = (ROOT / "server" / "core" / "fluid" / "fluid_spec.cpp").read_text()
    readme, sweeps = (ROOT / "README.md").read_text(), (ROOT / "docs" / "sweeps.md").read_text()
    for key in ("model", "coupling", "grid", "grain_drag_law"):
        allowed = re.search(rf'reader\.text\("{key}", [^{{]*\{{([^}}]*)\}}', reader)
        assert allowed, f"fluid_spec.cpp no longer reads fluid.{key} as expected"
        for value in re.findall(r'"(\w+)"', allowed.group(1)):
            assert f"`{value}`" in readme, f"README: fluid.{key} {value!r} not described"
            assert f"`{value}`" in sweeps, f"docs/sweeps.md: fluid.{key} {value!r} not named"
