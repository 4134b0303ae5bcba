"""The speed presets through the service: Info reports the time knobs in
force and the preset they are, never one that is not in force, and a preset
beside another time step is refused at start, naming the key."""
import json
import subprocess
from pathlib import Path

import pytest

from gouge import Server
from gouge.errors import ServerExited
from gouge.server import find_server_binary


def test_info_reports_the_knobs_in_force_and_their_preset(wet_scene_file, cache_dir):
    # The scene's own c_dt is fast's (0.2), so naming "fast" is no conflict;
    # n_f comes from the preset.
    # The presets' errors were measured on the central coupling: Info gives
    # them there, and on the default form (the compact coupling on cells
    # with the drag) says nothing it did not measure.
    base = json.loads(open(wet_scene_file).read())
    assert base["integration"]["c_dt"] == 0.2
    central = dict(base, accuracy="fast", fluid=dict(base.get("fluid", {}), coupling="central"))
    with Server(scene=central, cache=cache_dir) as s, s.client() as c:
        info = c.info()
    scene = json.loads(info.scene_json)
    assert info.accuracy_preset == "fast" and scene["accuracy"] == "fast"
    assert "mu_kinetic" in info.accuracy_measured and "wet loop" in info.accuracy_measured
    assert scene["fluid"]["n_f"] == 4 and info.n_f == 4
    assert info.c_dt == 0.2 and info.fluid_coupling == "central"
    with Server(scene=dict(base, accuracy="fast"), cache=cache_dir) as s, s.client() as c:
        on_cells = c.info()
    assert on_cells.accuracy_preset == "fast" and on_cells.fluid_coupling == "compact"
    assert on_cells.accuracy_measured == "" and "not with this form" in on_cells.time_knobs
    assert "n_f 4" in info.time_knobs and "the fast preset's (named by the scene)" in info.time_knobs
    # The same scene without the name: c_dt 0.2 with n_f 1 is no preset's,
    # and Info claims none.
    with Server(scene=base, cache=cache_dir) as s, s.client() as c:
        plain = c.info()
    assert plain.accuracy_preset == "" and plain.accuracy_measured == ""
    assert plain.c_dt == 0.2 and plain.n_f == 1 and "no preset's time knobs" in plain.time_knobs


def test_a_preset_beside_another_time_step_is_refused_by_key(cache_dir):
    # A built-in scene gives integration.dt: "fast" on it used to run at that
    # dt while Info said "fast". Now the server refuses to start, naming the
    # key, its value and the way out.
    tool = Path(find_server_binary()).with_name("gouge-scene")
    scene = json.loads(subprocess.run([str(tool), "--source", "wet-1k"], capture_output=True, text=True,
                                      check=True).stdout)
    scene["accuracy"] = "fast"
    with pytest.raises(ServerExited) as refused:
        Server(scene=scene, cache=cache_dir).start()
    assert "scene key 'integration.dt' = 0.04: given with \"accuracy\": \"fast\"" in str(refused.value)
    assert "remove integration.dt to run at the preset" in str(refused.value)
