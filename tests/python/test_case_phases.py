"""bench/case_phases.py splits the archived reference wet loop's cases into
phases that add up to each case's recorded wall time, and prints the table
docs/performance.md shows."""
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "bench"))

import case_phases  # noqa: E402
from gouge.sweep.archive_lines import read_lines  # noqa: E402

ARCHIVE = ROOT / "studies" / "accuracy.jsonl.gz"
REFERENCE = {"integration.c_dt": 0.05, "fluid.n_f": 1, "fluid.spacing": 2.0, "fluid.model": "coupled"}


def test_the_phases_add_up_to_each_cases_wall_time():
    cases = [c for _, c in read_lines(ARCHIVE) if c.get("kind") == "case" and c["sweep"] == "loop-wet"
             and c["axes"] == REFERENCE]
    assert len(cases) == 8
    for c in cases:
        split = case_phases.phases(c["texts"]["protocol.log"], c["files"]["status.json"], 1e-3)
        total = sum(wall for wall, _ in split.values())
        # The log's clock has 1 s resolution; the status file's wall time is
        # the driver's own monotonic count from a moment before the first line.
        assert abs(total - c["files"]["status.json"]["wall_time_s"]) < 2.0, (total, c["id"])
        assert all(wall >= 0 for wall, _ in split.values()), split


def test_the_documented_table_is_what_the_command_prints():
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "case_phases.py"), str(ARCHIVE), "loop-wet",
                          "--axes", json.dumps(REFERENCE)], capture_output=True, text=True, check=True).stdout
    doc = (ROOT / "docs" / "performance.md").read_text()
    rows = out.splitlines()[2:]
    assert len(rows) == 6
    for line in rows:
        assert line in doc.splitlines(), line


def test_the_timed_ensemble_table_is_what_the_command_prints():
    # The reference wet loop run again on a build that waits for a run's end
    # (docs/performance.md, "The reference wet loop's ensemble again").
    archive = ROOT / "studies" / "loop-wet-reference-central.jsonl.gz"
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "case_phases.py"), str(archive), "."],
                         capture_output=True, text=True, check=True).stdout
    doc = (ROOT / "docs" / "performance.md").read_text().splitlines()
    rows = out.splitlines()
    assert len(rows) == 8 and "median of 8" in rows[0]
    for line in rows:
        assert line in doc, line
