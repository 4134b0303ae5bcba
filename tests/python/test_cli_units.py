"""SI values with units where a person types (set-load, run), both units where
they read (query --si, State.si)."""
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gouge import State, Units, quantities

ROOT = Path(__file__).resolve().parents[2]
# The reference sizes: d̄ = 0.01 m, E = 1e10 Pa, rho_s = 2640 kg/m³.
UNITS = Units(length_m=0.01, mass_kg=1.382e-3, stress_pa=1e10, time_s=3.7216e-6,
              velocity_m_s=0.01 / 3.7216e-6, force_n=1e6, energy_j=1e4)


def gouge_cli(*args, timeout=60):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "client_py"))
    return subprocess.run([sys.executable, "-m", "gouge", *args], capture_output=True, text=True,
                          env=env, timeout=timeout)


@pytest.mark.parametrize("text, kind, expected", [
    ("3.2MPa", "stress", 3.2e6 / 1e10), ("3.2 MPa", "stress", 3.2e-4), ("2e6Pa", "stress", 2e-4),
    ("0.3e-3", "stress", 0.3e-3), ("3e-4E", "stress", 3e-4), ("10ms", "time", 1e-2 / 3.7216e-6),
    ("200", "time", 200.0), ("200t0", "time", 200.0), ("1mm/s", "velocity", 1e-3 / (0.01 / 3.7216e-6)),
    ("0.1mm", "length", 1e-4 / 0.01)])
def test_quantities_convert_with_the_scene_units(text, kind, expected):
    q = quantities.parse(text, kind, "--x")
    assert q.to_nondimensional(UNITS) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("text", ["3.2MPx", "MPa", "", "1e6 s"])
def test_quantities_refuse_naming_field_value_and_units(text):
    with pytest.raises(ValueError) as e:
        quantities.parse(text, "stress", "--p-inj")
    assert "--p-inj" in str(e.value) and repr(text) in str(e.value) and "MPa" in str(e.value)


def test_state_si_converts_every_pore_fluid_value():
    s = State(step=3, time=10.0, tau=2e-4, sigma_n=1e-3, p_inj=3e-4, sigma_eff=7e-4, mu=0.29,
              velocity=1e-3, velocity_z=0.0, slip=1.0, dilation=0.1, thickness=20.0,
              shear_rate=5e-5, porosity=0.2, coordination=3.9, coordination_no_rattlers=4.1,
              rattler_fraction=0.05, kinetic_energy=1e-9, wall_contact_fx=1e-3, wall_contact_fz=2e-2,
              mean_pressure=2e-4, top_pressure=1e-4, bottom_flux=1e-6, diffusivity=3e3,
              diffusion_time=50.0)
    si = s.si(UNITS)
    assert si["mean_pressure"] == pytest.approx(2e6) and si["top_pressure"] == pytest.approx(1e6)
    assert si["bottom_flux"] == pytest.approx(1e-6 * UNITS.velocity_m_s)
    assert si["diffusivity"] == pytest.approx(3e3 * 0.01 ** 2 / 3.7216e-6)
    assert si["diffusion_time"] == pytest.approx(50.0 * 3.7216e-6)
    both = s.with_units(UNITS)
    assert both["p_inj"] == {"E": 3e-4, "Pa": pytest.approx(3e6)}
    assert set(both["diffusivity"]) == {"d̄²/t0", "m²/s"}
    assert both["mu"] == {"1": 0.29}


def test_set_load_and_query_in_si(server):
    out = gouge_cli("set-load", "--tau", "2.5MPa", "--ramp", "0", "--endpoint", server.endpoint)
    assert out.returncode == 0, out.stderr
    change = json.loads(out.stdout)
    assert change["target"]["tau"] == {"E": pytest.approx(2.5e-4), "Pa": pytest.approx(2.5e6)}
    out = gouge_cli("query", "--si", "--endpoint", server.endpoint)
    assert out.returncode == 0, out.stderr
    state = json.loads(out.stdout)
    assert state["tau"]["E"] == pytest.approx(2.5e-4) and state["tau"]["Pa"] == pytest.approx(2.5e6)
    assert state["time"]["s"] == pytest.approx(state["time"]["t0"] * 3.72e-6, rel=0.01)
    assert {"Pa", "E"} == set(state["mean_pressure"])


def test_run_duration_with_a_unit(client, server):
    dt_s = client.info().dt * client.info().units.time_s
    out = gouge_cli("run", "--duration", "20us", "--endpoint", server.endpoint)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result["duration"]["steps"] == math.ceil(20e-6 / dt_s - 1e-9)
    assert result["duration"]["s"] == pytest.approx(20e-6, abs=dt_s)


def test_shut_in_command_on_a_wet_layer(wet_scene_file, cache_dir):
    from gouge import Server

    with Server(scene=wet_scene_file, cache=cache_dir) as s:
        with s.client() as c:
            c.run(duration=300.0)  # let the freshly loaded layer settle
        out = gouge_cli("shut-in", "--background", "2MPa", "--step", "1MPa",
                        "--trigger", "velocity_above:1e-3", "--hold", "150", "--sample-every", "10",
                        "--max-after", "1500", "--endpoint", s.endpoint, timeout=300)
        assert out.returncode == 0, out.stdout + out.stderr
        assert "triggered at" in out.stdout and "(2 MPa)" in out.stdout
        assert "arrested" in out.stdout and "failure after" in out.stdout
        with s.client() as c:
            assert c.query().p_inj == pytest.approx(2e6 / 1e10)  # back at the background
