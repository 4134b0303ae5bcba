"""Where a loop case's wall time goes, from the protocol logs a study archive
keeps (no new runs):

    build/venv/bin/python bench/case_phases.py studies/accuracy.jsonl.gz loop-wet \\
        [--axes '{"integration.c_dt": 0.05, "fluid.n_f": 1}'] [--failure-velocity 1e-3]

Each case's log has a line when the layer settled and one per load step,
with the wall clock, the elapsed seconds and the simulated time. A case's
time splits into: start (the server, the packing from its cache, settling at
the starting loads), the steps up to the one where the layer failed, that
step (the failure delay and the slide), the steps after it, and the end (the
last step's hold, the analysis, the teardown: from the last step line to the
case's finish). Prints the median over the cases of each phase's wall time
[s], its share of the case, and the simulated time per wall second
[t0/s], as a markdown table. Cases of a sweep run side by side share the
machine, so the seconds are the study's own, not a benchmark's; the shares
and rates compare phases within the same runs.
"""
from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
from datetime import datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "client_py"))

from gouge.sweep.archive_lines import read_lines  # noqa: E402

STEP_LINE = re.compile(r"^\[(?P<clock>[^\]]+)\] \[\s*(?P<elapsed>[\d.]+) s\] t =\s*(?P<t>[\d.]+) t0\s+mean V "
                       r"\(last [\d.]+ t0\) = (?P<v>[-+\d.e]+) d̄/t0\s+-> load step (?P<step>\d+)")
PHASES = ("start: server, cached packing, settling", "steps up to the failure",
          "the failure step (delay and slide)", "steps down (branch 3)", "end: last hold, analysis, teardown")


def clock(text: str) -> float:
    return datetime.fromisoformat(text).timestamp()


def phases(log: str, status: dict, failure_velocity: float) -> dict[str, tuple[float, float]]:
    """(wall seconds, simulated t0) of each phase of one case."""
    lines = log.splitlines()
    start = clock(lines[0][1:lines[0].index("]")])
    # "settled at the starting loads", or "not settled (gave up) at ...": the settling ended.
    settled = next(clock(l[1:l.index("]")]) for l in lines if "settled" in l and "at the starting loads" in l)
    steps = [m.groupdict() for m in map(STEP_LINE.match, lines) if m]
    wall = [clock(s["clock"]) for s in steps]
    t = [float(s["t"]) for s in steps]
    # The step line that first reports sliding closes the step the layer failed in.
    fail = next((k for k, s in enumerate(steps) if float(s["v"]) >= failure_velocity), None)
    if fail is None:
        raise ValueError("no step reports a mean V at or above the failure velocity")
    finished = clock(status["finished"])
    spans = [(settled - start, t[0]), (wall[fail - 1] - wall[0], t[fail - 1] - t[0]),
             (wall[fail] - wall[fail - 1], t[fail] - t[fail - 1]), (wall[-1] - wall[fail], t[-1] - t[fail]),
             (finished - wall[-1], float("nan"))]
    return dict(zip(PHASES, spans))


def table(archive: Path, sweep: str, axes: dict | None, failure_velocity: float) -> str:
    cases = [c for _, c in read_lines(archive) if c.get("kind") == "case" and c["sweep"] == sweep
             and c["state"] == "done" and (axes is None or all(c["axes"].get(k) == v for k, v in axes.items()))]
    if not cases:
        raise SystemExit(f"no finished case of sweep {sweep!r} with axes {axes} in {archive}")
    split = [phases(c["texts"]["protocol.log"], c["files"]["status.json"], failure_velocity) for c in cases]
    totals = [sum(p[name][0] for name in PHASES) for p in split]
    rows = [f"| phase | wall [s], median of {len(cases)} | share of the case | simulated [t0] | t0 per wall s |",
            "|---|---|---|---|---|"]
    for name in PHASES:
        w = statistics.median(p[name][0] for p in split)
        share = statistics.median(p[name][0] / total for p, total in zip(split, totals))
        sim = statistics.median(p[name][1] for p in split)
        rate = statistics.median(p[name][1] / p[name][0] for p in split if p[name][0] > 0)
        sim_text = "–" if sim != sim else f"{sim:.0f}"
        rate_text = "–" if rate != rate else f"{rate:.0f}"
        rows.append(f"| {name} | {w:.1f} | {100 * share:.1f} % | {sim_text} | {rate_text} |")
    rows.append(f"| the case | {statistics.median(totals):.1f} | 100 % | | |")
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("archive", type=Path)
    ap.add_argument("sweep", help="the sweep's name in the archive, e.g. loop-wet")
    ap.add_argument("--axes", default=None, help="the cases' axis values (JSON), e.g. the reference setting")
    ap.add_argument("--failure-velocity", type=float, default=1e-3, help="[d̄/t0], the loop's")
    a = ap.parse_args()
    print(table(a.archive, a.sweep, None if a.axes is None else json.loads(a.axes), a.failure_velocity))


if __name__ == "__main__":
    main()
