"""`python -m gouge shut-in` speaks SI like set-load, sets tau when asked
(and nothing else), reports times since the injection started and writes
--out with the unit of every value."""
import json

import pytest

from gouge import Server
from test_cli_mistakes import gouge_cli

E_PA = 1e10  # the test scenes' E


def test_shut_in_in_si_with_tau_and_units_in_its_out_file(wet_scene_file, cache_dir, tmp_path):
    with Server(scene=wet_scene_file, cache=cache_dir) as s:
        with s.client() as c:
            c.run(duration=300.0)  # let the freshly loaded layer settle; the clock is now ~300 t0
            units = c.info().units
            sigma_n = c.query().sigma_n
        velocity = 1e-3 * units.velocity_m_s  # the trigger in m/s
        every = 10 * units.time_s  # the sampling interval in s
        out = gouge_cli("shut-in", "--background", "2MPa", "--step", "1MPa", "--tau", "2.5MPa",
                        "--trigger", f"velocity_above:{velocity:.9g}m/s", "--hold", "150",
                        "--sample-every", f"{every:.9g}s", "--max-after", "1500",
                        "--out", str(tmp_path / "shut-in.json"), "--endpoint", s.endpoint,
                        timeout=300)
        assert out.returncode == 0, out.stdout + out.stderr
        with s.client() as c:
            assert c.query().tau == pytest.approx(2.5e6 / E_PA)
            assert c.query().sigma_n == sigma_n  # --tau set tau alone
    doc = json.loads((tmp_path / "shut-in.json").read_text())
    assert doc["trigger"] == {"velocity_above": pytest.approx(1e-3)}
    assert doc["units"]["trigger_time"] == "t0" and doc["units"]["series"]["velocity"] == "d̄/t0"
    assert doc["si"]["E"]["Pa"] == E_PA and doc["si"]["t0"]["s"] == pytest.approx(units.time_s)
    assert doc["injection_start"] == pytest.approx(300.0, abs=1.0)
    since = doc["since_injection_started"]["trigger_time"]
    assert since["t0"] == pytest.approx(doc["trigger_time"] - doc["injection_start"])
    assert since["s"] == pytest.approx(since["t0"] * units.time_s)
    times = doc["series"]["time"]
    assert min(b - a for a, b in zip(times, times[1:])) == pytest.approx(10.0, rel=0.05)
    assert f"{since['t0']:.6g} t0" in out.stdout and "after the injection started" in out.stdout


def test_shut_in_refuses_a_duration_that_is_not_positive(wet_scene_file, cache_dir):
    with Server(scene=wet_scene_file, cache=cache_dir) as s:
        out = gouge_cli("shut-in", "--background", "2MPa", "--step", "1MPa", "--trigger",
                        "velocity_above:1mm/s", "--sample-every", "-1ms", "--endpoint", s.endpoint)
    assert out.returncode == 1 and "--sample-every = -1ms: allowed a positive duration" in out.stderr
