"""The experiments layer against a real server: setup-B loop, shut-in, and
the demo's output files (quick mode, well under a minute)."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gouge import Server
from gouge.analysis.loop import analyse
from gouge.protocols import loop
from gouge.protocols.shut_in import shut_in

ROOT = Path(__file__).resolve().parents[2]
SETTINGS = loop.QUICK_SETTINGS


@pytest.fixture
def wet_client(cache_dir, tmp_path):
    with Server(scene=loop.QUICK_WET_SCENE, cache=cache_dir,
                run_file=tmp_path / "run.h5") as s:
        with s.client(timeout=30) as c:
            yield c


def test_setup_b_loop_fails_and_arrests_with_branches(wet_client):
    loop.settle(wet_client, SETTINGS)
    res = loop.run_loop(wet_client, SETTINGS)
    assert res.failed == [True] and res.arrested == [True]
    ups = [r for r in res.records if r.phase == "up"]
    downs = [r for r in res.records if r.phase == "down"]
    assert [r.branch for r in ups[:-1]] == [1] * (len(ups) - 1) and ups[-1].branch == 2
    assert downs and downs[-1].branch == 1 and downs[-1].arrested
    assert all(r.branch == 3 for r in downs[:-1])
    # p_inj is the driven load, starting at 0.2·sigma_n with tau at 0.2·sigma_n.
    assert ups[0].p_inj == pytest.approx(0.2 * ups[0].sigma_n)
    assert all(r.tau == pytest.approx(0.2 * r.sigma_n) for r in res.records)
    amp = res.amplitude
    assert amp.mu_static[0] > 0.25
    results = analyse(res, SETTINGS, wet_client.info())
    json.dumps(results)  # JSON-serialisable as written to results.json
    assert results["failure"]["failed"]
    # Pressure enters from the bottom and the failing layer dilates: its mean
    # pore pressure is below P_inj, and the friction on it below mu's.
    assert results["mu_static_interior"][0] <= results["mu_static"][0] + 1e-6
    assert results["mu_static_interior"][0] > 0.5 * results["mu_static"][0]


def test_settling_waits_for_the_top_pressure_of_a_tight_layer(cache_dir, tmp_path):
    # k_c = 1e-8 d̄²: the diffusion time 4h²/(π²D) of this 12 d̄ layer is
    # ~2000 t0. On the central coupling the pressure reaches the top through
    # the skeleton within ~1000 t0, and P_top keeps drifting by up to
    # 0.03 sigma_n after the grains come to rest: settling by velocity alone
    # ends early; with the pressure criterion it ends only when P_top has
    # stayed within the tolerance over the last window, and not at all when
    # that is impossible. (On the default form P_top rises by diffusion, over
    # ~5000 t0, and the layer creeps until it arrives: velocity and pressure
    # settle together, at 5860 t0 for both rules, so that layer cannot tell
    # the rules apart.)
    import dataclasses
    scene = dict(loop.QUICK_WET_SCENE, fluid={"k_c": 1e-8, "coupling": "central"})
    outcomes = {}
    for tol in (None, 0.05, 1e-6):
        settings = dataclasses.replace(SETTINGS, settle_max=8000.0, settle_pressure_over_sigma_n=tol)
        with Server(scene=scene, cache=cache_dir) as s, s.client(timeout=30) as c:
            sigma_n = c.query().sigma_n
            outcomes[tol] = loop.settle(c, settings)
    by_velocity, waited, impossible = outcomes[None], outcomes[0.05], outcomes[1e-6]
    assert by_velocity["settled"] and waited["settled"] and not impossible["settled"]
    assert by_velocity["settle_time_t0"] < waited["settle_time_t0"] < impossible["settle_time_t0"]
    assert impossible["settle_time_t0"] >= 8000.0
    t = np.asarray(waited["history"]["time_t0"])
    excess = np.asarray(waited["history"]["top_pressure_E"]) - 0.2 * sigma_n
    assert np.all(np.abs(excess[t >= t[-1] - SETTINGS.window]) <= 0.05 * sigma_n)
    assert waited["top_pressure_excess_E"] == pytest.approx(excess[-1])
    json.dumps(waited)


def test_shut_in_reports(wet_client):
    loop.settle(wet_client, SETTINGS)
    sigma_n = wet_client.query().sigma_n
    res = shut_in(wet_client, background=0.2 * sigma_n,
                            trigger={"velocity_above": 1e-3}, step=0.04 * sigma_n, hold=300.0,
                            sample_every=25.0, arrest_velocity=SETTINGS.arrest_velocity,
                            arrest_window=150.0, max_after=3000.0)
    assert res.triggered and res.trigger_p_inj > 0.2 * sigma_n
    assert res.steps[0] == pytest.approx(0.2 * sigma_n)
    assert res.arrested == (res.arrest_delay == res.arrest_delay)  # finite delay iff arrested
    assert wet_client.query().p_inj == pytest.approx(0.2 * sigma_n)
    json.dumps(res.to_dict())


def test_demo_quick_writes_its_files(tmp_path, cache_dir):
    import h5py
    import matplotlib.image as mpimg

    env = dict(os.environ, PYTHONPATH=str(ROOT / "client_py"))
    out = tmp_path / "demo"
    p = subprocess.run([sys.executable, "-m", "gouge", "demo", "--quick", "--out", str(out),
                        "--cache", str(cache_dir)], capture_output=True, text=True, env=env,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    assert "mu_static" in p.stdout and "load step" in p.stdout and "wall time" in p.stdout
    results = json.loads((out / "results.json").read_text())
    assert results["failed"] == [True] and results["wall_time_s"] > 0
    assert results["settings"]["hold_t0"] == SETTINGS.hold
    with h5py.File(out / "run.h5", "r") as f:
        assert f["series/time"].size > 10 and len(f["snapshots"]) == 1
    for name in ("hysteresis", "velocity_vs_pinj", "porosity_z_loops", "dilation_before_failure",
                 "space_time", "layer"):
        png = out / f"{name}.png"
        assert png.stat().st_size > 1000, name
        assert mpimg.imread(png).shape[0] > 100
    # plot rebuilds the same loop from the run file alone.
    p = subprocess.run([sys.executable, "-m", "gouge", "plot", str(out / "run.h5"), "--out",
                        str(tmp_path / "plot"), "--window", str(SETTINGS.window),
                        "--sample-every", str(SETTINGS.sample_every)],
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    again = json.loads((tmp_path / "plot" / "results.json").read_text())
    assert again["mu_static"][0] == pytest.approx(results["mu_static"][0], abs=1e-9)
    assert (tmp_path / "plot" / "hysteresis.png").stat().st_size > 1000


@pytest.mark.slow
@pytest.mark.parametrize("setup,scene", [("B", "default-wet"),
                                         ("A", str(ROOT / "scenes" / "dry-600-lh1.json"))])
def test_reproduction_loop(setup, scene, tmp_path):
    """A full loop of docs/results.md (2–4 minutes each)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "client_py"))
    p = subprocess.run([sys.executable, "-m", "gouge", "loop", "--scene", scene, "--setup", setup,
                        "--out", str(tmp_path)], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert json.loads((tmp_path / "results.json").read_text())["failed"] == [True]


def test_a_two_cycle_loop_gives_each_cycles_delay(wet_client):
    # The reference saw a failure delay in the first cycle only: each
    # cycle's delay is a scalar of its own (failure_delay_t0, then _c1).
    import dataclasses
    from gouge.analysis.loop import loop_scalars
    settings = dataclasses.replace(SETTINGS, cycles=2)
    settled = loop.settle(wet_client, settings)
    res = loop.run_loop(wet_client, settings)
    assert res.failed == [True, True], "the quick layer fails in both cycles"
    results = dict(analyse(res, settings, wet_client.info()), settling=settled)
    per_cycle = results["failure_delay_per_cycle"]
    assert [c["cycle"] for c in per_cycle] == [0, 1]
    scalars = loop_scalars(results)
    assert scalars["failure_delay_t0"] == per_cycle[0]["failure_delay_t0"]
    assert scalars["failure_delay_t0_c1"] == per_cycle[1]["failure_delay_t0"]
    assert scalars["events_in_delay_c1"] == per_cycle[1]["events_in_delay"]
    assert "failure_delay_t0_c2" not in scalars
