"""`set-stream --snapshot-every N` over the CLI: the run file records a
snapshot every N steps, and its XDMF companion lists them as a time series
(ParaView plays it as a movie); a cadence beyond the bound is refused by name."""
import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py

from gouge import Server

ROOT = Path(__file__).resolve().parents[2]


def _cli(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "client_py"))
    return subprocess.run([sys.executable, "-m", "gouge", *args], capture_output=True, text=True,
                          env=env, timeout=60)


def test_snapshot_every_records_a_time_series(scene_file, cache_dir, tmp_path):
    path = tmp_path / "run.h5"
    with Server(scene=scene_file, cache=cache_dir, run_file=path, flush_seconds=0.5) as s:
        # 300 grains: at most one recorded snapshot per max(100, 300/4) = 100 steps.
        refused = _cli("set-stream", "--endpoint", s.endpoint, "--snapshot-every", "50")
        assert refused.returncode != 0
        assert "stream.snapshot_every" in refused.stderr and "100 to 2^40 steps" in refused.stderr, \
            refused.stderr
        out = _cli("set-stream", "--endpoint", s.endpoint, "--snapshot-every", "100")
        assert out.returncode == 0, out.stderr
        settings = json.loads(out.stdout)
        assert settings["snapshot_every"] == 100
        with s.client() as c:
            assert c.set_stream()["snapshot_every"] == 100  # kept by a request without it
            start = c.query().step
            c.run(steps=350)
            c.shutdown()
    expected = [k for k in range(start + 1, start + 351) if k % 100 == 0]
    assert len(expected) == 3
    with h5py.File(path, "r") as f:
        groups = sorted(f["snapshots"], key=lambda n: f["snapshots"][n].attrs["step"])
        assert [int(f["snapshots"][g].attrs["step"]) for g in groups] == expected
        times = [float(f["snapshots"][g].attrs["time"]) for g in groups]
        assert times == sorted(times) and len(set(times)) == 3
        for g in groups:
            assert f["snapshots"][g]["x"].shape[0] > 300
            assert f["snapshots"][g]["contact_normal_force"].shape[0] > 0
        journal = [json.loads(r) for r in f["journal/request"].asstr()[:]]
        assert any(r.get("stream", {}).get("snapshot_every") == "100" for r in journal), journal

    root = ET.parse(path.with_suffix(".xdmf")).getroot()
    series = root.find("Domain/Grid")
    assert series.get("CollectionType") == "Temporal"
    listed = series.findall("Grid")
    assert [g.get("Name") for g in listed] == groups
    assert [float(g.find("Time").get("Value")) for g in listed] == times
    for g in listed:  # each points into its own group
        geometry = g.find("Grid[@Name='grains']/Geometry")
        refs = [d.text for d in geometry.iter("DataItem") if d.get("Format") == "HDF"]
        assert refs == [f"run.h5:/snapshots/{g.get('Name')}/x", f"run.h5:/snapshots/{g.get('Name')}/z"]
