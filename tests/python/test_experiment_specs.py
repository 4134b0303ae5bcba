"""Every spec in experiments/ is a spec the sweep accepts, and the wet ones
name the fluid form they are meant to run: the reruns on the default form
("-default-form") leave it to the scene, the studies of the central
coupling pin it, so that a change of the default changes neither."""
import json
from pathlib import Path

import pytest

from gouge.sweep.spec import load_spec

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
SPECS = sorted(EXPERIMENTS.glob("*.json"))
FORM_KEYS = ("coupling", "grid", "grain_drag")


def test_there_are_specs():
    assert len(SPECS) >= 10


@pytest.mark.parametrize("path", SPECS, ids=[p.stem for p in SPECS])
def test_the_sweep_accepts_it(path):
    load_spec(path)


def _fluid(path):
    scene = json.loads(path.read_text()).get("scene")
    return scene.get("fluid") if isinstance(scene, dict) else None


@pytest.mark.parametrize("path", [p for p in SPECS if p.stem.endswith("-default-form")],
                         ids=lambda p: p.stem)
def test_a_rerun_on_the_default_form_pins_no_form(path):
    fluid = _fluid(path) or {}
    assert not [k for k in FORM_KEYS if k in fluid], path.name


def test_the_central_studies_name_their_form():
    central = [p for p in SPECS if (_fluid(p) or {}).get("coupling") == "central"]
    for p in central:
        fluid = _fluid(p)
        assert fluid["grid"] == "wall_rows" and fluid["grain_drag"] is False, p.name
    # Each rerun has the central study it repeats.
    for p in SPECS:
        if p.stem.endswith("-default-form"):
            old = EXPERIMENTS / (p.stem[: -len("-default-form")] + ".json")
            assert old in central, old.name
