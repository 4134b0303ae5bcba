"""What the verbs print is for a person: units in their own letters, no
floating-point noise, the scene as an object, a progress bar that ends where
the run did, and negative SI values taken as written."""
import json

from test_cli_mistakes import gouge_cli


def test_a_negative_si_value_needs_no_equals_sign(server, client):
    out = gouge_cli("set-load", "--tau", "-1MPa", "--endpoint", server.endpoint)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["target"]["tau"]["Pa"] == -1e6
    assert client.query().tau == -1e-4
    assert client.query().p_inj == 0.0 and client.query().sigma_n == 1e-3  # the others left alone


def test_query_si_prints_unit_letters_and_no_float_noise(server, client):
    client.set_load(tau=3.2e-4)  # 3.2 MPa: 3.2e-4 × 1e10 is 3200000.0000000005 in doubles
    out = gouge_cli("query", "--si", "--endpoint", server.endpoint)
    assert out.returncode == 0, out.stderr
    assert "\\u" not in out.stdout and '"d̄/t0"' in out.stdout
    assert '"Pa": 3200000.0' in out.stdout and "0000000005" not in out.stdout
    assert json.loads(out.stdout)["tau"] == {"E": 0.00032, "Pa": 3200000.0}


def test_info_gives_the_scene_as_an_object(server):
    out = gouge_cli("info", "--endpoint", server.endpoint)
    info = json.loads(out.stdout)
    assert info["scene"]["grains"]["interior"] == 300 and "scene_json" not in info


def test_run_progress_draws_to_the_end_and_ends_its_line(server):
    out = gouge_cli("run", "--steps", "3000", "--progress", "--endpoint", server.endpoint)
    assert out.returncode == 0, out.stderr
    last_drawing = out.stderr.split("\r")[-1]
    assert "100%" in last_drawing and "3000/3000" in last_drawing
    assert out.stderr.endswith("\n")
    assert json.loads(out.stdout)["end_step"] == 3000
