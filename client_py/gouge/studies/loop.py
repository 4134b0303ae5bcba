"""One hysteresis loop, start to finish: a server on a scene, the loop with
progress lines, results.json, a summary and the figures (``python -m gouge
demo``, ``loop``); and the same from a run file (``plot``).

Units are nondimensional (length d̄, stress E, time t0, velocity d̄/t0, shear
rate 1/t0, lambda t0); every key of results.json names its unit
(``_E``, ``_t0``, ``_d``, ``_d_per_t0``, ``_per_t0``, ``_s``; no suffix:
dimensionless), and ``units_si`` gives the SI size of the units.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from gouge.analysis.loop import analyse
from gouge.analysis.run_file import scene_of, step_records
from gouge.figures.loop import write_figures
from gouge.protocols.loop import LoopSettings, run_loop, settle
from gouge.protocols.progress import ProgressClient
from gouge.protocols.settle import settling_line
from gouge.records import BRANCH_FAILURE, BRANCH_STATIC, to_jsonable
from gouge.server import Server


def write_results(results: dict, out: Path) -> Path:
    """results.json (NaN and inf as null)."""
    path = out / "results.json"
    path.write_text(json.dumps(to_jsonable(results), indent=2))
    return path


def summary(results: dict) -> str:
    """Human-readable summary: mu_static, mu_kinetic, lambda with error,
    failure delay, dilation before failure, wall time."""
    def num(x, fmt=".4f"):
        return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)

    fit = results.get("branch3_fit") or {}
    fail = results.get("failure", {})
    lines = [f"Gouge {results.get('command', 'loop')}: setup {results['settings']['setup']} "
             f"on {results.get('scene', {}).get('name', '?')} "
             f"({results.get('scene', {}).get('interior_grains', '?')} interior grains)",
             f"  mu_static            {', '.join(num(m) for m in results['mu_static'])}",
             f"  mu_kinetic           {', '.join(num(m) for m in results['mu_kinetic'])}  "
             f"(lowest sliding step on the way down)",
             f"  mu at arrest         {', '.join(num(m) for m in results.get('mu_arrest', []))}",
             f"  delta_mu             {', '.join(num(m) for m in results['delta_mu'])}"]
    if "lambda_t0" in fit:
        lines.append(f"  branch-3 fit         mu_k = {num(fit['mu_kinetic'])} ± {num(fit['mu_kinetic_err'])}, "
                     f"lambda = {num(fit['lambda_t0'], '.1f')} ± {num(fit['lambda_err_t0'], '.1f')} t0 "
                     f"({fit['n']} steps)")
    else:
        lines.append(f"  branch-3 fit         {fit.get('note', 'n/a')}")
    for tr in results.get("transients", []):
        lines.append(f"  transient ({tr['label']}): zeta_v = {num(tr['zeta_v_t0'], '.0f')} ± "
                     f"{num(tr['zeta_v_err_t0'], '.0f')} t0 -> lambda = {num(tr['lambda_t0'], '.1f')} ± "
                     f"{num(tr['lambda_err_t0'], '.1f')} t0"
                     + ("" if tr.get("resolved", True) else "  (not resolved)"))
    lines.append(f"  failure delay        {num(fail.get('failure_delay_t0'), '.0f')} t0 after the "
                 f"critical step, {fail.get('events_in_delay', 0)} arrested events in the delay, "
                 f"{len(fail.get('slip_events_before_failure', []))} on the way up")
    per = results.get("failure_delay_per_cycle", [])
    if len(per) > 1:
        lines.append("  delay per cycle      " + ", ".join(
            f"{num(d['failure_delay_t0'], '.0f')} t0" for d in per))
    lines.append(f"  dilation before failure {num(fail.get('dilation_before_failure_from_loop_start_d'))} d̄ "
                 f"(from loop start), {num(fail.get('dilation_in_delay_d'))} d̄ within the delay")
    lines.append(f"  simulated            {num(results.get('simulated_time_t0'), '.0f')} t0")
    if "wall_time_s" in results:
        lines.append(f"  wall time            {results['wall_time_s']:.1f} s")
    return "\n".join(lines)


def run_experiment(scene: Any, settings: LoopSettings, out: Path, command: str = "loop",
                   printer: Callable[[str], None] = print, cache: Any = None) -> dict:
    """Starts a server on ``scene`` with run file out/run.h5, runs the loop
    with progress lines, records a final snapshot, writes results.json and
    the figures, and returns the results dict."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    run_file = out / "run.h5"
    if run_file.exists():
        run_file.unlink()
    t_wall = time.monotonic()
    with Server(scene=scene, run_file=run_file, cache=cache, startup_timeout=600) as srv:
        printer(f"server ready after {time.monotonic() - t_wall:.1f} s (scene {scene})")
        with srv.client(timeout=60) as c:
            info = c.info()
            printer(f"{info.interior_grains} interior grains, l = {info.box_length:.1f} d̄, "
                    f"dt = {info.dt:.4f} t0, wet = {info.wet}")
            c.set_stream(record_every=settings.record_every, profile_every=settings.profile_every,
                         profile_bins=settings.profile_bins)
            settled = settle(c, settings)
            printer(settling_line(settled))
            result = run_loop(ProgressClient(c, printer, settings.window), settings)
            snap = c.snapshot(record=True)
    results = analyse(result, settings, info)
    results["command"] = command
    results["settling"] = settled
    results["figures"] = [os.path.basename(p) for p in
                          write_figures(result.records, results, out, settings, run_file, snap)]
    results["run_file"] = str(run_file)
    results["wall_time_s"] = time.monotonic() - t_wall
    write_results(results, out)
    return results


def plot_run(run_file: Path, out: Path, settings: LoopSettings) -> dict:
    """Figures and results.json from a run file (records rebuilt from its
    series; branch labels from the results.json next to it when there is
    one)."""
    beside = Path(run_file).parent / "results.json"
    labels = json.loads(beside.read_text()).get("steps") if beside.exists() else None
    records = step_records(Path(run_file), settings, labels)
    p_inj = [r["p_inj"] for r in records]
    settings = dataclasses.replace(settings, setup="B" if p_inj and np.ptp(p_inj) > 0 else "A")
    result = {"records": records,
              "failed": [any(r["branch"] == BRANCH_FAILURE for r in records)],
              "arrested": [bool(records) and records[-1]["phase"] == "down"
                           and records[-1]["branch"] == BRANCH_STATIC]}
    results = analyse(result, settings)
    results["scene"] = scene_of(Path(run_file))
    results["command"] = "plot"
    results["figures"] = [os.path.basename(p) for p in
                          write_figures(records, results, Path(out), settings, Path(run_file))]
    write_results(results, Path(out))
    return results

